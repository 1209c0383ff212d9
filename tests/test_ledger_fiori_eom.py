"""Ledger checks for Fiori (seed 002), Sec. 3.5-4 and Appendices A-C: the Euler-Poincare equations along the
true motion, the printed derivatives of Sec. 4.1, Table 2, the inertia operator and Lemma 1 with its proof,
the momentum rate (102)-(105), the equilibria, and the appendices.

The model, its derivatives (complex step) and the printed formulas are transcribed in
tests/_fiori_ledger_model.py and below, independently of the library. What is shared: the "true"
accelerations come from the library's Lagrange-d'Alembert equations in local coordinates
(``rollingrobots.yoke.lagrange_dalembert``, generated code), a derivation independent of the paper's
matrix calculus, validated elsewhere by energy conservation and the Newton-Euler balance about the contact
point (tests/test_fiori_equations.py, tests/test_fiori_euler_poincare.py). Friction and torques: the book's
physical (vector) coefficients; in the paper's trace pairing a matrix torque T does the work
2 vee(T).delta omega, so the paper's matrix torque is half the physical one.

Tolerances: derivatives by the complex step are exact to rounding; time derivatives along the motion by
central differences of step 1e-6 (truncation ~1e-12, rounding ~1e-10): residuals of the equations of
motion are asserted below 1e-8 absolute, on momenta and torques of order 0.01-1. Every residual is paired
with a perturbed motion whose residual exceeds 1e-4, and every "as printed" mismatch is asserted above
1e-2 relative at one sample at least (observed up to O(1)).
"""

import numpy as np
import pytest

import _fiori_ledger_model as M
from _fiori_ledger_model import E_Z, PAR, hat, vee, sigma, diamond, bracket, rot_x, rot_y, rel

K_PHYS = (0.08, 0.02, 0.05)      # Sec. 5.2's friction coefficients (physical: see the module docstring)
TAU = (0.3, -0.2)


@pytest.fixture
def rng():
    return np.random.default_rng(20261216)


def _true_acc(RS, s, k=K_PHYS, tau=TAU):
    """The accelerations of the Lagrange-d'Alembert equations (shared code: see the module docstring)."""
    from rollingrobots.yoke import lagrange_dalembert as LD
    from rollingrobots.yoke import lagrangian as Lg

    a = LD.accelerations(Lg.YokeParameters(**PAR), RS, s[3], s[4], s[5:8], s[8], s[9], k, tau)
    return np.r_[a["Omega_S_dot"], a["theta_Y_ddot"], a["theta_P_ddot"]]


def _parts(s):
    gam, tY, tP, w, dY, dP = s[0:3], s[3], s[4], s[5:8], s[8], s[9]
    return gam, rot_x(tY), rot_y(tP), hat(w), dY * M.SIG_Y, dP * M.SIG_P


def _residuals(s, acc, k=K_PHYS, tau=TAU):
    """Residuals of (66), (71) (so(3)), (78), (84) (coefficients on Sigma_Y, Sigma_P) and (70)."""
    sd = M.s_dot(s, acc)
    F = M.fiber(s)
    dF = {key: M.d_dt(lambda x: np.asarray(M.fiber(x)[key]), s, sd) for key in ("A_c", "A_f", "pv", "L_Y", "L_P")}
    gam, _, _, Om, _, _ = _parts(s)
    r = PAR["r"]
    TS = 0.5 * hat(-k[0] * s[5:8])
    # (66): the third term printed "- r ad*_Omega(dl/dv) <> gamma" read as -r ad*_Omega(dl/dv <> gamma)
    r66 = dF["A_f"] - M.ad_star(Om, F["A_f"]) - (diamond(F["a"], gam) + r * diamond(dF["pv"], gam)
                                                  - r * M.ad_star(Om, diamond(F["pv"], gam)) + TS)
    r71 = dF["A_c"] - M.ad_star(Om, F["A_c"]) - (-diamond(gam, F["a"]) + r * diamond(-Om @ gam, F["pv"]) + TS)
    r70 = F["A_c"] - (F["A_f"] + r * diamond(gam, F["pv"]))
    r78 = dF["L_Y"] - F["T_Y"] - 0.5 * (tau[0] - k[1] * s[8])
    r84 = dF["L_P"] - F["T_P"] - 0.5 * (tau[1] - k[2] * s[9])
    return {"66": np.max(np.abs(r66)), "71": np.max(np.abs(r71)), "70": np.max(np.abs(r70)), "78": abs(r78),
            "84": abs(r84), "scale": np.max(np.abs(dF["A_c"]))}


# --- Sec. 3.5-3.9: the equations of motion along the true motion ---------------------------------------

@pytest.mark.ledger("fiori", "(42)", "(61)", "(66)", "(70)", "(71)", "(75)", "(78)", "(81)", "(84)", "(85)", "Table 1")
def test_euler_poincare_66_70_71_78_84_hold_along_the_motion(rng):
    """(66) (with dl/dOmega_S, dl/dgamma, dl/dv of the reduced l), (70) (the constrained fiber derivative),
    (71) (with l_c), (78) and (84) (yoke and pendulum), i.e. the first three lines of (85), hold at the true
    accelerations, with friction and motor torques; perturbing the accelerations breaks every one of them."""
    for _ in range(3):
        RS, s = M.random_state(rng)
        acc = _true_acc(RS, s)
        res = _residuals(s, acc)
        assert res["scale"] > 1e-2
        for eq in ("66", "70", "71", "78", "84"):
            assert res[eq] < 1e-8, (eq, res)
        bad = _residuals(s, acc + 0.05 * rng.normal(size=5))
        for eq in ("66", "71", "78", "84"):
            assert bad[eq] > 1e-4, (eq, bad)


@pytest.mark.ledger("fiori", "(75)", "(76)", "(81)", "(82)")
def test_joint_momenta_and_torques_75_76_81_82(rng):
    """(75), (81): dl/dOmega_Y, dl/dOmega_P at v = r Omega_S gamma equal those of l_c (v does not involve them);
    (76), (82): <dl_c/dR, R delta Omega> = tr((dl_c/dR)^T R delta Omega) = <sigma_Y(R^T dl_c/dR), delta Omega> for
    delta Omega in span{Sigma_Y} (the Jacobian of the printed (41) in the entries of R_Y, R_P), and its
    coefficient is the derivative of l_c along R_Y exp(e Sigma_Y) -- also dl/dR_Y at fixed v equals
    dl_c/dR_Y (the constraint does not involve R_Y, R_P)."""
    for _ in range(3):
        _, s = M.random_state(rng)
        F = M.fiber(s)
        assert 0.5 * F["dl_dthetadot"] == pytest.approx([F["L_Y"], F["L_P"]], rel=1e-12)
        assert 0.5 * F["dl_dtheta"] == pytest.approx([F["T_Y"], F["T_P"]], rel=1e-12)
        gam, RY, RP, Om, OY, OP = _parts(s)
        args = (gam, s[3], s[4], s[5:8], s[8], s[9])
        JY = M.jacobian_in(lambda X: M.ell_c_41(*args, RY=X, RP=RP), RY)
        JP = M.jacobian_in(lambda X: M.ell_c_41(*args, RY=RY, RP=X), RP)
        for J, R, S, T in ((JY, RY, M.SIG_Y, F["T_Y"]), (JP, RP, M.SIG_P, F["T_P"])):
            dO = 0.7 * S
            assert np.trace(J.T @ R @ dO) == pytest.approx(np.trace(M.sigma_axis(R.T @ J, S).T @ dO), rel=1e-12)
            assert M.sigma_axis(R.T @ J, S) == pytest.approx(T * S, rel=1e-10, abs=1e-12)


@pytest.mark.ledger("fiori", "(67)", "(68)", "(69)")
def test_first_order_expansions_67_to_69(rng):
    """(67): l_c = l on v = r Omega_S gamma. (68) as printed has no zeroth-order term:
    l_c(Omega + D) - <dl_c/dOmega, D> tends to l_c(Omega), not to 0 (errata-fiori-68); with l_c(Omega) added
    the remainder is second order (observed ratio 4 on halving D). (69) evaluates the derivatives at
    v = r D gamma: as D -> 0 that is v = 0, whose first-order coefficient differs from (70)'s; at
    v = r Omega_S gamma it is (70)."""
    _, s = M.random_state(rng)
    gam, w = s[0:3], s[5:8]
    lc = lambda ww: M.ell_c(gam, s[3], s[4], ww, s[8], s[9])
    A = M.fiber(s)["A_c"]
    d = rng.normal(size=3)
    rem = [lc(w + e * d) - np.trace(A.T @ hat(e * d)) for e in (1e-3, 5e-4)]
    assert rem[1] == pytest.approx(lc(w), rel=1e-5) and abs(lc(w)) > 1e-2          # printed: a constant is missing
    rem2 = [lc(w + e * d) - lc(w) - np.trace(A.T @ hat(e * d)) for e in (1e-3, 5e-4)]
    assert rem2[0] / rem2[1] == pytest.approx(4.0, rel=1e-3)                         # corrected: second order
    z0 = np.r_[s, np.zeros(3)]                                                       # (69)'s v = r D gamma, D -> 0
    g0 = M.cs_grad(M.state_fn(M.ell), z0)
    coef0 = 0.5 * hat(g0[5:8]) + PAR["r"] * diamond(gam, g0[10:13])
    assert rel(coef0, A) > 1e-3
    assert M.ell(gam, s[3], s[4], w, s[8], s[9], PAR["r"] * hat(w) @ gam) == lc(w)


# --- Sec. 4.1: the printed derivatives and Table 2 --------------------------------------------------------

def printed_41(s, p=PAR):
    """(87)-(95) as printed (own transcription), at s = (gamma, tY, tP, omega, dY, dP)."""
    gam, RY, RP, OS, OY, OP = _parts(s)
    k = M.constants(p)
    mP, mR, r, g, c, JP = p["m_P"], k["mR"], p["r"], p["g"], k["c"], k["JP"]
    A = RY @ k["JY"] @ RY.T
    B = RY @ RP @ JP @ RP.T @ RY.T
    xi = RY @ RP @ c
    gc = np.outer(gam, c) @ RP.T @ RY.T
    Ob = RY @ OP @ RY.T
    W = OS + OY + Ob
    gd = -OS @ gam
    out = {
        "87": sigma((mR * r**2 * np.outer(gam, gam) + k["JS"] + A + B + mP * r * (gc + RY @ RP @ np.outer(c, gam))) @ OS
                    + (A + B + mP * r * gc) @ OY + (B + mP * r * gc) @ Ob),
        "88": -mP * g * xi,
        "89": mP * g * sigma(np.outer(xi, gam)),
        "90": OS @ (mR * r * gam + mP * xi) + OY @ (mP * xi) + RY @ OP @ (mP * RP @ c),
        "91": sigma(np.outer(gd, mR * r * gam + mP * xi) @ OS + np.outer(gd, mP * xi) @ OY
                    + np.outer(gd, mP * xi) @ Ob),
        "92": M.sigma_axis((A + B + mP * r * RY @ RP @ np.outer(c, gam)) @ OS + (A + B) @ OY + B @ Ob, M.SIG_Y),
        "93": M.sigma_axis(RY.T @ (OS @ (RY @ RP @ JP + mP * r * np.outer(gam, c)) + OY @ (RY @ RP @ JP)
                                   + Ob @ (RY @ RP @ JP)) @ RP.T, M.SIG_P),
    }
    third = RY @ RP @ JP @ RP.T @ W @ RY @ OP
    out["94"] = ((OS + OY).T @ (OS + OY) @ RY @ k["JY"] + W @ RY @ RP @ JP @ RP.T @ OP.T + third
                 + W.T @ W @ RY @ RP @ JP @ RP.T + mP * r * OS @ np.outer(gam, c) @ RP.T @ OP.T
                 + mP * r * RY @ RP @ np.outer(c, gam) @ OS.T @ RY @ OP + mP * r * W.T @ OS @ np.outer(gam, c) @ RP.T
                 - mP * g * np.outer(gam, c) @ RP.T)
    out["94 corrected"] = out["94"] - third + RY @ RP @ JP @ RP.T @ RY.T @ W.T @ RY @ OP
    out["95"] = (RY.T @ W.T @ W @ RY @ RP @ JP + mP * r * RY.T @ W.T @ OS @ np.outer(gam, c)
                 - mP * g * RY.T @ np.outer(gam, c))
    return out


@pytest.mark.ledger("fiori", "(87)", "(88)", "(89)", "(90)", "(91)", "(92)", "(93)", "Table 1")
def test_printed_derivatives_87_to_93(rng):
    """(87) = dl_c/dOmega_S, (88) = dl/dgamma, (89) = -gamma <> dl/dgamma, (90) = dl/dv, (91) = gamma' <> dl/dv,
    (92) = dl_c/dOmega_Y, (93) = dl_c/dOmega_P, all on the constraint, against complex-step derivatives of the
    printed (36)/(40) (the printed (41) is checked against the bodies in tests/test_ledger_fiori.py)."""
    for _ in range(5):
        _, s = M.random_state(rng)
        F, P = M.fiber(s), printed_41(s)
        gam, w = s[0:3], s[5:8]
        ref = {"87": F["A_c"], "88": F["a"], "89": -diamond(gam, F["a"]), "90": F["pv"],
               "91": diamond(-hat(w) @ gam, F["pv"]), "92": F["L_Y"] * M.SIG_Y, "93": F["L_P"] * M.SIG_P}
        for eq, val in ref.items():
            assert rel(P[eq], val) < 1e-10, eq


@pytest.mark.ledger("fiori", "(94)", "(95)")
def test_printed_jacobians_94_95(rng):
    """(94), (95) against the Jacobians of the printed (41) in the entries of R_Y, R_P (complex step): (95)
    agrees; (94)'s third term is wrong (errata-fiori-94), corrected it agrees; the projections
    sigma_Y(R_Y^T (94)), sigma_P(R_P^T (95)) -- what enters (85) -- agree either way."""
    e94 = []
    for _ in range(5):
        _, s = M.random_state(rng)
        gam, RY, RP, *_ = _parts(s)
        args = (gam, s[3], s[4], s[5:8], s[8], s[9])
        JY = M.jacobian_in(lambda X: M.ell_c_41(*args, RY=X, RP=RP), RY)
        JP = M.jacobian_in(lambda X: M.ell_c_41(*args, RY=RY, RP=X), RP)
        P, F = printed_41(s), M.fiber(s)
        e94.append(rel(P["94"], JY))
        assert rel(P["94 corrected"], JY) < 1e-10
        assert rel(P["95"], JP) < 1e-10
        assert M.sigma_axis(RY.T @ P["94"], M.SIG_Y) == pytest.approx(F["T_Y"] * M.SIG_Y, rel=1e-9, abs=1e-12)
        assert M.sigma_axis(RP.T @ P["95"], M.SIG_P) == pytest.approx(F["T_P"] * M.SIG_P, rel=1e-9, abs=1e-12)
    assert max(e94) > 1e-2, e94            # the wrong term scales with theta_P' (observed 3e-4 .. 0.12)


@pytest.mark.ledger("fiori", "Table 2")
def test_table_2_vanishing_conditions(rng):
    """Table 2. (89) vanishes iff R_Y R_P c_P || gamma; (91) vanishes when gamma' = 0, which happens also for a
    shell spinning about the vertical (Omega_S gamma = 0), not only for a still shell. (94), (95) never vanish:
    at rest they are the rank-one -m_P g gamma (R_P c_P)^T and -m_P g R_Y^T gamma c_P^T (gamma, c_P != 0); it is
    their projections sigma_Y(R_Y^T (94)), sigma_P(R_P^T (95)) that vanish under the stated conditions
    (errata-fiori-table2), and for the yoke the condition is sufficient, not necessary."""
    c, mPg = M.constants()["c"], PAR["m_P"] * PAR["g"]
    for _ in range(5):
        tY, tP, al = rng.uniform(-np.pi, np.pi, 3)
        RY, RP = rot_x(tY), rot_y(tP)
        RS = M.expm_so3([0, 0, al]) @ (RY @ RP).T                       # R_Y R_P c_P || gamma
        gam = RS.T @ E_Z
        s = np.r_[gam, tY, tP, np.zeros(5)]
        P = printed_41(s)
        assert np.max(np.abs(P["89"])) < 1e-14
        assert np.allclose(P["94"], -mPg * np.outer(gam, RP @ c), atol=1e-14) and np.max(np.abs(P["94"])) > 0.5
        assert np.allclose(P["95"], -mPg * RY.T @ np.outer(gam, c), atol=1e-14) and np.max(np.abs(P["95"])) > 0.5
        assert np.max(np.abs(M.sigma_axis(RY.T @ P["94"], M.SIG_Y))) < 1e-14
        assert np.max(np.abs(M.sigma_axis(RP.T @ P["95"], M.SIG_P))) < 1e-14
        # spinning about the vertical: gamma' = 0 and (91) = 0 although the shell moves
        s2 = np.r_[gam, tY, tP, 2.0 * gam, 0.3, -0.4]
        assert np.max(np.abs(printed_41(s2)["91"])) < 1e-13
        # off the condition (89) does not vanish
        s3 = np.r_[M.expm_so3(rng.normal(size=3)).T @ E_Z, tY, tP, np.zeros(5)]
        assert np.max(np.abs(printed_41(s3)["89"])) > 1e-3
    # the yoke's torque vanishes also when R_Y^T gamma is only orthogonal to e_y (not parallel to R_P c_P)
    tY, tP = 0.4, 0.9
    RY, RP = rot_x(tY), rot_y(tP)
    gam = RY @ np.array([np.sin(0.3), 0.0, np.cos(0.3)])
    P = printed_41(np.r_[gam, tY, tP, np.zeros(5)])
    assert np.max(np.abs(M.sigma_axis(RY.T @ P["94"], M.SIG_Y))) < 1e-14
    assert np.linalg.norm(np.cross(RY.T @ gam, RP @ c)) > 0.01


# --- Sec. 4.2: the inertia operator, Lemma 1 -------------------------------------------------------------

def blocks_99(s, p=PAR):
    """(99), own transcription."""
    gam, RY, RP, *_ = _parts(s)
    k = M.constants(p)
    mP, r, c, JP = p["m_P"], p["r"], k["c"], k["JP"]
    JSS = (k["mR"] * r**2 * np.outer(gam, gam) + k["JS"] + RY @ k["JY"] @ RY.T + RY @ RP @ JP @ RP.T @ RY.T
           + mP * r * (np.outer(gam, c) @ RP.T @ RY.T + RY @ RP @ np.outer(c, gam)))
    JSY = RY @ k["JY"] @ RY.T + RY @ RP @ JP @ RP.T @ RY.T + mP * r * np.outer(gam, c) @ RP.T @ RY.T
    JSP = (RY @ RP @ JP + mP * r * np.outer(gam, c)) @ RP.T
    JYY = RY @ (k["JY"] + RP @ JP @ RP.T) @ RY.T
    JYP = RY @ RP @ JP @ RP.T
    return dict(SS=JSS, SY=JSY, SP=JSP, YS=JSY.T, YY=JYY, YP=JYP, PS=JSP.T, PY=JYP.T, PP=RP @ JP @ RP.T, RY=RY)


def apply_98(B, OS, OY, OP, RYdot=None, Bdot=None):
    """(98) applied to (Omega_S, Omega_Y, Omega_P); with ``Bdot``, ``RYdot``: (103) instead."""
    s_, sY, sP = sigma, (lambda X: M.sigma_axis(X, M.SIG_Y)), (lambda X: M.sigma_axis(X, M.SIG_P))
    RY = B["RY"]
    if Bdot is None:
        return (s_(B["SS"] @ OS) + s_(B["SY"] @ OY) + s_(B["SP"] @ OP @ RY.T),
                sY(B["YS"] @ OS) + sY(B["YY"] @ OY) + sY(B["YP"] @ OP @ RY.T),
                sP(B["PS"] @ OS @ RY) + sP(B["PY"] @ OY @ RY) + sP(B["PP"] @ OP))
    D, Rd = Bdot, RYdot
    return (s_(D["SS"] @ OS) + s_(D["SY"] @ OY) + s_(D["SP"] @ OP @ RY.T + B["SP"] @ OP @ Rd.T),
            sY(D["YS"] @ OS) + sY(D["YY"] @ OY) + sY(D["YP"] @ OP @ RY.T + B["YP"] @ OP @ Rd.T),
            sP(D["PS"] @ OS @ RY + B["PS"] @ OS @ Rd) + sP(D["PY"] @ OY @ RY + B["PY"] @ OY @ Rd) + sP(D["PP"] @ OP))


def coords(LS, LY, LP):
    return np.r_[vee(LS), LY[2, 1], LP[0, 2]]


def from_coords(x):
    return hat(x[:3]), x[3] * M.SIG_Y, x[4] * M.SIG_P


def J_matrix(s):
    B = blocks_99(s)
    return np.column_stack([coords(*apply_98(B, *from_coords(e))) for e in np.eye(5)])


@pytest.mark.ledger("fiori", "(97)", "(98)", "(99)", "(100)", "(101)")
def test_inertia_operator_96_to_101(rng):
    """(96)-(99): (98) with the blocks (99) maps the angular velocities to the momenta dl_c/dOmega_S,
    dl_c/dOmega_Y, dl_c/dOmega_P (complex-step derivatives of the printed l_c); (100) is the kinetic part of
    (41) and (101) k_c = tr(Omega^T J Omega)/2 (the sum over the three blocks of the pairing) holds."""
    for _ in range(5):
        _, s = M.random_state(rng)
        F = M.fiber(s)
        gam, RY, RP, OS, OY, OP = _parts(s)
        LS, LY, LP = apply_98(blocks_99(s), OS, OY, OP)
        assert rel(LS, F["A_c"]) < 1e-12 and rel(LY, F["L_Y"] * M.SIG_Y) < 1e-12 and rel(LP, F["L_P"] * M.SIG_P) < 1e-12
        args = (gam, s[3], s[4], s[5:8], s[8], s[9])
        kc100 = M.ell_c_41(*args) + M.potential(gam, s[3], s[4])
        kc101 = 0.5 * (np.trace(OS.T @ LS) + np.trace(OY.T @ LY) + np.trace(OP.T @ LP))
        assert kc101 == pytest.approx(kc100, rel=1e-12) and kc100 > 0


def _velocity_columns(s):
    """The bodies' point velocities (shell frame, on the constraint v = r Omega_S gamma) for each of the five
    coordinates x = (omega_S, theta_Y', theta_P') set to 1: columns of V, with k_c = x^T V^T D V x / 2."""
    gam, RY, RP, *_ = _parts(s)
    B = M.bodies()
    cols = []
    for e in np.eye(5):
        OS, OY, OP = from_coords(e)
        v = PAR["r"] * OS @ gam
        W = {"S": OS, "Y": OS @ RY + RY @ OY, "P": OS @ RY @ RP + RY @ OY @ RP + RY @ RP @ OP}
        cols.append(np.concatenate([v + W[b] @ q for b in "SYP" for q, _ in B[b]]))
    masses = np.repeat([m for b in "SYP" for _, m in B[b]], 3)
    return np.column_stack(cols), masses


@pytest.mark.ledger("fiori", "(100)", "Lemma 1", "Lemma 1 (proof)")
def test_lemma_1_on_its_space_and_not_on_so3_cubed(rng):
    """Lemma 1 on so(3) x span{Sigma_Y} x span{Sigma_P} (where (132)-(133) put the unknowns): the 5 x 5
    operator equals V^T D V / 2 built from the bodies' point velocities, so it is symmetric positive
    semidefinite, and V has rank 5 because it is block lower triangular -- the shell's points see only
    omega_S (rank 3: they are not collinear), the yoke's only omega_S and theta_Y' (its points are off the x
    axis), the pendulum's all three (its points are off the y axis) -- hence positive definite. On
    (so(3))^3 of (97) it is degenerate: Omega_P = [[R_P e_z]] (the rod spinning about its own axis) has k_c = 0."""
    for _ in range(10):
        _, s = M.random_state(rng)
        V, m = _velocity_columns(s)
        Q = 0.5 * V.T @ (m[:, None] * V)
        J = J_matrix(s)
        assert rel(J, Q) < 1e-12
        nS, nY = 3 * 6, 3 * 8
        assert np.max(np.abs(V[:nS, 3:])) == 0 and np.max(np.abs(V[nS:nS + nY, 4])) == 0
        sv = [np.linalg.svd(V[:nS, :3], compute_uv=False).min(), np.linalg.norm(V[nS:nS + nY, 3]),
              np.linalg.norm(V[nS + nY:, 4])]
        assert min(sv) > 1e-2
        assert np.linalg.eigvalsh(0.5 * (J + J.T)).min() > 1e-6
    gam, RY, RP, *_ = _parts(s)
    args = (gam, s[3], s[4], np.zeros(3), 0.0, 0.0)
    k = M.constants()
    W = RY @ hat(RP @ E_Z) @ RY.T                                          # (100) with Omega_P = [[R_P e_z]]
    B = RY @ RP @ k["JP"] @ RP.T @ RY.T
    kc = M.ell_c_41(*args) + M.potential(gam, s[3], s[4]) + 0.5 * np.trace(W @ B @ W.T)
    assert abs(kc) < 1e-15 and np.linalg.norm(hat(RP @ E_Z)) == pytest.approx(np.sqrt(2))


@pytest.mark.ledger("fiori", "Lemma 1 (proof)")
def test_lemma_1_proof_is_flawed(rng):
    """Lemma 1's proof: (100) is not 'a sum of three non-negative quadratic forms': it has five terms, and the
    fourth, m_P r gamma^T Omega_S^T (Omega_S + Omega_Y + R_Y Omega_P R_Y^T) R_Y R_P c_P, takes both signs
    (errata-fiori-lemma1); and (101) alone does not give definiteness. The corrected proof is the previous test."""
    vals = []
    for _ in range(50):
        _, s = M.random_state(rng)
        gam, RY, RP, OS, OY, OP = _parts(s)
        vals.append(PAR["m_P"] * PAR["r"] * gam @ OS.T @ (OS + OY + RY @ OP @ RY.T) @ RY @ RP @ M.constants()["c"])
    assert min(vals) < -1e-3 and max(vals) > 1e-3


def _blocks_dot(s, sd):
    keys = ("SS", "SY", "SP", "YS", "YY", "YP", "PS", "PY", "PP")
    return {key: M.d_dt(lambda x: blocks_99(x)[key], s, sd) for key in keys}


@pytest.mark.ledger("fiori", "(102)", "(103)", "(104)")
def test_momentum_rate_102_to_104(rng):
    """(102): along the motion d/dt (Lambda_S, Lambda_Y, Lambda_P) = J Omega' + Jdot Omega with Jdot of (103)
    (the blocks' rates by central differences, R_Y' = R_Y Omega_Y); the printed J Omega' + J Omega differs
    (errata-fiori-105). (104): J_PP' = R_P (Omega_P J^_P - J^_P Omega_P) R_P^T."""
    e102 = []
    for _ in range(3):
        RS, s = M.random_state(rng)
        acc = _true_acc(RS, s)
        sd = M.s_dot(s, acc)
        lam_dot = M.d_dt(lambda x: coords(*apply_98(blocks_99(x), *_parts(x)[3:])), s, sd)
        B, D = blocks_99(s), _blocks_dot(s, sd)
        gam, RY, RP, OS, OY, OP = _parts(s)
        Jx_dot = J_matrix(s) @ acc
        Jdot_x = coords(*apply_98(B, OS, OY, OP, RYdot=RY @ OY, Bdot=D))
        assert lam_dot == pytest.approx(Jx_dot + Jdot_x, abs=1e-8)
        printed = Jx_dot + coords(*apply_98(B, OS, OY, OP))
        e102.append(rel(printed, lam_dot))
        JP = M.constants()["JP"]
        assert D["PP"] == pytest.approx(RP @ (OP @ JP - JP @ OP) @ RP.T, abs=1e-9)
        assert np.max(np.abs(D["PP"])) > 1e-5              # j_P = m_P l^2/3 = 0.013
    assert min(e102) > 1e-3


def _forcing(s, k=K_PHYS, tau=TAU):
    """The braces of (105) (first entry with l, as (85) has it), in coordinates, with the torques halved."""
    F = M.fiber(s)
    gam, _, _, Om, _, _ = _parts(s)
    fS = M.ad_star(Om, F["A_c"]) - diamond(gam, F["a"]) + PAR["r"] * diamond(-Om @ gam, F["pv"])
    return np.r_[vee(fS) - 0.5 * k[0] * s[5:8], F["T_Y"] + 0.5 * (tau[0] - k[1] * s[8]),
                 F["T_P"] + 0.5 * (tau[1] - k[2] * s[9])]


@pytest.mark.ledger("fiori", "(85)", "(105)", "(109)", "(110)")
def test_accelerations_105_and_110_from_the_transcription(rng):
    """(105)/(110): Omega' = J^-1 {braces - Jdot Omega} from this file's transcriptions of (89), (91), (98)-(99),
    (103) and the complex-step torques equals the true accelerations; with the printed J Omega for Jdot Omega
    it does not (errata-fiori-105). (109) is this system with the reconstruction equations."""
    e105 = []
    for _ in range(3):
        RS, s = M.random_state(rng)
        acc = _true_acc(RS, s)
        B, D = blocks_99(s), _blocks_dot(s, M.s_dot(s, np.zeros(5)))     # Jdot needs gamma', theta' only
        gam, RY, RP, OS, OY, OP = _parts(s)
        Jdot_x = coords(*apply_98(B, OS, OY, OP, RYdot=RY @ OY, Bdot=D))
        J, f = J_matrix(s), _forcing(s)
        assert np.linalg.solve(J, f - Jdot_x) == pytest.approx(acc, rel=1e-7, abs=1e-8)
        e105.append(rel(np.linalg.solve(J, f - coords(*apply_98(B, OS, OY, OP))), acc))
    assert min(e105) > 1e-3


@pytest.mark.ledger("fiori", "(106)", "(107)", "(108)")
def test_equilibria_106_to_108(rng):
    """(106)-(108): at rest with R_S R_Y R_P e_z = +-e_z (any heading, any joint angles) the torques of (106)
    vanish -- gamma <> dl/dgamma = 0 and the joint torques are 0, so equilibrium needs zero holding torques --
    and the printed (107) sigma(R_S^T e_z e_z^T R_P^T R_Y^T) vanishes; elsewhere (107) does not."""
    for _ in range(4):
        tY, tP, al = rng.uniform(-np.pi, np.pi, 3)
        Q = rot_x(tY) @ rot_y(tP)
        for up in (False, True):
            RS = (rot_x(np.pi) if up else np.eye(3)) @ M.expm_so3([0, 0, al]) @ Q.T
            assert RS @ Q @ E_Z == pytest.approx([0, 0, -1.0 if up else 1.0], abs=1e-12)
            s = np.r_[RS.T @ E_Z, tY, tP, np.zeros(5)]
            F = M.fiber(s)
            assert np.max(np.abs(diamond(s[:3], F["a"]))) < 1e-13 and abs(F["T_Y"]) < 1e-13 and abs(F["T_P"]) < 1e-13
            assert np.max(np.abs(sigma(RS.T @ np.outer(E_Z, E_Z) @ Q.T))) < 1e-13
        RS = M.expm_so3(rng.normal(size=3))
        if abs((RS @ Q @ E_Z)[2]) < 0.99:
            s = np.r_[RS.T @ E_Z, tY, tP, np.zeros(5)]
            assert np.max(np.abs(sigma(RS.T @ np.outer(E_Z, E_Z) @ Q.T))) > 1e-3
            assert np.max(np.abs(diamond(s[:3], M.fiber(s)["a"]))) > 1e-3


# --- Appendices -------------------------------------------------------------------------------------------

@pytest.mark.ledger("fiori", "(70)", "(113)", "(114)")
def test_appendix_a_112_to_114(rng):
    """(112)-(113): Lambda_S = Lambda_S^f + r gamma <> dl/dv ((70) again); (114): Gamma = Lambda_S - Lambda_S^f
    equals its first line and its second line read without the stray sigma before gamma (the extraction's,
    presumably: read literally, sigma(sigma(gamma xi^T) Omega) gives another matrix)."""
    for _ in range(5):
        _, s = M.random_state(rng)
        F = M.fiber(s)
        gam, RY, RP, OS, OY, OP = _parts(s)
        G = F["A_c"] - F["A_f"]
        assert G == pytest.approx(PAR["r"] * diamond(gam, F["pv"]), abs=1e-14)
        k = M.constants()
        mRr2, mPr, c = k["mR"] * PAR["r"] ** 2, PAR["m_P"] * PAR["r"], k["c"]
        gx = np.outer(gam, c) @ RP.T @ RY.T
        first = mRr2 * sigma(np.outer(gam, gam) @ OS) + mPr * sigma(gx @ (OS + OY + RY @ OP @ RY.T))
        second = (sigma((mRr2 * np.outer(gam, gam) + mPr * gx) @ OS) + sigma(mPr * gx @ OY)
                  + sigma(mPr * np.outer(gam, c) @ RP.T @ OP @ RY.T))
        literal = (sigma((mRr2 * np.outer(gam, gam) + mPr * sigma(gx)) @ OS) + sigma(mPr * sigma(gx) @ OY)
                   + sigma(mPr * sigma(np.outer(gam, c) @ RP.T) @ OP @ RY.T))
        assert rel(first, G) < 1e-12 and rel(second, G) < 1e-12
        assert rel(literal, G) > 1e-3


def _Xfull(s):
    """dl_bar_c / dOmega_bar_P as an so(3) element (Sec. 2.1's fiber derivative of (119) in a free Omega_bar)."""
    gam, tY, tP, w, dY, dP = s[0:3], s[3], s[4], s[5:8], s[8], s[9]
    wbar = dP * (rot_x(tY) @ np.array([0, 1.0, 0]))
    g = M.cs_grad(lambda z: M.ell_c(gam, tY, tP, w, dY, dP, OmPbar=hat(z)), wbar)
    return 0.5 * hat(g)


def _Xbar(s):
    return M.sigma_bar_P(_Xfull(s))


@pytest.mark.ledger("fiori", "(116)", "(117)", "(118)", "(119)", "(120)", "(121)", "(122)", "(123)", "(124)")
def test_appendix_b_115_to_124(rng):
    """(115), (119): l_bar_c(Omega_bar_P = Ad_{R_Y} Omega_P) is l_c; (116)-(117): dl_c/dOmega_P =
    sigma_P(R_Y^T X R_Y) = sigma_P(Ad*_{R_Y} X) for X = dl_bar_c/dOmega_bar_P; (118): X lies in
    span{Sigma_P, Sigma_C} only after the projection sigma_bar_P of (120) -- the so(3) fiber derivative has a
    Sigma_Y component (errata-fiori-118); (120) as printed is sigma_bar_P(X); (121)-(122): the first two rows
    are dl_c/dOmega_S, dl_c/dOmega_Y, the third is (120), not dl_c/dOmega_P as its left side says
    (errata-fiori-121); (123): l_bar_c = tr([Omega]^T S [Omega])/2 - m_P g tr(xi gamma^T); (124): M's rows are
    those of (121)."""
    eY, e121 = [], []
    k = M.constants()
    mP, r = PAR["m_P"], PAR["r"]
    for _ in range(5):
        _, s = M.random_state(rng)
        F = M.fiber(s)
        gam, RY, RP, OS, OY, OP = _parts(s)
        args = (gam, s[3], s[4], s[5:8], s[8], s[9])
        Ob = RY @ OP @ RY.T
        assert M.ell_c(*args, OmPbar=Ob) == pytest.approx(M.ell_c_41(*args), rel=1e-13)
        X, Xb = _Xfull(s), _Xbar(s)
        for Y in (X, Xb):
            assert M.sigma_axis(RY.T @ Y @ RY, M.SIG_P) == pytest.approx(F["L_P"] * M.SIG_P, rel=1e-10, abs=1e-14)
        eY.append(abs(0.5 * np.trace(X.T @ M.SIG_Y)) / np.max(np.abs(X)))
        B = RY @ RP @ k["JP"] @ RP.T @ RY.T
        xi = RY @ RP @ k["c"]
        p120 = M.sigma_bar_P((B + mP * r * np.outer(xi, gam)) @ OS + B @ OY + B @ Ob)
        assert rel(p120, Xb) < 1e-10
        MSS = (k["mR"] * r**2 * np.outer(gam, gam) + k["JS"] + RY @ k["JY"] @ RY.T + B
               + mP * r * (np.outer(gam, xi) + np.outer(xi, gam)))
        MSY = RY @ k["JY"] @ RY.T + B + mP * r * np.outer(gam, xi)
        MSP = B + mP * r * np.outer(gam, xi)
        MYY = RY @ k["JY"] @ RY.T + B
        Mm = [[MSS, MSY, MSP], [MSY.T, MYY, B], [MSP.T, B, B]]
        Om = [OS, OY, Ob]
        row = [sum(Mm[i][j] @ Om[j] for j in range(3)) for i in range(3)]
        assert rel(sigma(row[0]), F["A_c"]) < 1e-12
        assert rel(M.sigma_axis(row[1], M.SIG_Y), F["L_Y"] * M.SIG_Y) < 1e-12
        assert rel(M.sigma_bar_P(row[2]), Xb) < 1e-12
        e121.append(rel(M.sigma_bar_P(row[2]), F["L_P"] * M.SIG_P))
        quad = 0.5 * sum(np.trace(Om[i].T @ Mm[i][j] @ Om[j]) for i in range(3) for j in range(3))
        assert quad - mP * PAR["g"] * np.trace(np.outer(xi, gam)) == pytest.approx(M.ell_c_41(*args), rel=1e-12)
    assert max(eY) > 1e-2 and max(e121) > 1e-2


@pytest.mark.ledger("fiori", "(125)", "(126)", "(127)", "(128)", "(129)", "(130)")
def test_appendix_b_125_to_130(rng):
    """Along the true motion: (125) Omega_bar_P' = Ad_{R_Y}(ad_{Omega_Y} Omega_P + Omega_P') holds, but its
    printed middle member R_Y(Omega_Y' Omega_P - Omega_P Omega_Y')R_Y^T + ... carries spurious dots
    (errata-fiori-125); (126) inverts it; (127) and (128) hold (R_Y commutes with Omega_Y); (129) as printed
    misplaces Ad: X' = Ad_{R_Y}(d/dt Ad*X) + ad_{Omega_Y} X, not Ad_{R_Y}(d/dt Ad*X + ad_{Omega_Y} X)
    (errata-fiori-129); (130) as printed is not X' even without friction: (84) gives only the Sigma_P
    component of d/dt Ad*X, whose Sigma_C component is non-zero."""
    e125, e129, e130, eC = [], [], [], []
    for k, tau in (((0.0, 0.0, 0.0), (0.0, 0.0)), (K_PHYS, TAU)):
        for _ in range(2):
            RS, s = M.random_state(rng)
            acc = _true_acc(RS, s, k, tau)
            sd = M.s_dot(s, acc)
            gam, RY, RP, OS, OY, OP = _parts(s)
            OYd, OPd = acc[3] * M.SIG_Y, acc[4] * M.SIG_P
            dOb = M.d_dt(lambda x: rot_x(x[3]) @ (x[9] * M.SIG_P) @ rot_x(x[3]).T, s, sd)
            assert dOb == pytest.approx(RY @ (bracket(OY, OP) + OPd) @ RY.T, abs=1e-8)
            e125.append(rel(RY @ (OYd @ OP - OP @ OYd) @ RY.T + RY @ OPd @ RY.T, dOb))
            assert OPd == pytest.approx(RY.T @ dOb @ RY + M.ad_star(OY, OP), abs=1e-8)                  # (126)
            Xb, dX = _Xbar(s), M.d_dt(_Xbar, s, sd)
            dAd = M.d_dt(lambda x: rot_x(x[3]).T @ _Xbar(x) @ rot_x(x[3]), s, sd)
            RYd = RY @ OY
            assert dAd == pytest.approx(RYd.T @ Xb @ RY + RY.T @ dX @ RY + RY.T @ Xb @ RYd, abs=1e-8)     # (127)
            assert dAd == pytest.approx(RY.T @ (dX + M.ad_star(OY, Xb)) @ RY, abs=1e-8)                # (128)
            assert dX == pytest.approx(RY @ dAd @ RY.T + bracket(OY, Xb), abs=1e-8)                     # (129) corrected
            e129.append(rel(RY @ (dAd + bracket(OY, Xb)) @ RY.T, dX))
            F = M.fiber(s)
            e130.append(rel(RY @ (bracket(OY, Xb) + (F["T_P"] + 0.5 * tau[1]) * M.SIG_P) @ RY.T, dX))
            assert 0.5 * np.trace(dAd.T @ M.SIG_P) == pytest.approx(F["T_P"] + 0.5 * (tau[1] - k[2] * s[9]), abs=1e-8)
            eC.append(abs(0.5 * np.trace(dAd.T @ M.SIG_C)))
    for e in (e125, e129, e130):
        assert max(e) > 1e-2, (e125, e129, e130)
    assert max(eC) > 1e-3, eC                       # the Sigma_C component of d/dt Ad*X (observed 5e-5 .. 2e-2)


def printed_system_C(B):
    """The unnumbered 5 x 5 system after (134), as printed (own transcription)."""
    SY, SP, SC, RY = M.SIG_Y, M.SIG_P, M.SIG_C, B["RY"]
    tr = np.trace
    rows = [[tr(SY.T @ B["SS"] @ S), tr(SP.T @ B["SS"] @ S), tr(SC.T @ B["SS"] @ S), tr(SY.T @ B["SY"] @ S),
             tr(RY @ SP.T @ B["SP"].T @ S)] for S in (SY, SP, SC)]
    rows.append([tr(SY.T @ B["SY"] @ SY), tr(SP.T @ B["SY"] @ SY), tr(SC.T @ B["SY"] @ SY), tr(SY.T @ B["YY"] @ SY),
                 tr(RY @ SP.T @ B["YP"].T @ SY)])
    rows.append([tr(RY.T @ SY.T @ B["PS"].T @ SP), tr(RY.T @ SP.T @ B["PS"].T @ SP), tr(RY.T @ SC.T @ B["PS"].T @ SP),
                 tr(RY.T @ SY.T @ B["PY"].T @ SP), tr(SP.T @ B["PP"] @ SP)])
    return np.array(rows)


@pytest.mark.ledger("fiori", "(98)", "(132)", "(133)", "(134)", "Appendix C")
def test_appendix_c_132_to_134_and_its_linear_system(rng):
    """(132)-(133): the unknowns in components; (134): the three matrix identities are (98) applied to (133);
    the 5 x 5 system after (134) as printed has entries (2, 4), (3, 4) tr(Sigma_Y^T J_SY Sigma_P),
    tr(Sigma_Y^T J_SY Sigma_C) where the coefficients are tr(Sigma_P^T J_SY Sigma_Y), tr(Sigma_C^T J_SY Sigma_Y)
    (errata-fiori-appc): corrected, it is 2 J in coordinates (symmetric) and inverts (132)."""
    errs = []
    for _ in range(10):
        _, s = M.random_state(rng)
        B = blocks_99(s)
        x = rng.normal(size=5)
        X, Y, Z = from_coords(x)
        RY, sY, sP = B["RY"], (lambda A: M.sigma_axis(A, M.SIG_Y)), (lambda A: M.sigma_axis(A, M.SIG_P))
        SY, SP, SC = M.SIG_Y, M.SIG_P, M.SIG_C
        H = (sigma(B["SS"] @ SY) * x[0] + sigma(B["SS"] @ SP) * x[1] + sigma(B["SS"] @ SC) * x[2]
             + sigma(B["SY"] @ SY) * x[3] + sigma(B["SP"] @ SP @ RY.T) * x[4])
        Kk = (sY(B["YS"] @ SY) * x[0] + sY(B["YS"] @ SP) * x[1] + sY(B["YS"] @ SC) * x[2] + sY(B["YY"] @ SY) * x[3]
              + sY(B["YP"] @ SP @ RY.T) * x[4])
        W = (sP(B["PS"] @ SY @ RY) * x[0] + sP(B["PS"] @ SP @ RY) * x[1] + sP(B["PS"] @ SC @ RY) * x[2]
             + sP(B["PY"] @ SY @ RY) * x[3] + sP(B["PP"] @ SP) * x[4])
        for got, want in zip((H, Kk, W), apply_98(B, X, Y, Z)):
            assert got == pytest.approx(want, abs=1e-14)
        rhs = np.array([np.trace(H.T @ SY), np.trace(H.T @ SP), np.trace(H.T @ SC), np.trace(Kk.T @ SY), np.trace(W.T @ SP)])
        A = printed_system_C(B)
        errs.append(rel(np.linalg.solve(A, rhs), x))
        A[1, 3], A[2, 3] = np.trace(SP.T @ B["SY"] @ SY), np.trace(SC.T @ B["SY"] @ SY)
        assert rel(A, 2 * J_matrix(s)) < 1e-12 and rel(A, A.T) < 1e-12
        assert rel(np.linalg.solve(A, rhs), x) < 1e-10
    assert max(errs) > 1e-3
