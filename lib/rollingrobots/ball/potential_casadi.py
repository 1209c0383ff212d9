"""The obstacles' potential (3.45), (3.46)/(3.47) in CasADi symbols, for the direct transcription
of :meth:`rollingrobots.ball.ball_maneuver.BallManeuver.direct` and the reduced Hessian of
:mod:`rollingrobots.ball.obstacle.second_order` (Putkaradze & Rogers, Section 3.5)."""

from __future__ import annotations

import numpy as np

__all__ = ["potential_sx", "obstacle_values"]


def potential_sx(prob, x, q=None):
    """The obstacles' potential (3.45) with (3.46) or (3.47) at the state symbols ``x`` (the
    contact point z = x[13:15]), in CasADi symbols: the direct transcription's and the reduced
    Hessian's (``rollingrobots.ball.obstacle.second_order``).  With ``q`` (CasADi symbols in
    the order of :func:`obstacle_values`) the obstacles' centres, radii, heights and widths are
    those symbols instead of ``prob``'s numbers (only their number and kinds come from ``prob``)."""
    import casadi as ca

    V = 0
    for j, ob in enumerate(prob.obstacles):
        cx, cy, radius, height, eps = (q[5 * j + i] for i in range(5)) if q is not None else (
            ob.center[0], ob.center[1], ob.radius, ob.height, ob.eps)
        dist = ca.sqrt((x[13] - cx) ** 2 + (x[14] - cy) ** 2)
        V += height * (0.5 * (1 + ca.tanh(-(dist - radius) / eps)) if ob.kind == "tanh"
                       else ca.fmax(0, radius - dist) ** 4)
    return V


def obstacle_values(prob) -> np.ndarray:
    """The numbers :func:`potential_sx` takes as its symbols ``q``: (centre x, centre y, radius,
    height, width) of each obstacle."""
    return np.array([v for ob in prob.obstacles for v in (*ob.center, ob.radius, ob.height, ob.eps)],
                    float)
