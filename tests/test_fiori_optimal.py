"""fiori-optimal: the CasADi code path, the control system, the maneuver's checks, settings and failures.

The maneuvers here are reduced (T = 4 s on 40 intervals, or coarser) to keep CI short; the chapter
runs the book's task (T = 10 s, 200 and 400 intervals) in full mode and its key numbers are checked
by tests/test_chapters.py.
"""

import json

import numpy as np
import pytest

from rollingrobots import catalogue, cli, compiled, settable, so3
from rollingrobots.generated import yoke_euler_poincare as NP
from rollingrobots.yoke import euler_poincare as EP
from rollingrobots.yoke import optimal as O
from rollingrobots.yoke.lagrangian import rot_x, rot_y
from rollingrobots.yoke.parameters import SEC52
from rollingrobots.yoke.lagrangian import YokeParameters

ca = pytest.importorskip("casadi")
from rollingrobots.generated import yoke_casadi as C  # noqa: E402

P = YokeParameters(**SEC52)
K = (0.08, 0.02, 0.05)


def _dm(f, *args):
    return np.array(f(*[ca.DM(np.atleast_1d(a)) for a in args]))


def test_casadi_module_matches_the_numpy_module(rng):
    """The CasADi printer path against the NumPy module at random points. Both are rendered from the same
    SymPy expressions (this checks the printer and the CSE replay, not the derivation)."""
    for _ in range(10):
        st, par, fr = rng.normal(size=10), rng.uniform(0.2, 3.0, size=9), rng.normal(size=5)
        np.testing.assert_allclose(_dm(C.equations_110, st, par, fr), NP.equations_110(st, par, fr),
                                   rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(_dm(C.energy, st, par)[0, 0], NP.energy(st, par), rtol=1e-13, atol=1e-13)


def test_reconstruction_against_independent_formulas(rng):
    """Quaternion -> attitude, gamma, the pendulum's axis and the rolling rates against so3.quat_to_rot and
    the formulas of rollingrobots.yoke.simulate; the quaternion rate against R' = R [[w]] by differences."""
    for _ in range(10):
        q = rng.normal(size=4)
        q *= rng.uniform(0.5, 2.0) / np.linalg.norm(q)       # any norm: R(q) is of q / |q|
        w, ang = rng.normal(size=3), rng.normal(size=2)
        R = so3.quat_to_rot(q / np.linalg.norm(q))
        np.testing.assert_allclose(_dm(C.attitude, q), R, atol=1e-14)
        np.testing.assert_allclose(_dm(C.gravity_direction, q).ravel(), R.T @ [0, 0, 1], atol=1e-14)
        np.testing.assert_allclose(_dm(C.pendulum_axis, q, ang).ravel(),
                                   R @ rot_x(ang[0]) @ rot_y(ang[1]) @ [0, 0, 1], atol=1e-14)
        kin = _dm(C.shell_kinematics, q, w, 0.3).ravel()
        sw = R @ w
        np.testing.assert_allclose(kin[4:], [0.3 * sw[1], -0.3 * sw[0]], atol=1e-14)
        h = 1e-6
        Rdot = (so3.quat_to_rot((q + h * kin[:4]) / np.linalg.norm(q + h * kin[:4]))
                - so3.quat_to_rot((q - h * kin[:4]) / np.linalg.norm(q - h * kin[:4]))) / (2 * h)
        np.testing.assert_allclose(Rdot, R @ so3.hat(w), atol=1e-8)


@pytest.mark.parametrize("pairing", O.PAIRINGS)
@pytest.mark.ledger("fiori", "(85)", ids="trace")
@pytest.mark.ledger("fiori", "(110)", ids="physical")
def test_control_system_matches_the_simulators_accelerations(rng, pairing):
    """f(x, u) of the transcription (CasADi, ca.solve) against the NumPy accelerations of (110) that the re-simulation
    integrates (np.linalg.solve), with the forces scaled by the pairing factor: 2 for the trace reading."""
    man = O.Maneuver(pairing=pairing, k=K)
    x, u, f, _ = O.control_system(man)
    F = ca.Function("f", [x, u], [f])
    s = 2.0 if pairing == "trace" else 1.0
    for _ in range(5):
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        X = np.r_[quat, rng.normal(size=9)]
        U = rng.normal(size=2) * 0.1
        got = np.array(F(X, U)).ravel()
        R = so3.quat_to_rot(quat)
        a = EP.accelerations(P, R.T @ [0, 0, 1], X[4], X[5], X[6:9], X[9], X[10], tuple(s * np.array(K)),
                             tuple(s * U))
        np.testing.assert_allclose(got[6:11], np.r_[a["Omega_S_dot"], a["theta_Y_ddot"], a["theta_P_ddot"]],
                                   rtol=1e-11, atol=1e-11)
        np.testing.assert_allclose(got[4:6], X[9:11])


def test_pairing_factor_and_its_errors():
    assert O.pairing_factor("physical") == 1.0 and O.pairing_factor("trace") == 2.0
    with pytest.raises(ValueError, match="pairing = 'couples' is out of range .*physical or trace"):
        O.pairing_factor("couples")


@pytest.fixture(scope="module")
def small():
    """T = 4 s, target (0.10, 0.05) m on 40 and 80 intervals, and a solve from the resting robot."""
    man = O.Maneuver(target=(0.10, 0.05), T=4.0, k=K)
    return man, O.pipeline(man, 40)


def test_small_maneuver_is_verified(small):
    """The cold solve finds the same cost (a local minimum found from two unrelated guesses), the cost moves
    little on the finer mesh, the adaptive RKMK re-simulation of the torques retraces the path (to the mesh's
    second-order accuracy: 4x closer on the 2x finer mesh, bound 3x) and ends at the target, and H_u shrinks as the mesh is refined (ratio > 2 for 2x finer)."""
    man, r = small
    main, fine, cold = r["main"], r["fine"], r["cold"]
    assert main["cost"] > 1e-3                                   # the robot had to do something
    assert abs(cold["cost"] - main["cost"]) <= 1e-8 * main["cost"]
    assert abs(fine["cost"] - main["cost"]) <= 0.02 * main["cost"]
    sim = O.resimulate(man, main, 10)
    err = O.resimulation_error(main, sim)
    assert err < 5e-3 * np.hypot(*man.target)                   # observed 2.1e-3 (h = 0.1 s)
    err_fine = O.resimulation_error(fine, O.resimulate(man, fine, 5))
    assert err / err_fine > 3.0                                  # trapezoidal: second order in h
    assert np.hypot(*(sim["q"][-1, :2] - man.target)) < 5e-3 * np.hypot(*man.target)
    hang = sim["R_S"][-1] @ rot_x(sim["theta_Y"][-1]) @ rot_y(sim["theta_P"][-1]) @ [0, 0, 1]
    assert hang[2] > 0.999                                       # the pendulum hangs at T
    res_main, res_fine = O.optimality(man, main)["H_u_residual"], O.optimality(man, fine)["H_u_residual"]
    assert res_main / res_fine > 2.0 and res_fine < 0.1


def test_staying_at_the_start_costs_nothing():
    """Target = start: resting is admissible with zero torque, so the minimum is 0 (independent of the code)."""
    sol = O.solve(O.Maneuver(target=(0.0, 0.0), T=2.0, k=K), 20, "rest")
    assert sol["cost"] < 1e-12 and np.max(np.abs(sol["u"])) < 1e-6


def test_mirrored_target_costs_the_same(small):
    """The robot is symmetric under y -> -y (theta_Y -> -theta_Y, tau_Y -> -tau_Y): the mirrored target has
    the same cost and the mirrored yoke torque; the transcription does not build this in."""
    man, r = small
    mir = O.solve(O.Maneuver(target=(0.10, -0.05), T=4.0, k=K), 40, "path")
    assert mir["cost"] == pytest.approx(r["main"]["cost"], rel=1e-7)
    np.testing.assert_allclose(mir["u"][:, 0], -r["main"]["u"][:, 0], atol=1e-5)
    np.testing.assert_allclose(mir["u"][:, 1], r["main"]["u"][:, 1], atol=1e-5)


def test_out_of_reach_target_is_reported_with_status_and_residual():
    """0.9 m in 1 s from rest to rest with |tau| <= 0.5 N m: a rolling acceleration of about tau_max / I_C
    ~ 0.2 rad/s^2 (I_C ~ 2.5 kg m^2 about the contact) covers r alpha T^2 / 4 ~ 1.5 cm. IPOPT proves the
    constraints infeasible and the error carries its status and the constraint violation."""
    with pytest.raises(O.ManeuverFailed, match=r"no maneuver to target \(0.9, 0.9\) m in T = 1 s with \|tau\| "
                                               r"<= 0.5 \(infeasible: out of reach in T\): .*status "
                                               r"'Infeasible_Problem_Detected'.*max constraint violation "
                                               r"\d\.\d+e[-+]\d+"):
        O.solve(O.Maneuver(target=(0.9, 0.9), T=1.0, k=K), 20, "path")


def test_cli_out_of_reach_exits_4_with_the_solvers_message(tmp_path, capsys):
    code = cli.main(["reproduce", "fiori-optimal", "--fast", "--set", "target_x=0.9", "--set", "target_y=0.9",
                     "--set", "T=1", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 4, err
    assert "error: the solver found no solution: no maneuver to target (0.9, 0.9) m in T = 1 s" in err
    assert "Infeasible_Problem_Detected" in err and "max constraint violation" in err
    assert not (tmp_path / "fiori-optimal" / "numbers.json").exists()


@pytest.mark.parametrize("setting,value,message", [
    ("target_x", "1.5", "target_x = 1.5 is out of range (valid range: target_x >= -1 and target_x < 1)"),
    ("target_y", "-2", "target_y = -2.0 is out of range (valid range: target_y >= -1 and target_y < 1)"),
    ("T", "0.2", "T = 0.2 is out of range (valid range: T >= 1 and T < 30)"),
    ("tau_max", "0", "tau_max = 0.0 is out of range (valid range: tau_max > 0 and tau_max < 100)"),
    ("pairing", "matrix", "pairing = 'matrix' is out of range (valid range: pairing = physical or trace)"),
])
def test_settings_are_validated(setting, value, message, tmp_path, capsys):
    """A bad value exits 2 naming it and the valid range, before anything is computed or written."""
    assert cli.main(["reproduce", "fiori-optimal", "--set", f"{setting}={value}", "--out", str(tmp_path)]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "fiori-optimal").exists()


def test_settings_reach_the_maneuver():
    kw = catalogue.validate("fiori-optimal", {"target_x": 0.1, "T": 5, "pairing": "trace", "tau_max": 2})
    assert kw == {"target_x": 0.1, "T": 5.0, "pairing": "trace", "tau_max": 2.0}
    assert catalogue.get("fiori-optimal").chapter == "chapters/fiori_optimal"


def test_the_robots_parameters_reach_the_maneuver(monkeypatch):
    """Issue 10 item 6: fiori-optimal depends on the yoke model, so it takes that model's parameters
    (Fiori Sec. 2.3, defaults Sec. 5.2) as fiori-sim1/2/3 do; they reach the Maneuver's robot (the
    pipeline is stopped before any solve), and the model's own checks refuse an impossible robot."""
    names = [s.name for s in catalogue.settings_for("fiori-optimal")]
    assert names[:9] == list(YokeParameters.ORDER)
    assert catalogue.validate("fiori-optimal", {"m_P": 2.0, "l": 0.25}) == {"m_P": 2.0, "l": 0.25}
    from rollingrobots.yoke import optimal_results as OR

    seen = {}

    class Stop(Exception):
        pass

    def stop(man, n):
        seen["man"] = man
        raise Stop

    monkeypatch.setattr(OR.O, "pipeline", stop)
    with pytest.raises(Stop):
        catalogue.reproduce("fiori-optimal", fast=True, m_P=2.0, l=0.25, target_x=0.1)
    p = seen["man"].p
    assert (p.m_P, p.l, p.r, p.m_S) == (2.0, 0.25, SEC52["r"], SEC52["m_S"])
    assert seen["man"].target == (0.1, 0.1)
    with pytest.raises(ValueError, match="pendulum length l = 0.5 exceeds the shell radius r = 0.3"):
        catalogue.reproduce("fiori-optimal", fast=True, l=0.5)


def test_cli_bad_robot_parameter_exits_2(tmp_path, capsys):
    assert cli.main(["reproduce", "fiori-optimal", "--set", "m_P=0", "--out", str(tmp_path)]) == 2
    assert "parameter m_P = 0.0 is out of range (valid range: m_P > 0)" in capsys.readouterr().err
    assert not (tmp_path / "fiori-optimal").exists()


def test_export_layout(small):
    """The issue's --export arrays on >= 2001 uniform points, params as fiori-sim*'s plus the pairing."""
    man, r = small
    sim = O.resimulate(man, r["main"], O.resimulation_steps(40))
    ex = O.export_arrays(man, r["main"], sim, {"T": man.T})
    assert set(ex) == {"t", "tau_Y", "tau_P", "R_S", "R_Y", "R_P", "omega_S", "theta_Y", "theta_P", "theta_Y_dot",
                       "theta_P_dot", "q", "params"}
    n = len(ex["t"])
    assert n >= 2001 and np.allclose(np.diff(ex["t"]), man.T / (n - 1))
    assert ex["R_S"].shape == ex["R_Y"].shape == ex["R_P"].shape == (n, 3, 3) and ex["q"].shape == (n, 3)
    params = json.loads(ex["params"])
    assert params["pairing"] == "physical" and params["m_P"] == 1.0 and params["k_S"] == 0.08
    # the exported torques at the nodes are the solution's
    np.testing.assert_allclose(np.interp(r["main"]["t"], ex["t"], ex["tau_P"]), r["main"]["u"][:, 1], atol=1e-12)


# ------------------------------------------------ Pontryagin on the Lie group, second-order check
def test_canonical_system_on_the_lie_group_against_the_transcription(small):
    """rollingrobots.yoke.optimal_indirect: with IPOPT's costates trivialised (mu_i = lambda_q .
    q * (0, e_i) / 2), u* = -g_u^T p / 2 is IPOPT's torque at the interior nodes (H_u = 0 holds
    there with node-averaged costates), y' = H_p is the transcription's f at u* (the same generated
    (110)), and the CasADi Jacobian of (omega, y', mu', p') in (xi, y, mu, p) is the central
    differences of the field in the left-trivialised chart (rollingrobots.second_order's own, an
    independent derivative) to 1e-6 of its size."""
    from rollingrobots import direct
    from rollingrobots import second_order as so
    from rollingrobots.yoke import optimal_indirect as OI

    man, r = small
    sol = r["main"]
    cs = OI.canonical_system(man)
    lam = direct.costate_estimate(sol)
    x, u, f, _ = O.control_system(man)
    F = ca.Function("f", [x, u], [f])
    field, _, H_uu = OI._callbacks(man)
    umax = np.max(np.abs(sol["u"]))
    for k in (5, 20, 35):
        q = sol["x"][k, :4] / np.linalg.norm(sol["x"][k, :4])
        y, p = sol["x"][k, 4:], OI._trivialise(q, lam[k])
        us = np.asarray(cs["u"](q, y, p[:3], p[3:])).ravel()
        np.testing.assert_allclose(us, sol["u"][k], atol=1e-6 * umax)
        R = so3.quat_to_rot(q)
        om, dy, _ = field(0.0, R, y, p)
        np.testing.assert_allclose(dy, np.asarray(F(np.r_[q, y], us)).ravel()[4:], atol=1e-12)
        np.testing.assert_allclose(om, y[2:5])
        np.testing.assert_allclose(H_uu(0.0, R, y, p), 2.0 * np.eye(2), atol=1e-12)

        def Fw(t, R, w):
            return np.concatenate(field(t, R, w[:OI.NY], w[OI.NY:]))

        A_fd = so._central_jacobian(Fw, 0.0, R, np.r_[y, p], "left")
        A = np.asarray(cs["jacobian"](q, y, p[:3], p[3:]))
        assert np.max(np.abs(A - A_fd)) < 1e-6 * np.max(np.abs(A))


def test_end_condition_jacobian_in_the_trivialised_chart(small):
    """C = dc/d(xi, y) of the 9 end conditions against central differences of c along R Exp(xi)
    (so3.expm_so3) and y; its null space is 3-dimensional: the free attitude and joint angles."""
    from rollingrobots.yoke import optimal_indirect as OI

    man, r = small
    cs = OI.canonical_system(man)
    X = r["main"]["x"][-1]
    q, y = X[:4] / np.linalg.norm(X[:4]), X[4:]
    Cm = np.asarray(cs["C"](q, y))
    h = 1e-6
    R = so3.quat_to_rot(q)
    for j in range(12):
        if j < 3:
            qs = [so3.rot_to_quat(R @ so3.expm_so3(s * h * np.eye(3)[j])) for s in (1, -1)]
            ys = [y, y]
        else:
            qs = [q, q]
            ys = [y + s * h * np.eye(9)[j - 3] for s in (1, -1)]
        col = (np.asarray(cs["end"](qs[0], ys[0])) - np.asarray(cs["end"](qs[1], ys[1]))).ravel() / (2 * h)
        np.testing.assert_allclose(Cm[:, j], col, atol=1e-8)
    assert np.linalg.matrix_rank(Cm) == 9


def test_reduced_hessian_by_state_elimination_matches_the_svd_inertia():
    """The yoke transcription's reduced Hessian inertia by eliminating the states
    (optimal_indirect.reduced_hessian_inertia) against rollingrobots.reduced_hessian.inertia on the
    whole constraint Jacobian (its SVD null basis), both from an independent assembly here of the
    NLP of rollingrobots.direct (defects, boundary, cost) with least-squares multipliers, on a
    small mesh; and the counts say a minimum of the discrete problem (index 0)."""
    from rollingrobots import reduced_hessian as RH
    from rollingrobots.yoke import optimal_indirect as OI

    man = O.Maneuver(target=(0.02, 0.01), T=4.0, k=K)     # peak torque ~0.15 N m: bound inactive
    sol = O.solve(man, 16, "path")
    assert np.max(np.abs(sol["u"])) < 0.5 * man.tau_max
    x, u, f, L = O.control_system(man)
    t = sol["t"]
    n1 = t.size
    Xs, Us = ca.SX.sym("X", O.NX, n1), ca.SX.sym("U", O.NU, n1)
    Ff, Lf = ca.Function("f", [x, u], [f]), ca.Function("L", [x, u], [L])
    J, g = 0, []
    for k in range(n1 - 1):
        hk = t[k + 1] - t[k]
        g.append(Xs[:, k + 1] - Xs[:, k] - 0.5 * hk * (Ff(Xs[:, k], Us[:, k]) + Ff(Xs[:, k + 1], Us[:, k + 1])))
        J += 0.5 * hk * (Lf(Xs[:, k], Us[:, k]) + Lf(Xs[:, k + 1], Us[:, k + 1]))
    g.append(O._boundary(man)(Xs[:, 0], Xs[:, -1]))
    g = ca.vertcat(*g)
    w = ca.vertcat(ca.reshape(Xs, -1, 1), ca.reshape(Us, -1, 1))
    lam = ca.SX.sym("lam", g.numel())
    fun = ca.Function("kkt", [w, lam], [ca.gradient(J, w), ca.jacobian(g, w),
                                        ca.hessian(J + ca.dot(lam, g), w)[0]])
    w0 = np.concatenate([sol["x"].T.ravel(order="F"), sol["u"].T.ravel(order="F")])
    grad, Jg, _ = (np.array(a) for a in fun(w0, np.zeros(g.numel())))
    mult = -np.linalg.lstsq(Jg.T, grad.ravel(), rcond=None)[0]
    assert np.max(np.abs(grad.ravel() + Jg.T @ mult)) < 1e-7        # a KKT point (IPOPT tol 1e-10)
    HL = np.array(fun(w0, mult)[2])
    direct_counts = RH.inertia(HL, Jg)
    mine = OI.reduced_hessian_inertia(man, sol)
    assert (mine["negative"], mine["zero"], mine["positive"]) == direct_counts
    assert mine["dimension"] == 2 * n1 - 9 == sum(direct_counts)
    assert direct_counts[0] == 0
    # the eliminated basis is a null basis of the whole Jacobian (rows reordered node by node)
    Z = OI._eliminated_basis(OI._transcription_blocks(man, sol))
    perm = np.r_[[np.r_[O.NX * k + np.arange(O.NX), O.NX * n1 + O.NU * k + np.arange(O.NU)]
                  for k in range(n1)]].ravel()
    Zw = np.zeros_like(Z)
    Zw[perm] = Z
    assert np.max(np.abs(Jg @ Zw)) < 1e-10 * np.max(np.abs(Zw))


def test_eliminated_basis_on_leading_blocks_is_the_dense_one(small):
    """optimal_indirect._eliminated_basis works on the leading (nonzero) columns of each node's
    dX (dX_k depends on du_0 .. du_k alone): the basis equals the dense computation it replaced
    (all columns, Z1 @ Nb) to rounding, and the inertia it gives is the same."""
    from rollingrobots import reduced_hessian as RH
    from rollingrobots.yoke import optimal_indirect as OI

    man, sols = small
    blocks = OI._transcription_blocks(man, sols["main"])
    A, B, h = blocks["A"], blocks["B"], blocks["h"]
    n1, nx, nu = A.shape[0], O.NX, O.NU
    m, eye = nu * n1, np.eye(nx)
    dX = np.zeros((n1, nx, m))
    for k in range(n1 - 1):
        rhs = (eye + 0.5 * h[k] * A[k]) @ dX[k]
        rhs[:, nu * k:nu * (k + 1)] += 0.5 * h[k] * B[k]
        rhs[:, nu * (k + 1):nu * (k + 2)] += 0.5 * h[k] * B[k + 1]
        dX[k + 1] = np.linalg.solve(eye - 0.5 * h[k] * A[k + 1], rhs)
    E = blocks["end_jacobian"] @ dX[-1]
    _, s, Vt = np.linalg.svd(E)
    Nb = Vt[int(np.sum(s > max(E.shape) * np.finfo(float).eps * s[0])):].T
    dense = (np.concatenate([dX, np.eye(m).reshape(n1, nu, m)], axis=1) @ Nb).reshape(-1, Nb.shape[1])
    Z = OI._eliminated_basis(blocks)
    np.testing.assert_allclose(Z, dense, rtol=0, atol=1e-12 * np.max(np.abs(dense)))
    H = blocks["H"]
    red = [Y.T @ np.einsum("kij,kjm->kim", H, Y.reshape(n1, 15, -1)).reshape(Y.shape)
           for Y in (Z, dense)]
    assert RH.inertia_in_basis(red[0]) == RH.inertia_in_basis(red[1])



@pytest.fixture(scope="module")
def small_shot(small):
    """The small maneuver's extremal by multiple shooting on 8 intervals from IPOPT's costates."""
    from rollingrobots.yoke import optimal_indirect as OI

    man, r = small
    return OI.shoot(man, r["main"], segments=8)


def test_multiple_shooting_confirms_the_direct_maneuver(small, small_shot):
    """The indirect confirmation on the small maneuver (T = 4 s): multiple shooting of the Lie-group
    canonical system from IPOPT's costates converges (Newton, residual <= 1e-9), the extremal's
    cost agrees with the direct ones within the mesh error, the Richardson value of N and 2N
    much closer than either (the two meshes found the same extremal), its torques stay inside the
    bound, and its Hamiltonian is constant (an autonomous system: a check of the canonical
    equations that the shooting does not impose)."""
    from rollingrobots.yoke import optimal_indirect as OI

    man, r = small
    main, fine = r["main"], r["fine"]
    shot = small_shot
    assert shot["history"][-1] <= 1e-9 < shot["history"][0]
    ind = OI.confirm(man, shot)
    J = ind["cost_indirect"]
    from rollingrobots.direct import mesh_richardson
    from rollingrobots.yoke.optimal_results import SHELL_PATH

    richardson = mesh_richardson(main, fine, SHELL_PATH)       # compares the shell's paths first
    assert richardson["same_extremal"], richardson["path_difference"]
    rich = richardson["extrapolated"]
    assert abs(main["cost"] - J) < 2.0 * abs(main["cost"] - fine["cost"])
    assert abs(rich - J) < 0.2 * abs(main["cost"] - fine["cost"])
    assert ind["max_abs_tau"] < man.tau_max
    assert ind["hamiltonian_spread"] < 1e-9 * abs(ind["hamiltonian"])


def test_riccati_certificate_of_the_shot_extremal(small, small_shot):
    """The Jacobi half of the second-order check (optimal_indirect.riccati_certificate) on the
    small maneuver.  By hand, the end plane must be Lagrangian for the left-trivialised symplectic
    form of T*SO(3) x T*R^9: for dp = K dx, K - K^T = hat(mu) (+) 0; the CasADi S (the
    derivative of the trivialised C^T nu) has that antisymmetric part at T with mu(T) = the
    shooting's.  The Riccati solution from the penalised end S + c C^T C (c = 1e2) stays bounded
    on [0, T] (no focal time, index 0), keeps the plane
    Lagrangian at t = 0 (not imposed by the integration), and the test can fail: a negative
    penalty makes leaving the end manifold a gain, the second variation indefinite, and K must
    blow up inside [0, T]."""
    from rollingrobots.yoke import optimal_indirect as OI

    man, _ = small
    cs = OI.canonical_system(man)
    R, y, p = small_shot["flow"].state(man.T)
    q = OI._quat(R)
    S = np.asarray(cs["S"](q, y, small_shot["nu"]))
    expected = np.zeros((12, 12))
    expected[:3, :3] = so3.hat(p[:3])
    assert np.max(np.abs(p[:3])) > 1e-3                        # the check is not 0 = 0
    np.testing.assert_allclose(S - S.T, expected, atol=1e-10 * np.max(np.abs(S)))
    cert = OI.riccati_certificate(man, small_shot, penalties=(1e2,))
    assert cert["certified"] and cert["runs"][0]["bounded"]
    assert cert["runs"][0]["lagrangian_defect"] < 1e-9
    assert cert["end_lagrangian_defect"] < 1e-10
    bad = OI.riccati_certificate(man, small_shot, penalties=(-1e4,))
    assert not bad["certified"] and 0.0 < bad["runs"][0]["blow_up_time"] < man.T


def test_buffered_callbacks_give_the_casadi_dm_path_bitwise(small):
    """The fast path of the Jacobi fields' and the Riccati equation's right-hand sides
    (optimal_indirect._quat_fast, the buffer interface of rollingrobots.compiled.Buffered, the
    Jacobian-only _accessory_callbacks; confirm's u* and H* through Buffered) returns exactly
    (tolerance 0) what the CasADi calls with DM arguments and so3.rot_to_quat return, on
    rotations that are exact or 1e-9 off (as an integrated R is), in all four of Shepperd's
    branches; a matrix that is no rotation still raises so3's error."""
    from rollingrobots.yoke import optimal_indirect as OI

    man, _ = small
    cs = OI.canonical_system(man)
    field, jacobian, _ = OI._callbacks(man)
    om_only, jac_only = OI._accessory_callbacks(man)
    rng = np.random.default_rng(3)
    branches = set()
    for k in range(80):
        R = so3.expm_so3(rng.normal(size=3) * (0.3 if k < 10 else 2.5))
        R = R + (k % 2) * 1e-9 * rng.normal(size=(3, 3))
        y, p = rng.normal(size=OI.NY), rng.normal(size=3 + OI.NY)
        q = OI._quat(R)
        branches.add(int(np.argmax([np.trace(R), *np.diag(R)])))
        assert np.array_equal(OI._quat_fast(R), q)
        v, J = (np.asarray(a) for a in cs["field_and_jacobian"](q, y, p[:3], p[3:]))
        assert np.array_equal(np.concatenate(field(0.0, R, y, p)), v.ravel())
        assert np.array_equal(jacobian(0.0, R, y, p), J)
        assert np.array_equal(jac_only(0.0, R, y, p), J)
        assert np.array_equal(om_only(0.0, R, y, p)[0], v.ravel()[:3])
        for name in ("u", "H"):                               # confirm's two functions
            got = compiled.Buffered(cs[name])(OI._quat_fast(R), y, p[:3], p[3:])[0]
            assert np.array_equal(got, np.asarray(cs[name](q, y, p[:3], p[3:])))
    assert branches == {0, 1, 2, 3}
    with pytest.raises(ValueError, match="not a rotation"):
        OI._quat_fast(2.0 * np.eye(3))


def test_compiled_field_and_jacobian_equal_the_virtual_machines_bitwise(small):
    """optimal_indirect._field_and_jacobian (compiled by rollingrobots.compiled.jit, one per
    maneuver) returns exactly (tolerance 0) what CasADi's virtual machine returns for the field
    and for the Jacobian-only function the Riccati equation called before; the Jacobi fields'
    jacobian callback at arguments other than the last field's (no kept Jacobian) too."""
    from rollingrobots.yoke import optimal_indirect as OI

    man, _ = small
    cs = OI.canonical_system(man)
    fj = OI._field_and_jacobian(man)
    assert OI._field_and_jacobian(man) is fj                      # compiled once per maneuver
    field, jacobian, _ = OI._callbacks(man)
    rng = np.random.default_rng(11)
    for k in range(40):
        R = so3.expm_so3(rng.normal(size=3))
        y, p = rng.normal(size=OI.NY), rng.normal(size=3 + OI.NY)
        q = OI._quat(R)
        v, J = fj(q, y, p[:3], p[3:])
        assert np.array_equal(v, np.asarray(cs["field"](q, y, p[:3], p[3:])))
        assert np.array_equal(J, np.asarray(cs["jacobian"](q, y, p[:3], p[3:])))
        field(1.0, R, y, p)
        assert np.array_equal(jacobian(0.0, R, y, p), J)           # not the kept one: t differs


def test_jacobian_from_the_hessian_matches_the_jacobian_of_the_field(small):
    """canonical_system's Jacobian, assembled from H*'s Hessian with the BCH term hat(g) / 2 in
    the group block (optimal_indirect._jacobian_from_hessian), is CasADi's Jacobian of the
    field itself (the construction it replaced) to 1e-13 of its largest entry at random
    states and costates; the fused call's field is the field function's, bit for bit."""
    from rollingrobots.yoke import optimal_indirect as OI

    man, _ = small
    cs = OI.canonical_system(man)
    q, xi = ca.SX.sym("q", 4), ca.SX.sym("xi", 3)
    y, mu, p = ca.SX.sym("y", OI.NY), ca.SX.sym("mu", 3), ca.SX.sym("p", OI.NY)
    R_exp = OI._qmul(q, OI._near_identity(xi))
    # the field in the chart R Exp(xi), by the field function itself, differentiated by CasADi
    f_xi = cs["field"](R_exp, y, mu, p)
    direct = ca.substitute(ca.jacobian(f_xi, ca.vertcat(xi, y, mu, p)), xi, ca.DM.zeros(3))
    ref = ca.Function("ref", [q, y, mu, p], [direct])
    rng = np.random.default_rng(5)
    for _ in range(20):
        args = [so3.rot_to_quat(so3.expm_so3(rng.normal(size=3))), rng.normal(size=OI.NY),
                rng.normal(size=3), rng.normal(size=OI.NY)]
        J_ref = np.asarray(ref(*args))
        v, J = (np.asarray(a) for a in cs["field_and_jacobian"](*args))
        assert np.max(np.abs(J - J_ref)) <= 1e-13 * np.max(np.abs(J_ref))
        assert np.array_equal(v, np.asarray(cs["field"](*args)))


def test_attitude_rate_residual_by_reduction_equals_the_simplified_one():
    """ocp_model.attitude_rate_residual reduces the numerators modulo |q|^2 - 1 (a speed-up);
    the route it replaced (q0 = sqrt(1 - q1^2 - q2^2 - q3^2), then simplify) gives the same
    matrix (structural equality, tolerance 0): zero, as (M.3) states."""
    import sympy as sp

    from rollingrobots.symbolic import hat
    from rollingrobots.yoke import ocp_model as M

    q, w = M.quaternion_symbols(), sp.Matrix(sp.symbols("w1:4", real=True))
    R, qd = M.attitude(q), M.quaternion_rate(q, w)
    Rdot = sp.Matrix(3, 3, lambda i, j: sum(sp.diff(R[i, j], q[k]) * qd[k] for k in range(4)))
    old = sp.simplify((Rdot - R * hat(w)).subs(q[0], sp.sqrt(1 - q[1]**2 - q[2]**2 - q[3]**2)))
    new = M.attitude_rate_residual()
    assert new == old and new.is_zero_matrix


def test_animation_frames_equal_those_of_the_clearing_version():
    """yoke.animation.animate_robot moves its artists at each frame; the frames are the same
    pixels as those of the version that cleared the axes and drew everything anew (its draw is
    copied here as the reference), on a rolling, swinging robot."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from rollingrobots.yoke.animation import animate_robot

    p = YokeParameters(**SEC52)
    t = np.linspace(0.0, 10.0, 120)
    sim = {"t": t, "q": np.c_[0.2 * np.sin(t / 3), 0.01 * t, np.full(t.size, p.r)],
           "R_S": np.stack([so3.expm_so3([0.1 * s, 0.3 * s, 0.05 * s]) for s in t]),
           "R_Y": np.stack([rot_x(0.5 * np.sin(s)) for s in t]),
           "R_P": np.stack([rot_y(0.7 * np.cos(2 * s)) for s in t])}
    anim = animate_robot(sim, p, n_frames=4)
    ref = animate_robot(sim, p, n_frames=4)
    ax = ref._fig.axes[0]
    idx = np.linspace(0, len(t) - 1, 4).astype(int)
    s = np.linspace(0, 2 * np.pi, 60)
    circles = [np.stack([np.cos(s), np.sin(s), 0 * s], -1), np.stack([np.cos(s), 0 * s, np.sin(s)], -1),
               np.stack([0 * s, np.cos(s), np.sin(s)], -1)]
    corners = np.array([[p.h / 2, p.b / 2, 0], [-p.h / 2, p.b / 2, 0], [-p.h / 2, -p.b / 2, 0],
                        [p.h / 2, -p.b / 2, 0], [p.h / 2, p.b / 2, 0]])
    span = 1.6 * p.r

    def clearing_draw(k):
        ax.cla()
        j = idx[k]
        c = np.asarray(sim["q"][j], float)
        RS, RSY = sim["R_S"][j], sim["R_S"][j] @ sim["R_Y"][j]
        for circ in circles:
            pts = c + p.r * circ @ RS.T
            ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], color="0.65", lw=0.8)
        yk = c + corners @ RSY.T
        ax.plot(yk[:, 0], yk[:, 1], yk[:, 2], color="C0", lw=2)
        tip = c + RSY @ sim["R_P"][j] @ np.array([0.0, 0.0, -p.l])
        ax.plot([c[0], tip[0]], [c[1], tip[1]], [c[2], tip[2]], color="C3", lw=3)
        ax.scatter(*tip, color="C3", s=25)
        trail = np.asarray(sim["q"][: j + 1])
        trail = trail[np.all(np.abs(trail[:, :2] - c[:2]) <= span, axis=1)]
        ax.plot(trail[:, 0], trail[:, 1], 0 * trail[:, 0], "k", lw=1)
        ax.set_xlim(c[0] - span, c[0] + span)
        ax.set_ylim(c[1] - span, c[1] + span)
        ax.set_zlim(0, 2 * span)
        ax.set_box_aspect((1, 1, 1))
        ax.set_title(f"t = {sim['t'][j]:.1f} s")

    for k in range(4):
        anim._func(k)
        clearing_draw(k)
        got, want = FigureCanvasAgg(anim._fig), FigureCanvasAgg(ref._fig)
        got.draw()
        want.draw()
        assert np.array_equal(np.asarray(got.buffer_rgba()), np.asarray(want.buffer_rgba())), k
