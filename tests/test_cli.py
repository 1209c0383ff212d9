"""The command line: list, reproduce --json/--export, exit codes and messages."""

import json
import subprocess
import sys

import numpy as np
import pytest

from rollingrobots import registry


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "rollingrobots", *args], capture_output=True, text=True, cwd=cwd)


def test_list_shows_every_id_with_status():
    res = run("list")
    assert res.returncode == 0
    for e in registry.ENTRIES:
        assert e.id in res.stdout
    line = next(ln for ln in res.stdout.splitlines() if ln.startswith("ohsawa-kinematics "))
    assert "reproduced" in line and "chapters/ohsawa_kinematics" in line


def test_reproduce_json_and_export(tmp_path):
    export = tmp_path / "traj.npz"
    res = run("reproduce", "ohsawa-kinematics", "--json", "--fast", "--out", str(tmp_path), "--export", str(export))
    assert res.returncode == 0, res.stderr
    numbers = json.loads(res.stdout)            # stdout is exactly one JSON object
    assert abs(numbers["c"] - 0.3 / (2 * 0.8 * 6)) < 1e-15
    assert set(numbers) >= {"params", "c", "straight_roll_x_final", "slalom", "max_constraint_residuals"}
    out = tmp_path / "ohsawa-kinematics"
    for ext in ("png", "svg"):
        assert (out / f"ohsawa-kinematics-trajectory.{ext}").stat().st_size > 1000
    assert json.loads((out / "numbers.json").read_text()) == numbers
    with np.load(export) as z:
        assert set(z.files) == {"t", "phi", "u", "quat", "R", "x", "psi", "omega", "xdot", "params"}
        assert z["quat"].shape == (len(z["t"]), 4) and z["R"].shape == (len(z["t"]), 3, 3)
        assert json.loads(str(z["params"]))["rho"] == 0.3


def test_unknown_id_exits_2_and_lists_valid_ids():
    res = run("reproduce", "no-such-id")
    assert res.returncode == 2
    assert "unknown result id 'no-such-id'" in res.stderr
    assert all(i in res.stderr for i in registry.ids())


def test_invalid_parameter_exits_2_naming_it():
    res = run("reproduce", "ohsawa-kinematics", "--set", "rho=-1", "--fast", "--out", "/tmp/rr-cli-test")
    assert res.returncode == 2
    assert "rho = -1.0 is out of range (valid range: rho > 0)" in res.stderr
    res = run("reproduce", "ohsawa-kinematics", "--set", "mass=1", "--fast", "--out", "/tmp/rr-cli-test")
    assert res.returncode == 2 and "unknown parameter(s) ['mass']" in res.stderr


def test_not_yet_reproduced_exits_3(monkeypatch, capsys):
    """Every real entry is reproduced by now, so a 'not yet' entry is registered for the test."""
    from rollingrobots import cli

    pending = registry.Entry("test-pending", "fiori", "Eq. (0)", "a result still to do", "not yet")
    monkeypatch.setitem(registry._BY_ID, pending.id, pending)
    assert cli.main(["reproduce", pending.id]) == 3
    assert "test-pending (Eq. (0)) is not reproduced yet (status: not yet)" in capsys.readouterr().err


def test_fiori_parameters_are_validated():
    """Fiori's entries take Sec. 5.2's parameters; bad overrides name the value and the valid range."""
    res = run("reproduce", "fiori-equilibria", "--set", "l=0.5", "--fast", "--out", "/tmp/rr-cli-test")
    assert res.returncode == 2 and "pendulum length l = 0.5 exceeds the shell radius r = 0.3" in res.stderr
    res = run("reproduce", "fiori-eom", "--set", "m_P=0", "--fast", "--out", "/tmp/rr-cli-test")
    assert res.returncode == 2 and "parameter m_P = 0.0 is out of range (valid range: > 0)" in res.stderr
    res = run("reproduce", "fiori-eom", "--set", "mass=1", "--fast", "--out", "/tmp/rr-cli-test")
    assert res.returncode == 2 and "unknown parameter(s) ['mass']; valid: m_S, r, m_b, b, m_h, h, m_P, l, g" in res.stderr
