"""Regenerate (or check) every generated module: ``python -m rollingrobots.generate [--check]``.

The generated modules are committed (see README, "Generated code"): readers can
open them, the book and the tests import them without running SymPy, and
``--check`` proves they are exactly what the derivations produce now -- it
re-runs every derivation, renders the source and compares it byte for byte.
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import sys
import time
from pathlib import Path

from rollingrobots.codegen import render_casadi_module, render_module

#: generated module name -> derivation module providing ``codegen_functions()``
TARGETS = {
    "sphero_kinematics": "rollingrobots.sphero.derivation",
    "sphero_geometry": "rollingrobots.sphero.curvature",
    "sphero_optimal": "rollingrobots.sphero.optimal",
    "sphero_gait": "rollingrobots.sphero.gait_derivation",
    "disk_control_n2": "rollingrobots.ball.disk_control",
    "ball_control_n3": "rollingrobots.ball.ball_control",
    "yoke_equations": "rollingrobots.yoke.lagrange_dalembert",
    "yoke_euler_poincare": "rollingrobots.yoke.euler_poincare",
    # CasADi expressions (name ends in ``_casadi``: rendered by render_casadi_module from the
    # derivation's ``casadi_functions()``), for the direct transcription of fiori-optimal
    "yoke_casadi": "rollingrobots.yoke.ocp_model",
    # the ball TPBVP's node functions, compiled by rollingrobots.ball.ball_tpbvp
    "ball_control_n3_casadi": "rollingrobots.ball.ball_control",
}

GENERATED_DIR = Path(__file__).resolve().parent / "generated"


def render(name: str) -> str:
    """Source text of generated module ``name`` as the derivation produces it now."""
    if name not in TARGETS:
        raise KeyError(f"unknown generated module {name!r}; valid: {', '.join(TARGETS)}")
    source = TARGETS[name]
    if name.endswith("_casadi"):
        doc, functions = importlib.import_module(source).casadi_functions()
        return render_casadi_module(doc, source, functions)
    doc, functions = importlib.import_module(source).codegen_functions()
    return render_module(doc, source, functions)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rollingrobots.generate", description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed modules instead of writing")
    ap.add_argument("names", nargs="*", help=f"modules to process (default: all of {', '.join(TARGETS)})")
    args = ap.parse_args(argv)
    names = args.names or list(TARGETS)
    unknown = [n for n in names if n not in TARGETS]
    if unknown:
        print(f"unknown generated module(s) {unknown}; valid: {', '.join(TARGETS)}", file=sys.stderr)
        return 2
    stale = 0
    for name in names:
        t0 = time.perf_counter()
        text = render(name)
        path = GENERATED_DIR / f"{name}.py"
        dt = time.perf_counter() - t0
        if args.check:
            old = path.read_text() if path.exists() else ""
            if old != text:
                stale += 1
                diff = difflib.unified_diff(old.splitlines(True), text.splitlines(True),
                                            f"committed/{name}.py", f"derived-now/{name}.py")
                sys.stdout.writelines(diff)
                print(f"STALE: {path} differs from what {TARGETS[name]} derives (run `make generate`)")
            else:
                print(f"ok: {name} matches its derivation ({dt:.1f} s)")
        else:
            path.write_text(text)
            print(f"wrote {path} ({dt:.1f} s)")
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
