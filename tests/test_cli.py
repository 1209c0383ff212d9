"""The command line: list, reproduce --json/--export, exit codes and messages, one --set contract."""

import inspect
import importlib
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rollingrobots import catalogue, cli, registry, settable

RUNNABLE = [e.id for e in catalogue.ENTRIES if e.run]
REPO = Path(__file__).resolve().parents[1]


def run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "rollingrobots", *args], capture_output=True, text=True, cwd=cwd)


def test_list_shows_every_id_with_status():
    res = run("list")
    assert res.returncode == 0
    for e in catalogue.ENTRIES:
        assert e.id in res.stdout
    line = next(ln for ln in res.stdout.splitlines() if ln.startswith("ohsawa-kinematics "))
    assert "reproduced" in line and "chapters/ohsawa_kinematics" in line


def test_list_json_gives_status_and_ledger_items_and_the_status_follows_by_the_rule():
    """``list --json``: every id once, the keys of the text table and more, ``ledger_items`` with the
    verdicts of the ledger files, and each ``status`` the published rule applied to them."""
    res = run("list", "--json")
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)                 # stdout is exactly one JSON object
    assert [r["id"] for r in out["results"]] == catalogue.ids()
    # the rule as reproducing.md states it, by hand
    assert [(s["verdict"], s["status"]) for s in out["status_rule"]] == [
        ("not checked", "not yet"), ("erratum", "differs from paper"),
        ("re-created with the book's parameters", "re-created with the book's parameters"),
        ("statement reproduced, proof flawed", "statement reproduced, proof flawed"),
        ("printed slip, paper or extraction", "reproduced up to a printed slip"), ("reproduced", "reproduced")]
    assert out["status_without_verdicts"] == "not yet"
    rows = {(paper, r["item"]): r["verdict"] for paper in ("ohsawa", "pr", "fiori")
            for r in json.loads((REPO / "data" / "ledger" / f"{paper}.json").read_text())["items"]}
    for r in out["results"]:
        assert {"id", "paper", "item", "chapter", "status", "ledger_items"} <= set(r), r["id"]
        assert r["ledger_items"], r["id"]
        for li in r["ledger_items"]:
            assert list(li) == ["paper", "item", "verdict"]
            if li["paper"] == "book":                # the book's own task: no row, counts as re-created
                assert li["verdict"] == "re-created with the book's parameters" and r["reason"]
            else:
                assert li["verdict"] == rows[(li["paper"], li["item"])], (r["id"], li)
        verdicts = [li["verdict"] for li in r["ledger_items"]]
        expected = next((s["status"] for s in out["status_rule"] if s["verdict"] in verdicts),
                        out["status_without_verdicts"])
        assert r["status"] == expected, r["id"]
    by_id = {r["id"]: r for r in out["results"]}
    assert by_id["ohsawa-thm4.1"]["status"] == "statement reproduced, proof flawed"
    assert by_id["ohsawa-thm4.1"]["ledger_items"] == [
        {"paper": "ohsawa", "item": "Theorem 4.1", "verdict": "statement reproduced, proof flawed"}]
    # the text table shows the same status
    text = run("list").stdout
    for r in out["results"]:
        line = next(ln for ln in text.splitlines() if ln.startswith(r["id"] + " "))
        assert line.rstrip().endswith(r["status"]), line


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
    assert all(i in res.stderr for i in catalogue.ids())


def test_invalid_parameter_exits_2_naming_it():
    res = run("reproduce", "ohsawa-kinematics", "--set", "rho=-1", "--fast", "--out", "/tmp/rr-cli-test")
    assert res.returncode == 2
    assert "rho = -1.0 is out of range (valid range: rho > 0)" in res.stderr
    res = run("reproduce", "ohsawa-kinematics", "--set", "mass=1", "--fast", "--out", "/tmp/rr-cli-test")
    assert res.returncode == 2 and "unknown parameter(s) ['mass']" in res.stderr
    assert "rho > 0" in res.stderr and "0.3" in res.stderr           # the valid names with range and default


def test_not_yet_reproduced_exits_3(monkeypatch, capsys, tmp_path):
    """Every real entry is reproduced by now, so a 'not yet' entry is registered for the test."""
    pending = registry.Entry("test-pending", "fiori", "Eq. (0)", "a result still to do")   # covers no item yet
    monkeypatch.setitem(catalogue._REGISTRY._by_id, pending.id, pending)
    assert cli.main(["reproduce", pending.id, "--out", str(tmp_path)]) == 3
    assert "test-pending (Eq. (0)) is not reproduced yet (status: not yet)" in capsys.readouterr().err
    assert not (tmp_path / pending.id).exists()          # nothing written for a result that does not run


def test_fiori_parameters_are_validated():
    """Fiori's entries take Sec. 5.2's parameters; bad overrides name the value and the valid range."""
    res = run("reproduce", "fiori-equilibria", "--set", "l=0.5", "--fast", "--out", "/tmp/rr-cli-test")
    assert res.returncode == 2 and "pendulum length l = 0.5 exceeds the shell radius r = 0.3" in res.stderr
    res = run("reproduce", "fiori-eom", "--set", "m_P=0", "--fast", "--out", "/tmp/rr-cli-test")
    assert res.returncode == 2 and "parameter m_P = 0.0 is out of range (valid range: m_P > 0)" in res.stderr


# --- one --set contract for every id (issue 10 item 6) ----------------------------------------------


@pytest.mark.parametrize("result_id", RUNNABLE)
def test_unknown_setting_exits_2_and_lists_the_valid_names(result_id, capsys, tmp_path):
    """``--set zz=1`` is refused before anything runs, with every valid name, its range and its default."""
    assert cli.main(["reproduce", result_id, "--set", "zz=1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"unknown parameter(s) ['zz'] for {result_id}" in err
    assert "Traceback" not in err
    names = catalogue.settings_for(result_id)
    if not names:
        assert "takes no settings" in err and catalogue.NO_SETTINGS[result_id] in err
    for s in names:
        row = next((ln for ln in err.splitlines() if ln.split()[:1] == [s.name]), None)
        assert row is not None, f"{s.name} missing from the list"
        assert s.range in row
        default = f"{s.default:.6g}" if isinstance(s.default, float) else str(s.default)
        assert f"  {default}  " in row, f"{s.name}: default {default} missing from {row!r}"
    assert not (tmp_path / result_id).exists()


@pytest.mark.parametrize("result_id", RUNNABLE)
def test_help_lists_the_settable_names(result_id, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["reproduce", result_id, "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "--set NAME=VALUE" in out
    names = catalogue.settings_for(result_id)
    if not names:
        assert f"{result_id} takes no --set settings" in out
    for s in names:
        default = f"{s.default:.6g}" if isinstance(s.default, float) else str(s.default)
        assert any(ln.split()[:1] == [s.name] and s.range in ln and f"  {default}  " in ln
                   for ln in out.splitlines()), s.name


@pytest.mark.parametrize("result_id", RUNNABLE)
def test_every_setting_reaches_the_run_function(result_id):
    """Each settable name, converted by ``catalogue.validate``, binds to the run function's signature
    (so none can leak a TypeError), and values outside the declared range are refused."""
    entry = catalogue.get(result_id)
    module, func = entry.run.split(":")
    sig = inspect.signature(getattr(importlib.import_module(module), func))
    for s in catalogue.settings_for(result_id):
        kwargs = catalogue.validate(result_id, {s.name: s.default})
        sig.bind(fast=True, **kwargs)
        if s.low is not None:
            with pytest.raises(ValueError, match=rf"{s.name} = .* is out of range \(valid range: "):
                catalogue.validate(result_id, {s.name: s.low - (0 if not s.low_inclusive else 1)})


@pytest.mark.parametrize("result_id", RUNNABLE)
def test_unwritable_out_and_export_exit_2_with_one_line(result_id, capsys, tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("")
    assert cli.main(["reproduce", result_id, "--out", str(blocker / "sub")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: --out {blocker / 'sub' / result_id} cannot be written") and "\n" not in err
    assert cli.main(["reproduce", result_id, "--out", str(tmp_path / "o"),
                     "--export", str(tmp_path / "no-such-folder" / "x.npz")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --export") and "cannot be written" in err and "\n" not in err


def test_settings_are_used():
    """A setting changes what is computed: c of (7) follows rho (hand: c = rho I_s / (2 w (I_s + J)));
    the disk's and the yoke's parameters reach the models."""
    rep = catalogue.reproduce("ohsawa-kinematics", fast=True, rho=0.25)
    assert rep.numbers["c"] == pytest.approx(0.25 * 1.0 / (2 * 0.8 * 6.0), rel=1e-14)
    rep = catalogue.reproduce("pr-disk-free", fast=True, m1=0.2, d2=0.6)
    assert rep.numbers["params"]["masses"] == [0.2, 0.1] and rep.numbers["params"]["d"] == [0.3, 0.6, 0.3]
    rep = catalogue.reproduce("fiori-lagrangian", fast=True, m_P=3.0)
    assert rep.numbers["parameters"]["m_P"] == 3.0


def test_fiori_simulation_takes_the_models_parameters():
    """Simulation 2 with a heavier pendulum ends elsewhere (the robot's parameters reach the integrator)."""
    base = catalogue.reproduce("fiori-sim2", fast=True).numbers["q_final"]
    heavy = catalogue.reproduce("fiori-sim2", fast=True, m_P=2.0).numbers["q_final"]
    assert abs(heavy[1] - base[1]) > 1e-4
