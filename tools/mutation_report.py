"""The record of ``make mutation``: counts per module, and the estimates of frozen first verdicts of fresh
samples (``tools/mutation.py report`` / ``estimate``; the runners are in tools/mutation.py, whose
docstring says what is run and how).

``report`` counts, per module, the mutants killed, survived, without tests and timed out, removes
the survivors judged equivalent in ``tools/mutation_equivalent.json`` (each with its reason) from
the denominator, and writes the counts with what was run (and what was not) to
``data/benchmarks/mutation.json``, which the benchmarks chapter shows.  They are current verdicts:
a survivor given a test and re-run counts as killed, so they are counts, with no interval.  ``estimate`` computes the
stratified estimate of a seeded sample from a frozen copy of the direct runner's verdicts (the first
verdict of each mutant, before any test was added for its survivors: the unbiased estimate of the
suite that was run) and stores it under a key of its own, which ``report`` keeps.
"""

from __future__ import annotations

import datetime
import json
from collections import Counter

from mutation_common import (CLEAN, OUT, OWN_TESTS, SAMPLES, STAGE, STATUS, TIMEOUT, _carried, _module_of,
                             configured_modules, equivalent_judgments, run_prefix, shuffle_order)


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact binomial confidence interval of a proportion k / n (Clopper & Pearson 1934)."""
    from scipy.stats import beta

    if n == 0:
        return (0.0, 1.0)
    a = (1 - level) / 2
    lo = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a, k + 1, n - k))
    return lo, hi


def stratified_estimate(strata: list[tuple[int, int, int, bool]], level: float = 0.95) -> dict:
    """The killed fraction of the whole scope estimated from per-module runs (stratified sampling, the
    strata being the modules): ``strata`` holds, per module, (population N_h, killed k_h, non-equivalent
    mutants run m_h, exact) with ``exact`` for a module run fully.  The estimate is sum_h W_h k_h / m_h
    with the weights W_h = N_h / sum N (each module's mutant population).  Two 95 % intervals:

    - ``ci95_normal``: the normal approximation of the stratified estimator, its variance
      sum_h W_h^2 p~_h (1 - p~_h) / (m_h + 4) (1 - m_h / N_h) with the Agresti--Coull adjusted
      p~_h = (k_h + 2) / (m_h + 4) (a module whose sample killed every mutant still contributes
      variance), clipped to [0, 1];
    - ``ci95_conservative``: sum_h W_h [lo_h, hi_h] with each sampled module's Clopper--Pearson interval
      at level 1 - 0.05 / H (H sampled modules): by Bonferroni's inequality it holds with probability
      at least 95 %, whatever the dependence (wide: it assumes every module at its worst at once).

    >>> r = stratified_estimate([(100, 10, 10, False), (300, 270, 300, True)])
    >>> round(r["estimate"], 4)        # 0.25 * 1.0 + 0.75 * 0.9
    0.925
    >>> [round(x, 4) for x in r["ci95_conservative"]]   # 0.25 * 0.025 ** (1 / 10) + 0.675 (k = n)
    [0.8479, 0.925]
    """
    from scipy.stats import norm

    total = sum(n for n, _, m, _ in strata if m)
    sampled = [x for x in strata if x[2] and not x[3]]
    z = float(norm.ppf(0.5 + level / 2))
    est = var = lo_c = hi_c = 0.0
    for n, k, m, exact in strata:
        if not m:
            continue
        w = n / total
        est += w * k / m
        if exact:
            lo_c += w * k / m
            hi_c += w * k / m
            continue
        pt = (k + 2) / (m + 4)
        var += w * w * pt * (1 - pt) / (m + 4) * max(0.0, 1 - m / n)
        lo, hi = clopper_pearson(k, m, 1 - (1 - level) / len(sampled))
        lo_c += w * lo
        hi_c += w * hi
    sd = var ** 0.5
    return {"estimate": est, "ci95_normal": [max(0.0, est - z * sd), min(1.0, est + z * sd)],
            "ci95_conservative": [lo_c, min(1.0, hi_c)], "weights": "mutant population of each module"}


def _results() -> dict[str, dict[str, str]]:
    """module -> {mutant name: status}: mutmut's meta files, with the kills carried over (see snapshot)."""
    # a survivor not re-run since tests were added still counts as a survivor (conservative)
    carried = _carried(("killed", "timeout", "survived", "suspicious", "no tests"))
    direct = {k: v["status"] for f in sorted(STAGE.glob("direct*.json")) for k, v in json.loads(f.read_text()).items()}
    out: dict[str, dict[str, str]] = {}
    for meta in sorted((STAGE / "mutants" / "src").rglob("*.py.meta")):
        data = json.loads(meta.read_text())
        out[_module_of(meta)] = {k: (carried.get(k, direct.get(k, "not checked"))
                                     if STATUS.get(v, "suspicious") == "not checked" else STATUS.get(v, "suspicious"))
                                 for k, v in data["exit_code_by_key"].items()}
    return out


def _module_record(statuses: dict, population: dict, rec: dict | None, equivalent: dict, full_when,
                   prefix_note: str | None) -> dict:
    """The counts and killed fraction of one module's run (full, or the sample ``statuses``)."""
    counts = Counter(statuses.values())
    checked = {k: s for k, s in statuses.items() if s != "not checked"}
    eq = sorted(k for k, s in checked.items() if s == "survived" and k in equivalent)
    # judged equivalent by analysis and not run (each would cost every covering test)
    eq_not_run = sorted(k for k, s in statuses.items() if s == "not checked" and k in equivalent)
    survivors = sorted(k for k, s in checked.items() if s in ("survived", "suspicious") and k not in equivalent)
    no_tests = sorted(k for k, s in checked.items() if s == "no tests")
    killed = counts["killed"] + counts["timeout"]      # a mutant that hangs the tests is caught
    non_equivalent = killed + len(survivors) + len(no_tests)
    complete = len(checked) + len(eq_not_run) == len(statuses)
    sampled = bool(rec and rec["size"] < len(population))
    if sampled:
        what, when = ("sample" if complete else "partial sample"), rec["when"]
    else:
        what, when = ("full" if complete else "partial"), (rec or {}).get("when") or full_when
    out = {
        "run": complete, "what": what, "when": when,
        "runner": (rec or {}).get("runner", "mutmut run (the tests of the [mutmut] selection that call the function)"),
        "sample_size": len(statuses) if what.endswith("sample") else None,
        "seed": rec["seed"] if what.endswith("sample") else None,
        "mutants": len(population),
        "checked": len(checked), "equivalent_not_run": len(eq_not_run),
        "killed": counts["killed"], "timeout": counts["timeout"], "survived": len(survivors),
        "equivalent": len(eq), "no_tests": len(no_tests),
        # the killed fraction of what was run, with the current verdicts: a count, not an estimate (a
        # survivor given a test and re-run counts as killed), so no interval; estimates are the estimate_*
        # records of frozen first verdicts of a fresh sample
        "killed_fraction": killed / non_equivalent if non_equivalent else None,
        "survivors": survivors,
        "no_tests_mutants": no_tests,
        "equivalent_mutants": {k: equivalent[k] for k in eq + eq_not_run},
        "equivalent_not_run_mutants": eq_not_run,
    }
    if rec and rec.get("direct_tests"):
        # the clean run of the selection as measured for this staging (a run that tested no mutant of the
        # module, e.g. --only of another, does not carry it in the sample record)
        clean = (json.loads(CLEAN.read_text()) if CLEAN.exists() else {}).get(" ".join(rec["direct_tests"]),
                                                                            rec.get("clean_seconds"))
        out.update(tests=rec["direct_tests"], clean_seconds=clean,
                   timeout_seconds=TIMEOUT(clean) if clean is not None else None)
    if prefix_note:
        out["sample_note"] = prefix_note
    return out


def report() -> dict:
    """Per module: what was run (``"full"``, ``"sample"`` or a non-random ``"partial"`` remainder of an
    interrupted run), the counts, and the killed fraction of the non-equivalent mutants run (a count of
    current verdicts: no interval).  A mutant no unit test of the selection calls ('no tests') is not
    killed: it counts in the denominator."""
    equivalent = equivalent_judgments()
    results = _results()
    samples = json.loads(SAMPLES.read_text()) if SAMPLES.exists() else {}
    full_when = samples.get("_full", {})
    previous = json.loads(OUT.read_text()) if OUT.exists() else {}
    modules = {}
    for module in configured_modules():
        population = results.get(module, {})
        rec = samples.get(module)
        rec_direct = bool(rec and rec.get("runner", "").startswith("direct"))
        prefix_note = None
        if rec_direct and rec["size"] < len(population):
            order = shuffle_order(module, list(population), rec["seed"])[:rec["size"]]
            run = run_prefix(order, lambda k: population.get(k, "not checked") != "not checked" or k in equivalent)
            statuses = {k: population[k] for k in run}
            if (n := len(run)) < rec["size"]:
                prefix_note = f"{n} of the planned {rec['size']} run"
        elif rec and rec["size"] < len(population):
            statuses = {k: population.get(k, "not checked") for k in rec["names"]}
        else:
            statuses = population
        checked = {k: s for k, s in statuses.items() if s != "not checked"}
        before = previous.get("modules", {}).get(module, {})
        if before.get("carried_from") and before.get("run"):
            # a full run of an earlier session, kept with its provenance (never re-labelled as this run's);
            # a sample of this session is shown beside it
            import re

            stamp = re.search(r"\d{4}-\d{2}-\d{2}T\d{2}:\d{2}", before["carried_from"])
            modules[module] = {**{k: v for k, v in before.items() if k != "direct_sample"},
                               "what": "full (carried)",
                               "when": before.get("when") or (stamp.group(0) if stamp else None)}
            if checked:
                modules[module]["direct_sample"] = _module_record(statuses, population, rec, equivalent,
                                                                  full_when.get(module), prefix_note)
            continue
        if not checked:
            modules[module] = {"run": False, "mutants": len(population)}
            continue
        modules[module] = _module_record(statuses, population, rec, equivalent, full_when.get(module), prefix_note)
    direct_runs = {k: v for f in sorted(STAGE.glob("direct*.json")) for k, v in json.loads(f.read_text()).items()}
    clean = json.loads(CLEAN.read_text()) if CLEAN.exists() else {}
    direct_time = {"wall_seconds": sum(v.get("seconds", 0) for v in direct_runs.values()) + round(sum(clean.values())),
                   "cpu_seconds": round(sum(v.get("cpu_seconds", 0) for v in direct_runs.values())),
                   "mutant_runs": len(direct_runs), "clean_runs_seconds": round(sum(clean.values())),
                   "note": "the last verdict's run of each mutant (re-runs after a test was added replace earlier "
                           "ones) plus the clean runs of the current staging; CPU time only where recorded"}
    run_modules = [m for m, r in modules.items() if r.get("checked")]
    tot = {k: sum(modules[m].get(k, 0) for m in run_modules) for k in ("killed", "timeout", "survived", "equivalent",
                                                                         "no_tests", "checked")}
    caught = tot["killed"] + tot["timeout"]
    denom = caught + tot["survived"] + tot["no_tests"]
    out = {
        "when": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "tool": f"mutmut {_mutmut_version()}, one worker (--max-children 1), niced",
        "scope": ("string mutations (wrapping a literal in XX, changing its case) are disabled: they change a "
                  "message's spelling, and killing them would take tests that pin spelling; 'no tests' "
                  "mutants sit in functions no unit test of the selection calls, and count as not killed; "
                  "a module is run fully or on a seeded uniform random sample of its mutants; a kill from an "
                  "earlier run is carried over while its function is unchanged and tests were only added; "
                  "mutants judged equivalent by analysis may be left unrun (each would cost every "
                  "covering test); the per-module counts are current verdicts (a survivor given a test and "
                  "re-run counts as killed), so they carry no interval: intervals belong to the estimate_* "
                  "records, each the first verdicts of a fresh seeded sample; the direct runner runs each mutant against its module's own test "
                  "file(s) only (a lower bound of mutmut's score) with a limit on CPU time of max(60 s, 5 x "
                  "the clean run time of that selection), and a mutant that times out counts as caught, "
                  "as mutmut counts it (a mutant that makes the tests hang is detected), as does one whose tests "
                  "crash with a segmentation fault"),
        "modules": modules,
        "not_run": [m for m, r in modules.items() if not r.get("checked")],
        "partially_run": [m for m, r in modules.items() if r.get("checked") and not r["run"]],
        "sampled": [m for m, r in modules.items() if r.get("what") == "sample"],
        "total": {**tot, "killed_fraction": caught / denom if denom else None,
                  "note": "a count: the sum over the modules in this file (sampled, full, carried alike) with "
                          "their current verdicts, re-runs after a test was added included; not an estimate "
                          "(the estimate_* records are)"},
        "run_seconds": previous.get("run_seconds", {}),
        "direct_run_time": direct_time,
    }
    if previous.get("session_note"):
        out["session_note"] = previous["session_note"]
    for key, value in previous.items():    # the estimates of frozen first verdicts (``estimate``)
        if key.startswith("estimate_"):
            out[key] = value
    return out


def part_estimate(verdicts: dict, seed: int, sample: int) -> dict:
    """The stratified estimate (:func:`stratified_estimate`) of the seeded samples of ``sample`` mutants per
    module (``shuffle_order``) from ``verdicts`` (mutant -> {"status": ...}, a frozen copy of the direct
    runner's results): per module the longest prefix of its seeded order that was run (a mutant judged
    equivalent counts as run: the runner skips it), itself a uniform random sample.  Against the current
    staging (build/mutation/mutants), which must be the one the verdicts were run on: a changed function
    renumbers its mutants."""
    equivalent = set(equivalent_judgments())
    strata, per, used = [], {}, []
    for m in OWN_TESTS:
        meta = STAGE / "mutants" / "src" / (m.replace(".", "/") + ".py.meta")
        population = list(json.loads(meta.read_text())["exit_code_by_key"])
        order = shuffle_order(m, population, seed)[:sample]
        run = run_prefix(order, lambda k: k in verdicts or k in equivalent)
        used += [k for k in run if k in verdicts]
        caught = [k for k in run if k not in equivalent and verdicts[k]["status"] in ("killed", "timeout")]
        survivors = [k for k in run if k not in equivalent and k not in caught]
        per[m.removeprefix("rollingrobots.")] = {"run": len(run), "killed": len(caught),
                                                 "non_equivalent": len(caught) + len(survivors),
                                                 "survivors": survivors, "population": len(population)}
        if caught or survivors:
            strata.append((len(population), len(caught), len(caught) + len(survivors), False))
    return {**stratified_estimate(strata), "killed": sum(v["killed"] for v in per.values()),
            "of": sum(v["non_equivalent"] for v in per.values()),
            # the estimate covers the modules with at least one verdict (weighted among themselves)
            "modules_estimated": len(strata), "modules_in_scope": len(OWN_TESTS),
            "mutants_in_scope": sum(v["population"] for v in per.values()),
            "mutants_of_estimated_modules": sum(n for n, *_ in strata),
            # the CPU time of the mutants' test processes in these verdicts (the clean runs not included)
            "cpu_seconds_of_mutant_runs": round(sum(verdicts[k].get("cpu_seconds", 0) for k in used)),
            "per_module": per}


def _mutmut_version() -> str:
    from importlib.metadata import version

    return version("mutmut")
