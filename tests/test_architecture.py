"""The library's layout, checked from its imports (CONTRIBUTING.md, *Architecture*).

The floors below, first match wins, on the file's path inside ``lib/rollingrobots`` (``*`` matches
across ``/``).  A module imports only its own floor or a lower one; the book (book/chapters) and
tools/ are floor 5 and may import anything.  A package's ``__init__`` counts as the package.
"""

from __future__ import annotations

import ast
import functools
import re
import warnings
from fnmatch import fnmatch
from pathlib import Path
from typing import NamedTuple

ROOT = Path(__file__).resolve().parents[1]
LIB = ROOT / "lib"
PACKAGE = "rollingrobots"

#: floor, its name, the files on it (paths inside the package)
FLOORS = [
    (4, "catalogue and CLI", ["catalogue.py", "cli.py", "__main__.py", "sweep.py", "generate.py"]),
    (3, "results and entries", ["registry.py", "settable.py", "*/entries.py", "*/results.py",
                                "*/*_results.py"]),
    (2, "models", ["sphero/*", "ball/*", "yoke/*", "generated/*"]),
    (1, "shared numerics and infrastructure", ["*"]),
]
#: model packages (the longest match names a module's package); each imports no other one, except
#: these pairs, and every one may import generated/ and floor 1
MODEL_PACKAGES = ["sphero", "ball", "ball.obstacle", "yoke", "generated"]
ALLOWED_BETWEEN_MODELS = {("ball.obstacle", "ball")} | {(p, "generated") for p in MODEL_PACKAGES}
#: the generic glue, which names no model package (neither imports nor strings)
GENERIC = ["registry.py", "settable.py"]
NAMED_MODELS = ["sphero", "ball", "yoke"]
#: no hand-written library file (generated/ is written by ``make generate``) above this many lines
MAX_LINES = 600
HAND_WRITTEN_EXCLUDED = ["generated/*"]


class Edge(NamedTuple):
    src: str
    dst: str
    file: Path
    line: int

    def where(self) -> str:
        return f"{_show(self.file)}:{self.line}"


def _show(path: Path) -> str:
    """A file's path from the repository's root (as given when outside it)."""
    try:
        return str(path.relative_to(ROOT))
    except ValueError:
        return str(path)


# --- reading the imports --------------------------------------------------------------------------

def modules(top: Path, package: str | None) -> dict[str, Path]:
    """Module name -> file: every ``*.py`` under ``top/package`` (a package's ``__init__.py`` named
    as the package), or, with ``package=None``, the top-level ``*.py`` of ``top`` (as tools/ is)."""
    if package is None:
        return {p.stem: p for p in sorted(top.glob("*.py"))}
    out = {}
    for p in sorted((top / package).rglob("*.py")):
        if "__pycache__" in p.parts:
            continue
        parts = list(p.relative_to(top).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = p
    return out


def _parse(path: Path) -> ast.AST:
    # compiling the source warns of its invalid escape sequences: a lint's business, not this check's
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", (SyntaxWarning, DeprecationWarning))
        return ast.parse(path.read_text(), filename=str(path))


def _resolve(name: str, known) -> str | None:
    """The longest known module that ``name`` (dotted) is or lies in, or None (outside)."""
    parts = name.split(".")
    for n in range(len(parts), 0, -1):
        cand = ".".join(parts[:n])
        if cand in known:
            return cand
    return None


def _imported_names(tree: ast.AST, src: str, is_package: bool):
    """(dotted name, line) of every import at any depth: ``import``, ``from`` (each name tried as a
    module first), relative ones resolved, and literal ``import_module("...")``/``__import__``."""
    base = src.split(".") if is_package else src.split(".")[:-1]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                yield a.name, node.lineno, None
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                up = base[:len(base) - (node.level - 1)] if node.level > 1 else base
                mod = ".".join([*up, *([node.module] if node.module else [])])
            else:
                mod = node.module or ""
            for a in node.names:
                yield mod, node.lineno, a.name
        elif isinstance(node, ast.Call) and node.args:
            f = node.func
            fname = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
            arg = node.args[0]
            if (fname in ("import_module", "__import__") and isinstance(arg, ast.Constant)
                    and isinstance(arg.value, str)):
                yield arg.value, node.lineno, None


def import_edges(mods: dict[str, Path]) -> list[Edge]:
    """Every import from one module of ``mods`` to another (self-imports dropped)."""
    edges = []
    for src, path in mods.items():
        tree = _parse(path)
        for name, line, member in _imported_names(tree, src, path.name == "__init__.py"):
            # ``from pkg import sub`` imports the submodule; ``from mod import name`` the module
            full = f"{name}.{member}" if member not in (None, "*") else None
            dst = full if full in mods else _resolve(name, mods)
            if dst is not None and dst != src:
                edges.append(Edge(src, dst, path, line))
    return edges


# --- the rules -------------------------------------------------------------------------------------

def _inside(mod: str, mods: dict[str, Path] | None = None) -> str:
    """The module's file path inside its package, as the tables name it (a package's is its
    ``__init__.py``; without ``mods``, a module is taken for a file)."""
    rest = mod.split(".")[1:]
    if mods is not None and mods[mod].name == "__init__.py":
        return "/".join([*rest, "__init__.py"])
    return "/".join(rest) + ".py" if rest else "__init__.py"


def floor(mod: str, mods: dict[str, Path] | None = None) -> tuple[int, str]:
    """(floor, its name) of a module, from :data:`FLOORS`."""
    path = _inside(mod, mods)
    for n, name, patterns in FLOORS:
        if any(fnmatch(path, pat) for pat in patterns):
            return n, name
    raise AssertionError(f"no floor for {mod}")          # the last pattern is "*"


def model_package(mod: str) -> str | None:
    rest = ".".join(mod.split(".")[1:])
    hits = [p for p in MODEL_PACKAGES if rest == p or rest.startswith(p + ".")]
    return max(hits, key=len) if hits else None


def circles(edges: list[Edge]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted."""
    graph: dict[str, set[str]] = {}
    for e in edges:
        graph.setdefault(e.src, set()).add(e.dst)
        graph.setdefault(e.dst, set())
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def circle_report(edges: list[Edge]) -> list[str]:
    msgs = []
    for comp in circles(edges):
        inner = sorted({(e.src, e.dst, e.where()) for e in edges if e.src in comp and e.dst in comp})
        msgs.append(f"import circle among {', '.join(comp)}:\n" +
                    "\n".join(f"    {s} -> {d}  ({w})" for s, d, w in inner))
    return msgs


def upward_imports(edges: list[Edge], mods) -> list[str]:
    msgs = []
    for e in edges:
        (fs, ns), (fd, nd) = floor(e.src, mods), floor(e.dst, mods)
        if fd > fs:
            msgs.append(f"{e.src} (floor {fs}, {ns}) imports {e.dst} (floor {fd}, {nd})  ({e.where()})")
    return sorted(set(msgs))


def between_models(edges: list[Edge]) -> list[str]:
    msgs = []
    for e in edges:
        ps, pd = model_package(e.src), model_package(e.dst)
        if ps and pd and ps != pd and (ps, pd) not in ALLOWED_BETWEEN_MODELS:
            msgs.append(f"model package {ps} imports model package {pd}: {e.src} -> {e.dst}  "
                        f"({e.where()})")
    return sorted(set(msgs))


def generic_naming_models(top: Path, package: str, edges: list[Edge]) -> list[str]:
    """Imports of, and strings naming, a model package in the generic modules."""
    msgs = []
    named = re.compile(rf"\b{package}\.({'|'.join(NAMED_MODELS)})\b")
    for rel in GENERIC:
        path = top / package / rel
        if not path.is_file():
            continue
        mod = f"{package}.{rel[:-3]}"
        for e in edges:
            if e.src == mod and (model_package(e.dst) or "").split(".")[0] in NAMED_MODELS:
                msgs.append(f"{mod} imports model module {e.dst}  ({e.where()})")
        for node in ast.walk(_parse(path)):
            if isinstance(node, ast.Constant) and isinstance(node.value, str):
                for m in sorted(set(named.findall(node.value))):
                    msgs.append(f"{mod} names model package {package}.{m} in a string  "
                                f"({_show(path)}:{node.lineno})")
    return sorted(set(msgs))


def long_files(mods: dict[str, Path]) -> list[str]:
    msgs = []
    for mod, path in mods.items():
        if any(fnmatch(_inside(mod, mods), pat) for pat in HAND_WRITTEN_EXCLUDED):
            continue
        n = len(path.read_text().splitlines())
        if n > MAX_LINES:
            msgs.append(f"{_show(path)}: {n} lines (over {MAX_LINES})")
    return sorted(msgs)


def check(top: Path = LIB, package: str = PACKAGE) -> dict[str, list[str]]:
    """Every rule's violations, by rule (empty lists when the layout holds)."""
    mods = modules(top, package)
    edges = import_edges(mods)
    return {"circles": circle_report(edges), "upward": upward_imports(edges, mods),
            "between models": between_models(edges),
            "generic names a model": generic_naming_models(top, package, edges),
            "long files": long_files(mods)}


@functools.lru_cache(maxsize=None)
def _library() -> dict[str, list[str]]:
    return check()


def _fail_with(rule: str, msgs: list[str]):
    assert not msgs, f"{len(msgs)} violation(s) of '{rule}':\n" + "\n".join(msgs)


# --- the library -----------------------------------------------------------------------------------

def test_no_import_circle_in_the_library():
    _fail_with("no import circle (lib/rollingrobots)", _library()["circles"])


def test_no_import_circle_in_tools():
    _fail_with("no import circle (tools/*.py)", circle_report(import_edges(modules(ROOT / "tools",
                                                                                       None))))


def test_no_import_runs_up_a_floor():
    _fail_with("a module imports only its own floor or below", _library()["upward"])


def test_no_model_package_imports_another():
    _fail_with("a model package imports no other model package", _library()["between models"])


def test_registry_and_settable_name_no_model_package():
    _fail_with("registry.py and settable.py name no model package",
               _library()["generic names a model"])


def test_no_hand_written_library_file_is_over_600_lines():
    _fail_with(f"no hand-written library file over {MAX_LINES} lines", _library()["long files"])


def test_the_floors_table_places_the_modules_it_names():
    # a guard on the table itself: each floor's named modules land on it
    mods = modules(LIB, PACKAGE)
    expect = {"rollingrobots.so3": 1, "rollingrobots.paths": 1, "rollingrobots": 1,
              "rollingrobots.yoke.lagrangian": 2, "rollingrobots.generated": 2,
              "rollingrobots.yoke.results": 3, "rollingrobots.yoke.optimal_results": 3,
              "rollingrobots.registry": 3, "rollingrobots.settable": 3, "rollingrobots.cli": 4,
              "rollingrobots.__main__": 4}
    assert {m: floor(m, mods)[0] for m in expect} == expect
    assert floor("rollingrobots.ball.obstacle.results")[0] == 3
    assert floor("rollingrobots.ball.obstacle.entries")[0] == 3
    assert floor("rollingrobots.ball.disk_results")[0] == 3
    assert floor("rollingrobots.ball.obstacle.sides")[0] == 2
    assert model_package("rollingrobots.ball.obstacle.sides") == "ball.obstacle"
    assert model_package("rollingrobots.ball.results") == "ball"
    assert model_package("rollingrobots.so3") is None


# --- the checker can fail --------------------------------------------------------------------------

def _write(root: Path, rel: str, text: str):
    p = root / rel
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text)


def test_the_checker_reports_each_kind_of_violation(tmp_path):
    pkg = "rollingrobots"
    for rel in ("__init__.py", "sphero/__init__.py", "yoke/__init__.py", "ball/__init__.py",
                "ball/obstacle/__init__.py"):
        _write(tmp_path / pkg, rel, "")
    # a circle through a function-level import and a literal import_module
    _write(tmp_path / pkg, "so3.py", "def f():\n    from rollingrobots import paths\n")
    _write(tmp_path / pkg, "paths.py",
           "import importlib\nM = importlib.import_module('rollingrobots.so3')\n")
    # upward: a model module imports the results glue (relative import), a shared one the CLI
    _write(tmp_path / pkg, "yoke/optimal.py", "from .results import SEC52\n")
    _write(tmp_path / pkg, "yoke/results.py", "from rollingrobots.yoke import optimal\n")
    _write(tmp_path / pkg, "perturb.py", "import rollingrobots.cli\n")
    _write(tmp_path / pkg, "cli.py", "")
    # between models: sphero imports yoke; ball.obstacle -> ball is allowed, ball -> obstacle not
    _write(tmp_path / pkg, "sphero/model.py", "from rollingrobots.yoke.lagrangian import L\n")
    _write(tmp_path / pkg, "yoke/lagrangian.py", "L = 1\n")
    _write(tmp_path / pkg, "ball/obstacle/sides.py", "from rollingrobots.ball import dynamics\n")
    _write(tmp_path / pkg, "ball/rails.py", "from rollingrobots.ball.obstacle import sides\n")
    # the generic registry names a model in a string
    _write(tmp_path / pkg, "registry.py", "WHERE = 'rollingrobots.sphero.results:fig5'\n")
    # a long hand-written file, and a long generated one (exempt)
    _write(tmp_path / pkg, "ball/dynamics.py", "x = 1\n" * (MAX_LINES + 1))
    _write(tmp_path / pkg, "generated/__init__.py", "")
    _write(tmp_path / pkg, "generated/big.py", "x = 1\n" * (MAX_LINES + 1))

    found = check(tmp_path, pkg)
    text = {k: "\n".join(v) for k, v in found.items()}
    assert any("rollingrobots.paths, rollingrobots.so3" in m for m in found["circles"]), text
    assert "so3.py:2" in text["circles"] and "paths.py:2" in text["circles"]
    assert any("rollingrobots.yoke.optimal, rollingrobots.yoke.results" in m
               for m in found["circles"]), text
    assert ("rollingrobots.yoke.optimal (floor 2, models) imports rollingrobots.yoke.results "
            "(floor 3, results and entries)") in text["upward"]
    assert "rollingrobots.perturb (floor 1" in text["upward"] and "rollingrobots.cli (floor 4" \
        in text["upward"]
    assert len(found["upward"]) == 2, text["upward"]
    assert "model package sphero imports model package yoke" in text["between models"]
    assert "model package ball imports model package ball.obstacle" in text["between models"]
    assert "ball.obstacle imports model package ball:" not in text["between models"]
    assert len(found["between models"]) == 2, text["between models"]
    assert "names model package rollingrobots.sphero in a string" in text["generic names a model"]
    assert "registry.py:1" in text["generic names a model"]
    assert len(found["long files"]) == 1 and "ball/dynamics.py" in text["long files"]
    assert f"{MAX_LINES + 1} lines" in text["long files"]


def test_the_checker_passes_a_clean_package(tmp_path):
    pkg = "rollingrobots"
    _write(tmp_path / pkg, "__init__.py", "")
    _write(tmp_path / pkg, "so3.py", "import numpy\n")
    _write(tmp_path / pkg, "yoke/__init__.py", "")
    _write(tmp_path / pkg, "yoke/model.py", "from rollingrobots import so3\n")
    _write(tmp_path / pkg, "yoke/results.py", "from rollingrobots.yoke import model\n")
    _write(tmp_path / pkg, "cli.py", "from rollingrobots.yoke import results\n")
    _write(tmp_path / pkg, "registry.py", "import importlib\n")
    assert check(tmp_path, pkg) == {k: [] for k in check(tmp_path, pkg)}
