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
from rollingrobots.ball import disk_second_order as dso
from rollingrobots.ball.disk_maneuver import (BVPSolveError, DiskManeuver, cold_comparison, direct_richardson,
                                              mesh_refinement, verify)
from rollingrobots.continuation import ContinuationError, natural_parameter
from rollingrobots.direct import sympy_to_casadi
from rollingrobots.reduced_hessian import inertia

MAN = DiskManeuver.from_json()


@pytest.fixture(scope="module")
def solved():
    out = MAN.solve()
    return out, verify(MAN, out)


@pytest.fixture(scope="module")
def cold(solved):
    return cold_comparison(MAN, solved[0])


@pytest.fixture(scope="module")
def certificates(solved, cold):
    """The second-order certificate of both extremals, each on the two meshes of its direct
    solutions (200 and 400 intervals)."""
    out = solved[0]
    fine = MAN.direct(MAN.alpha, 2 * MAN.direct_intervals, guess=out["direct"])
    return {"continuation": dso.certificate(MAN, out["result"], [out["direct"], fine]),
            "cold start": dso.certificate(MAN, cold["result_from_cold"],
                                          [cold["direct_cold"], cold["direct_cold_fine"]])}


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
    rich = direct_richardson(MAN, out["direct"], fine)
    assert rich["same_extremal"]            # one extremal on both meshes: the value exists
    assert rich["extrapolated"] == pytest.approx(J, rel=1e-4)


def test_the_disks_meshes_are_compared_in_the_masses_angles_and_phi():
    """direct_richardson compares theta_1..theta_n and phi (columns 0..n-1 and 2n), not the
    velocities: by hand, J = 4 and 1 on 200 and 400 intervals give (4 - 4) / 3 = 0 when the
    configurations agree to 1e-4 (velocities 1 apart), None when one mass swings the other way
    (theta_1 0.5 rad apart at mid-horizon, phi the same: another extremal, the GC on one path)."""
    n = MAN.robot.n

    def sol(N, dtheta=0.0, dvel=0.0):
        t = np.linspace(MAN.a, MAN.b, N + 1)
        x = np.zeros((N + 1, 2 * n + 2)) + dvel
        s_ = np.sin(np.pi * (t - MAN.a) / (MAN.b - MAN.a))
        x[:, :n] = s_[:, None]
        x[:, 0] += dtheta * s_
        x[:, 2 * n] = t
        return {"t": t, "x": x, "cost": 4.0 if N == 200 else 1.0}

    coarse = sol(200)
    one = direct_richardson(MAN, coarse, sol(400, dtheta=1e-4, dvel=1.0))
    assert one["same_extremal"] and one["extrapolated"] == pytest.approx(0.0, abs=1e-14)
    two = direct_richardson(MAN, coarse, sol(400, dtheta=-0.5))
    assert two["extrapolated"] is None and two["path_difference"] == pytest.approx(0.5, rel=1e-9)


def test_cold_direct_start_converges_to_an_extremal_of_3_28(solved, cold):
    """Issue 10 item 1: the direct method started cold (rest, straight line; it knows nothing of any
    indirect solution) at the final alpha, on the same mesh pair (200, 400 intervals).

    Its two costs converge as h^2 (ratio of the errors 3.5-4.5) to the cost of the extremal that
    solve_bvp reaches from the cold solution, which passes the independent checks of ``verify``.
    The cold start lands on another extremal than the continuation (different mass motions);
    its cost is lower (the chapter's key numbers hold both; both are local minima, below).  Not independent: the direct method's
    dynamics and the generated TPBVP come from the same SymPy derivation of (2.6) (the H_u and
    re-simulation checks use the hand-written (2.6)).
    """
    c = cold
    J = c["cost_indirect_from_cold"]
    ratio = (c["cost_direct_cold"] - J) / (c["cost_direct_cold_fine"] - J)
    assert 3.5 < ratio < 4.5
    assert c["cold_meshes_same_extremal"] and c["max_path_difference_cold_meshes"] < 1e-2
    assert c["cost_direct_cold_extrapolated"] == pytest.approx(J, rel=1e-4)
    v = c["checks_from_cold"]
    assert v["bc_residual"] < 1e-10 and v["max_abs_H_u"] < 1e-6 and v["resimulation_error"] < 1e-6
    assert v["min_normal_force"] > 0
    # another extremal, not the continuation's seen again: the masses move differently
    assert np.max(np.abs(np.subtract(c["net_turns_cold"], c["net_turns_continuation"]))) > 0.5


@pytest.mark.parametrize("name", ["continuation", "cold start"])
def test_both_extremals_are_local_minima_by_jacobi_fields_and_by_the_reduced_hessian(certificates, name):
    """Indirect: strengthened Legendre (H_uu = diag(gamma), least eigenvalue min gamma = 1 by
    (3.25)), no focal time of the end condition (3.8) in [t_min, b] backward, index 0.  Direct,
    sharing only the problem: the transcription's reduced Hessian has no negative and no zero
    eigenvalue on 200 and 400 intervals, its least eigenvalue a fixed fraction of the largest
    (measured 0.142 and 0.079, moving < 1 % between the meshes: far from EIG_RTOL = 1e-10), at
    IPOPT's solution (KKT residual of the least-squares multipliers ~1e-13 measured, 1e-8
    allowed: IPOPT's tolerance is 1e-9).  The re-integrated extremal stays on the BVP solution
    (5e-10 and 1e-9 measured at b; 1e-6 allowed: the BVP's own tolerance is 1e-8 relative)."""
    c = certificates[name]
    so = c["second_order"]
    assert so["legendre_min_eig"] == pytest.approx(min(MAN.gamma), abs=1e-12)
    assert so["conjugate_times"] == [] and so["morse_index"] == 0 and so["local_minimum"] is True
    assert so["reduced_hessian_negative_eigenvalues"] == 0 and c["indirect_direct_agree"]
    meshes = c["reduced_hessian"]
    assert [m["intervals"] for m in meshes] == [200, 400]
    assert [(m["negative"], m["zero"]) for m in meshes] == [(0, 0), (0, 0)]
    assert all(m["kkt_residual"] < 1e-8 for m in meshes)
    rel = [m["least_eigenvalue_relative"] for m in meshes]
    assert min(rel) > 1e-3 and abs(rel[0] - rel[1]) < 0.05 * rel[1]
    assert c["reintegration_error"] < 1e-6
    # the short arc before b left to the theorem (strengthened Legendre): T 2^-4 measured
    assert 0 < c["focal_search_t_min"] <= (MAN.b - MAN.a) / 8
    assert c["end_tangent_dimension"] == 1


def test_the_end_condition_needs_its_curvature_term(certificates):
    """Without S = (nu . psi)_xx (the flat end: fields ending in V x V^perp) each extremal would
    have one focal time in (a, b), index 1: a verdict the reduced Hessian, which differentiates
    the constraint Pi = Delta_b itself, contradicts (0 negative eigenvalues above).  S on the end
    tangent is positive (2.09 and 1.64 measured)."""
    for c in certificates.values():
        flat = c["flat_end_focal_times"]
        assert len(flat) == 1 and MAN.a < flat[0] < MAN.b
        assert c["end_hessian_on_tangent"] > 0.5


def test_end_hessian_is_nu1_times_the_hand_written_hessian_of_pi(solved):
    """S from the generated final_conditions_jacobian against central second differences of Pi
    written here from the rails ((3.8): Pi = (cos phi sum m_i zeta_i1 - sin phi sum m_i zeta_i3)/M,
    the other rows of psi are linear, so S = nu_1 Pi_xx in (theta_1, theta_2, phi) and 0
    elsewhere).  Step 1e-4: truncation ~1e-8 and rounding ~1e-8 in Pi_xx, times |nu_1| ~ 120."""
    res = solved[0]["result"]
    yb, nu = res.y[:, -1], res.p
    S = dso.end_condition(MAN, yb, nu)["S"]
    p = MAN.robot
    m = np.array([p.m0, *p.masses])

    def Pi(q):                                  # q = (theta_1, theta_2, phi)
        z1 = [p.zeta0[0]] + [float(rail.zeta(np.array([q[i]]))[0, 0]) for i, rail in enumerate(p.rails)]
        z3 = [p.zeta0[2]] + [float(rail.zeta(np.array([q[i]]))[0, 2]) for i, rail in enumerate(p.rails)]
        return (np.cos(q[2]) * np.dot(m, z1) - np.sin(q[2]) * np.dot(m, z3)) / m.sum()

    q0, h, E = np.array([yb[0], yb[1], yb[4]]), 1e-4, np.eye(3)
    hess = np.array([[(Pi(q0 + h * (E[i] + E[j])) - Pi(q0 + h * (E[i] - E[j])) - Pi(q0 - h * (E[i] - E[j]))
                       + Pi(q0 - h * (E[i] + E[j]))) / (4 * h * h) for j in range(3)] for i in range(3)])
    idx = [0, 1, 4]
    np.testing.assert_allclose(S[np.ix_(idx, idx)], nu[0] * hess, atol=1e-5)
    rest = np.ones(6, bool)
    rest[idx] = False
    assert np.max(np.abs(S[rest])) == 0.0 and np.max(np.abs(S[:, rest])) == 0.0
    assert np.max(np.abs(S)) > 1.0                       # the curvature is there


def test_reduced_hessian_by_elimination_is_the_dense_null_space_one(solved):
    """The elimination (sparse LU of the states' Jacobian) against rollingrobots.reduced_hessian's
    SVD null space on a coarse mesh (30 intervals, warm-started from the 200-interval solution):
    the same inertia, and the same least eigenvalue relative to the largest (congruence keeps the
    pencil's eigenvalues those of the orthonormal basis; they agree to 1e-8)."""
    small = MAN.direct(MAN.alpha, 30, guess=solved[0]["direct"])
    elim = dso.reduced_hessian_inertia(MAN, small)
    d = dso.transcription_hessian(MAN, small)
    Jg, grad = d["J_g"].toarray(), d["grad"]
    mult = -np.linalg.lstsq(Jg.T, grad, rcond=None)[0]
    H = d["H_L"](mult).toarray()
    assert inertia(H, Jg) == (elim["negative"], elim["zero"], elim["positive"]) == (0, 0, 57)
    _, s, Vt = np.linalg.svd(Jg)
    Z = Vt[int(np.sum(s > max(Jg.shape) * np.finfo(float).eps * s[0])):].T
    lam = np.linalg.eigvalsh(Z.T @ H @ Z)
    assert elim["least_eigenvalue_relative"] == pytest.approx(lam[0] / np.max(np.abs(lam)), abs=1e-8)
    assert elim["kkt_residual"] < 1e-8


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
