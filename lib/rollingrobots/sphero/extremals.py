"""Extremals of the optimal control problem (22): numerical integration of (24), the exact
solution of Theorem 6.1 through the nonlinear pendulum (27)-(31), and shooting for Example 6.3.

The state is z = (phi1, phi2, x1, x2, gamma1, gamma2, p1, p2) (generated
:mod:`rollingrobots.generated.sphero_optimal`).

Exact solution (Sec. 6.4).  With H, sigma_1 = (gamma1 + gamma2)/2, p = |p|(cos delta, sin delta)
and a = r rho |p| / h conserved, the angle theta of (27) is a "deformed" pendulum: vartheta of
(30), tan(vartheta/2) = tan(theta/2) / kappa with kappa^2 = (a - 2(sqrt H - sigma_1)) /
(a + 2(sqrt H + sigma_1)), satisfies (31), vartheta'^2 = 2(E + A cos vartheta).  Then

* E < A: vartheta **oscillates** (libration): sin(vartheta/2) = k sn(sqrt(A) t + s0 | k^2),
  k^2 = (E + A)/(2A);
* E > A: vartheta **rotates**: vartheta/2 = am(sqrt((E + A)/2) t + s0 | m), m = 2A/(E + A).

(The paper writes one formula, for "A < E ... oscillatory"; see the errata.)  phi and x
follow by quadrature of explicit functions of t (Gauss--Legendre panels).
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy import special
from scipy.integrate import solve_ivp
from scipy.optimize import root

from rollingrobots.generated import sphero_optimal as gopt
from rollingrobots.perturb import perturb_guess
from rollingrobots.progress import progress as _bar
from rollingrobots.sphero.model import SpheroParameters

__all__ = ["integrate_extremal", "first_integrals", "pendulum_constants", "exact_extremal", "shoot",
           "find_extremals", "HypothesisError"]


class HypothesisError(ValueError):
    """The hypothesis a - 2(sqrt H - sigma_1) > 0 of Theorem 6.1 fails (or the motion is separatrix)."""


def _z(z0) -> np.ndarray:
    z = np.asarray(z0, dtype=float)
    if z.shape != (8,) or not np.all(np.isfinite(z)):
        raise ValueError(f"z0 must be 8 finite numbers (phi1, phi2, x1, x2, gamma1, gamma2, p1, p2); got {z0!r}")
    return z


def _field_sx(pa):
    """:func:`rollingrobots.sphero.conjugate.full_field` in CasADi symbols (the same closed forms
    as its ``_connections``), for :func:`rollingrobots.second_order_compiled.compile_system` and for the
    compiled flow of (24) here.  It lives here, below the conjugate-point module, so that the flow
    of the extremals needs nothing of the second-order layer above it."""
    import casadi as ca

    r, rho, h, w, I_s, J = (float(v) for v in pa)
    k, kR, j = rho / (2.0 * h), r * rho / (2.0 * h), J * rho / (2.0 * w * (I_s + J))
    c = I_s * rho / (2.0 * w * (I_s + J))

    def field(R, q, P):
        mu, gam, pp = P[:3], P[3:5], P[5:7]
        psi = c * (q[0] - q[1])
        cs, sn = ca.cos(psi), ca.sin(psi)
        Aso = ca.vertcat(ca.horzcat(k * cs, k * cs), ca.horzcat(k * sn, k * sn), ca.horzcat(j, -j))
        AR = ca.vertcat(ca.horzcat(kR * sn, kR * sn), ca.horzcat(-kR * cs, -kR * cs))
        dso = ca.vertcat(ca.horzcat(-k * sn, -k * sn), ca.horzcat(k * cs, k * cs), ca.horzcat(0, 0))
        dR = ca.vertcat(ca.horzcat(kR * cs, kR * cs), ca.horzcat(kR * sn, kR * sn))
        b = gam - AR.T @ pp - Aso.T @ mu
        om = -Aso @ b
        gd = [ca.dot(b, s_ * (dR.T @ pp + dso.T @ mu)) for s_ in (c, -c)]
        return om, ca.vertcat(b, -AR @ b), ca.vertcat(ca.cross(om, mu), gd[0], gd[1], 0.0, 0.0)
    return field


@lru_cache(maxsize=8)
def _compiled_rhs(pa: tuple):
    """(24) as one compiled CasADi call: the closed form of
    :func:`rollingrobots.sphero.conjugate.full_field` at mu = 0 (the attitude's costate, zero
    along every extremal of (22)), which ``tests/test_ohsawa_optimal.py`` checks against the
    generated ``canonical_rhs``.  CasADi's buffer interface reads and writes two arrays in place:
    ~5 us a call against ~300 us for the generated NumPy function on one point."""
    import casadi as ca

    z = ca.SX.sym("z", 8)
    _, qd, Pd = _field_sx(pa)(None, z[:4], ca.vertcat(ca.SX.zeros(3), z[4:]))
    fn = ca.Function("canonical_rhs", [z], [ca.vertcat(qd, Pd[3:])])
    arg, res = np.zeros(8), np.zeros(8)
    buf, evaluate = fn.buffer()
    buf.set_arg(0, memoryview(arg))
    buf.set_res(0, memoryview(res))

    def rhs(_, y):
        arg[:] = y
        evaluate()
        return res.copy()
    rhs.keep = (fn, buf)            # the buffer refers to the function: keep both alive
    return rhs


def integrate_extremal(params: SpheroParameters, z0, t, *, rtol: float = 1e-12, atol: float = 1e-13):
    """Integrate the canonical equations (24) with DOP853 (the compiled closed form of
    ``_compiled_rhs``, equal to the generated ``canonical_rhs``); returns z(t) (N, 8)."""
    z0 = _z(z0)
    t = np.asarray(t, float)
    rhs = _compiled_rhs(tuple(float(v) for v in params.as_array()))
    sol = solve_ivp(rhs, (t[0], t[-1]), z0, method="DOP853", t_eval=t, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"integration of (24) failed at t = {sol.t[-1]:.6g}: {sol.message}")
    return sol.y.T


def first_integrals(params: SpheroParameters, z) -> dict:
    """F1 = H, F2 = gamma1 + gamma2, F3 = p1, F4 = p2 along z (..., 8)."""
    z = np.asarray(z, float)
    return {"H": gopt.hamiltonian(z, params.as_array()), "F2": z[..., 4] + z[..., 5],
            "p1": z[..., 6], "p2": z[..., 7]}


def pendulum_constants(params: SpheroParameters, z0) -> dict:
    """The conserved quantities and initial angles of Sec. 6.4 for the extremal through z0."""
    z0 = _z(z0)
    p = params.as_array()
    u = gopt.optimal_control(z0, p)
    H = float(gopt.hamiltonian(z0, p))
    if H <= 0:
        raise HypothesisError(f"H = {H} <= 0: the wheels do not move, there is no pendulum")
    sH = np.sqrt(H)
    sigma1 = 0.5 * (z0[4] + z0[5])
    pnorm = float(np.hypot(z0[6], z0[7]))
    delta = float(np.arctan2(z0[7], z0[6]))
    a = params.r * params.rho * pnorm / params.h
    c = params.c
    lower = a - 2 * (sH - sigma1)
    upper = a + 2 * (sH + sigma1)
    if not lower > 0:
        raise HypothesisError(f"hypothesis of Theorem 6.1 fails: a - 2(sqrt H - sigma_1) = {lower:.6g} <= 0 "
                              f"(a = {a:.6g}, sqrt H = {sH:.6g}, sigma_1 = {sigma1:.6g}); the change of variable "
                              "(30) is not defined")
    kappa = np.sqrt(lower / upper)
    theta0 = float(np.arctan2(u[0] - u[1], u[0] + u[1]))                  # (27)
    phi2_0 = z0[0] - z0[1]
    theta_dot0 = c * a * np.cos(c * phi2_0 - delta)                          # (29a)
    vartheta0 = 2 * np.arctan2(np.sin(theta0 / 2), kappa * np.cos(theta0 / 2))   # (30)
    dvt_dth = kappa / (kappa**2 * np.cos(theta0 / 2) ** 2 + np.sin(theta0 / 2) ** 2)
    vartheta_dot0 = theta_dot0 * dvt_dth
    E = c**2 / 2 * (a**2 + 4 * (H - sigma1**2))
    A = 2 * c**2 * a * sH
    return {"H": H, "sigma1": sigma1, "p_norm": pnorm, "delta": delta, "a": a, "kappa": float(kappa),
            "theta0": theta0, "vartheta0": float(vartheta0), "vartheta_dot0": float(vartheta_dot0),
            "E": float(E), "A": float(A), "case": "oscillating" if E < A else "rotating",
            "hypothesis": float(lower)}


def _vartheta(k: dict, t: np.ndarray):
    """vartheta(t), vartheta'(t) from the Jacobi elliptic solution of (31)."""
    E, A, v0, vd0 = k["E"], k["A"], k["vartheta0"], k["vartheta_dot0"]
    if abs(E - A) <= 1e-12 * max(E, A):
        raise HypothesisError(f"E = {E} equals A = {A}: separatrix motion, not covered by the elliptic formulas")
    if E < A:   # libration
        m = (E + A) / (2 * A)
        kk = np.sqrt(m)
        w = np.sqrt(A)
        arg = np.clip(np.sin(v0 / 2) / kk, -1.0, 1.0)
        s0 = special.ellipkinc(np.arcsin(arg), m)
        if vd0 < 0:
            s0 = 2 * special.ellipk(m) - s0
        sn, cn, dn, _ = special.ellipj(w * t + s0, m)
        return 2 * np.arcsin(kk * sn), 2 * kk * w * cn
    m = 2 * A / (E + A)   # rotation
    w = np.sqrt((E + A) / 2)
    sign = 1.0 if vd0 >= 0 else -1.0
    s0 = special.ellipkinc(v0 / 2, m)
    sn, cn, dn, ph = special.ellipj(sign * w * t + s0, m)
    return 2 * ph, 2 * sign * w * dn


def _theta_of_vartheta(vt, vtd, kappa):
    """Inverse of (30), continuous across vartheta = +-pi (theta/2 = atan(kappa tan(vt/2)) + pi round(vt/(2 pi)))."""
    y = vt / 2
    th = 2 * (np.arctan(kappa * np.tan(y)) + np.pi * np.round(y / np.pi))
    dth = kappa / (np.cos(y) ** 2 + kappa**2 * np.sin(y) ** 2)
    return th, vtd * dth


@lru_cache(maxsize=4)
def _leggauss(order: int):
    """Gauss--Legendre nodes and weights (``leggauss``, an eigenvalue problem: computed once)."""
    x, wts = np.polynomial.legendre.leggauss(order)
    x.flags.writeable = wts.flags.writeable = False
    return x, wts


def _gauss_cumulative(f, t: np.ndarray, order: int = 12) -> np.ndarray:
    """int_{t0}^{t_j} f for every grid point, Gauss--Legendre of ``order`` on each panel [t_j, t_{j+1}]."""
    x, wts = _leggauss(order)
    a, b = t[:-1], t[1:]
    nodes = (a[:, None] + b[:, None]) / 2 + (b - a)[:, None] / 2 * x[None, :]
    vals = f(nodes)                                  # (panels, order, ...)
    panel = np.tensordot(wts, np.moveaxis(vals, 1, 0), axes=(0, 0)) * ((b - a) / 2).reshape((-1,) + (1,) * (vals.ndim - 2))
    return np.concatenate([np.zeros((1,) + vals.shape[2:]), np.cumsum(panel, axis=0)])


def exact_extremal(params: SpheroParameters, z0, t) -> dict:
    """Theorem 6.1: phi(t), x(t) (and theta, vartheta) of the extremal through z0, by the pendulum.

    Raises :class:`HypothesisError` when a - 2(sqrt H - sigma_1) <= 0 (the change of variable
    (30) does not exist) or on the separatrix E = A.

    >>> P = SpheroParameters.paper()
    >>> z0 = [0, 0, 0, 0, 3.4631181148, 25.9715163905, -66.0330390984, -66.0330390984]
    >>> sol = exact_extremal(P, z0, np.linspace(0.0, 10.0, 401))    # Example 6.3
    >>> np.round(sol["x"][-1], 6).tolist(), np.round(sol["phi"][-1] / np.pi, 6).tolist()
    ([1.0, 1.0], [10.0, 10.0])
    """
    return _exact(params, z0, t, grid_angles=True)


def _exact(params: SpheroParameters, z0, t, grid_angles: bool) -> dict:
    """:func:`exact_extremal`; ``grid_angles=False`` leaves out theta, vartheta on the grid
    (the multistart needs only phi(T), x(T): the same quadrature, one elliptic call less)."""
    z0 = _z(z0)
    t = np.asarray(t, float)
    if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0) or t[0] != 0:
        raise ValueError("t must be an increasing 1-D grid starting at 0")
    k = pendulum_constants(params, z0)
    sH, c, a, delta, sigma1 = np.sqrt(k["H"]), params.c, k["a"], k["delta"], k["sigma1"]

    def angles(tt):
        vt, vtd = _vartheta(k, tt)
        return _theta_of_vartheta(vt, vtd, k["kappa"]) + (vt,)

    def rates(tt):
        th, thd, _ = angles(tt)
        cos_th = np.cos(th)                            # once: (29b) and (28) both need it
        # (29): sin(c phi2 - delta), cos(c phi2 - delta) in closed form, hence psi = c phi2
        s_ = -2 * (sH * cos_th - sigma1) / a
        c_ = thd / (c * a)
        sin_psi = s_ * np.cos(delta) + c_ * np.sin(delta)
        cos_psi = c_ * np.cos(delta) - s_ * np.sin(delta)
        phid1 = 2 * sH * cos_th                        # (28), = u1 + u2
        phid2 = 2 * sH * np.sin(th)
        kx = params.r * params.rho / (2 * params.h) * phid1
        return np.stack([phid1, phid2, -kx * sin_psi, kx * cos_psi], axis=-1)

    integ = _gauss_cumulative(rates, t)
    phi_cap = np.array([z0[0] + z0[1], z0[0] - z0[1]]) + integ[:, :2]
    phi = np.stack([(phi_cap[:, 0] + phi_cap[:, 1]) / 2, (phi_cap[:, 0] - phi_cap[:, 1]) / 2], axis=1)
    x = z0[2:4] + integ[:, 2:]
    if not grid_angles:
        return {"t": t, "phi": phi, "x": x, "constants": k}
    th, thd, vt = angles(t)
    return {"t": t, "phi": phi, "x": x, "theta": th, "vartheta": vt, "constants": k}


def shoot(params: SpheroParameters, guess, *, T: float = 10.0, x_T=(1.0, 1.0), phi_T=(10 * np.pi, 10 * np.pi),
          x_0=(0.0, 0.0), phi_0=(0.0, 0.0), tol: float = 1e-9, rtol: float = 1e-12) -> dict:
    """Solve the two-point boundary-value problem of (22) by shooting on (gamma(0), p).

    The flow is the numerical integration of (24) (DOP853, ``rtol``), not the closed form,
    so that the exact solution can be checked against it; Newton is MINPACK's hybrid method
    with finite-difference Jacobians (steps ~1e-5, well above the integration error).
    Raises ``RuntimeError`` with the residual if it does not converge to ``tol``.
    """
    target = np.array([*phi_T, *x_T], float)
    base = np.array([*phi_0, *x_0], float)
    if not (np.isfinite(T) and T > 0):
        raise ValueError(f"T = {T!r} is out of range (valid range: T > 0)")

    def residual(unk):
        z = integrate_extremal(params, np.concatenate([base, unk]), [0.0, T], rtol=rtol, atol=rtol)
        return z[-1, :4] - target

    res = root(residual, perturb_guess(np.asarray(guess, float), "extremals.shoot"), method="hybr",
               options={"xtol": 1e-13, "eps": 1e-10})
    err = float(np.max(np.abs(res.fun)))
    if not (res.success and err < tol):
        raise RuntimeError(f"shooting did not converge from {np.asarray(guess).tolist()}: residual {err:.3g} "
                           f"(tolerance {tol:g}); {res.message}")
    z0 = np.concatenate([base, res.x])
    H = float(gopt.hamiltonian(z0, params.as_array()))
    return {"z0": z0, "gamma0": res.x[:2], "p": res.x[2:], "H": H, "cost": H * T, "residual": err}


def _endpoint_exact(params, unk, T, base):
    z0 = np.concatenate([base, unk])
    sol = _exact(params, z0, np.linspace(0.0, T, 401), grid_angles=False)
    return np.concatenate([sol["phi"][-1], sol["x"][-1]])


def find_extremals(params: SpheroParameters, *, n_starts: int = 60, seed: int = 0, T: float = 10.0,
                   x_T=(1.0, 1.0), phi_T=(10 * np.pi, 10 * np.pi), extra_guesses=(), progress=None) -> list[dict]:
    """Many-start search for the extremals of Example 6.3; distinct ones, cheapest first.

    Each start is first converged with the *closed-form* flow of Theorem 6.1 (milliseconds
    per evaluation), then polished and certified by :func:`shoot`, whose flow is the
    numerical integration of (24).  Random guesses: gamma(0) near the mean wheel rate
    phi_T / T, p ~ N(0, 15^2) per component; ``extra_guesses`` (e.g. from the direct
    transcription) are tried first.  Two extremals are the same when their (gamma(0), p)
    agree to 1e-6.
    """
    rng = np.random.default_rng(seed)
    base = np.zeros(4)
    target = np.array([*phi_T, *x_T], float)
    mean_rate = np.asarray(phi_T, float) / T
    guesses = [np.asarray(g, float) for g in extra_guesses]
    guesses += [np.concatenate([mean_rate + rng.normal(0, 3, 2), rng.normal(0, 15, 2)]) for _ in range(n_starts)]
    found: list[dict] = []
    bar = _bar(total=len(guesses), desc="multistart shooting", unit="start")
    for k, g in enumerate(guesses):
        def F(u):
            try:
                return _endpoint_exact(params, u, T, base) - target
            except HypothesisError:
                return np.full(4, 1e3)
        r = root(F, perturb_guess(g, "extremals.find_extremals"), method="hybr")
        if r.success and np.max(np.abs(r.fun)) < 1e-8:
            if not any(np.max(np.abs(r.x - f["z0"][4:])) < 1e-5 for f in found):
                try:
                    sol = shoot(params, r.x, T=T, x_T=x_T, phi_T=phi_T)
                except RuntimeError:
                    sol = None
                if sol is not None and not any(np.max(np.abs(sol["z0"] - f["z0"])) < 1e-6 for f in found):
                    sol["constants"] = pendulum_constants(params, sol["z0"])
                    found.append(sol)
        if progress:
            progress(k + 1, len(guesses), len(found))
        bar.update(1)
        bar.set_postfix(found=len(found), refresh=False)
    bar.close()
    return sorted(found, key=lambda s: s["cost"])


def _direct_endpoint(U, N: int, dt: float, c: float, K: float) -> np.ndarray:
    """x(T) of the direct transcription: piecewise-constant (u1, u2) = (U[:N], U[N:]) on N intervals.

    On an interval the heading psi = c (phi1 - phi2) is linear in t, so x' = K (u1 + u2)
    (-sin psi, cos psi) (Ohsawa (15)) integrates in closed form.
    """
    u1, u2 = U[:N], U[N:]
    om = c * (u1 - u2)
    psi0 = np.concatenate([[0.0], np.cumsum(om * dt)])[:-1]
    small = np.abs(om) < 1e-9
    oms = np.where(small, 1.0, om)
    I1 = np.where(small, -np.sin(psi0) * dt, (np.cos(psi0 + om * dt) - np.cos(psi0)) / oms)
    I2 = np.where(small, np.cos(psi0) * dt, (np.sin(psi0 + om * dt) - np.sin(psi0)) / oms)
    return K * np.array([np.sum((u1 + u2) * I1), np.sum((u1 + u2) * I2)])


def _direct_endpoint_jacobian(U, N: int, dt: float, c: float, K: float) -> np.ndarray:
    """d x(T) / dU (2 x 2N) of :func:`_direct_endpoint`, by the chain rule through its closed form.

    With s = u1 + u2, om = c (u1 - u2), psi0_i = dt sum_{j<i} om_j and
    I_i = int_0^dt (-sin, cos)(psi0_i + om_i tau) dtau:  dI_i/dpsi0_i = (-I2_i, I1_i) and
    dI_i/dom_i = -int_0^dt tau (cos, sin)(psi0_i + om_i tau) dtau, whose closed form
    (-(dt sin psi1 + I1)/om, (dt cos psi1 - I2)/om) cancels for small om dt; there (below 1e-4)
    its Taylor series to om^2 is used (remainder (om dt)^3 / 15 relative, < 1e-13).
    x = K sum_i s_i I_i, so dx/du1_m = K (I_m + c s_m dI_m/dom_m + c dt sum_{i>m} s_i dI_i/dpsi0_i)
    and dx/du2_m the same with -c.  Replaces SLSQP's forward differences (2N + 1 evaluations a
    Jacobian, each with a relative error ~1e-8).
    """
    u1, u2 = U[:N], U[N:]
    s = u1 + u2
    om = c * (u1 - u2)
    psi0 = np.concatenate([[0.0], np.cumsum(om * dt)])[:-1]
    psi1 = psi0 + om * dt
    small = np.abs(om) < 1e-9
    oms = np.where(small, 1.0, om)
    I1 = np.where(small, -np.sin(psi0) * dt, (np.cos(psi1) - np.cos(psi0)) / oms)
    I2 = np.where(small, np.cos(psi0) * dt, (np.sin(psi1) - np.sin(psi0)) / oms)
    series = np.abs(om * dt) < 1e-4
    c0, s0 = np.cos(psi0), np.sin(psi0)
    # int_0^dt tau cos(psi0 + om tau) and int_0^dt tau sin(psi0 + om tau), to om^2
    tc = c0 * dt**2 / 2 - om * s0 * dt**3 / 3 - om**2 * c0 * dt**4 / 8
    ts = s0 * dt**2 / 2 + om * c0 * dt**3 / 3 - om**2 * s0 * dt**4 / 8
    dI1_dom = np.where(series, -tc, -(dt * np.sin(psi1) + I1) / np.where(series, 1.0, om))
    dI2_dom = np.where(series, -ts, (dt * np.cos(psi1) - I2) / np.where(series, 1.0, om))
    G = np.stack([s * -I2, s * I1])                       # s_i dI_i/dpsi0_i, (2, N)
    tail = np.cumsum(G[:, ::-1], axis=1)[:, ::-1] - G     # sum over i > m
    I = np.stack([I1, I2])
    dom = c * s * np.stack([dI1_dom, dI2_dom])
    return K * np.concatenate([I + dom + c * dt * tail, I - dom - c * dt * tail], axis=1)


def direct_transcription(params: SpheroParameters, *, N: int = 40, T: float = 10.0, x_T=(1.0, 1.0),
                         phi_T=(10 * np.pi, 10 * np.pi), n_starts: int = 4, seed: int = 0) -> dict:
    """Piecewise-constant controls on N intervals, exact dynamics per interval, SLSQP (the seeding step).

    On an interval with constant u the heading psi is linear in t, so x(T) is a sum of
    closed-form integrals; the wheel constraints are linear.  SLSQP gets both constraints'
    Jacobians exactly (``_direct_endpoint_jacobian``, and the wheels' constant one),
    not by forward differences.  Returns the cheapest local
    optimum found (``u`` (N, 2), ``cost``) and a costate guess (gamma(0), p) fitted to it:
    along an extremal u1 + u2 = 2 sigma_1 - (r rho / h)(p1 sin psi - p2 cos psi) and
    gamma1(0) - gamma2(0) = u1(0) - u2(0) (Sec. 6.2).
    """
    from scipy.optimize import minimize

    c, K = params.c, params.r * params.rho / (2 * params.h)
    dt = T / N

    wheels = np.kron(np.eye(2), np.full((1, N), dt))       # the linear wheel constraints' Jacobian
    cons = [{"type": "eq", "fun": lambda U: np.array([U[:N].sum() * dt - phi_T[0], U[N:].sum() * dt - phi_T[1]]),
             "jac": lambda U: wheels},
            {"type": "eq", "fun": lambda U: _direct_endpoint(U, N, dt, c, K) - np.asarray(x_T, float),
             "jac": lambda U: _direct_endpoint_jacobian(U, N, dt, c, K)}]
    rng = np.random.default_rng(seed)
    best = None
    for _ in range(n_starts):
        U0 = np.concatenate([np.full(N, phi_T[0] / T), np.full(N, phi_T[1] / T)]) + rng.normal(0, 20, 2 * N)
        U0 = perturb_guess(U0, "extremals.direct_transcription")
        res = minimize(lambda U: 0.5 * dt * np.sum(U**2), U0, jac=lambda U: dt * U, constraints=cons,
                       method="SLSQP", options={"maxiter": 500, "ftol": 1e-12})
        viol = max(np.max(np.abs(cf["fun"](res.x))) for cf in cons)
        if res.success and viol < 1e-8 and (best is None or res.fun < best.fun):
            best = res
    if best is None:
        raise RuntimeError(f"direct transcription found no feasible optimum in {n_starts} starts")
    U = best.x.reshape(2, N).T
    tm = (np.arange(N) + 0.5) * dt
    phi_mid = np.cumsum(U, axis=0) * dt - U * dt / 2
    psi = c * (phi_mid[:, 0] - phi_mid[:, 1])
    M = np.column_stack([np.full(N, 2.0), -2 * K * np.sin(psi), 2 * K * np.cos(psi)])
    sol, *_ = np.linalg.lstsq(M, U[:, 0] + U[:, 1], rcond=None)
    sigma1, p1, p2 = sol
    sigma2 = (U[0, 0] - U[0, 1]) / 2
    return {"u": U, "t_mid": tm, "cost": float(best.fun), "N": N,
            "costate_guess": np.array([sigma1 + sigma2, sigma1 - sigma2, p1, p2])}
