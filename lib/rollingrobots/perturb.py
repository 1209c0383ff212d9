"""One switch that perturbs every iterative solve's starting guess at the level of rounding.

A solve whose solution is isolated and well conditioned lands on the same answer (to its
tolerance times its conditioning) from any guess close enough; one that is not (solutions on
a curve, a flat minimum) lands somewhere else, and another machine's rounding would move it
the same way.  ``make test-portable`` (``tools/portability.py``) re-executes the book with

    ROLLINGROBOTS_PERTURB_GUESS=1e-12

set, and the library's solver wrappers (least squares, root finding, ``solve_bvp``, the
direct transcription's IPOPT, the continuation's first point, the multistarts) pass their
starting guess through :func:`perturb_guess`.  This module is the only reader of the variable.

Unset, empty or ``0`` (the default): :func:`perturb_guess` returns its argument itself, so
nothing changes, bit for bit.  Set to ``eps`` (a float in (0, 1e-3]): every entry x_i becomes
x_i (1 + eps u_i), u_i uniform in [-1, 1]; an entry that is exactly 0 becomes eps u_i m, with m
the largest |x_j| of the array (1 if all are 0), so zeros move too, at the array's own scale.
The u_i are seeded by ``where`` (the solver's name) and the bytes of the guess itself, so one
guess always gets the same perturbation, whatever ran before it (repeatable, order independent).

>>> import numpy as np, os
>>> x = np.array([1.0, -2.0, 0.0])
>>> os.environ.pop(ENV, None) and None
>>> perturb_guess(x, "doc") is x
True
>>> os.environ[ENV] = "1e-12"
>>> y = perturb_guess(x, "doc")
>>> bool(np.all(np.abs(y - x) <= 1e-12 * 2.0)), bool(np.all(y != x))
(True, True)
>>> bool(np.array_equal(y, perturb_guess(x, "doc")))
True
>>> del os.environ[ENV]
"""

from __future__ import annotations

import os
import zlib

import numpy as np

__all__ = ["ENV", "MAX_RELATIVE", "perturbation", "perturb_guess", "moved"]

ENV = "ROLLINGROBOTS_PERTURB_GUESS"

# A switch for rounding-level perturbations: larger values would test a different claim (the
# basin of attraction), so they are refused rather than silently accepted.
MAX_RELATIVE = 1e-3


def perturbation() -> float:
    """The relative size eps read from ``ROLLINGROBOTS_PERTURB_GUESS`` (0.0 when unset or empty).

    Raises ``ValueError`` naming the value when it is not a number in [0, MAX_RELATIVE].
    """
    raw = os.environ.get(ENV, "").strip()
    if not raw:
        return 0.0
    try:
        eps = float(raw)
    except ValueError:
        raise ValueError(f"{ENV} = {raw!r} is not a number (valid range: 0 <= eps <= {MAX_RELATIVE:g}, "
                         f"e.g. 1e-12)") from None
    if not (0.0 <= eps <= MAX_RELATIVE):
        raise ValueError(f"{ENV} = {raw!r} is out of range (valid range: 0 <= eps <= {MAX_RELATIVE:g})")
    return eps


def perturb_guess(x, where: str):
    """``x`` itself when the switch is off; else a float copy with every entry moved by eps relative.

    ``where`` names the solver (it seeds the perturbation together with the guess's bytes).
    """
    eps = perturbation()
    if eps == 0.0:
        return x
    a = np.array(x, dtype=float)          # a copy: the caller's guess is never modified in place
    return moved(a, eps, zlib.crc32(a.tobytes(), zlib.crc32(where.encode())))


def moved(x, eps: float, seed: int) -> np.ndarray:
    """A float copy of ``x`` with every entry moved by ``eps`` relative as described above (zeros at
    the array's largest |x_j|), the directions drawn from ``seed``: the perturbation of
    :func:`perturb_guess`, for a caller that moves a guess on purpose (a stated multistart).

    >>> moved([2.0, 0.0], 0.0, 1).tolist(), bool(abs(moved([2.0, 0.0], 1e-9, 1)[1]) <= 2e-9)
    ([2.0, 0.0], True)
    """
    a = np.array(x, dtype=float)
    u = np.random.default_rng(seed).uniform(-1.0, 1.0, a.shape)
    finite = np.abs(a[np.isfinite(a)])
    scale = float(finite.max()) if finite.size and finite.max() > 0 else 1.0
    return a + eps * u * np.where(a == 0.0, scale, np.abs(a))
