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
...     return x, {"success": abs(x * x - mu) < 1e-3, "cost": x, "residual": abs(x * x - mu), "nodes": 1}
>>> x, path = natural_parameter(solve, 1.0, 1.0, 4.0, step=0.5)
>>> round(x, 3), path[-1].mu
(2.0, 4.0)
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass

__all__ = ["ContinuationStep", "ContinuationError", "natural_parameter"]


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
                      max_step: float | None = None, grow: float = 1.5, progress=None):
    """Carry a solution from ``mu0`` (where ``guess`` should already be close) to ``mu1``.

    Returns ``(solution at mu1, path)`` with ``path`` a list of :class:`ContinuationStep` (failed
    attempts included, ``accepted=False``).  ``progress`` (e.g. ``print``) receives one line per attempt.
    Raises :class:`ContinuationError` when the step falls below ``min_step`` (times |mu1 - mu0|).
    """
    if not step > 0 or not min_step > 0 or not grow >= 1:
        raise ValueError(f"step = {step}, min_step = {min_step} must be > 0 and grow = {grow} >= 1")
    span = mu1 - mu0
    if span == 0:
        raise ValueError("mu0 and mu1 are equal: nothing to continue")
    max_step = abs(span) if max_step is None else max_step
    path: list[ContinuationStep] = []

    def attempt(mu, g):
        t0 = time.perf_counter()
        sol, info = solve(mu, g)
        rec = ContinuationStep(float(mu), bool(info["success"]), float(info["cost"]), float(info["residual"]),
                               int(info["nodes"]), time.perf_counter() - t0)
        path.append(rec)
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
        trial = mu + direction * min(h, abs(mu1 - mu))
        new, rec = attempt(trial, sol)
        if rec.accepted:
            sol, mu = new, trial
            h = min(h * grow, max_step * abs(span))
        else:
            h *= 0.5
            if h < min_step * abs(span):
                raise ContinuationError(f"continuation stalled: step below {min_step:g} of the span after the "
                                        f"last converged mu = {mu:.6g} (last residual {rec.residual:.3e})",
                                        mu, rec.residual, path)
    return sol, path
