"""An adaptive Runge--Kutta--Munthe-Kaas method on SO(3) x R^n with embedded pairs: 8(5, 3) and 5(4).

The equations are those of :func:`rollingrobots.liegroup.rkmk4`: ``R' = hat(w(t, R, y)) R`` (spatial
angular velocity) and ``y' = g(t, R, y)``.  Around the attitude ``R0`` at the start of a step,
``R(t) = Exp(Theta(t)) R0`` and the chart variable ``Theta`` obeys the ODE on R^3

    Theta' = dexp^{-1}_Theta(w(t, Exp(Theta) R0, y)),        Theta(t0) = 0,

with the *exact* inverse differential of the exponential on so(3),

    dexp^{-1}_Theta(A) = A - 1/2 Theta x A + (1 - (th/2) cot(th/2)) / th^2  Theta x (Theta x A),  th = |Theta|.

A step is one step of an embedded explicit Runge--Kutta pair applied to ``z = (Theta, y)`` in that
chart, then ``R <- Exp(Theta) R0`` (Munthe-Kaas, BIT 38, 1998): the method has the order of the
tableau because the chart ODE is solved by a classical method, and R stays in SO(3) to rounding because
it is only ever multiplied by exponentials.  The pairs (``pair=``) are SciPy's, coefficients included
(``scipy.integrate.DOP853``, ``scipy.integrate.RK45``), not transcriptions:

* ``"DOP853"``: Dormand and Prince's order 8 with error estimators of orders 5 and 3 and the 7th-order
  continuous extension (three more evaluations in a step with output inside; Hairer, Norsett & Wanner,
  *Solving ODEs I*, Sec. II.10) -- for tight tolerances (the book's simulations, rtol 1e-10);
* ``"RK45"``: Dormand and Prince's 5(4) with its free 4th-order continuous extension -- cheaper at loose
  tolerances (1e-6 m in position, the benchmark).

Both use the first-same-as-last stage (the last stage's (w, v) at the new attitude is the next step's
first: dexp^{-1}_0 = I).  Error control is SciPy's (the same norms, safety factor 0.9, step factors in
[0.2, 10], exponent -1/(q + 1) for an estimator of order q), with the rotation part scaled as a quantity
of size 1 (an angle in radians): its scale is ``atol + rtol``.

Steps never straddle a ``switch_times`` entry: the integrator steps onto it, and a stage at a
segment's end is evaluated at the float just before it, so that a right-hand side with a jump there
(piecewise-constant torques) is seen from inside the segment; the next segment starts with a fresh
evaluation and keeps the step size reached.

>>> import numpy as np
>>> # a spin about e3 at rate 1
>>> f = lambda t, R, y: (np.array([0.0, 0.0, 1.0]), np.array([1.0]))
>>> out = rkmk_adaptive(f, (0.0, np.pi / 2), np.eye(3), np.zeros(1),
...                     rtol=1e-10, atol=1e-12)
>>> e1_to_e2 = np.allclose(out.R[-1] @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
>>> bool(e1_to_e2), bool(np.isclose(out.y[-1, 0], np.pi / 2))
(True, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import DOP853 as _DOP853
from scipy.integrate import RK45 as _RK45


__all__ = ["rkmk_adaptive", "AdaptiveResult", "PAIRS", "dexpinv_exact", "expm_vec"]



class _Pair:
    """An embedded pair taken from SciPy's class: stages, coefficients, error estimate, continuous extension."""

    def __init__(self, cls, n_rows: int):
        self.name, self.S, self.order = cls.__name__, cls.n_stages, cls.order
        self.est_order = cls.error_estimator_order
        self.exponent = -1.0 / (cls.error_estimator_order + 1)
        A = np.zeros((n_rows, n_rows))
        A[:self.S, :cls.A.shape[1]] = cls.A
        C = np.zeros(n_rows)
        C[:self.S], C[self.S] = cls.C, 1.0
        if hasattr(cls, "A_EXTRA"):                          # DOP853: three extra stages for dense output
            A[self.S + 1:, :] = cls.A_EXTRA
            C[self.S + 1:] = cls.C_EXTRA
            self.E3, self.E5, self.D = cls.E3, cls.E5, cls.D
        else:                                                # RK45: free 4th-order dense output
            self.E, self.P = cls.E, cls.P
        self.n_rows, self.B, self.CL = n_rows, cls.B, C.tolist()
        self.A = A

    def error(self, K, h, scale, n):
        """SciPy's error norm of the step (< 1: accept)."""
        if self.name == "DOP853":
            err5 = (K[:self.S + 1].T @ self.E5) / scale
            err3 = (K[:self.S + 1].T @ self.E3) / scale
            e5, e3 = float(err5 @ err5), float(err3 @ err3)
            return 0.0 if e5 == 0 and e3 == 0 else h * e5 / math.sqrt((e5 + 0.01 * e3) * n)
        e = (K.T @ self.E) * h / scale
        return math.sqrt(float(e @ e) / n)

    def dense(self, K, h, z0, z_new, x, extra):
        """z at the fractions x of the step (the pair's continuous extension; ``extra()`` computes DOP853's
        three extra stages into K)."""
        if self.name == "DOP853":
            extra()
            dz = z_new - z0
            F = np.empty((7, len(z0)))
            F[0], F[1], F[2] = dz, h * K[0] - dz, 2 * dz - h * (K[self.S] + K[0])
            F[3:] = h * (self.D @ K)
            zz = np.zeros((len(x), len(z0)))
            for i, Fi in enumerate(F[::-1]):                  # Horner in x and 1 - x, as SciPy
                zz += Fi
                zz *= (x if i % 2 == 0 else 1 - x)[:, None]
            return zz + z0
        Q = K.T @ self.P                                     # (n, 4)
        powers = x[None, :] ** _POWERS                       # x, x^2, x^3, x^4
        return z0 + h * (Q @ powers).T


PAIRS = {"DOP853": _Pair(_DOP853, 16), "RK45": _Pair(_RK45, 7)}
_POWERS = np.arange(1.0, 5.0)[:, None]
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0


def expm_vec(a) -> np.ndarray:
    """Exp(hat(a)) for one 3-vector (Rodrigues; series below |a| = 1e-4), scalar code for speed.

    >>> quarter_turn = expm_vec([0.0, 0.0, np.pi / 2])
    >>> bool(np.allclose(quarter_turn @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))
    True
    """
    x, y, z = (a.tolist() if isinstance(a, np.ndarray) else list(map(float, a)))[:3]
    t2 = x * x + y * y + z * z
    if t2 < 1e-8:
        s, c = 1.0 - t2 / 6.0 + t2 * t2 / 120.0, 0.5 - t2 / 24.0 + t2 * t2 / 720.0
    else:
        t = math.sqrt(t2)
        s, c = math.sin(t) / t, (1.0 - math.cos(t)) / t2
    return np.array([[1.0 - c * (y * y + z * z), c * x * y - s * z, c * x * z + s * y],
                     [c * x * y + s * z, 1.0 - c * (x * x + z * z), c * y * z - s * x],
                     [c * x * z - s * y, c * y * z + s * x, 1.0 - c * (x * x + y * y)]])


def _expm_many(a) -> np.ndarray:
    """Exp(hat(a)) for a (m, 3) array, (1 - c t^2) I + s [[a]] + c a a^T (Rodrigues; series below 1e-4)."""
    t2 = np.einsum("ij,ij->i", a, a)
    small = t2 < 1e-8
    th = np.sqrt(np.where(small, 1.0, t2))
    s = np.where(small, 1.0 - t2 / 6.0, np.sin(th) / th)
    c = np.where(small, 0.5 - t2 / 24.0, (1.0 - np.cos(th)) / np.where(small, 1.0, t2))
    E = c[:, None, None] * a[:, :, None] * a[:, None, :]
    E[:, 0, 0] += 1.0 - c * t2
    E[:, 1, 1] += 1.0 - c * t2
    E[:, 2, 2] += 1.0 - c * t2
    E[:, 0, 1] -= s * a[:, 2]
    E[:, 1, 0] += s * a[:, 2]
    E[:, 0, 2] += s * a[:, 1]
    E[:, 2, 0] -= s * a[:, 1]
    E[:, 1, 2] -= s * a[:, 0]
    E[:, 2, 1] += s * a[:, 0]
    return E


def dexpinv_exact(theta, a) -> list:
    """dexp^{-1}_Theta(A) on so(3) in vectors, exactly (not truncated): the inverse of
    dexp_Theta = I + (1 - cos th)/th^2 [[Theta]] + (th - sin th)/th^3 [[Theta]]^2.

    >>> th, a = np.array([0.3, -0.2, 0.9]), np.array([1.0, 2.0, -0.5])
    >>> K = np.array([[0, -th[2], th[1]], [th[2], 0, -th[0]], [-th[1], th[0], 0]])
    >>> n = np.linalg.norm(th)
    >>> dexp = np.eye(3) + (1 - np.cos(n)) / n**2 * K + (n - np.sin(n)) / n**3 * K @ K
    >>> bool(np.allclose(dexp @ dexpinv_exact(th, a), a, atol=1e-14))   # a list, for speed
    True
    """
    x, y, z = (theta.tolist() if isinstance(theta, np.ndarray) else list(map(float, theta)))[:3]
    p, q, r = (a.tolist() if isinstance(a, np.ndarray) else list(map(float, a)))[:3]
    t2 = x * x + y * y + z * z
    if t2 < 1e-6:
        # (1 - (t/2) cot(t/2)) / t^2 = 1/12 + t^2/720 + t^4/30240 + O(t^6)
        c = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
    else:
        t = math.sqrt(t2)
        c = (1.0 - 0.5 * t / math.tan(0.5 * t)) / t2
    c1 = (y * r - z * q, z * p - x * r, x * q - y * p)                 # Theta x A
    c2 = (y * c1[2] - z * c1[1], z * c1[0] - x * c1[2], x * c1[1] - y * c1[0])
    return [p - 0.5 * c1[0] + c * c2[0], q - 0.5 * c1[1] + c * c2[1], r - 0.5 * c1[2] + c * c2[2]]


@dataclass
class AdaptiveResult:
    """``t`` (m,), ``R`` (m, 3, 3), ``y`` (m, n): the solution at the output times (``t_eval``, or
    every step's end); ``t_steps``: every accepted step's end (with t0); the counts of evaluations of
    ``f``, accepted and rejected steps."""

    t: np.ndarray
    R: np.ndarray
    y: np.ndarray
    t_steps: np.ndarray
    nfev: int = 0
    n_accepted: int = 0
    n_rejected: int = 0
    stats: dict = field(default_factory=dict)


def _initial_step(f_chart, t0, z0, k0, t_end, rtol, atol_vec, rtol_vec, order):
    """Hairer, Norsett & Wanner's starting step (Solving ODEs I, II.4), as SciPy's select_initial_step."""
    scale = atol_vec + np.abs(z0) * rtol_vec
    d0, d1 = np.linalg.norm(z0 / scale) / math.sqrt(len(z0)), np.linalg.norm(k0 / scale) / math.sqrt(len(z0))
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    h0 = min(h0, t_end - t0)
    z1 = z0 + h0 * k0
    k1 = f_chart(t0 + h0, z1)
    d2 = np.linalg.norm((k1 - k0) / scale) / math.sqrt(len(z0)) / h0
    h1 = max(1e-6, h0 * 1e-3) if max(d1, d2) <= 1e-15 else (0.01 / max(d1, d2)) ** (1.0 / (order + 1))
    return min(100 * h0, h1, t_end - t0)


def rkmk_adaptive(f, t_span, R0, y0, *, rtol: float = 1e-8, atol: float = 1e-10, t_eval=None,
                  switch_times=(), h0: float | None = None, max_step: float = np.inf,
                  max_steps: int = 1_000_000, pair: str = "DOP853") -> AdaptiveResult:
    """Integrate ``R' = hat(w) R, y' = v`` with ``(w, v) = f(t, R, y)`` by RKMK on DOP853 with error control.

    ``rtol``, ``atol``: tolerances of the local error, in SciPy's scaled RMS norm (the rotation's
    chart components are scaled by ``atol + rtol``, the others by ``atol + rtol |y|``).
    ``t_eval``: sorted output times inside ``t_span`` (non-decreasing: a time listed twice is output
    twice; by the 7th-order continuous extension in the step's chart; a time that is a step's end is that
    step's end value); default: every step's end.
    ``switch_times``: times where ``f`` may jump; every one inside ``t_span`` is a step's end.
    ``pair``: ``"DOP853"`` (order 8, error estimators of orders 5 and 3, 7th-order continuous extension
    at three more evaluations per step with output inside) or ``"RK45"`` (Dormand--Prince 5(4), 4th-order
    continuous extension at no extra evaluation; cheaper at loose tolerances).
    Raises ``ValueError`` on bad input, ``RuntimeError`` if the step shrinks below rounding or
    ``max_steps`` is exceeded (naming the time reached).
    """
    if pair not in PAIRS:
        raise ValueError(f"pair = {pair!r} is out of range (valid: {', '.join(PAIRS)})")
    P = PAIRS[pair]
    t0, t1 = map(float, t_span)
    if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0):
        raise ValueError(f"t_span = {t_span!r} is out of range (valid: finite t0 < t1)")
    for name, v in (("rtol", rtol), ("atol", atol)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} is out of range (valid range: {name} > 0)")
    if rtol < 1e-14:
        raise ValueError(f"rtol = {rtol!r} is out of range (valid range: rtol >= 1e-14, rounding)")
    R = np.asarray(R0, float)
    if R.shape != (3, 3) or np.max(np.abs(R @ R.T - np.eye(3))) > 1e-10:
        raise ValueError("R0 must be a 3 x 3 rotation matrix (R0 R0^T = I to 1e-10)")
    y = np.asarray(y0, float).copy()
    n = 3 + len(y)
    cuts = sorted({t0, t1, *(float(c) for c in switch_times if t0 < float(c) < t1)})
    if t_eval is None:
        t_out = None
    else:
        t_out = np.asarray(t_eval, float)
        if t_out.ndim != 1 or np.any(np.diff(t_out) < 0) or (len(t_out) and (t_out[0] < t0 or t_out[-1] > t1)):
            raise ValueError(f"t_eval must be sorted and inside t_span = {t_span!r}")
    atol_vec = np.full(n, float(atol))
    rtol_vec = np.full(n, float(rtol))
    atol_vec[:3] = atol + rtol              # the chart angle: a quantity of size 1 rad
    rtol_vec[:3] = 0.0
    nfev = 0
    K = np.zeros((P.n_rows, n))
    _S, AFULL, CL = P.S, P.A, P.CL
    # output in blocks (one per step), concatenated at the end
    steps = [t0]
    if t_out is None or (len(t_out) and t_out[0] == t0):
        out_t, out_R, out_y = [np.array([t0])], [R[None].copy()], [y[None].copy()]
    else:
        out_t, out_R, out_y = [], [], []
    i_out = 1 if t_out is not None and len(t_out) and t_out[0] == t0 else 0
    n_acc = n_rej = 0
    h_abs = None if h0 is None else float(h0)
    last = fsal = None

    for a, b in zip(cuts[:-1], cuts[1:]):
        b_f = float(np.nextafter(b, a))               # a stage at the segment's end: from inside

        def chart(row, tt, z, R_base):
            """The chart ODE's right-hand side at (t, Theta, y) around R_base, written into K[row];
            counts evaluations and keeps the last (w, v) (the FSAL stage's starts the next step).
            (:func:`expm_vec` and :func:`dexpinv_exact` inlined: this runs once per evaluation.)"""
            nonlocal nfev, last
            nfev += 1
            x, y_, zc = z[:3].tolist()
            t2 = x * x + y_ * y_ + zc * zc
            if t2 < 1e-6:
                c = 0.5 - t2 / 24.0 + t2 * t2 / 720.0
                s = 1.0 - t2 / 6.0 + t2 * t2 / 120.0
                d = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0
            else:
                th = math.sqrt(t2)
                s, c = math.sin(th) / th, (1.0 - math.cos(th)) / t2
                d = (1.0 - 0.5 * th / math.tan(0.5 * th)) / t2
            e0 = (1.0 - c * (y_ * y_ + zc * zc), c * x * y_ - s * zc, c * x * zc + s * y_)
            e1 = (c * x * y_ + s * zc, 1.0 - c * (x * x + zc * zc), c * y_ * zc - s * x)
            e2 = (c * x * zc - s * y_, c * y_ * zc + s * x, 1.0 - c * (x * x + y_ * y_))
            w, v = f(tt if tt < b_f else b_f, np.array((e0, e1, e2)) @ R_base, z[3:])
            last = (w, v)
            p_, q_, r_ = w.tolist() if isinstance(w, np.ndarray) else map(float, w)
            c1 = (y_ * r_ - zc * q_, zc * p_ - x * r_, x * q_ - y_ * p_)
            Kr = K[row]
            Kr[0] = p_ - 0.5 * c1[0] + d * (y_ * c1[2] - zc * c1[1])
            Kr[1] = q_ - 0.5 * c1[1] + d * (zc * c1[0] - x * c1[2])
            Kr[2] = r_ - 0.5 * c1[2] + d * (x * c1[1] - y_ * c1[0])
            Kr[3:] = v

        t = a
        z0 = np.zeros(n)
        z0[3:] = y
        chart(0, t, z0, R)                   # fresh at every segment start (f may jump here)
        if h_abs is None or h_abs > b - a:
            # (row 1 is scratch here: the first step overwrites it)
            h_abs = _initial_step(lambda tt, zz: (chart(1, tt, zz, R), K[1].copy())[1], t, z0,
                                  K[0].copy(), b, rtol, atol_vec, rtol_vec, P.est_order)
        while t < b:
            if n_acc + n_rej >= max_steps:
                raise RuntimeError(f"rkmk_adaptive: more than max_steps = {max_steps} steps; reached t = {float(t)!r}")
            h_abs = min(h_abs, max_step)
            min_step = 10 * abs(np.nextafter(t, np.inf) - t)
            rejected = False
            RL = R
            while True:
                if h_abs < min_step:
                    raise RuntimeError(f"rkmk_adaptive: step size {h_abs:.3g} below rounding at t = {float(t)!r}")
                t_new = t + h_abs
                if t_new >= b or b - t_new < min_step:  # step onto the segment's end
                    t_new = b
                h = t_new - t
                hA = h * AFULL
                for s in range(1, _S):
                    chart(s, t + CL[s] * h, z0 + hA[s, :s] @ K[:s], RL)
                z_new = z0 + h * (P.B @ K[:_S])
                chart(_S, t_new, z_new, RL)            # FSAL (in this step's chart)
                fsal = last
                scale = atol_vec + np.maximum(np.abs(z0), np.abs(z_new)) * rtol_vec
                err = P.error(K, h, scale, n)
                if err < 1:
                    factor = MAX_FACTOR if err == 0 else min(MAX_FACTOR, SAFETY * err ** P.exponent)
                    h_abs = h * (min(1.0, factor) if rejected else factor)
                    break
                h_abs = h * max(MIN_FACTOR, SAFETY * err ** P.exponent)
                rejected = True
                n_rej += 1
            n_acc += 1
            R_new = expm_vec(z_new[:3]) @ R
            # output inside (t, t_new]
            if t_out is not None:
                j = int(np.searchsorted(t_out, t_new, side="right"))
                if j > i_out:
                    inner = t_out[i_out:j]
                    interior = inner[inner < t_new]
                    if len(interior):
                        def extra():
                            for s in range(_S + 1, P.n_rows):
                                chart(s, t + P.CL[s] * h, z0 + hA[s, :s] @ K[:s], RL)

                        zz = P.dense(K, h, z0, z_new, (interior - t) / h, extra)
                        # many points: vectorized; a few: the scalar exponential is cheaper
                        Rz = _expm_many(zz[:, :3]) if len(zz) > 16 else np.array([expm_vec(a) for a in zz[:, :3]])
                        out_t.append(interior), out_R.append(Rz @ R), out_y.append(zz[:, 3:])
                    m = len(inner) - len(interior)             # output times that are this step's end
                    if m:
                        out_t.append(np.full(m, t_new)), out_R.append(np.broadcast_to(R_new, (m, 3, 3)))
                        out_y.append(np.broadcast_to(z_new[3:], (m, n - 3)))
                    i_out = j
            else:
                out_t.append(np.array([t_new])), out_R.append(R_new[None]), out_y.append(z_new[None, 3:])
            t, R, y = t_new, R_new, z_new[3:].copy()
            steps.append(t)
            if t < b:
                z0 = np.zeros(n)
                z0[3:] = y
                # FSAL: the new chart's field at Theta = 0 is (w, v) itself (dexp^{-1}_0 = I)
                K[0, :3], K[0, 3:] = fsal
    return AdaptiveResult(t=np.concatenate(out_t), R=np.concatenate(out_R), y=np.concatenate(out_y),
                          t_steps=np.array(steps),
                          nfev=nfev, n_accepted=n_acc, n_rejected=n_rej)
