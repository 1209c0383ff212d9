"""The code generator: named SymPy expressions -> a NumPy module.

A derivation hands over a list of :class:`Function` (name, grouped arguments,
SymPy expression, docstring).  :func:`render_module` writes Python source that

* evaluates all outputs of a function after one joint common-subexpression
  elimination (``sympy.cse``), never after ``simplify``;
* is vectorized over leading axes: an argument declared with symbols of shape
  ``(2,)`` accepts any ``(..., 2)`` array, leading axes broadcast, and the
  result has shape ``broadcast(...) + expr.shape`` -- so a BVP solver can
  evaluate a whole mesh in one call;
* keeps the dtype of its inputs (complex in -> complex out), so generated
  functions can be differentiated by the complex-step method in tests;
* imports only NumPy (and the private ``rollingrobots.generated._runtime``), never SymPy;
* carries a docstring naming its derivation and its argument order.

:func:`render_casadi_module` writes the same expressions (after the same CSE) as functions of
CasADi symbols (``casadi.SX``/``MX`` columns in, a CasADi matrix out): the path by which a direct
transcription gets the book's equations of motion without a hand transcription
(:mod:`rollingrobots.yoke.optimal`); tests/test_codegen.py compares it with the NumPy module.

Example
-------
>>> import sympy as sp
>>> x, y, a = sp.symbols("x y a")
>>> f = Function("scaled_rotation",
...              [Argument("p", [x, y], "a point"), Argument("a", a, "a scale")],
...              sp.Matrix([[a * sp.cos(x), -a * sp.sin(y)]]), "Example.")
>>> namespace = {}
>>> exec(render_module("Example module.", "doctest", [f]), namespace)
>>> namespace["scaled_rotation"]([[0.0, 0.0], [0.0, 1.0]], 2.0).shape
(2, 1, 2)
"""

from __future__ import annotations

import keyword
import textwrap
from dataclasses import dataclass, field

import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.pycode import PythonCodePrinter

__all__ = ["Argument", "Function", "render_module", "render_casadi_module", "lambdify_reference"]


@dataclass
class Argument:
    """One array argument of a generated function.

    ``symbols`` is a single Symbol (a scalar argument, shape ``(...)``), a
    sequence of Symbols (shape ``(..., n)``), or a SymPy Matrix of Symbols
    (shape ``(..., m, n)``).
    """

    name: str
    symbols: object
    doc: str = ""

    def __post_init__(self):
        if not self.name.isidentifier() or keyword.iskeyword(self.name):
            raise ValueError(f"argument name {self.name!r} is not a Python identifier")
        if isinstance(self.symbols, sp.Symbol):
            self.shape: tuple[int, ...] = ()
            self.flat = [self.symbols]
        elif isinstance(self.symbols, sp.MatrixBase):
            self.shape = tuple(self.symbols.shape)
            self.flat = list(self.symbols)
        else:
            self.flat = list(self.symbols)
            self.shape = (len(self.flat),)
        for s in self.flat:
            if not isinstance(s, sp.Symbol):
                raise TypeError(f"argument {self.name}: {s!r} is not a SymPy Symbol")

    def indices(self):
        """(symbol, index tuple) pairs in storage order."""
        if self.shape == ():
            return [(self.flat[0], ())]
        if len(self.shape) == 1:
            return [(s, (i,)) for i, s in enumerate(self.flat)]
        m, n = self.shape
        return [(self.symbols[i, j], (i, j)) for i in range(m) for j in range(n)]


@dataclass
class Function:
    """A named expression to generate: ``name(*args) -> expr``."""

    name: str
    args: list[Argument]
    expr: object
    doc: str
    derivation: str = ""
    extra_doc: str = field(default="")
    #: also render ``<name>_scalar``: one real point, plain Python floats and ``math`` (no NumPy
    #: per-operation overhead; ~10x faster for a single call, for step-by-step integrators)
    scalar: bool = False

    def __post_init__(self):
        if not self.name.isidentifier():
            raise ValueError(f"function name {self.name!r} is not a Python identifier")
        seen = {}
        for arg in self.args:
            for s in arg.flat:
                if s in seen:
                    raise ValueError(f"symbol {s} appears in arguments {seen[s]} and {arg.name}")
                seen[s] = arg.name
        free = self.matrix.free_symbols - set(seen)
        if free:
            names = ", ".join(sorted(str(s) for s in free))
            raise ValueError(f"{self.name}: expression has symbols not bound by any argument: {names}")

    @property
    def matrix(self) -> sp.Matrix:
        return self.expr if isinstance(self.expr, sp.MatrixBase) else sp.Matrix([[self.expr]])

    @property
    def out_shape(self) -> tuple[int, ...]:
        if isinstance(self.expr, sp.MatrixBase):
            m, n = self.expr.shape
            return (m,) if n == 1 else (m, n)
        return ()


class _LocalNames:
    """Printer mixin: symbols print as their local names in the generated function."""

    def __init__(self, names: dict):
        super().__init__({"fully_qualified_modules": True, "inline": True, "allow_unknown_functions": False})
        self._names = names

    def _print_Symbol(self, expr):
        return self._names.get(expr, super()._print_Symbol(expr))


class _Printer(_LocalNames, NumPyPrinter):
    """NumPy printer writing ``numpy.`` calls (the vectorized functions)."""


class _ScalarPrinter(_LocalNames, PythonCodePrinter):
    """Plain-Python printer writing ``math.`` calls (the ``_scalar`` functions)."""


class _CasadiPrinter(_ScalarPrinter):
    """Plain-Python printer writing ``casadi.`` calls: every ``math.f`` becomes ``casadi.f``
    (CasADi names its elementary functions as ``math`` does: sin, cos, sqrt, atan2, pi...)."""

    def _module_format(self, fqn, register=True):
        if fqn.startswith("math."):
            fqn = "casadi." + fqn[len("math."):]
        return super()._module_format(fqn, register)


def _shape_doc(arg: Argument) -> str:
    if arg.shape == ():
        return "array_like, shape (...)"
    return "array_like, shape (..., " + ", ".join(str(s) for s in arg.shape) + ")"


def _order_doc(arg: Argument) -> str:
    if arg.shape == ():
        return str(arg.flat[0])
    if len(arg.shape) == 1:
        return "(" + ", ".join(str(s) for s in arg.flat) + ")"
    rows = ["[" + ", ".join(str(arg.symbols[i, j]) for j in range(arg.shape[1])) + "]" for i in range(arg.shape[0])]
    return "[" + ", ".join(rows) + "]"


def _local_names(fn: Function) -> dict:
    names: dict = {}
    lines: list[str] = []
    for arg in fn.args:
        for s, idx in arg.indices():
            local = s.name if s.name.isidentifier() and not keyword.iskeyword(s.name) else f"_{arg.name}_{'_'.join(map(str, idx))}"
            if local in {a.name for a in fn.args} or local.startswith("_c"):
                local = f"_{arg.name}_{local}"
            names[s] = local
    return names


#: CSE results by the entries they were computed from: a derivation rendered twice in one process
#: (the NumPy module and the CasADi module of the same functions) pays for its CSE once
_cse_done: dict = {}


def _cse(fn: Function):
    # One joint CSE over every output entry: shared subterms (the cos/sin of the
    # wheel angles, the inverse-inertia products...) are computed once.
    entries = tuple(fn.matrix)
    if entries not in _cse_done:
        _cse_done[entries] = sp.cse(list(entries), symbols=sp.numbered_symbols("_c"), optimizations="basic")
    return _cse_done[entries]


def _render_scalar(fn: Function, replacements, reduced) -> str:
    """``<name>_scalar``: the same expressions for one real point in plain Python (``math``)."""
    names = _local_names(fn)
    printer = _ScalarPrinter(names)
    sig = ", ".join(a.name for a in fn.args)
    doc = [f"{fn.name} at one real point, in plain Python floats (``math``); same arguments without batch axes.",
           "", f"Cross-checked against :func:`{fn.name}` by tests/test_codegen.py. Returns an ndarray of shape "
           f"{fn.out_shape!r}."]
    body = [f"def {fn.name}_scalar({sig}):", textwrap.indent('"""' + "\n".join(doc) + '\n"""', "    ")]
    for a in fn.args:
        n = len(a.flat)
        body.append(f"    {a.name} = _runtime.as_floats({a.name}, {a.name!r}, {a.shape!r})")
        targets = [names[s] for s, _ in a.indices()]
        body.append(f"    {', '.join(targets)}{',' if n == 1 else ''} = {a.name}")
    for sym, sub in replacements:
        names[sym] = sym.name
        body.append(f"    {sym.name} = {printer.doprint(sub)}")
    m, n = fn.matrix.shape
    entries = [printer.doprint(e) if e != 0 else "0.0" for e in reduced]
    if fn.out_shape == ():
        body.append(f"    return numpy.array({entries[0]}, dtype=float)")
    elif len(fn.out_shape) == 1:
        body.append("    return numpy.array([" + ", ".join(entries) + "], dtype=float)")
    else:
        rows = ["[" + ", ".join(entries[i * n:(i + 1) * n]) + "]" for i in range(m)]
        body.append("    return numpy.array([" + ", ".join(rows) + "], dtype=float)")
    return "\n".join(body)


def _render_function(fn: Function) -> str:
    names = _local_names(fn)
    printer = _Printer(names)
    mat = fn.matrix
    replacements, reduced = _cse(fn)

    sig = ", ".join(a.name for a in fn.args)
    doc = [fn.doc.strip(), "", "Parameters", "----------"]
    for a in fn.args:
        doc.append(f"{a.name} : {_shape_doc(a)}")
        doc.append(f"    {_order_doc(a)}" + (f" -- {a.doc}" if a.doc else ""))
    doc += ["", "Returns", "-------", "ndarray, shape (..." + "".join(f", {n}" for n in fn.out_shape) + ")"]
    if fn.extra_doc:
        doc += ["", fn.extra_doc.strip()]
    if fn.derivation:
        doc += ["", f"Derivation: ``{fn.derivation}``."]
    body = [f"def {fn.name}({sig}):", textwrap.indent('"""' + "\n".join(doc) + '\n"""', "    ")]
    for a in fn.args:
        body.append(f"    {a.name} = _runtime.as_array({a.name}, {a.name!r}, {a.shape!r})")
    body.append(f"    _dtype = _runtime.result_dtype({sig})")
    body.append(f"    _shape = _runtime.batch_shape({', '.join(f'({a.name}, {len(a.shape)})' for a in fn.args)})")
    for a in fn.args:
        for s, idx in a.indices():
            index = "..., " + ", ".join(map(str, idx)) if idx else "..."
            body.append(f"    {names[s]} = {a.name}[{index}]")
    for sym, sub in replacements:
        names[sym] = sym.name
        body.append(f"    {sym.name} = {printer.doprint(sub)}")
    out_shape = fn.out_shape
    body.append(f"    _out = numpy.zeros(_shape + {out_shape!r}, dtype=_dtype)")
    m, n = mat.shape
    for k, e in enumerate(reduced):
        if e == 0:
            continue
        i, j = divmod(k, n)
        if out_shape == ():
            target = "..."
        elif len(out_shape) == 1:
            target = f"..., {i}"
        else:
            target = f"..., {i}, {j}"
        body.append(f"    _out[{target}] = {printer.doprint(e)}")
    body.append("    return _out")
    text = "\n".join(body)
    if fn.scalar:
        text += "\n\n\n" + _render_scalar(fn, replacements, reduced)
    return text


def render_module(module_doc: str, source: str, functions: list[Function]) -> str:
    """Python source of a module holding ``functions``; ``source`` names the derivation module."""
    names = [f.name for f in functions]
    if len(set(names)) != len(names):
        raise ValueError(f"duplicate function names in {names}")
    names += [f"{f.name}_scalar" for f in functions if f.scalar]
    uses_math = any(f.scalar for f in functions)
    head = [
        "# This file is generated by `python -m rollingrobots.generate` -- do not edit by hand.",
        f"# Derivation: {source}; SymPy {sp.__version__}.",
        "# tests/test_codegen.py (run by `make test`) and `make check-generated` fail if it differs from what the derivation produces now.",
        '"""' + module_doc.strip() + "\n\nFunctions: " + ", ".join(names) + '.\n"""',
        "",
        *(["import math", ""] if uses_math else []),
        "import numpy",
        "",
        "from rollingrobots.generated import _runtime",
        "",
        f"__all__ = {names!r}",
    ]
    parts = ["\n".join(head)] + [_render_function(f) for f in functions]
    return "\n\n\n".join(parts) + "\n"


def _render_casadi(fn: Function) -> str:
    """``<name>``: the expressions of ``fn`` on CasADi columns (one joint CSE, as the NumPy module)."""
    names = _local_names(fn)
    printer = _CasadiPrinter(names)
    replacements, reduced = _cse(fn)
    sig = ", ".join(a.name for a in fn.args)
    doc = [fn.doc.strip(), "", "Parameters (CasADi SX or MX columns, or anything CasADi indexes)", "----------"]
    for a in fn.args:
        size = 1 if a.shape == () else int(sp.prod(a.shape))
        doc.append(f"{a.name} : {size} entr{'y' if size == 1 else 'ies'}, {_order_doc(a)}" + (f" -- {a.doc}" if a.doc else ""))
    doc += ["", f"Returns a CasADi matrix of shape {fn.matrix.shape!r}; cross-checked against the NumPy module "
            "by tests/test_codegen.py."]
    if fn.derivation:
        doc += ["", f"Derivation: ``{fn.derivation}``."]
    body = [f"def {fn.name}({sig}):", textwrap.indent('"""' + "\n".join(doc) + '\n"""', "    ")]
    for a in fn.args:
        for k, (s_, _) in enumerate(a.indices()):
            body.append(f"    {names[s_]} = {a.name}" + ("" if a.shape == () else f"[{k}]"))
    for sym, sub in replacements:
        names[sym] = sym.name
        body.append(f"    {sym.name} = {printer.doprint(sub)}")
    m, n = fn.matrix.shape
    entries = [printer.doprint(e) if e != 0 else "0.0" for e in reduced]
    rows = ["casadi.horzcat(" + ", ".join(entries[i * n:(i + 1) * n]) + ")" for i in range(m)]
    body.append("    return casadi.vertcat(\n        " + ",\n        ".join(rows) + ")")
    return "\n".join(body)


def render_casadi_module(module_doc: str, source: str, functions: list[Function]) -> str:
    """Python source of a module holding ``functions`` as CasADi expressions (``import casadi``, no SymPy)."""
    names = [f.name for f in functions]
    if len(set(names)) != len(names):
        raise ValueError(f"duplicate function names in {names}")
    head = [
        "# This file is generated by `python -m rollingrobots.generate` -- do not edit by hand.",
        f"# Derivation: {source}; SymPy {sp.__version__}.",
        "# tests/test_codegen.py (run by `make test`) and `make check-generated` fail if it differs from what the derivation produces now.",
        '"""' + module_doc.strip() + "\n\nFunctions: " + ", ".join(names) + '.\n"""',
        "",
        "import casadi",
        "",
        f"__all__ = {names!r}",
    ]
    parts = ["\n".join(head)] + [_render_casadi(f) for f in functions]
    return "\n\n\n".join(parts) + "\n"


def lambdify_reference(fn: Function):
    """The same function by plain ``sympy.lambdify`` without CSE (the benchmark baseline).

    Takes the flattened symbols in argument order and returns the expression array.
    """
    syms = [s for a in fn.args for s in a.flat]
    return sp.lambdify(syms, fn.matrix, modules="numpy", cse=False)
