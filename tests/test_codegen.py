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


def test_an_undefined_function_is_refused_when_the_code_is_generated():
    """An undefined function f has no NumPy, math or CasADi translation: generation stops and names it,
    instead of writing a call to a name the generated module does not define, which would fail only when
    the function is called (mutation testing, issue 10 item 7: allowing unknown functions went unseen)."""
    x = sp.symbols("x")
    fn = codegen.Function("g", [codegen.Argument("x", x)], sp.Matrix([sp.Function("f")(x) + 1]), "doc")
    for render in (codegen.render_module, codegen.render_casadi_module):
        with pytest.raises(NotImplementedError, match="Unsupported by .*: f"):
            render("doc", "tests", [fn])


def test_generated_modules_import_no_sympy():
    """Only NumPy, the standard library's math (the scalar backend) and the runtime helpers; CasADi for
    the CasADi modules (`*_casadi`, rendered by render_casadi_module)."""
    for name in generate.TARGETS:
        tree = ast.parse((generate.GENERATED_DIR / f"{name}.py").read_text())
        imported = {a.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import)
                    for a in node.names}
        imported |= {node.module.split(".")[0] for node in ast.walk(tree)
                     if isinstance(node, ast.ImportFrom) and node.module}
        assert imported <= {"math", "numpy", "rollingrobots"} | ({"casadi"} if name.endswith("_casadi") else set()), \
            imported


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


def test_scalar_backend_matches_the_vectorized_one(rng):
    """``<name>_scalar`` (plain Python, ``math``) and the NumPy function give the same numbers."""
    x, y, a = sp.symbols("x y a")
    M = sp.Matrix([[a * sp.cos(x) * sp.exp(y), sp.sqrt(1 + x**2)], [0, a * sp.atan2(y, x)]])
    ns = _compile([codegen.Function("f", [codegen.Argument("p", [x, y]), codegen.Argument("a", a)], M, "doc",
                                    scalar=True)])
    for _ in range(5):
        p, s = rng.normal(size=2), rng.normal()
        np.testing.assert_allclose(ns["f_scalar"](p, s), ns["f"](p, s), rtol=1e-14, atol=0)
    with pytest.raises(ValueError, match=r"p must have shape \(2,\) \(one point\); got shape \(3, 2\)"):
        ns["f_scalar"](np.zeros((3, 2)), 1.0)
    with pytest.raises(TypeError, match="must be real"):
        ns["f_scalar"](np.zeros(2, complex), 1.0)


def test_scalar_backend_of_a_scalar_expression(rng):
    """A scalar expression (output shape ()) has a scalar backend too, giving the NumPy function's number
    (mutation testing, issue 10 item 7: every function with a scalar backend had matrix output)."""
    x, y, a = sp.symbols("x y a")
    ns = _compile([codegen.Function("h", [codegen.Argument("p", [x, y]), codegen.Argument("a", a)],
                                    a * sp.cos(x) * sp.exp(y) + sp.sqrt(1 + x**2), "doc", scalar=True)])
    for _ in range(5):
        p, a_ = rng.normal(size=2), float(rng.normal())
        out = ns["h_scalar"](p, a_)
        assert np.shape(out) == () and out == pytest.approx(float(ns["h"](p, a_)), rel=1e-14)


def test_committed_scalar_backends_match_their_vectorized_functions(rng):
    import importlib
    import inspect

    checked = 0
    for name in generate.TARGETS:
        mod = importlib.import_module(f"rollingrobots.generated.{name}")
        for fname in mod.__all__:
            if not fname.endswith("_scalar"):
                continue
            vec = getattr(mod, fname[: -len("_scalar")])
            n_args = len(inspect.signature(vec).parameters)
            # argument shapes from the docstring's "shape (..., n)" lines (every argument here has one)
            doc_shapes = [line.split("shape (..., ")[1].rstrip(")").split(", ")
                          for line in vec.__doc__.splitlines() if "array_like, shape (..., " in line]
            assert len(doc_shapes) == n_args
            for _ in range(5):
                args = [rng.normal(size=tuple(int(t) for t in s)) for s in doc_shapes]
                np.testing.assert_allclose(getattr(mod, fname)(*args), vec(*args), rtol=1e-12, atol=1e-12)
            checked += 1
    assert checked >= 2


def test_casadi_backend_matches_lambdify(rng):
    """render_casadi_module: the same expressions on CasADi symbols (SX in, SX out) give lambdify's
    numbers, for vector, matrix and scalar arguments and math functions CasADi spells as math does."""
    casadi = pytest.importorskip("casadi")
    x, y, a = sp.symbols("x y a")
    M = sp.Matrix([[a * sp.cos(x) * sp.exp(y), sp.sqrt(1 + x**2)], [sp.Abs(y), a * sp.atan2(y, x) + sp.pi]])
    fn = codegen.Function("f", [codegen.Argument("p", [x, y]), codegen.Argument("a", a)], M, "doc")
    ns = {}
    exec(codegen.render_casadi_module("test", "tests", [fn]), ns)
    P, A = casadi.SX.sym("p", 2), casadi.SX.sym("a")
    F = casadi.Function("F", [P, A], [ns["f"](P, A)])
    ref = codegen.lambdify_reference(fn)
    for _ in range(5):
        p, s = rng.normal(size=2), rng.normal()
        np.testing.assert_allclose(np.array(F(p, s)), ref(*p, s), rtol=1e-14, atol=1e-15)


def test_committed_ball_casadi_module_matches_the_numpy_module(rng):
    """ball_control_n3_casadi and ball_control_n3 render the same derivation (and the same CSE)
    for CasADi and for NumPy: every CasADi function, evaluated by CasADi's virtual machine at a
    random point, gives the NumPy function's numbers at that point to rounding."""
    import inspect

    casadi = pytest.importorskip("casadi")
    from rollingrobots.generated import ball_control_n3 as num
    from rollingrobots.generated import ball_control_n3_casadi as cas

    shapes = {"y": (30,), "params": (21,), "u": (3,), "eta": (3,), "kappa": (3,), "z_d": (2,),
              "V_z": (2,), "V_zz": (3,), **{f"Z{k}": (3, 3) for k in range(5)}}
    assert len(cas.__all__) == 8
    for name in cas.__all__:
        args = list(inspect.signature(getattr(cas, name)).parameters)
        assert args == list(inspect.signature(getattr(num, name)).parameters), name
        vals = [rng.uniform(-1.0, 1.0, shapes[a]) for a in args]
        xs = [casadi.SX.sym(a, int(np.prod(shapes[a]))) for a in args]
        F = casadi.Function(name, xs, [getattr(cas, name)(*xs)])
        got = np.array(F(*(v.ravel() for v in vals)))
        ref = np.asarray(getattr(num, name)(*vals)).reshape(got.shape)
        assert np.abs(ref).max() > 0, name
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13 * np.abs(ref).max(), err_msg=name)


def test_docstring_lists_the_argument_order_and_keeps_the_extra_doc():
    # the generated callables document the order of every argument's entries (PyDy's convention):
    # a caller packs p and R by reading them, so each must be there, with the summary and the note
    x, y = sp.symbols("x y")
    R = sp.Matrix(2, 2, sp.symbols("r11 r12 r21 r22"))
    fn = codegen.Function("f", [codegen.Argument("p", [x, y], "a point"), codegen.Argument("R", R)],
                          R * sp.Matrix([x, y]), "The summary line.", extra_doc="A note on the derivation.")
    doc = _compile([fn])["f"].__doc__
    assert doc.lstrip().startswith("The summary line.")
    assert "(x, y) -- a point" in doc
    assert "[[r11, r12], [r21, r22]]" in doc
    assert "R : array_like, shape (..., 2, 2)" in doc and "ndarray, shape (..., 2)" in doc
    assert doc.rstrip().endswith("A note on the derivation.")


def test_scalar_backend_with_common_subexpressions(rng):
    # repeated subexpressions become CSE temporaries in both backends: the scalar one must define
    # them too (the example above has none)
    x, y = sp.symbols("x y")
    c = sp.sin(x) * sp.exp(y)
    M = sp.Matrix([c**2 + c, sp.cos(c) * c, 1 / (1 + c**2)])
    fn = codegen.Function("g", [codegen.Argument("p", [x, y])], M, "doc", scalar=True)
    src = codegen.render_module("test", "tests", [fn])
    assert "_c0 = " in src.split("def g_scalar")[1]     # the scalar body has a CSE temporary
    ns = _compile([fn])
    for _ in range(5):
        p = rng.normal(size=2)
        np.testing.assert_allclose(ns["g_scalar"](p), ns["g"](p), rtol=1e-14, atol=0)
        np.testing.assert_allclose(ns["g"](p), np.array(M.subs({x: p[0], y: p[1]}), float).ravel(),
                                   rtol=1e-13)
