"""Mutation testing of the numerical core and the modules that decide status labels (``make mutation``).

    .venv/bin/python tools/mutation.py direct --sample 20 --seed 1 [--until HH:MM] [MODULE ...]
    .venv/bin/python tools/mutation.py run [MODULE ...]     # mutmut itself; default: every module
    .venv/bin/python tools/mutation.py run --sample 40 --seed 1 [MODULE ...]   # 40 random mutants each
    .venv/bin/python tools/mutation.py report               # write data/benchmarks/mutation.json

Two runners.  ``direct`` (``make mutation``, the default: the one that finishes on the 2-core machine)
activates each sampled mutant as mutmut does and runs only its module's own test file(s)
(``OWN_TESTS``) on it, ``pytest -x``, one mutant at a time, niced, with a timeout of
``TIMEOUT(clean)`` = max(60 s, 5 x the clean run time of that selection; a timed-out mutant counts as
caught, as mutmut counts it, and so does one whose test process dies of a segmentation fault).  Its
score is a lower bound of mutmut's (mutmut may run more tests on a mutant).  ``run`` (``make mutation
RUNNER=mutmut``) runs mutmut itself, whose first step, a traced stats run of the whole test selection,
took over 45 min on the loaded machine.  ``report`` merges
both into counts per module.  ``estimate`` gives the figure for the whole scope from the first
verdicts of one fresh seeded sample (``stratified_estimate``: the modules as strata, weighted by
their mutant populations, with a normal-approximation and a conservative 95 % interval); only such
an estimate carries an interval (re-runs after a test was added are not a sample).

A full run of every module is many CPU hours.  ``--sample N`` runs, per module, a uniform random
sample of N of its mutants (without replacement: the first N of the sorted mutant names shuffled by
``random.Random(f"{seed}:{module}")``, so the same seed draws the same sample and a larger N extends
it); a module with at most N mutants
runs fully.  ``report`` then gives, per module, the killed fraction of the non-equivalent mutants
run (with their current verdicts), and says per module what was run (``"full"`` or ``"sample"`` with its size and seed) and when.  The sample drawn is
recorded in ``build/mutation/samples.json`` (the record of the last sampled run of each module).

``run`` stages the repository as mutmut 3 expects it (the package under ``src/``: mutmut names a
mutant after its file path and strips only a ``src.`` prefix, so ``lib/`` would give mutants named
``lib.rollingrobots...`` that never match the imported ``rollingrobots`` modules) in
``build/mutation/`` and runs ``nice -n 5 mutmut run --max-children 1`` there on the chosen modules.
mutmut is incremental: it keeps its results in ``build/mutation/mutants/`` and re-tests only
functions (and tests) that changed.  The configuration is ``[mutmut]`` in setup.cfg:
the files to mutate, and the unit test files each mutant may run (mutmut runs a mutant only
against the tests that called its function in a recorded run).

``report`` (the counts per module written to ``data/benchmarks/mutation.json``, which the benchmarks
chapter shows) and ``estimate`` (the estimate, with its interval, of a fresh sample's first verdicts)
are in tools/mutation_report.py (its docstring); the paths, the scope (``OWN_TESTS``) and the sample
order that both modules use are in tools/mutation_common.py.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

from mutation_common import (CLEAN, DIRECT, OUT, OWN_TESTS, ROOT, SAMPLES, STAGE, STATUS, TIMEOUT, TIMES,
                             VERDICTS, _carried_kills, _function_of, configured_modules, equivalent_judgments,
                             shuffle_order)
from mutation_report import part_estimate, report


def stage(rev: str | None = None) -> None:
    """build/mutation/{src,tests,data,pyproject.toml,setup.cfg}: the repository with lib/ as src/; from
    the working tree, or with ``rev`` from that commit (``git archive``), so that a sample measures a
    named suite and not whatever is being edited in the checkout.  The commit (or "working tree") is
    recorded in build/mutation/staged.json."""
    import tempfile

    STAGE.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        base = ROOT
        if rev is not None:
            commit = subprocess.run(["git", "rev-parse", "--verify", f"{rev}^{{commit}}"], cwd=ROOT,
                                    capture_output=True, text=True)
            if commit.returncode != 0:
                raise SystemExit(f"error: --rev {rev!r} is not a commit of this repository")
            rev = commit.stdout.strip()
            archive = subprocess.run(["git", "archive", rev, "lib", "tests", "data", "pyproject.toml", "setup.cfg"],
                                     cwd=ROOT, capture_output=True, check=True).stdout
            subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
            base = Path(tmp)
        for name, src in (("src", base / "lib"), ("tests", base / "tests"), ("data", base / "data")):
            shutil.rmtree(STAGE / name, ignore_errors=True)
            shutil.copytree(src, STAGE / name, ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
        shutil.copy2(base / "pyproject.toml", STAGE / "pyproject.toml")     # pytest's settings (markers)
        shutil.copy2(base / "setup.cfg", STAGE / "setup.cfg")               # mutmut's
    when = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    (STAGE / "staged.json").write_text(json.dumps({"commit": rev or "working tree", "when": when}) + "\n")


def stage_for_direct(rev: str | None = None) -> None:
    """Stage, let mutmut write the mutants, and copy the tests and data beside them (mutmut copies them
    into mutants/ only when it runs); the clean-run times of an earlier staging are dropped."""
    stage(rev)
    generate()
    for name in ("tests", "data"):
        shutil.rmtree(STAGE / "mutants" / name, ignore_errors=True)
        shutil.copytree(STAGE / name, STAGE / "mutants" / name, ignore=shutil.ignore_patterns("__pycache__"))
    CLEAN.unlink(missing_ok=True)        # the tests may have changed: measure the clean runs again


def generate() -> None:
    """Let mutmut write its mutants (and their meta files) without running any test: the first
    steps of ``mutmut run``, called directly, so that a sample can be drawn from the full list."""
    code = ("from mutmut.__main__ import create_mutants, store_lines_covered_by_tests\n"
            "from mutmut.configuration import config, get_mutants_dir\n"
            "from mutmut.mutation.trampoline import set_mutant_under_test\n"
            "from mutmut.utils.file_utils import copy_also_copy_files, copy_src_dir, setup_source_paths\n"
            "import os\n"
            "set_mutant_under_test('mutant_generation'); config(); os.makedirs(get_mutants_dir(), exist_ok=True)\n"
            "copy_src_dir(); copy_also_copy_files(); setup_source_paths(); store_lines_covered_by_tests()\n"
            "print(create_mutants(1))\n")
    subprocess.run(["nice", "-n", "5", sys.executable, "-c", code], cwd=STAGE, check=True)


def draw_sample(module: str, names: list[str], n: int, seed: int) -> list[str]:
    """A uniform random sample of ``n`` of ``names`` (all of them if there are at most ``n``),
    reproducible from ``seed`` and the module's name."""
    return sorted(shuffle_order(module, names, seed)[:n])   # the first n of one shuffle: a larger n
    # extends the sample (earlier kills carry over)


def snapshot() -> dict:
    """Merge mutmut's current verdicts into build/mutation/verdicts.json (mutant -> [status, hash of its
    function]).  mutmut forgets the verdicts of every mutant a changed test file covers; a kill stays
    valid while the function is unchanged and tests are only added, so it is carried over (a survivor
    is re-run)."""
    old = json.loads(VERDICTS.read_text()) if VERDICTS.exists() else {}
    for meta in sorted((STAGE / "mutants" / "src").rglob("*.py.meta")) if (STAGE / "mutants").exists() else ():
        data = json.loads(meta.read_text())
        hashes = data.get("hash_by_function_name", {})
        for k, v in data["exit_code_by_key"].items():
            status = STATUS.get(v, "suspicious")
            if status != "not checked":
                old[k] = [status, hashes.get(_function_of(k))]
    VERDICTS.parent.mkdir(parents=True, exist_ok=True)
    VERDICTS.write_text(json.dumps(old, indent=0, sort_keys=True))
    return old


def run(modules: list[str], sample: int | None = None, seed: int = 1, clean_run: bool = True) -> int:
    known = configured_modules()
    wanted = [m if m.startswith("rollingrobots.") else f"rollingrobots.{m}" for m in modules] or known
    unknown = [m for m in wanted if m not in known]
    if unknown:
        print(f"error: {unknown} not in setup.cfg [mutmut] only_mutate; valid: {', '.join(known)}", file=sys.stderr)
        return 2
    snapshot()
    stage()
    env = {**os.environ, "ROLLINGROBOTS_FAST": "1", "MPLBACKEND": "Agg"}
    env.pop("ROLLINGROBOTS_DATA", None)
    mutmut = Path(sys.executable).with_name("mutmut")
    # the mutants of the wanted modules minus those an earlier run killed (function unchanged) and
    # the survivors judged equivalent (re-running them costs every covering test, and cannot kill them)
    carried = _carried_kills()
    equivalent = set(equivalent_judgments())
    if sample is not None and sample < 1:
        print(f"error: --sample {sample} is out of range (valid range: >= 1)", file=sys.stderr)
        return 2
    generate()
    names = []
    samples = json.loads(SAMPLES.read_text()) if SAMPLES.exists() else {}
    when = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    for m in wanted:
        meta = STAGE / "mutants" / "src" / (m.replace(".", "/") + ".py.meta")
        population = list(json.loads(meta.read_text())["exit_code_by_key"]) if meta.exists() else []
        chosen = population if sample is None else draw_sample(m, population, sample, seed)
        if sample is not None:
            samples[m] = {"when": when, "seed": seed, "size": len(chosen), "of": len(population),
                          "names": chosen}
        else:
            samples.pop(m, None)
            samples.setdefault("_full", {})[m] = when
        names += [k for k in chosen if k not in carried and k not in equivalent]
    SAMPLES.write_text(json.dumps(samples, indent=0))
    if not names:
        print("nothing to run: every mutant of these modules is killed")
        return 0
    t0 = time.perf_counter()
    cmd = [str(mutmut)]
    if not clean_run:
        # mutmut's stats collection runs the tests on the unmutated code and stops if one fails; a clean run
        # of the covering tests after it repeats that (most of the selection, tens of minutes here)
        cmd = [sys.executable, "-c", "import sys; from mutmut.runners.harness import PytestRunner; "
               "PytestRunner.run_clean_tests = lambda self, *, tests: 0; "
               "from mutmut.__main__ import cli; sys.argv[0] = 'mutmut'; sys.exit(cli())"]
    rc = subprocess.call(["nice", "-n", "5", *cmd, "run", "--max-children", "1", *names], cwd=STAGE, env=env)
    snapshot()
    print(f"mutmut run on {', '.join(wanted)}: {time.perf_counter() - t0:.0f} s (exit {rc})")
    return rc


def _pytest(tests: list[str], mutant: str, timeout: float | None) -> str:
    env = {**os.environ, "ROLLINGROBOTS_FAST": "1", "MPLBACKEND": "Agg", "PYTHONPATH": "src",
           "MUTANT_UNDER_TEST": mutant}
    env.pop("ROLLINGROBOTS_DATA", None)
    def limit_cpu():                # the timeout is on CPU time: a loaded machine cannot cause one
        import resource

        resource.setrlimit(resource.RLIMIT_CPU, (int(timeout), int(timeout) + 5))

    try:
        rc = subprocess.call(["nice", "-n", "5", sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
                              "-m", "not slow", *tests], cwd=STAGE / "mutants", env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             preexec_fn=limit_cpu if timeout else None,
                             timeout=None if timeout is None else 20 * timeout)   # wall: a last resort
    except subprocess.TimeoutExpired:
        return "timeout"
    # a test process killed by SIGSEGV (-11; mutmut's "segfault", e.g. a CasADi callback handed a wrong
    # name) has failed the run: the mutant is detected, and counts as killed
    return {0: "survived", 1: "killed", -11: "killed", 5: "no tests", -24: "timeout",
            152: "timeout"}.get(rc, "suspicious")


def clean_seconds(tests: list[str]) -> float:
    """The wall time of one clean (no mutant active) run of ``tests`` in build/mutation/mutants, measured
    once per staging; raises if the clean run fails (a mutant could not be told from a broken test)."""
    key = " ".join(tests)
    known = json.loads(CLEAN.read_text()) if CLEAN.exists() else {}
    if key not in known:
        t0 = time.perf_counter()
        status = _pytest(tests, "", None)
        if status != "survived":
            raise RuntimeError(f"the clean run of {key} did not pass ({status}): fix it before mutating")
        known[key] = round(time.perf_counter() - t0, 1)
        CLEAN.write_text(json.dumps(known, indent=0))
        print(f"clean run of {key}: {known[key]} s", flush=True)
    return known[key]


def run_direct(modules: list[str], sample: int, seed: int, out: Path = DIRECT, restage: bool = True,
               until: str | None = None, only: list[str] | None = None, rev: str | None = None,
               cpu_budget: float | None = None) -> int:
    """Run a sample of mutants without mutmut's stats collection (a traced run of the whole test
    selection, which on a loaded machine takes longer than a session): each mutant is activated as
    mutmut does (``MUTANT_UNDER_TEST``) and only the module's own test file(s) (``OWN_TESTS``) are run
    on it, ``pytest -x``, with the timeout ``TIMEOUT`` of the selection's clean run time.  Those are a
    subset of the tests mutmut would run, so a survivor here may be killed by another test file: the
    score is a lower bound of mutmut's.  The modules take turns, each in its seeded sample order
    (``shuffle_order``), so a run stopped early (``until``, a UTC time HH:MM after which no mutant is
    started) leaves every module a uniform random sample of about the same size.  ``only`` re-runs
    the named mutants (e.g. survivors after a test was added).  Results go to build/mutation/direct.json
    (mutant -> status; ``--out direct-2.json`` for a second run alongside), which ``report`` merges
    (every build/mutation/direct*.json) and names."""
    wanted = [m if m.startswith("rollingrobots.") else f"rollingrobots.{m}" for m in modules] or list(OWN_TESTS)
    unknown = [m for m in wanted if m not in OWN_TESTS]
    if unknown:
        print(f"error: no own test file known for {unknown}; valid: {', '.join(OWN_TESTS)}", file=sys.stderr)
        return 2
    if sample < 1:
        print(f"error: --sample {sample} is out of range (valid range: >= 1)", file=sys.stderr)
        return 2
    if restage:                              # not while another direct run is testing in build/mutation/mutants
        stage_for_direct(rev)
    equivalent = set(equivalent_judgments())
    staged = json.loads((STAGE / "staged.json").read_text()) if (STAGE / "staged.json").exists() else {}

    def staged_tests(m: str) -> list[str]:
        # the module's selection as far as the staging has it: a test file added to OWN_TESTS after the
        # staged commit is left out (the staged suite is what is measured; the record names the files)
        return [a for a in OWN_TESTS[m] if not a.startswith("tests/")
                or (STAGE / "mutants" / a.split("::")[0]).exists()]

    done = json.loads(out.read_text()) if out.exists() else {}
    samples = json.loads(SAMPLES.read_text()) if SAMPLES.exists() else {}
    when = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    queues = []
    for m in wanted:
        meta = STAGE / "mutants" / "src" / (m.replace(".", "/") + ".py.meta")
        population = list(json.loads(meta.read_text())["exit_code_by_key"])
        chosen = shuffle_order(m, population, seed)[:sample]
        rec = samples.get(m, {})
        samples[m] = {"when": when if rec.get("seed") != seed or not rec.get("runner", "").startswith("direct")
                      else rec["when"], "seed": seed, "size": len(chosen), "of": len(population),
                      "names": sorted(chosen), "direct_tests": staged_tests(m),
                      "runner": "direct: " + " ".join(staged_tests(m)) + " only (pytest -x), not mutmut's selection",
                      "staged": staged.get("commit", "unknown")}
        if only is not None:
            queues.append([(m, k) for k in chosen if k in only])
        else:
            queues.append([(m, k) for k in chosen if k not in equivalent and done.get(k, {}).get("status") != "killed"])
    SAMPLES.write_text(json.dumps(samples, indent=0))
    todo = [q[i] for i in range(max(map(len, queues), default=0)) for q in queues if i < len(q)]   # turns
    stop = None
    if until:
        hh, mm = map(int, until.split(":"))
        now = datetime.datetime.now(datetime.timezone.utc)
        stop = now.replace(hour=hh, minute=mm, second=0, microsecond=0)
        if stop < now:
            stop += datetime.timedelta(days=1)
    c_start = os.times()
    for i, (m, k) in enumerate(todo):
        if stop and datetime.datetime.now(datetime.timezone.utc) >= stop:
            print(f"stopped at {until} UTC with {len(todo) - i} mutants left", flush=True)
            break
        c_now = os.times()
        used = c_now.children_user + c_now.children_system - c_start.children_user - c_start.children_system
        if cpu_budget is not None and used >= cpu_budget:
            print(f"stopped after {used:.0f} s of CPU (budget {cpu_budget:.0f} s) with {len(todo) - i} mutants left",
                  flush=True)
            break
        tests = staged_tests(m)
        clean = clean_seconds(tests)
        timeout = TIMEOUT(clean)
        samples[m].update(clean_seconds=clean, timeout_seconds=timeout)
        SAMPLES.write_text(json.dumps(samples, indent=0))
        t0, c0 = time.perf_counter(), os.times()
        status = _pytest(tests, k, timeout)
        c1 = os.times()
        done[k] = {"status": status, "tests": tests, "seconds": round(time.perf_counter() - t0),
                   "cpu_seconds": round(c1.children_user + c1.children_system - c0.children_user
                                        - c0.children_system, 1),
                   "timeout_seconds": timeout,
                   "when": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")}
        out.write_text(json.dumps(done, indent=0))
        print(f"[{i + 1}/{len(todo)}] {k}: {status} ({done[k]['seconds']} s)", flush=True)
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="stage and run mutmut on the named modules (default: all configured)")
    r.add_argument("modules", nargs="*")
    r.add_argument("--sample", type=int, default=None, metavar="N",
                   help="run a seeded uniform random sample of N mutants per module (default: all)")
    r.add_argument("--seed", type=int, default=1, help="seed of the sample (default 1)")
    r.add_argument("--no-clean-run", action="store_true",
                   help="skip mutmut's clean run of the covering tests (its stats collection has run them on "
                        "the unmutated code, and stops if one fails; use when lib/ is unchanged since)")
    d = sub.add_parser("direct", help="run a sample of mutants against each module's own test file only "
                                      "(no mutmut stats collection; a lower bound of mutmut's score)")
    d.add_argument("modules", nargs="*")
    d.add_argument("--sample", type=int, required=True, metavar="N", help="mutants per module (its seeded order)")
    d.add_argument("--seed", type=int, default=1)
    d.add_argument("--until", metavar="HH:MM", help="start no mutant after this UTC time (the modules take "
                                                     "turns, so each keeps a uniform sample)")
    d.add_argument("--only", nargs="+", metavar="MUTANT", help="re-run just these mutants of the sample")
    d.add_argument("--cpu-budget", type=float, metavar="SECONDS", help="start no mutant once the test processes "
                   "have used this much CPU time (the clean runs included); a mutant started before runs to its end")
    d.add_argument("--out", default="direct.json", help="results file in build/mutation/ (default direct.json)")
    d.add_argument("--no-stage", action="store_true", help="use the staged mutants as they are (for a second run "
                                                           "alongside one that is testing them)")
    d.add_argument("--rev", metavar="COMMIT", help="stage lib/, tests/ and data/ of this commit (git archive) "
                                                   "instead of the working tree")
    st = sub.add_parser("stage", help="stage and write the mutants for the direct runner (then direct --no-stage), "
                                      "e.g. to check the equivalence judgments against the mutants first")
    st.add_argument("--rev", metavar="COMMIT", help="stage this commit (git archive) instead of the working tree")
    sub.add_parser("report", help=f"write {OUT.relative_to(ROOT)}")
    e = sub.add_parser("estimate", help="the stratified estimate of a seeded sample from a frozen copy of the "
                                        f"direct runner's verdicts, stored under its own key in {OUT.name}")
    e.add_argument("--verdicts", required=True, metavar="FILE",
                   help="a copy of build/mutation/direct.json taken when the sample's first verdicts were in")
    e.add_argument("--seed", type=int, required=True)
    e.add_argument("--sample", type=int, required=True, metavar="N", help="the planned sample size per module")
    e.add_argument("--key", required=True, help="the key to store it under (it must start with estimate_)")
    e.add_argument("--label", required=True, help="what the estimate is of, in a sentence (shown in the book)")
    e.add_argument("--note", default="", help="provenance: when it was run, against which suite")
    args = ap.parse_args(argv)
    if args.cmd == "run":
        t0 = time.perf_counter()
        rc = run(args.modules, args.sample, args.seed, clean_run=not args.no_clean_run)
        if OUT.exists():
            data = json.loads(OUT.read_text())
            data.setdefault("run_seconds", {})[" ".join(args.modules) or "all"] = round(time.perf_counter() - t0)
            OUT.write_text(json.dumps(data, indent=2) + "\n")
        return rc
    if args.cmd == "stage":
        stage_for_direct(args.rev)
        return 0
    if args.cmd == "direct":
        t0, c0 = time.perf_counter(), os.times()
        rc = run_direct(args.modules, args.sample, args.seed, out=STAGE / args.out, restage=not args.no_stage,
                        until=args.until, only=args.only, rev=args.rev, cpu_budget=args.cpu_budget)
        c1 = os.times()
        times = json.loads(TIMES.read_text()) if TIMES.exists() else []
        times.append({"cmd": "direct " + " ".join(argv if argv is not None else sys.argv[2:]),
                      "wall_seconds": round(time.perf_counter() - t0),
                      "cpu_seconds": round(c1.children_user + c1.children_system - c0.children_user
                                           - c0.children_system)})
        TIMES.write_text(json.dumps(times, indent=0))
        return rc
    if args.cmd == "estimate":
        if not args.key.startswith("estimate_") or args.key == "estimate_":
            print(f"error: --key {args.key!r} must start with 'estimate_' (the report keeps such keys)",
                  file=sys.stderr)
            return 2
        verdicts = Path(args.verdicts)
        if not verdicts.is_file():
            print(f"error: --verdicts {verdicts} is not a file", file=sys.stderr)
            return 2
        est = part_estimate(json.loads(verdicts.read_text()), args.seed, args.sample)
        data = json.loads(OUT.read_text()) if OUT.exists() else {}
        data[args.key] = {**est, "label": args.label, "note": args.note, "seed": args.seed,
                          "planned_sample": args.sample, "verdicts": verdicts.name}
        OUT.parent.mkdir(parents=True, exist_ok=True)
        OUT.write_text(json.dumps(data, indent=2) + "\n")
        lo, hi = est["ci95_normal"]
        print(f"{args.key}: {est['killed']} of {est['of']} non-equivalent mutants killed; estimate "
              f"{100 * est['estimate']:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}] (normal approximation)")
        return 0
    snapshot()
    data = report()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(data, indent=2) + "\n")
    for m, r in data["modules"].items():
        frac = r.get("killed_fraction")
        if r.get("checked") and frac is not None:
            print(f"{m:40s} {r.get('what', ''):14s} {r['checked']:4d}/{r['mutants']:4d}  killed {frac:.3f}"
                  f" ({r['killed'] + r['timeout']:4d})  survived {r['survived']:3d}"
                  f"  equivalent {r['equivalent']:3d}  no tests {r['no_tests']:3d}")
        else:
            print(f"{m:40s} not run yet")
    t = data["total"]
    if t["killed_fraction"] is not None:
        print(f"total: {t['killed_fraction']:.3f} of the non-equivalent mutants run killed (a count, current "
              "verdicts; the estimate_* records are the estimates)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
