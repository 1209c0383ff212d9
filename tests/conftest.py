import os

import numpy as np
import pytest

# Chapters and reproductions in the test suite run in fast mode (coarse grids).
os.environ.setdefault("ROLLINGROBOTS_FAST", "1")
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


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
