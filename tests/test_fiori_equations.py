"""Fiori (seed 002): the equations of motion by Lagrange-d'Alembert in local coordinates (the book's
independent route), checked by physical invariants along RKMK4 simulations.

Tolerances: the conservative run (k = 0, tau = 0) conserves E to 1e-10 relative over 2 s with 2000 RKMK4
steps (global error O(h^4) ~ 1e-12 observed); the energy balance
E(T) - E(0) = int (tau . theta' - k_S |Omega_S|^2 - k_Y theta_Y'^2 - k_P theta_P'^2) dt holds to 1e-9.
"""

import numpy as np
import pytest

from rollingrobots import so3
from rollingrobots.yoke import lagrange_dalembert as LD
from rollingrobots.yoke import lagrangian as Lg
from rollingrobots.yoke.simulate import simulate

P = Lg.YokeParameters(m_S=2, r=0.3, m_b=2, b=0.2, m_h=5, h=0.5, m_P=1, l=0.2)   # Sec. 5.2's values


def _simulate(k, tau, T=2.0, n=2000):
    s = simulate(P, so3.expm_so3([0.3, -0.2, 0.1]), 0.2, 0.5, (0.1, -0.3, 0.2), 0.5, -0.4, T=T, n_steps=n, k=k,
                 tau=lambda t: tau)
    Y = np.column_stack([s["theta_Y"], s["theta_P"], s["omega_S"], s["theta_Y_dot"], s["theta_P_dot"],
                         s["q"][:, :2], s["dissipated_minus_work"]])
    return s["t"], s["R_S"], Y, s["energy"]


def test_energy_is_conserved_without_friction_and_torques():
    t, R, Y, E = _simulate((0.0, 0.0, 0.0), (0.0, 0.0))
    assert np.ptp(E) < 1e-10 * np.max(np.abs(E))
    assert np.ptp(Y[:, 2:7]) > 0.1                       # and the robot does move
    assert np.max(np.abs(np.einsum("nij,nkj->nik", R, R) - np.eye(3))) < 1e-12


def test_energy_balance_with_friction_and_motor_torques():
    t, R, Y, E = _simulate((0.08, 0.02, 0.05), (0.5, -0.2))
    dissipated_minus_work = Y[-1, 9]
    assert abs(E[-1] - E[0] + dissipated_minus_work) < 1e-9
    assert abs(E[-1] - E[0]) > 1e-2                     # the balance is not trivially zero


def test_energy_is_the_lagrangians_kinetic_plus_potential(rng):
    """E of the local-coordinate derivation equals K + U of the reduced Lagrangian (36) on the constraint."""
    for _ in range(5):
        R = so3.expm_so3(rng.normal(size=3))
        W, (tY, tP, dY, dP) = rng.normal(size=3), rng.normal(size=4)
        gam = R.T @ [0, 0, 1.0]
        v = P.r * Lg.hat(W) @ gam
        l = Lg.reduced_lagrangian(P, gam, tY, tP, Lg.hat(W), dY, dP, v)
        U = P.m_P * P.g * gam @ (Lg.rot_x(tY) @ Lg.rot_y(tP) @ P.c_P)
        K = l + U
        assert LD.energy(P, R, tY, tP, W, dY, dP) == pytest.approx(K + U, rel=1e-12)


def test_equilibria_4_3():
    """(108): at rest with the pendulum along -e_z (or +e_z) nothing accelerates; tilted, it does."""
    for tP in (0.0, np.pi):
        a = LD.accelerations(P, np.eye(3), 0.0, tP, np.zeros(3), 0.0, 0.0)
        assert np.allclose(a["Omega_S_dot"], 0, atol=1e-12) and abs(a["theta_P_ddot"]) < 1e-12
    a = LD.accelerations(P, np.eye(3), 0.0, np.pi / 4, np.zeros(3), 0.0, 0.0)
    assert abs(a["theta_P_ddot"]) > 1.0


@pytest.mark.parametrize("k,tau", [((0.0, 0.0, 0.0), (0.0, 0.0)), ((0.08, 0.02, 0.05), (0.5, -0.2))])
def test_accelerations_satisfy_the_power_balance_at_a_state(k, tau):
    # dE/dt along the motion that LD.accelerations gives, by a central difference of E (the body
    # frame: R_S' = R_S hat(Omega_S)), equals the power of the torques minus the friction's:
    # tau . theta' - k_S |Omega_S|^2 - k_Y theta_Y'^2 - k_P theta_P'^2 (zero without them)
    R, tY, tP = so3.expm_so3([0.3, -0.2, 0.1]), 0.2, 0.5
    W, dY, dP = np.array([0.1, -0.3, 0.2]), 0.5, -0.4
    acc = LD.accelerations(P, R, tY, tP, W, dY, dP, k=k, tau=tau)
    h = 1e-5

    def E_at(sgn):
        return LD.energy(P, R @ so3.expm_so3(sgn * h * W), tY + sgn * h * dY, tP + sgn * h * dP,
                         W + sgn * h * acc["Omega_S_dot"], dY + sgn * h * acc["theta_Y_ddot"],
                         dP + sgn * h * acc["theta_P_ddot"])

    dEdt = (E_at(1) - E_at(-1)) / (2 * h)
    power = tau[0] * dY + tau[1] * dP - k[0] * W @ W - k[1] * dY**2 - k[2] * dP**2
    assert abs(dEdt - power) < 1e-6
    assert np.linalg.norm(acc["Omega_S_dot"]) > 1e-2             # the state does accelerate
