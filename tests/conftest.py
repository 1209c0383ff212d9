import os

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
