"""Putkaradze & Rogers Sec. 3.1 (seed 000): the disk's controlled equations derived by SymPy and generated."""

import numpy as np
import pytest
import sympy as sp

from rollingrobots.ball import disk_control, dynamics
from rollingrobots.ball.disk_tpbvp import DiskProblem
from rollingrobots.ball.parameters import BallParameters

DISK = BallParameters.from_json("pr_disk_two_rails.json")
PROB = DiskProblem(DISK, gamma=(0.3, 0.7), alpha=2.0, beta=0.5, delta=0.1, z_a=0.2, phi_a=0.1)


def _random_y(rng, N=6):
    return np.vstack([rng.uniform(0, 2 * np.pi, (2, N)), rng.normal(size=(2, N)), rng.uniform(-1, 1, (1, N)),
                      rng.normal(size=(1, N)), rng.normal(size=(6, N))])


def test_derivation_is_regular_and_time_is_recorded():
    d = disk_control.derive(2)
    assert d["H_uu"] == sp.diag(*d["symbols"]["gamma"])
    assert d["seconds"] > 0


def test_state_equation_matches_the_uncontrolled_disk(rng):
    """x' = f(x, pi): its phi'' component is kappa of (2.6) evaluated at u = pi (dynamics.disk_phi_ddot)."""
    y = _random_y(rng)
    rhs = PROB.rhs(y, z_d=0.4)
    u = PROB.control(y, z_d=0.4)
    np.testing.assert_allclose(rhs[2:4], u, rtol=1e-13)
    kappa = dynamics.disk_phi_ddot(DISK, y[4], y[5], y[:2].T, y[2:4].T, u.T)
    np.testing.assert_allclose(rhs[5], kappa, rtol=1e-11, atol=1e-13)


def test_control_matches_printed_3_26(rng):
    y = _random_y(rng)
    Z = PROB.rails_at(y[:2].T)
    p = DISK
    phi = y[4]
    m = np.array([p.m0, *p.masses])
    z1 = np.column_stack([np.full(y.shape[1], p.zeta0[0]), Z[0][:, :, 0]])
    z3 = np.column_stack([np.full(y.shape[1], p.zeta0[2]), Z[0][:, :, 1]])
    den = p.d[1] + np.sum(m * ((p.r * np.sin(phi)[:, None] + z1) ** 2 + (p.r * np.cos(phi)[:, None] + z3) ** 2), 1)
    lam = y[6:]
    for i in range(2):
        num = m[i + 1] * ((p.r * np.cos(phi) + Z[0][:, i, 1]) * Z[1][:, i, 0] - (p.r * np.sin(phi) + Z[0][:, i, 0]) * Z[1][:, i, 1])
        pi_printed = -(lam[2 + i] + lam[5] * num / den) / PROB.gamma[i]
        np.testing.assert_allclose(PROB.control(y)[i], pi_printed, rtol=1e-12)


def test_tpbvp_is_the_hamiltonian_system_of_the_regular_hamiltonian(rng):
    """x' = H^_lambda, lambda' = -H^_x, by central differences of the generated H^ (rails re-evaluated)."""
    y = _random_y(rng, 3)
    rhs = PROB.rhs(y, z_d=0.3)
    h = 1e-6
    for k in range(12):
        e = np.zeros((12, 1))
        e[k] = h
        dH = (PROB.regular_hamiltonian(y + e, 0.3) - PROB.regular_hamiltonian(y - e, 0.3)) / (2 * h)
        want = dH if k >= 6 else -dH          # x' = H_lambda (k >= 6 are lambdas), lambda' = -H_x
        target = rhs[k - 6] if k >= 6 else rhs[6 + k]
        np.testing.assert_allclose(target, want, rtol=1e-6, atol=1e-7)


def test_jacobian_by_central_differences(rng):
    y = _random_y(rng, 3)
    J = PROB.jacobian(y, 0.3)
    h = 1e-6
    for k in range(12):
        e = np.zeros((12, 1))
        e[k] = h
        num = (PROB.rhs(y + e, 0.3) - PROB.rhs(y - e, 0.3)) / (2 * h)
        np.testing.assert_allclose(J[:, k, :], num, rtol=1e-6, atol=1e-6)


def test_pi_minimizes_H(rng):
    """H_u = 0 at pi and H_uu = diag(gamma) > 0: H(pi + e) - H(pi) = gamma e^2 / 2."""
    d = disk_control.derive(2)
    s = d["symbols"]
    y = _random_y(rng, 1)[:, 0]
    Z = PROB.rails_at(y[:2][None])
    subs = dict(zip(d["y"], y))
    for i in range(2):
        for k in range(5):
            subs[s["Z"][i][k][0]] = Z[k][0, i, 0]
            subs[s["Z"][i][k][1]] = Z[k][0, i, 1]
    par = [s["r"], s["g"], s["d2"], *s["m"], *s["zeta0"], *s["gamma"], s["alpha"], s["beta"], s["delta"],
           s["z_a"], s["phi_a"], s["Fe1"]]
    subs.update(dict(zip(par, PROB.vector)))
    subs[s["z_d"]] = 0.3
    pi = [float(v) for v in d["pi"].subs(subs)]
    H = sp.lambdify(s["u"], d["H"].subs(subs))
    H0 = H(*pi)
    for i in range(2):
        e = [0.0, 0.0]
        e[i] = 0.01
        assert H(*(np.array(pi) + e)) - H0 == pytest.approx(PROB.gamma[i] * 0.01**2 / 2, rel=1e-6)


def test_bad_problem_is_rejected():
    with pytest.raises(ValueError, match="gamma"):
        DiskProblem(DISK, gamma=(0.3, 0.0))
    with pytest.raises(ValueError, match="n = 2"):
        DiskProblem(BallParameters.from_json("pr_ball_three_rails.json"), gamma=(1, 1))
