"""Re-execute every chapter under perturbations of the kind another machine brings; check every key number.

    .venv/bin/python tools/portability.py [--jobs 2] [--configs NAME ...] [--chapters NAME ...]

``make test-portable`` runs this.  Every chapter of ``book/_toc.yml`` is executed in full mode
(``ROLLINGROBOTS_FAST=0``, as the book build does) once per configuration:

``simd-baseline``
    NumPy without its dispatched SIMD loops: ``NPY_DISABLE_CPU_FEATURES`` set to every CPU
    feature group NumPy found on this machine beyond its build baseline (AVX2/FMA3, i.e. ``X86_V3``,
    on an AVX2 machine; ``X86_V4`` and the AVX-512 groups too where present), so reductions and
    elementwise loops round as on a machine without them.
``blas-1-thread``
    One BLAS thread (``OPENBLAS_NUM_THREADS=OMP_NUM_THREADS=MKL_NUM_THREADS=1``) against the
    default (one per core), which changes how OpenBLAS splits and sums its products.
``guess-perturbed``
    ``ROLLINGROBOTS_PERTURB_GUESS=1e-12``: every iterative solve of the library starts from its
    guess moved by 1e-12 relative (:mod:`rollingrobots.perturb`); an ill-posed solve shows at once.
``guess-perturbed-2``
    The same at 3e-12: the same seeded directions three times as far, a second start as near.
    A solve whose landing rounding decides may keep it under one perturbation by chance (the
    ball's cold starts from the masses at rest held under 1e-12 on one side and lost it under
    3e-12); two samples make that chance smaller.

OpenBLAS's kernel choice is left as the machine sets it (``OPENBLAS_CORETYPE`` and
``OPENBLAS_L2_SIZE`` are neither set nor unset): the machine's own setting is one more
configuration the book meets.  The build's own executed notebooks (``book/_build/jupyter_execute``,
when they are current: the check of tests/test_chapters.py) are the ``build`` baseline.

Every key number of every configuration is checked against ``tests/expected/<chapter>.json`` by
tests/test_chapters.py's own checker (imported, not copied).  Each key's values per configuration,
its absolute and relative spread across them (the baseline included) and its bound are written to
``data/benchmarks/portability.json`` (the benchmarks chapter shows them).  The executed notebooks go
to ``build/portability/<config>/`` (never into ``book/_build``).  Exit 1 if a cell fails or a key
number fails its bound in any configuration.

The notebooks run on ``--jobs`` workers (default 2), longest first, through tools/execute_book.py's
own reader and executor (the notebook myst-nb would execute, run as jupyter-cache runs it).
``--configs`` / ``--chapters`` run a subset; their results are merged into an existing output
file (so a long run can be done in parts), the spreads recomputed over all it holds.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import multiprocessing
import os
import platform
import subprocess
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
sys.path.insert(0, str(ROOT / "tools"))

import execute_book  # noqa: E402  (tools/ is not a package)
from execute_chapter import lib_hash  # noqa: E402

OUT = ROOT / "data" / "benchmarks" / "portability.json"
SCRATCH = ROOT / "build" / "portability"
PERTURBATION = "1e-12"
PERTURBATION_2 = "3e-12"
BASELINE = "build"
# never set, never unset: the machine's own choice of OpenBLAS kernels is one of the configurations
MACHINE_VARS = ("OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE")


def _checker():
    """tests/test_chapters.py as a module: its ``_check``, ``_key_numbers``, ``_from_build``."""
    spec = importlib.util.spec_from_file_location("_test_chapters", ROOT / "tests" / "test_chapters.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def simd_groups() -> list[str]:
    """NumPy's dispatched CPU feature groups found on this machine (beyond the build's baseline),
    asked of a fresh interpreter so this process's own NumPy settings play no part."""
    code = ("import json, numpy\n"
            "try:\n    from numpy._core import _multiarray_umath as m\n"
            "except ImportError:\n    from numpy.core import _multiarray_umath as m\n"
            "print(json.dumps([f for f in m.__cpu_dispatch__ if m.__cpu_features__.get(f)]))")
    env = {k: v for k, v in os.environ.items() if k != "NPY_DISABLE_CPU_FEATURES"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout)


def configurations() -> dict:
    """name -> {"env": variables set for that run, "what": one line for the reader}."""
    groups = simd_groups()
    return {
        "simd-baseline": {"env": {"NPY_DISABLE_CPU_FEATURES": " ".join(groups)},
                          "what": "NumPy without its dispatched SIMD loops (" + (", ".join(groups) or
                                  "none found beyond the baseline: same as the default") + " disabled)"},
        "blas-1-thread": {"env": {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"},
                          "what": f"one BLAS thread (default: one per core, {os.cpu_count()} here)"},
        "guess-perturbed": {"env": {"ROLLINGROBOTS_PERTURB_GUESS": PERTURBATION},
                            "what": f"every iterative solve's guess moved by {PERTURBATION} relative (seeded)"},
        "guess-perturbed-2": {"env": {"ROLLINGROBOTS_PERTURB_GUESS": PERTURBATION_2},
                              "what": f"the same seeded directions at {PERTURBATION_2} relative (a second sample)"},
    }


def _run(config: str, env: dict, path: str, nb, timeout: int):
    """Execute one notebook with ``env`` added to this worker's environment (restored afterwards)."""
    saved = dict(os.environ)
    try:
        os.environ.update(env)
        os.environ["ROLLINGROBOTS_FAST"] = "0"
        os.environ.setdefault("MPLBACKEND", "Agg")
        return execute_book._execute(path, nb, timeout)
    finally:
        os.environ.clear()
        os.environ.update(saved)


def _floats(v):
    try:
        a = np.asarray(v, dtype=float).ravel()
    except (TypeError, ValueError):
        return None
    return a if a.size else None


def spread(values: dict) -> dict:
    """Max abs and rel spread of one key's values across configurations (elementwise over arrays);
    a non-numeric key (a label, an exact expression) reports whether all configurations agree."""
    vals = [v for v in values.values() if v is not None]
    arrays = [_floats(v) for v in vals]
    if len(vals) < 2:
        return {"max_abs_spread": None, "max_rel_spread": None}
    if any(a is None for a in arrays) or len({a.size for a in arrays}) != 1:
        same = all(json.dumps(v, sort_keys=True) == json.dumps(vals[0], sort_keys=True) for v in vals)
        return {"max_abs_spread": 0.0 if same else None, "max_rel_spread": 0.0 if same else None,
                "all_equal": same}
    A = np.vstack(arrays)
    if not np.all(np.isfinite(A)):
        same = bool(np.all((A == A[0]) | (np.isnan(A) & np.isnan(A[0]))))
        return {"max_abs_spread": 0.0 if same else None, "max_rel_spread": 0.0 if same else None,
                "all_equal": same}
    d = A.max(axis=0) - A.min(axis=0)
    scale = np.abs(A).max(axis=0)
    rel = np.where(scale > 0, d / np.where(scale > 0, scale, 1.0), 0.0)
    return {"max_abs_spread": float(d.max()), "max_rel_spread": float(rel.max())}


def bound_of(spec: dict) -> dict:
    return {k: spec[k] for k in ("value", "rtol", "atol", "max", "min", "equals") if k in spec}


def check_all(chk, numbers: dict, expected: dict) -> list[str]:
    """The failures of one configuration's key numbers (test_chapters's _check on every expected key)."""
    absent = getattr(chk, "ABSENT", None)
    fails = []
    extra = sorted(set(numbers) - set(expected))
    if extra:
        fails.append(f"keys without an expected value: {extra}")
    for key, spec in expected.items():
        got = numbers.get(key, absent)
        if got is None and absent is None:
            fails.append(f"{key}: absent")
            continue
        try:
            chk._check(key, got, spec)
        except AssertionError as exc:
            # assert_allclose's message starts with a newline: keep every line, named by the key
            text = " ".join(ln.strip() for ln in str(exc).splitlines() if ln.strip())
            fails.append(text[:300] if text.startswith(key) else f"{key}: {text[:300]}")
    return fails


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--configs", nargs="*", default=None, help="a subset of the configurations (default: all)")
    ap.add_argument("--chapters", nargs="*", default=None, help="chapter names, e.g. ohsawa_geometry")
    ap.add_argument("--out", type=Path, default=OUT)
    ap.add_argument("--scratch", type=Path, default=SCRATCH)
    ap.add_argument("--timeout", type=int, default=None, help="seconds per cell (default: _config.yml's)")
    ap.add_argument("--simd-groups", action="store_true",
                    help="print the value of NPY_DISABLE_CPU_FEATURES that simd-baseline sets, and exit")
    ap.add_argument("--merge", type=Path, default=None, metavar="FILE",
                    help="merge the chapters of another run's output FILE (e.g. a re-run of some "
                         "chapters written elsewhere while this file was being written) into --out; "
                         "executes nothing")
    args = ap.parse_args(argv)
    if args.merge is not None:
        return merge(args.merge, args.out)
    if args.simd_groups:
        print(" ".join(simd_groups()))
        return 0
    if args.jobs < 1:
        print(f"--jobs = {args.jobs} is out of range (valid range: integer >= 1)", file=sys.stderr)
        return 2
    for var in MACHINE_VARS:
        print(f"portability: {var} = {os.environ.get(var, '(unset)')} (left as the machine sets it)")
    configs = configurations()
    chosen = args.configs or list(configs)
    unknown = sorted(set(chosen) - set(configs))
    if unknown:
        print(f"--configs {unknown}: unknown (valid: {', '.join(configs)})", file=sys.stderr)
        return 2
    import yaml

    cfg = yaml.safe_load((BOOK / "_config.yml").read_text()) or {}
    timeout = args.timeout or int(cfg.get("execute", {}).get("timeout", 900))
    md_config = execute_book._parser_config(BOOK)
    notebooks = []
    for path in execute_book.toc_files(BOOK):
        nb = execute_book.read_notebook(path, md_config)
        if nb is not None and (args.chapters is None or path.stem in args.chapters):
            notebooks.append((path, nb))
    if args.chapters:
        missing = sorted(set(args.chapters) - {p.stem for p, _ in notebooks})
        if missing:
            print(f"--chapters {missing}: not notebooks of book/_toc.yml", file=sys.stderr)
            return 2
    chk = _checker()
    os.environ["ROLLINGROBOTS_LIBHASH"] = lib_hash()      # lets _from_build accept current build notebooks

    old = json.loads(args.out.read_text()) if args.out.is_file() else {}
    record = {"chapters": old.get("chapters", {}), "configurations": old.get("configurations", {})}
    for name in chosen:
        record["configurations"][name] = configs[name]
    record["configurations"][BASELINE] = {"env": {}, "what": "the book build's own notebooks (default "
                                          "environment), where current; not re-executed here"}
    values: dict = {}          # chapter -> config -> key numbers
    failures: list[str] = []
    for path, _ in notebooks:
        nb, why = chk._from_build(path)
        values.setdefault(path.stem, {})[BASELINE] = chk._key_numbers(nb) if nb is not None else None
        if nb is None:
            print(f"portability: no current build notebook for {path.stem} ({why})")

    seconds = execute_book._hints(execute_book.HINTS)
    tasks = [(name, path, nb) for name in chosen for path, nb in notebooks]
    tasks.sort(key=lambda t: -seconds.get(t[1].relative_to(BOOK).with_suffix("").as_posix(), float("inf")))
    jobs = min(args.jobs, len(tasks))
    print(f"portability: {len(tasks)} runs ({len(notebooks)} chapters x {len(chosen)} configurations: "
          f"{', '.join(chosen)}) on {jobs} worker(s), full mode", flush=True)
    t0 = time.perf_counter()
    done = 0
    with ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(_run, name, configs[name]["env"], str(path), nb, timeout): (name, path)
                   for name, path, nb in tasks}
        for fut in as_completed(futures):
            name, path = futures[fut]
            done += 1
            try:
                nb, secs, err = fut.result()
            except Exception as exc:             # the worker itself failed (not a cell)
                nb, secs, err = None, float("nan"), f"{type(exc).__name__}: {exc}"
            elapsed = time.perf_counter() - t0
            if err is not None:
                failures.append(f"{name} {path.stem}: cell error")
                values[path.stem][name] = None
                print(f"portability: [{done}/{len(tasks)}] {name} {path.stem} CELL ERROR\n{err}",
                      file=sys.stderr, flush=True)
                continue
            out = args.scratch / name / path.relative_to(BOOK).with_suffix(".ipynb")
            out.parent.mkdir(parents=True, exist_ok=True)
            import nbformat

            nbformat.write(nb, out)
            values[path.stem][name] = chk._key_numbers(nb)
            fails = check_all(chk, values[path.stem][name], _expected(path.stem))
            print(f"portability: [{done}/{len(tasks)}] {name} {path.stem} {secs:.0f} s, "
                  f"{'every key holds' if not fails else 'FAILED: ' + '; '.join(fails)} "
                  f"({elapsed / 60:.1f} min elapsed)", flush=True)
            write_record(args, chk, record, values, notebooks, chosen, jobs, t0, failures)

    record = write_record(args, chk, record, values, notebooks, chosen, jobs, t0, failures)
    failures = record["last_run"]["failures"]
    wall = time.perf_counter() - t0
    print(f"portability: {len(tasks)} runs in {wall / 60:.1f} min on {jobs} worker(s); spreads in "
          f"{args.out.relative_to(ROOT) if args.out.is_relative_to(ROOT) else args.out}")
    if failures:
        print("portability: FAILED\n  " + "\n  ".join(failures), file=sys.stderr)
        return 1
    print("portability: every key number holds in every configuration")
    return 0


def _expected(chapter: str) -> dict:
    """tests/expected/<chapter>.json without its ``_about`` (empty for a chapter that claims nothing)."""
    exp_file = ROOT / "tests" / "expected" / f"{chapter}.json"
    if not exp_file.is_file():
        return {}
    return {k: v for k, v in json.loads(exp_file.read_text()).items() if not k.startswith("_")}


def write_record(args, chk, old, values, notebooks, chosen, jobs, t0, run_failures):
    """Check every configuration's key numbers so far, compute the spreads, write ``args.out``;
    called after every finished run, so an interrupted run leaves what it did.  Returns the record
    (its ``last_run.failures``: the cell errors of ``run_failures`` and every failed key)."""
    record = json.loads(json.dumps(old, default=_jsonable))
    failures = list(run_failures)
    for path, _ in notebooks:
        ch = path.stem
        expected = _expected(ch)
        entry = record["chapters"].setdefault(ch, {"keys": {}})
        keys = entry["keys"]
        for name, nums in values[ch].items():
            if nums is None:
                continue
            fails = check_all(chk, nums, expected)
            entry.setdefault("failures", {})[name] = fails
            for f in fails:
                failures.append(f"{name} {ch}: {f}")
            for key in expected:
                k = keys.setdefault(key, {"values": {}})
                k["values"][name] = nums.get(key)
        for key, spec in expected.items():
            k = keys.setdefault(key, {"values": {}})
            k["bound"] = bound_of(spec)
            k.update(spread(k["values"]))
        for name in list(entry.get("failures", {})):
            if not entry["failures"][name]:
                del entry["failures"][name]
        if not entry.get("failures"):
            entry.pop("failures", None)
    wall = time.perf_counter() - t0
    about = ("Each key number of every chapter, re-executed in full mode under the configurations below "
             "(make test-portable, tools/portability.py), with the build's own notebooks as the "
             "baseline 'build'; per key the values per configuration, the max absolute and relative "
             "spread across them (elementwise over arrays; for a label or expression, 0 when all "
             "agree) and the bound of tests/expected/. Written by tools/portability.py; not edited "
             "by hand.")
    record = {"_about": about,
              "machine": {"cpu": _cpu(), "python": platform.python_version(), "numpy": np.__version__,
                          "cores": os.cpu_count(),
                          **{v: os.environ.get(v) for v in MACHINE_VARS}},
              "configurations": dict(sorted(record["configurations"].items())),
              "last_run": {"configurations": chosen, "chapters": [p.stem for p, _ in notebooks],
                           "workers": jobs, "wall_seconds": round(wall, 1),
                           "failures": failures},
              "chapters": dict(sorted(record["chapters"].items()))}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(record, indent=1, default=_jsonable) + "\n")
    return record


def merge(src: Path, out: Path) -> int:
    """Replace the chapters of ``out`` that ``src`` ran by ``src``'s (values, spreads, failures), and
    the failures of its last run for those chapters by ``src``'s; exit 1 if any failure remains."""
    a, b = json.loads(out.read_text()), json.loads(src.read_text())
    chapters = b["last_run"]["chapters"]
    for ch in chapters:
        a["chapters"][ch] = b["chapters"][ch]
    run = a["last_run"]
    run["failures"] = [f for f in run["failures"] if f.split(" ", 2)[1].rstrip(":") not in chapters]
    run["failures"] += b["last_run"]["failures"]
    run.setdefault("merged", []).append({"chapters": chapters, "configurations": b["last_run"]["configurations"],
                                         "wall_seconds": b["last_run"]["wall_seconds"]})
    a["configurations"].update(b["configurations"])
    out.write_text(json.dumps(a, indent=1) + "\n")
    print(f"portability: merged {', '.join(chapters)} from {src} into {out}; "
          f"{len(run['failures'])} failure(s) remain")
    return 1 if run["failures"] else 0


def _jsonable(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON: {type(o).__name__}")


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


if __name__ == "__main__":
    sys.exit(main())
