"""The registry of reproducible results: every figure, example and theorem of the three papers.

Each :class:`Entry` has an id (``ohsawa-fig5``, ``fiori-sim1``, ...), the paper
and item it reproduces, the ledger items it covers, the chapter section that
derives it, the errata entry (if the paper disagrees) and the function that
recomputes it.  The CLI (``python -m rollingrobots``), the chapters and the tests
all call :func:`reproduce`, so they cannot disagree.

An entry's status is not written by hand: it follows from the ledger's verdicts
(``data/ledger/*.json``, :mod:`rollingrobots.ledger`) on the items the entry
covers, by one rule, :func:`status_from_verdicts` (:data:`STATUS_RULE`), which the
status page and the Reproducing chapter state.

>>> get("ohsawa-kinematics").status
'reproduced'
>>> [r["verdict"] for r in get("ohsawa-thm4.1").ledger_rows()]
['statement reproduced, proof flawed']
>>> get("no-such-id")
Traceback (most recent call last):
...
rollingrobots.registry.UnknownResult: unknown result id 'no-such-id'
"""

from __future__ import annotations

import functools
import importlib
from dataclasses import dataclass, field

from rollingrobots import ledger

__all__ = ["Entry", "Criterion", "Reproduction", "ENTRIES", "PAPERS", "STATUSES",
           "STATUS_MEANINGS", "STATUS_RULE", "STATUS_WITHOUT_VERDICTS", "BOOK", "BOOK_VERDICT",
           "status_from_verdicts", "status_rule_lines", "MissingLedgerRow", "problems", "check_entries",
           "L", "BOOK_ITEM", "ledger_line",
           "get", "reproduce", "UnknownResult", "NotReproducedYet"]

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
                                             "missing, a task out of the model's reach, an ambiguous setup), "
                                             "or the paper poses no such task: the book chose its own and "
                                             "says why (the reason); the criteria then hold for the book's "
                                             "setup",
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

    def __post_init__(self):
        if self.paper not in PAPERS:
            raise ValueError(f"{self.id}: paper {self.paper!r} not in {list(PAPERS)}")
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


def check_entries(entries=None, rows: dict | None = None) -> list[str]:
    """:func:`problems` of every entry (default: the registry), and an entry that covers no item."""
    out = []
    for e in ENTRIES if entries is None else entries:
        if not e.ledger_items:
            out.append(f"{e.id}: covers no ledger item (its status would be 'not yet' by default)")
        out += problems(e, rows)
    return out


def _e(*args, **kw):
    return Entry(*args, **kw)


C = Criterion

ENTRIES: list[Entry] = [
    # --- Ohsawa ----------------------------------------------------------------
    _e("ohsawa-kinematics", "ohsawa", "Eqs. (3)-(9), (13)-(15)",
       "Sphero kinematic control system, holonomic constraint and connection form",
       ledger_items=L("ohsawa", "(3)..(9c)", "(13)..(15)"),
       chapter="chapters/ohsawa_kinematics", label="sec-ohsawa-kinematics-reproduce",
       errata="errata-ohsawa-fig5-geometry",   # the caption's geometry; the kinematics never use it
       run="rollingrobots.sphero.results:kinematics",
       criteria=(C("a straight roll's endpoint against the hand value (0, r rho T / h)",
                   "ohsawa_kinematics:straight_roll_x_final"),
                 C("the slalom turns the robot (the heading psi = c (phi_1 - phi_2) of (7) moves; the "
                   "holonomic constraint itself holds by construction)", "ohsawa_kinematics:slalom_max_abs_psi"),
                 C("the rolling constraint of the ground contact along the slalom",
                   "ohsawa_kinematics:max_ground_contact_velocity"))),
    _e("ohsawa-curvature", "ohsawa", "Eqs. (16)-(17)", "Curvature of the principal connection",
       ledger_items=L("ohsawa", "(16)", "(17)"),
       chapter="chapters/ohsawa_geometry", label="sec-ohsawa-curvature", run="rollingrobots.sphero.results:curvature",
       criteria=(C("the curvature by the Cartan structure equation against the printed (16)-(17), at 20 random "
                   "shapes and parameter sets",
                   "tests/test_ohsawa_geometry.py::test_generated_curvature_matches_printed_16_17",
                   "equal within rtol 1e-12, atol 1e-15"),)),
    _e("ohsawa-thm4.1", "ohsawa", "Theorem 4.1", "Fiber controllability",
       ledger_items=L("ohsawa", "Theorem 4.1"),
       chapter="chapters/ohsawa_geometry", label="sec-ohsawa-thm41", errata="errata-ohsawa-thm41",
       run="rollingrobots.sphero.results:fiber_controllability",
       criteria=(C("the rank in g of the printed span condition {A_1, A_2, B} (the theorem needs 5)",
                   "ohsawa_geometry:rank_in_g_of_A1_A2_B"),
                 C("the rank on TQ of the brackets up to length 5 (controllability on Q)",
                   "ohsawa_geometry:rank_TQ_length_5"))),
    _e("ohsawa-fig5", "ohsawa", "Example 5.1, Eq. (18), Fig. 5", "Translational holonomy and the area rule",
       ledger_items=L("ohsawa", "Example 5.1", "(18)", "Fig. 5"),
       chapter="chapters/ohsawa_geometry", label="sec-ohsawa-fig5",
       errata="errata-ohsawa-ex51", run="rollingrobots.sphero.results:fig5",
       criteria=(C("the displacement by integrating the kinematics against the area rule's value",
                   "ohsawa_geometry:fig5_displacement_ode"),
                 C("the book's closed form of the area rule", "ohsawa_geometry:fig5_displacement_closed_form"),
                 C("the printed closed form minus the derived one",
                   "tests/test_ohsawa_geometry.py::test_printed_example51_formula_differs_exactly_by_the_spurious_term",
                   "exactly (SymPy) the spurious term r rho / (c h) in the second component"))),
    _e("ohsawa-fig6", "ohsawa", "Sec. 5.2, Eqs. (19)-(21), Fig. 6", "Rotational holonomy",
       ledger_items=L("ohsawa", "(19)..(21)", "Fig. 6"),
       chapter="chapters/ohsawa_geometry", label="sec-ohsawa-fig6", errata="errata-ohsawa-pure-rotation",
       run="rollingrobots.sphero.results:fig6",
       criteria=(C("the holonomy of the loop (21) against the product of the paper's four exponentials",
                   "ohsawa_geometry:fig6_max_abs_R_T_minus_printed"),
                 C("the rotation angle of the paper's 'pure rotation' loop beta = 2 pi / c at the caption's "
                   "parameters (the paper claims a nonzero rotation)",
                   "ohsawa_geometry:fig6_pure_rotation_angle_caption_params"))),
    _e("ohsawa-integrability", "ohsawa", "Sec. 6.1-6.3, Eqs. (22)-(24)",
       "Optimal control Hamiltonian and complete integrability",
       ledger_items=L("ohsawa", "(22)..(24)"),
       chapter="chapters/ohsawa_optimal", label="sec-ohsawa-integrability", errata="errata-ohsawa-eq24",
       run="rollingrobots.sphero.results:integrability",
       criteria=(C("the derived canonical equations against the printed (24) at random states",
                   "tests/test_ohsawa_optimal.py::test_canonical_rhs_matches_printed_24_except_the_xdot_sign",
                   "equal within 1e-11 except x', which has the opposite sign"),
                 C("the six Poisson brackets of the first integrals", "ohsawa_optimal:n_nonzero_brackets"))),
    _e("ohsawa-thm6.1", "ohsawa", "Theorem 6.1, Eqs. (25)-(31)", "Exact solution via the pendulum",
       ledger_items=L("ohsawa", "Theorem 6.1", "Theorem 6.1 (proof)", "(25)..(31)"),
       chapter="chapters/ohsawa_optimal", label="sec-ohsawa-thm61",
       errata="errata-ohsawa-thm61", run="rollingrobots.sphero.results:thm61",
       criteria=(C("the (corrected) elliptic-function solution against integration of (24), oscillating case",
                   "ohsawa_optimal:thm61_oscillating_max_error"),
                 C("the same, rotating case", "ohsawa_optimal:thm61_rotating_max_error"))),
    _e("ohsawa-ex6.3", "ohsawa", "Example 6.3, Fig. 7", "The deformed elastica",
       ledger_items=L("ohsawa", "Example 6.3", "Fig. 7"),
       chapter="chapters/ohsawa_optimal", label="sec-ohsawa-ex63", errata="errata-ohsawa-thm61",
       run="rollingrobots.sphero.results:example63",
       criteria=(C("the least-cost extremal reaches the target", "ohsawa_optimal:ex63_endpoint_error"),
                 C("the exact solution against the integrated extremal", "ohsawa_optimal:ex63_exact_minus_ode"),
                 C("the shooting cost is not above the direct transcription's",
                   "ohsawa_optimal:ex63_direct_minus_extremal_cost"))),
    _e("ohsawa-optimal-gait", "ohsawa", "Sec. 6 extended to Q (book)",
       "The cheapest loops: least-effort control of position and attitude",
       ledger_items=BOOK_ITEM("least-effort loops to a full state of Q") + L("ohsawa", "(22)"),
       chapter="chapters/ohsawa_optimal_gait", label="sec-ohsawa-gait-results",
       run="rollingrobots.sphero.gait_results:optimal_gait",
       reason="the paper poses only the problem with the attitude free (Sec. 6); the full-state problem, its two "
              "targets (the holonomy of the Fig. 6 loop, the steering target of the geometry chapter) and the "
              "steering horizon T = 20 are the book's",
       criteria=(C("the least-cost extremal of the fig6 target reaches R_target", "ohsawa_optimal_gait:fig6_endpoint_error_R"),
                 C("the optimum costs less than the paper's loop (21) in the same T",
                   "ohsawa_optimal_gait:fig6_cost_over_loop_cost"),
                 C("with the attitude released the machinery recovers Example 6.3's least cost",
                   "ohsawa_optimal_gait:ex63_recovered_cost"))),
    # --- Putkaradze & Rogers ----------------------------------------------------
    _e("pr-ball-free", "putkaradze-rogers", "Eq. (2.3)", "Uncontrolled ball with moving masses",
       ledger_items=L("pr", "(2.3)"),
       chapter="chapters/pr_dynamics", label="sec-pr-ball-free", run="rollingrobots.ball.results:ball_free",
       criteria=(C("(2.3) against an independent Newton-Euler derivation at random states",
                   "pr_dynamics:ball_vs_newton_euler_max_rel"),
                 C("the energy drift with the masses held fixed (a conservative motion)",
                   "pr_dynamics:fixed_masses_energy_drift"))),
    _e("pr-disk-free", "putkaradze-rogers", "Eqs. (2.6)-(2.8)", "Uncontrolled rolling disk",
       ledger_items=L("pr", "(2.6)..(2.8)"),
       chapter="chapters/pr_dynamics", label="sec-pr-disk-free", run="rollingrobots.ball.results:disk_free",
       criteria=(C("(2.6) against the ball's (2.3) restricted to the plane", "pr_dynamics:disk_vs_ball_max_rel"),)),
    _e("pr-fig3.1", "putkaradze-rogers", "Eqs. (3.12)-(3.17), Fig. 3.1", "Desired path of the disk",
       ledger_items=L("pr", "(3.12)..(3.17)", "Fig. 3.1"),
       chapter="chapters/pr_paths", label="sec-pr-fig31", errata="errata-pr-cubic",
       run="rollingrobots.ball.results:fig31",
       criteria=(C("the printed cubic's claimed end properties, checked one by one (the end velocities are "
                   "not zero)", "pr_paths:fig31_velocity_claims"),)),
    _e("pr-fig3.2", "putkaradze-rogers", "Eqs. (3.42)-(3.44), Fig. 3.2", "Desired path of the ball",
       ledger_items=L("pr", "(3.42)..(3.44)", "Fig. 3.2"),
       chapter="chapters/pr_paths", label="sec-pr-fig32", errata="errata-pr-cubic",
       run="rollingrobots.ball.results:fig32",
       criteria=(C("the printed cubic's claimed end properties, checked one by one", "pr_paths:fig32_velocity_claims"),)),
    _e("pr-obstacles", "putkaradze-rogers", "Eqs. (3.45)-(3.47)", "Obstacle potentials",
       ledger_items=L("pr", "(3.45)..(3.47)"),
       chapter="chapters/pr_paths", label="sec-pr-obstacles", run="rollingrobots.ball.results:obstacles",
       criteria=(C("the potentials' values at the centre (h, and h rho^4) and far away (0)",
                   "tests/test_pr_paths.py::test_obstacle_functions",
                   "equal to pytest.approx (relative 1e-6); far away below 1e-10"),)),
    _e("pr-disk-controlled", "putkaradze-rogers", "Eqs. (3.18)-(3.28)", "Controlled equations of the disk",
       ledger_items=L("pr", "(3.18)..(3.28)"),
       chapter="chapters/pr_disk_control", label="sec-pr-disk-controlled", errata="errata-pr-extraction",
       run="rollingrobots.ball.results:disk_controlled",
       criteria=(C("the printed (3.23)-(3.26) against the SymPy derivation",
                   "pr_disk_control:printed_3_23_3_26_agree_symbolically"),
                 C("the optimal control against the printed (3.26) at random states",
                   "pr_disk_control:max_rel_error_pi_vs_printed_3_26"))),
    _e("pr-disk-tracking", "putkaradze-rogers", "Sec. 3.1, (3.28) with Fig. 3.1's path",
       "Optimal rest-to-rest maneuver of the disk",
       ledger_items=BOOK_ITEM("a rest-to-rest maneuver of the disk within its reach") + L("pr", "(3.28)"),
       chapter="chapters/pr_disk_maneuver", label="sec-pr-disk-tracking",
       run="rollingrobots.ball.results:disk_tracking",
       reason="Fig. 3.1's path (10 radii in 2 time units) is out of the disk's reach (its masses bound the "
              "angular acceleration near 0.1); the book moves it 1 radius in 10 time units along the same "
              "path shape (data/pr_disk_tracking.json)",
       criteria=(C("re-simulating the optimal controls retraces the solution", "pr_disk_maneuver:resimulation_error"),
                 C("the stationarity of the Hamiltonian in the control", "pr_disk_maneuver:max_abs_H_u"),
                 C("the gap between the indirect cost and the Richardson-extrapolated direct cost",
                   "pr_disk_maneuver:relative_gap_direct_extrapolated"))),
    _e("pr-ball-controlled", "putkaradze-rogers", "Eqs. (3.34)-(3.65)", "Controlled equations of the ball",
       ledger_items=L("pr", "(3.34)..(3.65)"),
       chapter="chapters/pr_ball_control", label="sec-pr-ball-controlled",
       errata="errata-pr-357", run="rollingrobots.ball.results:ball_controlled",
       criteria=(C("Omega' of the controlled equations against (2.3)", "pr_ball_control:max_rel_error_Omega_dot_vs_2_3"),
                 C("the Hamiltonian structure by central differences",
                   "pr_ball_control:max_error_hamiltonian_structure"),
                 C("the final conditions (3.38) (n + 5 + c rows, with Omega(b); the printed (3.57) has "
                   "c + n + 2 and omits Omega(b)) against a transcription of (3.38)",
                   "tests/test_pr_ball_control.py::test_final_conditions_match_the_paper",
                   "equal within atol 1e-14; their costate parts against central differences within rtol 1e-7"))),
    _e("pr-appendixA", "putkaradze-rogers", "Appendix A, (A.5)-(A.71)", "Hand-derived H_x of the disk and ball",
       ledger_items=L("pr", "(A.5)..(A.71)"),
       chapter="chapters/pr_appendix_a", label="sec-pr-appendix-a", errata="errata-pr-a15",
       run="rollingrobots.ball.results:appendix_a",
       criteria=(C("the printed (A.15) against the derivation (a formula 'agrees' when its largest relative "
                   "error at random points is below 1e-8)", "pr_appendix_a:A.15"),
                 C("the printed (A.64) against the derivation", "pr_appendix_a:A.64"),
                 C("(A.15)'s error as extracted", "tests/test_pr_appendix_a.py::test_A15_as_extracted_is_wrong",
                   "largest relative error > 1e-2"))),
    _e("pr-fig3.3", "putkaradze-rogers", "Fig. 3.3, (3.65)", "Obstacle avoidance of the ball",
       ledger_items=L("pr", "Fig. 3.3", "(3.65)"),
       chapter="chapters/pr_obstacle_avoidance", label="sec-pr-fig33",
       run="rollingrobots.ball.results:fig33",
       reason="the figure's parameters are not in the paper (they are in the authors' later numerical paper, "
              "not available here): the book chose the robot, the horizon T = 10 (the figure's T = 0.5 needs "
              "accelerations 200 times beyond the masses' reach) and the obstacles (data/pr_ball_obstacles.json)",
       criteria=(C("re-simulating the optimal controls with the hand-written (2.3) retraces the path", "pr_obstacle_avoidance:tanh_resimulation"),
                 C("the stationarity of the Hamiltonian in the control", "pr_obstacle_avoidance:tanh_max_abs_H_u"),
                 C("the sigmoid obstacle is avoided (the least clearance stays positive)",
                   "pr_obstacle_avoidance:tanh_min_clearance"),
                 C("the gap between the indirect cost and the extrapolated direct cost",
                   "pr_obstacle_avoidance:tanh_direct_extrapolated_gap"))),
    _e("pr-obstacle-branches", "putkaradze-rogers", "Fig. 3.3 extended, (3.46), (3.65)",
       "Both sides of the obstacle: the families in the obstacle's offset, their folds, the switch",
       ledger_items=L("pr", "Fig. 3.3", "(3.46)", "(3.65)"),
       chapter="chapters/pr_obstacle_branches",
       label="sec-pr-obstacle-branches", run="rollingrobots.ball.obstacle_results:branches",
       reason="an extension of Fig. 3.3 on the book's maneuver (data/pr_ball_obstacles.json): the paper shows "
              "one solution; the families, folds and switch are the book's, and the switch is the traced "
              "kind of extremal's: a second kind, found from a cold start, is cheaper on the right there",
       criteria=(C("a fold found by the continuation is a fold of the BVP: the determinant of its collocation "
                   "Jacobian at fixed s changes sign across it", "pr_obstacle_branches:folds_det_sign_changes"),
                 C("the stationarity of the Hamiltonian in the control on the verified members",
                   "pr_obstacle_branches:max_abs_H_u"),
                 C("re-simulating the optimal controls with the hand-written (2.3) retraces the paths",
                   "pr_obstacle_branches:max_resimulation"),
                 C("the direct method from a cold start on each side reaches the switch pair (the largest "
                   "distance between its paths and the indirect ones)", "pr_obstacle_branches:pair_cold_max_z_difference"))),
    _e("pr-obstacle-course", "putkaradze-rogers", "(3.45) with three obstacles, (3.65)",
       "An obstacle course: a gap threaded, a second turn",
       ledger_items=BOOK_ITEM("an obstacle course of three obstacles") + L("pr", "(3.45)", "(3.65)"),
       chapter="chapters/pr_obstacle_branches", label="sec-pr-obstacle-course",
       run="rollingrobots.ball.obstacle_results:course",
       reason="the paper sums (3.45) over K obstacles but solves none with K > 1: the course is the book's "
              "(data/pr_ball_obstacle_course.json)",
       criteria=(C("re-simulating the optimal controls with the hand-written (2.3) retraces the path",
                   "pr_obstacle_branches:course_resimulation"),
                 C("the stationarity of the Hamiltonian in the control", "pr_obstacle_branches:course_max_abs_H_u"),
                 C("the path threads the gap between A and B", "pr_obstacle_branches:course_threads_gap"),
                 C("the gap between the indirect cost and the extrapolated direct cost",
                   "pr_obstacle_branches:course_direct_extrapolated_gap"))),
    # --- Fiori --------------------------------------------------------------------
    _e("fiori-inertia", "fiori", "Eqs. (8)-(17), Sec. 2.3", "Inertia tensors of shell, yoke and pendulum",
       ledger_items=L("fiori", "(8)..(17)"),
       chapter="chapters/fiori_lagrangian", label="sec-fiori-inertia",
       run="rollingrobots.yoke.results:fiori_inertia",
       criteria=(C("every printed tensor and identity against the integrals of the mass distributions (SymPy)",
                   "fiori_lagrangian:inertia_identities_hold"),)),
    _e("fiori-lagrangian", "fiori", "Eqs. (31), (34), (36)-(41)", "Lagrangian, reduced and constrained",
       ledger_items=L("fiori", "(31)", "(34)", "(36)..(41)"),
       chapter="chapters/fiori_lagrangian", label="sec-fiori-lagrangian",
       errata="errata-fiori-31", run="rollingrobots.yoke.results:fiori_lagrangian",
       criteria=(C("the printed (31) against the pendulum's kinetic energy from its mass distribution (a "
                   "formula 'agrees' when its largest relative error at random states is below 1e-8)",
                   "fiori_lagrangian:(31) as printed"),
                 C("the printed (34)", "fiori_lagrangian:(34) as printed"),
                 C("the reduced Lagrangian (36)", "fiori_lagrangian:(36)"))),
    _e("fiori-eom", "fiori", "Eqs. (85), (87)-(95), (102)-(105), (110)", "Non-holonomic Euler-Poincare equations",
       ledger_items=L("fiori", "(85)", "(87)..(95)", "(102)..(105)", "(110)"),
       chapter="chapters/fiori_equations", label="sec-fiori-eom", errata="errata-fiori-105",
       run="rollingrobots.yoke.results:fiori_eom",
       criteria=(C("the paper's route (110) with J' Omega against the independent Lagrange-d'Alembert equations",
                   "fiori_equations:paper_route_vs_lagrange_dalembert_max_rel"),
                 C("(105) as printed (J Omega for J' Omega) fails at every sampled state",
                   "fiori_equations:printed_105_min_rel_error"))),
    _e("fiori-lemma1", "fiori", "Eqs. (97)-(101), Lemma 1, Appendix C", "Generalized inertia operator",
       ledger_items=L("fiori", "(97)..(101)", "Lemma 1", "Appendix C"),
       chapter="chapters/fiori_equations", label="sec-fiori-lemma1", errata="errata-fiori-appc",
       run="rollingrobots.yoke.results:fiori_lemma1",
       criteria=(C("(101) against the kinetic energy", "fiori_equations:max_rel_error_101"),
                 C("Appendix C's inversion as printed fails", "fiori_equations:appendix_c_as_printed_max_rel_error"),
                 C("the corrected inversion against a direct solve",
                   "fiori_equations:appendix_c_corrected_max_rel_error"))),
    _e("fiori-equilibria", "fiori", "Eqs. (106)-(108)", "Equilibria",
       ledger_items=L("fiori", "(106)..(108)"),
       chapter="chapters/fiori_equations",
       label="sec-fiori-equilibria", run="rollingrobots.yoke.results:fiori_equilibria",
       criteria=(C("the accelerations at the equilibria (108)", "fiori_equations:max_abs_acceleration_at_108"),
                 C("the hanging period, simulated against the hand linearization",
                   "fiori_equations:hanging_period_rel_error"))),
    _e("fiori-integrator", "fiori", "Eq. (111)", "Forward-Euler Lie-group integrator",
       ledger_items=L("fiori", "(111)"),
       chapter="chapters/fiori_integrators", label="sec-fiori-integrator", run="rollingrobots.yoke.results:fiori_integrator",
       criteria=(C("rule (111)'s observed order is near 1", "fiori_integrators:rule111_observed_orders"),
                 C("its attitudes stay on SO(3)", "fiori_integrators:rule111_stays_on_SO3"))),
    _e("fiori-sim1", "fiori", "Sec. 5.3.1, Figs. 2-3", "Simulation 1: pendulum tilted, motors off",
       ledger_items=L("fiori", "Fig. 2", "Fig. 3"),
       chapter="chapters/fiori_simulations", label="sec-fiori-sim1", run="rollingrobots.yoke.results:fiori_sim1",
       criteria=(C("the paper's 'no motion along the y axis'", "fiori_simulations:sim1_max_abs_y"),
                 C("the paper's 'a motion of a few centimeters along the x axis'",
                   "fiori_simulations:sim1_max_abs_x"))),
    _e("fiori-sim2", "fiori", "Sec. 5.3.2, Figs. 4-5", "Simulation 2: yoke tilted, motors off",
       ledger_items=L("fiori", "Fig. 4", "Fig. 5"),
       chapter="chapters/fiori_simulations", label="sec-fiori-sim2", run="rollingrobots.yoke.results:fiori_sim2",
       criteria=(C("the paper's 'no motion along the x axis'", "fiori_simulations:sim2_max_abs_x"),
                 C("the paper's 'a motion of a few centimeters along the y axis'",
                   "fiori_simulations:sim2_max_abs_y"))),
    _e("fiori-sim3", "fiori", "Sec. 5.3.3, Figs. 6-7", "Simulation 3: piecewise-constant motor torques",
       ledger_items=L("fiori", "Fig. 6", "Fig. 7"),
       chapter="chapters/fiori_simulations", label="sec-fiori-sim3",
       # Fig. 6's 'T-shaped' trajectory is an L with a hook under both readings of the torques
       # (data/fiori_simulations.json states the book's): an erratum of the figure, not a setup of the book's
       errata="errata-fiori-fig6", run="rollingrobots.yoke.results:fiori_sim3",
       criteria=(C("the robot moves along both axes", "fiori_simulations:sim3_min_of_max_abs_x_y"),
                 C("the adaptive RKMK's energy balance is better than rule (111)'s",
                   "fiori_simulations:rule111_over_adaptive_balance_residual_min"))),
    _e("fiori-optimal", "fiori", "Sec. 5.2 robot, (110) (the book's addition)",
       "Optimal rest-to-rest maneuver: minimum torque effort to a target",
       ledger_items=BOOK_ITEM("a rest-to-rest maneuver of least torque effort") + L("fiori", "(110)"),
       chapter="chapters/fiori_optimal", label="sec-fiori-optimal", run="rollingrobots.yoke.optimal_results:fiori_optimal",
       reason="the paper has no optimal control (Sec. 5.3 only simulates open-loop torques): the book chose the "
              "task, target (0.20, 0.10) m in T = 10 s from rest to rest, with Sec. 5.2's robot and friction",
       criteria=(C("re-simulating the optimal torques with the adaptive RKMK retraces the collocated path",
                   "fiori_optimal:resimulation_error"),
                 C("Pontryagin's H_u with the costates from IPOPT's multipliers (relative L2 norm)",
                   "fiori_optimal:optimality_residual"),
                 C("the cost on a twice finer mesh (relative change)", "fiori_optimal:cost_refinement_relative"),
                 C("a solve from the resting robot finds the same cost", "fiori_optimal:cost_cold_relative"))),
]

_BY_ID = {e.id: e for e in ENTRIES}
if len(_BY_ID) != len(ENTRIES):
    raise RuntimeError("duplicate ids in the registry")


def ids() -> list[str]:
    return [e.id for e in ENTRIES]


def get(result_id: str) -> Entry:
    try:
        return _BY_ID[result_id]
    except KeyError:
        raise UnknownResult(f"unknown result id {result_id!r}") from None


def reproduce(result_id: str, *, fast: bool | None = None, **params) -> Reproduction:
    """Recompute a registered result.  ``fast=None`` follows ``ROLLINGROBOTS_FAST``.

    ``params`` override the settable names of the id (:mod:`rollingrobots.settable`): an
    unknown name raises ``settable.UnknownSetting`` listing the valid names with their ranges
    and defaults; a value out of range raises ``ValueError`` naming it and the range.
    """
    from rollingrobots import paths, settable

    entry = get(result_id)
    if entry.run is None:
        raise NotReproducedYet(f"{result_id} ({entry.item}) is not reproduced yet (status: {entry.status})")
    kwargs = settable.validate(result_id, params)
    module, func = entry.run.split(":")
    fn = getattr(importlib.import_module(module), func)
    return fn(fast=paths.fast_mode() if fast is None else fast, **kwargs)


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


def status_page_myst() -> str:
    """The book's reproduction-status page (MyST Markdown), generated from the registry and the ledger.

    Raises ``RuntimeError`` listing :func:`check_entries`' problems (an item without a ledger row, a
    missing errata label or reason), so that the build cannot print a page the ledger contradicts."""
    bad = check_entries()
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
    counts = {s: sum(e.status == s for e in ENTRIES) for s in STATUSES}
    # "; " between the counts: two status names contain a comma
    lines.append("Summary: " + "; ".join(f"{n} *{s}*" for s, n in counts.items()) + f" (of {len(ENTRIES)}).")
    lines.append("")
    for paper, title in PAPERS.items():
        lines += [f"## {title}", "", "| id | item | result | status | chapter | errata |", "|---|---|---|---|---|---|"]
        mine = [e for e in ENTRIES if e.paper == paper]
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
