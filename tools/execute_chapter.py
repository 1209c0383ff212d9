"""Execute chapters as the book build does, without building the book (a developer's quick loop).

    .venv/bin/python tools/execute_chapter.py book/chapters/NAME.md [...] [--fast]

Each chapter runs in full mode (``ROLLINGROBOTS_FAST=0``, as in ``make html``) unless ``--fast``;
the executed notebook goes where the build leaves it (``book/_build/jupyter_execute/chapters/``),
so ``tests/test_page_layout.py`` and ``tests/test_chapters.py`` check it.  In full mode the stamp
``book/_build/.lib-hash`` is set to the current hash of lib/, data/ and environment.lock (the Makefile's), which lets
``make unit`` use these notebooks as long as lib/, data/ and the chapter's code are unchanged.
A cell error exits 1 naming the cell.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
import time
from pathlib import Path

import jupytext
import nbformat
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "book" / "_build"


def lib_hash() -> str:
    """The Makefile's LIBHASH: sha256 of lib/ and data/ (*.py, *.json, *.npz) in C sort order, then of
    environment.lock (so that notebooks executed in an older environment never pass for current)."""
    files = [p for d in ("lib", "data") for p in (ROOT / d).rglob("*")
             if p.is_file() and p.suffix in {".py", ".json", ".npz"} and "__pycache__" not in p.parts]
    h = hashlib.sha256()
    for p in sorted(files, key=lambda p: str(p.relative_to(ROOT)).encode()) + [ROOT / "environment.lock"]:
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("chapters", nargs="+", type=Path)
    ap.add_argument("--fast", action="store_true", help="coarse grids (ROLLINGROBOTS_FAST=1)")
    args = ap.parse_args(argv)
    os.environ["ROLLINGROBOTS_FAST"] = "1" if args.fast else "0"
    os.environ.setdefault("MPLBACKEND", "Agg")
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")         # as the Makefile sets them for the build's kernels
    status = 0
    for chapter in args.chapters:
        chapter = chapter.resolve()
        nb = jupytext.read(chapter)
        out = BUILD / "jupyter_execute" / chapter.relative_to(ROOT / "book").with_suffix(".ipynb")
        out.parent.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        try:
            NotebookClient(nb, timeout=900, kernel_name="python3",
                           resources={"metadata": {"path": str(chapter.parent)}}).execute()
        except CellExecutionError as exc:
            print(f"{chapter.name}: cell error\n{exc}", file=sys.stderr)
            status = 1
        nbformat.write(nb, out)
        print(f"{chapter.name}: {'fast' if args.fast else 'full'} mode, {time.perf_counter() - t0:.1f} s -> {out}")
    stamp = BUILD / ".lib-hash"
    if not args.fast and status == 0:
        stamp.write_text(lib_hash() + "\n")
    elif stamp.exists():
        # a fast-mode (or failed) notebook must never pass for the build's full-mode one
        stamp.unlink()
    return status


if __name__ == "__main__":
    sys.exit(main())
