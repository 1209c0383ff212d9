"""Moved to :mod:`rollingrobots.ball.obstacle.map_edges`; this alias goes when the catalogue names the new path."""

import sys

from rollingrobots.ball.obstacle import map_edges as _moved

sys.modules[__name__] = _moved
