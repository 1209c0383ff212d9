"""The catalogue: every reproducible result of the book, collected from the model packages.

Each model package declares its registry entries beside its run functions
(``rollingrobots.<model>.entries``: an :class:`~rollingrobots.registry.Entry` with its ledger
items, criteria and ``--set`` settings); this module only assembles them, in the papers' order,
into one :class:`~rollingrobots.registry.Registry`.  The CLI (``python -m rollingrobots``), the
chapters and the tests all call :func:`reproduce`, so they cannot disagree.  Adding a result
touches its own package, its chapter and its tests; a new model package adds one line here.

>>> get("ohsawa-kinematics").status
'reproduced'
>>> [r["verdict"] for r in get("ohsawa-thm4.1").ledger_rows()]
['statement reproduced, proof flawed']
>>> get("no-such-id")
Traceback (most recent call last):
...
rollingrobots.registry.UnknownResult: unknown result id 'no-such-id'
>>> [s.name for s in settings_for("ohsawa-fig5")]
['r', 'rho', 'h', 'w', 'I_s', 'J', 'alpha', 'beta']
>>> validate("ohsawa-kinematics", {"rho": 0.25})
{'rho': 0.25}
>>> validate("fiori-inertia", {"zz": 1.0})  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
rollingrobots.settable.UnknownSetting: unknown parameter(s) ['zz'] for fiori-inertia...
"""

from __future__ import annotations

from rollingrobots import registry, settable
from rollingrobots.ball import entries as _ball
from rollingrobots.ball.obstacle import entries as _obstacle
from rollingrobots.sphero import entries as _sphero
from rollingrobots.yoke import entries as _yoke

__all__ = ["ENTRIES", "NO_SETTINGS", "ids", "get", "reproduce", "settings_for", "describe", "validate",
           "check_entries", "status_page_myst"]

#: Every entry, in the papers' order: Ohsawa, Putkaradze & Rogers (the obstacle problem last), Fiori.
ENTRIES: list[registry.Entry] = [*_sphero.ENTRIES, *_ball.ENTRIES, *_obstacle.ENTRIES, *_yoke.ENTRIES]

_REGISTRY = registry.Registry(ENTRIES)

#: ids that take no settings, and why (shown in the error and in ``reproduce ID --help``).
NO_SETTINGS = {e.id: e.no_settings for e in ENTRIES if e.no_settings is not None}


def ids() -> list[str]:
    """Every registered id, in the papers' order."""
    return _REGISTRY.ids()


def get(result_id: str) -> registry.Entry:
    """The entry of ``result_id``; :class:`~rollingrobots.registry.UnknownResult` if there is none."""
    return _REGISTRY.get(result_id)


def reproduce(result_id: str, *, fast: bool | None = None, **params) -> registry.Reproduction:
    """Recompute a registered result (:meth:`rollingrobots.registry.Registry.reproduce`)."""
    return _REGISTRY.reproduce(result_id, fast=fast, **params)


def settings_for(result_id: str) -> list[settable.Setting]:
    """Every name ``--set`` accepts for ``result_id``, in display order."""
    return settable.settings_for(get(result_id))


def describe(result_id: str) -> str:
    """The settable names of ``result_id`` as an aligned table (name, valid range, default, meaning)."""
    return settable.describe(get(result_id))


def validate(result_id: str, params: dict) -> dict:
    """``params`` checked against the settings of ``result_id``, as the run function's keywords."""
    return settable.validate(get(result_id), params)


def check_entries(rows: dict | None = None) -> list[str]:
    """What breaks the registry's rules in any entry (:func:`rollingrobots.registry.check_entries`)."""
    return _REGISTRY.check(rows)


def status_page_myst() -> str:
    """The book's reproduction-status page (:func:`rollingrobots.registry.status_page_myst`)."""
    return registry.status_page_myst(ENTRIES)
