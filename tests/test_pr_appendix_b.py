"""rollingrobots.ball.appendix_b: Putkaradze & Rogers' Appendix B, (B.4) -> (B.8) -> (B.11) ->
(B.14)-(B.15) -> (2.3), step by step.

Each step is checked against a transcription made here, not in the library: the printed formulas of
the appendix (with the slips the errata name), the 4 x 4 matrix form of se(3), finite differences of
the potential energy, and at the end the book's own route (the moment balance (D.6) of
derivation.derive_ball, itself checked against the printed (2.3) in tests/test_pr_dynamics.py).
The invariant: with the masses fixed and F_e = 0, the reduced equations conserve the energy.
Tolerances: exact (SymPy expand to zero) for identities; 1e-12 for numerical identities of O(1)
numbers (rounding); 1e-8 for central differences with step 1e-5 (truncation ~ h^2 = 1e-10 times
third derivatives of O(10), rounding ~ 1e-16 / 1e-5); 1e-9 relative energy drift for DOP853 at
rtol 1e-12 over 3 time units.
"""

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from rollingrobots.ball import appendix_b as B


@pytest.fixture(scope="module")
def d():
    return B.derive_appendix_b()


def hat(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def se3_matrix(a, b):
    """(alpha, beta) in se(3) as the 4 x 4 matrix [[hat alpha, beta], [0, 0]]."""
    M = np.zeros((4, 4))
    M[:3, :3], M[:3, 3] = hat(a), b
    return M


def num(vec_expr, subs):
    return np.array([float(sp.N(e.subs(subs))) for e in vec_expr])


def random_subs(rng, symbols):
    return {s: float(rng.normal()) for s in symbols}


@pytest.mark.ledger("pr", "(B.12)")
def test_ad_is_the_commutator_and_ad_star_its_dual_not_the_printed_form(rng):
    """(B.12): ad_(a1,b1)(a2,b2) is the commutator of the 4 x 4 matrices; the library's ad* satisfies
    <ad*_X mu, Y> = <mu, ad_X Y> (the definition after (B.8)); the printed ad*, transcribed here,
    does not (errata-pr-b12)."""
    worst, worst_printed = 0.0, 0.0
    for _ in range(5):
        a1, b1, a2, b2, u, v = (rng.normal(size=3) for _ in range(6))
        C = se3_matrix(a1, b1) @ se3_matrix(a2, b2) - se3_matrix(a2, b2) @ se3_matrix(a1, b1)
        ad_a, ad_b = (np.array(x, dtype=float).ravel() for x in
                      B.se3_ad(*(sp.Matrix(x) for x in (a1, b1, a2, b2))))
        assert np.max(np.abs(ad_a - [C[2, 1], C[0, 2], C[1, 0]])) < 1e-12
        assert np.max(np.abs(ad_b - C[:3, 3])) < 1e-12
        rhs = u @ ad_a + v @ ad_b
        star = [np.array(x, dtype=float).ravel() for x in B.se3_ad_star(*(sp.Matrix(x) for x in (a1, b1, u, v)))]
        worst = max(worst, abs(star[0] @ a2 + star[1] @ b2 - rhs))
        printed = (np.cross(u, a1) + np.cross(v, b1), np.cross(u, a1))        # (B.12) as printed
        worst_printed = max(worst_printed, abs(printed[0] @ a2 + printed[1] @ b2 - rhs))
    assert worst < 1e-12
    assert worst_printed > 1e-2


@pytest.mark.ledger("pr", "(B.4)", "(B.8)", "(B.13)")
def test_B4_B8_Pi_is_the_momenta_and_the_diamond_is_B13(d, rng):
    """(B.13): <u <> xi, (a, b)> = -u . (a x xi + b) (the se(3) action on R^3 of (B.7)); (B.4), (B.8):
    Pi for l = 1/2 Omega . I Omega + 1/2 m_0 |Y0|^2 + 1/2 m_i |V_i|^2, V_i = Omega x xi_i + Y0 + xi_i',
    transcribed here, is the angular momentum about the CM and the linear momentum."""
    for _ in range(3):
        u, xi, a, b = (rng.normal(size=3) for _ in range(4))
        dia = [np.array(x, dtype=float).ravel() for x in B.diamond(sp.Matrix(u), sp.Matrix(xi))]
        assert dia[0] @ a + dia[1] @ b == pytest.approx(-u @ (np.cross(a, xi) + b), abs=1e-12)
    S = d["symbols"]
    W, Y, xi, I, m, m0 = S["Omega"], S["Y0"], S["xi"], S["I"], S["m"], S["m0"]
    V = W.cross(xi) + Y + S["theta_dot"] * S["zeta"][1]
    assert sp.expand(d["V"] - V) == sp.zeros(3, 1)
    K = I * W + m * xi.cross(V)
    P = (m0 + m) * Y + m * (W.cross(xi) + S["theta_dot"] * S["zeta"][1])
    assert sp.expand(d["Pi"][0] - K) == sp.zeros(3, 1)
    assert sp.expand(d["Pi"][1] - P) == sp.zeros(3, 1)
    assert d["Pi"][0] != sp.zeros(3, 1)


@pytest.mark.ledger("pr", "(B.8)")
def test_gravity_term_is_minus_the_gradient_of_the_potential(d, rng):
    """The term (B.8) leaves out: minus the derivative of U = g (m_0 e3 . z0 + m_i e3 . (Lambda xi_i + z0))
    along g exp(eps (Sigma, Psi)) (central differences), and its rotational part is the heavy top's
    advected term dl/dGamma x Gamma."""
    S = d["symbols"]
    assert d["advected_minus_gravity"] == sp.zeros(3, 1)
    vals = {S["g"]: 9.81, S["m"]: 0.3, S["m0"]: 2.0}
    xi = rng.normal(size=3)
    vals.update(dict(zip(S["xi"], xi)))
    h = 1e-5
    for _ in range(3):
        Lam, z0 = expm(hat(rng.normal(size=3))), rng.normal(size=3)
        vals.update(dict(zip(S["Gamma"], Lam[2])))

        def U(L, z):
            return 9.81 * (2.0 * z[2] + 0.3 * (L @ xi + z)[2])

        def dU(Sig, Psi, eps):
            return U(Lam @ expm(eps * hat(Sig)), z0 + eps * Lam @ Psi)

        f_rot, f_lin = (num(x, vals) for x in d["f_gravity"])
        for k in range(3):
            e = np.eye(3)[k]
            z = np.zeros(3)
            assert -(dU(e, z, h) - dU(e, z, -h)) / (2 * h) == pytest.approx(f_rot[k], abs=1e-8)
            assert -(dU(z, e, h) - dU(z, e, -h)) / (2 * h) == pytest.approx(f_lin[k], abs=1e-8)


@pytest.mark.ledger("pr", "(2.3)", "(B.8)", "(B.11)", "(B.12)", "(B.14)", "(B.15)")
def test_B11_B14_B15_eliminated_is_2_3_symbolically(d):
    """(B.14)-(B.15): s0 x (linear balance) + (angular balance) is free of lambda, and equals minus the
    book's moment balance (D.6) for m_0 and m_i, i.e. A Omega' - b of (2.3): an identity after
    expansion.  With the printed ad* of (B.12) it is not.  The multiplier is the contact force: the
    linear balance is -lambda, and s0 x lambda is the angular balance, with both written out here."""
    S = d["symbols"]
    assert d["minus_2_3"] == sp.zeros(3, 1)
    assert all(e != 0 for e in d["minus_2_3_printed_ad_star"])
    assert not any(e.has(x) for e in d["lambda_eliminated"] for x in S["lam"])
    # (B.15) with the multiplier of the variational principle: Pi' = ad* Pi + f + (-s0 x lam, lam)
    lam, s0 = S["lam"], d["s0"]
    ang, lin = d["angular_balance"], d["linear_balance"]
    assert sp.expand(d["alpha_lambda"][0] + s0.cross(lam)) == sp.zeros(3, 1)
    on = {l_: -lin[k] for k, l_ in enumerate(lam)}                    # linear balance = -lambda
    assert sp.expand((ang - s0.cross(lam)).subs(on) - d["lambda_eliminated"]) == sp.zeros(3, 1)
    # A is minus the inertia tensor about the contact point of m_0 (with d_k) and m_i
    si = s0 + d["xi"].subs(d["xi_to_zeta"])
    inertia_cp = S["I"] + sum((m_ * ((v.T * v)[0] * sp.eye(3) - v * v.T) for m_, v in
                               ((S["m0"], s0), (S["m"], si))), sp.zeros(3, 3))
    assert sp.expand(d["A"] + inertia_cp) == sp.zeros(3, 3)


def test_fixed_masses_conserve_energy(d):
    """The invariant: with theta_i' = theta_i'' = 0 and F_e = 0, A Omega' = b with Gamma' = Gamma x Omega
    conserves T + U, T = 1/2 Omega . I Omega + 1/2 m_0 |Omega x s0|^2 + 1/2 m_i |Omega x s_i|^2 (rolling:
    each point moves as if rotating about the contact point), U = g (m_0 Gamma . zeta_0 + m_i Gamma .
    zeta_i) (heights above the geometric centre); both written here, not in the library."""
    S = d["symbols"]
    fixed = {S["theta_dot"]: 0, S["theta_ddot"]: 0, **{x: 0 for x in S["Gamma_F"]},
             S["r"]: 1.0, S["g"]: 9.81, S["m0"]: 1.0, S["m"]: 0.4,
             **dict(zip(S["zeta0"], (0.05, -0.02, -0.1))), **dict(zip(S["zeta"][0], (0.3, 0.2, -0.4))),
             **dict(zip(S["I"].diagonal(), (0.4, 0.5, 0.45)))}
    args = list(S["Omega"]) + list(S["Gamma"])
    A = sp.lambdify(args, d["A"].subs(fixed), "numpy")
    b = sp.lambdify(args, d["b"].subs(fixed), "numpy")
    I = np.diag([0.4, 0.5, 0.45])
    z0, zi = np.array([0.05, -0.02, -0.1]), np.array([0.3, 0.2, -0.4])

    def rhs(_, y):
        W, G = y[:3], y[3:]
        return np.concatenate([np.linalg.solve(A(*W, *G), np.ravel(b(*W, *G))), np.cross(G, W)])

    def energy(y):
        W, G = y[:3], y[3:]
        s0, si = G + z0, G + zi
        T = 0.5 * W @ I @ W + 0.5 * 1.0 * np.sum(np.cross(W, s0) ** 2) + 0.5 * 0.4 * np.sum(np.cross(W, si) ** 2)
        return T + 9.81 * (1.0 * G @ z0 + 0.4 * G @ zi), T

    G0 = np.array([0.2, -0.1, 1.0]) / np.linalg.norm([0.2, -0.1, 1.0])
    y0 = np.concatenate([[0.5, -0.3, 0.8], G0])
    sol = solve_ivp(rhs, (0, 3), y0, method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
    assert sol.success
    E = np.array([energy(sol.sol(t)) for t in np.linspace(0, 3, 61)])
    assert np.max(np.abs(E[:, 0] - E[0, 0])) / abs(E[0, 0]) < 1e-9
    assert (E[:, 1].max() - E[:, 1].min()) / abs(E[0, 0]) > 1e-2          # it really moves
