"""Run the chapter pr_obstacle_sweeps' stored sweep of one side and record how it ran.

``python tools/stored_sweep.py SIDE [--workers N]`` runs

    python -m rollingrobots sweep pr-fig3.3 --set obstacle_x=0.3:0.7:9 --set obstacle_y=0.3:0.7:9
        --set side=SIDE --set checks=indirect --set bvp_tol=1e-4 --set path_step=0.05
        --workers N --out data/sweeps/pr-fig3.3/SIDE

as a child process and writes ``run.json`` beside its output: the command, the start and stop
(UTC), the wall-clock seconds, the CPU seconds of the child and every process it waited for (its
Dask workers: ``resource.getrusage(RUSAGE_CHILDREN)``, user + system), the load average at the
start and the stop, the cores, the workers, and the points finished (read from the output).
``python tools/stored_sweep.py both --rerun-failed`` recomputes only the stored failed points
(:func:`rerun_failed`).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
AXES = ["--set", "obstacle_x=0.3:0.7:9", "--set", "obstacle_y=0.3:0.7:9"]
SETTINGS = ["--set", "checks=indirect", "--set", "bvp_tol=1e-4", "--set", "path_step=0.05"]


def _utc() -> str:
    return datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%S")


def rerun_failed(sides, workers: int) -> int:
    """Recompute the failed points of the stored sweeps of ``sides`` (after a change to the
    pipeline that only acts where a point failed), as the sweep runs them -- ``sweep.run_point``
    as a Dask task on a LocalCluster of ``workers`` processes -- and put their results in place
    in each side's stored JSON and CSV; ``run.json`` gets a ``rerun_failed`` record (when, wall
    and CPU seconds of the whole rerun, load, the points rerun and how many were then solved)."""
    from distributed import Client, LocalCluster

    from rollingrobots import sweep

    stored = {side: json.loads((ROOT / "data/sweeps/pr-fig3.3" / side / "pr-fig3.3-sweep.json").read_text())
              for side in sides}
    todo = [(side, i) for side in sides for i, p in enumerate(stored[side]["points"]) if not p["ok"]]
    load0, start, t0 = os.getloadavg()[0], _utc(), time.perf_counter()
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=50)
    client = Client(cluster)
    try:
        futures = [client.submit(sweep.run_point, "pr-fig3.3", stored[side]["points"][i]["set"], False,
                                 pure=False, key=f"rerun-{side}-{i}") for side, i in todo]
        results = client.gather(futures)
    finally:
        client.close()
        cluster.close()
    wall = time.perf_counter() - t0
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    self_ru = resource.getrusage(resource.RUSAGE_SELF)
    for (side, i), r in zip(todo, results):
        stored[side]["points"][i] = r
    record = {"why": "the continuation's other lattice route (v_2 first) where the first one is lost: "
                     "it acts only at points that failed, so only those were recomputed",
              "started_utc": start, "stopped_utc": _utc(), "wall_seconds": round(wall, 1),
              "cpu_seconds": round(ru.ru_utime + ru.ru_stime + self_ru.ru_utime + self_ru.ru_stime, 1),
              "cpu_seconds_how": "getrusage of this process (the client) and its children (the Dask "
                                 "workers), both sides' reruns together",
              "load_average_at_start": round(load0, 2), "load_average_at_stop": round(os.getloadavg()[0], 2),
              "workers": workers, "sides": list(sides)}
    for side in sides:
        out = ROOT / "data/sweeps/pr-fig3.3" / side
        (out / "pr-fig3.3-sweep.json").write_text(json.dumps(stored[side]) + "\n")
        (out / "pr-fig3.3-sweep.csv").write_text(sweep.to_csv(stored[side]))
        run = json.loads((out / "run.json").read_text())
        mine = [i for s_, i in todo if s_ == side]
        run["rerun_failed"] = {**record, "points_rerun": len(mine),
                               "points_solved_on_rerun": sum(stored[side]["points"][i]["ok"] for i in mine)}
        (out / "run.json").write_text(json.dumps(run, indent=1) + "\n")
        print(side, json.dumps(run["rerun_failed"], indent=1))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("side", choices=("left", "right", "both"))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--rerun-failed", action="store_true",
                    help="recompute only the stored sweep's failed points (see rerun_failed)")
    args = ap.parse_args(argv)
    if args.rerun_failed:
        return rerun_failed(("left", "right") if args.side == "both" else (args.side,), args.workers)
    if args.side == "both":
        ap.error("a whole sweep is run one side at a time")
    out = Path("data/sweeps/pr-fig3.3") / args.side
    cmd = ["python", "-m", "rollingrobots", "sweep", "pr-fig3.3", *AXES, "--set", f"side={args.side}",
           *SETTINGS, "--workers", str(args.workers), "--out", str(out)]
    load0, start, t0 = os.getloadavg()[0], _utc(), time.perf_counter()
    rc = subprocess.run([sys.executable, *cmd[1:]], cwd=ROOT).returncode
    wall = time.perf_counter() - t0
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    sweep = json.loads((ROOT / out / "pr-fig3.3-sweep.json").read_text()) if rc == 0 else {"points": []}
    run = {"command": " ".join(cmd), "started_utc": start, "stopped_utc": _utc(), "stopped_early": rc != 0,
           "exit_code": rc, "wall_seconds": round(wall, 1), "cpu_seconds": round(ru.ru_utime + ru.ru_stime, 1),
           "cpu_seconds_how": "getrusage(RUSAGE_CHILDREN) of the command (its client and Dask worker processes)",
           "load_average_at_start": round(load0, 2), "load_average_at_stop": round(os.getloadavg()[0], 2),
           "cores": os.cpu_count(), "workers": args.workers, "points_finished": len(sweep["points"]),
           "points": 81}
    (ROOT / out).mkdir(parents=True, exist_ok=True)
    (ROOT / out / "run.json").write_text(json.dumps(run, indent=1) + "\n")
    print(json.dumps(run, indent=1))
    return rc


if __name__ == "__main__":
    raise SystemExit(main())
