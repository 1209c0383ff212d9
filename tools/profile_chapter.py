"""Where a chapter's time goes (``make profile``): each chapter executed as the build executes it,
under :mod:`cProfile`, with its main items written to ``data/benchmarks/profile.json``.

    .venv/bin/python tools/profile_chapter.py book/chapters/NAME.md [...] --label before

The notebook runs in a Jupyter kernel (nbclient, as ``tools/execute_chapter.py``) with one cell
added in front, which starts a profiler, and one at the end, which stops it and writes its
statistics; nothing of the chapter changes, and no executed notebook is written.  Recorded per
chapter and label (``before``/``after`` a change, or any name): the kernel's CPU seconds and wall
seconds, the commit, the load average when it started, and two lists of the profile's main items:

* ``self``: the functions with the largest own time (where the interpreter spent it);
* ``library``: the ``rollingrobots`` functions with the largest cumulative time (which of the
  book's computations it was spent for), leaving out the dispatch that wraps them all (the
  catalogue, the registry, the results entries, the page helpers).

The profiler's overhead makes every number larger than without it (Python-heavy code most):
compare labels measured the same way, and wall times in one run only.  Nothing is asserted.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import pstats
import subprocess
import sys
import tempfile
from pathlib import Path

import jupytext
import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "data" / "benchmarks" / "profile.json"

# the catalogue's dispatch and the page helpers wrap every computation: listed, they would hide
# which computation the time went to
GLUE = {"registry.py", "catalogue.py", "bookutils.py", "results.py", "entries.py"}

START = """import cProfile as _rr_cprofile, time as _rr_time
_rr_cpu0, _rr_wall0 = _rr_time.process_time(), _rr_time.perf_counter()
_rr_profile = _rr_cprofile.Profile()
_rr_profile.enable()"""
STOP = """_rr_profile.disable()
_rr_profile.dump_stats({stats!r})
print({{"cpu": _rr_time.process_time() - _rr_cpu0, "wall": _rr_time.perf_counter() - _rr_wall0}})"""


# Two records compare when the larger of their loads at the start is at most this factor times the
# smaller.  CPU seconds under a load above the number of cores include threads that spin while they
# wait for one, so a pair measured under very different loads shows the load as much as the code.
# A heuristic, not a measured bound: the load at the start is a 1-minute average read once, so only a
# coarse match is asked for.
SIMILAR_LOAD_FACTOR = 1.5


def comparable(before: dict, after: dict, factor: float = SIMILAR_LOAD_FACTOR) -> bool:
    """Whether two records of one chapter were measured at a similar load (``SIMILAR_LOAD_FACTOR``).

    >>> comparable({"load_average_at_start": 16.18}, {"load_average_at_start": 16.87})
    True
    >>> comparable({"load_average_at_start": 4.46}, {"load_average_at_start": 16.87})
    False
    """
    a, b = sorted((before["load_average_at_start"], after["load_average_at_start"]))
    return b <= factor * a


def cpu_ratio(before: dict, after: dict) -> str:
    """``before``'s CPU seconds over ``after``'s (``"1.09x"``) if the two compare, else why not.

    >>> cpu_ratio({"cpu_seconds": 503.4, "load_average_at_start": 4.46},
    ...           {"cpu_seconds": 341.8, "load_average_at_start": 16.87})
    'not comparable: loads 4.46 and 16.87'
    """
    if not comparable(before, after):
        return (f"not comparable: loads {before['load_average_at_start']:.2f} and "
                f"{after['load_average_at_start']:.2f}")
    return f"{before['cpu_seconds'] / after['cpu_seconds']:.2f}x"


def _where(key) -> str:
    """``module-path:line(function)`` shortened to the part under site-packages or lib/."""
    path, line, name = key
    for marker in ("site-packages/", "lib/rollingrobots/", "lib/python3"):
        if marker in path:
            path = path.split(marker, 1)[1]
            break
    return f"{path}:{line}({name})"


def main_items(stats_file: str, top: int) -> dict:
    """The ``self`` and ``library`` lists (see the module's docstring) of a stats file."""
    st = pstats.Stats(stats_file)
    rows = [(key, cc, nc, tt, ct) for key, (cc, nc, tt, ct, _) in st.stats.items()]
    own = sorted(rows, key=lambda r: -r[3])[:top]
    lib = sorted((r for r in rows if "rollingrobots" in r[0][0] and r[0][2] != "<module>"
                  and Path(r[0][0]).name not in GLUE), key=lambda r: -r[4])[:top]
    return {"self": [{"where": _where(r[0]), "calls": r[2], "self_s": round(r[3], 2)} for r in own],
            "library": [{"where": _where(r[0]), "calls": r[2], "cumulative_s": round(r[4], 2)}
                        for r in lib]}


def profile(chapter: Path, top: int, fast: bool, keep: Path | None = None) -> dict:
    nb = jupytext.read(chapter)
    with tempfile.TemporaryDirectory() as tmp:
        stats = str((keep or Path(tmp)) / f"{chapter.stem}.prof")
        nb.cells.insert(0, nbformat.v4.new_code_cell(START))
        nb.cells.append(nbformat.v4.new_code_cell(STOP.format(stats=stats)))
        # one BLAS thread, as the Makefile sets it for the build's kernels (unless set already)
        blas = {v: os.environ.get(v, "1") for v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS",
                                                     "MKL_NUM_THREADS")}
        env = dict(os.environ, ROLLINGROBOTS_FAST="1" if fast else "0",
                   MPLBACKEND="agg", PYTHONPATH=str(ROOT / "lib"), **blas)
        os.environ.update(env)
        load = os.getloadavg()[0]
        NotebookClient(nb, timeout=3600, kernel_name="python3",
                       resources={"metadata": {"path": str(chapter.parent)}}).execute()
        last = nb.cells[-1].outputs[-1]["text"]
        times = eval(last.strip().splitlines()[-1], {})     # the dict the STOP cell printed
        items = main_items(stats, top)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()
    return {"cpu_seconds": round(times["cpu"], 1), "wall_seconds": round(times["wall"], 1),
            "commit": commit, "load_average_at_start": round(load, 2), "fast": fast,
            "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"), **items}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("chapters", nargs="+", type=Path)
    ap.add_argument("--label", default="after", help="the record's name (default: after)")
    ap.add_argument("--top", type=int, default=12, help="items per list (default: 12)")
    ap.add_argument("--fast", action="store_true", help="fast mode (ROLLINGROBOTS_FAST=1)")
    ap.add_argument("--out", type=Path, default=OUT, help=f"JSON file (default: {OUT.relative_to(ROOT)})")
    ap.add_argument("--stats", type=Path, default=None,
                    help="keep each chapter's cProfile statistics as DIR/NAME.prof (pstats reads them)")
    args = ap.parse_args(argv)
    if args.stats is not None:
        args.stats.mkdir(parents=True, exist_ok=True)
    for ch in args.chapters:
        if not ch.is_file():
            ap.error(f"{ch} is not a chapter file (give book/chapters/NAME.md)")
    notebooks = [ch for ch in args.chapters if ch.read_text().startswith("---\njupytext:")]
    for ch in notebooks:
        rec = profile(ch.resolve(), args.top, args.fast, args.stats)
        data = json.loads(args.out.read_text()) if args.out.exists() else {}
        data.setdefault(ch.stem, {})[args.label] = rec
        args.out.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
        print(f"{ch.stem} [{args.label}]: {rec['cpu_seconds']} s CPU, {rec['wall_seconds']} s wall; "
              f"top: {rec['library'][:1]}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
