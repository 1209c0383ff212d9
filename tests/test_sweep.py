"""``python -m rollingrobots sweep`` on Dask distributed (issue 12, section 3).

A small sweep of a cheap id (``ohsawa-kinematics``: the Sphero's kinematics, about a second a
point) both ways -- on the embedded ``LocalCluster`` and against a scheduler and a worker that
this module starts on 127.0.0.1 (``dask scheduler`` / ``dask worker`` subprocesses) and stops
afterwards -- with a point that fails cleanly (a value out of range); every point's numbers are
compared with what ``reproduce ID --set ... --json`` prints (a separate process), key by key,
exactly, except wall-clock timings.  The stored Fig. 3.3 cost map (``data/sweeps/``) is checked
by recomputing two of its points from the pipeline (one per side, both from the stored warm start
that ``test_pr_fig33.py::test_whole_pipeline_from_nothing_reaches_the_stored_solution`` proves:
the right side's reference by ``mirrored_reference``, as the branches chapter's near family, whose first
steps ``test_pr_obstacle_branches.py::test_near_family_from_the_mirrored_reference`` checks),
and by comparing each side on the branches chapter's line with the branches chapter's traces.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rollingrobots import sweep

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
DASK = str(Path(sys.executable).parent / "dask")
ENV = {**os.environ, "ROLLINGROBOTS_QUIET": "1"}
ID = "ohsawa-kinematics"
AXES = ["--set", "rho=0.25:0.3:2", "--set", "h=0.75,-1"]      # h = -1 is out of range (h > 0)
TIMEOUT = 300


def _cli(*args, timeout=TIMEOUT):
    return subprocess.run([PY, "-m", "rollingrobots", *args], capture_output=True, text=True, env=ENV,
                          timeout=timeout, cwd=ROOT)


def _without_timings(x):
    """The numbers without wall-clock timings (keys ending in ``seconds``), which differ between runs."""
    if isinstance(x, dict):
        return {k: _without_timings(v) for k, v in x.items() if not k.endswith("seconds")}
    if isinstance(x, list):
        return [_without_timings(v) for v in x]
    return x


def _reproduce_numbers(settings: dict) -> dict:
    args = [a for k, v in settings.items() for a in ("--set", f"{k}={v!r}" if isinstance(v, float) else f"{k}={v}")]
    res = _cli("reproduce", ID, *args, "--json", "--quiet", "--out", "/tmp/rollingrobots-test-sweep-reproduce")
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)


def _check_sweep(data: dict):
    assert set(data) == {"id", "axes", "points"}
    assert data["id"] == ID
    assert data["axes"] == {"rho": [0.25, 0.3], "h": [0.75, -1.0]}
    assert [p["set"] for p in data["points"]] == [{"rho": r, "h": h} for r in (0.25, 0.3) for h in (0.75, -1.0)]
    for p in data["points"]:
        if p["set"]["h"] < 0:
            assert p["ok"] is False and set(p) == {"set", "ok", "error"}
            assert "h = -1.0 is out of range" in p["error"] and "h > 0" in p["error"], p["error"]
        else:
            assert p["ok"] is True and set(p) == {"set", "ok", "numbers"}


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep-local")
    t0 = time.perf_counter()
    res = _cli("sweep", ID, *AXES, "--workers", "2", "--json", "--out", str(out))
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout), out, time.perf_counter() - t0, res.stderr


def test_local_cluster_sweep_writes_json_and_csv(local_sweep):
    data, out, _, stderr = local_sweep
    _check_sweep(data)
    assert json.loads((out / f"{ID}-sweep.json").read_text()) == data          # the same JSON on stdout and on disk
    lines = (out / f"{ID}-sweep.csv").read_text().splitlines()
    assert lines[0].startswith("rho,h,ok,error,")
    assert len(lines) == 1 + 4
    assert "2 worker(s): 2 point(s) ok, 2 failed" in stderr
    assert "h = -1.0 is out of range" in stderr       # the failing point is reported on stderr too


def test_sweep_points_are_what_reproduce_prints(local_sweep):
    """Each point against ``reproduce ID --set ... --json`` run as its own process: identical numbers."""
    data, *_ = local_sweep
    for p in data["points"]:
        if p["ok"]:
            assert _without_timings(p["numbers"]) == _without_timings(_reproduce_numbers(p["set"]))
    # the axis moved the result: the two rho values give different numbers
    a, b = (p["numbers"] for p in data["points"] if p["ok"] and p["set"]["h"] == 0.75)
    assert a["c"] != b["c"]


@pytest.fixture
def external_cluster(tmp_path):
    """A scheduler and one worker on 127.0.0.1 (random port), stopped afterwards."""
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen([DASK, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                               "--scheduler-file", str(sched_file)], env=ENV, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    try:
        deadline = time.time() + 120
        while not (sched_file.exists() and sched_file.stat().st_size) and time.time() < deadline:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        procs.append(subprocess.Popen([DASK, "worker", address, "--nworkers", "1", "--nthreads", "1",
                                       "--host", "127.0.0.1", "--no-dashboard"], env=ENV,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client

        with Client(address, timeout="60s") as client:
            client.wait_for_workers(1, timeout=120)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


def test_sweep_against_an_existing_scheduler(external_cluster, local_sweep, tmp_path):
    res = _cli("sweep", ID, *AXES, "--scheduler", external_cluster, "--json", "--out", str(tmp_path))
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    _check_sweep(data)
    assert "on 1 worker(s)" in res.stderr
    assert _without_timings(data) == _without_timings(local_sweep[0])      # the same sweep either way


@pytest.mark.parametrize("axis, message", [
    ("rho=0:1:x", "N = 'x' must be an integer >= 1"),
    ("rho=0:1", "a range is START:STOP:N (three fields)"),
    ("rho=a:1:3", "START and STOP must be numbers"),
    ("rho=0.1,,0.2", "an empty value"),
    ("zz=0:1:3", "unknown parameter(s) ['zz'] for ohsawa-kinematics"),
    ("rho", "expected NAME=START:STOP:N or NAME=V1,V2,..."),
])
def test_bad_axes_exit_2_naming_the_problem(axis, message, tmp_path):
    res = _cli("sweep", ID, "--set", axis, "--out", str(tmp_path), timeout=120)
    assert res.returncode == 2
    assert message in res.stderr, res.stderr
    assert not list(tmp_path.iterdir())        # nothing was written


def test_usage_errors_exit_2(tmp_path):
    assert _cli("sweep", ID, "--out", str(tmp_path), timeout=120).returncode == 2          # no axis
    res = _cli("sweep", ID, "--set", "rho=0.3", "--set", "rho=0.2", "--out", str(tmp_path), timeout=120)
    assert res.returncode == 2 and "given twice" in res.stderr
    res = _cli("sweep", ID, "--set", "rho=0.3", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1", timeout=120)
    assert res.returncode == 2 and "--workers" in res.stderr
    res = _cli("sweep", "no-such-id", "--set", "rho=0.3", timeout=120)
    assert res.returncode == 2 and "unknown result id" in res.stderr


def test_axis_values_are_numpy_linspace():
    """START:STOP:N is numpy.linspace(START, STOP, N), endpoints included (independent: numpy)."""
    name, values = sweep.parse_axis("obstacle_x=0.3:0.7:9")
    assert name == "obstacle_x" and values == [float(v) for v in np.linspace(0.3, 0.7, 9)]
    assert values[0] == 0.3 and values[-1] == 0.7
    assert sweep.parse_axis("side=left,right") == ("side", ["left", "right"])
    assert len(sweep.grid({"a": [1, 2, 3], "b": [4, 5]})) == 6


# --- the stored Fig. 3.3 cost map ---------------------------------------------------------------

SIDES = ("left", "right")


def _stored(side):
    from rollingrobots.ball.obstacle import cost_map

    return cost_map.load_sweep(side)


def _near(points, center):
    return min(points, key=lambda p: np.hypot(p["set"]["obstacle_x"] - center[0], p["set"]["obstacle_y"] - center[1]))


@pytest.mark.parametrize("side", SIDES)
def test_stored_fig33_points_are_what_the_pipeline_computes(side):
    """A stored point of the chapter's cost map (data/sweeps/pr-fig3.3/SIDE/), recomputed here by
    ``catalogue.reproduce`` with the point's settings -- the call the sweep's task makes, in a
    process that has solved no lattice node before (the sweep's worker had, for other points):
    the solved point nearest the side's reference that needed a continuation step.  The left
    side starts from the stored warm start, which
    ``test_pr_fig33.py::test_whole_pipeline_from_nothing_reaches_the_stored_solution`` reproduces
    from nothing; the right side's reference is ``mirrored_reference`` from it (the height down
    to no obstacle, the radius up at the mirrored centre).
    Tolerances: the cost to 1e-7 relative and the clearance to 1e-6 (the same code on another
    machine may round differently; on this one they are equal)."""
    from rollingrobots import catalogue
    from rollingrobots.ball.obstacle import sides

    stored = _stored(side)
    if stored is None:
        pytest.skip(f"no stored {side}-side sweep")
    ok = [p for p in stored["points"] if p["ok"] and p["numbers"]["position_steps"] >= 1]
    ref = ok[0]["numbers"]["reference_center"]
    # not the reference's own centre (the grid's 0.5499999999999999 is 1e-16 from Fig. 3.3's 0.55)
    ok = [p for p in ok if np.hypot(p["set"]["obstacle_x"] - ref[0], p["set"]["obstacle_y"] - ref[1]) > 1e-6]
    p = _near(ok, ref)
    sides._NODES.clear()
    a, b = catalogue.reproduce(stored["id"], **p["set"]).numbers, p["numbers"]
    assert a["side_taken"] == b["side_taken"] and a["obstacle"] == b["obstacle"]
    assert a["position_steps"] == b["position_steps"]
    assert abs(a["cost"] - b["cost"]) <= 1e-7 * abs(b["cost"])
    np.testing.assert_allclose(a["min_clearance"], b["min_clearance"], atol=1e-6)
    assert abs(a["cost"] - 9.682) > 0.01           # the obstacle moved: not Fig. 3.3's cost


def test_the_sweeps_right_side_is_on_section_1s_right_branches_about_the_0195_fold():
    """The right side of the stored sweep starts from the branches chapter's near right family's reference
    (the mirrored centre) and, on the branches chapter's line (the perpendicular through Fig. 3.3's centre),
    stays on that family below trace 1's fold at s = 0.1946 (above it, where two right-passing
    solutions exist, it is on one of the branches chapter's two branches and 1 % from it, more from the
    other): at every solved centre below the fold its cost is that of the branches chapter's near
    right family (trace 2, pseudo-arclength in s: another continuation, sharing the TPBVP's
    right-hand side and solve_bvp) together with the branch beyond trace 1's fold at s = 0.1946,
    to 1 % (both at tolerance 1e-4, the branches chapter's linearly interpolated between points up to
    0.03 apart).  That branch is the near family: trace 1's points after its fold agree with
    trace 2's where both have points (0.26 <= s <= 0.37) to 1 %, and the far branch (trace 1
    before its fold) costs at least 3 % less there, so the 1 % decides the branch."""
    from rollingrobots.ball.obstacle import cost_map
    from rollingrobots.ball.ball_maneuver import BallManeuver
    from rollingrobots.ball.obstacle.branches_cache import load_cache

    stored = _stored("right")
    assert stored is not None, "the stored right-side sweep is missing (data/sweeps/pr-fig3.3/right/)"
    cache = load_cache()
    tid, S, C = cache["trace_id"], cache["trace_s"], cache["trace_cost"]
    f1 = [int(f) for f in cache["fold_index"] if tid[f] == 1]
    assert len(f1) == 1 and S[f1[0]] == pytest.approx(0.1946, abs=1e-4)
    one = np.flatnonzero(tid == 1)
    pre, post = one[one <= f1[0]], one[one >= f1[0]]
    near = np.flatnonzero(tid == cost_map.NEAR_TRACE)
    near = near[near >= max(int(f) for f in cache["fold_index"] if tid[f] == cost_map.NEAR_TRACE)]
    both = (S[post] >= 0.26) & (S[post] <= S[near].max())
    o = np.argsort(S[near])
    c_near = np.interp(S[post][both], S[near][o], C[near][o])
    assert both.sum() >= 4
    np.testing.assert_allclose(C[post][both], c_near, rtol=1e-2)
    op = np.argsort(S[pre])
    c_far = np.interp(S[post][both], S[pre][op], C[pre][op])
    assert np.all(c_far < 0.97 * C[post][both])
    man = BallManeuver.from_json(kind="tanh")
    g = {"right": cost_map.grid_of(stored)}
    rows = [r for r in cost_map.perpendicular_costs(g, man) if r["right_status"] == "solved"]
    below = [r for r in rows if r["s"] < S[f1[0]]]
    assert len(below) >= 4, rows
    for r in below:                    # one right-passing solution there: the near family
        assert r["right"] == pytest.approx(r["right_section1"], rel=1e-2), r
    for r in rows:                     # above the fold two: the sweep is on one of them
        if r["s"] > S[f1[0]]:
            d = [abs(r["right"] - r[k]) / r[k] for k in ("right_section1", "right_far_section1")]
            assert min(d) < 1e-2 < max(d), r


def test_a_stored_failed_fig33_point_fails_again_with_its_message():
    """The failed point of the stored left-side sweep nearest its reference (a side's solution
    lost on the way, :class:`~rollingrobots.ball.obstacle.sides.SideLost`; not a point that a
    stopped sweep did not run, ``NotComputed``), recomputed in a fresh process state: it fails
    again, with the stored error text."""
    from rollingrobots import catalogue
    from rollingrobots.ball.obstacle import sides

    stored = _stored("left")
    if stored is None:
        pytest.skip("no stored left-side sweep")
    failed = [p for p in stored["points"] if not p["ok"] and not p["error"].startswith("NotComputed")]
    if not failed:
        pytest.skip("every point of the stored left-side sweep was solved")
    p = _near(failed, (0.55, 0.4))
    assert p["error"].startswith("SideLost: the left-side solution could not be continued"), p["error"]
    sides._NODES.clear()
    with pytest.raises(sides.SideLost) as exc:
        catalogue.reproduce(stored["id"], **p["set"])
    assert f"SideLost: {exc.value}" == p["error"]


def test_path_step_is_validated_and_its_lattice_path_is_the_grid():
    """``path_step`` (pr-fig3.3) rejects a negative value naming the range; the lattice path
    from Fig. 3.3's centre walks v_1, then v_2, through the 0.05 grid's nodes (by hand)."""
    from rollingrobots import catalogue
    from rollingrobots.ball.obstacle import sides

    with pytest.raises(ValueError, match=r"path_step = -0.1 is out of range \(valid range: path_step >= 0"):
        catalogue.validate("pr-fig3.3", {"path_step": -0.1})
    path = sides.lattice_path([0.55, 0.4, 0.2, 20.0], [0.35000000000000003, 0.3, 0.2, 20.0], 0.05)
    assert [w[:2].tolist() for w in path] == [[0.5, 0.4], [0.45, 0.4], [0.4, 0.4], [0.35, 0.4], [0.35, 0.35],
                                              [0.35, 0.3]]
    assert [w[:2].tolist() for w in sides.lattice_path([0.55, 0.4, 0.2, 20.0], [0.3, 0.7, 0.2, 20.0],
                                                                 0.0)] == [[0.3, 0.7]]
