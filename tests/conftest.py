import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

# Chapters and reproductions in the test suite run in fast mode (coarse grids).
os.environ.setdefault("ROLLINGROBOTS_FAST", "1")
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


@pytest.fixture
def drawn_bars(monkeypatch):
    """``drawn_bars(module)``: progress bars forced on, as on a terminal (the tests' stderr is none), and
    every bar ``module`` makes through its ``_bar`` recorded in the list returned, to read its count,
    description and postfix."""
    from rollingrobots import progress

    def draw(module):
        bars = []

        def recorded(*args, **kwargs):
            bars.append(progress.progress(*args, **kwargs))
            return bars[-1]

        monkeypatch.setattr(progress, "enabled", lambda: True)
        monkeypatch.setattr(module, "_bar", recorded)
        return bars
    return draw


def pytest_terminal_summary(terminalreporter):
    """One line per chapter: which mode tests/test_chapters.py checked (issue 10 item 4)."""
    rows = []
    for reports in terminalreporter.stats.values():
        for rep in reports:
            props = dict(getattr(rep, "user_properties", ()) or ())
            if getattr(rep, "when", None) == "call" and "chapter_mode" in props:
                rows.append((rep.nodeid.rsplit("[", 1)[-1].rstrip("]"), props["chapter_mode"], rep.outcome))
    if rows:
        terminalreporter.section("chapters: which mode was checked")
        for name, mode, outcome in sorted(rows):
            terminalreporter.write_line(f"{name}: {mode} [{outcome}]")


def pytest_configure(config):
    # registered here, not in pyproject.toml's markers: the Makefile rebuilds the venv when pyproject.toml
    # changes (it is an input of the environment), and a marker is no reason to
    config.addinivalue_line("markers", "ledger(paper, *items, ids=None): the ledger items (data/ledger/PAPER.json) "
                                       "this test checks; ids= limits them to some instances of a parametrized test")


def pytest_collection_finish(session):
    """With ROLLINGROBOTS_LEDGER_DECLARED=PATH, write every collected test's ``ledger`` markers (as
    pytest sees them: function, class and module marks, and those of its ``pytest.param``), its
    callspec id and whether it is slow to PATH as JSON; tests/test_ledger_evidence.py compares them
    with the ledgers' evidence (rollingrobots.ledger_evidence.evidence_disagreements)."""
    out = os.environ.get("ROLLINGROBOTS_LEDGER_DECLARED")
    if not out:
        return
    rec = {}
    for item in session.items:
        callspec = getattr(item, "callspec", None)
        rec[item.nodeid] = {
            "markers": [{"args": list(m.args), "kwargs": dict(m.kwargs)} for m in item.iter_markers("ledger")],
            "param": callspec.id if callspec is not None else None,
            "slow": item.get_closest_marker("slow") is not None,
        }
    with open(out, "w") as f:
        json.dump(rec, f, default=repr)      # a marker argument JSON cannot hold is reported, not a crash


@pytest.fixture(scope="session")
def collection(tmp_path_factory) -> dict:
    """node id -> {"markers", "param", "slow"} for every test pytest collects in the repository: one
    ``pytest --collect-only`` in a subprocess with the hook above, shared by the ledger tests."""
    root = Path(__file__).resolve().parents[1]
    out = tmp_path_factory.mktemp("collect") / "declared.json"
    env = dict(os.environ, ROLLINGROBOTS_FAST="1", MPLBACKEND="Agg", ROLLINGROBOTS_LEDGER_DECLARED=str(out))
    res = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider"],
                         capture_output=True, text=True, cwd=root, env=env)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    rec = json.loads(out.read_text())
    assert "tests/test_ledger_evidence.py::test_ledger_and_markers_agree" in rec   # it saw the repository's tests
    return rec
