"""Execute the book's notebooks ahead of Sphinx, several at a time, into the build's jupyter-cache.

    .venv/bin/python tools/execute_book.py [--jobs 2] [--cache book/_build/.jupyter_cache]

``make html`` runs this before ``jupyter-book build``.  The chapters are taken from
``book/_toc.yml`` (every file in it that is a notebook: a MyST-Markdown notebook or an
``.ipynb``), so a chapter added to the table of contents is picked up without a list here.

The cache is the one the book build reads (``execute_notebooks: cache`` in ``_config.yml``): a
notebook is read exactly as myst-nb reads it (its MyST reader, the book's parser options), looked
up by jupyter-cache's own hash (code cells and their metadata, the kernelspec), and executed only
when the cache has no match; its executed copy is then stored, as myst-nb would have stored it.
The Sphinx build that follows finds every notebook in the cache and executes nothing (so the
cache semantics, the incremental rebuild and the Makefile's LIBHASH stamp are unchanged).

Workers: ``--jobs`` processes (default 2, the machine's cores), each running one kernel; the
notebooks are started longest first (the seconds of the last run, from
``book/_build/.execution-seconds.json``, else the committed ``tools/execution_seconds.json``; a
chapter with no record goes first, as it may be long), so that the two workers finish together.

A cell error in any notebook fails the run (exit 1) with the notebook's name and traceback, after
the other notebooks finished; nothing of a failed notebook is cached.

``--write-executed`` (after the Sphinx build) writes every notebook, merged with its cached
outputs, to ``BOOK/_build/jupyter_execute/``, where the tests read the build's executed
notebooks: myst-nb writes there the notebook it read, without outputs when they came from the
cache.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
BUILD = BOOK / "_build"
HINTS = [BUILD / ".execution-seconds.json", Path(__file__).with_name("execution_seconds.json")]


def toc_files(book: Path = BOOK) -> list[Path]:
    """Every source file named in ``_toc.yml`` (``root`` first), in the order of the book."""
    toc = yaml.safe_load((book / "_toc.yml").read_text())
    names: list[str] = [toc["root"]]

    def walk(node):
        if isinstance(node, dict):
            if "file" in node:
                names.append(node["file"])
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)

    walk({k: v for k, v in toc.items() if k != "root"})
    out = []
    for name in names:
        for suffix in ("", ".md", ".ipynb"):
            p = book / f"{name}{suffix}"
            if p.is_file():
                out.append(p)
                break
        else:
            raise FileNotFoundError(f"_toc.yml names {name!r}, but {book}/{name}.md does not exist")
    return out


def _parser_config(book: Path = BOOK):
    """The MdParserConfig of the book (the myst extensions of ``_config.yml``), as myst-nb builds it."""
    from myst_parser.config.main import MdParserConfig

    cfg = yaml.safe_load((book / "_config.yml").read_text()) or {}
    parse = cfg.get("parse", {})
    return MdParserConfig(enable_extensions=set(parse.get("myst_enable_extensions", [])),
                          dmath_double_inline=bool(parse.get("myst_dmath_double_inline", False)))


def read_notebook(path: Path, md_config=None):
    """The notebook myst-nb makes of ``path`` (None if it is a plain Markdown page)."""
    import nbformat
    from myst_nb.core.read import is_myst_markdown_notebook, read_myst_markdown_notebook

    text = path.read_text(encoding="utf8")
    if path.suffix == ".ipynb":
        return nbformat.reads(text, as_version=4)
    if not is_myst_markdown_notebook(text):
        return None
    return read_myst_markdown_notebook(text, config=md_config or _parser_config(), add_source_map=True,
                                       path=str(path))


def _execute(path: str, nb, timeout: int):
    """(executed notebook, seconds, error text or None): myst-nb's own call, run in the notebook's folder."""
    from jupyter_cache.executors.utils import single_nb_execution

    result = single_nb_execution(nb, cwd=str(Path(path).parent), timeout=timeout, allow_errors=False,
                                 meta_override=True)
    return nb, result.time, (result.exc_string if result.err is not None else None)


def _hints(paths: list[Path]) -> dict:
    for p in paths:
        if p.is_file():
            try:
                return json.loads(p.read_text())
            except json.JSONDecodeError:
                continue
    return {}


def write_executed(book: Path, cache, md_config) -> int:
    """Every notebook of the toc, merged with its cached outputs, where myst-nb leaves executed
    notebooks (``_build/jupyter_execute/DOC.ipynb``), for the tests that read them
    (tests/test_chapters.py, tests/test_page_layout.py).  myst-nb itself writes there the notebook
    it read, which lacks the outputs when they came from the cache."""
    import nbformat

    missing = []
    for path in toc_files(book):
        nb = read_notebook(path, md_config)
        if nb is None:
            continue
        try:
            _, merged = cache.merge_match_into_notebook(nb)
        except KeyError:
            missing.append(path.relative_to(book).as_posix())
            continue
        out = book / "_build" / "jupyter_execute" / path.relative_to(book).with_suffix(".ipynb")
        out.parent.mkdir(parents=True, exist_ok=True)
        nbformat.write(merged, out)
    if missing:
        print(f"execute: not in the cache (was the book built?): {', '.join(missing)}", file=sys.stderr)
        return 1
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=int(os.environ.get("BOOK_JOBS", len(os.sched_getaffinity(0)))))
    ap.add_argument("--book", type=Path, default=BOOK, help="the book's folder (default: book/)")
    ap.add_argument("--cache", type=Path, default=None, help="default: BOOK/_build/.jupyter_cache")
    ap.add_argument("--timeout", type=int, default=None, help="seconds per cell (default: _config.yml's)")
    ap.add_argument("--write-executed", action="store_true",
                    help="after the Sphinx build: write every notebook with its cached outputs to "
                         "BOOK/_build/jupyter_execute/ (myst-nb writes a cached notebook there without them)")
    args = ap.parse_args(argv)
    if args.jobs < 1:
        print(f"--jobs = {args.jobs} is out of range (valid range: integer >= 1)", file=sys.stderr)
        return 2
    book = args.book.resolve()
    build = book / "_build"
    cache_dir = args.cache or build / ".jupyter_cache"
    hints = [build / ".execution-seconds.json", HINTS[1]]
    cfg = yaml.safe_load((book / "_config.yml").read_text()) or {}
    timeout = args.timeout or int(cfg.get("execute", {}).get("timeout", 900))

    from jupyter_cache import get_cache
    from jupyter_cache.base import CacheBundleIn

    cache = get_cache(str(cache_dir))
    md_config = _parser_config(book)
    if args.write_executed:
        return write_executed(book, cache, md_config)
    todo = []
    n_notebooks = 0
    for path in toc_files(book):
        nb = read_notebook(path, md_config)
        if nb is None:
            continue
        n_notebooks += 1
        try:
            cache.match_cache_notebook(nb)
        except KeyError:
            todo.append((path, nb))
    rel = {path: path.relative_to(book).with_suffix("").as_posix() for path, _ in todo}
    if not todo:
        print(f"execute: all {n_notebooks} notebooks are cached; nothing to execute")
        return 0
    seconds = _hints(hints)
    todo.sort(key=lambda item: -seconds.get(rel[item[0]], float("inf")))
    jobs = min(args.jobs, len(todo))
    print(f"execute: {len(todo)} of {n_notebooks} notebooks on {jobs} worker(s): "
          + ", ".join(rel[p] for p, _ in todo), flush=True)
    t0 = time.perf_counter()
    failed = []
    # spawn: a fresh interpreter per worker (no forked ZMQ state); each worker runs one kernel at a time
    with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(_execute, str(path), nb, timeout): path for path, nb in todo}
        for fut in as_completed(futures):
            path = futures[fut]
            try:
                nb, secs, err = fut.result()
            except Exception as exc:          # the worker itself failed (not a cell)
                nb, secs, err = None, float("nan"), f"{type(exc).__name__}: {exc}"
            if err is not None:
                failed.append(rel[path])
                print(f"execute: {rel[path]} FAILED\n{err}", file=sys.stderr, flush=True)
                continue
            cache.cache_notebook_bundle(CacheBundleIn(nb, str(path), data={"execution_seconds": secs}),
                                        check_validity=False, overwrite=True)
            seconds[rel[path]] = round(secs, 1)
            print(f"execute: {rel[path]} {secs:.1f} s", flush=True)
    build.mkdir(parents=True, exist_ok=True)
    hints[0].write_text(json.dumps(dict(sorted(seconds.items())), indent=1) + "\n")
    wall = time.perf_counter() - t0
    print(f"execute: {len(todo) - len(failed)} notebooks in {wall:.1f} s wall-clock on {jobs} worker(s)")
    if failed:
        print(f"execute: a cell error in {', '.join(failed)} (traceback above); the build stops",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
