"""Symbolic helpers: structure constants, Poisson brackets, Cartan structure equation."""

import itertools

import numpy as np
import sympy as sp

from rollingrobots import symbolic
from rollingrobots.generated import sphero_kinematics as gen
from rollingrobots.sphero import derivation as d


def test_so3_structure_constants_are_levi_civita():
    C = symbolic.so3_structure_constants()
    for a, b, c in itertools.product(range(3), repeat=3):
        assert C[a][b][c] == sp.LeviCivita(a, b, c)


def test_structure_bracket_is_the_cross_product():
    X = sp.Matrix(sp.symbols("x1:4"))
    Y = sp.Matrix(sp.symbols("y1:4"))
    br = symbolic.lie_bracket_from_structure(X, Y, symbolic.so3_structure_constants())
    assert symbolic.is_zero(br - X.cross(Y))


def test_poisson_bracket_canonical_antisymmetric_jacobi():
    q = sp.symbols("q1:3")
    p = sp.symbols("p1:3")
    for i, j in itertools.product(range(2), repeat=2):
        assert symbolic.poisson_bracket(q[i], p[j], q, p) == (1 if i == j else 0)
    F = q[0] ** 2 * p[1] + sp.sin(q[1])
    G = p[0] * p[1] + q[0] * q[1]
    H = sp.cos(q[0]) * p[0] ** 2
    pb = lambda A, B: symbolic.poisson_bracket(A, B, q, p)  # noqa: E731
    assert sp.expand(pb(F, G) + pb(G, F)) == 0
    assert sp.simplify(pb(F, pb(G, H)) + pb(G, pb(H, F)) + pb(H, pb(F, G))) == 0


def test_cartan_curvature_against_finite_differences_of_the_generated_connection(rng):
    """B of the Sphero so(3) connection two ways: the helper (symbolic) and central
    differences of the *generated* connection plus a numerical cross product."""
    A = d.connection_forms()["A_so3"]
    B = symbolic.cartan_curvature(A[:, 0], A[:, 1], d.phi1, d.phi2, symbolic.so3_structure_constants())
    syms = [d.phi1, d.phi2, *d.PARAMETER_ORDER]
    B_num = sp.lambdify(syms, B, "numpy")
    params = np.array([1.0, 0.3, 0.75, 0.8, 1.0, 5.0])
    eps = 1e-5
    for phi in rng.uniform(-20, 20, size=(5, 2)):
        dA_d1 = (gen.connection_so3(phi + [eps, 0], params) - gen.connection_so3(phi - [eps, 0], params)) / (2 * eps)
        dA_d2 = (gen.connection_so3(phi + [0, eps], params) - gen.connection_so3(phi - [0, eps], params)) / (2 * eps)
        A_val = gen.connection_so3(phi, params)
        expected = dA_d1[:, 1] - dA_d2[:, 0] + np.cross(A_val[:, 0], A_val[:, 1])
        np.testing.assert_allclose(np.asarray(B_num(*phi, *params), float).ravel(), expected, atol=1e-8)
