"""Fiori Sec. 2.2-2.7 (seed 002): inertia tensors and the Lagrangian, from the mass distributions.

Symbolic identities are exact; numerical comparisons at random states hold to 1e-12 relative
(rounding only), except the central difference of (39) (1e-8).
"""

import numpy as np
import pytest

from rollingrobots import so3
from rollingrobots.yoke import lagrangian as Lg
from rollingrobots.yoke import results
from rollingrobots.yoke.parameters import AUDIT_PARAMETERS, SEC52, sec52_parameters

P = Lg.YokeParameters(**AUDIT_PARAMETERS)


def test_inertia_identities_hold():
    rep = results.fiori_inertia()
    assert rep.numbers["all_hold"], {k: v for k, v in rep.numbers["checks"].items() if not v}


def test_moment_expansion_equals_quadrature_over_the_bodies(rng):
    for _ in range(5):
        OS = Lg.hat(rng.normal(size=3))
        tY, tP, dY, dP = rng.normal(size=4)
        v = rng.normal(size=3)
        gam = np.array([0.0, 0.0, 1.0])
        U = P.m_P * P.g * gam @ (Lg.rot_x(tY) @ Lg.rot_y(tP) @ P.c_P)
        l = Lg.reduced_lagrangian(P, gam, tY, tP, OS, dY, dP, v)
        assert l + U == pytest.approx(Lg.kinetic_energy_by_quadrature(P, tY, tP, OS, dY, dP, v), rel=1e-12)


def test_closed_form_kinetic_energy_is_positive_definite_in_the_velocities(rng):
    """The closed form K = l + U of the reduced Lagrangian (36) is a quadratic form in the eight velocities
    (v, Omega_S, theta_Y', theta_P'); its Gram matrix, by polarization of the formula (not of the quadrature,
    a sum of positive terms that is positive whatever it sums), has all eigenvalues positive at random
    joint angles: no direction of motion costs no energy."""
    gam = np.array([0.0, 0.0, 1.0])

    def K(tY, tP, z):
        U = P.m_P * P.g * gam @ (Lg.rot_x(tY) @ Lg.rot_y(tP) @ P.c_P)
        return Lg.reduced_lagrangian(P, gam, tY, tP, Lg.hat(z[3:6]), z[6], z[7], z[0:3]) + U

    E = np.eye(8)
    for _ in range(5):
        tY, tP = rng.uniform(-np.pi, np.pi, 2)
        G = np.array([[0.5 * (K(tY, tP, E[i] + E[j]) - K(tY, tP, E[i]) - K(tY, tP, E[j])) if i != j
                       else K(tY, tP, E[i]) for j in range(8)] for i in range(8)])
        assert np.allclose(G, G.T) and np.linalg.eigvalsh(G)[0] > 1e-6 * np.linalg.eigvalsh(G)[-1]


@pytest.mark.parametrize("key,expected", [("(31) as printed", "differs"), ("(31) with m_P, R_Y Omega_P R_Y^T", "agrees"),
                                          ("(34) as printed", "differs"), ("(34) with R_Y Omega_P R_Y^T", "agrees"),
                                          ("(36)", "agrees"), ("(37) as printed", "differs"), ("(38)", "agrees"),
                                          ("(39)", "agrees"), ("(41)", "agrees")])
def test_printed_lagrangians(key, expected):
    rep = results.fiori_lagrangian(fast=True)
    assert rep.numbers["status"][key] == expected, rep.numbers["max_rel_error"][key]


def test_constrained_lagrangian_is_the_reduced_one_on_the_constraint(rng):
    RS = so3.expm_so3(rng.normal(size=3))
    OS = Lg.hat(rng.normal(size=3))
    gam = RS.T @ [0, 0, 1.0]
    tY, tP, dY, dP = rng.normal(size=4)
    lc = Lg.printed_lc_41(P, gam, tY, tP, OS, dY, dP)
    assert lc == pytest.approx(Lg.reduced_lagrangian(P, gam, tY, tP, OS, dY, dP, P.r * OS @ gam), rel=1e-12)


def test_sec52_values_are_the_papers():
    # Fiori Sec. 5.2 as printed: shell r = 0.3 m, m_S = 2 kg; yoke b = 0.2 m, h = 0.5 m, single
    # rods m_b = 2 kg, m_h = 5 kg; pendulum l = 0.2 m, m_P = 1 kg; g = 9.81 m/s^2
    assert SEC52 == dict(m_S=2.0, r=0.3, m_b=2.0, b=0.2, m_h=5.0, h=0.5, m_P=1.0, l=0.2)
    p = sec52_parameters({"g": 1.62})
    assert (p.g, sec52_parameters({}).g, p.m_h) == (1.62, 9.81, 5.0)
    with pytest.raises(ValueError, match=r"unknown parameter\(s\) \['mass'\]; valid: m_S, r,"):
        sec52_parameters({"mass": 1.0})


def test_bad_parameters_name_the_value():
    with pytest.raises(ValueError, match="m_P = -1"):
        Lg.YokeParameters(**{**AUDIT_PARAMETERS, "m_P": -1})
    with pytest.raises(ValueError, match="exceeds the shell radius"):
        Lg.YokeParameters(**{**AUDIT_PARAMETERS, "l": 1.0})


def test_inertia_operator_lemma1_and_appendix_c():
    rep = results.fiori_lemma1(fast=True)
    n = rep.numbers
    assert n["max_rel_error_101"] < 1e-12
    assert n["lemma1_positive_definite_at_all_samples"] and n["max_asymmetry_quadratic_form"] < 1e-12
    assert n["appendix_c_as_printed_max_rel_error"] > 1e-4          # the printed system is wrong ...
    assert n["appendix_c_corrected_max_rel_error"] < 1e-10          # ... and the corrected one inverts J
