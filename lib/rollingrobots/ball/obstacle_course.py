"""Moved to :mod:`rollingrobots.ball.obstacle.course`; this alias goes when the catalogue names the new path."""

import sys

from rollingrobots.ball.obstacle import course as _moved

sys.modules[__name__] = _moved
