"""Benchmarks (``make bench``): timings measured in one run, written to a JSON file the book shows.

* the build pipeline (``bench_toolkit``, also alone with ``--toolkit``, written to
  ``data/benchmarks/toolkit.json``): the make targets a reader runs, on a fresh clone --
  ``make env``, the clean ``make html`` with two workers and with one, the unchanged and the
  incremental rebuild after editing one chapter's code, the PDF, and ``make test`` after
  ``make`` -- each with the chapters it executed (only the edited one should be re-executed, and
  Sphinx itself should execute none);
* generated (CSE) vs ``sympy.lambdify`` without CSE evaluation of the Sphero
  kinematic vector field over 10^5 points, as a ratio;
* Example 6.3: the shooting solve from the direct transcription's guess, and the cost of
  evaluating an extremal by the closed form of Theorem 6.1 vs integrating (24), as a ratio;
* Putkaradze & Rogers: the SymPy derivation time of the disk's controlled equations per number
  of masses; the TPBVP right-hand side (and Jacobian) over a 10^4-node mesh, generated and
  vectorized vs a per-node loop; ``solve_bvp`` with the generated Jacobians vs finite
  differences; the whole disk maneuver (direct + continuation);
* Fig. 3.3 (the ball avoiding an obstacle): the indirect solve from the stored warm start, the
  direct solve, and the whole pipeline from nothing, for both obstacle functions;
* the parameter sweep on Dask (``python -m rollingrobots sweep``): the same sweep on a local
  cluster of 1 and of 2 workers, as a speed-up ratio;
* Fiori: 10,000 steps of rule (111) on simulation 1 (100 s at T = 0.01 s), and RKMK4 at the same
  accuracy, as a ratio; the adaptive RKMK 8(5, 3) against SciPy's DOP853 on the same generated
  right-hand side at equal accuracy in q (1e-6 m against DOP853 at rtol 1e-12), simulations 1 and 3.

Timings are wall-clock on a shared machine: compare ratios within one run, not
numbers across runs.  Nothing here is asserted.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def bench_codegen(n_points: int = 100_000) -> dict:
    from rollingrobots import codegen
    from rollingrobots.generated import sphero_kinematics as gen
    from rollingrobots.sphero import derivation

    _, fns = derivation.codegen_functions()
    by_name = {f.name: f for f in fns}
    ref_om = codegen.lambdify_reference(by_name["angular_velocity"])
    ref_xd = codegen.lambdify_reference(by_name["center_velocity"])
    rng = np.random.default_rng(0)
    phi = rng.uniform(-10, 10, size=(n_points, 2))
    dphi = rng.normal(size=(n_points, 2))
    params = np.array([1.0, 0.3, 0.75, 0.8, 1.0, 5.0])

    def generated():
        return gen.angular_velocity(phi, dphi, params), gen.center_velocity(phi, dphi, params)

    cols = [phi[:, 0], phi[:, 1], dphi[:, 0], dphi[:, 1], *params]

    def lambdified():
        return ref_om(*cols), ref_xd(*cols)

    g_om, g_xd = generated()
    l_om, l_xd = lambdified()
    agree = float(max(np.max(np.abs(g_om - np.moveaxis(np.asarray(l_om)[:, 0], 0, -1))),
                      np.max(np.abs(g_xd - np.moveaxis(np.asarray(l_xd)[:, 0], 0, -1)))))
    t_gen = min(timeit.repeat(generated, number=5, repeat=5)) / 5
    t_lam = min(timeit.repeat(lambdified, number=5, repeat=5)) / 5
    return {
        "n_points": n_points,
        "generated_seconds": t_gen,
        "lambdify_no_cse_seconds": t_lam,
        "speedup_generated_over_lambdify": t_lam / t_gen,
        "max_abs_difference": agree,
    }


def bench_extremals() -> dict:
    """Example 6.3: shooting time from the direct-transcription guess; closed form vs ODE for one extremal."""
    from rollingrobots.sphero import extremals, model
    from rollingrobots.sphero.results import THM61_CASES

    p = model.SpheroParameters.paper()
    t0 = time.perf_counter()
    direct = extremals.direct_transcription(p, N=40, n_starts=4)
    t1 = time.perf_counter()
    sol = extremals.shoot(p, direct["costate_guess"])
    t2 = time.perf_counter()
    t = np.linspace(0.0, 10.0, 1001)
    z0 = THM61_CASES["oscillating"]
    t_exact = min(timeit.repeat(lambda: extremals.exact_extremal(p, z0, t), number=3, repeat=3)) / 3
    t_ode = min(timeit.repeat(lambda: extremals.integrate_extremal(p, z0, t), number=3, repeat=3)) / 3
    return {
        "direct_transcription_seconds": t1 - t0,
        "shooting_seconds": t2 - t1,
        "shooting_cost": sol["cost"],
        "extremal_points": len(t),
        "closed_form_seconds": t_exact,
        "ode_seconds": t_ode,
        "ode_over_closed_form": t_ode / t_exact,
    }


def bench_putkaradze(n_nodes: int = 10_000) -> dict:
    from rollingrobots.ball import disk_control
    from rollingrobots.ball.disk_maneuver import DiskManeuver
    from rollingrobots.ball.parameters import BallParameters

    derivation = {}
    from rollingrobots.ball import ball_control

    for n in (1, 2, 3):
        disk_control.derive.cache_clear()
        derivation[f"disk_n{n}"] = disk_control.derive(n)["seconds"]
    for n in (1, 3):
        ball_control.derive.cache_clear()
        derivation[f"ball_n{n}"] = ball_control.derive(n)["seconds"]
    man = DiskManeuver.from_json()
    prob = man.problem(man.alpha)
    rng = np.random.default_rng(0)
    y = np.vstack([rng.uniform(0, 2 * np.pi, (2, n_nodes)), rng.normal(size=(2, n_nodes)),
                   rng.uniform(-1, 1, (1, n_nodes)), rng.normal(size=(1, n_nodes)), rng.normal(size=(6, n_nodes))])
    zd = rng.normal(size=n_nodes)
    t_vec = min(timeit.repeat(lambda: prob.rhs(y, zd), number=3, repeat=3)) / 3
    t_loop = min(timeit.repeat(lambda: [prob.rhs(y[:, k:k + 1], zd[k]) for k in range(n_nodes)], number=1, repeat=2))
    tj_vec = min(timeit.repeat(lambda: prob.jacobian(y, zd), number=3, repeat=3)) / 3
    tj_loop = min(timeit.repeat(lambda: [prob.jacobian(y[:, k:k + 1], zd[k]) for k in range(n_nodes)], number=1,
                                repeat=2))
    loop_err = float(np.max(np.abs(np.hstack([prob.rhs(y[:, k:k + 1], zd[k]) for k in range(50)])
                                   - prob.rhs(y[:, :50], zd[:50]))))
    # solve_bvp from the direct warm start at alpha_start, analytic vs finite-difference Jacobians
    warm = man.direct(man.alpha_start)
    y0 = np.vstack([warm["x"].T, warm["lambda"].T])
    nu0 = man.nu_estimate(man.alpha_start, y0[:, -1])
    t0 = time.perf_counter()
    ra = man.indirect(man.alpha_start, warm["t"], y0, nu0, analytic_jacobians=True)
    t1 = time.perf_counter()
    rf = man.indirect(man.alpha_start, warm["t"], y0, nu0, analytic_jacobians=False)
    t2 = time.perf_counter()
    t3 = time.perf_counter()
    out = man.solve()
    t4 = time.perf_counter()
    # the ball's TPBVP (30 unknowns) on the same mesh: generated + two 3x3 solves per node
    from rollingrobots.ball.ball_tpbvp import BallProblem

    ball = BallProblem(BallParameters.from_json("pr_ball_three_rails.json"), gamma=(1.0, 1.0, 1.0), alpha=1.0)
    qb = rng.normal(size=(4, n_nodes))
    qb /= np.linalg.norm(qb, axis=0)
    yb = np.vstack([rng.uniform(0, 6, (3, n_nodes)), rng.normal(size=(3, n_nodes)), qb, rng.normal(size=(3, n_nodes)),
                    rng.normal(size=(2, n_nodes)), rng.normal(size=(15, n_nodes))])
    tb_vec = min(timeit.repeat(lambda: ball.rhs(yb), number=3, repeat=3)) / 3
    tb_loop = min(timeit.repeat(lambda: [ball.rhs(yb[:, k:k + 1]) for k in range(n_nodes // 10)], number=1,
                                repeat=2)) * 10
    tbj_vec = min(timeit.repeat(lambda: ball.jacobian(yb), number=1, repeat=3))
    return {
        "derivation_seconds": derivation,
        "ball_rhs_generated_seconds": tb_vec, "ball_rhs_per_node_loop_seconds": tb_loop,
        "ball_rhs_loop_over_generated": tb_loop / tb_vec, "ball_jacobian_generated_seconds": tbj_vec,
        "mesh_nodes": n_nodes,
        "rhs_generated_seconds": t_vec, "rhs_per_node_loop_seconds": t_loop, "rhs_loop_over_generated": t_loop / t_vec,
        "jacobian_generated_seconds": tj_vec, "jacobian_per_node_loop_seconds": tj_loop,
        "jacobian_loop_over_generated": tj_loop / tj_vec, "loop_vs_vectorized_max_abs_difference": loop_err,
        "solve_bvp_analytic_seconds": t1 - t0, "solve_bvp_fd_seconds": t2 - t1,
        "solve_bvp_fd_over_analytic": (t2 - t1) / (t1 - t0),
        "solve_bvp_nodes": [int(ra.x.size), int(rf.x.size)],
        "solve_bvp_cost_difference": abs(man.cost(ra) - man.cost(rf)),
        "disk_maneuver_seconds": t4 - t3, "disk_maneuver_solve_seconds": out["solve_seconds"],
    }


def bench_fig33() -> dict:
    from rollingrobots.ball import ball_control
    from rollingrobots.ball import ball_maneuver as bm

    ball_control.derive(3)
    out = {}
    for kind in ("tanh", "relu4"):
        man = bm.BallManeuver.from_json(kind=kind)
        man.direct(0.0, 10)                              # builds the CasADi model once (not timed)
        t0 = time.perf_counter()
        warm = man.solve(warm=bm.load_warm(kind))
        t1 = time.perf_counter()
        man.direct(0.0)
        t2 = time.perf_counter()
        full = man.solve()
        t3 = time.perf_counter()
        out[kind] = {"indirect_from_warm_start_seconds": t1 - t0, "direct_seconds": t2 - t1,
                     "pipeline_from_nothing_seconds": t3 - t2,
                     "continuation_steps": sum(r.accepted for r in full["path"]),
                     "cost_difference_warm_vs_from_nothing": abs(man.cost(warm["result"]) - man.cost(full["result"]))}
    return out


def bench_fiori() -> dict:
    from rollingrobots.yoke import simulations as S
    from rollingrobots.yoke.simulate import simulate

    p, raw = S.load()
    cfg = raw["simulations"]["fiori-sim1"]
    fr = raw["friction"]
    k = (fr["k_S"], fr["k_Y"], fr["k_P"])
    tau = S.torque_schedule([])
    T, n111 = 100.0, 10_000

    def final(s):
        return np.r_[s["q"][-1][:2], s["theta_P"][-1], s["omega_S"][-1]]

    t0 = time.perf_counter()
    s111 = S.rule_111(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], dt=T / n111, n_steps=n111, k=k, tau=tau,
                      record_energy=False)
    t111 = time.perf_counter() - t0
    ref = final(simulate(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], T=T, n_steps=20_000, k=k, tau=tau))
    err111 = float(np.linalg.norm(final(s111) - ref))
    # RKMK4 step counts bracketing the same error (its error scales as h^4)
    tries = {}
    for n in (250, 500, 1000, 1250, 1500, 2000):
        t0 = time.perf_counter()
        s = simulate(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], T=T, n_steps=n, k=k, tau=tau)
        tries[n] = (float(np.linalg.norm(final(s) - ref)), time.perf_counter() - t0)
    ok = [n for n, (e, _) in tries.items() if e <= err111]
    n_eq = min(ok) if ok else max(tries)
    # one evaluation of the accelerations at a generic state: the paper's (110) through the plain-Python
    # backend, the Lagrange-d'Alembert equations through the NumPy backend
    from rollingrobots import so3
    from rollingrobots.yoke import euler_poincare as EP
    from rollingrobots.yoke import lagrange_dalembert as LD

    R = so3.expm_so3([0.3, -0.2, 0.1])
    g = R.T @ np.array([0.0, 0.0, 1.0])
    per_call = {}
    for name, fn in (("paper_110_scalar_backend", lambda: EP.accelerations(p, g, 0.2, 0.5, (0.1, -0.3, 0.2), 0.5, -0.4, k)),
                     ("lagrange_dalembert_numpy_backend",
                      lambda: LD.accelerations(p, R, 0.2, 0.5, (0.1, -0.3, 0.2), 0.5, -0.4, k))):
        reps = 2000
        t0 = time.perf_counter()
        for _ in range(reps):
            fn()
        per_call[name] = (time.perf_counter() - t0) / reps * 1e6
    return {"accelerations_microseconds": per_call, "rule111_steps": n111, "rule111_seconds": t111, "rule111_error": err111,
            "rkmk4_tries": {str(n): {"error": e, "seconds": s_} for n, (e, s_) in tries.items()},
            "rkmk4_steps_at_equal_accuracy": n_eq, "rkmk4_seconds_at_equal_accuracy": tries[n_eq][1],
            "rule111_over_rkmk4_at_equal_accuracy": t111 / tries[n_eq][1]}


def bench_fiori_adaptive(target: float = 1e-6, repeats: int = 7) -> dict:
    """Simulations 1 and 3 (100 s, output every 0.01 s), the adaptive RKMK on its two pairs (DOP853's 8(5, 3),
    Dormand-Prince 5(4)) and SciPy's DOP853 and RK45 on the vector form, all on the same generated
    right-hand side: for each integrator the loosest tolerance on a
    grid (rtol = 10^-3 ... 10^-8 in half decades, atol = rtol / 100) whose max |q - q_ref| over the output
    is at most ``target``, then both timed interleaved, ``repeats`` times each (the minimum is reported).
    q_ref: DOP853 at rtol 1e-12, atol 1e-14 on the book's equations (the same right-hand side)."""
    from rollingrobots.yoke import simulations as S
    from rollingrobots.yoke.simulate import simulate, simulate_dop853

    p, raw = S.load()
    fr = raw["friction"]
    k = (fr["k_S"], fr["k_Y"], fr["k_P"])
    rtols = [10.0 ** (-e / 2) for e in range(6, 17)]
    out = {"target_q_error": target, "rtols": rtols}
    for sim in ("fiori-sim1", "fiori-sim3"):
        cfg = raw["simulations"][sim]
        tau = S.torque_schedule(cfg["torques"])
        kw = dict(T=cfg["steps"] * raw["dt"], n_steps=cfg["steps"], k=k, tau=tau, record_energy=False)
        t0 = time.perf_counter()
        ref = simulate_dop853(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], rtol=1e-12, atol=1e-14, **kw)
        ref_s = time.perf_counter() - t0
        start = (p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"])
        runners = {
            "rkmk_dop853": lambda rt: simulate(*start, method="adaptive", pair="DOP853", rtol=rt, atol=rt / 100, **kw),
            "rkmk_rk45": lambda rt: simulate(*start, method="adaptive", pair="RK45", rtol=rt, atol=rt / 100, **kw),
            "dop853": lambda rt: simulate_dop853(*start, rtol=rt, atol=rt / 100, **kw),
            "scipy_rk45": lambda rt: simulate_dop853(*start, rtol=rt, atol=rt / 100, scipy_method="RK45", **kw),
        }
        res = {"reference_seconds": ref_s, "reference_nfev": ref["nfev"]}
        chosen = {}
        for name, run in runners.items():
            scan = []
            for rt in rtols:
                s = run(rt)
                err = float(np.max(np.linalg.norm(s["q"] - ref["q"], axis=1)))
                nfev = s["stats"]["nfev"] if "stats" in s else s["nfev"]
                scan.append({"rtol": rt, "q_error": err, "nfev": nfev})
                if err <= target:
                    chosen[name] = rt
                    break
            res[name] = {"scan": scan, "rtol": chosen.get(name), "nfev": scan[-1]["nfev"],
                         "q_error": scan[-1]["q_error"]}
        times = {name: [] for name in runners}
        for _ in range(repeats):
            for name, run in runners.items():
                t0 = time.perf_counter()
                run(chosen[name])
                times[name].append(time.perf_counter() - t0)
        for name in runners:
            res[name]["seconds"] = min(times[name])
            res[name]["seconds_all"] = times[name]
        for name in ("rkmk_dop853", "rkmk_rk45", "scipy_rk45"):
            res[f"dop853_over_{name}"] = res["dop853"]["seconds"] / res[name]["seconds"]
            res[f"nfev_dop853_over_{name}"] = res["dop853"]["nfev"] / res[name]["nfev"]
        out[sim] = res
    return out


def bench_sweep(n_points: int = 32) -> dict:
    """The sweep's speed-up with 2 workers over 1 (issue 12): the same sweep of ``ohsawa-fig5`` (the
    area rule's loop, integrated; under 2 s a point) on a LocalCluster of 1 and of 2 worker
    processes, one after the other in this run.  The cluster's start-up is inside the time, as a
    user sees it; the first point of each worker also pays the imports and set-up (about 13 s), so the sweep
    has enough points (32) for the computation, not the start-up, to decide the ratio: with 8, a
    quiet machine measured 0.71."""
    from rollingrobots import sweep

    axes = {"alpha": [float(v) for v in np.linspace(5.0, 9.0, n_points)]}
    out = {"id": "ohsawa-fig5", "axis": "alpha=5:9:%d" % n_points, "points": n_points,
           "load_average_before": os.getloadavg()[0]}     # other jobs on the machine share its cores
    numbers = {}
    for workers in (1, 2):
        t0 = time.perf_counter()
        res, info = sweep.run_sweep("ohsawa-fig5", axes, workers=workers)
        out[f"seconds_{workers}_workers"] = time.perf_counter() - t0
        out[f"failed_{workers}_workers"] = sum(not p["ok"] for p in res["points"])
        numbers[workers] = [p.get("numbers", {}).get("displacement_ode") for p in res["points"]]
    out["speedup_2_over_1"] = out["seconds_1_workers"] / out["seconds_2_workers"]
    out["load_average_after"] = os.getloadavg()[0]
    out["same_numbers_1_and_2_workers"] = numbers[1] == numbers[2]
    return out


# --- the build pipeline (issue 15 section 6): clean, incremental, PDF, test suite, environment ------
# Self-contained: written to data/benchmarks/toolkit.json (``make bench`` runs it; ``--toolkit`` runs
# only it), shown in the benchmarks chapter's "Build pipeline" section.


class _Usage:
    """Load average and memory while a command runs: the 1-minute load average at its start and
    end and its mean over the run (sampled every ``period`` s), the peak of the summed resident
    memory of the command's process tree, and the peak of each command name in the tree (which
    process is the big one: python for Sphinx or a kernel, xelatex, chromium)."""

    def __init__(self, pid: int, period: float = 0.5):
        import threading

        self.pid, self.period = pid, period
        self.loads = [os.getloadavg()[0]]
        self.peak_tree = 0
        self.peak_by_name: dict[str, int] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _sample(self):
        import psutil

        try:
            root = psutil.Process(self.pid)
            procs = [root, *root.children(recursive=True)]
        except psutil.Error:
            return
        total = 0
        for pr in procs:
            try:
                rss, name = pr.memory_info().rss, pr.name()
            except psutil.Error:
                continue
            total += rss
            self.peak_by_name[name] = max(self.peak_by_name.get(name, 0), rss)
        self.peak_tree = max(self.peak_tree, total)

    def _run(self):
        while not self._stop.wait(self.period):
            self._sample()
            self.loads.append(os.getloadavg()[0])

    def stop(self) -> dict:
        self._stop.set()
        self._thread.join()
        self.loads.append(os.getloadavg()[0])
        mib = 2.0 ** 20
        top = sorted(self.peak_by_name.items(), key=lambda kv: -kv[1])[:5]
        return {"load_average_1min_start": self.loads[0], "load_average_1min_end": self.loads[-1],
                "load_average_1min_mean": float(np.mean(self.loads)),
                "peak_tree_rss_mib": self.peak_tree / mib,
                "peak_process_rss_mib": {name: rss / mib for name, rss in top}}


def _timed(cmd, cwd=None, env=None, check: bool = True) -> tuple[float, str, dict]:
    """Run ``cmd``; its seconds, its log, and what :class:`_Usage` saw (load, memory, exit status);
    a failure raises (with the log's end) when ``check``."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    usage = _Usage(proc.pid)
    stdout, _ = proc.communicate()
    seconds = time.perf_counter() - t0
    used = usage.stop()
    log = re.sub(r"\x1b\[[0-9;]*m", "", stdout)
    used["returncode"] = proc.returncode
    if check and proc.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))} failed in the benchmark:\n{log[-3000:]}")
    return seconds, log, used


def _make(clone: Path, *targets: str, env=None, check: bool = True) -> dict:
    """``make TARGETS`` in the clone, timed (:func:`_timed`): its seconds, the chapters it executed
    (``tools/execute_book.py``'s lines; ``executed_by_sphinx`` those Sphinx executed itself, which
    should be none), the execution's wall seconds, and the load and memory while it ran."""
    seconds, log, used = _timed(["make", "--no-print-directory", "-C", str(clone), *targets],
                                env=dict(os.environ, **(env or {})), check=check)
    wall = re.search(r"^execute: \d+ notebooks in ([\d.]+) s wall-clock", log, re.M)
    return {"seconds": seconds, "targets": list(targets),
            "executed": sorted(re.findall(r"^execute: (\S+) [\d.]+ s$", log, re.M)),
            "executed_by_sphinx": sorted(set(re.findall(r"([\w/.-]+)\.md: Executing notebook", log))),
            "execute_seconds": float(wall.group(1)) if wall else 0.0, "usage": used, "_log": log}


def bench_toolkit(serial_baseline: bool = True, test_suite: bool = True, save=None) -> dict:
    """The make targets a reader runs, on a fresh clone of this repository's HEAD (what is
    committed: uncommitted changes are not in it), in this order: ``make env`` (the environment
    from the lock), ``make html`` (the clean build; the two are a fresh-clone ``make``), ``make
    html`` again (nothing changed), ``CI=true make test`` after them, ``make html`` after editing
    one chapter's code, the PDF alone (``make pdf-after-html`` on a clean LaTeX folder), and the
    clean build with one worker (``JOBS=1``, the way the book was built before the parallel
    execution).  Each: seconds, what it executed, and the load and memory while it ran.
    ``save(out)``, if given, is called after every step (a long run keeps what it measured).
    A fresh-clone ``make`` is ``environment`` + ``clean_build``."""
    save = save or (lambda out: None)
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True,
                          text=True, check=True).stdout.strip()
    out: dict = {"when": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"), "commit": head,
                 "machine": {"cpus": os.cpu_count(), "load_average_1min_at_start": os.getloadavg()[0]},
                 "how": "make targets on a fresh clone of the commit"}

    def step(key, *targets, **kw):
        out[key] = _make(clone, *targets, **kw)
        log = out[key].pop("_log")
        save(out)
        return log

    with tempfile.TemporaryDirectory() as tmp:
        clone = Path(tmp) / "repo"
        subprocess.run(["git", "clone", "--quiet", str(ROOT), str(clone)], check=True)
        step("environment", "env")
        step("clean_build", "html")
        # each chapter's kernel seconds in this build (tools/chapter_seconds.py records them as a label)
        seconds = clone / "book" / "_build" / ".execution-seconds.json"
        out["clean_build"]["chapter_seconds"] = json.loads(seconds.read_text()) if seconds.exists() else {}
        save(out)
        step("rebuild_unchanged", "html")
        if test_suite:
            log = step("make_test_after_make", "test", env={"CI": "true"}, check=False)
            mt = out["make_test_after_make"]
            summary = re.findall(r"^=+ (.*(?:passed|failed).*) =+$", log, re.M)
            mt.update(passed=mt["usage"]["returncode"] == 0, pytest=summary[-1] if summary else None)
            if not mt["passed"]:
                mt["log_tail"] = log[-2000:]
            save(out)
        chapter = clone / "book" / "chapters" / "ohsawa_kinematics.md"
        text = chapter.read_text()
        # a comment in the first code cell, after its option lines (``:tags: ...``): a changed cell is
        # a cache miss, so the chapter is executed again (a line before the options breaks the cell)
        chapter.write_text(re.sub(r"(```\{code-cell\} ipython3\n(?::[^\n]*\n)*)", r"\1# benchmark edit\n",
                                  text, count=1))
        step("incremental_rebuild", "html")
        out["incremental_rebuild"]["edited"] = "chapters/ohsawa_kinematics"
        shutil.rmtree(clone / "book" / "_build" / "latex", ignore_errors=True)
        step("pdf_build", "pdf-after-html")
        pdf = clone / "book" / "_build" / "latex" / "book.pdf"
        info = subprocess.run(["pdfinfo", str(pdf)], capture_output=True, text=True).stdout
        pages = re.search(r"^Pages:\s+(\d+)", info, re.M)
        out["pdf_build"]["pages"] = int(pages.group(1)) if pages else None
        save(out)
        chapter.write_text(text)                       # after the PDF, which reads the edited one
        if serial_baseline:
            shutil.rmtree(clone / "book" / "_build")
            step("clean_build_one_worker", "html", env={"JOBS": "1"})
            out["clean_build_speedup_two_workers"] = (out["clean_build_one_worker"]["execute_seconds"]
                                                      / out["clean_build"]["execute_seconds"])
            save(out)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "data" / "benchmarks" / "bench.json")
    ap.add_argument("--skip-build", action="store_true", help="only the evaluation benchmark")
    ap.add_argument("--only", choices=("fiori_adaptive",),
                    help="run only this part and merge it into the existing --out file")
    ap.add_argument("--only-sweep", action="store_true",
                    help="only the sweep benchmark, merged into the existing --out file (its 'sweep' key)")
    ap.add_argument("--toolkit", action="store_true",
                    help="only the build pipeline (data/benchmarks/toolkit.json)")
    ap.add_argument("--toolkit-out", type=Path, default=ROOT / "data" / "benchmarks" / "toolkit.json")
    ap.add_argument("--no-serial-baseline", action="store_true", help="skip the one-worker clean build")
    ap.add_argument("--no-test-suite", action="store_true", help="skip timing `make test`")
    args = ap.parse_args(argv)
    if args.only:
        result = json.loads(args.out.read_text()) if args.out.exists() else {}
        print(f"benchmark: {args.only} only ...", file=sys.stderr)
        result[args.only] = bench_fiori_adaptive()
        result[args.only]["when"] = dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2) + "\n")
        print(json.dumps(result[args.only], indent=2))
        return 0
    if args.only_sweep:
        result = json.loads(args.out.read_text()) if args.out.exists() else {}
        result["sweep"] = bench_sweep()
        result["sweep"]["when"] = dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(result, indent=2) + "\n")
        print(json.dumps(result["sweep"], indent=2))
        return 0
    if args.toolkit or not args.skip_build:
        print("benchmark: build pipeline (environment, clean/incremental builds, PDF, make test) ...",
              file=sys.stderr)
        # the steps so far, beside the output (not a .json: data/*.json is in the Makefile's LIBHASH,
        # and a changed hash would make the `make html` before `make test` execute every chapter)
        partial_out = args.toolkit_out.with_name(args.toolkit_out.name + ".partial")

        def save(partial):
            partial_out.parent.mkdir(parents=True, exist_ok=True)
            partial_out.write_text(json.dumps(dict(partial, complete=False), indent=2) + "\n")

        tk = bench_toolkit(serial_baseline=not args.no_serial_baseline, test_suite=not args.no_test_suite,
                           save=save)
        tk["complete"] = True
        args.toolkit_out.parent.mkdir(parents=True, exist_ok=True)
        args.toolkit_out.write_text(json.dumps(tk, indent=2) + "\n")
        partial_out.unlink(missing_ok=True)
        print(json.dumps(tk, indent=2))
        if args.toolkit:
            return 0
    result = {
        "when": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count(), "platform": platform.platform()},
    }
    print("benchmark: generated vs lambdify evaluation ...", file=sys.stderr)
    result["vector_field_evaluation"] = bench_codegen()
    print("benchmark: Example 6.3 shooting, closed form vs ODE ...", file=sys.stderr)
    result["ohsawa_extremals"] = bench_extremals()
    print("benchmark: Putkaradze & Rogers derivations, mesh evaluation, solve_bvp ...", file=sys.stderr)
    result["putkaradze_rogers"] = bench_putkaradze()
    print("benchmark: Fiori rule (111) vs RKMK4 ...", file=sys.stderr)
    result["fiori"] = bench_fiori()
    print("benchmark: Fiori adaptive RKMK vs DOP853 at equal accuracy ...", file=sys.stderr)
    result["fiori_adaptive"] = bench_fiori_adaptive()
    print("benchmark: a sweep on 1 and on 2 Dask workers ...", file=sys.stderr)
    result["sweep"] = bench_sweep()
    print("benchmark: Fig. 3.3, warm start, direct, whole pipeline ...", file=sys.stderr)
    result["fig33"] = bench_fig33()
    if not args.skip_build:
        # the builds measured above by the pipeline (parallel execution, then Sphinx), in the keys
        # this section always had
        result["book_build"] = {
            "clean_build_seconds": tk["clean_build"]["seconds"], "clean_build_executed": tk["clean_build"]["executed"],
            "rebuild_unchanged_seconds": tk["rebuild_unchanged"]["seconds"],
            "rebuild_unchanged_executed": tk["rebuild_unchanged"]["executed"],
            "incremental_rebuild_seconds": tk["incremental_rebuild"]["seconds"],
            "incremental_rebuild_executed": tk["incremental_rebuild"]["executed"],
            "edited_chapter": tk["incremental_rebuild"]["edited"]}
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    print(f"written to {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
