"""The Riccati test of the accessory problem: no focal time on [0, T] when the Riccati solution
stays bounded (Bonnard, Caillau & Trelat, ESAIM: COCV 13 (2007); the Jacobi equation's
Lagrangian plane carried as the graph of K, not as a basis of it).

Added beside :mod:`rollingrobots.second_order` (whose Jacobi fields and tolerances it uses) for
problems whose Jacobi fields lose independence on a long arc (the yoke robot's maneuver).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from rollingrobots.second_order import ATOL, RTOL, _finite, _horizon
from rollingrobots.so3 import hat

__all__ = ["RICCATI_BLOWUP", "accessory_matrix", "riccati", "RiccatiSolution"]

#: The Riccati solution K(t) is called blown up where |K(t)|_F exceeds this multiple of
#: max(1, |K(T)|_F).  Near a focal time t* it grows like 1/(a |t - t*|) (a the size of the
#: Jacobi equation's A_12 block), so it passes any bound, and this one places the reported time
#: within ~1e-8 / a of t* (and where DOP853 stops first, its last step is reported); a solution
#: that stays bounded on the book's problems stays within a factor 10 of that scale (the yoke
#: maneuver's largest |K| is |K(T)| itself).  Eight decades separate the two behaviours.
RICCATI_BLOWUP = 1e8


def accessory_matrix(flow, field, jacobian):
    """t -> A(t), the (2n, 2n) matrix of the Jacobi equation (dx, dp)' = A (dx, dp) along the
    extremal of ``flow`` (any object with ``state(t)``, ``n`` and ``group`` as
    :class:`rollingrobots.second_order.JacobiFlow`), in the chart of
    :func:`rollingrobots.second_order.jacobi_fields`: on SO(3) x R^k ``jacobian``'s derivative in
    (xi, y, p) plus the chart's own term -/+ hat(omega) xi, omega from ``field``.

    >>> import numpy as np
    >>> from rollingrobots.second_order import jacobi_fields
    >>> flow = jacobi_fields(lambda t, x, p: (-p, x), [0.0], [1.0], 1.0)
    >>> A = accessory_matrix(flow, lambda t, x, p: (-p, x),
    ...                      lambda t, x, p: np.array([[0.0, -1.0], [1.0, 0.0]]))
    >>> A(0.5).tolist()
    [[0.0, -1.0], [1.0, 0.0]]
    """
    n, group = int(flow.n), flow.group

    def A(t):
        st = flow.state(t)
        # the field first: a caller may compute the Jacobian with it and keep it for this call
        om = None if group is None else np.ravel(field(t, *st)[0])
        M = np.array(jacobian(t, *st), dtype=float)
        if M.shape != (2 * n, 2 * n):
            raise ValueError(f"jacobian returned shape {M.shape} (valid: ({2 * n}, {2 * n}))")
        if group is not None:
            M[:3, :3] += -hat(om) if group == "left" else hat(om)
        return M
    return A


@dataclass
class RiccatiSolution:
    """K(t) of :func:`rollingrobots.riccati.riccati` on [t_end, T]: DOP853's steps ``t`` (from T down), |K(t)|_F there,
    ``blow_up_time`` (None: bounded on [0, T]), K(0) when bounded, the blow-up ``bound`` used."""
    t: np.ndarray
    norm: np.ndarray
    blow_up_time: float | None
    K0: np.ndarray | None
    bound: float

    @property
    def bounded(self) -> bool:
        """True when K stayed below ``bound`` on all of [0, T]: no focal time in [0, T]."""
        return self.blow_up_time is None


def riccati(A, T, K_T, *, breakpoints=(), rtol=None, atol=None) -> RiccatiSolution:
    """Integrate the Riccati equation of the accessory problem backward from K(T) = ``K_T`` to 0.

    The Jacobi fields that end on the plane dp(T) = K_T dx(T) span, at each t, a plane with a
    frame (X, P)(t) solving (X, P)' = A (X, P); while X(t) is invertible the plane is the graph
    dp = K dx of K = P X^-1, and K solves

        K' = A_21 + A_22 K - K A_11 - K A_12 K,          K(T) = K_T

    (A_ij the n x n blocks of ``A(t)``, :func:`rollingrobots.riccati.accessory_matrix`).  K blows up exactly where X(t)
    is singular: where a Jacobi field with dx(t) = 0 meets the end condition, a focal time.  No
    symmetry is assumed: in a trivialised chart of SO(3) the plane is Lagrangian for a
    non-canonical form and K is not symmetric, but X's invertibility does not depend on the chart.

    The certificate (Bryson & Ho, *Applied Optimal Control* (1975), Ch. 6; BCT07): with a fixed
    initial point and strict Legendre, K bounded on [0, T] makes the second variation of the
    problem with terminal cost Hessian K_T positive definite (the Legendre-Clebsch completion of
    the square leaves int |H_uu^1/2 (du - feedback dx)|^2, zero only for dx = 0).  An end
    manifold {c = 0} with multipliers nu is covered by the penalised end
    K_T = S + c_pen C^T C (S, C as in :func:`rollingrobots.second_order.conjugate_times`'s ``end_hessian``; C = dc): its
    second variation equals the constrained one on the end's tangent space, so a bounded K for
    one c_pen > 0 certifies no focal time in (0, T] and index 0 for the constrained problem; as
    c_pen grows the blow-up time tends to the constrained focal time (a test, not the count).

    ``breakpoints``: times in (0, T) where A(t) has a kink (nodes of a multiple shooting); the
    integration stops there.  ``rtol``, ``atol`` as in :func:`rollingrobots.second_order.jacobi_fields`.  A blow-up is
    |K|_F > :data:`rollingrobots.riccati.RICCATI_BLOWUP` max(1, |K_T|_F), or DOP853 failing to step on.

    >>> import numpy as np
    >>> # harmonic oscillator, K' = 1 + K^2, terminal cost x(T)^2 / 2 (K_T = 1):
    >>> # K = tan(t - T + pi/4) blows up at T - 3 pi / 4
    >>> A = lambda t: np.array([[0.0, -1.0], [1.0, 0.0]])
    >>> sol = riccati(A, 3.0, np.eye(1))
    >>> round(3.0 - sol.blow_up_time, 6), round(3 * np.pi / 4, 6)
    (2.356194, 2.356194)
    """
    T = _horizon(T)
    K_T = _finite(K_T, "K_T")
    if K_T.ndim != 2 or K_T.shape[0] != K_T.shape[1] or K_T.shape[0] == 0:
        raise ValueError(f"K_T has shape {K_T.shape} (valid: a square (n, n) matrix, n >= 1)")
    n = K_T.shape[0]
    for name, tol in (("rtol", rtol), ("atol", atol)):
        if tol is not None and not (isinstance(tol, (int, float)) and 0.0 < tol < 1.0):
            raise ValueError(f"{name} = {tol!r} is out of range (valid: None or a number in (0, 1))")
    cuts = _finite(list(breakpoints), "breakpoints").ravel()
    if np.any((cuts <= 0.0) | (cuts >= T)):
        raise ValueError(f"breakpoints = {cuts.tolist()!r} are out of range (valid: inside (0, {T}))")
    bound = RICCATI_BLOWUP * max(1.0, float(np.linalg.norm(K_T)))

    def rhs(t, k):
        M = np.asarray(A(t), dtype=float)
        if M.shape != (2 * n, 2 * n):
            raise ValueError(f"A(t = {t:g}) has shape {M.shape} (valid: ({2 * n}, {2 * n}))")
        K = k.reshape(n, n)
        A11, A12, A21, A22 = M[:n, :n], M[:n, n:], M[n:, :n], M[n:, n:]
        return (A21 + A22 @ K - K @ A11 - K @ A12 @ K).ravel()

    def blown(t, k):
        return float(np.linalg.norm(k)) - bound
    blown.terminal = True

    edges = np.r_[T, np.sort(np.unique(cuts))[::-1], 0.0]
    ts, norms, k = [T], [float(np.linalg.norm(K_T))], K_T.ravel().copy()
    for a, b in zip(edges[:-1], edges[1:]):
        sol = solve_ivp(rhs, (a, b), k, method="DOP853", events=blown,
                        rtol=RTOL if rtol is None else rtol, atol=ATOL if atol is None else atol)
        ts.extend(sol.t[1:].tolist())
        norms.extend(np.linalg.norm(sol.y[:, 1:], axis=0).tolist())
        if sol.status == 1:                 # the blow-up event
            return RiccatiSolution(t=np.array(ts), norm=np.array(norms),
                                   blow_up_time=float(sol.t_events[0][0]), K0=None, bound=bound)
        if sol.status != 0:                 # DOP853 cannot step on: K grows too fast to follow
            return RiccatiSolution(t=np.array(ts), norm=np.array(norms),
                                   blow_up_time=float(sol.t[-1]), K0=None, bound=bound)
        k = sol.y[:, -1]
    return RiccatiSolution(t=np.array(ts), norm=np.array(norms), blow_up_time=None,
                           K0=k.reshape(n, n), bound=bound)
