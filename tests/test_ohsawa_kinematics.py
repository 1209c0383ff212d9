"""Ohsawa Sections 2-3 (seed 001): the generated kinematics against the printed formulas,
numerical derivatives, an independent integration of the raw constraints, and invariants."""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp

from rollingrobots import so3
from rollingrobots.generated import sphero_kinematics as gen
from rollingrobots.sphero import derivation as d
from rollingrobots.sphero import model, printed

PAPER = np.array([1.0, 0.3, 0.75, 0.8, 1.0, 5.0])  # r, rho, h, w, I_s, J of Fig. 5's caption
SYMS = [d.phi1, d.phi2, d.dphi1, d.dphi2, *d.PARAMETER_ORDER]


def _random_points(rng, n=25):
    phi = rng.uniform(-30, 30, size=(n, 2))
    dphi = rng.normal(size=(n, 2)) * 3
    params = np.column_stack([rng.uniform(0.5, 2, n), rng.uniform(0.05, 0.4, n), rng.uniform(0.2, 1, n),
                              rng.uniform(0.2, 1, n), rng.uniform(0.5, 2, n), rng.uniform(0, 10, n)])
    return phi, dphi, params


def _printed(expr):
    return sp.lambdify(SYMS, expr, "numpy")


# --- 1. against the paper's printed formulas (independent transcription) -------------


@pytest.mark.parametrize("name, printed_expr", [
    ("angular_velocity", printed.eq9b_omega),
    ("center_velocity", printed.eq9b_xdot),
])
@pytest.mark.ledger("ohsawa", "(9b)")
def test_vector_field_matches_printed_9b(name, printed_expr, rng):
    f_printed = _printed(printed_expr())
    phi, dphi, params = _random_points(rng)
    got = getattr(gen, name)(phi, dphi, params)
    for k in range(len(phi)):
        want = np.asarray(f_printed(*phi[k], *dphi[k], *params[k]), float).ravel()
        np.testing.assert_allclose(got[k], want, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("name, printed_expr", [("connection_so3", printed.eq13), ("connection_r2", printed.eq14)])
@pytest.mark.ledger("ohsawa", "(13)", ids="connection_so3-eq13")
@pytest.mark.ledger("ohsawa", "(14)", ids="connection_r2-eq14")
def test_connection_forms_match_printed_13_14(name, printed_expr, rng):
    f_printed = _printed(printed_expr())
    phi, dphi, params = _random_points(rng)
    got = getattr(gen, name)(phi, params)
    for k in range(len(phi)):
        want = np.asarray(f_printed(*phi[k], *dphi[k], *params[k]), float)
        np.testing.assert_allclose(got[k], want, rtol=1e-12, atol=1e-14)


@pytest.mark.ledger("ohsawa", "(7)", "(8)")
def test_c_and_heading_match_printed_7_8(rng):
    phi, dphi, params = _random_points(rng)
    c_printed = _printed(printed.c())
    psi_printed = _printed(printed.eq8())
    for k in range(len(phi)):
        args = (*phi[k], *dphi[k], *params[k])
        assert gen.coupling_constant(params[k]) == pytest.approx(c_printed(*args), rel=1e-13)
        assert gen.unit_heading(phi[k], params[k]) == pytest.approx(psi_printed(*args), rel=1e-12, abs=1e-14)
    assert gen.coupling_constant(PAPER) == pytest.approx(0.3 / (2 * 0.8 * 6))  # by hand


@pytest.mark.ledger("ohsawa", "(4)", "(5)")
def test_wheel_solution_matches_printed_4_5_and_is_exact():
    sol = d.solve_wheel_constraints()
    assert sp.simplify(sp.Matrix(sol["omega"][:2]) - printed.eq4()) == sp.zeros(2, 1)
    assert sp.simplify(sol["omega"][2] - printed.eq5()) == 0
    assert sol["residual"] == sp.zeros(6, 1)
    assert sp.factor(sol["det_YtY"] - 8 * d.h**2 * d.w**2 * (d.h**2 + d.w**2)) == 0


@pytest.mark.ledger("ohsawa", "(6)")
def test_spin_solution_matches_printed_6_7():
    spin = d.spin_constraint_solution()
    assert sp.simplify(spin["omega3"] - printed.eq6()) == 0
    assert sp.simplify(spin["dpsi"] - printed.eq7()) == 0


def test_trajectory_exports_every_array_it_holds():
    """``as_arrays`` (what ``reproduce ... --export`` writes) is every array field of the trajectory, the
    arrays themselves, and nothing else (mutation testing, issue 10 item 7: no test called it)."""
    import dataclasses

    P = model.SpheroParameters.paper()
    tr = model.simulate(P, model.constant_control(1.0, 0.5), T=1.0, n_samples=5)
    out = tr.as_arrays()
    fields = [f.name for f in dataclasses.fields(tr) if f.name != "params"]
    assert list(out) == fields
    assert all(out[k] is getattr(tr, k) and isinstance(out[k], np.ndarray) and len(out[k]) == 5 for k in fields)


# --- 2. numerical derivatives -----------------------------------------------------


@pytest.mark.ledger("ohsawa", "(13)", "(14)", "(15)")
def test_connection_is_minus_the_rate_jacobian_by_complex_step(rng):
    """(15): omega = -A_i phi_i'. Differentiate the generated omega w.r.t. the rates by complex step."""
    phi, dphi, params = _random_points(rng, 10)
    h = 1e-30
    for k in range(len(phi)):
        J_so3 = np.empty((3, 2))
        J_r2 = np.empty((2, 2))
        for i in range(2):
            dz = dphi[k].astype(complex)
            dz[i] += 1j * h
            J_so3[:, i] = gen.angular_velocity(phi[k], dz, params[k]).imag / h
            J_r2[:, i] = gen.center_velocity(phi[k], dz, params[k]).imag / h
        np.testing.assert_allclose(J_so3, -gen.connection_so3(phi[k], params[k]), rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(J_r2, -gen.connection_r2(phi[k], params[k]), rtol=1e-13, atol=1e-15)


@pytest.mark.ledger("ohsawa", "(7)")
def test_heading_rate_by_central_difference(rng):
    """(7) from (8): d/dt psi(phi(t)) = c (u1 - u2), psi' taken by central differences."""
    phi, dphi, params = _random_points(rng, 10)
    eps = 1e-6
    for k in range(len(phi)):
        rate = (gen.unit_heading(phi[k] + eps * dphi[k], params[k])
                - gen.unit_heading(phi[k] - eps * dphi[k], params[k])) / (2 * eps)
        c = gen.coupling_constant(params[k])
        assert rate == pytest.approx(c * (dphi[k, 0] - dphi[k, 1]), rel=1e-7, abs=1e-9)


# --- 3. an independent integration of the raw constraints -------------------------


def _raw_constraint_rhs(p, control):
    """Integrate (phi, psi, R, x) solving the *raw* constraints of Sec. 2 at every instant:
    the two wheel contacts (6 equations), the vertical angular momentum (1 equation) for the
    four unknowns (omega, psi'), and the ground contact for x'. Nothing from (4)-(9)."""
    r, rho, h, w, I_s, J = p

    def rhs(t, y):
        psi, R = y[2], y[3:12].reshape(3, 3)
        u1, u2 = control(t)
        ep = np.array([-np.sin(psi), np.cos(psi), 0.0])
        y1 = np.array([w * np.cos(psi), w * np.sin(psi), -h])
        y2 = -y1 + np.array([0, 0, -2 * h])
        A = np.zeros((7, 4))
        rhs_ = np.zeros(7)
        A[0:3, 0:3] = -so3.hat(y1)          # omega x y1 = -hat(y1) omega
        A[0:3, 3] = -w * ep                  # ... = (w psi' - rho u1) e_psi
        rhs_[0:3] = -rho * u1 * ep
        A[3:6, 0:3] = -so3.hat(y2)
        A[3:6, 3] = w * ep                   # ... = -(w psi' + rho u2) e_psi
        rhs_[3:6] = -rho * u2 * ep
        A[6] = [0, 0, I_s, J]
        z, *_ = np.linalg.lstsq(A, rhs_, rcond=None)
        resid = np.abs(A @ z - rhs_).max()
        assert resid < 1e-12, f"raw constraints inconsistent: residual {resid}"
        om, dpsi = z[:3], z[3]
        xdot = r * np.cross(om, [0.0, 0.0, 1.0])[:2]   # [x'; 0] + omega x (-r e3) = 0
        return np.concatenate([[u1, u2, dpsi], (so3.hat(om) @ R).ravel(), xdot])

    return rhs


@pytest.mark.parametrize("control", [model.slalom_control(), model.constant_control(2.0, -0.5)])
@pytest.mark.ledger("ohsawa", "(8)", "(9b)", ids="u0")
def test_trajectory_matches_raw_constraint_integration(control):
    p = model.SpheroParameters.paper()
    T = 20.0
    traj = model.simulate(p, control, T=T, n_samples=41)
    y0 = np.concatenate([[0, 0, 0], np.eye(3).ravel(), [0, 0]])
    sol = solve_ivp(_raw_constraint_rhs(p.as_array(), lambda t: control(t)), (0, T), y0,
                    t_eval=traj.t, rtol=1e-11, atol=1e-12, method="DOP853")
    assert sol.success
    Y = sol.y.T
    np.testing.assert_allclose(traj.phi, Y[:, 0:2], atol=1e-8)
    np.testing.assert_allclose(traj.psi, Y[:, 2], atol=1e-8)     # the holonomic constraint (8)
    np.testing.assert_allclose(traj.R, Y[:, 3:12].reshape(-1, 3, 3), atol=1e-7)
    np.testing.assert_allclose(traj.x, Y[:, 12:14], atol=1e-7)


# --- 4. invariants and hand solutions ----------------------------------------------


def test_constraints_and_group_structure_hold_along_trajectories():
    p = model.SpheroParameters.paper()
    traj = model.simulate(p, model.slalom_control(), T=50.0, n_samples=501)
    res = model.constraint_residuals(traj)
    assert res["ground_contact_velocity"] < 1e-12
    assert res["wheel_contact_velocity"] < 1e-12
    assert res["vertical_angular_momentum"] < 1e-12
    assert res["so3_defect"] < 1e-7
    assert np.all(np.abs(np.linalg.det(traj.R) - 1) < 1e-7)


def test_constraint_residuals_measure_a_known_violation():
    """constraint_residuals reports the largest violation at a sample (not a sum over samples): a trajectory
    perturbed by hand violates each raw constraint by a known amount.  Adding delta e3 to omega leaves the ground
    contact (delta e3 x (-r e3) = 0) but slips each wheel contact by delta w along e_psi and adds I_s delta to the
    vertical angular momentum; an offset (delta, 0) of x' slips the ground contact by delta; scaling the
    quaternion by 1 + delta is a norm drift delta."""
    from dataclasses import replace

    p = model.SpheroParameters.paper()
    traj = model.simulate(p, model.slalom_control(), T=10.0, n_samples=101)
    delta = 1e-3
    spun = model.constraint_residuals(replace(traj, omega=traj.omega + [0.0, 0.0, delta]))
    assert spun["ground_contact_velocity"] < 1e-12
    assert spun["wheel_contact_velocity"] == pytest.approx(delta * p.w, rel=1e-8)
    assert spun["vertical_angular_momentum"] == pytest.approx(delta * p.I_s, rel=1e-8)
    slid = model.constraint_residuals(replace(traj, xdot=traj.xdot + [delta, 0.0]))
    assert slid["ground_contact_velocity"] == pytest.approx(delta, rel=1e-8)
    assert slid["wheel_contact_velocity"] < 1e-12
    base = model.constraint_residuals(traj)
    assert base["quaternion_norm_drift"] < 1e-9
    drift = model.constraint_residuals(replace(traj, quat=traj.quat * (1 + delta)))
    assert drift["quaternion_norm_drift"] == pytest.approx(delta, rel=1e-5)


def test_straight_roll_has_the_hand_solution():
    """u = (1, 1): psi = 0, omega = (-rho/h, 0, 0), so R(T) = exp(-(rho T/h) hat(e1)), x(T) = (0, r rho T/h)."""
    p = model.SpheroParameters.paper()
    T = 5.0
    traj = model.simulate(p, model.constant_control(1.0, 1.0), T=T, n_samples=11)
    np.testing.assert_allclose(traj.x[-1], [0.0, p.r * p.rho * T / p.h], atol=1e-9)
    np.testing.assert_allclose(traj.R[-1], so3.expm_so3([-p.rho * T / p.h, 0, 0]), atol=1e-9)


def test_two_samples_are_the_ends_of_the_hand_solution():
    """n_samples = 2 (the smallest valid) gives t = 0 and t = T of the straight roll's hand solution."""
    p = model.SpheroParameters.paper()
    traj = model.simulate(p, model.constant_control(1.0, 1.0), T=2.0, n_samples=2)
    np.testing.assert_allclose(traj.t, [0.0, 2.0])
    np.testing.assert_allclose(traj.x, [[0.0, 0.0], [0.0, p.r * p.rho * 2.0 / p.h]], atol=1e-9)


@pytest.mark.ledger("ohsawa", "(10)")
def test_right_invariance_of_the_rotation():
    """The distribution is invariant under R -> R R0: starting from R0 gives R(t) R0."""
    p = model.SpheroParameters.paper()
    R0 = so3.expm_so3([0.3, -1.1, 0.4])
    a = model.simulate(p, model.slalom_control(), T=10.0, n_samples=5)
    b = model.simulate(p, model.slalom_control(), T=10.0, n_samples=5, quat0=so3.rot_to_quat(R0)[()])
    np.testing.assert_allclose(b.R, a.R @ R0, atol=1e-8)


@pytest.mark.parametrize("field, value, match", [
    ("rho", -0.3, r"rho = -0.3 is out of range \(valid range: rho > 0\)"),
    ("h", 0.0, r"h = 0.0 is out of range \(valid range: h > 0"),
    ("J", -1.0, r"J = -1.0 is out of range \(valid range: J >= 0\)"),
    ("r", float("nan"), r"r = nan is not finite"),
])
def test_invalid_parameters_are_named(field, value, match):
    with pytest.raises(ValueError, match=match):
        model.SpheroParameters.paper(**{field: value})


def test_invalid_horizon_is_named():
    with pytest.raises(ValueError, match=r"T = -1.0 is out of range"):
        model.simulate(model.SpheroParameters.paper(), model.constant_control(1, 1), T=-1.0)


def test_schematic_is_drawn_from_the_parameters():
    """The drawing's contact points sit at (+-w, -h) of the parameter set it is given."""
    from rollingrobots.sphero import drawing

    q = model.SpheroParameters.paper(w=0.5, h=0.6)
    fig = drawing.schematic(q)
    ax = fig.axes[0]
    pts = {tuple(np.round(np.ravel(ln.get_xydata())[:2], 12)) for ln in ax.lines if ln.get_marker() == "o"}
    assert pts == {(0.5, -0.6), (-0.5, -0.6)}
    with pytest.raises(ValueError, match="psi"):
        drawing.schematic(q, psi=np.nan)


def test_constant_control_is_vectorized_over_t():
    from rollingrobots.sphero.model import constant_control

    u = constant_control(0.3, -1.2)
    assert np.asarray(u(2.5)).shape == (2,)
    t = np.linspace(0.0, 1.0, 7).reshape(7, 1)             # any shape of t: one (u1, u2) per time
    U = u(t)
    assert U.shape == (7, 1, 2)
    assert np.all(U[..., 0] == 0.3) and np.all(U[..., 1] == -1.2)


def test_constant_control_at_integer_times_keeps_its_values():
    """u(t) = (u1, u2) at an integer time or grid too: the controls are not truncated to integers (NumPy's
    full_like takes the dtype of t), scalar or batch (mutation testing, issue 10 item 7: no test called a
    control at integer times)."""
    u = model.constant_control(0.5, -1.5)
    np.testing.assert_array_equal(u(0), [0.5, -1.5])
    np.testing.assert_array_equal(u(np.arange(3)), [[0.5, -1.5]] * 3)


def test_targeted_rewrites_of_the_derivation_give_what_simplify_gave():
    """solve_wheel_constraints and connection_forms use trigsimp/factor/expand (and no call where
    simplify changed nothing) in place of sp.simplify: every output is the very expression
    (structurally equal) that sp.simplify gave at that step."""
    Y, b = d.wheel_constraint_system()
    sw = d.solve_wheel_constraints()
    YtY = sp.simplify(Y.T * Y)
    om = sp.simplify(YtY.inv() * (Y.T * b))
    assert sw["YtY"] == YtY
    assert sw["det_YtY"] == sp.factor(sp.simplify(YtY.det()))
    assert sw["omega"] == om
    assert sw["residual"] == sp.simplify(Y * om - b) == sp.zeros(6, 1)
    cf = d.connection_forms()
    for name in ("A_so3", "A_R2"):
        assert cf[name] == sp.simplify(cf[name])
