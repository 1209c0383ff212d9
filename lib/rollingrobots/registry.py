"""The registry's types: what a reproducible result is, and how its status follows from the ledger.

An :class:`Entry` has an id (``ohsawa-fig5``, ``fiori-sim1``, ...), the paper and item it
reproduces, the ledger items it covers, the chapter section that derives it, the errata entry (if
the paper disagrees), the function that recomputes it (``run``), the criteria its status rests on,
and the names ``--set`` may change (``settings``, :mod:`rollingrobots.settable`).  This module is
generic: it names no model.  Each model package declares its own entries beside its run functions
(``rollingrobots.<model>.entries``), and :mod:`rollingrobots.catalogue` assembles them for the CLI
(``python -m rollingrobots``), the chapters and the tests, which all call
:func:`rollingrobots.catalogue.reproduce`, so they cannot disagree.

An entry's status is not written by hand: it follows from the ledger's verdicts
(``data/ledger/*.json``, :mod:`rollingrobots.ledger`) on the items the entry
covers, by one rule, :func:`status_from_verdicts` (:data:`STATUS_RULE`), which the
status page and the Reproducing chapter state.

>>> e = Entry("ohsawa-example", "ohsawa", "Theorem 4.1", "an example entry",
...           ledger_items=L("ohsawa", "Theorem 4.1"), no_settings="an example")
>>> e.status
'statement reproduced, proof flawed'
>>> Entry("x", "nature", "(1)", "a paper that is not one of the three")
Traceback (most recent call last):
...
ValueError: x: paper 'nature' not in ['ohsawa', 'putkaradze-rogers', 'fiori']
"""

from __future__ import annotations

import functools
import importlib
from dataclasses import dataclass, field

from rollingrobots import ledger

__all__ = ["Entry", "Criterion", "Reproduction", "PAPERS", "STATUSES",
           "STATUS_MEANINGS", "STATUS_RULE", "STATUS_WITHOUT_VERDICTS", "BOOK", "BOOK_VERDICT",
           "status_from_verdicts", "status_rule_lines", "MissingLedgerRow", "problems", "check_entries",
           "L", "BOOK_ITEM", "ledger_line", "Registry", "status_page_myst",
           "UnknownResult", "NotReproducedYet"]

PAPERS = {
    "ohsawa": "Ohsawa, Geometric kinematic control of a spherical rolling robot (J. Nonlinear Sci. 2020)",
    "putkaradze-rogers": "Putkaradze & Rogers, On the optimal control of a rolling ball robot actuated by "
                         "internal point masses (2024)",
    "fiori": "Fiori, Lie-group modeling and simulation of a spherical robot ... (Robot. Auton. Syst. 2024)",
}

#: The statuses, and what each one means (documented on the status page and in reproducing.md).
STATUSES = ("reproduced", "reproduced up to a printed slip", "statement reproduced, proof flawed",
            "re-created with the book's parameters", "differs from paper", "not yet")
STATUS_MEANINGS = {
    "reproduced": "the paper's own setup (its equations, its parameters, its task) gave the paper's result, "
                  "within the bounds of the criteria listed",
    "reproduced up to a printed slip": "the paper's result, once printed slips of single marks (dots, primes, "
                                       "signs, rows) are corrected that the text cannot tell from slips of "
                                       "its extraction; the errata entry says where",
    "statement reproduced, proof flawed": "the statement holds within the criteria, but the printed proof (or "
                                          "the argument the result rests on) does not establish it; the "
                                          "errata entry says where it fails",
    "re-created with the book's parameters": "the paper's result could not be run as printed (parameters "
                                             "missing, a task judged out of the model's reach by the "
                                             "heuristic argument the reason gives, an ambiguous setup), or "
                                             "the paper poses no such task: the book chose its own and says "
                                             "why (the reason); the criteria then hold for the book's setup",
    "differs from paper": "the book's derivation disagrees with the printed paper; the criteria quantify the "
                          "disagreement and the errata entry says where and why",
    "not yet": "registered, not yet reproduced",
}

#: The one rule from the ledger to a status: the entry takes the status of the first verdict of
#: this list that one of its items has.  The order puts first what a reader must know before
#: using the result: an item not checked, then a disagreement with the paper, then a setup that
#: is the book's, then a flawed proof, then a slip that may be the extraction's.
STATUS_RULE = (
    ("not checked", "not yet"),
    ("erratum", "differs from paper"),
    ("re-created with the book's parameters", "re-created with the book's parameters"),
    ("statement reproduced, proof flawed", "statement reproduced, proof flawed"),
    ("printed slip, paper or extraction", "reproduced up to a printed slip"),
    ("reproduced", "reproduced"),
)
#: The status of an entry none of whose items has a verdict of the rule (no items, or definitions only).
STATUS_WITHOUT_VERDICTS = "not yet"

#: The "paper" of an item that is the book's own task (the papers pose none like it): it has no
#: ledger row, and counts with :data:`BOOK_VERDICT`.  Its entry gives the reason.
BOOK = "book"
BOOK_VERDICT = "re-created with the book's parameters"

if {v for v, _ in STATUS_RULE} | {"definition"} != set(ledger.VERDICTS) or \
        {s for _, s in STATUS_RULE} | {STATUS_WITHOUT_VERDICTS} != set(STATUSES):
    raise RuntimeError("STATUS_RULE must map every ledger verdict but 'definition' to a status of STATUSES")


def status_from_verdicts(verdicts) -> str:
    """The status of an entry whose items have these ledger verdicts (:data:`STATUS_RULE`).

    >>> status_from_verdicts(["reproduced", "definition",
    ...                       "printed slip, paper or extraction"])
    'reproduced up to a printed slip'
    >>> status_from_verdicts(["definition"])
    'not yet'
    """
    verdicts = list(verdicts)
    unknown = [v for v in verdicts if v not in ledger.VERDICTS]
    if unknown:
        raise ValueError(f"unknown verdict(s) {unknown}; the ledger's verdicts are {', '.join(ledger.VERDICTS)}")
    for verdict, status in STATUS_RULE:
        if verdict in verdicts:
            return status
    return STATUS_WITHOUT_VERDICTS


def status_rule_lines() -> list[str]:
    """The rule in words, one Markdown list line per step (the status page and reproducing.md)."""
    lines = [f"{k}. some item's verdict is *{v}*: the status is *{s}*;" for k, (v, s) in enumerate(STATUS_RULE, 1)]
    lines.append(f"{len(STATUS_RULE) + 1}. otherwise (no item, or definitions only): the status is "
                 f"*{STATUS_WITHOUT_VERDICTS}*.")
    return lines


class UnknownResult(KeyError):
    """Raised for an id that is not in the registry."""

    def __str__(self):
        return self.args[0]


class NotReproducedYet(RuntimeError):
    """Raised when asked to reproduce an entry whose status is 'not yet'."""


class MissingLedgerRow(LookupError):
    """A registry entry names a ledger item that has no row in data/ledger/."""

    def __str__(self):
        return self.args[0]


@dataclass
class Reproduction:
    """What a reproduction returns.

    ``numbers``: the key numbers (JSON-serialisable; what ``--json`` prints);
    ``figures``: name -> matplotlib Figure (saved as PNG and SVG);
    ``data``: name -> array, the data behind the figures (saved as ``data.npz``);
    ``export``: name -> array or str, what ``--export FILE.npz`` writes.
    """

    numbers: dict
    figures: dict = field(default_factory=dict)
    data: dict = field(default_factory=dict)
    export: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Criterion:
    """What a status rests on: a comparison and its bound, declared once.

    ``check`` is either ``CHAPTER:KEY``, a key number of ``tests/expected/CHAPTER.json`` (the bound
    is the one stored there with its provenance, and the chapter test enforces it in CI), or a
    pytest node id ``tests/test_X.py::test_Y``, whose bound is stated in ``bound``.
    """

    claim: str
    check: str
    bound: str | None = None

    @property
    def is_key_number(self) -> bool:
        return "::" not in self.check

    def expected_spec(self) -> dict:
        """The stored bound of a key-number criterion (``tests/expected/CHAPTER.json``)."""
        import json

        from rollingrobots import paths

        chapter, key = self.check.split(":", 1)
        return json.loads((paths.REPO_ROOT / "tests" / "expected" / f"{chapter}.json").read_text())[key]

    def describe(self) -> str:
        """The comparison and its bound in words, e.g. ``max_holonomic_residual <= 1e-12``."""
        if not self.is_key_number:
            return f"{self.bound} (`{self.check}`)"
        key = self.check.split(":", 1)[1]
        try:
            spec = self.expected_spec()
        except (OSError, KeyError, ValueError):
            return f"`{key}` (bound in tests/expected/{self.check.split(':')[0]}.json)"
        if "max" in spec or "min" in spec:
            bounds = ([f"|{key}| <= {spec['max']:g}"] if "max" in spec else []) + \
                     ([f"{key} >= {spec['min']:g}"] if "min" in spec else [])
            text = " and ".join(bounds)
        elif "equals" in spec:
            text = f"{key} == {_short(spec['equals'])}"
        else:
            tol = " and ".join(f"{t} {spec[t]:g}" for t in ("atol", "rtol") if spec.get(t))
            text = f"{key} = {_short(spec['value'])}" + (f" within {tol}" if tol else " exactly")
        return f"{text} (`{self.check}`)"


def _short(v) -> str:
    text = repr(v) if not isinstance(v, float) else f"{v:.10g}"
    return text if len(text) <= 60 else text[:57] + "..."


@functools.lru_cache(maxsize=1)
def _ledger_rows() -> dict:
    """(paper, item) -> ledger row, for the ledger files present (an absent file leaves its items missing)."""
    return {(lg["paper"], r["item"]): r for lg in ledger.load_all(allow_missing=True) for r in lg["items"]}


def L(paper: str, *specs: str) -> tuple:
    """Ledger items of ``paper`` spelled as the ledger spells them; ``"(A.5)..(A.71)"`` is every
    required item from the first to the last, in the paper's order.

    >>> L("ohsawa", "(9a)..(10)", "Fig. 6")  # doctest: +NORMALIZE_WHITESPACE
    (('ohsawa', '(9a)'), ('ohsawa', '(9b)'), ('ohsawa', '(9c)'), ('ohsawa', '(10)'),
     ('ohsawa', 'Fig. 6'))
    """
    order = ledger.required_items(paper)
    out = []
    for spec in specs:
        first, _, last = spec.partition("..")
        for name in (first, last or first):
            if name not in order:
                raise ValueError(f"{name!r} is not an item of {paper} (spell it as the ledger does, e.g. "
                                 f"{order[0]!r})")
        i, j = order.index(first), order.index(last or first)
        if j < i:
            raise ValueError(f"{spec!r}: {last!r} comes before {first!r} in {paper}")
        out += [(paper, x) for x in order[i:j + 1]]
    return tuple(out)


def BOOK_ITEM(text: str) -> tuple:
    """The book's own task as an item (:data:`BOOK`): ``(("book", text),)``."""
    return ((BOOK, text),)


@dataclass(frozen=True)
class Entry:
    id: str
    paper: str
    item: str
    title: str
    ledger_items: tuple = ()        # ((ledger paper, item), ...) it covers; its status follows from their verdicts
    chapter: str | None = None      # docname of the chapter, e.g. "chapters/ohsawa_kinematics"
    label: str | None = None        # MyST label of the section deriving it
    errata: str | None = None       # label of the errata entry, if the paper disagrees
    run: str | None = None          # "module:function" returning a Reproduction
    reason: str | None = None       # why the book's own setup ("re-created with the book's parameters")
    criteria: tuple = ()            # the Criterion list the status rests on
    # what --set may change: a function returning the SettingGroups (rollingrobots.settable), called
    # when asked, so that the defaults are read where the run reads them (data files, its signature)
    settings: object = field(default=None, compare=False, repr=False)
    no_settings: str | None = None  # or why the entry takes none (a symbolic result, no model)

    def __post_init__(self):
        if self.paper not in PAPERS:
            raise ValueError(f"{self.id}: paper {self.paper!r} not in {list(PAPERS)}")
        if self.run is not None and (self.run.count(":") != 1 or not all(self.run.split(":"))):
            raise ValueError(f"{self.id}: run must be 'module:function', got {self.run!r}")
        if self.settings is not None and not callable(self.settings):
            raise ValueError(f"{self.id}: settings must be a function returning the SettingGroups")
        if self.settings is not None and self.no_settings is not None:
            raise ValueError(f"{self.id}: declare either settings (what --set may change) or no_settings "
                             f"(why it takes none), not both")
        for pair in self.ledger_items:
            if not (isinstance(pair, tuple) and len(pair) == 2 and all(isinstance(x, str) for x in pair)):
                raise ValueError(f"{self.id}: a ledger item is (paper, item), got {pair!r}")
            paper, item = pair
            if paper == BOOK:
                if not item.strip() or any(c in item for c in ",;:"):
                    raise ValueError(f"{self.id}: the book's item {item!r} must be a phrase without , ; or :")
            elif paper not in ledger.PAPERS:
                raise ValueError(f"{self.id}: ledger paper {paper!r} is not one of {', '.join(ledger.PAPERS)}"
                                 f" or {BOOK!r}")
            elif item not in ledger.required_items(paper):
                raise ValueError(f"{self.id}: {item!r} is not an item of the {paper} ledger")
        if len(set(self.ledger_items)) != len(self.ledger_items):
            raise ValueError(f"{self.id}: a ledger item is listed twice")

    def ledger_rows(self, rows: dict | None = None) -> list[dict]:
        """``[{"paper", "item", "verdict"}]`` of the items covered, verdicts read from the ledger
        (``rows``: (paper, item) -> row, default the files in data/ledger/); :class:`MissingLedgerRow`
        names an item without a row."""
        rows = _ledger_rows() if rows is None else rows
        out = []
        for paper, item in self.ledger_items:
            if paper == BOOK:
                out.append({"paper": paper, "item": item, "verdict": BOOK_VERDICT})
                continue
            row = rows.get((paper, item))
            if row is None:
                raise MissingLedgerRow(f"{self.id}: item {item!r} has no row in data/ledger/{paper}.json")
            out.append({"paper": paper, "item": item, "verdict": row["verdict"]})
        return out

    @property
    def status(self) -> str:
        """Derived, never written: :func:`status_from_verdicts` of the covered items' verdicts."""
        return status_from_verdicts(r["verdict"] for r in self.ledger_rows())

    def run_function(self):
        """The function ``run`` names (imported when first asked: the entries stay cheap to import)."""
        if self.run is None:
            raise NotReproducedYet(f"{self.id} ({self.item}) is not reproduced yet (status: {self.status})")
        module, func = self.run.split(":")
        return getattr(importlib.import_module(module), func)


def problems(entry: Entry, rows: dict | None = None) -> list[str]:
    """What breaks the registry's rules in ``entry`` given the ledger ``rows`` (default: data/ledger/)."""
    rows = _ledger_rows() if rows is None else rows
    try:
        covered = entry.ledger_rows(rows)
    except MissingLedgerRow as exc:
        return [str(exc)]
    status = status_from_verdicts(r["verdict"] for r in covered)
    out = []
    if status != "not yet" and not (entry.run and entry.chapter and entry.label):
        out.append(f"{entry.id}: a {status!r} entry needs run, chapter and label")
    if status != "not yet" and not entry.criteria:
        out.append(f"{entry.id}: a {status!r} entry needs the criteria its status rests on")
    if status != "not yet" and entry.settings is None and entry.no_settings is None:
        out.append(f"{entry.id}: a {status!r} entry declares its settings (what --set may change) or "
                   f"no_settings (why it takes none)")
    labels = {rows[(r["paper"], r["item"])]["errata"] for r in covered if r["paper"] != BOOK} - {None}
    if status in ("differs from paper", "statement reproduced, proof flawed", "reproduced up to a printed slip"):
        if entry.errata not in labels:
            out.append(f"{entry.id}: a {status!r} entry names the errata label of one of its items "
                       f"({', '.join(sorted(labels)) or 'none has one'}), got {entry.errata!r}")
    if (status == "re-created with the book's parameters") != bool(entry.reason):
        out.append(f"{entry.id}: a reason goes with (and only with) 're-created with the book's parameters' "
                   f"(the status is {status!r})")
    if any(r["paper"] == BOOK for r in covered) and not entry.reason:
        out.append(f"{entry.id}: the book's own task needs the reason")
    return out


def check_entries(entries, rows: dict | None = None) -> list[str]:
    """:func:`problems` of every entry of ``entries``, and an entry that covers no item."""
    out = []
    for e in entries:
        if not e.ledger_items:
            out.append(f"{e.id}: covers no ledger item (its status would be 'not yet' by default)")
        out += problems(e, rows)
    return out


class Registry:
    """The lookup of a list of entries: ``ids``, ``get``, ``reproduce``, ``check``, the status page.

    :mod:`rollingrobots.catalogue` makes the one of the book from every model's entries.

    >>> e = Entry("ohsawa-example", "ohsawa", "Theorem 4.1", "an example",
    ...           ledger_items=L("ohsawa", "Theorem 4.1"), no_settings="an example")
    >>> reg = Registry([e])
    >>> reg.ids()
    ['ohsawa-example']
    >>> reg.get("no-such-id")
    Traceback (most recent call last):
    ...
    rollingrobots.registry.UnknownResult: unknown result id 'no-such-id'
    """

    def __init__(self, entries):
        self.entries = list(entries)
        self._by_id = {e.id: e for e in self.entries}
        if len(self._by_id) != len(self.entries):
            dup = sorted({e.id for e in self.entries if sum(f.id == e.id for f in self.entries) > 1})
            raise RuntimeError(f"duplicate ids in the registry: {', '.join(dup)}")

    def ids(self) -> list[str]:
        return [e.id for e in self.entries]

    def get(self, result_id: str) -> Entry:
        try:
            return self._by_id[result_id]
        except KeyError:
            raise UnknownResult(f"unknown result id {result_id!r}") from None

    def reproduce(self, result_id: str, *, fast: bool | None = None, **params) -> Reproduction:
        """Recompute a registered result.  ``fast=None`` follows ``ROLLINGROBOTS_FAST``.

        ``params`` override the settable names of the id (:mod:`rollingrobots.settable`): an
        unknown name raises ``settable.UnknownSetting`` listing the valid names with their ranges
        and defaults; a value out of range raises ``ValueError`` naming it and the range.
        """
        from rollingrobots import paths, settable

        entry = self.get(result_id)
        if entry.run is None:
            entry.run_function()              # raises NotReproducedYet, naming the id and its status
        kwargs = settable.validate(entry, params)
        return entry.run_function()(fast=paths.fast_mode() if fast is None else fast, **kwargs)

    def check(self, rows: dict | None = None) -> list[str]:
        """:func:`check_entries` of every entry."""
        return check_entries(self.entries, rows)


#: How the status page writes an item that is the book's own task (``BOOK``).
BOOK_ITEM_PREFIX = "the book's task "


def ledger_line(entry: Entry) -> str:
    """The covered items grouped by verdict, as the status page lists them under the entry:
    ``ledger: VERDICT: ITEM, ITEM; VERDICT: ITEM`` (verdicts in the rule's order)."""
    rows = entry.ledger_rows()
    groups = []
    for verdict in [v for v, _ in STATUS_RULE] + ["definition"]:
        items = [(BOOK_ITEM_PREFIX + f'"{r["item"]}"') if r["paper"] == BOOK else r["item"]
                 for r in rows if r["verdict"] == verdict]
        if items:
            groups.append(f"{verdict}: {', '.join(items)}")
    return "ledger: " + ("; ".join(groups) if groups else "no items")


def status_page_myst(entries) -> str:
    """The book's reproduction-status page (MyST Markdown), generated from ``entries`` and the ledger.

    Raises ``RuntimeError`` listing :func:`check_entries`' problems (an item without a ledger row, a
    missing errata label or reason), so that the build cannot print a page the ledger contradicts."""
    entries = list(entries)
    bad = check_entries(entries)
    if bad:
        raise RuntimeError("the registry breaks its rules:\n  " + "\n  ".join(bad))
    lines = [
        "# Reproduction status",
        "",
        "This page is generated from the registry (`python -m rollingrobots status`) and the",
        "{ref}`ledger` at every build. Every figure, example and theorem of the three papers has an",
        "id; `python -m rollingrobots reproduce ID --json` recomputes it.",
        "",
        "## What the statuses mean",
        "",
    ]
    lines += [f"- *{s}*: {m}." for s, m in STATUS_MEANINGS.items()]
    lines += [
        "",
        "(sec-status-rule)=",
        "## How a status follows from the ledger",
        "",
        "No status is written by hand. Each id covers items of the ledger (equations, theorems,",
        "figures, spelled as the ledger spells them), and takes the status of the first verdict of",
        "this list that one of its items has:",
        "",
        *status_rule_lines(),
        "",
        "An item that is the book's own task (the papers pose none like it) has no ledger row and",
        "counts as *re-created with the book's parameters*; its id gives the reason. Under each",
        "paper's table, every id lists its items by verdict (`ledger: VERDICT: ITEM, ...`), so the",
        "page shows what its status follows from; `python -m rollingrobots list --json` gives the",
        "same as `ledger_items`.",
        "",
        "Each status rests on criteria declared once, in the registry, beside the entry: a comparison",
        "and its bound. A criterion is either a key number of a chapter, whose bound and provenance are",
        "stored in `tests/expected/CHAPTER.json` (the chapter test enforces it in CI, on the build's",
        "full-mode notebook), or a named unit test whose bound is stated here. The criteria are listed",
        "under each paper's table.",
        "",
    ]
    counts = {s: sum(e.status == s for e in entries) for s in STATUSES}
    # "; " between the counts: two status names contain a comma
    lines.append("Summary: " + "; ".join(f"{n} *{s}*" for s, n in counts.items()) + f" (of {len(entries)}).")
    lines.append("")
    for paper, title in PAPERS.items():
        lines += [f"## {title}", "", "| id | item | result | status | chapter | errata |", "|---|---|---|---|---|---|"]
        mine = [e for e in entries if e.paper == paper]
        for e in mine:
            chap = f"{{ref}}`section <{e.label}>`" if e.label else "--"
            err = f"{{ref}}`erratum <{e.errata}>`" if e.errata else "--"
            lines.append(f"| `{e.id}` | {e.item} | {e.title} | {e.status} | {chap} | {err} |")
        lines += ["", "Ledger items, criteria (and reasons):", ""]
        for e in mine:
            lines.append(f"- `{e.id}` ({e.status})" + (f": *reason*: {e.reason}." if e.reason else ":"))
            lines.append(f"  - {ledger_line(e)}")
            lines += [f"  - {c.claim}: {c.describe()}" for c in e.criteria]
        lines.append("")
    return "\n".join(lines)
