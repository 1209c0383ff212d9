"""Putkaradze & Rogers Sec. 3.2 (seed 000): the ball's controlled equations (3.34)-(3.65), derived by SymPy.

kappa = A^{-1} b and eta = A^{-1} lambda_Omega are 3x3 solves at the nodes; the tests check the
assembled right-hand side against the hand-written (2.3) (``dynamics.omega_dot``), the printed
(3.63), the Hamiltonian structure (central differences of the regular Hamiltonian, which exercises
the implicit rule), and the assembled Jacobian against central differences.
Tolerances: 1e-11 relative for identities evaluated in floating point, 1e-6 for central differences.
"""

import numpy as np
import pytest
import sympy as sp

from rollingrobots import so3
from rollingrobots.ball import ball_control, dynamics, paths
from rollingrobots.ball.ball_tpbvp import BallProblem, Obstacle
from rollingrobots.ball.parameters import BallParameters
from rollingrobots.generated import ball_control_n3 as gen

BALL = BallParameters.from_json("pr_ball_three_rails.json")
OBST = (Obstacle((0.4, 0.5), 0.2, 1.5, "tanh", 0.1), Obstacle((0.8, 0.3), 0.25, 2.0, "relu4"))
PROB = BallProblem(BALL, gamma=(0.3, 0.7, 0.5), alpha=2.0, beta=0.5, delta=0.1, Fe=(0.1, -0.2, 0.05), obstacles=OBST)
NX = 15


def _random_y(rng, N=4):
    q = rng.normal(size=(4, N))
    q /= np.linalg.norm(q, axis=0)
    z = rng.uniform(0.0, 1.2, (2, N))
    z[:, :2] = np.array([[0.45, 0.55], [0.7, 0.25]]).T[:, :N]     # inside each obstacle (both kinds active)
    return np.vstack([rng.uniform(0, 2 * np.pi, (3, N)), rng.normal(size=(3, N)), q, rng.normal(size=(3, N)), z,
                      rng.normal(size=(NX, N))])


def test_derivation_is_regular():
    """derive(3) completes: it raises RuntimeError itself unless H_uu = diag(gamma) (3.62), so the
    assertion below repeats that check from outside."""
    d = ball_control.derive(3)
    assert d["H_uu"] == sp.diag(*d["symbols"]["gamma"])


def test_direct_model_is_the_derivations_model():
    """derive_model(3), what the direct method's CasADi model is built from, holds the same A, b, f,
    L, sigma, psi and centre of mass as the full derive(3) from which the TPBVP code is generated
    (the two share the code that builds them: this guards the split, not the physics)."""
    full, model = ball_control.derive(3), ball_control.derive_model(3)
    for key in ("A", "b", "f", "L", "sigma", "psi", "cm", "Gamma", "zdot"):
        assert model[key] == full[key], key
    assert model["x"] == full["x"] and model["symbols"] == full["symbols"]
    assert "jac_partial" not in model


def test_state_equation_is_the_uncontrolled_ball_2_3(rng):
    """x' at u = pi: Omega' is the hand-written (2.3) with F_e in the body frame, q' = q Omega# / 2, z' = (omega x r e3)_12."""
    y = _random_y(rng)
    rhs = PROB.rhs(y, (0.3, 0.2))
    u = PROB.control(y, (0.3, 0.2))
    th, thd, q, W = y[:3].T, y[3:6].T, y[6:10].T, y[10:13].T
    R = so3.quat_to_rot(q)
    Gamma = R[:, 2, :]
    Fe_body = np.einsum("nji,j->ni", R, PROB.Fe)
    Wd = dynamics.omega_dot(BALL, Gamma, W, th, thd, u.T, Fe_body=Fe_body)
    np.testing.assert_allclose(rhs[10:13].T, Wd, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(rhs[0:3], y[3:6], rtol=1e-14)
    np.testing.assert_allclose(rhs[3:6], u, rtol=1e-14)
    np.testing.assert_allclose(rhs[6:10].T, 0.5 * so3.quat_multiply(q, np.column_stack([0 * W[:, 0], W])), atol=1e-14)
    omega = np.einsum("nij,nj->ni", R, W)
    np.testing.assert_allclose(rhs[13:15].T, np.cross(omega, [0, 0, BALL.r])[:, :2], atol=1e-14)
    # the versor constraint is invariant: q . q' = 0
    np.testing.assert_allclose(np.sum(y[6:10] * rhs[6:10], 0), 0, atol=1e-14)


def test_control_matches_printed_3_63(rng):
    y = _random_y(rng)
    Z = PROB.rails_at(y[:3].T)
    m = np.array([BALL.m0, *BALL.masses])
    for k in range(y.shape[1]):
        R = so3.quat_to_rot(y[6:10, k])
        Gamma = R[2]
        zeta = np.vstack([BALL.zeta0, Z[0][k]])
        s = BALL.r * Gamma + zeta
        A = sum(m[i] * dynamics.hat2(s[i]) for i in range(4)) - np.diag(BALL.d)
        lam_W = y[NX + 10:NX + 13, k]
        for i in range(3):
            c = m[i + 1] * np.cross(s[i + 1], Z[1][k, i])
            pi_printed = -(y[NX + 3 + i, k] + lam_W @ np.linalg.solve(A, c)) / PROB.gamma[i]
            assert PROB.control(y[:, k:k + 1])[i, 0] == pytest.approx(pi_printed, rel=1e-11)


@pytest.mark.ledger("pr", "(3.65)")
def test_tpbvp_is_the_hamiltonian_system_of_the_regular_hamiltonian(rng):
    """x' = H^_lambda, lambda' = -H^_x by central differences of H^(y) (pi, eta, kappa recomputed)."""
    y = _random_y(rng, 3)
    zd = (0.3, 0.6)
    rhs = PROB.rhs(y, zd)
    h = 1e-6
    for k in range(2 * NX):
        e = np.zeros((2 * NX, 1))
        e[k] = h
        dH = (PROB.regular_hamiltonian(y + e, zd) - PROB.regular_hamiltonian(y - e, zd)) / (2 * h)
        if k < NX:
            np.testing.assert_allclose(rhs[NX + k], -dH, rtol=1e-6, atol=1e-6, err_msg=f"lambda'_{k}")
        else:
            np.testing.assert_allclose(rhs[k - NX], dH, rtol=1e-6, atol=1e-6, err_msg=f"x'_{k - NX}")


@pytest.mark.parametrize("N", [3, 6])      # point by point (scalar backends) and vectorised
def test_jacobian_by_central_differences(rng, N):
    y = _random_y(rng, N)
    zd = (0.3, 0.6)
    J = PROB.jacobian(y, zd)
    h = 1e-6
    for k in range(2 * NX):
        e = np.zeros((2 * NX, 1))
        e[k] = h
        num = (PROB.rhs(y + e, zd) - PROB.rhs(y - e, zd)) / (2 * h)
        np.testing.assert_allclose(J[:, k, :], num, rtol=1e-6, atol=2e-6, err_msg=f"column {k}")


def test_compiled_node_functions_equal_the_numpy_module(rng):
    """BallProblem evaluates the generated pieces from their CasADi transcription, compiled and
    mapped over the nodes (ball_tpbvp._gen).  Against the NumPy module's vectorised functions
    (another backend of the same expressions and the same CSE: it shares the derivation, not the
    evaluation) every piece agrees to rounding at 7 random nodes, and so do the right-hand side
    and its Jacobian assembled from them; and one node at a time (a map of 1) gives what the map
    of 7 gives, so rhs, Jacobian, control and Omega' do not depend on how many nodes are
    evaluated together."""
    from rollingrobots.ball import ball_tpbvp

    N = 7
    Y = rng.uniform(-1.0, 1.0, (N, 30))
    Z = [rng.uniform(-1.0, 1.0, (N, 3, 3)) for _ in range(5)]
    par = PROB.vector
    u, eta, kap, zd, Vz = (rng.uniform(-1.0, 1.0, (N, k)) for k in (3, 3, 3, 2, 2))
    Vzz = rng.uniform(-1.0, 1.0, (N, 3))
    cases = {"inertia_matrix": (Y, Z[0], par), "inertia_matrix_jacobian": (Y, Z[0], Z[1], par),
             "torque": (Y, u, *Z[:3], par), "torque_jacobian": (Y, u, *Z[:4], par),
             "optimal_control": (Y, eta, Z[0], Z[1], par),
             "optimal_control_jacobian": (Y, eta, *Z[:3], par),
             "tpbvp_rhs_partial": (Y, u, eta, kap, *Z[:4], par, zd, Vz),
             "tpbvp_rhs_partial_jacobian": (Y, u, eta, kap, *Z, par, zd, Vz, Vzz)}
    assert set(cases) == set(ball_control.NODE_FUNCTIONS)
    for name, args in cases.items():
        ref = getattr(gen, name)(*args)
        got = ball_tpbvp._gen(name, *args)
        assert got.shape == ref.shape and np.abs(ref).max() > 0, name
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13 * np.abs(ref).max(), err_msg=name)
    y = _random_y(rng, N)
    # rhs and Jacobian are one compiled function each (ball_tpbvp._node_system, 3x3 solves by
    # minors); here they are assembled from the NumPy module with LAPACK's solves instead
    Y, Z, _ = PROB._nodes(y, zd)
    _, Vz, Vzz = PROB.potential(Y[:, 13:15])
    A = gen.inertia_matrix(Y, Z[0], par)
    eta = np.linalg.solve(A, Y[:, 25:28, None])[..., 0]
    pi = gen.optimal_control(Y, eta, Z[0], Z[1], par)
    kappa = np.linalg.solve(A, gen.torque(Y, pi, *Z[:3], par)[..., None])[..., 0]
    rhs = gen.tpbvp_rhs_partial(Y, pi, eta, kappa, *Z[:4], par, zd, Vz).T
    P = gen.tpbvp_rhs_partial_jacobian(Y, pi, eta, kappa, *Z, par, zd, Vz, Vzz)
    A_y = gen.inertia_matrix_jacobian(Y, Z[0], Z[1], par).reshape(N, 3, 3, 30)
    E = np.zeros((3, 30))
    E[:, 25:28] = np.eye(3)
    deta = np.linalg.solve(A, E - np.einsum("nikj,nk->nij", A_y, eta))
    PI = gen.optimal_control_jacobian(Y, eta, *Z[:3], par)
    dpi = PI[..., :30] + PI[..., 30:] @ deta
    B = gen.torque_jacobian(Y, pi, *Z[:4], par)
    dkap = np.linalg.solve(A, B[..., :30] + B[..., 30:] @ dpi - np.einsum("nikj,nk->nij", A_y, kappa))
    jac = np.moveaxis(P[..., :30] + P[..., 30:33] @ dpi + P[..., 33:36] @ deta + P[..., 36:] @ dkap, 0, -1)
    for name, ref in (("rhs", rhs), ("jacobian", jac)):
        np.testing.assert_allclose(getattr(PROB, name)(y, zd), ref, rtol=0, atol=1e-12 * np.abs(ref).max(),
                                   err_msg=name)
    for name in ("rhs", "jacobian", "control", "omega_dot"):
        whole = getattr(PROB, name)(y, zd)
        one = np.stack([getattr(PROB, name)(y[:, k:k + 1], zd[k:k + 1])[..., 0] for k in range(N)], -1)
        assert np.abs(whole).max() > 0
        np.testing.assert_allclose(one, whole, rtol=0, atol=1e-12 * np.abs(whole).max(), err_msg=name)


def test_obstacle_derivatives_by_central_differences(rng):
    z = rng.uniform(0.2, 1.0, (20, 2))
    for ob in OBST:
        V, G, Hs = paths.obstacle_derivatives(z, ob.center, ob.radius, ob.height, kind=ob.kind, eps=ob.eps)
        h = 1e-6
        for j in range(2):
            e = np.zeros(2)
            e[j] = h
            Vp, Gp, _ = paths.obstacle_derivatives(z + e, ob.center, ob.radius, ob.height, kind=ob.kind, eps=ob.eps)
            Vm, Gm, _ = paths.obstacle_derivatives(z - e, ob.center, ob.radius, ob.height, kind=ob.kind, eps=ob.eps)
            np.testing.assert_allclose(G[:, j], (Vp - Vm) / (2 * h), rtol=1e-6, atol=1e-7)
            np.testing.assert_allclose(Hs[:, :, j], (Gp - Gm) / (2 * h), rtol=1e-5, atol=1e-5)
    with pytest.raises(ValueError, match="centre"):
        paths.obstacle_derivatives([0.4, 0.5], (0.4, 0.5), 0.2, 1.0)


def test_obstacles_add_their_potential_at_the_ball_position_to_cost_and_hamiltonian(rng):
    """(3.45): the obstacles enter the running cost L (and so H^ = L + lambda . f of (3.64)) only as
    sum_j V_j(z) at the ball's position z = (x, y), the last two entries of x; the same problem without
    obstacles differs by exactly that (mutation testing, issue 10 item 7: a slice of y reaching past z
    went unseen)."""
    import dataclasses

    y = _random_y(rng)
    free = dataclasses.replace(PROB, obstacles=())
    z = y[NX - 2:NX].T
    V = sum(paths.obstacle_potential(z, ob.center, ob.radius, ob.height, kind=ob.kind, eps=ob.eps) for ob in OBST)
    assert np.all(V[:2] > 0.01)                      # the first two nodes lie inside the obstacles
    np.testing.assert_allclose(PROB.running_cost(y) - free.running_cost(y), V, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(PROB.regular_hamiltonian(y) - free.regular_hamiltonian(y), V, rtol=1e-9, atol=1e-9)


TARGETS = np.r_[np.zeros(3), np.zeros(3), [1.0, 0, 0, 0], np.zeros(3), [0.0, 0.0], [0.01, -0.02], np.zeros(3),
                np.zeros(3), [1.0, 1.0]]


@pytest.mark.ledger("pr", "(3.31)", "(3.38)", "(3.57)")
def test_final_conditions_match_the_paper(rng):
    """psi of (3.38): the CM in the spatial frame translated to the GC, first two components; rest; position."""
    yb = _random_y(rng, 1)[:, 0]
    nu = rng.normal(size=10)
    Z = PROB.rails_at(yb[:3][None])
    out = gen.final_conditions(yb, nu, Z[0][0], Z[1][0], PROB.vector, TARGETS)
    m = np.array([BALL.m0, *BALL.masses])
    zeta = np.vstack([BALL.zeta0, Z[0][0]])
    cm = so3.quat_to_rot(yb[6:10]) @ (m @ zeta) / BALL.M
    psi = [cm[0] - 0.01, cm[1] + 0.02, *yb[3:6], *yb[10:13], yb[13] - 1, yb[14] - 1]
    np.testing.assert_allclose(out[:10], psi, atol=1e-14)
    h = 1e-6

    def G(y):
        Zy = PROB.rails_at(y[:3][None])
        return nu @ gen.final_conditions(y, nu, Zy[0][0], Zy[1][0], PROB.vector, TARGETS)[:10]

    Gx = np.array([(G(yb + h * e) - G(yb - h * e)) / (2 * h) for e in np.eye(2 * NX)[:NX]])
    np.testing.assert_allclose(out[10:], yb[NX:] - Gx, rtol=1e-7, atol=1e-8)


def test_boundary_jacobians_by_central_differences(rng):
    ya = _random_y(rng, 1)[:, 0]
    yb = _random_y(rng, 1)[:, 0]
    nu = rng.normal(size=10)
    h = 1e-6
    Ja = gen.initial_conditions_jacobian(ya, TARGETS)
    num = np.column_stack([(gen.initial_conditions(ya + h * e, TARGETS) - gen.initial_conditions(ya - h * e, TARGETS))
                           / (2 * h) for e in np.eye(2 * NX)])
    np.testing.assert_allclose(Ja, num, atol=1e-8)

    def fin(v):
        y, n_ = v[:2 * NX], v[2 * NX:]
        Z = PROB.rails_at(y[:3][None])
        return gen.final_conditions(y, n_, Z[0][0], Z[1][0], PROB.vector, TARGETS)

    v = np.concatenate([yb, nu])
    Z = PROB.rails_at(yb[:3][None])
    Jb = gen.final_conditions_jacobian(yb, nu, Z[0][0], Z[1][0], Z[2][0], PROB.vector, TARGETS)
    num = np.column_stack([(fin(v + h * e) - fin(v - h * e)) / (2 * h) for e in np.eye(len(v))])
    np.testing.assert_allclose(Jb, num, rtol=1e-6, atol=1e-7)


def test_bad_problem_is_rejected():
    with pytest.raises(ValueError, match="gamma"):
        BallProblem(BALL, gamma=(1.0, 0.0, 1.0))
    with pytest.raises(ValueError, match="n = 3"):
        BallProblem(BallParameters.from_json("pr_disk_two_rails.json"), gamma=(1, 1, 1))
    with pytest.raises(ValueError, match="kind"):
        Obstacle((0, 0), 0.1, 1.0, kind="gauss")
    with pytest.raises(ValueError, match=r"^obstacle center = \[0.1, 0.2, 0.3\] must have 2 components$"):
        Obstacle((0.1, 0.2, 0.3), 0.1, 1.0)


@pytest.mark.parametrize("name", ["alpha", "beta", "delta"])
def test_a_negative_weight_is_refused_with_its_value(name):
    """The weights of (3.49) must be >= 0: a negative one is refused with its name, value and range
    (mutation testing, issue 10 item 7: the message's value could be broken unseen)."""
    with pytest.raises(ValueError, match=rf"^{name} = -0.25 is out of range \(valid range: >= 0\)$"):
        BallProblem(BALL, gamma=(1.0, 1.0, 1.0), **{name: -0.25})


def test_costate_theta_blocks_match_the_generated_rows():
    """(BC.2)-(BC.5): the theta and theta' blocks built from derivation.derive_ball (derived from the
    kinematics, in Gamma) against the generated rhs_partial rows (SymPy on the printed (3.36), in
    the versor) at random points: independent algebra."""
    from rollingrobots.ball import ball_control

    cb = ball_control.costate_theta_blocks(n_points=3, seed=1)
    assert cb["residual"] < 1e-10
    assert cb["b_theta"] != cb["b_theta"] * 0
