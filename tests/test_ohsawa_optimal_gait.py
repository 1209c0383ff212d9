"""The Sphero's cheapest loops (issue 13): the generated full-state Pontryagin system and its solver.

Independence:
* the hand transcription below builds u*, H, omega* and y' = g(y) in NumPy from the paper's
  *printed* connection forms (13)-(14) (``sphero.printed``, typed from the paper, never derived),
  with gamma' = -dH/dphi by central differences of the hand H; nothing of gait_derivation is used;
* the Jacobians are checked by the complex step on the generated right-hand sides (this shares
  the generated g with what it checks, but not the symbolic differentiation);
* Example 6.3's least cost 1289.3924122524822 comes from the Sec. 6 pipeline
  (``tests/expected/ohsawa_optimal.json``: closed-form pendulum flow + DOP853 shooting), not from
  this solver;
* the re-simulation uses SciPy's DOP853 on the matrix ODE R' = hat(omega) R with the kinematics
  (9b) of ``sphero_kinematics``, not RKMK4 and not the generated gait module.
"""

import numpy as np
import pytest
import sympy as sp

from rollingrobots import so3
from rollingrobots.generated import sphero_gait as gg
from rollingrobots.sphero import derivation as d
from rollingrobots.sphero import gait, gait_derivation, gait_results, model, printed

P = model.SpheroParameters.paper()
PA = P.as_array()
EX63_LEAST_COST = 1289.3924122524822     # tests/expected/ohsawa_optimal.json (Sec. 6 pipeline)

_A = sp.lambdify([d.phi1, d.phi2, *d.PARAMETER_ORDER], printed.eq13())
_AR = sp.lambdify([d.phi1, d.phi2, *d.PARAMETER_ORDER], printed.eq14())


def _hand_u(y):
    A = np.asarray(_A(y[0], y[1], *PA), float)
    AR = np.asarray(_AR(y[0], y[1], *PA), float)
    return y[4:6] - A.T @ y[6:9] - AR.T @ y[9:11], A, AR


def _hand_H(y):
    u, _, _ = _hand_u(y)
    return 0.5 * u @ u


def _hand_rhs(y):
    u, A, AR = _hand_u(y)
    om = -A @ u
    eps = 1e-6
    dH = np.array([(_hand_H(y + eps * e) - _hand_H(y - eps * e)) / (2 * eps) for e in np.eye(11)[:2]])
    return np.concatenate([u, -AR @ u, -dH, np.cross(om, y[6:9]), [0.0, 0.0]]), om


def _random_y(rng, n=8):
    return np.column_stack([rng.uniform(-6, 6, (n, 4)), rng.normal(0, 3, (n, 2)), rng.normal(0, 3, (n, 3)),
                            rng.normal(0, 3, (n, 2))])


@pytest.mark.ledger("ohsawa", "(13)", "(14)")
def test_printed_connection_forms_are_the_derived_ones(rng):
    """Precondition of the hand transcription: (13)-(14) as printed equal the derived forms."""
    for y in _random_y(rng, 5):
        from rollingrobots.generated import sphero_kinematics as gk

        np.testing.assert_allclose(_A(y[0], y[1], *PA), gk.connection_so3(y[:2], PA), atol=1e-14)
        np.testing.assert_allclose(_AR(y[0], y[1], *PA), gk.connection_r2(y[:2], PA), atol=1e-14)


def test_generated_functions_match_the_hand_transcription(rng):
    for y in _random_y(rng):
        u, _, _ = _hand_u(y)
        rhs, om = _hand_rhs(y)
        np.testing.assert_allclose(gg.gait_control(y, PA), u, rtol=1e-12, atol=1e-12)
        assert float(gg.gait_hamiltonian(y, PA)) == pytest.approx(_hand_H(y), rel=1e-12)
        np.testing.assert_allclose(gg.gait_angular_velocity(y, PA), om, rtol=1e-12, atol=1e-12)
        # gamma' by central differences (step 1e-6): error ~1e-10 on entries of size ~10
        np.testing.assert_allclose(gg.gait_rhs(y, PA), rhs, rtol=1e-7, atol=1e-7)


def test_generated_jacobians_by_complex_step(rng):
    """Shares gait_rhs with what it checks; checks the symbolic differentiation (complex step, exact
    to rounding)."""
    hstep = 1e-30
    for y in _random_y(rng, 4):
        J = gg.gait_jacobian(y, PA)
        Jw = gg.gait_angular_velocity_jacobian(y, PA)
        for k in range(11):
            yc = y.astype(complex)
            yc[k] += 1j * hstep
            np.testing.assert_allclose(J[:, k], gg.gait_rhs(yc, PA).imag / hstep, rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(Jw[:, k], gg.gait_angular_velocity(yc, PA).imag / hstep,
                                       rtol=1e-12, atol=1e-12)


def test_symbolic_invariants_and_released_attitude():
    inv = gait_derivation.invariants()
    assert inv["dH/dt"] == 0 and inv["d|mu|^2/dt"] == 0
    diffs = gait_derivation.released_attitude_check()
    assert all(sp.Matrix([v]).is_zero_matrix if not isinstance(v, sp.MatrixBase) else v.is_zero_matrix
               for v in diffs.values())


def test_flow_conserves_H_and_the_body_momentum(rng):
    """Along y' = g(y), R' = hat(omega*) R (RKMK4): H constant, and R^T mu constant (the momentum
    map of the right action, Noether); a wrong sign in the Lie-Poisson equation breaks the second.
    The state moves: |mu(T) - mu(0)| is order 1."""
    y0 = np.concatenate([[0, 0, 0, 0], [1.0, -0.5], [2.0, -1.0, 3.0], [1.5, 0.5]])
    fl = gait.flow(P, y0, 6.0, 600)
    y, Q = fl["y"][:, 0], fl["Q"][:, 0]
    H = gg.gait_hamiltonian(y, PA)
    M = np.einsum("nji,nj->ni", Q, y[:, 6:9])
    assert np.ptp(H) < 1e-9 * H[0]
    assert np.max(np.abs(M - M[0])) < 1e-9
    assert np.linalg.norm(y[-1, 6:9] - y[0, 6:9]) > 0.5


def test_multiple_shooting_jacobian_by_finite_differences(rng):
    """The variational equations and the product rule for R(T) against central differences of the
    residual itself (steps 1e-6 relative)."""
    tg = gait_results.fig6_target(P)
    prob = gait._Problem(P, tg["R_target"], tg["x_target"], tg["T"], np.zeros(2), 3, 20)
    z = np.concatenate([[1.0, 0.5, 0.3, -0.2, 0.1, 0.4, -0.3], rng.normal(0, 1, 18)])
    F, J, _ = prob.evaluate(z)
    Jfd = np.empty_like(J)
    for k in range(z.size):
        e = np.zeros_like(z)
        e[k] = 1e-6 * max(1.0, abs(z[k]))
        Jfd[:, k] = (prob.evaluate(z + e, jac=False)[0] - prob.evaluate(z - e, jac=False)[0]) / (2 * e[k])
    np.testing.assert_allclose(J, Jfd, rtol=1e-5, atol=1e-6 * np.max(np.abs(J)))


def test_bad_targets_raise_naming_the_value():
    with pytest.raises(ValueError, match=r"T = 0.0 is out of range \(valid range: finite T > 0\)"):
        gait.validate_target(np.eye(3), [0, 0], 0.0)
    with pytest.raises(ValueError, match="T = -2"):
        gait.solve_indirect(P, np.eye(3), [0, 0], -2.0, np.zeros(7))
    with pytest.raises(ValueError, match="R_target is not a rotation"):
        gait.validate_target(np.diag([1.0, 1.0, -1.0]), [0, 0], 1.0)      # a reflection: det -1
    with pytest.raises(ValueError, match="R_target is not a rotation"):
        gait.validate_target(np.eye(3) + 1e-6, [0, 0], 1.0)
    with pytest.raises(ValueError, match="x_target"):
        gait.validate_target(np.eye(3), [np.nan, 0], 1.0)
    with pytest.raises(ValueError, match="R_target is not a rotation"):
        gait_results.optimal_gait(fast=True, R11=2.0)


def test_cli_refuses_a_non_positive_horizon_and_a_non_rotation(tmp_path):
    from rollingrobots.cli import main

    assert main(["reproduce", "ohsawa-optimal-gait", "--set", "T_steering=-1", "--out", str(tmp_path)]) == 2
    assert main(["reproduce", "ohsawa-optimal-gait", "--set", "R12=0.9", "--out", str(tmp_path)]) == 2


@pytest.fixture(scope="module")
def fig6_solution():
    tg = gait_results.fig6_target(P)
    dsol, isol = gait.solve_from_cold(P, tg["R_target"], tg["x_target"], tg["T"], N=80, M=8,
                                      steps_per_segment=40)
    return tg, dsol, isol


def test_fig6_extremal_reaches_the_target_and_resimulates(fig6_solution):
    tg, dsol, isol = fig6_solution
    ex = gait.extremal_path(P, isol, 2001)
    assert gait_results.rotation_error(ex["R"][-1], tg["R_target"]) < 1e-7
    assert np.linalg.norm(ex["x"][-1] - tg["x_target"]) < 1e-7
    assert np.linalg.norm(ex["phi"][-1]) < 1e-7
    assert np.ptp(ex["H"]) < 1e-9 * ex["H"][0]
    rs = gait_results.resimulate(P, ex["t"], ex["u"], tg["T"])
    assert gait_results.rotation_error(rs["R_T"], tg["R_target"]) < 1e-6
    assert np.linalg.norm(rs["x_T"] - tg["x_target"]) < 1e-6
    assert np.linalg.norm(rs["phi_T"]) < 1e-6
    # the target is a genuine rotation and displacement (so the errors above are not trivial)
    assert gait_results.rotation_error(np.eye(3), tg["R_target"]) > 0.3


@pytest.mark.ledger("ohsawa", "(21)")
def test_fig6_direct_from_cold_against_indirect_and_the_loop(fig6_solution):
    """The trapezoidal rule's O(h^2) cost error at N = 80 is below 1e-3 relative; the optimum
    beats the paper's loop (21) traversed at constant speed in the same T, (alpha + beta) / 2."""
    tg, dsol, isol = fig6_solution
    assert abs(dsol["cost"] - isol["cost"]) < 1e-3 * isol["cost"]
    loop_cost = (np.pi + 1.5 * np.pi) / 2              # hand: (alpha + beta) / 2
    assert tg["loop_length"] ** 2 / (2 * tg["T"]) == pytest.approx(loop_cost, rel=1e-12)
    assert isol["cost"] < 0.95 * loop_cost
    assert isol["cond_single"] > 1e5        # the ill-conditioning the issue predicts (measured ~1e8)


@pytest.mark.ledger("ohsawa", "Example 6.3")
def test_example63_recovered_with_the_attitude_released():
    d63, s63 = gait.solve_from_cold(P, None, [1.0, 1.0], 10.0, phi_T=(10 * np.pi, 10 * np.pi), N=80,
                                    guess_coeffs=(0.0, 0.0, 0.0, 0.0), steps_per_segment=60)
    assert s63["cost"] == pytest.approx(EX63_LEAST_COST, rel=1e-7)
    assert np.max(np.abs(s63["mu0"])) < 1e-8       # transversality mu(T) = 0 forces mu = 0
    assert d63["cost"] > s63["cost"] - 1e-6 * s63["cost"]


def test_shooting_raises_with_its_residual_when_it_cannot_converge():
    tg = gait_results.fig6_target(P)
    with pytest.raises(gait.ShootingError, match="residual"):
        gait.solve_indirect(P, tg["R_target"], tg["x_target"], tg["T"], np.full(7, 1e4), M=2,
                            steps_per_segment=10, continuation_steps=2, max_halvings=1)


@pytest.mark.slow
def test_json_keys_and_export_layout(tmp_path):
    """The public interface of issue 13: the JSON keys and the --export arrays (a full CLI run,
    ~1-2 min: make test-slow)."""
    import json

    from rollingrobots.cli import main

    out = tmp_path / "gait.npz"
    assert main(["reproduce", "ohsawa-optimal-gait", "--fast", "--quiet", "--out", str(tmp_path),
                 "--export", str(out)]) == 0
    numbers = json.loads((tmp_path / "ohsawa-optimal-gait" / "numbers.json").read_text())
    keys = {"name", "T", "R_target", "x_target", "cost", "cost_direct_cold", "cost_loop", "endpoint_error_R",
            "endpoint_error_x", "loop_closure_error", "H_drift", "n_extremals_found"}
    assert [t["name"] for t in numbers["targets"]] == ["fig6", "steering"]
    for t in numbers["targets"]:
        assert keys <= set(t)
        assert np.asarray(t["R_target"]).shape == (3, 3) and len(t["x_target"]) == 2
    assert "ex63_recovered_cost" in numbers
    # the second-order interface: each target (and each of its extremals) has its own, the top none
    so_keys = {"method", "legendre_min_eig", "conjugate_times", "morse_index", "local_minimum",
               "reduced_hessian_negative_eigenvalues"}
    assert "second_order" not in numbers
    for t in numbers["targets"]:
        assert set(t["second_order"]) == so_keys
        assert t["second_order"] == t["extremals"][0]["second_order"]      # the least-cost one's
        assert all(set(e["second_order"]) == so_keys for e in t["extremals"])
        assert isinstance(t["second_order"]["morse_index"], int)
        assert isinstance(t["second_order"]["local_minimum"], bool)
        assert isinstance(t["second_order"]["conjugate_times"], list)
    data = np.load(out)
    for n in ("fig6", "steering"):
        t = data[f"{n}_t"]
        assert t.shape[0] >= 2001 and np.allclose(np.diff(t), t[1] - t[0])
        for k, shape in (("u", (2,)), ("phi", (2,)), ("x", (2,)), ("R", (3, 3))):
            assert data[f"{n}_{k}"].shape == (t.shape[0],) + shape
        assert np.all(so3.is_rotation(data[f"{n}_R"]))
    assert set(json.loads(str(data["params"]))) == {"r", "rho", "h", "w", "I_s", "J"}


# --- second order: Jacobi fields on SO(3) x R^4 and the direct transcription's reduced Hessian ---

def _stored(name):
    from rollingrobots import paths

    return paths.load_json(gait_results.CACHE)[name]


def test_jacobi_fields_are_the_shooting_sensitivities():
    """The module's layout (permuted generated Jacobians, R varied as Exp(xi) R, DOP853) against the
    shooting's own variational equations (gait.flow: RKMK4 on 2000 steps, the generated order, the
    left perturbation eta of the attitude): dx(T)/dp(0) and dp(T)/dp(0) of the fig6 extremal on
    T = 2, and R(T).  RKMK4's error at h = 1e-3 is ~1e-10 of entries up to ~1e3."""
    from rollingrobots import second_order as so
    from rollingrobots.sphero import gait_second_order as gso

    z = np.asarray(_stored("fig6")["extremals"][0]["z"][:7])
    T = 2.0
    f, A, _ = gso.canonical_system(P)
    flow = so.jacobi_fields(f, np.zeros(4), np.concatenate([z[2:5], z[0:2], z[5:7]]), T, jacobian=A,
                            R0=np.eye(3), trivialisation="right")
    Phi = flow.fundamental(T)[:, 7:]
    fl = gait.flow(P, np.concatenate([[0, 0, 0, 0], z]), T, 2000, sensitivity=True)
    cols = gso.PERM[4:]                   # module costate (mu, gamma, p) -> generated indices
    ref = np.concatenate([fl["Seta"][0][:, cols], fl["Sy"][0][:, cols][gso.PERM]])
    scale = np.max(np.abs(ref))
    assert scale > 10.0                   # the fields grow: the comparison is not of zeros
    np.testing.assert_allclose(Phi, ref, rtol=0, atol=1e-8 * scale)
    np.testing.assert_allclose(flow.state(T)[0], fl["Q"][-1, 0], atol=1e-9)


def test_compiled_system_is_the_generated_gait_system(rng):
    """jacobi_certificate integrates conjugate.compiled_system; at states with mu != 0 and any
    attitude its field and Jacobian (right-trivialised chart term included) are the generated
    ones of canonical_system (permuted), to rounding of entries up to ~1e2."""
    from rollingrobots import second_order as so
    from rollingrobots.sphero import conjugate
    from rollingrobots.sphero import gait_second_order as gso

    f, A, _ = gso.canonical_system(P)
    C = conjugate.compiled_system(P)
    for y in _random_y(rng, 5):
        yy, pp = y[:4], np.concatenate([y[6:9], y[4:6], y[9:11]])     # module order (mu, gamma, p)
        R = so3.expm_so3(rng.normal(size=3))
        om, dy, dp = f(0.0, R, yy, pp)
        ref = A(0.0, R, yy, pp).copy()
        ref[:3, :3] += so3.hat(om)
        scale = max(1.0, np.max(np.abs(ref)))
        np.testing.assert_allclose(C.jacobian_at(np.concatenate([yy, pp]), R), ref, rtol=0,
                                   atol=1e-13 * scale)
        Y = np.concatenate([R.ravel(), yy, pp, np.eye(14).ravel()])
        d = C.rhs(0.0, Y)
        np.testing.assert_allclose(d[:9], (so3.hat(om) @ R).ravel(), rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(d[9:20], np.concatenate([dy, dp]), rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(d[20:].reshape(14, 14), ref, rtol=0, atol=1e-13 * scale)
    assert so.jacobi_fields(C, np.zeros(4), np.ones(7), 0.1, R0=np.eye(3),
                            trivialisation="right").jacobian == "compiled (CasADi)"


def test_transcription_is_the_direct_solvers_nlp(fig6_solution):
    """The NLP written in gait_second_order is solve_direct's: at IPOPT's solution (N = 80, tol
    1e-9) its KKT residual is IPOPT's accuracy, while at the sampled continuous extremal on the
    same mesh it is O(h^2) ~ 1e-2: a different end condition or cost would leave the first large."""
    from rollingrobots.reduced_hessian import inertia
    from rollingrobots.sphero import gait_second_order as gso

    tg, dsol, isol = fig6_solution
    d = gso.transcription_hessian(P, tg["R_target"], tg["x_target"], dsol["t"], dsol["x"], dsol["u"])
    assert d["constraint_residual"] < 1e-8 and d["kkt_residual"] < 1e-6
    t, X, U = gso._nodes(P, isol, 80)
    assert gso.transcription_hessian(P, tg["R_target"], tg["x_target"], t, X, U)["kkt_residual"] > 1e-3
    red = d["reduced"]
    assert red.shape == (2 * 80 - 5, 2 * 80 - 5)         # 10 (N + 1) unknowns, 8 N + 15 constraints
    assert inertia(red, np.zeros((0, red.shape[0])))[:2] == (0, 0)   # at IPOPT's point, too


def test_fig6_extremal_is_a_local_minimum_by_both_checks(fig6_solution):
    """Indirect and direct agree on index 0: no conjugate time where the sign is trusted (from T/2
    at the latest), T not conjugate, and no negative eigenvalue of the reduced Hessian on 40 and 80
    intervals, its least eigenvalue a steady 3 % of the largest (0.038, 0.032, 0.029 on 20, 40, 80
    measured); the KKT residual of the sampled extremal falls as h^2 (ratio 4 from 40 to 80)."""
    from rollingrobots import second_order as so
    from rollingrobots.sphero import gait_second_order as gso

    tg, dsol, isol = fig6_solution
    c = gso.certify(P, isol, fast=True)
    s, j, r = c.second_order, c.jacobi, c.direct
    assert set(s) == {"method", "legendre_min_eig", "conjugate_times", "morse_index", "local_minimum",
                      "reduced_hessian_negative_eigenvalues"}
    assert s["legendre_min_eig"] == pytest.approx(1.0, abs=1e-12)      # H_uu = I, by hand
    assert s["conjugate_times"] == [] and s["morse_index"] == 0
    assert r["meshes"] == [40, 80] and r["negative"] == [0, 0] and r["zero"] == [0, 0]
    assert s["reduced_hessian_negative_eigenvalues"] == 0 and s["local_minimum"] is True
    assert j["t_min"] <= tg["T"] / 2 and j["scaled_det_sign"] == 1
    # the module's default SIGMA_TOL would trust nothing here: sigma(T) is below it, yet far above
    # the measured error
    assert 100 * j["sigma_tol"] < j["sigma_min_at_T"] < so.SIGMA_TOL
    assert all(0.02 < q < 0.05 for q in r["least_eigenvalue_ratio"])
    assert 3.0 < r["kkt_residual"][0] / r["kkt_residual"][1] < 5.0


def test_past_its_first_conjugate_time_both_checks_count_one():
    """The fig6 extremal continued to 1.5 T (its end state the new target, phi(T) != 0): the Jacobi
    fields meet a sign change near t = 19.50 (1.24 T; 19.4983 measured), and the reduced Hessian
    of the transcription on [0, 1.5 T], which shares nothing with them, has exactly one negative
    eigenvalue on 40 and 80 intervals.  The checks can see a conjugate time of this system."""
    from rollingrobots.sphero import gait_second_order as gso

    stored = _stored("fig6")
    z, T = np.asarray(stored["extremals"][0]["z"][:7]), 1.5 * stored["T"]
    fl = gait.flow(P, np.concatenate([[0, 0, 0, 0], z]), T, 2000)
    yT = fl["y"][-1, 0]
    sol = {"z": z, "T": T, "R_target": fl["Q"][-1, 0], "x_target": yT[2:4], "phi_T": yT[0:2],
           "M": 8, "steps_per_segment": 120}
    c = gso.certify(P, sol, fast=True)
    assert len(c.second_order["conjugate_times"]) == 1
    assert c.second_order["conjugate_times"][0] == pytest.approx(19.4983, abs=1e-3)
    assert c.jacobi["multiplicities"] == [1] and c.second_order["morse_index"] == 1
    assert c.direct["negative"] == [1, 1]
    assert c.second_order["local_minimum"] is False


def test_cancellation_check_agrees_with_simplify_and_refuses_nonzero():
    """gait_derivation._cancels (numerator of together, expanded) says 0 only for 0: on the
    released-attitude differences it agrees with sp.simplify (which the check replaces), and a
    perturbed difference is not 0 for it nor for _zero."""
    from rollingrobots.sphero import optimal

    pm = optimal.pontryagin()
    mc = gait_derivation.maximising_control()
    zero = {s: 0 for s in gait_derivation.MU}
    diff = mc["u_star"].subs(zero) - pm["u_star"]
    assert all(gait_derivation._cancels(e) for e in diff)
    assert sp.simplify(diff) == sp.zeros(2, 1)
    assert gait_derivation._simplified(diff) == sp.simplify(diff)
    bad = diff[0] + sp.sin(d.phi1) ** 2 + sp.cos(d.phi1) ** 2 - 1 + d.rho / 10**6
    assert not gait_derivation._cancels(bad) and not gait_derivation._zero(bad)


def test_extremal_path_memo_is_the_flow_itself():
    """gait._path_flow remembers extremal_path's flow within the process: a second call returns
    the same (read-only) arrays, equal bit for bit to a fresh gait.flow of the same arguments."""
    y0 = np.concatenate([[0, 0, 0, 0], [1.0, -0.5], [0.2, -0.1, 0.3], [1.5, 0.5]])
    first = gait._path_flow(P, y0, 2.0, 40)
    again = gait._path_flow(P, y0.copy(), 2.0, 40)
    fresh = gait.flow(P, y0, 2.0, 40)
    assert again is first
    for k in ("t", "y", "Q"):
        np.testing.assert_array_equal(first[k], fresh[k])
        assert not first[k].flags.writeable
