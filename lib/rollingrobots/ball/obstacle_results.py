"""Moved to :mod:`rollingrobots.ball.obstacle.results`; this alias goes when the catalogue names the new path."""

import sys

from rollingrobots.ball.obstacle import results as _moved

sys.modules[__name__] = _moved
