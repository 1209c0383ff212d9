"""Parameters of a ball with moving masses, validated on load (Putkaradze & Rogers Sec. 2.1).

>>> p = BallParameters.from_json("pr_ball_three_rails.json")
>>> p.n, round(p.M, 6)
(3, 1.5)
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from rollingrobots import paths
from rollingrobots.ball.rails import CircularRail, rail_from_dict

__all__ = ["BallParameters"]


@dataclass(frozen=True)
class BallParameters:
    """r: radius; g: gravity; m0: mass of the shell and static structure; d: principal moments of
    inertia of m0 about its centre of mass; zeta0: position of that centre of mass from the
    geometric centre (body frame); masses and rails: the moving point masses."""

    r: float
    g: float
    m0: float
    d: tuple
    zeta0: tuple
    masses: tuple
    rails: tuple

    def __post_init__(self):
        for name in ("r", "g", "m0"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and (v > 0 if name != "g" else v >= 0)):
                rng = "g >= 0" if name == "g" else f"{name} > 0"
                raise ValueError(f"parameter {name} = {v!r} is out of range (valid range: {rng})")
        d = tuple(float(x) for x in self.d)
        if len(d) != 3 or not all(math.isfinite(x) and x > 0 for x in d):
            raise ValueError(f"parameter d = {list(self.d)} is out of range (valid: three moments > 0)")
        for i in range(3):
            j, k = (i + 1) % 3, (i + 2) % 3
            if d[j] + d[k] < d[i] * (1 - 1e-12):
                raise ValueError(f"inertia d = {list(d)} violates the triangle inequality d{j + 1} + d{k + 1} >= d{i + 1}")
        z0 = np.asarray(self.zeta0, float)
        if z0.shape != (3,) or np.linalg.norm(z0) >= self.r:
            raise ValueError(f"zeta0 = {list(self.zeta0)} must be a 3-vector inside the ball (|zeta0| < r = {self.r})")
        if len(self.masses) != len(self.rails):
            raise ValueError(f"{len(self.masses)} masses but {len(self.rails)} rails")
        for i, m in enumerate(self.masses):
            if not (math.isfinite(m) and m > 0):
                raise ValueError(f"masses[{i}] = {m} is out of range (valid range: > 0)")
        for i, rail in enumerate(self.rails):
            reach = rail.max_distance_from_center()
            if reach > self.r:
                raise ValueError(f"rail {i} reaches {reach:.6g} from the centre, outside the ball (r = {self.r})")
        object.__setattr__(self, "d", d)
        object.__setattr__(self, "zeta0", tuple(z0))
        object.__setattr__(self, "masses", tuple(float(m) for m in self.masses))
        object.__setattr__(self, "rails", tuple(self.rails))

    @property
    def n(self) -> int:
        return len(self.masses)

    @property
    def M(self) -> float:
        return self.m0 + sum(self.masses)

    @classmethod
    def from_dict(cls, raw: dict) -> "BallParameters":
        keys = {"r", "g", "m0", "d", "zeta0", "masses", "rails"}
        missing = keys - set(raw)
        if missing:
            raise ValueError(f"ball parameters are missing {sorted(missing)}")
        return cls(r=raw["r"], g=raw["g"], m0=raw["m0"], d=tuple(raw["d"]), zeta0=tuple(raw["zeta0"]),
                   masses=tuple(raw["masses"]), rails=tuple(rail_from_dict(x) for x in raw["rails"]))

    @classmethod
    def from_json(cls, name: str) -> "BallParameters":
        return cls.from_dict(paths.load_json(name))

    def to_dict(self) -> dict:
        return {"r": self.r, "g": self.g, "m0": self.m0, "d": list(self.d), "zeta0": list(self.zeta0),
                "masses": list(self.masses), "rails": [rail.to_dict() for rail in self.rails]}

    def to_json(self) -> str:
        return json.dumps(self.to_dict())

    def replace(self, **kw) -> "BallParameters":
        raw = self.to_dict()
        unknown = set(kw) - set(raw)
        if unknown:
            raise ValueError(f"unknown parameter(s) {sorted(unknown)}; valid: {', '.join(raw)}")
        raw.update(kw)
        return BallParameters.from_dict(raw)


_ = CircularRail  # re-exported type of ``rails`` entries
