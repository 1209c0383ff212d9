"""Rails: curves zeta(theta) in the body frame translated to the geometric centre (Putkaradze & Rogers Sec. 2.1).

A rail gives zeta and its theta-derivatives of any order, vectorized over theta, and its
SymPy expression (for the derivations): circles (closed-form derivatives), and ellipses,
figure-eights or any SymPy expression (:class:`CurveRail`, derivatives by SymPy).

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

__all__ = ["CircularRail", "CurveRail", "ellipse", "figure_eight", "rail_from_dict"]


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

    def derivatives(self, theta, count: int) -> list:
        """[d^k zeta / d theta^k for k < count], as :meth:`derivative` gives them one by one (the
        same operations: cos and sin computed once and their signs cycled).

        >>> rail = CircularRail(center=[0.1, -0.3, 0.2], radius=0.5, u=[0.6, 0.8, 0],
        ...                     v=[0, 0, 1])
        >>> th = np.linspace(0.0, 3.0, 7)
        >>> ds = rail.derivatives(th, 9)
        >>> all(np.array_equal(d, rail.derivative(th, k)) for k, d in enumerate(ds))
        True
        """
        th = np.asarray(theta, float)[..., None]
        c, s = np.cos(th), np.sin(th)
        u, v, ctr = np.asarray(self.u), np.asarray(self.v), np.asarray(self.center)
        # (cos, sin) -> (-sin, cos) -> (-cos, -sin) -> (sin, -cos): the period-4 cycle
        pairs = [(c, s), (-s, c), (-c, -s), (s, -c)]
        out = []
        for k in range(int(count)):
            a, b = pairs[k % 4]
            d = self.radius * (a * u + b * v)
            # k = 4, 8, ...: derivative() takes zeta - center, rounding included
            out.append(d + ctr if k == 0 else (d + ctr) - ctr if k % 4 == 0 else d)
        return out

    def derivative_with(self, theta, k: int, cos, sin):
        """d^k zeta / d theta^k written with the given ``cos``/``sin`` (e.g. CasADi's, for symbolic theta).

        Uses d^k/dtheta^k (cos theta, sin theta) = (cos(theta + k pi/2), sin(theta + k pi/2)).

        >>> rail = CircularRail(center=[0, 0, 0.2], radius=0.5, u=[1, 0, 0], v=[0, 1, 0])
        >>> by_hand = rail.derivative_with(0.3, 3, np.cos, np.sin)
        >>> bool(np.allclose(by_hand, rail.derivative(0.3, 3)))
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




class CurveRail:
    """A rail given by any SymPy expression zeta(theta) (3 components) in the body frame.

    Derivatives of every order are SymPy's, lambdified once (vectorized over theta).  Built by
    :func:`ellipse`, :func:`figure_eight` or from expression strings (JSON type ``"expression"``).

    >>> rail = ellipse(center=[0, 0, 0], a=0.6, b=0.3, u=[1, 0, 0], v=[0, 1, 0])
    >>> rail.zeta(np.pi / 2).round(12) + 0.0
    array([0. , 0.3, 0. ])
    >>> # an ellipse about its centre
    >>> bool(np.allclose(rail.derivative(0.4, 2), -rail.zeta(0.4)))
    True
    """

    _THETA = sp.Symbol("theta", real=True)

    def __init__(self, zeta, *, description: dict, name: str = "curve"):
        expr = sp.Matrix([sp.sympify(e, locals={"theta": self._THETA}) if isinstance(e, str) else e for e in zeta])
        if expr.shape != (3, 1):
            raise ValueError(f"a rail needs 3 components; got {expr.shape[0]}")
        free = expr.free_symbols - {self._THETA}
        if free:
            raise ValueError(f"rail expression has symbols other than theta: {sorted(map(str, free))}")
        self.expr, self.name, self.description = expr, name, description
        self._derivs = [expr]
        self._fns = {}

    def _expr(self, k: int) -> sp.Matrix:
        if int(k) != k or k < 0:
            raise ValueError(f"k = {k!r} is out of range (valid range: integer >= 0)")
        while len(self._derivs) <= k:
            self._derivs.append(self._derivs[-1].diff(self._THETA))
        return self._derivs[k]

    def derivative(self, theta, k: int):
        """d^k zeta / d theta^k at theta (any shape) -> shape (..., 3)."""
        if k not in self._fns:
            self._fns[k] = sp.lambdify(self._THETA, list(self._expr(k)), "numpy")
        th = np.asarray(theta, float)
        return np.stack([np.broadcast_to(np.asarray(c, float), th.shape) for c in self._fns[k](th)], -1)

    def zeta(self, theta):
        return self.derivative(theta, 0)

    def dzeta(self, theta):
        return self.derivative(theta, 1)

    def ddzeta(self, theta):
        return self.derivative(theta, 2)

    def dddzeta(self, theta):
        return self.derivative(theta, 3)

    def derivative_with(self, theta, k: int, cos, sin):
        """d^k zeta / d theta^k written with the given ``cos``/``sin`` (e.g. CasADi's)."""
        fn = sp.lambdify(self._THETA, list(self._expr(k)), modules=[{"cos": cos, "sin": sin}])
        return list(fn(theta))

    def max_distance_from_center(self) -> float:
        """max |zeta| over one period [0, 2 pi): dense sampling refined by a bounded search."""
        from scipy.optimize import minimize_scalar

        th = np.linspace(0, 2 * np.pi, 4097)
        d = np.linalg.norm(self.zeta(th), axis=-1)
        k = int(np.argmax(d))
        h = 2 * np.pi / 4096
        res = minimize_scalar(lambda t: -float(np.linalg.norm(self.zeta(t))), bounds=(th[k] - h, th[k] + h),
                              method="bounded", options={"xatol": 1e-12})
        return float(max(d[k], -res.fun))

    def sympy(self, theta: sp.Symbol) -> sp.Matrix:
        return self.expr.subs(self._THETA, theta)

    def to_dict(self) -> dict:
        return dict(self.description)

    def __eq__(self, other):
        return isinstance(other, CurveRail) and self.description == other.description

    def __hash__(self):
        return hash(repr(sorted(self.description.items())))

    def __repr__(self):
        return f"CurveRail({self.description!r})"


def _frame(center, u, v):
    c, u, v = (np.asarray(x, float) for x in (center, u, v))
    for label, x in (("center", c), ("u", u), ("v", v)):
        if x.shape != (3,) or not np.all(np.isfinite(x)):
            raise ValueError(f"rail {label} must be 3 finite numbers; got {x.tolist()}")
    if abs(np.linalg.norm(u) - 1) > 1e-9 or abs(np.linalg.norm(v) - 1) > 1e-9 or abs(u @ v) > 1e-9:
        raise ValueError(f"rail u = {u.tolist()}, v = {v.tolist()} must be orthonormal")
    return [sp.nsimplify(x) for x in c], [sp.nsimplify(x) for x in u], [sp.nsimplify(x) for x in v]


def ellipse(center, a: float, b: float, u, v) -> CurveRail:
    """zeta = center + a cos(theta) u + b sin(theta) v (semi-axes a, b > 0 along orthonormal u, v)."""
    if not (a > 0 and b > 0):
        raise ValueError(f"ellipse semi-axes a = {a}, b = {b} are out of range (valid range: > 0)")
    c, uu, vv = _frame(center, u, v)
    t = CurveRail._THETA
    expr = [c[j] + sp.nsimplify(a) * sp.cos(t) * uu[j] + sp.nsimplify(b) * sp.sin(t) * vv[j] for j in range(3)]
    return CurveRail(expr, name="ellipse", description={"type": "ellipse", "center": list(map(float, center)),
                                                        "a": float(a), "b": float(b), "u": list(map(float, u)),
                                                        "v": list(map(float, v))})


def figure_eight(center, a: float, b: float, u, v) -> CurveRail:
    """The lemniscate of Gerono zeta = center + a sin(theta) u + b sin(theta) cos(theta) v."""
    if not (a > 0 and b > 0):
        raise ValueError(f"figure-eight sizes a = {a}, b = {b} are out of range (valid range: > 0)")
    c, uu, vv = _frame(center, u, v)
    t = CurveRail._THETA
    expr = [c[j] + sp.nsimplify(a) * sp.sin(t) * uu[j] + sp.nsimplify(b) * sp.sin(t) * sp.cos(t) * vv[j]
            for j in range(3)]
    return CurveRail(expr, name="figure_eight",
                     description={"type": "figure_eight", "center": list(map(float, center)), "a": float(a),
                                  "b": float(b), "u": list(map(float, u)), "v": list(map(float, v))})


_RAIL_KEYS = {"circle": {"center", "radius", "u", "v"}, "ellipse": {"center", "a", "b", "u", "v"},
              "figure_eight": {"center", "a", "b", "u", "v"}, "expression": {"zeta"}}


def rail_from_dict(d: dict):
    """A rail from its JSON form.

    ``{"center": [3], "radius": r, "u": [3], "v": [3]}`` (a circle; ``"type": "circle"`` optional),
    ``{"type": "ellipse" | "figure_eight", "center", "a", "b", "u", "v"}``, or
    ``{"type": "expression", "zeta": ["<sympy expression in theta>", x3]}``.
    """
    kind = d.get("type", "circle")
    if kind not in _RAIL_KEYS:
        raise ValueError(f"rail type {kind!r} is unknown; valid: {', '.join(_RAIL_KEYS)}")
    missing = _RAIL_KEYS[kind] - set(d)
    if missing:
        raise ValueError(f"rail of type {kind!r} is missing {sorted(missing)}")
    if kind == "circle":
        return CircularRail(center=d["center"], radius=d["radius"], u=d["u"], v=d["v"])
    if kind == "ellipse":
        return ellipse(d["center"], d["a"], d["b"], d["u"], d["v"])
    if kind == "figure_eight":
        return figure_eight(d["center"], d["a"], d["b"], d["u"], d["v"])
    if len(d["zeta"]) != 3:
        raise ValueError(f"an expression rail needs 3 components; got {len(d['zeta'])}")
    return CurveRail(d["zeta"], name="expression", description={"type": "expression", "zeta": list(d["zeta"])})
