"""What ``--set NAME=VALUE`` may change: the types, the lookup and the validation, for any entry.

One contract for every entry of the registry (:mod:`rollingrobots.registry`), declared by the
entry itself in its model package (``Entry(..., settings=...)`` in ``rollingrobots.<model>.entries``):

* an entry that depends on a model accepts that model's parameters (and the reproduction uses them);
  a few take settings of their own (a loop size, an integrator switch);
* an entry whose result is symbolic (true for every parameter value) or that depends on no model
  takes none, and says why (``Entry(..., no_settings=REASON)``);
* an unknown name raises :class:`UnknownSetting` (a ``ValueError``) listing the valid names
  with their ranges and defaults; a value outside its range raises ``ValueError`` naming the
  value and the range.  The models' own constructors check the relations between parameters
  (a rail inside the ball, the pendulum shorter than the shell radius).

An entry's ``settings`` is a function returning :class:`SettingGroup` objects, called when asked, so the
defaults are read from where the reproductions read them (the data files, the run function's
signature) and the listing cannot drift from what runs.  This module names no model.

>>> from rollingrobots.registry import Entry
>>> e = Entry("x-example", "ohsawa", "(1)", "an example", run="math:hypot",
...           settings=lambda: [flat([positive("rho", 0.3, "wheel radius")])])
>>> validate(e, {"rho": "0.25"})
{'rho': 0.25}
>>> validate(e, {"zz": 1.0})  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
rollingrobots.settable.UnknownSetting: unknown parameter(s) ['zz'] for x-example...
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass, field

__all__ = ["Setting", "SettingGroup", "UnknownSetting", "flat", "positive", "flag", "from_signature",
           "groups", "settings_for", "validate", "describe"]


class UnknownSetting(ValueError):
    """A ``--set`` name that the id does not take."""


@dataclass(frozen=True)
class Setting:
    """One settable name: ``low``/``high`` bound it (``low_inclusive``: >= instead of >);
    ``kind`` is ``real``, ``int``, ``flag`` (0 or 1) or ``choice`` (one of the strings ``choices``,
    e.g. ``pairing = physical or trace``).

    >>> Setting("pairing", "physical", "torque pairing", kind="choice",
    ...         choices=("physical", "trace")).check("trace")
    'trace'
    >>> Setting("pairing", "physical", "torque pairing", kind="choice",
    ...         choices=("physical", "trace")).check("phys")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: parameter pairing = 'phys' is out of range (valid range: pairing = ...)
    """

    name: str
    default: float | int | None
    meaning: str
    low: float | None = None
    low_inclusive: bool = False
    high: float | None = None
    kind: str = "real"
    choices: tuple[str, ...] = ()

    @property
    def range(self) -> str:
        if self.kind == "choice":
            return f"{self.name} = " + " or ".join(self.choices)
        if self.kind == "flag":
            return f"{self.name} = 0 or 1"
        parts = []
        if self.low is not None:
            parts.append(f"{self.name} {'>=' if self.low_inclusive else '>'} {self.low:g}")
        if self.high is not None:
            parts.append(f"{self.name} < {self.high:g}")
        text = " and ".join(parts) if parts else f"{self.name} finite"
        return f"integer {text}" if self.kind == "int" else text

    def check(self, value) -> float | int:
        """``value`` converted to the setting's kind; ``ValueError`` naming it and the range if invalid."""
        bad = ValueError(f"parameter {self.name} = {value!r} is out of range (valid range: {self.range})")
        if self.kind == "choice":
            if str(value) not in self.choices:
                raise bad
            return str(value)
        if isinstance(value, str):
            try:
                value = float(value)
            except ValueError:
                raise ValueError(f"parameter {self.name} = {value!r} must be a number "
                                 f"(valid range: {self.range})") from None
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise bad from None
        if not math.isfinite(v):
            raise bad
        if self.kind in ("int", "flag"):
            if v != int(v) or (self.kind == "flag" and v not in (0, 1)):
                raise bad
            v = int(v)
        if self.low is not None and (v < self.low or (v == self.low and not self.low_inclusive)):
            raise bad
        if self.high is not None and v >= self.high:
            raise bad
        return v


def positive(name, default, meaning, inclusive=False) -> Setting:
    """A positive real (``inclusive``: zero allowed)."""
    return Setting(name, default, meaning, low=0.0, low_inclusive=inclusive)


def flag(name, meaning) -> Setting:
    """A switch, 0 (the default) or 1."""
    return Setting(name, 0, meaning, kind="flag")


def from_signature(name, meaning) -> Setting:
    """A positive real whose default is the run function's keyword default (``alpha=7 pi`` of a loop)."""
    return Setting(name, None, meaning, low=0.0)


@dataclass(frozen=True)
class SettingGroup:
    """Settings and how their checked values reach the run function: ``to_kwargs(values)`` returns the
    keywords to pass (``None``: the values as keywords, under their own names)."""

    settings: tuple
    to_kwargs: object = field(default=None, compare=False, repr=False)

    def kwargs(self, values: dict) -> dict:
        return dict(values) if self.to_kwargs is None else self.to_kwargs(values)


def flat(settings) -> SettingGroup:
    """Settings passed to the run function as keywords of the same names."""
    return SettingGroup(tuple(settings))


def groups(entry) -> list[SettingGroup]:
    """The entry's setting groups (none for an entry that takes no settings)."""
    if entry.no_settings is not None:
        return []
    if entry.settings is None:
        raise KeyError(f"{entry.id}: no --set declaration (its Entry declares neither settings nor no_settings)")
    return list(entry.settings())


def _fill_defaults(entry, settings: list[Setting]) -> list[Setting]:
    """Defaults left None come from the run function's signature (``alpha=7 pi`` of ``fig5``)."""
    if not entry.run or all(s.default is not None for s in settings):
        return settings
    sig = inspect.signature(entry.run_function())
    return [s if s.default is not None else Setting(**{**s.__dict__, "default": sig.parameters[s.name].default})
            for s in settings]


def settings_for(entry) -> list[Setting]:
    """Every name ``--set`` accepts for ``entry``, in display order."""
    return _fill_defaults(entry, [s for group in groups(entry) for s in group.settings])


def describe(entry) -> str:
    """The settable names of ``entry`` as an aligned table (name, valid range, default, meaning)."""
    settings = settings_for(entry)
    if not settings:
        return f"{entry.id} takes no --set settings ({entry.no_settings or ''})"
    rows = [(s.name, s.range, f"{s.default:.6g}" if isinstance(s.default, float) else str(s.default), s.meaning)
            for s in settings]
    w = [max(len(r[i]) for r in rows + [("name", "valid range", "default", "")]) for i in range(3)]
    head = f"  {'name':<{w[0]}}  {'valid range':<{w[1]}}  {'default':<{w[2]}}  meaning"
    return "\n".join([f"settable with --set NAME=VALUE for {entry.id}:", head]
                     + [f"  {a:<{w[0]}}  {b:<{w[1]}}  {c:<{w[2]}}  {d}" for a, b, c, d in rows])


def validate(entry, params: dict) -> dict:
    """``params`` checked against the entry's settings and converted to the run function's keywords."""
    spec = groups(entry)
    known = {s.name: s for group in spec for s in group.settings}
    unknown = sorted(set(params) - set(known))
    if unknown:
        if not known:
            raise UnknownSetting(f"unknown parameter(s) {unknown} for {entry.id}; it takes no settings "
                                 f"({entry.no_settings})")
        raise UnknownSetting(f"unknown parameter(s) {unknown} for {entry.id}; valid names (range, default):\n"
                             + "\n".join(describe(entry).splitlines()[1:]))
    checked = {k: known[k].check(v) for k, v in params.items()}
    kwargs: dict = {}
    for group in spec:
        mine = {s.name: checked[s.name] for s in group.settings if s.name in checked}
        if mine:
            kwargs.update(group.kwargs(mine))
    return kwargs
