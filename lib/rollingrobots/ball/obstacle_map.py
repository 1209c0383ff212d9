"""Moved to :mod:`rollingrobots.ball.obstacle.cost_map`; this alias goes when the catalogue names the new path."""

import sys

from rollingrobots.ball.obstacle import cost_map as _moved

sys.modules[__name__] = _moved
