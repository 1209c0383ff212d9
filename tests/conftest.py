import os

import numpy as np
import pytest

# Chapters and reproductions in the test suite run in fast mode (coarse grids).
os.environ.setdefault("ROLLINGROBOTS_FAST", "1")
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)
