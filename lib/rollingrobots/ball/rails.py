"""Rails: curves zeta(theta) in the body frame translated to the geometric centre (Putkaradze & Rogers Sec. 2.1).

A rail gives zeta and its first three theta-derivatives, vectorized over theta, and its
SymPy expression (for the derivations).

>>> import numpy as np
>>> rail = CircularRail(center=[0, 0, 0.2], radius=0.5, u=[1, 0, 0], v=[0, 1, 0])
>>> rail.zeta(np.pi / 2).round(12) + 0.0
array([0. , 0.5, 0.2])
>>> round(float(np.linalg.norm(rail.dzeta(0.3))), 12)   # |zeta'| = radius
0.5
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import sympy as sp

__all__ = ["CircularRail", "rail_from_dict"]


@dataclass(frozen=True)
class CircularRail:
    """zeta(theta) = center + radius (cos theta u + sin theta v), with u, v orthonormal."""

    center: tuple
    radius: float
    u: tuple
    v: tuple
    name: str = field(default="circle", compare=False)

    def __post_init__(self):
        c, u, v = (np.asarray(x, float) for x in (self.center, self.u, self.v))
        for label, x in (("center", c), ("u", u), ("v", v)):
            if x.shape != (3,) or not np.all(np.isfinite(x)):
                raise ValueError(f"rail {label} must be 3 finite numbers; got {x.tolist()}")
        if not (np.isfinite(self.radius) and self.radius > 0):
            raise ValueError(f"rail radius = {self.radius} is out of range (valid range: radius > 0)")
        if abs(np.linalg.norm(u) - 1) > 1e-9 or abs(np.linalg.norm(v) - 1) > 1e-9 or abs(u @ v) > 1e-9:
            raise ValueError(f"rail u = {u.tolist()}, v = {v.tolist()} must be orthonormal")
        object.__setattr__(self, "center", tuple(c))
        object.__setattr__(self, "u", tuple(u))
        object.__setattr__(self, "v", tuple(v))
        object.__setattr__(self, "radius", float(self.radius))

    def _combo(self, a, b, theta, with_center=False):
        th = np.asarray(theta, float)[..., None]
        out = a(th) * np.asarray(self.u) + b(th) * np.asarray(self.v)
        out = self.radius * out
        return out + np.asarray(self.center) if with_center else out

    def zeta(self, theta):
        return self._combo(np.cos, np.sin, theta, with_center=True)

    def dzeta(self, theta):
        return self._combo(lambda t: -np.sin(t), np.cos, theta)

    def ddzeta(self, theta):
        return self._combo(lambda t: -np.cos(t), lambda t: -np.sin(t), theta)

    def dddzeta(self, theta):
        return self._combo(np.sin, lambda t: -np.cos(t), theta)

    def derivative(self, theta, k: int):
        """d^k zeta / d theta^k for k = 0, 1, 2, ... (a circle's derivatives cycle with period 4)."""
        if int(k) != k or k < 0:
            raise ValueError(f"k = {k!r} is out of range (valid range: integer >= 0)")
        if k == 0:
            return self.zeta(theta)
        cycle = {1: self.dzeta, 2: self.ddzeta, 3: self.dddzeta, 0: lambda th: self.zeta(th) - np.asarray(self.center)}
        return cycle[k % 4](theta)

    def derivative_with(self, theta, k: int, cos, sin):
        """d^k zeta / d theta^k written with the given ``cos``/``sin`` (e.g. CasADi's, for symbolic theta).

        Uses d^k/dtheta^k (cos theta, sin theta) = (cos(theta + k pi/2), sin(theta + k pi/2)).

        >>> rail = CircularRail(center=[0, 0, 0.2], radius=0.5, u=[1, 0, 0], v=[0, 1, 0])
        >>> bool(np.allclose(rail.derivative_with(0.3, 3, np.cos, np.sin), rail.derivative(0.3, 3)))
        True
        """
        shift = k * np.pi / 2
        c, s = cos(theta + shift), sin(theta + shift)
        return [self.radius * (c * self.u[j] + s * self.v[j]) + (self.center[j] if k == 0 else 0.0) for j in range(3)]

    def max_distance_from_center(self) -> float:
        """max over theta of |zeta(theta)| (exact: the extremum of a + b cos + c sin)."""
        c = np.asarray(self.center)
        a = c @ c + self.radius**2
        b = 2 * self.radius * (c @ np.asarray(self.u))
        s = 2 * self.radius * (c @ np.asarray(self.v))
        return float(np.sqrt(a + np.hypot(b, s)))

    def sympy(self, theta: sp.Symbol) -> sp.Matrix:
        c, u, v = (sp.Matrix([sp.nsimplify(x) for x in w]) for w in (self.center, self.u, self.v))
        return c + sp.nsimplify(self.radius) * (sp.cos(theta) * u + sp.sin(theta) * v)

    def to_dict(self) -> dict:
        return {"center": list(self.center), "radius": self.radius, "u": list(self.u), "v": list(self.v)}


def rail_from_dict(d: dict) -> CircularRail:
    """A rail from its JSON form ``{"center": [3], "radius": r, "u": [3], "v": [3]}``."""
    missing = {"center", "radius", "u", "v"} - set(d)
    if missing:
        raise ValueError(f"rail is missing {sorted(missing)} (a circular rail needs center, radius, u, v)")
    return CircularRail(center=d["center"], radius=d["radius"], u=d["u"], v=d["v"])
