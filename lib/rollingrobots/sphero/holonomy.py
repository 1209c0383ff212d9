"""Holonomy of loops in the shape space (Ohsawa Sec. 5): traversal by the kinematics, the area rule.

A loop is a closed polygon in the (phi1, phi2) plane given by its corners in traversal
order (first corner repeated at the end).  Each edge is traversed at constant velocity
with |u1| + |u2| = 1, so an edge takes time ||delta phi||_1: the rectangle of Example 5.1
takes T = 2 (alpha + beta), as does the loop (21) of Fig. 6.

>>> import numpy as np
>>> rectangle_loop(2.0, 1.0)
array([[0., 0.],
       [2., 0.],
       [2., 1.],
       [0., 1.],
       [0., 0.]])
>>> # after the edges along phi_1 then phi_2 of (20)
>>> diamond_loop(np.pi, 1.5 * np.pi)[2]
array([ 3.92699082, -0.78539816])
"""

from __future__ import annotations

import numpy as np
from scipy import integrate

from rollingrobots.generated import sphero_geometry as geo
from rollingrobots.generated import sphero_kinematics as gen
from rollingrobots.liegroup import rkmk4, rkmk4_batch
from rollingrobots.sphero.model import SpheroParameters

__all__ = ["rectangle_loop", "diamond_loop", "validate_loop", "traverse", "traverse_ends",
           "stokes_displacement", "rotation_angle_axis", "area_rule_rectangle_stable", "pure_rotation_holonomy",
           "compose_loops", "compose_loops_ends", "steer_by_loops", "steering_certificate", "STEER_FIXED"]


def rectangle_loop(alpha: float, beta: float) -> np.ndarray:
    """Counterclockwise rectangle [0, alpha] x [0, beta] in the (phi1, phi2) plane (Example 5.1)."""
    return np.array([[0.0, 0.0], [alpha, 0.0], [alpha, beta], [0.0, beta], [0.0, 0.0]], float)


def diamond_loop(alpha: float, beta: float) -> np.ndarray:
    """The loop of (21): edges along phi_1 = phi1 + phi2 (length alpha) and phi_2 = phi1 - phi2 (beta)."""
    a, b = alpha / 2.0, beta / 2.0
    return np.array([[0.0, 0.0], [a, a], [a + b, a - b], [b, -b], [0.0, 0.0]], float)


def validate_loop(corners, *, atol: float = 1e-12) -> np.ndarray:
    """Corners as an (n, 2) float array; raises unless finite, at least 3 edges, and closed."""
    c = np.asarray(corners, dtype=float)
    if c.ndim != 2 or c.shape[1] != 2 or len(c) < 4:
        raise ValueError(f"loop must be an (n >= 4, 2) array of corners (first repeated last); got shape {c.shape}")
    if not np.all(np.isfinite(c)):
        raise ValueError("loop corners must be finite")
    gap = float(np.max(np.abs(c[0] - c[-1])))
    if gap > atol:
        raise ValueError(f"loop is not closed: first corner {c[0].tolist()} != last corner {c[-1].tolist()} "
                         f"(gap {gap:.3g} > {atol:g})")
    if np.any(np.sum(np.abs(np.diff(c, axis=0)), axis=1) == 0):
        raise ValueError("loop has a repeated corner (an edge of zero length)")
    return c


def traverse(params: SpheroParameters, corners, *, steps_per_unit_time: float = 20.0, warp: float = 0.0,
             R0=None, x0=(0.0, 0.0)):
    """Integrate (9) along the polygonal loop with the RKMK4 Lie-group integrator.

    ``warp`` in [0, 1) reparametrizes time on every edge by
    sigma(tau) = tau + warp sin(2 pi tau) / (2 pi) (same path, non-uniform speed), to show
    that the holonomy depends on the loop only.  Returns a dict of arrays ``t``, ``phi``,
    ``R``, ``x`` and the final ``R_T``, ``displacement``.
    """
    c = validate_loop(corners)
    if not (0.0 <= warp < 1.0):
        raise ValueError(f"warp = {warp!r} is out of range (valid range: 0 <= warp < 1)")
    p = params.as_array()
    R = np.eye(3) if R0 is None else np.asarray(R0, float)
    y = np.array([*c[0], *x0], float)
    ts, Rs, ys = [np.zeros(1)], [R[None]], [y[None]]
    t_now = 0.0
    for k in range(len(c) - 1):
        dphi = c[k + 1] - c[k]
        duration = float(np.sum(np.abs(dphi)))
        n = max(4, int(np.ceil(steps_per_unit_time * duration)))

        def f(t, R_, y_, dphi=dphi, duration=duration, t_start=t_now):
            tau = (t - t_start) / duration
            u = dphi / duration * (1.0 + warp * np.cos(2 * np.pi * tau))   # d sigma / d tau
            phi = y_[:2]
            return gen.angular_velocity(phi, u, p), np.concatenate([u, gen.center_velocity(phi, u, p)])

        t, Rk, yk = rkmk4(f, (t_now, t_now + duration), R, y, n)
        ts.append(t[1:])
        Rs.append(Rk[1:])
        ys.append(yk[1:])
        R, y, t_now = Rk[-1], yk[-1], t[-1]
    t = np.concatenate(ts)
    Y = np.concatenate(ys)
    Rall = np.concatenate(Rs)
    return {"t": t, "phi": Y[:, :2], "x": Y[:, 2:], "R": Rall, "R_T": Rall[-1],
            "displacement": Y[-1, 2:] - Y[0, 2:], "phi_end_error": float(np.max(np.abs(Y[-1, :2] - c[-1])))}


def traverse_ends(params: SpheroParameters, loops, *, steps_per_unit_time: float = 20.0, warp: float = 0.0,
                  R0=None, x0=None):
    """End states of :func:`traverse` ((9) of Ohsawa along each loop) for B loops of one corner count.

    ``loops`` is (B, n, 2), ``R0`` (B, 3, 3) and ``x0`` (B, 2) (identity and origin by default).
    Every loop takes the steps :func:`traverse` takes (the same count per edge, the same
    operations, :func:`rollingrobots.liegroup.rkmk4_batch` over the loops whose edge has that
    count), so each result equals ``traverse``'s to rounding; one call costs about the Python of
    one loop.  Returns ``R_T`` (B, 3, 3) and ``x_T`` (B, 2).
    """
    cs = np.asarray(loops, float)
    if cs.ndim != 3 or len(cs) < 1:
        raise ValueError(f"loops must be a (B >= 1, n, 2) array; got shape {cs.shape}")
    cs = np.stack([validate_loop(c) for c in cs])
    if not (0.0 <= warp < 1.0):
        raise ValueError(f"warp = {warp!r} is out of range (valid range: 0 <= warp < 1)")
    B = len(cs)
    p = params.as_array()
    R = np.broadcast_to(np.eye(3), (B, 3, 3)).copy() if R0 is None else np.array(R0, float).reshape(B, 3, 3)
    xs = np.zeros((B, 2)) if x0 is None else np.array(x0, float).reshape(B, 2)
    y = np.concatenate([cs[:, 0], xs], axis=1)
    t_now = np.zeros(B)
    for k in range(cs.shape[1] - 1):
        dphi = cs[:, k + 1] - cs[:, k]
        duration = np.sum(np.abs(dphi), axis=1)
        n = np.maximum(4, np.ceil(steps_per_unit_time * duration).astype(int))
        for m in np.unique(n):
            idx = np.flatnonzero(n == m)
            dp, du, ts0 = dphi[idx], duration[idx], t_now[idx]

            def f(t, R_, y_, dp=dp, du=du, ts0=ts0):
                tau = (t - ts0) / du
                u = dp / du[:, None] * (1.0 + warp * np.cos(2 * np.pi * tau))[:, None]
                phi = y_[:, :2]
                return gen.angular_velocity(phi, u, p), np.concatenate([u, gen.center_velocity(phi, u, p)], axis=1)

            t, Rk, yk = rkmk4_batch(f, ts0, ts0 + du, R[idx], y[idx], int(m))
            R[idx], y[idx], t_now[idx] = Rk[-1], yk[-1], t[-1]
    return R, y[:, 2:]


def stokes_displacement(params: SpheroParameters, corners, *, epsabs: float = 1e-11, epsrel: float = 1e-11):
    """x(T) - x(0) = -int_D B^{R^2} dphi1 ^ dphi2 over the region a convex loop encloses (area rule (18)).

    The polygon is split into triangles fanned from its first corner; each triangle is
    integrated with adaptive quadrature (scipy ``dblquad``) of the generated curvature.
    The sign follows the orientation (counterclockwise: +).
    """
    c = validate_loop(corners)[:-1]
    p = params.as_array()
    signed_area = 0.5 * np.sum(c[:, 0] * np.roll(c[:, 1], -1) - np.roll(c[:, 0], -1) * c[:, 1])
    orient = np.sign(signed_area)
    if orient == 0:
        raise ValueError("loop encloses no area")
    total = np.zeros(2)
    for k in range(1, len(c) - 1):
        P0, P1, P2 = c[0], c[k], c[k + 1]
        # map the unit triangle (s, t), 0 <= t <= 1 - s, onto (P0, P1, P2); |Jacobian| = 2 |area|
        jac = abs((P1[0] - P0[0]) * (P2[1] - P0[1]) - (P2[0] - P0[0]) * (P1[1] - P0[1]))
        for comp in range(2):
            val, _ = integrate.dblquad(
                lambda t, s, comp=comp: geo.curvature_r2(P0 + s * (P1 - P0) + t * (P2 - P0), p)[comp],
                0.0, 1.0, 0.0, lambda s: 1.0 - s, epsabs=epsabs, epsrel=epsrel)
            total[comp] += jac * val
    return -orient * total


def area_rule_rectangle_stable(params: SpheroParameters, alpha: float, beta: float) -> np.ndarray:
    """Example 5.1's closed form in product form, accurate for any c (Ohsawa (18), Sec. 5.1).

    x(T) - x(0) = -(4 r rho / (c h)) sin(c alpha / 2) sin(c beta / 2)
                  (cos(c (alpha - beta) / 2), sin(c (alpha - beta) / 2)),
    the same function as the generated ``area_rule_rectangle`` (the sum of cosines and sines
    printed in Example 5.1, corrected; :func:`rollingrobots.sphero.curvature.area_rule_product`
    proves the identity), but without its cancellation: for small c (e.g. w = 1e9) the sum form
    subtracts numbers of size 1 to get a result of size c^2 and returns 0.
    """
    c = params.c
    k = -4 * params.r * params.rho / (c * params.h) * np.sin(c * alpha / 2) * np.sin(c * beta / 2)
    half = c * (alpha - beta) / 2
    return k * np.array([np.cos(half), np.sin(half)])


def rotation_angle_axis(R) -> tuple[float, np.ndarray]:
    """Angle in [0, pi] and unit axis of a rotation (axis (0, 0, 1) for the identity)."""
    from rollingrobots.so3 import logm_so3

    v = logm_so3(np.asarray(R, float))
    angle = float(np.linalg.norm(v))
    axis = v / angle if angle > 1e-12 else np.array([0.0, 0.0, 1.0])
    return angle, axis


def compose_loops(params: SpheroParameters, sizes, *, steps_per_unit_time: float = 4.0):
    """Traverse rectangle(s1, s2), then diamond(s3, s4), then rectangle(s5, s6) from the identity.

    Every loop returns the wheels to phi = 0, so loops compose freely; the result is the net
    (R_T, x(T)).  A negative side traverses that rectangle the other way round.
    """
    s = np.asarray(sizes, float)
    if s.shape != (6,):
        raise ValueError(f"sizes must be 6 numbers (two per loop); got shape {s.shape}")
    R, x = np.eye(3), np.zeros(2)
    runs = []
    for kind, (a, b) in zip(("rect", "diamond", "rect"), s.reshape(3, 2)):
        if abs(a) < 1e-9 or abs(b) < 1e-9:
            continue
        corners = rectangle_loop(a, b) if kind == "rect" else diamond_loop(a, b)
        tr = traverse(params, corners, steps_per_unit_time=steps_per_unit_time, R0=R, x0=x)
        R, x = tr["R_T"], tr["x"][-1]
        runs.append(tr)
    return R, x, runs


def compose_loops_ends(params: SpheroParameters, sizes, *, steps_per_unit_time: float = 4.0):
    """The net (R_T, x(T)) of :func:`compose_loops` (Ohsawa Sec. 5's loops composed) for B rows of sizes.

    ``sizes`` is (B, 6); returns ``R`` (B, 3, 3) and ``x`` (B, 2), each row equal to
    ``compose_loops``'s to rounding (the same loops, skipped by the same rule, the same steps).
    """
    S = np.asarray(sizes, float)
    if S.ndim != 2 or S.shape[1] != 6:
        raise ValueError(f"sizes must be a (B, 6) array (two per loop); got shape {S.shape}")
    B = len(S)
    R, x = np.broadcast_to(np.eye(3), (B, 3, 3)).copy(), np.zeros((B, 2))
    for j, kind in enumerate(("rect", "diamond", "rect")):
        a, b = S[:, 2 * j], S[:, 2 * j + 1]
        idx = np.flatnonzero(~((np.abs(a) < 1e-9) | (np.abs(b) < 1e-9)))
        if len(idx) == 0:
            continue
        make = rectangle_loop if kind == "rect" else diamond_loop
        corners = np.stack([make(a[i], b[i]) for i in idx])
        R[idx], x[idx] = traverse_ends(params, corners, steps_per_unit_time=steps_per_unit_time,
                                       R0=R[idx], x0=x[idx])
    return R, x


STEER_FIXED = 5
"""Index of the loop size that :func:`steer_by_loops` holds at its guess value: b3, the last
rectangle's second side.  Of the six sizes it is one whose 5 x 5 complement has a well-conditioned
Jacobian at the book's target (condition number 15; holding a1 instead gives 130)."""


def _steering_residual(params, x_target, R_target):
    """The residual of one row of sizes by :func:`compose_loops` (the reference the tests compare with)."""
    from rollingrobots.so3 import logm_so3

    def residual(sizes):
        R, x, _ = compose_loops(params, sizes)
        return np.concatenate([x - x_target, logm_so3(R_target.T @ R)])
    return residual


def _steering_residuals(params, x_target, R_target):
    """The residual of B rows of sizes (B, 6) -> (B, 5) at once, by :func:`compose_loops_ends`."""
    from rollingrobots.so3 import logm_so3

    def residuals(S):
        R, x = compose_loops_ends(params, S)
        return np.concatenate([x - x_target, logm_so3(R_target.T @ R)], axis=1)
    return residuals


def _check_fixed(fixed) -> int:
    if isinstance(fixed, bool) or not isinstance(fixed, (int, np.integer)) or not 0 <= fixed < 6:
        raise ValueError(f"fixed = {fixed!r} is out of range (valid range: an integer index 0 <= fixed <= 5 "
                         "of the six loop sizes)")
    return int(fixed)


def steer_by_loops(params: SpheroParameters, x_target, R_target, guess=(6.0, 6.0, 3.0, 3.0, -6.0, 4.0),
                   tol: float = 1e-8, *, fixed: int = STEER_FIXED):
    """Find loop sizes whose composition reaches (R_target, x_target): a constructive use of holonomy.

    The target is 5 equations (x(T) - x_target: 2, log(R_target^T R_T): 3) in the 6 loop sizes of
    :func:`compose_loops`, so the solutions form a curve, and an unconstrained least squares would
    stop at a point of it that depends on rounding.  Rule: the size of index ``fixed`` (default
    :data:`STEER_FIXED`, b3) is held at its value in ``guess``; the other five solve the square
    5 x 5 system (scipy least squares, trust region), whose root is isolated where its Jacobian is
    regular (:func:`steering_certificate` bounds the distance to it).  The five free sizes start
    from ``guess`` (moved by :func:`rollingrobots.perturb.perturb_guess` when its switch is on; the
    held size never is: it is part of the problem, not of the start).
    Raises ``RuntimeError`` with the residual when the target is not reached to ``tol``.
    """
    from scipy.optimize import least_squares

    from rollingrobots.perturb import perturb_guess

    k = _check_fixed(fixed)
    start = np.asarray(guess, float)
    if start.shape != (6,) or not np.all(np.isfinite(start)):
        raise ValueError(f"guess must be 6 finite loop sizes; got {np.asarray(guess).tolist()}")
    residuals = _steering_residuals(params, np.asarray(x_target, float), np.asarray(R_target, float))
    free = np.arange(6) != k

    def full(Z):
        S = np.tile(start, (len(Z), 1))
        S[:, free] = Z
        return S

    def square(z):
        return residuals(full(np.asarray(z, float)[None]))[0]

    def columns(_fun, points):
        # scipy's forward differences ('2-point', its steps) ask for the residual at the five
        # shifted points through ``workers``: integrate them side by side, not one after another
        return list(residuals(full(np.array(list(points), float))))

    res = least_squares(square, perturb_guess(start[free], "holonomy.steer_by_loops"),
                        xtol=1e-14, ftol=1e-14, gtol=1e-14, workers=columns)
    err = float(np.max(np.abs(res.fun)))
    if err > tol:
        raise RuntimeError(f"loops did not reach the target: residual {err:.3g} (tolerance {tol:g})")
    sizes = start.copy()
    sizes[free] = res.x
    return sizes, err


def steering_certificate(params: SpheroParameters, x_target, R_target, sizes, *, fixed: int = STEER_FIXED,
                         step: float = 1e-6) -> dict:
    """How far ``sizes`` can be from the isolated root of :func:`steer_by_loops`'s square system.

    J is the 5 x 5 Jacobian of the residual F in the five free sizes, by central differences with
    ``step`` (truncation ~ step^2 = 1e-12 relative: it changes |J^{-1}| by as little).  To first
    order (Newton's step) the root lies within |J^{-1} F| <= |J^{-1}|_inf |F|_inf of ``sizes``
    (max norms).  Returns ``residual`` |F|_inf, ``jacobian_inverse_norm``, ``newton_step``
    |J^{-1} F|_inf, ``newton_bound`` |J^{-1}|_inf |F|_inf and ``condition`` (2-norm).
    """
    k = _check_fixed(fixed)
    s = np.asarray(sizes, float)
    if s.shape != (6,):
        raise ValueError(f"sizes must be 6 numbers; got shape {s.shape}")
    residuals = _steering_residuals(params, np.asarray(x_target, float), np.asarray(R_target, float))
    # F and the ten shifted points of the central differences, integrated side by side
    E = step * np.eye(6)[[j for j in range(6) if j != k]]
    vals = residuals(np.concatenate([s[None], s + E, s - E]))
    F = vals[0]
    J = ((vals[1:6] - vals[6:11]) / (2 * step)).T
    Jinv = np.linalg.inv(J)
    inv_norm = float(np.linalg.norm(Jinv, np.inf))
    res = float(np.max(np.abs(F)))
    return {"residual": res, "jacobian_inverse_norm": inv_norm,
            "newton_step": float(np.max(np.abs(Jinv @ F))), "newton_bound": inv_norm * res,
            "condition": float(np.linalg.cond(J))}


def pure_rotation_holonomy(params: SpheroParameters, alpha: float) -> np.ndarray:
    """R_T of the loop (21) with beta = 2 pi / c in closed form (Sec. 5.2, book (G.11)).

    With beta = 2 pi / c the phi_2-edges rotate about e_3 by theta = 2 pi J / I_s and
    cos(c beta) = 1, so R_T = exp(theta e3^) exp(a e1^) exp(-theta e3^) exp(-a e1^) with
    a = alpha rho / (2h).  This is the identity exactly when theta is a multiple of 2 pi
    (J/I_s an integer), or a is a multiple of 2 pi, or a is an odd multiple of pi and theta a
    multiple of pi (2J/I_s an integer).
    """
    from rollingrobots.so3 import expm_so3

    th = 2 * np.pi * params.J / params.I_s
    a = alpha * params.rho / (2 * params.h)
    e1, e3 = np.array([1.0, 0, 0]), np.array([0, 0, 1.0])
    return expm_so3(th * e3) @ expm_so3(a * e1) @ expm_so3(-th * e3) @ expm_so3(-a * e1)
