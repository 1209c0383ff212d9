"""Moved to :mod:`rollingrobots.ball.obstacle.cold_start`; this alias goes when the catalogue names the new path."""

import sys

from rollingrobots.ball.obstacle import cold_start as _moved

sys.modules[__name__] = _moved
