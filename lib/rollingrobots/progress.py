"""Progress bars on stderr for long runs (multistart, continuation, sweeps, direct
transcription, long simulations).

One place decides whether a bar is drawn, so every driver behaves the same way:

- bars go to **stderr** only, so ``--json`` output on stdout is never mixed with them;
- a bar is silent when stderr is not a terminal (the book build, CI, a pipe) and when the
  user asked for quiet (``reproduce ... --quiet`` sets ``ROLLINGROBOTS_QUIET=1``).

The bars are tqdm's (a maintained library; no hand-written bars).

>>> import os; os.environ["ROLLINGROBOTS_QUIET"] = "1"
>>> enabled()
False
>>> [k for k in progress(range(3), desc="multistart")]
[0, 1, 2]
>>> del os.environ["ROLLINGROBOTS_QUIET"]
"""
from __future__ import annotations

import os
import sys
from typing import Iterable

from tqdm import tqdm

QUIET_ENV = "ROLLINGROBOTS_QUIET"


def enabled() -> bool:
    """True when a bar should be drawn: stderr is a terminal and quiet was not asked for."""
    if os.environ.get(QUIET_ENV, "") not in ("", "0"):
        return False
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):   # a closed or replaced stderr
        return False


def progress(iterable: Iterable | None = None, *, total: int | None = None,
             desc: str | None = None, unit: str = "it", leave: bool = False) -> tqdm:
    """A tqdm bar on stderr, disabled unless :func:`enabled`.

    Use it as tqdm: iterate over it, or call ``update(n)`` and ``set_postfix(...)``
    (e.g. a continuation step's parameter and residual) on a manual bar.
    """
    return tqdm(iterable, total=total, desc=desc, unit=unit, leave=leave,
                file=sys.stderr, disable=not enabled(), dynamic_ncols=True)
