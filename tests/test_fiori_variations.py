"""Fiori Sec. 3 variations (rollingrobots.yoke.variations) and the reduction (70), and Lemma 1 on
(so(3))^3 (rollingrobots.yoke.inertia_operator.quadratic_form_full).

The variation steps are identities of non-commuting symbols or explicit vectors: each returns the
difference of the two sides, which must vanish; a wrong sign in the library's diamond (54) or ad term
makes them non-zero.  The Lemma 1 check shares the moment expansion with the book's Lagrangian
(rollingrobots.yoke.lagrangian), which test_fiori_lagrangian checks against a direct quadrature.
"""

import numpy as np
import sympy as sp

from rollingrobots.yoke import euler_poincare as EP
from rollingrobots.yoke import inertia_operator as IO
from rollingrobots.yoke import variations as V
from rollingrobots.yoke.lagrangian import YokeParameters

P = YokeParameters(m_S=2, r=0.3, m_b=2, b=0.2, m_h=5, h=0.5, m_P=1, l=0.2)


def test_variation_of_omega_48():
    _, d = V.variation_of_omega()
    assert sp.expand(d - (V.Hdot + V.Omega * V.H - V.H * V.Omega)) == 0


def test_variation_of_gamma_51_and_diamond_56():
    assert sp.expand(V.variation_of_gamma() + V.H * V.Gamma) == 0
    assert V.diamond_residual() == 0
    assert V.diamond_vector_residual() == sp.zeros(3, 3)


def test_variation_of_v_63():
    assert V.variation_of_v()[1] == 0


def test_reduction_70_with_free_matrices():
    assert EP.reduction_70_residual("book") == sp.zeros(3, 3)


def test_lemma1_kernel_on_the_whole_space(rng):
    """On (so(3))^3 the form is degenerate exactly along the pendulum's spin about its own axis;
    on so(3) x span{Sigma_Y} x span{Sigma_P} (the coordinates (133)) it is positive definite."""
    for _ in range(5):
        g = rng.normal(size=3)
        g /= np.linalg.norm(g)
        tY, tP = rng.uniform(-np.pi, np.pi, 2)
        G = IO.quadratic_form_full(P, g, tY, tP)
        w, vecs = np.linalg.eigh(G)
        assert abs(w[0]) < 1e-12 * w[-1] and w[1] > 1e-3 * w[-1]
        assert abs(abs(vecs[8, 0]) - 1) < 1e-10                      # the kernel is omega_P = e_z
        sub = G[np.ix_([0, 1, 2, 3, 7], [0, 1, 2, 3, 7])]             # omega_Y = x-axis, omega_P = y-axis
        assert np.linalg.eigvalsh(sub)[0] > 0
        Q = IO.quadratic_form_matrix(IO.blocks(P, g, tY, tP))         # the printed (97)-(99), Lemma 1's J
        np.testing.assert_allclose(sub, Q, rtol=1e-10, atol=1e-12)


def test_reduction_66_70_to_71():
    added, residual = V.reduction_71_residual()
    assert residual == sp.zeros(3, 3)
    assert sp.expand(added) != sp.zeros(3, 3)          # the substitution does change the equation
