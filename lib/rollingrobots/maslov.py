"""Conjugate and focal times by the Maslov index of the Jacobi fields' Lagrangian plane.

A scale-free count beside the rank test of :mod:`rollingrobots.second_order`.  The n Jacobi
fields of :func:`rollingrobots.second_order.conjugate_times` (from dp(0) = I for a fixed end,
or ending in the end condition's plane for a partly free end) span a Lagrangian plane L(t) of
the 2n-dimensional space of (dx, dp), since the linearised canonical system is Hamiltonian
(Bonnard, Caillau & Trelat, ESAIM: COCV 13 (2007) 207-236, BCT07; Duistermaat, "On the Morse
index in variational calculus", Adv. Math. 21 (1976) 173-195, for the index as an intersection
number).  A conjugate (focal) time is where L(t) meets the vertical plane {dx = 0}, and its
multiplicity is the dimension of the intersection.  In coordinates (dx, dp) that are canonical
(Darboux: the symplectic form is dp . dx), an orthonormal basis [X; Y] of L(t) makes
U = X + iY unitary, and

    W(t) = (X + iY)(X - iY)^-1 = U U^T

is a symmetric unitary matrix that depends on the plane only, not on the basis.  X = Re U has
the singular values |cos(theta_j/2)|, e^{i theta_j} the eigenvalues of W, so L(t) meets the
vertical exactly where W has the eigenvalue -1, with the multiplicity of that eigenvalue.  The
count is the spectral flow of W through -1 (Arnold's and Maslov's index of a path of Lagrangian
planes against the vertical), which under the strengthened Legendre condition has one sign: every
crossing is positive (BCT07; Duistermaat 1976), and the index is their number with multiplicity.

Why it is trustworthy where the rank test is not: the rank test's matrix dx(t) has columns that
the flow makes nearly parallel (an unstable extremal spreads the fields by 1e6 and more, and
coordinates of different sizes add to it), so its singular values other than the vanishing one
fall to 1e-7 and are counted as multiplicity.  Here the basis is orthonormal at every step (QR,
which leaves the plane unchanged), the eigenvalues of a unitary matrix are perturbed by no more
than the perturbation of the matrix (Weyl's inequality for normal matrices), and the number of
crossings on a grid interval is an integer read off the winding of det W: with phi the sum of the
principal eigen-angles and Delta the sum of the small eigen-angles of W_k^H W_{k+1} (the motion
over the step),

    crossings of -1 on [t_k, t_{k+1}] (with direction) = (Delta - (phi_{k+1} - phi_k)) / (2 pi),

an integer to rounding (an interval is halved while any eigenvalue of W_k^H W_{k+1} turns by more
than ``MAX_STEP_ANGLE``).  Nothing is compared with a tolerance but the start of the search, where
the plane is the degenerate initial (or end) plane: the scan starts at the first point of a
geometric grid where no eigenvalue of W lies within ``START_TOL`` (in |cos(theta/2)|) of -1.
The coordinates must be canonical: the isotropy defect |X^T Y - Y^T X| of the orthonormal frame
(0 for a Lagrangian plane) is checked against ``ISOTROPY_TOL``.

>>> import numpy as np
>>> # harmonic oscillator, x' = -p, p' = x: the field from dp(0) = 1 is (-sin t, cos t)
>>> s = maslov_search(lambda t: np.array([[-np.sin(t)], [np.cos(t)]]), 7.0)
>>> [round(t / np.pi, 9) for t in s.times], s.multiplicities, s.directions
([1.0, 2.0], (1, 1), (1, 1))
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rollingrobots.second_order import trusted_start

__all__ = ["START_TOL", "ISOTROPY_TOL", "MAX_STEP_ANGLE", "END_TOL", "METHOD", "orthonormal_frame",
           "unitary_of", "MaslovSearch", "maslov_search", "flow_frame", "maslov_conjugate_times"]

# The search starts where every eigen-angle of W is this far from -1 in |cos(theta/2)| (the
# smallest singular value of the orthonormal frame's X): there the degenerate plane of the start
# (dx = 0 at t = 0, or the end plane's vertical part at T) has left the vertical.  The frame is
# known to ~1e-12 (DOP853 at 1e-12; the obstacle's Magnus frames on 2 and 4 sub-steps differ by
# 5e-13 in sigma, measured on the stub of trace 4), so 1e-9 leaves three decades, and a crossing
# that close to the start is the short arc that the theorem certifies (BCT07: under the
# strengthened Legendre condition the first conjugate time is positive).
START_TOL = 1e-9
# An orthonormal frame of a Lagrangian plane in canonical coordinates has X^T Y symmetric; the
# integration keeps it to ~1e-11 (measured 2e-13 to 2.5e-12 on the obstacle's readings, below
# 1e-12 on the oscillator); above 1e-6 the coordinates are not canonical or the fields are
# wrong, and W is not unitary.
ISOTROPY_TOL = 1e-6
# Largest eigen-angle of W_k^H W_{k+1} accepted on one grid interval before it is halved: the
# winding formula needs the motion of det W over the step to be that sum (it is, below pi/n);
# 0.5 rad keeps a factor 6 from pi.
MAX_STEP_ANGLE = 0.5
# The end of the scan is itself conjugate (focal) when an eigenvalue of W is this close to -1
# there (in |cos(theta/2)|): the same three decades above the frame's error as START_TOL.
END_TOL = 1e-9
METHOD = ("Maslov index of the Jacobi fields' Lagrangian plane (orthonormal frame; eigenvalue -1 "
          "of W = (X + iY)(X - iY)^-1, BCT07)")
_N_GRID = 1000          # uniform scan points, plus the caller's grid
_MAX_HALVINGS = 40


def orthonormal_frame(Z) -> np.ndarray:
    """The orthonormal basis Q (2n, n) of the column space of Z with Z = Q R, R's diagonal > 0
    (unique, and continuous in Z: the frame of a continuous plane is continuous).

    >>> import numpy as np
    >>> Q = orthonormal_frame(np.array([[2.0, 0.0], [0.0, 3.0], [0.0, 0.0], [0.0, 4.0]]))
    >>> bool(np.allclose(Q.T @ Q, np.eye(2))), [round(float(v), 6) + 0.0 for v in Q[:, 1]]
    (True, [0.0, 0.6, 0.0, 0.8])
    """
    return _orthonormal_frames(np.asarray(Z, dtype=float)[None])[0]


def _orthonormal_frames(Z) -> np.ndarray:
    """:func:`orthonormal_frame` of every frame of a stack Z (N, 2n, n), with its checks.  One
    LAPACK call a stack instead of one a frame: NumPy's stacked ``qr`` (as its ``svd`` and
    ``matmul`` below) loops the same routine over the matrices, so each frame gets the numbers it
    gets alone (tests/test_second_order_maslov.py compares them)."""
    Z = np.asarray(Z, dtype=float)
    if Z.ndim != 3 or Z.shape[1] != 2 * Z.shape[2] or not np.all(np.isfinite(Z)):
        raise ValueError(f"frame of shape {Z.shape[1:]} (valid: a finite (2n, n) matrix, the fields "
                         f"(dx; dp) as columns)")
    Q, R = np.linalg.qr(Z)
    d = np.sign(np.diagonal(R, axis1=-2, axis2=-1))
    if np.any(d == 0):
        raise ValueError("the fields' columns are linearly dependent (valid: a basis of an "
                         "n-dimensional plane)")
    return Q * d[:, None, :]


def unitary_of(Z):
    """(W, isotropy, sigma_min) of the plane spanned by Z (2n, n): W = (X + iY)(X - iY)^-1 for its
    orthonormal frame [X; Y], the defect max |X^T Y - Y^T X| and X's smallest singular value."""
    W, iso, sig = _unitaries(np.asarray(Z, dtype=float)[None])
    return W[0], float(iso[0]), float(sig[0])


def _unitaries(Z):
    """:func:`unitary_of` of every frame of a stack Z (N, 2n, n), as arrays (W (N, n, n),
    isotropy (N,), sigma_min (N,))."""
    Q = _orthonormal_frames(Z)
    n = Q.shape[-1]
    X, Y = Q[:, :n], Q[:, n:]
    U = X + 1j * Y
    W = U @ np.swapaxes(U, -1, -2)
    iso = np.max(np.abs(np.swapaxes(X, -1, -2) @ Y - np.swapaxes(Y, -1, -2) @ X), axis=(-2, -1))
    sig = np.linalg.svd(X, compute_uv=False)[:, -1]
    return W, iso, sig


def _angles(W) -> np.ndarray:
    return np.angle(np.linalg.eigvals(W))


def _winding(step, phi_a, phi_b):
    """(net, turn) of :func:`maslov_search`'s winding formula: ``step`` the eigen-angles of
    W_a^H W_b, ``phi_a``, ``phi_b`` the sums of W_a's and W_b's."""
    wind = (np.sum(step) - (phi_b - phi_a)) / (2.0 * np.pi)
    net = int(np.rint(wind))
    if abs(wind - net) > 1e-6:
        raise RuntimeError(f"winding {wind!r} is not an integer (valid: a unitary W, "
                           f"canonical coordinates)")
    return net, float(np.max(np.abs(step)))


def _windings(W) -> list:
    """(net, turn) from W[k] to W[k + 1] for a stack W (N, n, n): the eigenvalues of the stack at
    once, each the same as alone."""
    phi = [np.sum(a) for a in _angles(W)]
    steps = _angles(np.conj(np.swapaxes(W[:-1], -1, -2)) @ W[1:])
    return [_winding(steps[k], phi[k], phi[k + 1]) for k in range(len(steps))]


@dataclass
class MaslovSearch:
    """Crossings found in [start, L] of the scan variable u (t, or T - t backward): ``times``,
    their ``multiplicities`` and ``directions`` (+1: eigenvalue of W through -1 counterclockwise),
    the scanned ``u``, ``sigma_min`` (X's least singular value there, scale-free, |cos| of the
    eigen-angle closest to -1) and the largest ``isotropy`` defect."""
    times: tuple
    multiplicities: tuple
    directions: tuple
    start: float
    u: np.ndarray
    sigma_min: np.ndarray
    isotropy: float
    end_crossing: bool


def maslov_search(frame, L, *, grid=(), start=None, n_uniform: int = _N_GRID,
                  direction: int | None = None) -> MaslovSearch:
    """The crossings of the vertical by the plane spanned by ``frame(u)`` ((2n, n), columns
    (dx; dp) in canonical coordinates, any basis, continuous in u) for u in [start, L].

    ``start``: default the first u = L 2^-j (j = 60..1) where X's least singular value exceeds
    ``START_TOL``; a given one is refused when it is not.  ``grid``: extra scan points (the
    integrator's steps) on top of ``n_uniform`` (1000) uniform ones (0: the grid alone, for a
    frame that is costly off it; an interval on which W turns too far is halved either way).
    ``direction`` (+1 or -1): the sign every crossing has (+1 scanning forward in t under the
    strengthened Legendre condition, -1 scanning backward); an interval whose winding has the
    other sign is halved until it has not (or ``_MAX_HALVINGS`` times).  Why: the endpoints of
    an interval show only where W's eigenvalues are, not which way round they went; where the
    plane turns fast (an eigenvalue sweeping the circle in a fraction of the interval, as in
    badly scaled coordinates near a horizontal crossing) the short way back through -1 is what
    the endpoints suggest, and the halving finds the sweep.  A full turn inside one interval is
    invisible at any sampling of its ends: the grid must resolve the plane's motion.  A crossing
    is located by bisection on the winding count from its interval's left end (to 1e-14 L); its
    multiplicity is the winding count of its interval.  A crossing at L (within ``END_TOL``) is listed (as L) with multiplicity the
    number of singular values of X below ``END_TOL``, and flagged ``end_crossing``.
    """
    L = float(L)
    if not (np.isfinite(L) and L > 0):
        raise ValueError(f"L = {L!r} is out of range (valid: a finite number > 0)")
    cache = {}

    def ev(u):
        if u not in cache:
            cache[u] = unitary_of(frame(u))
        return cache[u]

    start = trusted_start(L, lambda u: ev(u)[2], START_TOL, start, name="start",
                          measure="X's least singular value", tol_name="START_TOL",
                          why="the plane meets the vertical; valid: a start off it")
    if isinstance(n_uniform, bool) or not isinstance(n_uniform, (int, np.integer)) or n_uniform < 0:
        raise ValueError(f"n_uniform = {n_uniform!r} is out of range (valid: an integer >= 0)")
    us = np.unique(np.concatenate([[start, L], np.linspace(start, L, int(n_uniform)),
                                   [g for g in grid if start < g < L]]))
    if direction not in (None, 1, -1):
        raise ValueError(f"direction = {direction!r} is out of range (valid: None, 1, -1)")
    crossings = []          # (u_left, u_right, net)

    def winding(Wa, Wb):
        """(net crossings of -1 from Wa to Wb, largest step eigen-angle): the winding formula."""
        return _winding(_angles(Wa.conj().T @ Wb), np.sum(_angles(Wa)), np.sum(_angles(Wb)))

    def scan(a, b, Wa, Wb, depth, measured=None):
        net, turn = measured or winding(Wa, Wb)
        wrong_way = direction is not None and net * direction < 0
        if turn > MAX_STEP_ANGLE or (wrong_way and depth < _MAX_HALVINGS):
            if depth >= _MAX_HALVINGS:
                raise RuntimeError(f"W turns by {turn:.3g} rad on [{a!r}, {b!r}] after {depth} "
                                   f"halvings (valid: a frame continuous in u)")
            m = 0.5 * (a + b)
            Wm = ev(m)[0]
            scan(a, m, Wa, Wm, depth + 1)
            scan(m, b, Wm, Wb, depth + 1)
            return
        if net:
            crossings.append((a, b, net))

    def locate(a, b):
        """Bisection on the crossings' count from a: the first u where it is no longer 0."""
        lo, hi, Wlo = a, b, ev(a)[0]
        while hi - lo > 1e-14 * L:
            m = 0.5 * (lo + hi)
            if m in (lo, hi):
                break
            if winding(Wlo, ev(m)[0])[0] == 0:
                lo, Wlo = m, ev(m)[0]
            else:
                hi = m
        return 0.5 * (lo + hi)

    # the scan points at once (what ev and winding give one at a time, the same numbers)
    fresh = [u for u in us if u not in cache]
    if fresh:
        Z = np.array([np.asarray(frame(u), dtype=float) for u in fresh])
        for u, W, i, sg in zip(fresh, *_unitaries(Z)):
            cache[u] = (W, float(i), float(sg))
    vals = [cache[u] for u in us]
    iso = max(v[1] for v in vals)
    if iso > ISOTROPY_TOL:
        raise ValueError(f"the frame is not Lagrangian: |X^T Y - Y^T X| = {iso:.3g} > ISOTROPY_TOL "
                         f"= {ISOTROPY_TOL:g} (valid: fields of a Hamiltonian system in canonical "
                         f"(Darboux) coordinates)")
    for k, measured in enumerate(_windings(np.array([v[0] for v in vals]))):
        scan(us[k], us[k + 1], vals[k][0], vals[k + 1][0], 0, measured)
    end = vals[-1][2] < END_TOL
    times, mult, dirs = [], [], []
    for a, b, net in sorted(crossings):
        if end and b == us[-1] and ev(a)[2] > END_TOL:
            continue            # the eigenvalue reaching -1 at L: the end crossing below
        times.append(float(locate(a, b)))
        mult.append(abs(net))
        dirs.append(int(np.sign(net)))
    if end:
        times.append(L)
        X = orthonormal_frame(frame(L))[: vals[-1][0].shape[0]]
        mult.append(int(np.sum(np.linalg.svd(X, compute_uv=False) < END_TOL)))
        dirs.append(0)
    return MaslovSearch(times=tuple(times), multiplicities=tuple(mult), directions=tuple(dirs),
                        start=float(start), u=us, sigma_min=np.array([v[2] for v in vals]),
                        isotropy=float(iso), end_crossing=bool(end))


def flow_frame(flow, *, end_projection=None, end_hessian=None):
    """(frame(u), L, backward) of a :class:`rollingrobots.second_order.JacobiFlow`: for a fixed
    end the fields from dp(0) = I at t = u; with ``end_projection`` (and ``end_hessian``) the
    fields ending in the end plane B of :func:`rollingrobots.second_order.conjugate_times`, at
    t = T - u (``backward``)."""
    from rollingrobots import second_order as so

    n, T = flow.n, flow.T
    if end_projection is None:
        if end_hessian is not None:
            raise ValueError("end_hessian given with a fixed end (valid: with end_projection)")
        return (lambda u: flow.fundamental(u)[:, n:]), T, False
    W, V = so._end_spaces(end_projection, n)
    B = np.zeros((2 * n, n))
    B[:n, :V.shape[1]], B[n:, V.shape[1]:] = V, W
    if end_hessian is not None:
        B[n:, :V.shape[1]] = so._end_hessian(end_hessian, n) @ V
    back = np.linalg.solve(flow.fundamental(T), B)
    return (lambda u: flow.fundamental(T - u) @ back), T, True


def maslov_conjugate_times(flow, *, end_projection=None, end_hessian=None, start=None):
    """:func:`rollingrobots.second_order.conjugate_times` by the Maslov count: the same
    conjugate (fixed end) or focal (``end_projection``, ``end_hessian``) times of a
    :class:`rollingrobots.second_order.JacobiFlow`, in t, with the :class:`MaslovSearch` (in the
    scan variable u: t, or T - t for a partly free end).  Returns (times, multiplicities, search),
    times increasing; a crossing at the far end of the scan is t = T forward, t = 0 backward
    (listed as T, as the rank test does: the second variation is degenerate).

    >>> import numpy as np
    >>> from rollingrobots.second_order import jacobi_fields
    >>> flow = jacobi_fields(lambda t, x, p: (-p, x), [0.0], [1.0], 2.0,
    ...                      jacobian=lambda t, x, p: np.array([[0.0, -1.0], [1.0, 0.0]]))
    >>> times, mult, _ = maslov_conjugate_times(flow, end_projection=np.eye(1))
    >>> [round(t, 9) for t in times], mult      # free end: T - pi/2
    ([0.429203673], (1,))
    """
    frame, T, backward = flow_frame(flow, end_projection=end_projection, end_hessian=end_hessian)
    steps = np.asarray(flow.steps if flow.steps is not None else (), dtype=float)
    search = maslov_search(frame, T, grid=(T - steps) if backward else steps, start=start,
                           direction=-1 if backward else 1)
    if not backward:
        return search.times, search.multiplicities, search
    found = sorted((T - u if u < T else T, m) for u, m in zip(search.times, search.multiplicities))
    return tuple(t for t, _ in found), tuple(m for _, m in found), search
