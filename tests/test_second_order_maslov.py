"""The Maslov count of conjugate and focal times (rollingrobots.maslov) on the hand examples of
tests/test_second_order.py, and on one whose coordinates are badly scaled.

The answers are by hand (see tests/test_second_order.py's docstring): the oscillator's conjugate
times k pi (free end: T - pi/2 - k pi), the sphere's antipode pi, the Heisenberg problem's
2 pi/|p_z| and tau_2/|p_z|.  The badly scaled example: two decoupled oscillators of frequencies 1
and w, the second written in the canonical coordinates xi = x2/c, eta = c p2 (a symplectic change
of variables, so the conjugate times do not change: k pi and k pi/w).  Its Jacobi field from
deta(0) = 1 has dxi = -sin(w t)/(w c^2): with c^2 = 1e7 the column-scaled matrix of the rank test
has a second singular value ~1e-7 |sin(w t)| < MULTIPLICITY_TOL = 1e-6 at every conjugate time of
the first oscillator, so the rank test counts multiplicity 2 there; the orthonormal frame's
eigen-angles are known to rounding whatever the scale and count 1.
"""

import numpy as np
import pytest

from rollingrobots import maslov
from rollingrobots import second_order as so

TOL = 1e-6


def osc_jac(t, x, p):
    return np.array([[0.0, -1.0], [1.0, 0.0]])


def _osc_flow(T):
    return so.jacobi_fields(lambda t, x, p: (-p, x), [0.0], [1.0], T, jacobian=osc_jac)


def test_oscillator_conjugate_times_k_pi_each_simple_and_positive():
    times, mult, s = maslov.maslov_conjugate_times(_osc_flow(3.5 * np.pi))
    np.testing.assert_allclose(times, [np.pi, 2 * np.pi, 3 * np.pi], rtol=0, atol=TOL)
    assert mult == (1, 1, 1) and set(s.directions) == {1}
    assert s.isotropy < 1e-12 and 0.0 < s.start < 1e-6     # the degenerate start is short


def test_oscillator_free_end_focal_times_by_hand():
    times, mult, s = maslov.maslov_conjugate_times(_osc_flow(5.0), end_projection=np.eye(1))
    np.testing.assert_allclose(times, [5.0 - 1.5 * np.pi, 5.0 - np.pi / 2], atol=TOL)
    assert mult == (1, 1)
    # terminal cost a x(T)^2/2: the field ending there vanishes at T - pi/2 - arctan(a) - k pi
    times, mult, _ = maslov.maslov_conjugate_times(_osc_flow(5.0), end_projection=np.eye(1),
                                                   end_hessian=np.eye(1))
    np.testing.assert_allclose(times, [5.0 - np.pi / 2 - np.pi / 4], atol=TOL)


def test_oscillator_conjugate_at_the_end_is_listed_and_flagged():
    times, mult, s = maslov.maslov_conjugate_times(_osc_flow(np.pi))
    assert len(times) == 1 and abs(times[0] - np.pi) < TOL and s.end_crossing and mult == (1,)


def _sphere():
    import sympy as sp
    th, ph, pth, pph = sp.symbols("theta phi p_theta p_phi")
    H = -(pth**2 + pph**2 / sp.sin(th) ** 2) / 2
    z = [th, ph, pth, pph]
    rhs = sp.Matrix([sp.diff(H, pth), sp.diff(H, pph), -sp.diff(H, th), -sp.diff(H, ph)])
    f, J = sp.lambdify(z, rhs, "numpy"), sp.lambdify(z, rhs.jacobian(z), "numpy")

    def field(t, x, p):
        v = np.asarray(f(*x, *p), dtype=float).ravel()
        return v[:2], v[2:]

    return field, lambda t, x, p: np.asarray(J(*x, *p), dtype=float)


def test_sphere_geodesic_conjugate_at_the_antipode():
    field, jac = _sphere()
    a = 0.6
    flow = so.jacobi_fields(field, [np.pi / 2, 0.0], [-np.sin(a), -np.cos(a)], 4.0, jacobian=jac)
    times, mult, s = maslov.maslov_conjugate_times(flow)
    assert len(times) == 1 and abs(times[0] - np.pi) < TOL and mult == (1,)


def _heisenberg_jac(t, x, p):
    """d(x', p')/d(x, p) of H = -((p_x - y p_z/2)^2 + (p_y + x p_z/2)^2)/2, by hand."""
    X, Y, _ = x
    px, py, pz = p
    a, b = px - Y * pz / 2, py + X * pz / 2
    # x' = H_p = (-a, -b, (Y a - X b)/2); p' = -H_x = (b pz/2, -a pz/2, 0)
    da = np.array([0.0, -pz / 2, 0.0, 1.0, 0.0, -Y / 2])      # d a / d(x, y, z, px, py, pz)
    db = np.array([pz / 2, 0.0, 0.0, 0.0, 1.0, X / 2])
    dz = 0.5 * (Y * da + a * np.eye(6)[1] - X * db - b * np.eye(6)[0])
    return np.array([-da, -db, dz, 0.5 * (pz * db + b * np.eye(6)[5]),
                     -0.5 * (pz * da + a * np.eye(6)[5]), np.zeros(6)])


def _heisenberg_field(t, x, p):
    X, Y, _ = x
    px, py, pz = p
    a, b = px - Y * pz / 2, py + X * pz / 2
    return np.array([-a, -b, (Y * a - X * b) / 2]), np.array([b * pz / 2, -a * pz / 2, 0.0])


@pytest.mark.parametrize("pz", [2.0, -0.7])
def test_heisenberg_conjugate_times_2pi_and_tau2_over_pz(pz):
    T = 9.5 / abs(pz)
    flow = so.jacobi_fields(_heisenberg_field, [0.0, 0.0, 0.0], [1.0, 0.3, pz], T,
                            jacobian=_heisenberg_jac)
    times, mult, s = maslov.maslov_conjugate_times(flow)
    np.testing.assert_allclose(times, [2 * np.pi / abs(pz), 8.98681891581813 / abs(pz)], atol=TOL)
    assert mult == (1, 1) and len(set(s.directions)) == 1


def test_heisenberg_hand_jacobian_is_the_field_s_derivative():
    x, p = np.array([0.3, -0.2, 0.1]), np.array([1.0, 0.3, 2.0])
    z, h = np.concatenate([x, p]), 1e-6
    num = np.column_stack([(np.concatenate(_heisenberg_field(0, *np.split(z + h * e, 2)))
                            - np.concatenate(_heisenberg_field(0, *np.split(z - h * e, 2)))) / (2 * h)
                           for e in np.eye(6)])
    np.testing.assert_allclose(_heisenberg_jac(0, x, p), num, atol=1e-8)


C2, W2 = 1e7, 1.3      # the scale c^2 of the second oscillator's coordinates, its frequency


def _scaled_flow(T):
    """Oscillators x1 (frequency 1) and xi = x2/c (frequency w) in canonical coordinates (xi, eta =
    c p2): H = -(p1^2 + x1^2)/2 - (eta^2/c^2 + w^2 c^2 xi^2)/2."""
    A = np.zeros((4, 4))
    A[0, 2], A[2, 0] = -1.0, 1.0
    A[1, 3], A[3, 1] = -1.0 / C2, W2**2 * C2

    def field(t, x, p):
        z = A @ np.concatenate([x, p])
        return z[:2], z[2:]

    return so.jacobi_fields(field, [0.0, 0.0], [1.0, 1.0], T, jacobian=lambda t, x, p: A)


def test_badly_scaled_coordinates_rank_test_over_counts_maslov_does_not():
    T = 3.5
    flow = _scaled_flow(T)
    hand = sorted([np.pi] + [k * np.pi / W2 for k in (1, 2)])     # 2.4166, 3.1416, 4.83 > T
    hand = [t for t in hand if t < T]
    times, mult, s = maslov.maslov_conjugate_times(flow)
    np.testing.assert_allclose(times, hand, atol=TOL)
    assert mult == (1, 1) and s.isotropy < 1e-9
    # the rank test finds the same times but counts the tiny second column as multiplicity
    rank = so.conjugate_times(flow)
    np.testing.assert_allclose(rank.times, hand, atol=TOL)
    assert sum(rank.multiplicities) > sum(mult)


def test_non_canonical_coordinates_are_refused():
    """Scaling x without p's inverse scaling breaks the symplectic form: W is not unitary, and
    the count says so instead of returning a number."""
    D = np.diag([1.0, 1e3])
    R = np.array([[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]])

    def frame(t):       # two oscillators' fields, rotated (canonical), then x and p both by D
        X = np.diag([-np.sin(t), -np.sin(2 * t) / 2])
        Y = np.diag([np.cos(t), np.cos(2 * t)])
        return np.vstack([D @ R @ X, D @ R @ Y])

    with pytest.raises(ValueError, match="not Lagrangian"):
        maslov.maslov_search(frame, 4.0)


def test_bad_input_is_refused_naming_the_value():
    with pytest.raises(ValueError, match="L = -1.0 is out of range"):
        maslov.maslov_search(lambda u: np.eye(2, 1), -1.0)
    with pytest.raises(ValueError, match=r"frame of shape \(3, 1\)"):
        maslov.orthonormal_frame(np.ones((3, 1)))
    with pytest.raises(ValueError, match="n_uniform = -2 is out of range"):
        maslov.maslov_search(lambda u: np.array([[-np.sin(u)], [np.cos(u)]]), 1.0, n_uniform=-2)
    with pytest.raises(ValueError, match="start = 2.0 is out of range"):
        maslov.maslov_search(lambda u: np.array([[-np.sin(u)], [np.cos(u)]]), 1.0, start=2.0)


def test_stacked_frames_give_each_frame_its_own_numbers():
    """The scan evaluates its points as one stack (maslov._unitaries, maslov._windings): each
    frame's W, isotropy defect and least singular value, and each interval's (net, turn), equal
    to the last bit what the formulas give a frame alone, written out here from the module's
    docstring (QR with R's diagonal made positive, W = U U^T with U = X + iY, the winding
    (Delta - (phi_b - phi_a)) / 2 pi).  Random planes of the sizes the book scans (n = 1, 3, 14)."""
    rng = np.random.default_rng(7)
    for n in (1, 3, 14):
        Z = rng.standard_normal((40, 2 * n, n))
        W, iso, sig = maslov._unitaries(Z)
        alone = []
        for k in range(len(Z)):
            Q, R = np.linalg.qr(Z[k])
            Q = Q * np.sign(np.diag(R))
            X, Y = Q[:n], Q[n:]
            U = X + 1j * Y
            alone.append(U @ U.T)
            assert np.array_equal(W[k], alone[k]), (n, k)
            assert iso[k] == np.max(np.abs(X.T @ Y - Y.T @ X)), (n, k)
            assert sig[k] == np.linalg.svd(X, compute_uv=False)[-1], (n, k)
        got = maslov._windings(W)
        assert len(got) == len(Z) - 1
        for k in range(len(Z) - 1):
            step = np.angle(np.linalg.eigvals(alone[k].conj().T @ alone[k + 1]))
            phi = [np.sum(np.angle(np.linalg.eigvals(alone[j]))) for j in (k, k + 1)]
            wind = (np.sum(step) - (phi[1] - phi[0])) / (2 * np.pi)
            assert got[k] == (int(np.rint(wind)), float(np.max(np.abs(step)))), (n, k)
