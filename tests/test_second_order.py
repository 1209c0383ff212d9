"""Second-order conditions (rollingrobots.second_order, rollingrobots.reduced_hessian) on problems
whose conjugate times are known by hand.

Convention H = L + p.f minimised in u (the module's).  The answers:

* harmonic oscillator, min int (u^2 - x^2)/2, x' = u, x(0), x(T) fixed: H = -p^2/2 - x^2/2, the Jacobi
  field from dp(0) = 1 is dx = -sin t, dp = cos t, so the conjugate times are k pi (multiplicity 1)
  and the index on [0, T] is the number of k pi < T.  With x(T) free the end condition is dp(T) = 0:
  focal times pi/2 + k pi; the second variation int (v'^2 - v^2)/2 with v(0) = 0 has the eigenfunctions
  sin((2j+1) pi t / (2T)), negative when (2j+1) pi/2 < T.
* unit sphere in colatitude/longitude, metric diag(1, sin^2 th): every unit-speed geodesic reaches
  the antipode at t = pi, where the Jacobi field normal to it (sin t) vanishes: one conjugate time,
  multiplicity 1.  H_uu is the metric, so along the geodesic through (pi/2, 0) at angle a to the
  equator its least eigenvalue is sin^2 of the least colatitude, cos^2 a.
* SO(3) with the bi-invariant metric, min int |Omega|^2/2: Omega = -mu, mu' = 0, and the
  trivialised Jacobi fields solve xi' = -dmu +/- mu x xi, so xi(t) = -int_0^t Exp(+/-(t-s) mu) dmu ds,
  which vanishes for dmu orthogonal to mu at t = 2 pi/|mu|: one conjugate time of multiplicity 2,
  where det dx >= 0 does not change sign (a sign test alone misses it).
* Heisenberg (Dido), x' = u1, y' = u2, z' = (x u2 - y u1)/2, min int |u|^2/2, from the origin: the
  projection of a geodesic is a circle run at angular rate p_z, and (the standard closed form)
  det dx(t)/dp(0) = -(p_x^2 + p_y^2) t (2 - 2 cos tau - tau sin tau) / p_z^4,  tau = p_z t,
  with 2 - 2 cos tau - tau sin tau = 4 sin(tau/2) (sin(tau/2) - (tau/2) cos(tau/2)): zeros at
  tau = 2 pi (the first conjugate time 2 pi/|p_z|) and tan(tau/2) = tau/2 (tau = 8.98681891581813),
  and order 5 at t = 0 (t times tau^4/12: the factor t is the field along the geodesic).

Independence: the answers above are by hand; the Jacobians given to the module are SymPy's from the
Hamiltonians written here (or hand-derived), not the module's central differences, which are
tested against them.  The reduced Hessian check shares nothing with the Jacobi fields but the
problem.  Tolerance 1e-6 on the conjugate times (the module locates them to ~1e-11: measured
errors 2e-12 for the oscillator and Heisenberg, 9e-10 for the sphere by central differences).
"""

import json

import casadi as ca
import numpy as np
import pytest
import sympy as sp

from rollingrobots import riccati as ric
from rollingrobots import second_order as so
from rollingrobots.reduced_hessian import EIG_RTOL, inertia, negative_eigenvalues, trapezoidal
from rollingrobots.so3 import expm_so3, hat, logm_so3

TOL = 1e-6


def osc_field(t, x, p):
    return -p, x


def osc_jac(t, x, p):
    return np.array([[0.0, -1.0], [1.0, 0.0]])


def osc_huu(t, x, p):
    return np.eye(1)


def _canonical(H, xs, ps):
    """(field, jacobian) of x' = H_p, p' = -H_x from a SymPy H (lambdified)."""
    z = list(xs) + list(ps)
    rhs = sp.Matrix([sp.diff(H, p) for p in ps] + [-sp.diff(H, x) for x in xs])
    f = sp.lambdify(z, rhs, "numpy")
    J = sp.lambdify(z, rhs.jacobian(z), "numpy")
    n = len(xs)

    def field(t, x, p):
        v = np.asarray(f(*x, *p), dtype=float).ravel()
        return v[:n], v[n:]

    return field, lambda t, x, p: np.asarray(J(*x, *p), dtype=float)


def _heisenberg():
    X, Y, Z, px, py, pz = sp.symbols("x y z p_x p_y p_z")
    a, b = px - Y * pz / 2, py + X * pz / 2          # H = |u|^2/2 + p.f at u = -(a, b)
    return _canonical(-(a**2 + b**2) / 2, (X, Y, Z), (px, py, pz))


def _sphere():
    th, ph, pth, pph = sp.symbols("theta phi p_theta p_phi")
    return _canonical(-(pth**2 + pph**2 / sp.sin(th) ** 2) / 2, (th, ph), (pth, pph))


# ---------------------------------------------------------------- harmonic oscillator

def test_oscillator_conjugate_times_are_k_pi_with_multiplicity_one():
    flow = so.jacobi_fields(osc_field, [0.0], [1.0], 3.5 * np.pi, jacobian=osc_jac)
    s = so.conjugate_times(flow)
    np.testing.assert_allclose(s.times, [np.pi, 2 * np.pi, 3 * np.pi], rtol=0, atol=TOL)
    assert s.multiplicities == (1, 1, 1)
    t = np.linspace(0.0, 3.5 * np.pi, 7)
    np.testing.assert_allclose([flow.variations(x)[0][0, 0] for x in t], -np.sin(t), atol=1e-9)


@pytest.mark.parametrize("T, index", [(2.0, 0), (4.0, 1), (7.0, 2), (10.0, 3)])
def test_oscillator_morse_index_and_verdict(T, index):
    r = so.second_order(osc_field, [0.0], [1.0], T, osc_huu, jacobian=osc_jac)
    assert r.morse_index == index
    assert r.local_minimum == (index == 0)
    assert r.legendre_min_eig == pytest.approx(1.0, abs=1e-12)
    assert "Jacobian: caller" in r.method


def test_oscillator_conjugate_at_the_end_point_is_listed_not_counted_and_no_minimum():
    r = so.second_order(osc_field, [0.0], [1.0], np.pi, osc_huu, jacobian=osc_jac)
    assert len(r.conjugate_times) == 1 and abs(r.conjugate_times[0] - np.pi) < TOL
    assert r.morse_index == 0 and r.local_minimum is False


def test_oscillator_free_end_focal_times_and_index():
    flow = so.jacobi_fields(osc_field, [0.0], [1.0], 5.0, jacobian=osc_jac)
    s = so.conjugate_times(flow, end_projection=np.eye(1))
    # the field with dp(T) = 0 is dx = cos(t - T): zero at t = T - pi/2 - k pi
    np.testing.assert_allclose(s.times, [5.0 - 1.5 * np.pi, 5.0 - np.pi / 2], atol=TOL)
    assert s.from_end and s.multiplicities == (1, 1)
    r = so.second_order(osc_field, [0.0], [1.0], 5.0, osc_huu, jacobian=osc_jac,
                        end_projection=np.eye(1))
    assert r.morse_index == 2 and "partly free end" in r.method


@pytest.mark.parametrize("a,T,times", [
    (1.0, 5.0, [5.0 - np.pi / 2 - np.pi / 4]),
    (-1.0, 5.0, [5.0 - np.pi / 4 - np.pi, 5.0 - np.pi / 4]),
    (3.0, 2.0, []),
])
def test_oscillator_free_end_with_terminal_cost_focal_times_by_hand(a, T, times):
    """A terminal cost a x(T)^2/2 with x(T) free: the end condition is dp(T) = a dx(T), the field
    ending there is dx(t) = cos(T - t) + a sin(T - t) (by hand: dx'' = -dx), zero where
    T - t = pi/2 + arctan(a) + k pi.  a = 0 is the flat free end above; a = 3 puts the first one at
    T - t = 2.82 > T = 2: none, index 0."""
    flow = so.jacobi_fields(osc_field, [0.0], [1.0], T, jacobian=osc_jac)
    s = so.conjugate_times(flow, end_projection=np.eye(1), end_hessian=[[a]])
    np.testing.assert_allclose(s.times, times, atol=TOL)
    r = so.second_order(osc_field, [0.0], [1.0], T, osc_huu, jacobian=osc_jac,
                        end_projection=np.eye(1), end_hessian=[[a]])
    assert r.morse_index == len(times) and r.local_minimum == (not times)
    assert "with an end Hessian" in r.method
    # the flat end's answer differs (the Hessian is used): T - pi/2 - k pi
    flat = so.conjugate_times(flow, end_projection=np.eye(1)).times
    assert not np.allclose(flat[-1:], times[-1:] or [np.inf], atol=1e-3)


def test_end_hessian_needs_a_free_end_and_the_right_shape():
    flow = so.jacobi_fields(osc_field, [0.0], [1.0], 2.0, jacobian=osc_jac)
    with pytest.raises(ValueError, match="end_hessian given with a fixed end"):
        so.conjugate_times(flow, end_hessian=[[1.0]])
    with pytest.raises(ValueError, match=r"end_hessian has shape \(2, 2\) .*square \(1, 1\)"):
        so.conjugate_times(flow, end_projection=np.eye(1), end_hessian=np.eye(2))
    with pytest.raises(ValueError, match=r"end_hessian = \[\[nan\]\] is out of range"):
        so.conjugate_times(flow, end_projection=np.eye(1), end_hessian=[[np.nan]])


def test_legendre_failure_rules_out_a_minimum_without_conjugate_times():
    r = so.second_order(osc_field, [0.0], [1.0], 2.0, lambda t, x, p: np.array([[1.0 - t]]),
                        jacobian=osc_jac)
    assert r.legendre_min_eig == pytest.approx(-1.0, abs=1e-12)
    assert r.conjugate_times == () and r.local_minimum is False


def test_legendre_least_eigenvalue_and_where():
    lam, t = so.legendre(lambda t: np.array([[2.0, t], [t, 2.0]]), np.linspace(0.0, 1.5, 7))
    assert (lam, t) == (pytest.approx(0.5), 1.5)                 # eigenvalues 2 +/- t


# ---------------------------------------------------------------- reduced Hessian (direct check)

def _oscillator_index(T, N, x_end=(0.0,)):
    x, u = ca.SX.sym("x", 1), ca.SX.sym("u", 1)
    d = trapezoidal(f=u, L=(u**2 - x**2) / 2, x=x, u=u, t=np.linspace(0.0, T, N + 1),
                    X=np.zeros((N + 1, 1)), U=np.zeros((N + 1, 1)), x_start=[0.0], x_end=x_end)
    assert d["kkt_residual"] == 0.0                      # x = u = 0 is the discrete extremal too
    neg, zero, pos = inertia(d["H_L"], d["J_g"])
    assert zero == 0 and neg + pos == 2 * (N + 1) - (N + 2 if x_end is not None else N + 1)
    return neg


@pytest.mark.parametrize("T, index", [(2.5, 0), (3.16, 1), (4.5, 1), (6.4, 2), (8.0, 2)])
def test_reduced_hessian_index_matches_the_morse_index_as_the_mesh_is_refined(T, index):
    """The trapezoidal transcription's conjugate times lie above k pi by O(h^2): just past pi
    (T = 3.16) or 2 pi (T = 6.4) the coarse meshes (5, 10 intervals) count one too few; the
    count never decreases with refinement and equals the Jacobi-field index from 20 intervals on."""
    jacobi = so.second_order(osc_field, [0.0], [1.0], T, osc_huu, jacobian=osc_jac).morse_index
    assert jacobi == index
    counts = [_oscillator_index(T, N) for N in (5, 10, 20, 40)]
    assert counts == sorted(counts) and counts[2:] == [index, index]


@pytest.mark.parametrize("T, index", [(1.0, 0), (2.0, 1), (5.0, 2)])
def test_reduced_hessian_free_end_index_matches_the_focal_count(T, index):
    jacobi = so.second_order(osc_field, [0.0], [1.0], T, osc_huu, jacobian=osc_jac,
                             end_projection=np.eye(1)).morse_index
    assert jacobi == index == _oscillator_index(T, 40, x_end=None)


def test_free_end_index_is_the_focal_count_when_the_shortened_problems_index_falls():
    """min int (u^2 - a(t) x^2)/2, x' = u, x(0) = 0, x(T) free, with a = 1 up to t = 2 and -4 after
    (a logistic switch of width 0.1).  By hand, for the sharp switch: the index is 1 for
    pi/2 < T < 2 (the free-end oscillator), and for long T it is 0: the late cost int (v'^2 + 4 v^2)/2
    acts as the Robin condition v'(2) = -2 v(2), whose lowest mode sin(k t) on [0, 2] has
    k cos 2k + 2 sin 2k = 0 at k > 1 (at k = 1 the left side is 1.40 > 0).  So the problem on
    [0, t] degenerates twice (its index rises near pi/2 and falls near 2.05): a forward count of
    those would say 2; the focal count (the module's, backward from T) says 0, as the reduced
    Hessian of a transcription carrying t as a state does (it shares nothing with the fields)."""
    a = lambda t: 1.0 - 5.0 / (1.0 + np.exp(-(t - 2.0) / 0.1))
    field = lambda t, x, p: (-p, a(t) * x)
    jac = lambda t, x, p: np.array([[0.0, -1.0], [a(t), 0.0]])
    x, u, tau = ca.SX.sym("x", 1), ca.SX.sym("u", 1), ca.SX.sym("tau", 1)
    L = (u**2 - (1.0 - 5.0 / (1.0 + ca.exp(-(tau - 2.0) / 0.1))) * x**2) / 2
    for T, index in ((1.8, 1), (4.0, 0)):
        flow = so.jacobi_fields(field, [0.0], [1.0], T, jacobian=jac)
        r = so.second_order(field, [0.0], [1.0], T, osc_huu, jacobian=jac, end_projection=np.eye(1))
        assert r.morse_index == index
        shortened = so.find_conjugate_times(lambda t: flow.variations(t)[1], T, scale=lambda t:
                                            np.linalg.norm(np.vstack(flow.variations(t)), axis=0))
        assert len(shortened.times) == (1 if T < 2 else 2)
        tt = np.linspace(0.0, T, 41)
        d = trapezoidal(f=ca.vertcat(u, 1), L=L, x=ca.vertcat(x, tau), u=u, t=tt,
                        X=np.column_stack([0 * tt, tt]), U=np.zeros((41, 1)), x_start=[0.0, 0.0])
        assert negative_eigenvalues(d["H_L"], d["J_g"]) == index


def test_reduced_hessian_inertia_by_hand():
    H = np.diag([1.0, -2.0, 3.0])
    assert inertia(H, np.zeros((0, 3))) == (1, 0, 2)
    assert inertia(H, np.array([[0.0, 1.0, 0.0]])) == (0, 0, 2)
    assert inertia(H, np.array([[1.0, 0.0, 0.0]])) == (1, 0, 1)
    # on ker [1 1 0] = span((1, -1, 0)/sqrt2, e3): (1 - 2)/2 < 0 and 3
    assert negative_eigenvalues(H, np.array([[1.0, 1.0, 0.0]])) == 1
    assert inertia(np.diag([1.0, 1e-12 * EIG_RTOL]), np.zeros((0, 2))) == (0, 1, 1)


# ---------------------------------------------------------------- the round sphere

def test_sphere_geodesic_conjugate_at_the_antipode_by_central_differences():
    a = 0.6
    field, jac = _sphere()
    huu = lambda t, x, p: np.diag([1.0, np.sin(x[0]) ** 2])     # the metric
    args = (field, [np.pi / 2, 0.0], [-np.sin(a), -np.cos(a)], 4.0, huu)
    r = so.second_order(*args)
    assert "central differences" in r.method
    assert len(r.conjugate_times) == 1 and abs(r.conjugate_times[0] - np.pi) < TOL
    assert r.morse_index == 1 and not r.local_minimum
    assert r.legendre_min_eig == pytest.approx(np.cos(a) ** 2, abs=1e-4)   # on the search grid
    fd = so.jacobi_fields(field, [np.pi / 2, 0.0], [-np.sin(a), -np.cos(a)], 4.0)
    ex = so.jacobi_fields(field, [np.pi / 2, 0.0], [-np.sin(a), -np.cos(a)], 4.0, jacobian=jac)
    assert ex.jacobian == "caller" and abs(so.conjugate_times(ex).times[0] - np.pi) < TOL
    np.testing.assert_allclose(np.vstack(fd.variations(4.0)), np.vstack(ex.variations(4.0)), atol=1e-8)


# ---------------------------------------------------------------- SO(3), trivialised variations

def _so3_field(t, R, y, p):
    return -p, np.zeros(0), np.cross(p, -p)          # Omega = -mu, mu' = mu x Omega = 0


def _so3_jac(t, R, y, p):
    A = np.zeros((6, 6))
    A[:3, 3:] = -np.eye(3)                             # d Omega / d mu
    return A


@pytest.mark.parametrize("triv", ["left", "right"])
def test_so3_geodesic_conjugate_at_2pi_over_speed_with_multiplicity_two(triv):
    mu = 1.7 * np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    R0 = expm_so3([0.4, 0.1, -0.2])
    flow = so.jacobi_fields(_so3_field, [], mu, 1.2 * 2 * np.pi / 1.7, jacobian=_so3_jac, R0=R0,
                            trivialisation=triv)
    s = so.conjugate_times(flow)
    assert len(s.times) == 1 and abs(s.times[0] - 2 * np.pi / 1.7) < TOL
    assert s.multiplicities == (2,)
    signs = np.sign(s.scaled_det)                   # no sign change: found by sigma's minimum
    assert np.all(signs == signs[0]) and signs[0] != 0
    R, _, _ = flow.state(2 * np.pi / 1.7)           # back at R0 (a closed geodesic)
    np.testing.assert_allclose(R, R0, atol=1e-9)


E3 = np.array([0.0, 0.0, 1.0])


def _top_field(t, R, y, p):
    """A top: Omega = -mu, mu' = mu x Omega + (R^T e3) x e3."""
    return -p, np.zeros(0), np.cross(p, -p) + np.cross(R.T @ E3, E3)


def _top_jac(triv):
    """Varying R as R Exp(xi) gives d(R^T e3) = hat(R^T e3) xi, as Exp(xi) R gives R^T hat(e3) xi."""
    def jac(t, R, y, p):
        A = _so3_jac(t, R, y, p)
        dG = hat(R.T @ E3) if triv == "left" else R.T @ hat(E3)
        A[3:, :3] = -hat(E3) @ dG                  # d((R^T e3) x e3); d(mu x -mu)/dmu = 0
        return A
    return jac


@pytest.mark.parametrize("triv", ["left", "right"])
def test_so3_central_differences_in_the_trivialised_chart_match_the_hand_jacobian(triv):
    """The top's hand Jacobian against the module's central differences: they must take R's
    variations in the same chart."""
    field, jac = _top_field, _top_jac(triv)
    R0 = expm_so3([0.5, -0.3, 0.2])
    ex = so.jacobi_fields(field, [], [0.2, 0.4, -1.0], 2.0, jacobian=jac, R0=R0, trivialisation=triv)
    fd = so.jacobi_fields(field, [], [0.2, 0.4, -1.0], 2.0, R0=R0, trivialisation=triv)
    free = so.jacobi_fields(_so3_field, [], [0.2, 0.4, -1.0], 2.0, jacobian=_so3_jac, R0=R0,
                            trivialisation=triv)
    assert np.max(np.abs(ex.fundamental(2.0) - free.fundamental(2.0))) > 0.5   # gravity acts
    np.testing.assert_allclose(fd.fundamental(2.0), ex.fundamental(2.0), atol=1e-7)


@pytest.mark.parametrize("triv", ["left", "right"])
def test_so3_jacobi_fields_are_the_derivative_of_the_flow_in_the_chart(triv):
    """Each column of the fundamental matrix at T against central differences of the extremal
    itself: start from R0 Exp(+/-eps e_j) (or Exp(+/-eps e_j) R0), or mu0 +/- eps e_j, and read the
    change of R(T) in the same chart, log(R(T)^T R_eps(T)) (or log(R_eps(T) R(T)^T)).  This checks
    the chart's own term -/+ hat(omega) xi, which the comparison of Jacobians above cannot see."""
    field, jac = _top_field, _top_jac(triv)
    R0, mu0, T, eps = expm_so3([0.5, -0.3, 0.2]), np.array([0.2, 0.4, -1.0]), 2.0, 1e-5
    Phi = so.jacobi_fields(field, [], mu0, T, jacobian=jac, R0=R0, trivialisation=triv).fundamental(T)

    def end(R_start, mu_start):
        R, _, mu = so.jacobi_fields(field, [], mu_start, T, jacobian=jac, R0=R_start,
                                    trivialisation=triv).state(T)
        return R, mu

    R_T, _ = end(R0, mu0)
    chart = (lambda R: logm_so3(R_T.T @ R)) if triv == "left" else (lambda R: logm_so3(R @ R_T.T))
    for j in range(6):
        ends = []
        for sgn in (1.0, -1.0):
            step = sgn * eps * np.eye(3)[j % 3]
            if j < 3:
                E = expm_so3(step)
                ends.append(end(R0 @ E if triv == "left" else E @ R0, mu0))
            else:
                ends.append(end(R0, mu0 + step))
        column = np.concatenate([chart(ends[0][0]) - chart(ends[1][0]), ends[0][1] - ends[1][1]])
        np.testing.assert_allclose(column / (2 * eps), Phi[:, j], atol=1e-6)


# ---------------------------------------------------------------- Heisenberg (Dido)

TAU2 = 8.98681891581813          # second positive root of tan(tau/2) = tau/2, times 2


@pytest.mark.parametrize("pz", [2.0, -0.7])
def test_heisenberg_first_conjugate_time_is_2pi_over_pz(pz):
    field, jac = _heisenberg()
    T = 9.5 / abs(pz)
    flow = so.jacobi_fields(field, [0.0, 0.0, 0.0], [1.0, 0.3, pz], T, jacobian=jac)
    s = so.conjugate_times(flow)
    np.testing.assert_allclose(s.times, [2 * np.pi / abs(pz), TAU2 / abs(pz)], atol=TOL)
    assert s.multiplicities == (1, 1)
    # the closed form, and its order 5 at 0 (the log-log slope); only past t_min is the scaled
    # matrix trusted: below it sigma is under SIGMA_TOL and its sign is not read
    closed = lambda t: -1.09 * t * (2 - 2 * np.cos(pz * t) - pz * t * np.sin(pz * t)) / pz**4
    for t in (0.3, 1.0, 2.0, 4.0):
        assert np.linalg.det(flow.variations(t)[0]) / closed(t) == pytest.approx(1.0, abs=TOL)
    d = [abs(np.linalg.det(flow.variations(t)[0])) for t in (1e-3, 1e-2)]
    assert np.log10(d[1] / d[0]) == pytest.approx(5.0, abs=0.01)
    assert 0.0 < s.t_min < 0.01 * T and s.t[0] == s.t_min
    def sigma(t):                       # column j over the whole Jacobi field's norm
        dx, dp = flow.variations(t)
        return np.linalg.svd(dx / np.linalg.norm(np.vstack([dx, dp]), axis=0), compute_uv=False)[-1]
    assert sigma(s.t_min / 2) <= so.SIGMA_TOL < sigma(s.t_min)
    with pytest.raises(ValueError, match=r"t_min = 0.0001: .* <= SIGMA_TOL"):
        so.conjugate_times(flow, t_min=1e-4)


@pytest.mark.parametrize("frac, index", [(0.8, 0), (1.2, 1), (1.9, 2)])
def test_heisenberg_reduced_hessian_index_matches_the_conjugate_count(frac, index):
    """A nonlinear check: T = frac 2 pi/p_z holds 0, 1 or 2 of the conjugate times 2 pi/p_z and
    8.9868/p_z.  The transcription is evaluated at the extremal sampled at its nodes (not the
    discrete KKT point: the residual is O(h^2), a quarter when h halves) with least-squares
    multipliers; the inertia is that of the nearby discrete extremal's as long as no eigenvalue
    is near 0 (none is within EIG_RTOL here)."""
    field, jac = _heisenberg()
    pz, p0 = 2.0, [1.0, 0.3, 2.0]
    T = frac * 2 * np.pi / pz
    assert so.second_order(field, [0.0, 0.0, 0.0], p0, T, lambda t, x, p: np.eye(2),
                           jacobian=jac).morse_index == index
    flow = so.jacobi_fields(field, [0.0, 0.0, 0.0], p0, T, jacobian=jac)
    x, u = ca.SX.sym("x", 3), ca.SX.sym("u", 2)
    f = ca.vertcat(u[0], u[1], (x[0] * u[1] - x[1] * u[0]) / 2)
    residuals = []
    for N in (10, 20):
        tt = np.linspace(0.0, T, N + 1)
        X = np.array([flow.state(t)[0] for t in tt])
        P = np.array([flow.state(t)[1] for t in tt])
        U = -np.column_stack([P[:, 0] - X[:, 1] * P[:, 2] / 2, P[:, 1] + X[:, 0] * P[:, 2] / 2])
        d = trapezoidal(f=f, L=ca.sumsqr(u) / 2, x=x, u=u, t=tt, X=X, U=U, x_start=[0.0, 0.0, 0.0],
                        x_end=X[-1])
        neg, zero, _ = inertia(d["H_L"], d["J_g"])
        assert (neg, zero) == (index, 0)
        residuals.append(d["kkt_residual"])
    assert 3.5 < residuals[0] / residuals[1] < 4.5


# ---------------------------------------------------------------- no invented roots

def _planted(root=None):
    """diag(t, t^3, t^6 + rounding noise of 1e-18), a zero of order 10 at 0 whose sign near 0 is the
    noise's; times (t - root) when a genuine root is planted."""
    def M(t):
        last = (t**6 + 1e-18 * np.sin(1e7 * t)) * (1.0 if root is None else t - root)
        return np.diag([t, t**3, last])
    return M


def _naive_roots(M, T):
    ts = np.geomspace(1e-6, T, 4000)
    d = np.array([np.linalg.det(M(t)) for t in ts])
    return ts[:-1][d[:-1] * d[1:] < 0]


def test_planted_rounding_roots_near_zero_are_not_reported():
    M = _planted()
    assert len(_naive_roots(M, 1.0)) > 10 and np.max(_naive_roots(M, 1.0)) < 0.01
    s = so.find_conjugate_times(M, 1.0, scale=lambda t: np.ones(3))
    assert s.times == ()
    assert 0.04 < s.t_min < 0.1                     # where t^6 passes SIGMA_TOL = 1e-8


def test_planted_genuine_root_is_the_only_one_reported():
    M = _planted(root=0.7)
    s = so.find_conjugate_times(M, 1.0, scale=lambda t: np.ones(3))
    assert len(s.times) == 1 and abs(s.times[0] - 0.7) < TOL and s.multiplicities == (1,)
    assert np.min(_naive_roots(M, 1.0)) < 0.01         # a naive sign test would invent more


# ---------------------------------------------------------------- the result and bad input

def test_result_has_exactly_the_interface_fields_and_is_json_ready():
    r = so.second_order(osc_field, [0.0], [1.0], 4.0, osc_huu, jacobian=osc_jac,
                        reduced_hessian_negative_eigenvalues=_oscillator_index(4.0, 40))
    d = json.loads(json.dumps(r.as_dict()))
    assert list(d) == ["method", "legendre_min_eig", "conjugate_times", "morse_index",
                       "local_minimum", "reduced_hessian_negative_eigenvalues"]
    assert d["morse_index"] == d["reduced_hessian_negative_eigenvalues"] == 1
    assert abs(d["conjugate_times"][0] - np.pi) < TOL


@pytest.mark.parametrize("T", [0.0, -1.0, np.nan, np.inf, "x"])
def test_bad_horizon_is_refused(T):
    with pytest.raises(ValueError, match=r"T = .* is out of range \(valid: a finite number T > 0\)"):
        so.jacobi_fields(osc_field, [0.0], [1.0], T)


def test_bad_input_is_refused_naming_the_value():
    flow = so.jacobi_fields(osc_field, [0.0], [1.0], 2.0, jacobian=osc_jac)
    with pytest.raises(ValueError, match=r"x0 = \[nan\] is out of range"):
        so.jacobi_fields(osc_field, [np.nan], [1.0], 2.0)
    with pytest.raises(ValueError, match=r"x0 has 2 entries and p0 1"):
        so.jacobi_fields(osc_field, [0.0, 0.0], [1.0], 2.0)
    with pytest.raises(ValueError, match=r"end_projection has shape \(1, 2\) .*square \(1, 1\)"):
        so.conjugate_times(flow, end_projection=np.ones((1, 2)))
    with pytest.raises(ValueError, match=r"end_projection = \[\[0.5\]\] is out of range"):
        so.conjugate_times(flow, end_projection=[[0.5]])
    with pytest.raises(ValueError, match=r"end_projection = \[\[nan\]\] is out of range"):
        so.conjugate_times(flow, end_projection=[[np.nan]])
    with pytest.raises(ValueError, match=r"t_min = 3.0 is out of range \(valid: 0 < t_min < T = 2.0\)"):
        so.conjugate_times(flow, t_min=3.0)
    with pytest.raises(ValueError, match=r"H_uu\(t = 0\) = .* is out of range"):
        so.legendre(lambda t: np.array([[np.nan]]), [0.0])
    with pytest.raises(ValueError, match=r"H_uu\(t = 0\) has shape \(1, 2\)"):
        so.legendre(lambda t: np.ones((1, 2)), [0.0])
    with pytest.raises(ValueError, match=r"not finite at t = "):
        so.jacobi_fields(lambda t, x, p: (-p, x * (np.nan if t > 1 else 1.0)), [0.0], [1.0], 2.0,
                         jacobian=osc_jac)
    with pytest.raises(ValueError, match=r"R0 = .* is out of range \(valid: a rotation matrix"):
        so.jacobi_fields(_so3_field, [], [1.0, 0.0, 0.0], 1.0, R0=2 * np.eye(3))
    with pytest.raises(ValueError, match=r"trivialisation = 'middle' is out of range"):
        so.jacobi_fields(_so3_field, [], [1.0, 0.0, 0.0], 1.0, R0=np.eye(3), trivialisation="middle")
    with pytest.raises(ValueError, match=r"reduced_hessian_negative_eigenvalues = -1 is out of range"):
        so.second_order(osc_field, [0.0], [1.0], 2.0, osc_huu, reduced_hessian_negative_eigenvalues=-1)
    with pytest.raises(ValueError, match=r"t_min = nan is out of range"):
        so.conjugate_times(flow, t_min=np.nan)
    with pytest.raises(ValueError, match=r"column scales .* \(valid: finite and > 0\)"):
        so.find_conjugate_times(lambda t: np.diag([t, t - 0.5]), 1.0)   # a column vanishes at 0.5
    with pytest.raises(ValueError, match=r"H_L \(2, 2\) and J_g \(1, 3\)"):
        inertia(np.eye(2), np.ones((1, 3)))
    with pytest.raises(ValueError, match=r"J_g has a NaN"):
        inertia(np.eye(2), [[np.nan, 0.0]])


def test_jacobi_fields_tolerances_are_the_callers_and_checked():
    """rtol/atol (an added option): the oscillator's field dx = -sin t at T = 5 pi/2 (hand) is met
    to the tolerance asked, so the difference of two runs estimates the coarser one's error."""
    errs = {}
    for tol in (1e-6, 1e-12):
        flow = so.jacobi_fields(osc_field, [0.0], [1.0], 2.5 * np.pi, jacobian=osc_jac, rtol=tol, atol=tol)
        errs[tol] = abs(float(flow.variations(2.5 * np.pi)[0][0, 0]) + 1.0)
    assert errs[1e-12] < 1e-10 < errs[1e-6] < 1e-4
    for bad in (0.0, 1.0, np.nan, True, "1e-9"):
        with pytest.raises(ValueError, match=r"rtol = .* is out of range \(valid: None or a number in \(0, 1\)\)"):
            so.jacobi_fields(osc_field, [0.0], [1.0], 1.0, rtol=bad)
    with pytest.raises(ValueError, match=r"atol = -1.0 is out of range"):
        so.jacobi_fields(osc_field, [0.0], [1.0], 1.0, atol=-1.0)


# ---------------------------------------------------------------- the Riccati test (added)

@pytest.mark.parametrize("a", [0.0, 1.0, -1.0, 3.0])
def test_riccati_blows_up_at_the_oscillators_focal_time_by_hand(a):
    """Oscillator with a terminal cost a x(T)^2/2: K' = A_21 + A_22 K - K A_11 - K A_12 K = 1 + K^2
    from K(T) = a, so K(t) = tan(t - T + arctan a) (by hand), which blows up where
    T - t = pi/2 + arctan(a): the focal time of the test above."""
    T = 5.0
    sol = ric.riccati(lambda t: osc_jac(t, None, None), T, [[a]])
    assert not sol.bounded
    assert abs(sol.blow_up_time - (T - np.pi / 2 - np.arctan(a))) < TOL


@pytest.mark.parametrize("T", [4.0, 7.0])
def test_riccati_penalised_fixed_end_blows_up_at_the_conjugate_time_pi(T):
    """Fixed ends, x(0) and x(T): the penalty c x(T)^2/2 (K_T = c) blows up at T - pi/2 -
    arctan(c), which tends to T - pi as c grows: the conjugate time pi of the fixed problem
    (conjugate pairs are pi apart) appears as the blow-up, backward from T."""
    for c in (1e3, 1e9):
        sol = ric.riccati(lambda t: osc_jac(t, None, None), T, [[c]])
        assert abs((T - sol.blow_up_time) - (np.pi / 2 + np.arctan(c))) < TOL
    assert abs((T - sol.blow_up_time) - np.pi) < TOL


def test_riccati_bounded_below_the_conjugate_time_certifies_and_matches_by_hand():
    """T = 3 < pi with the fixed end penalised by c = 1e3: K(t) = tan(t - T + arctan c) stays
    finite on [0, T] (the certificate: index 0, a strict minimum, as second_order says there), and
    K(0) = tan(arctan(c) - T) by hand; with the module's oscillator verdict for T = 3."""
    T, c = 3.0, 1e3
    sol = ric.riccati(lambda t: osc_jac(t, None, None), T, [[c]])
    assert sol.bounded and sol.t[0] == T and sol.t[-1] == 0.0
    assert sol.K0[0, 0] == pytest.approx(np.tan(np.arctan(c) - T), rel=1e-8)
    assert so.second_order(osc_field, [0.0], [1.0], T, osc_huu, jacobian=osc_jac).local_minimum
    # the breakpoints split the integration, not the answer
    cut = ric.riccati(lambda t: osc_jac(t, None, None), T, [[c]], breakpoints=[0.7, 2.2])
    assert cut.K0[0, 0] == pytest.approx(sol.K0[0, 0], rel=1e-9)


@pytest.mark.parametrize("triv", ["left", "right"])
def test_riccati_on_so3_blows_up_at_2pi_over_speed_with_the_end_hessian(triv):
    """The SO(3) geodesic (conjugate at 2 pi/|mu|, multiplicity 2) in a trivialised chart, fixed
    end R(T) = R_T penalised: phi = nu . log(R_T^T R) + c |log(R_T^T R)|^2 / 2 with nu = mu(T)
    (its transversality).  By hand, log(Exp(xi) Exp(s eta)) = xi + s eta + s xi x eta / 2 + ..., so
    the trivialised gradient at R_T Exp(xi) is nu + nu x xi / 2 + c xi: K_T = hat(nu)/2 + c I
    (left; -hat(nu)/2 right, where the product is Exp(s eta) Exp(xi)).  accessory_matrix adds the
    chart's term to the caller's Jacobian, and K blows up at T - 2 pi/|mu| - 1/c (the penalty's
    shift, measured).  Without the antisymmetric part the end plane is not Lagrangian in the
    trivialised form, and the blow-up is missed: the end Hessian is not optional."""
    speed = 1.7
    mu = speed * np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    T = 1.2 * 2 * np.pi / speed
    flow = so.jacobi_fields(_so3_field, [], mu, T, jacobian=_so3_jac, R0=expm_so3([0.4, 0.1, -0.2]),
                            trivialisation=triv)
    A = ric.accessory_matrix(flow, _so3_field, _so3_jac)
    sign = 1.0 if triv == "left" else -1.0
    np.testing.assert_allclose(A(0.3)[:3, :3], -sign * hat(-mu), atol=1e-12)   # omega = -mu
    for c in (1e2, 1e3):
        sol = ric.riccati(A, T, sign * hat(mu) / 2 + c * np.eye(3))
        assert abs((T - sol.blow_up_time) - 2 * np.pi / speed) < 2.0 / c
    assert ric.riccati(A, T, 1e2 * np.eye(3)).bounded


def test_riccati_refuses_bad_input_naming_the_value():
    A = lambda t: osc_jac(t, None, None)       # noqa: E731
    with pytest.raises(ValueError, match=r"K_T has shape \(2,\) \(valid: a square"):
        ric.riccati(A, 1.0, [1.0, 2.0])
    with pytest.raises(ValueError, match=r"A\(t = 1\) has shape \(2, 2\) \(valid: \(4, 4\)\)"):
        ric.riccati(A, 1.0, np.eye(2))
    with pytest.raises(ValueError, match=r"breakpoints = \[1.5\] are out of range"):
        ric.riccati(A, 1.0, [[1.0]], breakpoints=[1.5])
    with pytest.raises(ValueError, match=r"T = -1.0 is out of range"):
        ric.riccati(A, -1.0, [[1.0]])
    with pytest.raises(ValueError, match=r"K_T = \[\[nan\]\] is out of range"):
        ric.riccati(A, 1.0, [[np.nan]])


def test_the_scan_points_stacked_get_what_each_gets_alone():
    """_search evaluates its scan points as one stack (second_order._scaled_stack): each point's
    determinant and least singular value of the column-scaled matrix equal, to the last bit,
    _scaled's of that point alone; a bad column scale is refused naming its t."""
    rng = np.random.default_rng(3)
    for n in (1, 3, 14):
        pairs = [(rng.standard_normal((n, n)), rng.uniform(0.5, 2.0, n)) for _ in range(30)]
        ts = 0.5 * np.arange(30)
        d, s = so._scaled_stack(pairs, ts)
        for k, (M, norms) in enumerate(pairs):
            det, sv = so._scaled(M, norms)
            assert d[k] == det and s[k] == sv[-1], (n, k)
    pairs[7] = (pairs[7][0], np.r_[0.0, pairs[7][1][1:]])
    with pytest.raises(ValueError, match=r"at t = 3\.5 \(valid: finite and > 0\)"):
        so._scaled_stack(pairs, ts)
