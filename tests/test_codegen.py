"""The code generator: vectorization, dtypes, CSE, no SymPy at run time, and the committed modules are current."""

import ast

import numpy as np
import pytest
import sympy as sp

from rollingrobots import codegen, generate
from rollingrobots.generated import sphero_kinematics as gen


def _compile(fns, doc="test"):
    ns = {}
    exec(codegen.render_module(doc, "tests", fns), ns)
    return ns


@pytest.fixture
def example():
    x, y, a = sp.symbols("x y a")
    M = sp.Matrix([[a * sp.cos(x) * sp.exp(y), sp.cos(x) * sp.exp(y)], [0, a]])
    fn = codegen.Function("f", [codegen.Argument("p", [x, y]), codegen.Argument("a", a)], M, "doc")
    return fn, _compile([fn])["f"]


def test_matches_lambdify_and_broadcasts(example, rng):
    fn, f = example
    ref = codegen.lambdify_reference(fn)
    p = rng.normal(size=(4, 5, 2))
    a = rng.normal(size=(5,))
    out = f(p, a)
    assert out.shape == (4, 5, 2, 2)
    for i in range(4):
        for j in range(5):
            np.testing.assert_allclose(out[i, j], ref(*p[i, j], a[j]), rtol=1e-14)


def test_constant_and_zero_entries_fill_the_batch(example):
    _, f = example
    out = f(np.zeros((3, 2)), 2.0)
    np.testing.assert_array_equal(out[:, 1, 0], 0.0)
    np.testing.assert_array_equal(out[:, 1, 1], 2.0)


def test_complex_inputs_give_complex_outputs(example):
    _, f = example
    h = 1e-30
    out = f(np.array([0.3 + 1j * h, 0.2]), 1.5)
    assert np.iscomplexobj(out)
    # complex step: d/dx of a cos(x) e^y
    np.testing.assert_allclose(out[0, 0].imag / h, -1.5 * np.sin(0.3) * np.exp(0.2), rtol=1e-14)


def test_cse_is_applied(example):
    fn, _ = example
    src = codegen.render_module("t", "tests", [fn])
    # cos(x) * exp(y) appears twice in the expression and once in the code
    assert src.count("numpy.exp") == 1


def test_bad_arguments_are_reported(example):
    _, f = example
    with pytest.raises(ValueError, match=r"p must have shape \(\.\.\., 2\); got shape \(3,\)"):
        f([1.0, 2.0, 3.0], 1.0)
    with pytest.raises(ValueError, match="do not broadcast"):
        f(np.zeros((3, 2)), np.zeros(4))


def test_unbound_symbols_are_refused():
    x, y = sp.symbols("x y")
    with pytest.raises(ValueError, match="not bound by any argument: y"):
        codegen.Function("g", [codegen.Argument("x", x)], x + y, "doc")


def test_generated_modules_import_no_sympy():
    for name in generate.TARGETS:
        tree = ast.parse((generate.GENERATED_DIR / f"{name}.py").read_text())
        imported = {a.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import)
                    for a in node.names}
        imported |= {node.module.split(".")[0] for node in ast.walk(tree)
                     if isinstance(node, ast.ImportFrom) and node.module}
        assert imported <= {"numpy", "rollingrobots"}, imported


def test_docstrings_name_derivation_and_argument_order():
    doc = gen.angular_velocity.__doc__
    assert "Ohsawa (9b)" in doc
    assert "(phi1, phi2)" in doc and "(r, rho, h, w, I_s, J)" in doc
    assert "rollingrobots.sphero.derivation.kinematic_system" in doc


@pytest.mark.parametrize("name", sorted(generate.TARGETS))
def test_committed_generated_module_is_what_the_derivation_produces(name):
    """The proof that what the book runs is what the derivation produces now."""
    committed = (generate.GENERATED_DIR / f"{name}.py").read_text()
    assert committed == generate.render(name), f"run `make generate`: {name}.py is stale"
