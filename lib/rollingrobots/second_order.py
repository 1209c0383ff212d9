"""Second-order conditions of a normal extremal: Legendre, Jacobi fields, conjugate times, Morse index.

The method is the one of Bonnard, Caillau & Trelat, "Second order optimality conditions in the
smooth case and applications in optimal control", ESAIM: COCV 13 (2007) 207-236 (BCT07 below;
the COTCOT algorithm), for a normal extremal of a *regular* Hamiltonian.  Convention of the book (the
disk's (3.20)): H(x, p, u) = L(x, u) + p . f(x, u), minimised in u, so the strengthened Legendre
condition is H_uu > 0 and, with u eliminated, the extremal solves x' = H_p, p' = -H_x.

1. :func:`legendre`: the least eigenvalue of H_uu along the extremal, and where.
2. :func:`jacobi_fields`: the extremal and its variational equations (dx, dp)' = A (dx, dp), from
   (dx(0), dp(0)) = (0, I) (a fixed initial point), DOP853 at rtol = atol = 1e-12.  A is the
   caller's Jacobian of the canonical system (the book's generated one); central differences only
   when none is given, and the result says so.
3. :func:`conjugate_times`: for a fixed end point the zeros of det dx(t)/dp(0) for t > 0
   (BCT07's rank test of the extremal flow); for a partly free end with tangent space V (a
   projection P onto it) and no terminal cost, the focal times: the t in (0, T) where a Jacobi
   field ending in V x V^perp has dx(t) = 0.
4. The Morse index: the number of conjugate times in (0, T) with multiplicity (the Morse index
   theorem, as in BCT07); ``local_minimum`` when Legendre holds strictly and none is in (0, T].

On SO(3) x R^k the state is (R, y), the costate p = (mu, p_y) in R^n, n = 3 + k, and the
variations are trivialised (R varied as R Exp(xi) for ``"left"``, Exp(xi) R for ``"right"``, the
Sphero's convention), so the Jacobian is square in the group's dimension (not on R's 9 entries).

No invented roots: near t = 0 the determinant vanishes to high order and its sign is rounding.
The test uses the matrix with each column j divided by the norm of the whole Jacobi field
(dx, dp)(t) e_j (the determinant keeps its sign, |det| <= 1), and its smallest singular value
sigma.  That norm never vanishes (the flow's Jacobian is invertible), so a column that is 0 at a
conjugate time (n = 1, or a field along an axis) is not blown up to unit length as by its own
norm, and sigma measures singularity against the field's size, the scale of its integration
error.  A sign is trusted only where sigma > SIGMA_TOL.  The search starts at t_min, the first
point of a geometric grid T 2^-j where sigma > SIGMA_TOL (or the caller's t_min, refused if
sigma <= SIGMA_TOL there).  Below t_min the matrix is singular to rounding and the numbers
decide nothing: there the certificate is the theorem that under the strengthened Legendre
condition the first conjugate time is positive (BCT07), and t_min is reported
(:class:`ConjugateSearch`) so the caller can compare it with the time scale.  Past t_min a root is a
sign change refined by brentq, or a minimum of sigma (an even multiplicity, where the sign does
not change), and it is kept only if sigma falls below SIGMA_TOL there; its multiplicity is the
number of singular values below MULTIPLICITY_TOL.

>>> import numpy as np
>>> # harmonic oscillator min int (u^2 - x^2)/2, x' = u:
>>> # H = -p^2/2 - x^2/2, x' = -p, p' = x
>>> field = lambda t, x, p: (-p, x)
>>> A = lambda t, x, p: np.array([[0.0, -1.0], [1.0, 0.0]])
>>> res = second_order(field, [0.0], [1.0], 7.0, lambda t, x, p: np.eye(1), jacobian=A)
>>> ([round(tc / np.pi, 9) for tc in res.conjugate_times],
...  res.morse_index, res.local_minimum)
([1.0, 2.0], 2, False)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from rollingrobots.so3 import expm_so3, hat, is_rotation

__all__ = ["RTOL", "ATOL", "FD_STEP", "SIGMA_TOL", "MULTIPLICITY_TOL", "END_RTOL", "LEGENDRE_RTOL",
           "PROJECTION_TOL", "METHOD", "legendre", "jacobi_fields", "JacobiFlow", "find_conjugate_times",
           "conjugate_times", "ConjugateSearch", "second_order", "SecondOrder", "trusted_start"]

# Tolerances of DOP853 for the extremal and its Jacobi fields: near the double-precision floor,
# so that the column-scaled Jacobian is known to ~1e-11 over the book's horizons.
RTOL = 1e-12
ATOL = 1e-12
# Central differences of the vector field: h = eps^(1/3) max(1, |z_j|) balances the O(h^2)
# truncation against the eps/h rounding (Nocedal & Wright, Numerical Optimization, Ch. 8).
FD_STEP = float(np.finfo(float).eps) ** (1.0 / 3.0)
# A sign of the scaled determinant is trusted, and a conjugate time accepted, by comparing the
# smallest singular value of the column-scaled Jacobian with this: the matrix is integrated to
# ~1e-12 (RTOL, ATOL), and 1e-8 leaves four decades for the growth of that error along the flow.
SIGMA_TOL = 1e-8
# Multiplicity at a root: singular values below this count.  The vanishing ones are at the
# integration's accuracy (~1e-11); the others are O(1) (unit columns) unless two conjugate times
# lie closer than ~1e-6 of each other.
MULTIPLICITY_TOL = 1e-6
# A root within END_RTOL T of T is the end point itself (conjugate at T: not counted in the index,
# but no strict minimum); roots are located to ~1e-11 T, so 1e-9 leaves a margin of 100.
END_RTOL = 1e-9
# Strict Legendre: least eigenvalue of H_uu above this fraction of its largest (below it H_uu is
# singular to the rounding of a generated expression, ~1e-16 relative, with a wide margin).
LEGENDRE_RTOL = 1e-10
# A projection P onto the end condition's tangent space: symmetric and idempotent to this.
PROJECTION_TOL = 1e-10
METHOD = "Jacobi-field rank test (COTCOT, Bonnard, Caillau & Trelat 2007)"
_N_GRID = 1000          # uniform search points on [t_min, T], plus DOP853's own steps
_N_GEOMETRIC = 60       # t_min is sought on T 2^-j, j = 60..1 (down to ~1e-18 T)


def _finite(a, name: str) -> np.ndarray:
    arr = np.asarray(a, dtype=float)
    if not np.all(np.isfinite(arr)):
        shown = arr.tolist() if arr.size <= 16 else f"an array {arr.shape} with a NaN or inf"
        raise ValueError(f"{name} = {shown} is out of range (valid: finite numbers, no NaN or inf)")
    return arr


def _check_tolerances(rtol, atol) -> None:
    """DOP853's ``rtol``, ``atol`` of :func:`jacobi_fields`: None or a number in (0, 1)."""
    for name, tol in (("rtol", rtol), ("atol", atol)):
        if tol is not None and not (isinstance(tol, (int, float)) and 0.0 < tol < 1.0):
            raise ValueError(f"{name} = {tol!r} is out of range (valid: None or a number in (0, 1))")


def _horizon(T) -> float:
    try:
        T = float(T)
    except (TypeError, ValueError):
        raise ValueError(f"T = {T!r} is out of range (valid: a finite number T > 0)") from None
    if not (np.isfinite(T) and T > 0):
        raise ValueError(f"T = {T!r} is out of range (valid: a finite number T > 0)")
    return T


def _eigen_range(H_uu, t_grid):
    """(least eigenvalue, its t, largest |eigenvalue|) of the symmetric part of H_uu on t_grid."""
    ts = _finite(t_grid, "t_grid").ravel()
    if ts.size == 0:
        raise ValueError("t_grid = [] is out of range (valid: at least one time)")
    least, where, big = np.inf, float(ts[0]), 0.0
    for t in ts:
        H = np.asarray(H_uu(float(t)), dtype=float)
        H = H.reshape(1, 1) if H.ndim == 0 else H
        if H.ndim != 2 or H.shape[0] != H.shape[1]:
            raise ValueError(f"H_uu(t = {t:g}) has shape {H.shape} (valid: a square (m, m) matrix)")
        _finite(H, f"H_uu(t = {t:g})")
        lam = np.linalg.eigvalsh(0.5 * (H + H.T))
        big = max(big, float(np.max(np.abs(lam))))
        if lam[0] < least:
            least, where = float(lam[0]), float(t)
    return least, where, big


def legendre(H_uu, t_grid):
    """The least eigenvalue of H_uu(t) over ``t_grid`` and the t where it is reached.

    The strengthened Legendre condition (BCT07's standing assumption) is that it be > 0.
    ``H_uu`` is a callable of t returning a square symmetric (m, m) matrix.

    >>> import numpy as np
    >>> legendre(lambda t: np.diag([1.0 + t, 2.0 - t]), np.linspace(0.0, 1.5, 4))
    (0.5, 1.5)
    """
    least, where, _ = _eigen_range(H_uu, t_grid)
    return least, where


@dataclass
class JacobiFlow:
    """An extremal and its Jacobi fields on [0, T] (dense output of one DOP853 run).

    ``jacobian`` is ``"caller"`` or ``"central differences"``; ``group`` is None (R^n) or the
    trivialisation ("left" or "right") of the rotation; ``n`` the dimension of x (and of p).
    """
    sol: object
    T: float
    n: int
    group: str | None
    jacobian: str
    steps: np.ndarray = None      # DOP853's step times (added to the search grid)

    def state(self, t):
        """(x, p) at t, or (R, y, p) on SO(3) x R^k."""
        z = self.sol(t)
        if self.group is None:
            return z[:self.n], z[self.n:2 * self.n]
        return z[:9].reshape(3, 3), z[9:9 + self.n - 3], z[6 + self.n:6 + 2 * self.n]

    def fundamental(self, t):
        """The (2n, 2n) fundamental matrix of the variational equations, identity at t = 0."""
        off = 2 * self.n + (6 if self.group else 0)
        return self.sol(t)[off:].reshape(2 * self.n, 2 * self.n)

    def variations(self, t):
        """(dx(t), dp(t)), each (n, n): column j is the Jacobi field with dp(0) = e_j."""
        Phi = self.fundamental(t)
        return Phi[:self.n, self.n:], Phi[self.n:, self.n:]


def _central_jacobian(F, t, R, w, group):
    """Central differences of (omega, w') or z' in the chart (xi, w) or z, column by column."""
    m = w.size + (3 if group else 0)
    A = np.empty((m, m))
    for j in range(m):
        if group and j < 3:
            h = FD_STEP
            E = [expm_so3(s * h * np.eye(3)[j]) for s in (1.0, -1.0)]
            Rs = [R @ e for e in E] if group == "left" else [e @ R for e in E]
            plus, minus = F(t, Rs[0], w), F(t, Rs[1], w)
        else:
            k = j - 3 if group else j
            h = FD_STEP * max(1.0, abs(w[k]))
            wp, wm = w.copy(), w.copy()
            wp[k] += h
            wm[k] -= h
            plus, minus = F(t, R, wp), F(t, R, wm)
        A[:, j] = (plus - minus) / (2.0 * h)
    return A


def jacobi_fields(field, x0, p0, T, *, jacobian=None, R0=None, trivialisation="left", rtol=None,
                  atol=None):
    """Integrate the extremal from (x0, p0) and its Jacobi fields from (dx, dp)(0) = (0, I) to T.

    R^n: ``field(t, x, p) -> (x', p')`` (that is (H_p, -H_x)); ``jacobian(t, x, p)`` the (2n, 2n)
    matrix d(x', p')/d(x, p).  SO(3) x R^k (``R0`` given, ``x0`` = y in R^k, ``p0`` = (mu, p_y) in
    R^{3+k}): ``field(t, R, y, p) -> (omega, y', p')`` with R' = R hat(omega) (``"left"``) or
    hat(omega) R (``"right"``), and ``jacobian(t, R, y, p)`` the (2n, 2n) derivative of
    (omega, y', p') in (xi, y, p), R varied as R Exp(xi) or Exp(xi) R; the chart's own term
    -/+ hat(omega) xi is added here (the linearised canonical system of BCT07).
    Without ``jacobian`` it is taken by central differences (:data:`FD_STEP`).
    ``rtol``, ``atol``: DOP853's tolerances instead of :data:`RTOL`, :data:`ATOL` (each a finite
    number in (0, 1)); two runs at different tolerances estimate the fields' integration error.
    ``field`` may also be a :class:`rollingrobots.second_order_compiled.CompiledSystem` (then
    no ``jacobian``): the same integration with the whole right-hand side in one compiled call.

    >>> import numpy as np
    >>> flow = jacobi_fields(lambda t, x, p: (-p, x), [0.0], [1.0], np.pi / 2)
    >>> dx, dp = flow.variations(np.pi / 2)
    >>> round(float(dx[0, 0]), 9), flow.jacobian     # dx = -sin t
    (-1.0, 'central differences')
    """
    if hasattr(field, "compiled_jacobi_fields"):    # a CompiledSystem (its module imports this one)
        return field.compiled_jacobi_fields(x0, p0, T, jacobian=jacobian, R0=R0,
                                            trivialisation=trivialisation, rtol=rtol, atol=atol)
    T = _horizon(T)
    _check_tolerances(rtol, atol)
    p0 = _finite(p0, "p0").ravel()
    x0 = _finite(x0, "x0").ravel()
    n = p0.size
    if R0 is None:
        if x0.size != n or n == 0:
            raise ValueError(f"x0 has {x0.size} entries and p0 {n} (valid: the same number, >= 1)")
        group = None
        z0 = np.concatenate([x0, p0])

        def F(t, R, w):
            dx, dp = field(t, w[:n], w[n:])
            return np.concatenate([np.ravel(dx), np.ravel(dp)])
    else:
        if trivialisation not in ("left", "right"):
            raise ValueError(f"trivialisation = {trivialisation!r} is out of range (valid: 'left', 'right')")
        R0 = _finite(R0, "R0")
        if R0.shape != (3, 3) or not is_rotation(R0, atol=1e-9):
            raise ValueError(f"R0 = {R0.tolist()!r} is out of range (valid: a rotation matrix, 3 x 3)")
        if x0.size != n - 3:
            raise ValueError(f"x0 (y) has {x0.size} entries and p0 {n} (valid: len(p0) = 3 + len(y))")
        group = trivialisation
        z0 = np.concatenate([R0.ravel(), x0, p0])

        def F(t, R, w):
            om, dy, dp = field(t, R, w[:n - 3], w[n - 3:])
            return np.concatenate([np.ravel(om), np.ravel(dy), np.ravel(dp)])

    def rhs(t, Y):
        if group is None:
            R, w = None, Y[:2 * n]
        else:
            R, w = Y[:9].reshape(3, 3), Y[9:6 + 2 * n]
        v = F(t, R, w)
        if jacobian is None:
            A = _central_jacobian(F, t, R, w, group)
        elif group is None:
            A = np.array(jacobian(t, w[:n], w[n:]), dtype=float)
        else:
            A = np.array(jacobian(t, R, w[:n - 3], w[n - 3:]), dtype=float)
        if A.shape != (2 * n, 2 * n):
            raise ValueError(f"jacobian returned shape {A.shape} (valid: ({2 * n}, {2 * n}))")
        if not (np.all(np.isfinite(v)) and np.all(np.isfinite(A))):
            raise ValueError(f"the canonical system is not finite at t = {t!r} (valid: finite "
                             f"field and Jacobian along the extremal)")
        Phi = Y[-4 * n * n:].reshape(2 * n, 2 * n)
        if group is None:
            head = v
        else:
            om = v[:3]
            A[:3, :3] += -hat(om) if group == "left" else hat(om)
            dR = R @ hat(om) if group == "left" else hat(om) @ R
            head = np.concatenate([dR.ravel(), v[3:]])
        return np.concatenate([head, (A @ Phi).ravel()])

    # the whole fundamental matrix (the fields from dx(0) = I too): a partly free end needs it
    sol = solve_ivp(rhs, (0.0, T), np.concatenate([z0, np.eye(2 * n).ravel()]), method="DOP853",
                    rtol=RTOL if rtol is None else rtol, atol=ATOL if atol is None else atol,
                    dense_output=True)
    if not sol.success:
        raise RuntimeError(f"the Jacobi fields did not integrate to T = {T}: {sol.message}")
    return JacobiFlow(sol=sol.sol, T=T, n=n, group=group, steps=np.asarray(sol.t),
                      jacobian="caller" if jacobian is not None else "central differences")


def _end_spaces(P, n):
    """(W, V): orthonormal bases of the end tangent space's complement and of the space itself."""
    if P is None:
        return np.eye(n), np.zeros((n, 0))
    P = np.asarray(P, dtype=float)
    if P.ndim != 2 or P.shape != (n, n):
        raise ValueError(f"end_projection has shape {P.shape} (valid: a square ({n}, {n}) projection)")
    _finite(P, "end_projection")
    if np.max(np.abs(P - P.T)) > PROJECTION_TOL or np.max(np.abs(P @ P - P)) > PROJECTION_TOL:
        raise ValueError(f"end_projection = {P.tolist()!r} is out of range (valid: P = P^T = P^2 "
                         f"to {PROJECTION_TOL:g}, the orthogonal projection onto the end tangent space)")
    lam, Q = np.linalg.eigh(P)
    return Q[:, lam < 0.5], Q[:, lam >= 0.5]


def _end_hessian(S, n):
    """The (n, n) end Hessian of :func:`conjugate_times`, checked."""
    S = np.asarray(S, dtype=float)
    if S.ndim != 2 or S.shape != (n, n):
        raise ValueError(f"end_hessian has shape {S.shape} (valid: a square ({n}, {n}) matrix)")
    return _finite(S, "end_hessian")


def _golden_minimum(f, a, b, xtol):
    """Golden-section minimum of a unimodal f on [a, b] to ``xtol``.  Not scipy's bounded Brent:
    its relative floor sqrt(eps)|x| would leave sigma ~ 1e-8 at an even root (sigma ~ |t - t*|)."""
    g = (np.sqrt(5.0) - 1.0) / 2.0
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(c), f(d)
    while b - a > xtol:
        if fc <= fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(d)
    return 0.5 * (a + b)


@dataclass
class ConjugateSearch:
    """Conjugate times found in [t_min, T] with their multiplicities, and the scanned curves."""
    times: tuple
    multiplicities: tuple
    t_min: float
    t: np.ndarray
    scaled_det: np.ndarray
    sigma_min: np.ndarray
    from_end: bool = False      # True: searched backward from T, t_min is the arc before T


def _scaled(Mt, norms):
    """(det, singular values) of Mt with column j divided by norms[j] > 0."""
    Ms = Mt / norms
    return float(np.linalg.det(Ms)), np.linalg.svd(Ms, compute_uv=False)


def _scaled_stack(pairs, ts):
    """(det, least singular value) of :func:`_scaled` at every (M, column scales) of ``pairs``
    (evaluated at ``ts``, named in the error), as two arrays."""
    Ms = np.array([np.asarray(Mt, dtype=float) for Mt, _ in pairs])
    norms = np.array([np.asarray(nm, dtype=float) for _, nm in pairs])
    bad = np.flatnonzero(np.any(~np.isfinite(norms) | (norms <= 0.0), axis=-1))
    if bad.size:
        raise ValueError(f"column scales {norms[bad[0]]!r} at t = {float(ts[bad[0]])!r} (valid: finite "
                         f"and > 0)")
    Ms = Ms / norms[:, None, :]
    return np.linalg.det(Ms), np.linalg.svd(Ms, compute_uv=False)[:, -1]


def find_conjugate_times(M, T, *, scale=None, t_min=None, extra_times=()):
    """The zeros in [t_min, T] of det M(t), ``M`` a callable of t returning (n, n), without the
    rounding roots near 0 (see the module's docstring): sign changes of the column-scaled det
    refined by brentq, minima of its smallest singular value sigma, each kept if sigma < SIGMA_TOL.
    ``scale(t)``: the n positive column scales (default: the columns' own norms, which suits an M
    none of whose columns vanishes at a root; :func:`conjugate_times` passes the Jacobi fields').

    >>> import numpy as np
    >>> # zero of order 6 at 0, a root at 0.5
    >>> M = lambda t: np.diag([t, t**5 * (t - 0.5)])
    >>> s = find_conjugate_times(M, 1.0, scale=lambda t: np.ones(2))
    >>> [round(x, 12) for x in s.times], s.multiplicities
    ([0.5], (1,))
    """
    def pair(t):
        Mt = np.asarray(M(t), dtype=float)
        return Mt, np.linalg.norm(Mt, axis=0) if scale is None else np.asarray(scale(t), dtype=float)

    return _search(pair, _horizon(T), t_min, extra_times)


def trusted_start(L: float, value, tol: float, given=None, *, name: str, measure: str,
                  why: str, tol_name: str, length_name: str = "L") -> float:
    """The start of a scan on (0, L]: the first u = L 2^-j (j = 60..1, smallest first) with
    ``value(u) > tol``, or ``given`` after checking it (0 < given < L and value(given) > tol).
    Shared by :func:`find_conjugate_times` (``t_min``: the scaled Jacobian's least singular
    value against :data:`SIGMA_TOL`) and :func:`rollingrobots.maslov.maslov_search` (``start``: X's
    least singular value against ``maslov.START_TOL``); ``name``, ``measure``, ``why`` and ``tol_name``
    make the errors say which.

    >>> trusted_start(1.0, lambda u: u, 0.1, name="t_min", measure="u", why="",
    ...               tol_name="TOL")
    0.125
    """
    if given is None:
        for g in L * 2.0 ** -np.arange(_N_GEOMETRIC, 0, -1):
            if value(g) > tol:
                return float(g)
        raise ValueError(f"{measure} is <= {tol_name} = {tol:g} at every point of "
                         f"[L 2^-{_N_GEOMETRIC}, L/2] "
                         f"(L = {L:g}): no trusted start ({why})")
    given = float(given)
    if not (0.0 < given < L):
        raise ValueError(f"{name} = {given!r} is out of range "
                         f"(valid: 0 < {name} < {length_name} = {L})")
    v = value(given)
    if v <= tol:
        raise ValueError(f"{name} = {given!r}: {measure} there is {v:.3g} <= {tol_name} = {tol:g} "
                         f"({why})")
    return given


def _search(pair, T, t_min, extra_times):
    """:func:`find_conjugate_times` on ``pair(t) -> (M(t), column scales)`` (one evaluation)."""
    def ev(t):
        Mt, norms = pair(t)
        if np.any(~np.isfinite(norms)) or np.any(norms <= 0.0):
            raise ValueError(f"column scales {norms!r} at t = {t!r} (valid: finite and > 0)")
        return _scaled(Mt, norms)

    def det_s(t):
        return ev(t)[0]

    def sig(t):
        return float(ev(t)[1][-1])

    t_min = trusted_start(T, sig, SIGMA_TOL, t_min, name="t_min", measure="the scaled Jacobian's "
                          "smallest singular value", why="its sign is rounding below it; valid: a "
                          "larger t_min, the short arc certified otherwise", tol_name="SIGMA_TOL",
                          length_name="T")
    uni = np.linspace(t_min, T, _N_GRID)
    geo = t_min * 2.0 ** np.arange(0, _N_GEOMETRIC)
    ts = np.unique(np.concatenate([uni, geo[geo < uni[1]],
                                   [x for x in extra_times if t_min < x < T]]))
    # the scan points' determinants and singular values as one stack: NumPy's stacked det and svd
    # loop the same LAPACK routines over the matrices, so each point gets what ev gives it alone
    # (tests/test_second_order.py compares them)
    d, s = _scaled_stack([pair(t) for t in ts], ts)
    roots = []
    flips = set()
    for k in range(len(ts) - 1):
        if d[k] * d[k + 1] < 0.0:
            flips.update((k, k + 1))
            r = brentq(det_s, ts[k], ts[k + 1], xtol=1e-14 * T, rtol=4 * np.finfo(float).eps)
            if sig(r) < SIGMA_TOL:
                roots.append(r)
    for k in range(1, len(ts)):
        last = k == len(ts) - 1
        if k in flips or not (s[k] < s[k - 1] and (last or s[k] <= s[k + 1])):
            continue
        if last:
            r = ts[k]
        else:
            r = _golden_minimum(sig, ts[k - 1], ts[k + 1], 1e-14 * T)
        if sig(r) < SIGMA_TOL:
            roots.append(float(r))
    if s[-1] < SIGMA_TOL and not any(abs(r - T) <= END_RTOL * T for r in roots):
        roots.append(T)
    roots = sorted(roots)
    kept = [r for i, r in enumerate(roots) if i == 0 or r - roots[i - 1] > END_RTOL * T]
    mult = tuple(int(np.sum(ev(r)[1] < MULTIPLICITY_TOL)) for r in kept)
    return ConjugateSearch(times=tuple(float(r) for r in kept), multiplicities=mult, t_min=float(t_min),
                           t=ts, scaled_det=d, sigma_min=s)


def conjugate_times(flow: JacobiFlow, *, end_projection=None, t_min=None, end_hessian=None):
    """Conjugate times (fixed end) or focal times (``end_projection`` P onto the end tangent space V)
    of a :class:`JacobiFlow`.

    Fixed end: the zeros of det dx(t)/dp(0) on [t_min, T] (BCT07).  Partly free end (a
    linear end condition, no terminal cost): the Morse index theorem counts the focal times of the
    end condition, the t in (0, T) where a Jacobi field with (dx, dp)(T) in V x V^perp has dx(t) = 0
    (the index theorem with an end manifold: its focal points replace the conjugate points of a
    fixed end, as for geodesics normal to a submanifold); their fields are
    Phi(t) Phi(T)^-1 B, B spanning V x V^perp, and they are searched backward, s = T - t in
    [t_min, T], so the uncertified short arc is the one before T.  (The forward test, det of
    [W^T dx; V^T dp](t), degenerates at each t where the problem on [0, t] does; that count need not
    be the index when the index of the shortened problem decreases.)  A root at t = 0 backward
    is listed as T: the end point is focal, the second variation degenerate.  Not covered
    without ``end_hessian``: a terminal cost, a curved end manifold; never: a free initial point.

    ``end_hessian`` S (n, n) (needs ``end_projection``): the end condition of a terminal cost
    phi(x(T)) or of a curved end manifold {c = 0} with p(T) = grad(nu . c) on it (phi = nu . c,
    nu the transversality multipliers).  Differentiating that transversality along a family of
    extremals gives dp(T) = S dx(T) + (a covector vanishing on V), dx(T) in V, with S the
    derivative of the gradient of phi in the chart of the variations: the fields end in
    {(v, S v + w): v in V, w in V^perp}, B = [[V, 0], [S V, W]] (S = 0 is the flat end above).
    On R^n S is phi's Hessian; on SO(3) with trivialised variations it is the derivative of the
    trivialised gradient along R Exp(xi) (or Exp(xi) R), which is not symmetric: its
    antisymmetric part is what the trivialised symplectic form needs for that end space to be
    Lagrangian.  Oscillator, free end, phi = a x^2/2: the focal time is T - pi/2 - arctan(a).

    >>> import numpy as np
    >>> flow = jacobi_fields(lambda t, x, p: (-p, x), [0.0], [1.0], 2.0,
    ...                      jacobian=lambda t, x, p: np.array([[0.0, -1.0], [1.0, 0.0]]))
    >>> # free end: T - pi/2
    >>> round(conjugate_times(flow, end_projection=np.eye(1)).times[0], 9)
    0.429203673
    """
    if end_hessian is not None and end_projection is None:
        raise ValueError("end_hessian given with a fixed end (valid: with end_projection, the "
                         "tangent space of the end condition that the Hessian acts on)")
    W, V = _end_spaces(end_projection, flow.n)
    n, T = flow.n, flow.T
    steps = flow.steps if flow.steps is not None else ()
    if end_projection is None:
        def forward(t):    # dx(t)/dp(0), and the whole Jacobi fields' norms: never 0 (Phi invertible)
            J = flow.fundamental(t)[:, n:]
            return J[:n], np.linalg.norm(J, axis=0)

        return _search(forward, T, t_min, steps)
    B = np.zeros((2 * n, n))
    B[:n, :V.shape[1]], B[n:, V.shape[1]:] = V, W
    if end_hessian is not None:
        B[n:, :V.shape[1]] = _end_hessian(end_hessian, n) @ V
    back = np.linalg.solve(flow.fundamental(T), B)

    def backward(s):       # the fields ending in V x V^perp, at t = T - s
        J = flow.fundamental(T - s) @ back
        return J[:n], np.linalg.norm(J, axis=0)

    search = _search(backward, T, t_min, [T - x for x in steps])
    found = sorted((T - r if r < T * (1.0 - END_RTOL) else T, m)
                   for r, m in zip(search.times, search.multiplicities))
    return ConjugateSearch(times=tuple(t for t, _ in found), multiplicities=tuple(m for _, m in found),
                           t_min=search.t_min,
                           t=T - search.t[::-1], scaled_det=search.scaled_det[::-1],
                           sigma_min=search.sigma_min[::-1], from_end=True)


@dataclass(frozen=True)
class SecondOrder:
    """The second-order certificate of one extremal (the fields of the book's ``second_order``)."""
    method: str
    legendre_min_eig: float
    conjugate_times: tuple
    morse_index: int
    local_minimum: bool
    reduced_hessian_negative_eigenvalues: int | None = None

    def as_dict(self) -> dict:
        """JSON-ready: lists and plain numbers."""
        return {"method": self.method, "legendre_min_eig": float(self.legendre_min_eig),
                "conjugate_times": [float(t) for t in self.conjugate_times],
                "morse_index": int(self.morse_index), "local_minimum": bool(self.local_minimum),
                "reduced_hessian_negative_eigenvalues": self.reduced_hessian_negative_eigenvalues}


def second_order(field, x0, p0, T, H_uu, *, jacobian=None, R0=None, trivialisation="left",
                 end_projection=None, t_min=None, reduced_hessian_negative_eigenvalues=None,
                 end_hessian=None):
    """Legendre, conjugate times in (0, T], Morse index and verdict of the extremal from (x0, p0).

    ``field``, ``jacobian``, ``R0``, ``trivialisation`` as in :func:`jacobi_fields`; ``H_uu``
    takes the same arguments as ``field`` (it is evaluated along the integrated extremal, at the
    solver's steps and 200 uniform times); ``end_projection``, ``t_min`` and ``end_hessian`` as
    in :func:`conjugate_times`; ``reduced_hessian_negative_eigenvalues`` the independent direct
    check (:mod:`rollingrobots.reduced_hessian`), recorded as given.
    The index counts conjugate times in (0, T) with multiplicity (the Morse index theorem); one at T
    is listed but not counted, and it rules out a strict minimum.
    """
    rh = reduced_hessian_negative_eigenvalues
    if rh is not None and (isinstance(rh, bool) or int(rh) != rh or rh < 0):
        raise ValueError(f"reduced_hessian_negative_eigenvalues = {rh!r} is out of range "
                         f"(valid: None or an integer >= 0)")
    flow = jacobi_fields(field, x0, p0, T, jacobian=jacobian, R0=R0, trivialisation=trivialisation)
    T = flow.T
    grid = np.unique(np.concatenate([flow.steps, np.linspace(0.0, T, 200)]))
    lam, _, lam_max = _eigen_range(lambda t: H_uu(t, *flow.state(t)), grid)
    search = conjugate_times(flow, end_projection=end_projection, t_min=t_min,
                             end_hessian=end_hessian)
    index = sum(m for t, m in zip(search.times, search.multiplicities) if t < T * (1.0 - END_RTOL))
    strict = lam > LEGENDRE_RTOL * lam_max
    end = "fixed end" if end_projection is None else "partly free end"
    if end_hessian is not None:
        end += " with an end Hessian"
    return SecondOrder(method=f"{METHOD}; Jacobian: {flow.jacobian}; {end}",
                       legendre_min_eig=float(lam), conjugate_times=search.times,
                       morse_index=int(index), local_minimum=bool(strict and not search.times),
                       reduced_hessian_negative_eigenvalues=None if rh is None else int(rh))
