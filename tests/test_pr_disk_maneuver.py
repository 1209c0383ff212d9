"""Putkaradze & Rogers Sec. 3.1 (seed 000): the disk's optimal maneuver, direct and indirect (issue 4 item 6).

Tolerances: solve_bvp runs at relative tolerance 1e-8 (data/pr_disk_tracking.json); the checks that
re-derive quantities independently (H_u with the hand-written (2.6), the Hamiltonian balance, the
re-simulation) are held to 1e-6 -- well above the collocation error, far below anything visible.
The direct method is trapezoidal, O(h^2) in the cost: 200 intervals agree with the indirect cost
to 5e-3 relative, the Richardson extrapolation of 200 and 400 intervals to 1e-4.
"""

import casadi as ca
import numpy as np
import pytest

from rollingrobots.ball import disk_control, dynamics
from rollingrobots.ball.disk_maneuver import BVPSolveError, DiskManeuver, cold_comparison, mesh_refinement, verify
from rollingrobots.continuation import ContinuationError, natural_parameter
from rollingrobots.direct import sympy_to_casadi

MAN = DiskManeuver.from_json()


@pytest.fixture(scope="module")
def solved():
    out = MAN.solve()
    return out, verify(MAN, out)


def test_boundary_conditions_and_collocation(solved):
    """The solver's own conditions (3.7), (3.8), evaluated by the generated functions solve_bvp
    imposed: this guards the wiring (targets, initial state), not the derivation."""
    out, v = solved
    assert v["bc_residual"] < 1e-10
    assert v["max_bvp_residual"] <= 1.01 * MAN.bvp_tol
    assert v["z_final"] == pytest.approx(MAN.z_b, abs=1e-10)
    assert v["final_speed"] < 1e-10
    t0 = out["result"].y[:, 0]
    np.testing.assert_allclose(t0[:2], MAN.theta_a, atol=1e-12)
    np.testing.assert_allclose(t0[2:6], [0, 0, MAN.phi_a, 0], atol=1e-12)


def test_pontryagin_H_u_vanishes_with_the_hand_written_dynamics(solved):
    assert solved[1]["max_abs_H_u"] < 1e-6


def test_hamiltonian_balance(solved):
    """dH^/dt = partial_t H^ = -alpha (z - z_d) z_d' along the extremal (H^ depends on t only via z_d)."""
    out, v = solved
    assert v["hamiltonian_balance"] < 1e-6
    assert np.ptp(v["samples"]["H_hat"]) > 1e-2          # H^ does vary: the balance is not trivial


def test_uncontrolled_disk_under_the_optimal_control_reproduces_the_path(solved):
    assert solved[1]["resimulation_error"] < 1e-6


def test_rolling_stays_valid(solved):
    assert solved[1]["min_normal_force"] > 0


def test_direct_and_indirect_costs_agree(solved):
    """The direct method warm-started from the indirect solution: it checks the cost of that
    extremal, not which optimum it is (see the cold start below).  Shares the SymPy derivation of
    (2.6) (translated to CasADi), not the generated code."""
    out, _ = solved
    J = MAN.cost(out["result"])
    assert out["direct"]["cost"] == pytest.approx(J, rel=5e-3)
    fine = MAN.direct(MAN.alpha, 2 * MAN.direct_intervals, guess=out["direct"])
    # the trapezoidal error is O(h^2): halving h divides it by about 4
    ratio = (out["direct"]["cost"] - J) / (fine["cost"] - J)
    assert 3.5 < ratio < 4.5
    assert (4 * fine["cost"] - out["direct"]["cost"]) / 3 == pytest.approx(J, rel=1e-4)


def test_cold_direct_start_converges_to_an_extremal_of_3_28(solved):
    """Issue 10 item 1: the direct method started cold (rest, straight line; it knows nothing of any
    indirect solution) at the final alpha, on the same mesh pair (200, 400 intervals).

    Its two costs converge as h^2 (ratio of the errors 3.5-4.5) to the cost of the extremal that
    solve_bvp reaches from the cold solution, which passes the independent checks of ``verify``.
    The cold start lands on another local optimum than the continuation (different mass motions);
    its cost is lower (the chapter's key numbers hold both).  Not independent: the direct method's
    dynamics and the generated TPBVP come from the same SymPy derivation of (2.6) (the H_u and
    re-simulation checks use the hand-written (2.6)).
    """
    out, _ = solved
    c = cold_comparison(MAN, out)
    J = c["cost_indirect_from_cold"]
    ratio = (c["cost_direct_cold"] - J) / (c["cost_direct_cold_fine"] - J)
    assert 3.5 < ratio < 4.5
    assert c["cost_direct_cold_extrapolated"] == pytest.approx(J, rel=1e-4)
    v = c["checks_from_cold"]
    assert v["bc_residual"] < 1e-10 and v["max_abs_H_u"] < 1e-6 and v["resimulation_error"] < 1e-6
    assert v["min_normal_force"] > 0
    # another extremal, not the continuation's seen again: the masses move differently
    assert np.max(np.abs(np.subtract(c["net_turns_cold"], c["net_turns_continuation"]))) > 0.5


def test_mesh_refinement_converges(solved):
    m = mesh_refinement(MAN, solved[0])
    assert m["nodes_tight"] > m["nodes_loose"]
    assert abs(m["cost_loose"] - m["cost_tight"]) < 1e-6 * m["cost_tight"]


def test_continuation_reached_the_target_weight(solved):
    out, _ = solved
    accepted = [p for p in out["path"] if p.accepted]
    assert accepted[0].mu == 0 and accepted[-1].mu == 1 and len(accepted) >= 3
    costs = [p.cost for p in accepted]
    assert all(np.diff(costs) > 0)          # a stronger tracking weight cannot lower the optimal cost


def test_direct_costate_estimate_nearly_satisfies_H_u(solved):
    """The IPOPT multipliers give lambda up to O(h): pi(lambda_est) is close to the direct control."""
    warm = solved[0]["warm_start"]
    prob = MAN.problem(warm["alpha"])
    y = np.vstack([warm["x"].T, warm["lambda"].T])
    pi = prob.control(y, MAN.z_d(warm["t"]))
    assert np.max(np.abs(pi - warm["u"].T)) < 0.1 * np.max(np.abs(warm["u"]))


def test_casadi_translation_is_the_sympy_dynamics(rng):
    """The direct method's f (SymPy -> CasADi) against the hand-written (2.6) at random states."""
    d = disk_control.derive(2)
    s = d["symbols"]
    prob = MAN.problem(3.0)
    par = [s["r"], s["g"], s["d2"], *s["m"], *s["zeta0"], *s["gamma"], s["alpha"], s["beta"], s["delta"], s["z_a"],
           s["phi_a"], s["Fe1"]]
    x, u = rng.normal(size=6), rng.normal(size=2)
    syms, vals = [*d["x"], *s["u"], s["z_d"], *par], [*x, *u, 0.2, *prob.vector]
    for i, rail in enumerate(MAN.robot.rails):
        for k in range(3):
            Zk = rail.derivative(x[i], k)
            syms += list(s["Z"][i][k])
            vals += [Zk[0], Zk[2]]
    f = np.asarray(ca.evalf(sympy_to_casadi(d["f"], syms, vals))).ravel()
    kappa = dynamics.disk_phi_ddot(MAN.robot, x[4], x[5], x[:2], x[2:4], u)
    np.testing.assert_allclose(f, [*x[2:4], *u, x[5], kappa], rtol=1e-12)


def test_bad_settings_are_rejected():
    with pytest.raises(ValueError, match="b = -1"):
        DiskManeuver.from_json(b=-1.0)
    with pytest.raises(ValueError, match="unknown maneuver setting"):
        DiskManeuver.from_json(speed=3)
    with pytest.raises(ValueError, match="alpha_start"):
        DiskManeuver.from_json(alpha_start=0.0)


def test_failed_bvp_raises_with_its_residual(solved):
    res = solved[0]["result"]
    keep = np.r_[0:res.x.size:400, res.x.size - 1]
    with pytest.raises(BVPSolveError, match="residual"):
        MAN.indirect(MAN.alpha, res.x[keep], res.y[:, keep], res.p, max_nodes=len(keep))


def test_continuation_failure_names_the_last_converged_mu():
    def solve(mu, guess):
        ok = mu < 0.3
        return guess, {"success": ok, "cost": 1.0, "residual": 0.0 if ok else 5.0, "nodes": 1}

    with pytest.raises(ContinuationError, match=r"last converged mu = 0\.29\d* \(last residual 5\.000e\+00\)") as exc:
        natural_parameter(solve, None, 0.0, 1.0, step=0.25)
    assert 0.29 < exc.value.last_mu < 0.3 and exc.value.residual == 5.0      # halving closed in on the wall
    assert any(not p.accepted for p in exc.value.path)
