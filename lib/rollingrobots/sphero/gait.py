"""The Sphero's cheapest loops: minimum-effort control of the full state, attitude included.

Numerical driver of :mod:`rollingrobots.sphero.gait_derivation` (generated
:mod:`rollingrobots.generated.sphero_gait`).  The extremals solve the reduced system
y' = g(y) on R^11, y = (phi, x, gamma, mu, p), with the attitude reconstructed by
R' = hat(omega*(y)) R; both are integrated by the book's Lie-group integrator
(:func:`rollingrobots.liegroup.rkmk4`, a batch of segments at once).

* :func:`validate_target` -- T > 0, R_target a rotation, x_target finite (clear errors);
* :func:`flow` -- one segment or a batch, with the variational equations
  S_y' = (dg/dy) S_y, S_eta' = hat(omega*) S_eta + (d omega*/dy) S_y (eta: the left perturbation
  of the segment's attitude transport);
* :func:`solve_indirect` -- multiple shooting on M segments (unknowns: gamma(0), mu(0), p and
  (phi, x, gamma, mu) at the interior nodes; the attitude is not a node unknown, R(T) is the
  product of the segments' transports), scaled trust-region least squares (SciPy, x_scale from
  the Jacobian), Newton homotopy (continuation in the target and the gaps) when the warm start
  is too far;
* :func:`solve_direct` -- trapezoidal collocation with IPOPT (:mod:`rollingrobots.direct`), the
  attitude as a unit quaternion (a global chart of SO(3), double cover, polynomial kinematics;
  the end condition "vector part of q_target^* q(T) = 0" is blind to the sign), and the costate
  estimate from its multipliers (mu_i = 1/2 lambda_q . (e_i q));
* :func:`multistart` -- random closed Fourier loops as cold guesses, each direct -> indirect.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import least_squares

from rollingrobots import so3
from rollingrobots.generated import sphero_gait as gg
from rollingrobots.liegroup import rkmk4
from rollingrobots.perturb import perturb_guess
from rollingrobots.sphero.model import SpheroParameters

__all__ = ["validate_target", "flow", "solve_indirect", "solve_direct", "multistart", "left_jacobian_inv",
           "ShootingError", "resample"]

NY = 11


class ShootingError(RuntimeError):
    """Multiple shooting did not converge; the message carries the residual."""


def validate_target(R_target, x_target, T, phi_T=(0.0, 0.0)):
    """(R_target (3, 3) or None, x_target (2), T, phi_T (2)) checked; ``ValueError`` naming the bad value.

    >>> validate_target(np.eye(3), [1, 0], -1.0)
    Traceback (most recent call last):
    ...
    ValueError: T = -1.0 is out of range (valid range: finite T > 0)
    >>> validate_target(2 * np.eye(3), [1, 0], 1.0)[0] is None  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: R_target is not a rotation (valid: R^T R = I within 1e-8 ...); ... det R = 8
    """
    if isinstance(T, bool) or not isinstance(T, (int, float, np.floating, np.integer)) or not math.isfinite(T) \
            or T <= 0:
        raise ValueError(f"T = {T!r} is out of range (valid range: finite T > 0)")
    x_target = np.asarray(x_target, float)
    if x_target.shape != (2,) or not np.all(np.isfinite(x_target)):
        raise ValueError(f"x_target = {x_target.tolist()!r} is out of range (valid: 2 finite numbers)")
    phi_T = np.asarray(phi_T, float)
    if phi_T.shape != (2,) or not np.all(np.isfinite(phi_T)):
        raise ValueError(f"phi_T = {phi_T.tolist()!r} is out of range (valid: 2 finite numbers)")
    if R_target is not None:
        R_target = np.asarray(R_target, float)
        if R_target.shape != (3, 3) or not np.all(np.isfinite(R_target)):
            raise ValueError(f"R_target must be a finite 3x3 matrix; got shape {R_target.shape}")
        orth = float(np.max(np.abs(R_target.T @ R_target - np.eye(3))))
        det = float(np.linalg.det(R_target))
        if orth > 1e-8 or det <= 0:
            raise ValueError(f"R_target is not a rotation (valid: R^T R = I within 1e-8 and det R = +1); "
                             f"|R^T R - I| = {orth:.3g}, det R = {det:.3g}")
    return R_target, x_target, float(T), phi_T


def left_jacobian_inv(a):
    """J_l^{-1}(a): log(exp(eps) exp(a)) = a + J_l^{-1}(a) eps + O(eps^2) on SO(3).

    >>> a = np.array([0.3, -0.2, 0.5]); e = 1e-7 * np.array([1.0, 2.0, -1.0])
    >>> lhs = so3.logm_so3(so3.expm_so3(e) @ so3.expm_so3(a)) - a
    >>> bool(np.allclose(lhs, left_jacobian_inv(a) @ e, atol=1e-13))
    True
    """
    a = np.asarray(a, float)
    th = float(np.linalg.norm(a))
    K = so3.hat(a)
    if th < 1e-6:
        coef = 1.0 / 12.0
    else:
        coef = 1.0 / th**2 - (1 + math.cos(th)) / (2 * th * math.sin(th))
    return np.eye(3) - 0.5 * K + coef * (K @ K)


def flow(params: SpheroParameters, y0, duration: float, n_steps: int, *, sensitivity: bool = False):
    """Integrate y' = g(y), Q' = hat(omega*(y)) Q, Q(0) = I by RKMK4 for a batch y0 (B, 11).

    Returns ``t`` (n+1), ``y`` (n+1, B, 11), ``Q`` (n+1, B, 3, 3) and, with ``sensitivity``,
    ``Sy`` (B, 11, 11) = dy(end)/dy0 and ``Seta`` (B, 3, 11): the left perturbation of Q(end).
    """
    p = params.as_array()
    y0 = np.atleast_2d(np.asarray(y0, float))
    B = y0.shape[0]
    if sensitivity:
        Y0 = np.concatenate([y0, np.tile(np.eye(NY).ravel(), (B, 1)), np.zeros((B, 3 * NY))], axis=1)
    else:
        Y0 = y0

    def f(t, Q, Yb):
        y = Yb[:, :NY]
        om = gg.gait_angular_velocity(y, p)
        g = gg.gait_rhs(y, p)
        if not sensitivity:
            return om, g
        Sy = Yb[:, NY:NY + NY * NY].reshape(B, NY, NY)
        Se = Yb[:, NY + NY * NY:].reshape(B, 3, NY)
        dSy = gg.gait_jacobian(y, p) @ Sy
        dSe = so3.hat_rows(om) @ Se + gg.gait_angular_velocity_jacobian(y, p) @ Sy   # unchecked hat
        return om, np.concatenate([g, dSy.reshape(B, -1), dSe.reshape(B, -1)], axis=1)

    Q0 = np.broadcast_to(np.eye(3), (B, 3, 3)).copy()
    t, Q, Yall = rkmk4(f, (0.0, duration), Q0, Y0, n_steps)
    out = {"t": t, "y": Yall[:, :, :NY], "Q": Q}
    if sensitivity:
        out["Sy"] = Yall[-1, :, NY:NY + NY * NY].reshape(B, NY, NY)
        out["Seta"] = Yall[-1, :, NY + NY * NY:].reshape(B, 3, NY)
    return out


class _Problem:
    """Unknowns z = (gamma0, mu0, p, (phi, x, gamma, mu) at nodes 1..M-1) and the residual."""

    def __init__(self, params, R_target, x_target, T, phi_T, M, steps_per_segment):
        self.params, self.R_target, self.x_target, self.T, self.phi_T = params, R_target, x_target, T, phi_T
        self.M, self.n = int(M), int(steps_per_segment)
        self.nz = 7 + 9 * (self.M - 1)

    def starts(self, z):
        M = self.M
        y = np.zeros((M, NY))
        y[0, 4:9] = z[0:5]
        y[:, 9:11] = z[5:7]
        if M > 1:
            y[1:, 0:9] = z[7:].reshape(M - 1, 9)
        return y

    def _columns(self, j):
        """Indices in z of the start y (11) of segment j (-1: a fixed zero entry)."""
        cols = -np.ones(NY, int)
        if j == 0:
            cols[4:9] = np.arange(0, 5)
        else:
            cols[0:9] = 7 + 9 * (j - 1) + np.arange(9)
        cols[9:11] = [5, 6]
        return cols

    def evaluate(self, z, jac=True):
        """(F, dF/dz or None, info); the last evaluation with the Jacobian is cached (SciPy asks for
        the residual and then the Jacobian at the same point)."""
        key = np.asarray(z, float).tobytes()
        cached = getattr(self, "_cache", None)
        if cached is not None and cached[0] == key:
            return cached[1]
        out = self._evaluate(np.asarray(z, float), jac)
        if jac:
            self._cache = (key, out)
        return out

    def _evaluate(self, z, jac):
        M = self.M
        with np.errstate(all="ignore"):
            fl = flow(self.params, self.starts(z), self.T / M, self.n, sensitivity=jac)
        yend, Qend = fl["y"][-1], fl["Q"][-1]
        if not (np.all(np.isfinite(yend)) and np.all(np.isfinite(Qend))
                and (not jac or np.all(np.isfinite(fl["Sy"])) and np.all(np.isfinite(fl["Seta"])))):
            n = 9 * (M - 1) + 7         # the flow blew up: an infinite residual, no Jacobian
            return np.full(n, np.inf), (np.full((n, self.nz), np.nan) if jac else None), {"R_T": None}
        res = []
        for j in range(1, M):
            res.append(yend[j - 1, :9] - z[7 + 9 * (j - 1): 7 + 9 * j])
        R = np.eye(3)
        for j in range(M):
            R = Qend[j] @ R
        last = yend[-1]
        res.append(last[0:2] - self.phi_T)
        if self.R_target is None:
            a = None
            res.append(last[6:9])                                   # transversality mu(T) = 0
        else:
            a = so3.logm_so3(self.R_target.T @ R)
            res.append(a)
        res.append(last[2:4] - self.x_target)
        F = np.concatenate(res)
        if not jac:
            return F, None, {"R_T": R, "y_end": last}
        Jm = np.zeros((F.size, self.nz))

        def put(rows, j, S):            # S: (len(rows), 11) derivative w.r.t. start of segment j
            cols = self._columns(j)
            keep = cols >= 0
            np.add.at(Jm, (np.asarray(rows)[:, None], cols[keep][None, :]), S[:, keep])

        for j in range(1, M):
            rows = np.arange(9 * (j - 1), 9 * j)
            put(rows, j - 1, fl["Sy"][j - 1][:9])
            Jm[rows, 7 + 9 * (j - 1) + np.arange(9)] -= 1.0
        r0 = 9 * (M - 1)
        put(np.arange(r0, r0 + 2), M - 1, fl["Sy"][-1][0:2])
        if a is None:
            put(np.arange(r0 + 2, r0 + 5), M - 1, fl["Sy"][-1][6:9])
        else:
            Jl = left_jacobian_inv(a) @ self.R_target.T
            P = np.eye(3)
            for j in range(M - 1, -1, -1):          # P_j = Q_{M-1} ... Q_{j+1}
                put(np.arange(r0 + 2, r0 + 5), j, Jl @ P @ fl["Seta"][j])
                P = P @ Qend[j]
        put(np.arange(r0 + 5, r0 + 7), M - 1, fl["Sy"][-1][2:4])
        return F, Jm, {"R_T": R, "y_end": last}


def _newton(prob: _Problem, z, shift, tol: float, max_iter: int = 25):
    """Damped Newton on F(z) - shift = 0 with rows and columns of the Jacobian equilibrated
    (the unknowns range from wheel angles ~1 to costates ~1e3) and a backtracking line search on
    |F|; returns (z, max |F - shift|)."""
    z = np.array(z, float)
    F, J, _ = prob.evaluate(z)
    F = F - shift
    if not np.all(np.isfinite(F)):
        return z, float("inf")
    for _ in range(max_iter):
        err = float(np.max(np.abs(F)))
        if err < tol:
            break
        dr = 1.0 / np.maximum(np.linalg.norm(J, axis=1), 1e-300)
        Js = J * dr[:, None]
        dc = 1.0 / np.maximum(np.linalg.norm(Js, axis=0), 1e-300)
        w = np.linalg.lstsq(Js * dc[None, :], -dr * F, rcond=1e-15)[0]
        dz = dc * w
        lam, norm0 = 1.0, np.linalg.norm(F)
        for _ in range(12):
            Ft = prob.evaluate(z + lam * dz, jac=False)[0] - shift
            if np.all(np.isfinite(Ft)) and np.linalg.norm(Ft) < (1 - 1e-4 * lam) * norm0:
                break
            lam /= 2
        else:
            return z, err
        z = z + lam * dz
        F, J, _ = prob.evaluate(z)
        F = F - shift
    return z, float(np.max(np.abs(F)))


def _single_shooting_jacobian(prob: _Problem, z):
    """d(end conditions)/d(gamma0, mu0, p) of single shooting at the extremal through z (7 x 7)."""
    one = _Problem(prob.params, prob.R_target, prob.x_target, prob.T, prob.phi_T, 1, prob.n * prob.M)
    _, J, _ = one.evaluate(z[:7])
    return J


def solve_indirect(params: SpheroParameters, R_target, x_target, T, guess, *, phi_T=(0.0, 0.0), M: int = 8,
                   steps_per_segment: int = 60, tol: float = 1e-9, continuation_steps: int = 4,
                   max_halvings: int = 5, conditioning: bool = True) -> dict:
    """Multiple shooting for the full-state problem; ``guess`` is z (or just gamma0, mu0, p: nodes by flow).

    With ``R_target=None`` the attitude is released (transversality mu(T) = 0).  If the scaled
    least-squares solve from the guess fails, a Newton homotopy F(z) = (1 - s) F(z_guess) is
    followed from s = 0 (solved by the guess itself) to s = 1, halving failed steps.  Raises
    :class:`ShootingError` with the residual if s = 1 is not reached to ``tol``.
    """
    R_target, x_target, T, phi_T = validate_target(R_target, x_target, T, phi_T)
    prob = _Problem(params, R_target, x_target, T, phi_T, M, steps_per_segment)
    z0 = np.asarray(guess, float)
    if z0.size == 7 and M > 1:                  # fill the nodes by integrating from the guess
        with np.errstate(all="ignore"):
            fl = flow(params, np.concatenate([[0, 0, 0, 0], z0]), T, M * steps_per_segment)
        nodes = fl["y"][::steps_per_segment, 0, :9][1:M]
        z0 = np.concatenate([z0, nodes.ravel()])
    if z0.size != prob.nz:
        raise ValueError(f"guess has {z0.size} entries; valid: 7 or {prob.nz} (M = {M})")
    z0 = perturb_guess(z0, "gait.solve_indirect")          # make test-portable's switch (off: z0 itself)
    F0, _, _ = prob.evaluate(z0, jac=False)
    if not np.all(np.isfinite(F0)):
        raise ShootingError("multiple shooting cannot start: the flow from the guess blows up (residual inf)")

    def attempt(z_start, s):
        return _newton(prob, z_start, (1.0 - s) * F0, tol)

    n_homotopy = 0
    r, err = attempt(z0, 1.0)
    if err > tol:
        z, s, ds = z0, 0.0, 1.0 / continuation_steps
        halvings = 0
        while s < 1.0:
            s_try = min(1.0, s + ds)
            rr, e = attempt(z, s_try)
            n_homotopy += 1
            if e < max(tol, 1e-9):
                z, s = rr, s_try
            else:
                ds /= 2
                halvings += 1
                if halvings > max_halvings:
                    raise ShootingError(f"continuation stalled at s = {s:.4g} (residual {e:.3g} at s = "
                                        f"{s_try:.4g}); the guess is too far from an extremal")
        r, err = attempt(z, 1.0)
    if err > tol:
        raise ShootingError(f"multiple shooting did not converge: residual {err:.3g} (tolerance {tol:g})")
    z = r
    F, J, info = prob.evaluate(z)
    y0 = prob.starts(z)[0]
    H0 = float(gg.gait_hamiltonian(y0, params.as_array()))
    out = {"z": z, "gamma0": z[0:2], "mu0": z[2:5], "p": z[5:7], "H": H0, "cost": H0 * T,
           "residual": err, "R_T": info["R_T"], "M": M, "steps_per_segment": steps_per_segment,
           "homotopy_solves": n_homotopy, "T": T, "R_target": R_target, "x_target": x_target, "phi_T": phi_T}
    if conditioning:     # costs one more (sequential) integration with sensitivities
        sv = np.linalg.svd(J, compute_uv=False)
        # the same Jacobian with rows and columns equilibrated (what the solver effectively sees)
        Js = J / np.linalg.norm(J, axis=1, keepdims=True)
        Js = Js / np.linalg.norm(Js, axis=0, keepdims=True)
        svs = np.linalg.svd(Js, compute_uv=False)
        sv1 = np.linalg.svd(_single_shooting_jacobian(prob, z), compute_uv=False)
        out.update({"singular_values_multiple": sv, "cond_multiple": float(sv[0] / sv[-1]),
                    "cond_multiple_scaled": float(svs[0] / svs[-1]),
                    "singular_values_single": sv1, "cond_single": float(sv1[0] / sv1[-1])})
    return out


def extremal_path(params: SpheroParameters, sol: dict, n_points: int = 2001) -> dict:
    """The extremal of ``sol`` sampled on ``n_points`` uniform times (RKMK4 over the whole horizon).

    One step per sample interval, and at least as fine as the shooting's steps.
    """
    T = sol["T"]
    per = max(1, int(math.ceil(sol["M"] * sol["steps_per_segment"] / (n_points - 1))))
    y0 = np.concatenate([[0, 0, 0, 0], sol["z"][:7]])
    fl = _path_flow(params, y0, T, (n_points - 1) * per)
    y = fl["y"][::per, 0]
    R = fl["Q"][::per, 0]
    p = params.as_array()
    return {"t": fl["t"][::per], "y": y, "phi": y[:, 0:2], "x": y[:, 2:4], "R": R,
            "u": gg.gait_control(y, p), "H": gg.gait_hamiltonian(y, p), "mu": y[:, 6:9]}


_PATHS: dict = {}


def _path_flow(params: SpheroParameters, y0, T: float, n_steps: int) -> dict:
    """:func:`flow` of one extremal, remembered within the process (a pure function of its
    arguments): the second-order check samples an extremal with the same steps that a figure
    samples it with (400 for M = 8 segments of 40 steps, 100 and 400 nodes), and the second
    call then costs nothing.  The arrays are read-only: a caller cannot change the memo."""
    key = (tuple(float(v) for v in params.as_array()), np.asarray(y0, float).tobytes(), float(T), int(n_steps))
    fl = _PATHS.get(key)
    if fl is None:
        fl = flow(params, y0, T, n_steps)
        for a in fl.values():
            a.flags.writeable = False
        if len(_PATHS) >= 32:
            _PATHS.pop(next(iter(_PATHS)))
        _PATHS[key] = fl
    return fl


def resample(t, values, n: int):
    """Linear interpolation of ``values`` (N, ...) from ``t`` onto n uniform points."""
    tt = np.linspace(t[0], t[-1], n)
    flat = np.asarray(values).reshape(len(t), -1)
    out = np.stack([np.interp(tt, t, flat[:, k]) for k in range(flat.shape[1])], axis=1)
    return tt, out.reshape((n,) + np.asarray(values).shape[1:])


# --- the direct transcription -------------------------------------------------------------------

_MODELS: dict = {}


def _casadi_model(params: SpheroParameters):
    """(X, U, f) of the direct transcription: CasADi symbols X (8) = (phi, q, x), U (2) and the
    kinematics X' = f (Ohsawa (9) with the attitude as a quaternion).  Remembered within the process
    per parameter vector (a pure function; CasADi expressions are immutable): the direct solves and
    every mesh of the second-order check build the same one."""
    key = tuple(float(v) for v in params.as_array())
    if key not in _MODELS:
        _MODELS[key] = _build_casadi_model(params)
    return _MODELS[key]


def _build_casadi_model(params: SpheroParameters):
    import casadi as ca

    from rollingrobots.direct import sympy_to_casadi
    from rollingrobots.sphero import derivation as d

    ks = d.kinematic_system()
    X = ca.SX.sym("X", 8)        # phi (2), q (4, scalar first, body -> spatial), x (2)
    Uc = ca.SX.sym("U", 2)
    syms = [d.phi1, d.phi2, d.dphi1, d.dphi2, *d.PARAMETER_ORDER]
    vals = [X[0], X[1], Uc[0], Uc[1], *params.as_array()]
    om = sympy_to_casadi(ks["omega"], syms, vals)
    xd = sympy_to_casadi(ks["xdot"], syms, vals)
    q = X[2:6]
    # q' = 1/2 (0, omega) * q  (spatial angular velocity: R' = hat(omega) R)
    w0, w1, w2, w3 = 0, om[0], om[1], om[2]
    qd = 0.5 * ca.vertcat(w0 * q[0] - w1 * q[1] - w2 * q[2] - w3 * q[3],
                          w0 * q[1] + w1 * q[0] + w2 * q[3] - w3 * q[2],
                          w0 * q[2] - w1 * q[3] + w2 * q[0] + w3 * q[1],
                          w0 * q[3] + w1 * q[2] - w2 * q[1] + w3 * q[0])
    return X, Uc, ca.vertcat(Uc, qd, xd)


def fourier_loop_guess(t, T, coeffs):
    """A closed loop phi(t) = sum_k a_k (1 - cos(2 pi k t/T)) + b_k sin(2 pi k t/T) and its rate."""
    t = np.asarray(t, float)
    phi = np.zeros((t.size, 2))
    u = np.zeros((t.size, 2))
    for k, (a, b) in enumerate(np.asarray(coeffs, float).reshape(-1, 2, 2), start=1):
        w = 2 * np.pi * k / T
        phi += np.outer(1 - np.cos(w * t), a) + np.outer(np.sin(w * t), b)
        u += w * (np.outer(np.sin(w * t), a) + np.outer(np.cos(w * t), b))
    return phi, u


def solve_direct(params: SpheroParameters, R_target, x_target, T, *, phi_T=(0.0, 0.0), N: int = 120,
                 guess_coeffs=((3.0, 0.0, 0.0, 3.0),), tol: float = 1e-9) -> dict:
    """Trapezoidal collocation + IPOPT on (phi, q, x); cold guess: the Fourier loop of ``guess_coeffs``.

    Returns the solution of :func:`rollingrobots.direct.solve_trapezoidal` plus ``costate_guess``
    (gamma0, mu0, p) and ``node_costates`` (N+1, 7) from the multipliers, and ``quat_norm_drift``.
    """
    import casadi as ca

    from rollingrobots.direct import solve_trapezoidal

    R_target, x_target, T, phi_T = validate_target(R_target, x_target, T, phi_T)
    X, Uc, f = _casadi_model(params)
    W = ca.SX.sym("W", 0)
    t = np.linspace(0.0, T, N + 1)
    phi_g, u_g = fourier_loop_guess(t, T, guess_coeffs)
    phi_g += np.outer(t / T, phi_T)
    u_g += phi_T / T
    xg = np.zeros((N + 1, 8))
    xg[:, 0:2] = phi_g
    xg[:, 2] = 1.0
    q_t = None if R_target is None else so3.rot_to_quat(R_target)

    def boundary(xa, xb):
        parts = [xa[0:2], xa[2] - 1.0, xa[3:6], xa[6:8], xb[0:2] - phi_T, xb[6:8] - x_target]
        if q_t is not None:
            a0, av = q_t[0], q_t[1:]
            qb0, qbv = xb[2], xb[3:6]
            # vector part of conj(q_t) * q(T): zero iff q(T) = +-|q(T)| q_t
            parts.append(a0 * qbv - qb0 * ca.DM(av) - ca.cross(ca.DM(av), qbv))
        return ca.vertcat(*parts)

    sol = solve_trapezoidal(f=f, L=0.5 * ca.sumsqr(Uc), x=X, u=Uc, w=W, t=t, boundary=boundary,
                            x_guess=xg, u_guess=u_g, tol=tol, max_iter=3000)
    lam = costate_from_multipliers(sol)
    sol["node_costates"] = lam
    sol["costate_guess"] = lam[0]
    sol["quat_norm_drift"] = float(np.max(np.abs(np.linalg.norm(sol["x"][:, 2:6], axis=1) - 1.0)))
    return sol


def costate_from_multipliers(sol: dict) -> np.ndarray:
    """(gamma, mu, p) at the nodes (N+1, 7) in Pontryagin's maximising convention.

    The defect multipliers of IPOPT estimate the costate of the *minimisation* convention with
    a minus sign (:func:`rollingrobots.direct.costate_estimate`); the maximising convention of
    H_c = lambda . f - L flips it once more.  The quaternion costate lambda_q maps to the spatial
    mu by pairing: lambda_q . (1/2 (0, omega) q) = omega . mu gives mu_i = 1/2 lambda_q . (e_i q).
    """
    from rollingrobots.direct import costate_estimate

    lam = -costate_estimate(sol)          # maximising convention
    q = sol["x"][:, 2:6]
    mu = np.empty((len(q), 3))
    for i in range(3):
        e = np.zeros(4)
        e[i + 1] = 1.0
        mu[:, i] = 0.5 * np.sum(lam[:, 2:6] * so3.quat_multiply(e, q), axis=1)
    return np.concatenate([lam[:, 0:2], mu, lam[:, 6:8]], axis=1)


def direct_warm_start(sol_direct: dict, M: int) -> np.ndarray:
    """z for :func:`solve_indirect` from a direct solution: (gamma0, mu0, p) and the node states."""
    t, Xs, lam = sol_direct["t"], sol_direct["x"], sol_direct["node_costates"]
    T = t[-1]
    z = [lam[0, 0:5], np.mean(lam[:, 5:7], axis=0)]
    for j in range(1, M):
        tj = j * T / M
        row = [np.interp(tj, t, Xs[:, 0]), np.interp(tj, t, Xs[:, 1]), np.interp(tj, t, Xs[:, 6]),
               np.interp(tj, t, Xs[:, 7])] + [np.interp(tj, t, lam[:, k]) for k in range(5)]
        z.append(np.array(row))
    return np.concatenate(z)


def solve_from_cold(params, R_target, x_target, T, *, phi_T=(0.0, 0.0), N=120, M=8, steps_per_segment=60,
                    guess_coeffs=((3.0, 0.0, 0.0, 3.0),), conditioning: bool = True):
    """Direct from the cold guess, then multiple shooting warm-started by it: (direct, indirect)."""
    dsol = solve_direct(params, R_target, x_target, T, phi_T=phi_T, N=N, guess_coeffs=guess_coeffs)
    isol = solve_indirect(params, R_target, x_target, T, direct_warm_start(dsol, M), phi_T=phi_T, M=M,
                          steps_per_segment=steps_per_segment, conditioning=conditioning)
    return dsol, isol


def multistart(params, R_target, x_target, T, *, n_starts: int = 8, seed: int = 0, scale: float = 4.0,
               n_modes: int = 2, desc: str = "multistart", **kw) -> list[dict]:
    """Random closed Fourier loops (``n_modes`` harmonics, coefficients ~ N(0, scale^2 / k^2)) as cold
    guesses; each direct -> indirect.  Distinct extremals (costate (gamma0, mu0, p) apart by more than
    1e-5 relative), cheapest first; every solve that failed is counted in ``failures``."""
    from rollingrobots.progress import progress

    rng = np.random.default_rng(seed)
    found: list[dict] = []
    failures = 0
    for _ in progress(range(n_starts), total=n_starts, desc=desc):
        coeffs = np.concatenate([rng.normal(0, scale / k, 4) for k in range(1, n_modes + 1)])
        try:
            dsol, isol = solve_from_cold(params, R_target, x_target, T, guess_coeffs=coeffs,
                                         conditioning=False, **kw)
        except (RuntimeError, ValueError):
            failures += 1
            continue
        key = isol["z"][:7]
        if not any(np.max(np.abs(key - f["z"][:7])) < 1e-5 * max(1.0, np.max(np.abs(key))) for f in found):
            isol["cost_direct"] = dsol["cost"]
            found.append(isol)
    for f in found:
        f["failures"] = failures
    return sorted(found, key=lambda s: s["cost"])
