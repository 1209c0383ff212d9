"""solve_bvp's collocation Jacobian as a band matrix (rollingrobots.collocation_banded).

Independent of the module: scipy's own assembly (``scipy.integrate._bvp.construct_global_jac``)
and SuperLU solve the same Newton systems, and solve_bvp without the band factorisation solves
the same problems; the band storage is read back entry by entry against the dense matrix.
"""

import numpy as np
import pytest
from scipy.integrate import _bvp, solve_bvp

from rollingrobots import collocation_banded as cb


def _random_system(rng, n, m, k, first):
    """solve_bvp's inputs to construct_global_jac for a random separated system: the boundary
    rows ``first`` on y(a), the others on y(b) and p; df/dp = 0."""
    x = np.sort(rng.uniform(0.0, 1.0, m))
    h = np.diff(x)
    df_dy = rng.standard_normal((n, n, m))
    df_dy_middle = rng.standard_normal((n, n, m - 1))
    dbc_dya = np.zeros((n + k, n))
    dbc_dyb = np.zeros((n + k, n))
    dbc_dp = np.zeros((n + k, k))
    last = [r for r in range(n + k) if r not in first]
    dbc_dya[list(first)] = rng.standard_normal((len(first), n))
    dbc_dyb[last] = rng.standard_normal((len(last), n))
    dbc_dp[last] = rng.standard_normal((len(last), k))
    return (n, m, k, *_bvp.compute_jac_indices(n, m, k), h, df_dy, df_dy_middle,
            np.zeros((n, k, m)), np.zeros((n, k, m - 1)), dbc_dya, dbc_dyb, dbc_dp)


def test_the_installed_scipy_is_the_one_the_module_replaces_functions_of():
    """environment.lock's scipy has construct_global_jac with the arguments the module was
    written against, and solve_bvp's Newton calls the module-level names it swaps; a scipy that
    changes them fails here instead of silently falling back."""
    assert cb.AVAILABLE
    assert _bvp.construct_global_jac is cb._SCIPY[0] and _bvp.splu is cb._SCIPY[1]
    with cb.banded():
        assert _bvp.construct_global_jac is cb.construct_global_jac and _bvp.splu is cb.splu
        with cb.banded():                      # nested: restored only at the outer exit
            pass
        assert _bvp.splu is cb.splu
    assert _bvp.construct_global_jac is cb._SCIPY[0] and _bvp.splu is cb._SCIPY[1]


@pytest.mark.parametrize("n, m, k, first", [(30, 40, 10, tuple(range(15))), (3, 7, 0, (0, 2)),
                                            (2, 5, 1, ()), (4, 6, 2, (0, 1, 2, 3))])
def test_band_storage_is_scipys_matrix_and_its_steps_are_superlus(n, m, k, first):
    """Every entry of the band storage, read back, is scipy's assembled matrix (rows in the band
    order), nothing outside the band is nonzero, and the Newton step solves scipy's system as
    SuperLU's does (to 1e-10 relative): random separated systems, the book's size first, one
    without parameters, one with no condition on y(a), one with all of y(a) given."""
    rng = np.random.default_rng(n * 100 + m)
    args = _random_system(rng, n, m, k, first)
    J = _bvp.construct_global_jac(*args).toarray()
    B = cb.construct_global_jac(*args)
    assert isinstance(B, cb.BandedJacobian)
    kl, ku, order = B.kl, B.ku, B.order
    N = n * m + k
    A = J[order]                                  # scipy's rows in the band order
    R, C = np.nonzero(np.ones((N, N)))
    inside = (R - C <= kl) & (C - R <= ku)
    assert not np.any(A[R[~inside], C[~inside]])
    got = B.ab[kl + ku + R[inside] - C[inside], C[inside]]
    assert np.allclose(got, A[R[inside], C[inside]], rtol=1e-13, atol=1e-13)
    res = rng.standard_normal(N)
    step = B.factor().solve(res)
    ref = _bvp.splu(_bvp.construct_global_jac(*args)).solve(res)
    assert np.max(np.abs(step - ref)) <= 1e-10 * np.max(np.abs(ref))


def test_coupled_conditions_parameters_in_the_equations_and_complex_systems_go_to_scipy():
    """A condition on both ends, or df/dp != 0 (the pseudo-arclength continuation's augmented
    system), is not a band matrix, and a complex system is not dgbtrf's: scipy's own CSC matrix
    comes back, and splu factorises it."""
    rng = np.random.default_rng(1)
    args = list(_random_system(rng, 3, 6, 1, (0,)))
    coupled = list(args)
    coupled[10] = args[10].copy()
    coupled[10][3, 0] = 1.0                       # the last row also on y(a)
    with_p = list(args)
    with_p[8] = rng.standard_normal(args[8].shape)
    complex_ = list(args)
    complex_[6] = args[6] + 1j * rng.standard_normal(args[6].shape)
    for a in (coupled, with_p, complex_):
        # copies: scipy's assembly updates df_dp_middle in place
        J = cb.construct_global_jac(*[np.copy(v) if isinstance(v, np.ndarray) else v for v in a])
        assert not isinstance(J, cb.BandedJacobian)
        assert np.array_equal(J.toarray(), _bvp.construct_global_jac(*a).toarray())
        assert np.allclose(cb.splu(J).solve(np.ones(J.shape[0])), _bvp.splu(J).solve(np.ones(J.shape[0])))


def test_a_singular_system_is_reported_by_solve_bvp_as_with_superlu():
    """y1' = 0, y2' = 0 with y1(a) = 0 and y1(b) = 1: y2 is free, the Jacobian exactly singular;
    dgbtrf's zero pivot becomes the RuntimeError that solve_bvp reads as its status 2, as
    SuperLU's does."""
    x = np.linspace(0.0, 1.0, 6)

    def fun(x, y):
        return np.zeros_like(y)

    def bc(ya, yb):
        return np.array([ya[0], yb[0] - 1.0])

    plain = solve_bvp(fun, bc, x, np.zeros((2, x.size)))
    with cb.banded():
        band = solve_bvp(fun, bc, x, np.zeros((2, x.size)))
    assert plain.status == band.status == 2, (plain.message, band.message)


def test_the_ball_tpbvp_reaches_the_same_solution_either_way(monkeypatch):
    """The obstacle family's stored switch pair (left) re-solved at the switch and 0.01 beside
    it by the book's call (BallManeuver.indirect, through solve_bvp_checked), with the band
    factorisation and with it switched off (AVAILABLE = False: scipy's SuperLU): the same mesh
    and the same cost to 1e-11 relative (rounding of two LU factorisations of one matrix)."""
    from rollingrobots.ball import ball_maneuver as bm
    from rollingrobots.ball.obstacle import branches as obr
    from rollingrobots.ball.obstacle import branches_cache as obc

    fam = obr.OffsetFamily(bm.BallManeuver.from_json(kind="tanh"))
    cache = obc.load_cache()
    guess = (cache["switch_left_t"], cache["switch_left_y"], cache["switch_left_nu"])
    s0 = float(cache["switch_s"])
    factored = []
    monkeypatch.setattr(cb, "splu", lambda J: factored.append(type(J)) or cb.BandedJacobian.factor(J))
    for s in (s0, s0 - 0.01):
        band = fam.solve_at(s, *guess)
        assert factored and set(factored) == {cb.BandedJacobian}      # the band path was taken
        with monkeypatch.context() as mp:
            mp.setattr(cb, "AVAILABLE", False)
            plain = fam.solve_at(s, *guess)
        assert np.array_equal(plain.x, band.x)
        plain.mu = band.mu = 1.0
        assert abs(fam.at(s).cost(band) - fam.at(s).cost(plain)) <= 1e-11 * fam.at(s).cost(plain)
