"""Write the API reference appendix (``book/api.md``) from the library's modules (``make api-page``).

    .venv/bin/python tools/api_page.py --output book/api.md

Every public module of ``lib/rollingrobots`` (a file or package whose name does not start with
``_``), found on disk, so a module added by anyone appears without an edit here.  Each gets a
section with sphinx-autoapi's ``autoapimodule`` directive (members and undocumented members, no
private ones): the text is the module's and the functions' docstrings, read statically by
autoapi (nothing is imported), with the paper's equation numbers they cite.  The page is
generated at every build, like the status and ledger pages, and not committed.

>>> mods = modules()
>>> "rollingrobots.so3" in mods and "rollingrobots.sphero.extremals" in mods
True
>>> any(m.rsplit(".", 1)[-1].startswith("_") for m in mods)
False
>>> [t for t, pred in PARTS if pred("rollingrobots.ball.obstacle.sides")][0]
"Putkaradze & Rogers: the ball's obstacle problem (rollingrobots.ball.obstacle)"
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LIB = ROOT / "lib" / "rollingrobots"

def _shared(m: str) -> bool:
    return not any(m.startswith(f"rollingrobots.{p}") for p in ("sphero", "ball", "yoke", "generated"))


PARTS = [("Shared core", _shared),
         ("Ohsawa: the Sphero (rollingrobots.sphero)", lambda m: m.startswith("rollingrobots.sphero")),
         # the obstacle package before the rest of rollingrobots.ball, which would take it too
         ("Putkaradze & Rogers: the ball's obstacle problem (rollingrobots.ball.obstacle)",
          lambda m: m == "rollingrobots.ball.obstacle" or m.startswith("rollingrobots.ball.obstacle.")),
         ("Putkaradze & Rogers: the ball and the disk (rollingrobots.ball)", lambda m: m.startswith("rollingrobots.ball")),
         ("Fiori: the yoke-pendulum robot (rollingrobots.yoke)", lambda m: m.startswith("rollingrobots.yoke")),
         ("Generated modules (rollingrobots.generated)", lambda m: m.startswith("rollingrobots.generated"))]


def modules(lib: Path = LIB) -> list[str]:
    """Dotted names of the public modules and packages under ``lib`` (sorted, package first)."""
    out = []
    for p in sorted(lib.rglob("*.py")):
        rel = p.relative_to(lib.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if "__pycache__" in p.parts or any(x.startswith("_") for x in parts) or parts[-1] == "__main__":
            continue
        out.append(".".join(parts))
    return sorted(set(out))


def _summary(module: str, lib: Path = LIB) -> str:
    """The first line of the module's docstring (read with ast, not imported)."""
    rel = Path(*module.split(".")[1:])
    path = lib / rel / "__init__.py" if (lib / rel).is_dir() else (lib / rel).with_suffix(".py")
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    first = " ".join(doc.strip().split("\n\n")[0].split())       # the first paragraph, on one line
    return first.replace("|", "\\|")


def page(mods: list[str]) -> str:
    lines = ["(api-reference)=", "# API reference", "",
             "The library `rollingrobots` documented from its docstrings (sphinx-autoapi, read from the",
             "source without importing it). The docstrings cite the papers' equations by number: "
             "(24) is Ohsawa's,",
             "(3.28) Putkaradze & Rogers', (110) Fiori's, as in the chapters. This page is generated at "
             "every",
             "build from the modules on disk (`tools/api_page.py`).", ""]
    placed = set()
    for title, pred in PARTS:
        group = [m for m in mods if pred(m) and m not in placed]
        if not group:
            continue
        lines += [f"## {title}", ""]
        lines += [f"* {{py:mod}}`{m}`: {_summary(m)}".rstrip(": ") for m in group] + [""]
        for m in group:
            placed.add(m)
            lines += [f"(api-{m.replace('.', '-').replace('_', '-')})=", f"### `{m}`", "",
                      # autodoc-style directives write reStructuredText: inside eval-rst (MyST's rule)
                      "```{eval-rst}", f".. autoapimodule:: {m}", "   :members:", "   :undoc-members:", "```", ""]
    left = [m for m in mods if m not in placed]
    if left:
        raise RuntimeError(f"modules in no part of the API page: {left}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", type=Path, default=ROOT / "book" / "api.md")
    args = ap.parse_args(argv)
    text = page(modules())
    if not args.output.exists() or args.output.read_text() != text:   # unchanged: Sphinx need not re-read
        args.output.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
