"""The collocation Jacobian of ``scipy.integrate.solve_bvp`` factorised as the band matrix it is.

solve_bvp (Kierzenka & Shampine's fourth-order collocation with residual control) solves its
collocation system by a damped Newton method whose Jacobian it assembles as a general sparse
matrix and factorises with SuperLU.  On the book's ball TPBVP (n = 30 states, k = 10
multipliers, about 1000 nodes) each Newton iteration spent about 0.12 s assembling (an
``einsum`` over the stacked 30 x 30 blocks, then COO to CSC conversion and index sorting of
1.9 million entries) and 0.08 to 0.11 s in SuperLU's factorisation: most of the time of the
obstacle chapters.

With *separated* boundary conditions (each condition on y(a) alone or on y(b) and p alone) and
parameters that enter the conditions only (df/dp = 0, as the multipliers nu of (3.65)), the
Jacobian is a band matrix once its rows are ordered [conditions on y(a); the intervals in
order; conditions on y(b), p]: interval i couples y_i and y_{i+1} only.  It is then assembled in
LAPACK's band storage (stacked ``matmul`` for the blocks, one scatter) and factorised by
``dgbtrf`` (LU with partial pivoting inside the band, as stable as a dense LU), solved by
``dgbtrs``.  Everything else is solve_bvp's own: its collocation residuals, its Newton
iteration with its damping, its residual estimate and its mesh refinement.  The blocks are
solve_bvp's formulas (scipy/integrate/_bvp.py, ``construct_global_jac``) written out again, so
the matrix is the same to rounding (tests/test_collocation_banded.py compares the two
factorisations' Newton steps on the book's problems and on random ones).

solve_bvp has no argument for its linear solver: :func:`banded` swaps the two module-level
names it calls, ``construct_global_jac`` and ``splu`` of ``scipy.integrate._bvp``, for the
duration of a ``with`` block (counted, under a lock, so nested and concurrent blocks restore
scipy's own at the last exit).  A system that is not of that form (coupled conditions,
parameters in the equations: the pseudo-arclength continuation's augmented system) goes to
scipy's own functions unchanged.  :data:`AVAILABLE` is False, and :func:`banded` does nothing,
if the installed scipy's functions do not have the signature this module was written against
(scipy 1.17.1 of environment.lock; tests/test_collocation_banded.py fails then, so the change
is seen).

>>> import numpy as np
>>> from scipy.integrate import solve_bvp
>>> x = np.linspace(0.0, 1.0, 5)
>>> fun = lambda x, y: np.vstack([y[1], -np.exp(y[0])])      # Bratu, y(0) = y(1) = 0
>>> bc = lambda ya, yb: np.array([ya[0], yb[0]])
>>> with banded():
...     r = solve_bvp(fun, bc, x, np.zeros((2, x.size)), tol=1e-8)
>>> plain = solve_bvp(fun, bc, x, np.zeros((2, x.size)), tol=1e-8)
>>> r.status, bool(np.allclose(r.sol(0.5), plain.sol(0.5), rtol=1e-9, atol=1e-12))
(0, True)
"""

from __future__ import annotations

import inspect
import threading
from contextlib import contextmanager

import numpy as np
from scipy.integrate import _bvp
from scipy.linalg import lapack

__all__ = ["AVAILABLE", "banded", "BandedJacobian", "BandedLU", "band_structure"]

_SCIPY = (_bvp.construct_global_jac, _bvp.splu)
_SIGNATURE = ("n", "m", "k", "i_jac", "j_jac", "h", "df_dy", "df_dy_middle", "df_dp", "df_dp_middle",
              "dbc_dya", "dbc_dyb", "dbc_dp")
#: scipy's ``construct_global_jac`` has the arguments this module replaces it for
AVAILABLE = tuple(inspect.signature(_SCIPY[0]).parameters) == _SIGNATURE

_lock = threading.RLock()
_depth = [0]


def band_structure(n: int, m: int, k: int, first: tuple, last: tuple):
    """(kl, ku, row order) of the collocation Jacobian of n states, m nodes and k parameters whose
    boundary rows ``first`` (of the n + k) hold conditions on y(a) only and ``last`` the others,
    its rows ordered [``first``; interval 0, ..., interval m - 2; ``last``]: the lower and upper
    bandwidths of its blocks taken as dense (the ``first`` rows at y_0, interval i at y_i and
    y_{i+1}, the ``last`` rows at y_{m-1} and p), and the row order as indices of solve_bvp's
    rows (collocation rows first, then the n + k boundary rows).

    >>> kl, ku, order = band_structure(1, 3, 0, (0,), (1,))   # y' = f(y), y(a), y(b) given
    >>> kl, ku, order.tolist()
    (1, 0, [2, 0, 1, 3])
    """
    ra, rb = len(first), len(last)
    kl = ra + max(n, rb) - 1
    ku = max(n - 1, 2 * n - 1 - ra, n + k - 1 - ra, 0)
    col = n * (m - 1)
    order = np.concatenate([col + np.asarray(first, dtype=int), np.arange(col),
                            col + np.asarray(last, dtype=int)])
    return int(kl), int(ku), order


def _fill(ab, kl, ku, r0, c0, block):
    """Write the blocks ``block`` (count, nr, nc) of A into its band storage ``ab`` (LAPACK's:
    A[R, C] at ab[kl + ku + R - C, C]).  Block i's entry (r, c) is A[r0 + i nr + r, c0 + i nr + c]:
    several blocks step along the diagonal by nr rows and columns, as the intervals' square ones
    do, so each of their entries sits on one band row for all i.  One fancy-indexed assignment
    over a view of ``ab``'s columns."""
    count, nr, nc = block.shape
    if count == 0 or nr == 0 or nc == 0:
        return
    r, c = np.arange(nr)[:, None], np.arange(nc)[None, :]
    band_row = kl + ku + r0 - c0 + r - c                      # (nr, nc)
    if count == 1:
        ab[:, c0:c0 + nc][band_row, c] = block[0]
        return
    view = ab[:, c0:c0 + count * nr].reshape((ab.shape[0], nr, count), order="F")
    view[band_row, c, :] = np.moveaxis(block, 0, -1)


class BandedLU:
    """``dgbtrf``'s factors of a :class:`BandedJacobian`; ``solve(res)`` takes and returns vectors
    in solve_bvp's order (its residual: collocation rows, then boundary rows)."""

    def __init__(self, lu, piv, kl: int, ku: int, order):
        self._lu, self._piv, self._kl, self._ku, self._order = lu, piv, kl, ku, order

    def solve(self, res):
        x, info = lapack.dgbtrs(self._lu, self._kl, self._ku, np.asarray(res, dtype=float)[self._order],
                                self._piv)
        if info != 0:
            raise RuntimeError(f"dgbtrs: illegal argument {-info}")
        return x


class BandedJacobian:
    """The collocation Jacobian in band storage (what :func:`construct_global_jac` returns for a
    separated system); :meth:`factor` is what solve_bvp's ``splu(J)`` becomes."""

    def __init__(self, ab, kl: int, ku: int, order):
        self.ab, self.kl, self.ku, self.order = ab, kl, ku, order

    def factor(self) -> BandedLU:
        lu, piv, info = lapack.dgbtrf(self.ab, self.kl, self.ku, overwrite_ab=True)
        if info > 0:
            # what SuperLU reports as a RuntimeError, which solve_bvp catches as a singular Jacobian
            raise RuntimeError(f"dgbtrf: the collocation Jacobian is exactly singular (U[{info - 1}] = 0)")
        if info < 0:
            raise RuntimeError(f"dgbtrf: illegal argument {-info}")
        return BandedLU(lu, piv, self.kl, self.ku, self.order)


def _separated(dbc_dya, dbc_dyb, dbc_dp):
    """(first, last): the boundary rows on y(a) only and the others, or None if a row involves
    both ends."""
    on_a = np.any(dbc_dya != 0, axis=1)
    on_b = np.any(dbc_dyb != 0, axis=1)
    if dbc_dp is not None and dbc_dp.size:
        on_b |= np.any(dbc_dp != 0, axis=1)
    if np.any(on_a & on_b):
        return None
    return tuple(np.flatnonzero(on_a).tolist()), tuple(np.flatnonzero(~on_a).tolist())


def construct_global_jac(n, m, k, i_jac, j_jac, h, df_dy, df_dy_middle, df_dp, df_dp_middle, dbc_dya,
                         dbc_dyb, dbc_dp):
    """scipy's ``construct_global_jac`` (same arguments): a :class:`BandedJacobian` for a real
    separated system with df/dp = 0, else scipy's own CSC matrix (a complex system too: the band
    factorisation is dgbtrf's, real)."""
    complex_ = any(np.iscomplexobj(a) for a in (df_dy, df_dy_middle, dbc_dya, dbc_dyb, dbc_dp))
    rows = None if complex_ else _separated(dbc_dya, dbc_dyb, dbc_dp if k > 0 else None)
    if rows is None or (k > 0 and (np.any(df_dp != 0) or np.any(df_dp_middle != 0))):
        return _SCIPY[0](n, m, k, i_jac, j_jac, h, df_dy, df_dy_middle, df_dp, df_dp_middle, dbc_dya,
                         dbc_dyb, dbc_dp)
    first, last = rows
    df_dy = np.transpose(df_dy, (2, 0, 1))
    df_dy_middle = np.transpose(df_dy_middle, (2, 0, 1))
    h = h[:, np.newaxis, np.newaxis]
    # solve_bvp's blocks (_bvp.construct_global_jac), the stacked products by matmul
    dPhi_dy_0 = np.empty((m - 1, n, n))
    dPhi_dy_0[:] = -np.identity(n)
    dPhi_dy_0 -= h / 6 * (df_dy[:-1] + 2 * df_dy_middle)
    dPhi_dy_0 -= h**2 / 12 * np.matmul(df_dy_middle, df_dy[:-1])
    dPhi_dy_1 = np.empty((m - 1, n, n))
    dPhi_dy_1[:] = np.identity(n)
    dPhi_dy_1 -= h / 6 * (df_dy[1:] + 2 * df_dy_middle)
    dPhi_dy_1 += h**2 / 12 * np.matmul(df_dy_middle, df_dy[1:])
    kl, ku, order = band_structure(int(n), int(m), int(k), first, last)
    ra, col = len(first), n * (m - 1)
    ab = np.zeros((2 * kl + ku + 1, n * m + k), order="F")
    _fill(ab, kl, ku, 0, 0, dbc_dya[list(first)][None])                    # conditions on y(a)
    _fill(ab, kl, ku, ra, 0, dPhi_dy_0)                                   # interval i at y_i
    _fill(ab, kl, ku, ra, n, dPhi_dy_1)                                   # ... and at y_{i+1}
    last = list(last)
    end = dbc_dyb[last] if k == 0 else np.hstack([dbc_dyb[last], dbc_dp[last]])
    _fill(ab, kl, ku, ra + col, col, end[None])                           # conditions on y(b), p
    return BandedJacobian(ab, kl, ku, order)


def splu(J):
    """scipy's ``splu`` for solve_bvp: the band factorisation of a :class:`BandedJacobian`,
    SuperLU for anything else."""
    if isinstance(J, BandedJacobian):
        return J.factor()
    return _SCIPY[1](J)


@contextmanager
def banded():
    """solve_bvp calls inside the block factorise separated systems as band matrices (see the
    module's docstring); nothing changes if :data:`AVAILABLE` is False."""
    if not AVAILABLE:
        yield
        return
    with _lock:
        if _depth[0] == 0:
            _bvp.construct_global_jac, _bvp.splu = construct_global_jac, splu
        _depth[0] += 1
    try:
        yield
    finally:
        with _lock:
            _depth[0] -= 1
            if _depth[0] == 0:
                _bvp.construct_global_jac, _bvp.splu = _SCIPY
