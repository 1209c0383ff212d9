"""Continuation of parameter-dependent two-point boundary value problems.

A problem family is solved at mu_0 (from a warm start) and carried to mu_1 by a sequence of
corrector solves, each started from the previous solution (natural-parameter continuation).
The step in mu grows after an easy success and is halved after a failure; every attempt is
recorded so that the book can draw the continuation path.

``solve(mu, guess)`` is any corrector: it returns ``(solution, info)`` where ``info`` has at
least ``success`` (bool), ``cost`` and ``residual`` (floats) and ``nodes`` (int); ``solution`` is
what the next call takes as ``guess``.

>>> def solve(mu, guess):          # x^2 = mu by one Newton step from the previous root
...     x = guess - (guess**2 - mu) / (2 * guess)
...     res = abs(x * x - mu)
...     return x, {"success": res < 1e-3, "cost": x, "residual": res, "nodes": 1}
>>> x, path = natural_parameter(solve, 1.0, 1.0, 4.0, step=0.5)
>>> round(x, 3), path[-1].mu
(2.0, 4.0)
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

import numpy as np

from rollingrobots.perturb import perturb_guess
from rollingrobots.progress import progress as _bar

__all__ = ["ContinuationStep", "ContinuationError", "natural_parameter", "BVPFamily", "ArclengthStep",
           "pseudo_arclength", "BVPSolveError", "solve_bvp_checked"]


class BVPSolveError(RuntimeError):
    """solve_bvp did not converge; the message carries its status and residual."""


def solve_bvp_checked(fun, bc, t, y, p, *, fun_jac=None, bc_jac=None, tol: float, max_nodes: int, where: str):
    """``scipy.integrate.solve_bvp`` that raises :class:`BVPSolveError` (naming ``where`` and the
    residual) instead of returning an unconverged result.  A system with separated boundary
    conditions and parameters in the conditions only has its collocation Jacobian factorised as
    a band matrix (:func:`rollingrobots.collocation_banded.banded`; the rest is solve_bvp's)."""
    from scipy.integrate import solve_bvp

    from rollingrobots.collocation_banded import banded

    kw = dict(fun_jac=fun_jac, bc_jac=bc_jac) if fun_jac is not None else {}
    # the guess (not the mesh) moves when ROLLINGROBOTS_PERTURB_GUESS is set (make test-portable)
    y = perturb_guess(y, "solve_bvp_checked y")
    p = p if p is None else perturb_guess(p, "solve_bvp_checked p")
    with banded():
        res = solve_bvp(fun, bc, t, y, p=p, tol=tol, max_nodes=max_nodes, **kw)
    if res.status != 0:
        resid = float(np.max(res.rms_residuals)) if res.rms_residuals is not None else float("nan")
        raise BVPSolveError(f"solve_bvp failed at {where}: {res.message} "
                            f"(max relative residual {resid:.3e}, {res.x.size} nodes)")
    return res


@dataclass
class ContinuationStep:
    mu: float
    accepted: bool
    cost: float
    residual: float
    nodes: int
    seconds: float

    def as_dict(self) -> dict:
        return asdict(self)


class ContinuationError(RuntimeError):
    """The continuation could not advance: carries the last converged ``mu`` and the last residual."""

    def __init__(self, message: str, last_mu: float, residual: float, path: list):
        super().__init__(message)
        self.last_mu, self.residual, self.path = last_mu, residual, path


def natural_parameter(solve, guess, mu0: float, mu1: float, *, step: float = 0.25, min_step: float = 1e-4,
                      max_step: float | None = None, grow: float = 1.5, progress=None,
                      max_attempts: int | None = None):
    """Carry a solution from ``mu0`` (where ``guess`` should already be close) to ``mu1``.

    Returns ``(solution at mu1, path)`` with ``path`` a list of :class:`ContinuationStep` (failed
    attempts included, ``accepted=False``).  ``progress`` (e.g. ``print``) receives one line per attempt.
    Raises :class:`ContinuationError` when the step falls below ``min_step`` (times |mu1 - mu0|),
    or when ``max_attempts`` corrector attempts after the start (accepted or not) have not reached
    ``mu1`` (a budget: the cost of one call is bounded by a count, not by a clock, so the result
    does not depend on the machine's load).
    """
    if not step > 0 or not min_step > 0 or not grow >= 1:
        raise ValueError(f"step = {step}, min_step = {min_step} must be > 0 and grow = {grow} >= 1")
    if max_attempts is not None and not (isinstance(max_attempts, int) and max_attempts >= 1):
        raise ValueError(f"max_attempts = {max_attempts!r} must be an integer >= 1 (or None: no budget)")
    span = mu1 - mu0
    if span == 0:
        raise ValueError("mu0 and mu1 are equal: nothing to continue")
    max_step = abs(span) if max_step is None else max_step
    path: list[ContinuationStep] = []
    # the bar counts corrector attempts; its postfix is the last step, parameter and residual
    bar = _bar(desc="continuation", unit="step")

    def attempt(mu, g):
        t0 = time.perf_counter()
        sol, info = solve(mu, g)
        rec = ContinuationStep(float(mu), bool(info["success"]), float(info["cost"]), float(info["residual"]),
                               int(info["nodes"]), time.perf_counter() - t0)
        path.append(rec)
        bar.update(1)
        bar.set_postfix_str(f"step {len(path)}, mu = {mu:.4g}, residual {rec.residual:.1e}"
                            f"{'' if rec.accepted else ' (failed)'}")
        if progress is not None:
            progress(f"  mu = {mu:.6g}: {'converged' if rec.accepted else 'FAILED'}, cost {rec.cost:.8g}, "
                     f"residual {rec.residual:.2e}, {rec.nodes} nodes, {rec.seconds:.2f} s")
        return sol, rec

    sol, rec = attempt(mu0, guess)
    if not rec.accepted:
        raise ContinuationError(f"the corrector failed at the start mu0 = {mu0} (residual {rec.residual:.3e})",
                                float("nan"), rec.residual, path)
    mu, h = mu0, min(step, max_step) * abs(span)
    direction = 1.0 if span > 0 else -1.0
    while direction * (mu1 - mu) > 1e-14 * abs(span):
        if max_attempts is not None and len(path) - 1 >= max_attempts:
            bar.close()
            raise ContinuationError(f"continuation budget spent: {max_attempts} corrector attempts after the "
                                    f"start did not reach mu1 = {mu1:.6g}; last converged mu = {mu:.6g} "
                                    f"(last residual {rec.residual:.3e})", mu, rec.residual, path)
        trial = mu + direction * min(h, abs(mu1 - mu))
        new, rec = attempt(trial, sol)
        if rec.accepted:
            sol, mu = new, trial
            h = min(h * grow, max_step * abs(span))
        else:
            h *= 0.5
            if h < min_step * abs(span):
                bar.close()
                raise ContinuationError(f"continuation stalled: step below {min_step:g} of the span after the "
                                        f"last converged mu = {mu:.6g} (last residual {rec.residual:.3e})",
                                        mu, rec.residual, path)
    bar.close()
    return sol, path


# --- pseudo-arclength continuation around solve_bvp ------------------------------------------


@dataclass
class ArclengthStep:
    s: float
    mu: float
    accepted: bool
    cost: float
    residual: float
    nodes: int
    seconds: float
    fold: bool = False

    def as_dict(self) -> dict:
        return asdict(self)


class BVPFamily:
    """A one-parameter family of TPBVPs y' = f(t, y, p, mu), bc(y(a), y(b), p, mu) = 0.

    ``fun_jac`` returns (df/dy (n, n, m), df/dp (n, k, m), df/dmu (n, m)); ``bc_jac`` returns
    (dbc/dya, dbc/dyb, dbc/dp, dbc/dmu (n + k,)).  ``k`` may be 0 (no unknown parameters).
    ``cost(sol, mu)`` (optional) is recorded along the path.
    """

    def __init__(self, fun, bc, fun_jac, bc_jac, k: int, cost=None):
        self.fun, self.bc, self.fun_jac, self.bc_jac, self.k = fun, bc, fun_jac, bc_jac, k
        self.cost = cost or (lambda sol, mu: float("nan"))


def _solve_natural(fam: BVPFamily, t, y, p, mu, tol, max_nodes):
    from scipy.integrate import solve_bvp

    k = fam.k
    # every corrector start, the continuation's first point included (make test-portable's switch)
    y = perturb_guess(y, "continuation y")
    p = p if p is None or k == 0 else perturb_guess(p, "continuation p")
    if k == 0:                      # solve_bvp needs at least one parameter slot: carry a dummy
        res = solve_bvp(lambda tt, yy, q: fam.fun(tt, yy, q[:0], mu),
                        lambda ya, yb, q: np.r_[fam.bc(ya, yb, q[:0], mu), q[0]], t, y, p=np.zeros(1),
                        fun_jac=lambda tt, yy, q: (fam.fun_jac(tt, yy, q[:0], mu)[0], np.zeros((yy.shape[0], 1, tt.size))),
                        bc_jac=lambda ya, yb, q: _natural_bc_jac_dummy(fam, ya, yb, mu), tol=tol, max_nodes=max_nodes)
        res.p = np.zeros(0) if res.p is not None else res.p
        return res
    return solve_bvp(lambda tt, yy, q: fam.fun(tt, yy, q, mu), lambda ya, yb, q: fam.bc(ya, yb, q, mu), t, y, p=p,
                     fun_jac=lambda tt, yy, q: fam.fun_jac(tt, yy, q, mu)[:2],
                     bc_jac=lambda ya, yb, q: fam.bc_jac(ya, yb, q, mu)[:3], tol=tol, max_nodes=max_nodes)


def _natural_bc_jac_dummy(fam, ya, yb, mu):
    dya, dyb, _, _ = fam.bc_jac(ya, yb, np.zeros(0), mu)
    n = ya.size
    return (np.vstack([dya, np.zeros((1, n))]), np.vstack([dyb, np.zeros((1, n))]),
            np.vstack([np.zeros((dya.shape[0], 1)), np.ones((1, 1))]))


def pseudo_arclength(fam: BVPFamily, t, y, p, mu0: float, mu_stop: float, *, ds: float = 0.1,
                     ds_min: float = 1e-4, ds_max: float = 1.0, first_step: float = 1e-2, folds_before_stop: int = 0,
                     max_steps: int = 200, tol: float = 1e-6, max_nodes: int = 20_000, progress=None):
    """Pseudo-arclength predictor-corrector from (y, p) at mu0 until mu crosses ``mu_stop``.

    The arclength of a change (dy(t), dp, dmu) is measured by
    ||.||^2 = (1/(b - a)) int |dy|^2 dt + |dp|^2 + dmu^2.  The predictor follows the secant of the
    last two solutions by ``ds``; the corrector is ``solve_bvp`` on the family augmented with mu as an
    unknown parameter and the arclength condition <S - S_pred, tangent> = 0, whose integral part is an
    extra state w' = (y - y_pred) . tau_y / (b - a), w(a) = 0.  A fold is a sign change of the tangent's
    mu component; the path turns there by itself.  The step grows by 1.5 after a success and halves
    after a failure.  Stops when mu crosses ``mu_stop`` after ``folds_before_stop`` folds (then corrects
    at mu_stop exactly).  Returns (solve_bvp result at mu_stop, path of :class:`ArclengthStep`, folds).
    Raises :class:`ContinuationError` with the last converged mu and residual when it cannot go on.
    """
    _check_arclength_steps(ds=ds, ds_min=ds_min, ds_max=ds_max, first_step=first_step, max_steps=max_steps,
                           folds_before_stop=folds_before_stop)
    # the bar counts corrector solves; its postfix is the last step, parameter and residual
    with _bar(desc="pseudo-arclength", unit="step") as bar:
        return _pseudo_arclength(fam, t, y, p, mu0, mu_stop, ds=ds, ds_min=ds_min, ds_max=ds_max,
                                 first_step=first_step, folds_before_stop=folds_before_stop,
                                 max_steps=max_steps, tol=tol, max_nodes=max_nodes, progress=progress, bar=bar)


def _check_arclength_steps(*, ds, ds_min, ds_max, first_step, max_steps, folds_before_stop) -> None:
    """Refuse step settings under which the secant cannot be formed.  Every corrected point lies on the
    hyperplane at distance h >= ds_min along the unit secant from the last one, so consecutive points are
    at least ds_min apart, and the first two at least first_step: both must be positive (a zero first
    step gives two solutions that differ by rounding only, and a secant of noise).

    >>> _check_arclength_steps(ds=0.1, ds_min=1e-4, ds_max=1.0, first_step=0.0,
    ...                        max_steps=10, folds_before_stop=0)
    Traceback (most recent call last):
    ...
    ValueError: first_step = 0.0 is out of range (valid range: a finite number > 0)
    """
    for name, value in (("ds_min", ds_min), ("first_step", first_step)):
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"{name} = {value!r} is out of range (valid range: a finite number > 0)")
    for name, value in (("ds", ds), ("ds_max", ds_max)):
        if not (np.isfinite(value) and value >= ds_min):
            raise ValueError(f"{name} = {value!r} is out of range "
                             f"(valid range: a finite number >= ds_min = {ds_min!r})")
    for name, value, least in (("max_steps", max_steps, 1), ("folds_before_stop", folds_before_stop, 0)):
        if not (isinstance(value, (int, np.integer)) and value >= least):
            raise ValueError(f"{name} = {value!r} is out of range (valid range: an integer >= {least})")


def _pseudo_arclength(fam, t, y, p, mu0, mu_stop, *, ds, ds_min, ds_max, first_step, folds_before_stop,
                      max_steps, tol, max_nodes, progress, bar):
    from scipy.integrate import solve_bvp

    say = progress or (lambda *_: None)
    path: list[ArclengthStep] = []
    folds: list[float] = []
    a, b = float(t[0]), float(t[-1])
    k = fam.k

    t0 = time.perf_counter()
    res0 = _solve_natural(fam, t, y, p, mu0, tol, max_nodes)
    if res0.status != 0:
        raise ContinuationError(f"the corrector failed at the start mu0 = {mu0}: {res0.message}", float("nan"),
                                float(np.max(res0.rms_residuals)), path)
    direction = 1.0 if mu_stop > mu0 else -1.0
    res1 = _solve_natural(fam, res0.x, res0.y, res0.p, mu0 + direction * first_step, tol, max_nodes)
    if res1.status != 0:
        raise ContinuationError(f"the corrector failed at mu0 + first_step = {mu0 + direction * first_step}",
                                mu0, float(np.max(res1.rms_residuals)), path)
    for mu_, r_ in ((mu0, res0), (mu0 + direction * first_step, res1)):
        path.append(ArclengthStep(0.0, mu_, True, fam.cost(r_, mu_), float(np.max(r_.rms_residuals)), r_.x.size,
                                  time.perf_counter() - t0))
    prev = (res0, mu0)
    cur = (res1, mu0 + direction * first_step)

    def norm_diff(r1, m1, r0, m0):
        tt = np.linspace(a, b, 401)
        dy = r1.sol(tt) - r0.sol(tt)
        dp = (r1.p[:k] if k else np.zeros(0)) - (r0.p[:k] if k else np.zeros(0))
        return float(np.sqrt(np.trapezoid(np.sum(dy**2, 0), tt) / (b - a) + dp @ dp + (m1 - m0) ** 2))

    s_total = norm_diff(res1, cur[1], res0, mu0)
    tau_mu_old = direction
    for _ in range(max_steps):
        (rk, mk), (rj, mj) = cur, prev
        chord = norm_diff(rk, mk, rj, mj)
        if chord == 0:
            raise ContinuationError("two consecutive solutions coincide: cannot form a secant", mk, 0.0, path)
        pk = rk.p[:k] if k else np.zeros(0)
        pj = rj.p[:k] if k else np.zeros(0)
        tau_p, tau_mu = (pk - pj) / chord, (mk - mj) / chord

        def tau_y(tt, rk=rk, rj=rj, chord=chord):
            return (rk.sol(tt) - rj.sol(tt)) / chord

        if np.sign(tau_mu) != np.sign(tau_mu_old) and tau_mu != 0:
            # the fold lies between the last three accepted points: the vertex of the parabola mu(s)
            pts = [(r.s, r.mu) for r in path if r.accepted][-3:]
            (s0, m0), (s1, m1), (s2, m2) = pts
            c2, c1, _ = np.polyfit([s0, s1, s2], [m0, m1, m2], 2)
            s_v = -c1 / (2 * c2) if c2 != 0 else s1
            mu_fold = float(np.polyval([c2, c1, _], np.clip(s_v, s0, s2)))
            folds.append(mu_fold)
            path[-1].fold = True
            say(f"  fold detected: mu = {mu_fold:.6g} (parabola through the last three points)")
        tau_mu_old = tau_mu
        h = ds
        while True:
            y_pred_nodes = rk.y + h * tau_y(rk.x)
            p_pred, mu_pred = pk + h * tau_p, mk + h * tau_mu

            def f_aug(tt, Y, P, tau_y=tau_y, h=h):
                yy, pp, mu = Y[:-1], P[:k], P[k]
                dev = yy - (rk.sol(tt) + h * tau_y(tt))
                return np.vstack([fam.fun(tt, yy, pp, mu), np.sum(dev * tau_y(tt), 0)[None] / (b - a)])

            def f_aug_jac(tt, Y, P, tau_y=tau_y):
                yy, pp, mu = Y[:-1], P[:k], P[k]
                n, m = yy.shape
                dfdy, dfdp, dfdmu = fam.fun_jac(tt, yy, pp, mu)
                J = np.zeros((n + 1, n + 1, m))
                J[:n, :n] = dfdy
                J[n, :n] = tau_y(tt) / (b - a)
                JP = np.zeros((n + 1, k + 1, m))
                if k:
                    JP[:n, :k] = dfdp
                JP[:n, k] = dfdmu
                return J, JP

            def bc_aug(ya, yb, P, p_pred=p_pred, mu_pred=mu_pred):
                pp, mu = P[:k], P[k]
                return np.r_[fam.bc(ya[:-1], yb[:-1], pp, mu), ya[-1],
                             yb[-1] + (pp - p_pred) @ tau_p + (mu - mu_pred) * tau_mu]

            def bc_aug_jac(ya, yb, P):
                pp, mu = P[:k], P[k]
                dya, dyb, dp, dmu = fam.bc_jac(ya[:-1], yb[:-1], pp, mu)
                nb, n = dya.shape
                A = np.zeros((nb + 2, n + 1))
                B = np.zeros((nb + 2, n + 1))
                C = np.zeros((nb + 2, k + 1))
                A[:nb, :n], B[:nb, :n] = dya, dyb
                if k:
                    C[:nb, :k] = dp
                C[:nb, k] = dmu
                A[nb, n] = 1.0
                B[nb + 1, n] = 1.0
                C[nb + 1, :k] = tau_p
                C[nb + 1, k] = tau_mu
                return A, B, C

            Y0 = np.vstack([y_pred_nodes, np.zeros((1, rk.x.size))])
            tic = time.perf_counter()
            res = solve_bvp(f_aug, bc_aug, rk.x, Y0, p=np.r_[p_pred, mu_pred], fun_jac=f_aug_jac, bc_jac=bc_aug_jac,
                            tol=tol, max_nodes=max_nodes)
            ok = res.status == 0
            mu_new = float(res.p[k]) if ok else float("nan")
            if ok:
                # strip the augmentation: a plain solution of the family at mu_new
                res = _solve_natural(fam, res.x, res.y[:-1], res.p[:k], mu_new, tol, max_nodes)
                ok = res.status == 0
            rec = ArclengthStep(s_total + h if ok else s_total, mu_new, ok, fam.cost(res, mu_new) if ok else float("nan"),
                                float(np.max(res.rms_residuals)) if res.rms_residuals is not None else float("inf"),
                                int(res.x.size), time.perf_counter() - tic)
            path.append(rec)
            bar.update(1)
            bar.set_postfix_str(f"step {len(path)}, mu = {mu_new:.4g}, residual {rec.residual:.1e}"
                                f"{'' if ok else ' (failed)'}")
            say(f"  s = {rec.s:.4g}: mu = {mu_new:.6g} {'converged' if ok else 'FAILED'}, residual "
                f"{rec.residual:.2e}, {rec.nodes} nodes")
            if ok:
                break
            h *= 0.5
            if h < ds_min:
                raise ContinuationError(f"pseudo-arclength stalled: step below {ds_min:g} after the last converged "
                                        f"mu = {mk:.6g} (last residual {rec.residual:.3e})", mk, rec.residual, path)
        s_total += h
        prev, cur = cur, (res, mu_new)
        ds = min(h * 1.5, ds_max)
        crossed = (mu_new - mu_stop) * (mk - mu_stop) <= 0
        if crossed and len(folds) >= folds_before_stop:
            near = cur if abs(mu_new - mu_stop) < abs(mk - mu_stop) else prev
            final = _solve_natural(fam, near[0].x, near[0].y, near[0].p[:k] if k else np.zeros(0), mu_stop, tol,
                                   max_nodes)
            if final.status != 0:
                raise ContinuationError(f"the final correction at mu = {mu_stop} failed: {final.message}", near[1],
                                        float(np.max(final.rms_residuals)), path)
            return final, path, folds
    raise ContinuationError(f"no crossing of mu = {mu_stop} within {max_steps} steps", cur[1], 0.0, path)
