"""The registry of reproducible results: every figure, example and theorem of the three papers.

Each :class:`Entry` has an id (``ohsawa-fig5``, ``fiori-sim1``, ...), the paper
and item it reproduces, the chapter section that derives it, its status, the
errata entry (if the paper disagrees) and the function that recomputes it.  The
CLI (``python -m rollingrobots``), the chapters and the tests all call
:func:`reproduce`, so they cannot disagree.

>>> get("ohsawa-kinematics").status
'reproduced'
>>> get("no-such-id")
Traceback (most recent call last):
...
rollingrobots.registry.UnknownResult: unknown result id 'no-such-id'
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field

__all__ = ["Entry", "Reproduction", "ENTRIES", "PAPERS", "STATUSES", "get", "reproduce", "UnknownResult",
           "NotReproducedYet"]

PAPERS = {
    "ohsawa": "Ohsawa, Geometric kinematic control of a spherical rolling robot (J. Nonlinear Sci. 2020)",
    "putkaradze-rogers": "Putkaradze & Rogers, On the optimal control of a rolling ball robot actuated by "
                         "internal point masses (2024)",
    "fiori": "Fiori, Lie-group modeling and simulation of a spherical robot ... (Robot. Auton. Syst. 2024)",
}

STATUSES = ("reproduced", "differs from paper", "not yet")


class UnknownResult(KeyError):
    """Raised for an id that is not in the registry."""

    def __str__(self):
        return self.args[0]


class NotReproducedYet(RuntimeError):
    """Raised when asked to reproduce an entry whose status is 'not yet'."""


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
class Entry:
    id: str
    paper: str
    item: str
    title: str
    status: str
    chapter: str | None = None      # docname of the chapter, e.g. "chapters/ohsawa_kinematics"
    label: str | None = None        # MyST label of the section deriving it
    errata: str | None = None       # label of the errata entry, if the paper disagrees
    run: str | None = None          # "module:function" returning a Reproduction

    def __post_init__(self):
        if self.paper not in PAPERS:
            raise ValueError(f"{self.id}: paper {self.paper!r} not in {list(PAPERS)}")
        if self.status not in STATUSES:
            raise ValueError(f"{self.id}: status {self.status!r} not in {STATUSES}")
        if self.status != "not yet" and not (self.run and self.chapter and self.label):
            raise ValueError(f"{self.id}: a {self.status!r} entry needs run, chapter and label")
        if self.status == "differs from paper" and not self.errata:
            raise ValueError(f"{self.id}: 'differs from paper' needs an errata label")


def _e(*args, **kw):
    return Entry(*args, **kw)


ENTRIES: list[Entry] = [
    # --- Ohsawa ----------------------------------------------------------------
    _e("ohsawa-kinematics", "ohsawa", "Eqs. (3)-(9), (13)-(15)",
       "Sphero kinematic control system, holonomic constraint and connection form", "reproduced",
       chapter="chapters/ohsawa_kinematics", label="sec-ohsawa-kinematics-reproduce",
       run="rollingrobots.sphero.results:kinematics"),
    _e("ohsawa-curvature", "ohsawa", "Eqs. (16)-(17)", "Curvature of the principal connection", "reproduced",
       chapter="chapters/ohsawa_geometry", label="sec-ohsawa-curvature", run="rollingrobots.sphero.results:curvature"),
    _e("ohsawa-thm4.1", "ohsawa", "Theorem 4.1", "Fiber controllability", "differs from paper",
       chapter="chapters/ohsawa_geometry", label="sec-ohsawa-thm41", errata="errata-ohsawa-thm41",
       run="rollingrobots.sphero.results:fiber_controllability"),
    _e("ohsawa-fig5", "ohsawa", "Example 5.1, Eq. (18), Fig. 5", "Translational holonomy and the area rule",
       "differs from paper", chapter="chapters/ohsawa_geometry", label="sec-ohsawa-fig5",
       errata="errata-ohsawa-ex51", run="rollingrobots.sphero.results:fig5"),
    _e("ohsawa-fig6", "ohsawa", "Sec. 5.2, Eqs. (19)-(21), Fig. 6", "Rotational holonomy", "differs from paper",
       chapter="chapters/ohsawa_geometry", label="sec-ohsawa-fig6", errata="errata-ohsawa-pure-rotation",
       run="rollingrobots.sphero.results:fig6"),
    _e("ohsawa-integrability", "ohsawa", "Sec. 6.1-6.3, Eqs. (22)-(24)",
       "Optimal control Hamiltonian and complete integrability", "differs from paper",
       chapter="chapters/ohsawa_optimal", label="sec-ohsawa-integrability", errata="errata-ohsawa-eq24",
       run="rollingrobots.sphero.results:integrability"),
    _e("ohsawa-thm6.1", "ohsawa", "Theorem 6.1, Eqs. (25)-(31)", "Exact solution via the pendulum",
       "differs from paper", chapter="chapters/ohsawa_optimal", label="sec-ohsawa-thm61",
       errata="errata-ohsawa-thm61", run="rollingrobots.sphero.results:thm61"),
    _e("ohsawa-ex6.3", "ohsawa", "Example 6.3, Fig. 7", "The deformed elastica", "differs from paper",
       chapter="chapters/ohsawa_optimal", label="sec-ohsawa-ex63", errata="errata-ohsawa-thm61",
       run="rollingrobots.sphero.results:example63"),
    # --- Putkaradze & Rogers ----------------------------------------------------
    _e("pr-ball-free", "putkaradze-rogers", "Eq. (2.3)", "Uncontrolled ball with moving masses", "reproduced",
       chapter="chapters/pr_dynamics", label="sec-pr-ball-free", run="rollingrobots.ball.results:ball_free"),
    _e("pr-disk-free", "putkaradze-rogers", "Eqs. (2.6)-(2.8)", "Uncontrolled rolling disk", "reproduced",
       chapter="chapters/pr_dynamics", label="sec-pr-disk-free", run="rollingrobots.ball.results:disk_free"),
    _e("pr-fig3.1", "putkaradze-rogers", "Eqs. (3.12)-(3.17), Fig. 3.1", "Desired path of the disk",
       "differs from paper", chapter="chapters/pr_paths", label="sec-pr-fig31", errata="errata-pr-cubic",
       run="rollingrobots.ball.results:fig31"),
    _e("pr-fig3.2", "putkaradze-rogers", "Eqs. (3.42)-(3.44), Fig. 3.2", "Desired path of the ball",
       "differs from paper", chapter="chapters/pr_paths", label="sec-pr-fig32", errata="errata-pr-cubic",
       run="rollingrobots.ball.results:fig32"),
    _e("pr-obstacles", "putkaradze-rogers", "Eqs. (3.45)-(3.47)", "Obstacle potentials", "reproduced",
       chapter="chapters/pr_paths", label="sec-pr-obstacles", run="rollingrobots.ball.results:obstacles"),
    _e("pr-disk-controlled", "putkaradze-rogers", "Eqs. (3.18)-(3.28)", "Controlled equations of the disk",
       "reproduced", chapter="chapters/pr_disk_control", label="sec-pr-disk-controlled",
       run="rollingrobots.ball.results:disk_controlled"),
    _e("pr-disk-tracking", "putkaradze-rogers", "Sec. 3.1, (3.28) with Fig. 3.1's path",
       "Optimal rest-to-rest maneuver of the disk", "reproduced", chapter="chapters/pr_disk_maneuver",
       label="sec-pr-disk-tracking", run="rollingrobots.ball.results:disk_tracking"),
    _e("pr-ball-controlled", "putkaradze-rogers", "Eqs. (3.34)-(3.65)", "Controlled equations of the ball",
       "reproduced", chapter="chapters/pr_ball_control", label="sec-pr-ball-controlled",
       run="rollingrobots.ball.results:ball_controlled"),
    _e("pr-appendixA", "putkaradze-rogers", "Appendix A, (A.5)-(A.71)", "Hand-derived H_x of the disk and ball",
       "differs from paper", chapter="chapters/pr_appendix_a", label="sec-pr-appendix-a", errata="errata-pr-a15",
       run="rollingrobots.ball.results:appendix_a"),
    _e("pr-fig3.3", "putkaradze-rogers", "Fig. 3.3, (3.65)", "Obstacle avoidance of the ball", "reproduced",
       chapter="chapters/pr_obstacle_avoidance", label="sec-pr-fig33", run="rollingrobots.ball.results:fig33"),
    # --- Fiori --------------------------------------------------------------------
    _e("fiori-inertia", "fiori", "Eqs. (8)-(17), Sec. 2.3", "Inertia tensors of shell, yoke and pendulum",
       "reproduced", chapter="chapters/fiori_lagrangian", label="sec-fiori-inertia",
       run="rollingrobots.yoke.results:fiori_inertia"),
    _e("fiori-lagrangian", "fiori", "Eqs. (31), (34), (36)-(41)", "Lagrangian, reduced and constrained",
       "differs from paper", chapter="chapters/fiori_lagrangian", label="sec-fiori-lagrangian",
       errata="errata-fiori-31", run="rollingrobots.yoke.results:fiori_lagrangian"),
    _e("fiori-eom", "fiori", "Eqs. (85), (87)-(95), (102)-(105), (110)", "Non-holonomic Euler-Poincare equations",
       "differs from paper", chapter="chapters/fiori_equations", label="sec-fiori-eom", errata="errata-fiori-105",
       run="rollingrobots.yoke.results:fiori_eom"),
    _e("fiori-lemma1", "fiori", "Eqs. (97)-(101), Lemma 1, Appendix C", "Generalized inertia operator",
       "differs from paper", chapter="chapters/fiori_equations", label="sec-fiori-lemma1", errata="errata-fiori-appc",
       run="rollingrobots.yoke.results:fiori_lemma1"),
    _e("fiori-equilibria", "fiori", "Eqs. (106)-(108)", "Equilibria", "reproduced", chapter="chapters/fiori_equations",
       label="sec-fiori-equilibria", run="rollingrobots.yoke.results:fiori_equilibria"),
    _e("fiori-integrator", "fiori", "Eq. (111)", "Forward-Euler Lie-group integrator", "reproduced",
       chapter="chapters/fiori_integrators", label="sec-fiori-integrator", run="rollingrobots.yoke.results:fiori_integrator"),
    _e("fiori-sim1", "fiori", "Sec. 5.3.1, Figs. 2-3", "Simulation 1: pendulum tilted, motors off", "reproduced",
       chapter="chapters/fiori_simulations", label="sec-fiori-sim1", run="rollingrobots.yoke.results:fiori_sim1"),
    _e("fiori-sim2", "fiori", "Sec. 5.3.2, Figs. 4-5", "Simulation 2: yoke tilted, motors off", "reproduced",
       chapter="chapters/fiori_simulations", label="sec-fiori-sim2", run="rollingrobots.yoke.results:fiori_sim2"),
    _e("fiori-sim3", "fiori", "Sec. 5.3.3, Figs. 6-7", "Simulation 3: piecewise-constant motor torques", "reproduced",
       chapter="chapters/fiori_simulations", label="sec-fiori-sim3", run="rollingrobots.yoke.results:fiori_sim3"),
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

    ``params`` override model parameters; invalid ones raise ``ValueError`` naming
    the parameter and its valid range.
    """
    from rollingrobots import paths

    entry = get(result_id)
    if entry.run is None:
        raise NotReproducedYet(f"{result_id} ({entry.item}) is not reproduced yet (status: {entry.status})")
    module, func = entry.run.split(":")
    fn = getattr(importlib.import_module(module), func)
    return fn(fast=paths.fast_mode() if fast is None else fast, **params)


def status_page_myst() -> str:
    """The book's reproduction-status page (MyST Markdown), generated from the registry."""
    lines = [
        "# Reproduction status",
        "",
        "This page is generated from the registry (`python -m rollingrobots status`) at every build.",
        "Every figure, example and theorem of the three papers has an id; `python -m rollingrobots",
        "reproduce ID --json` recomputes it. *differs from paper* means the book's derivation disagrees",
        "with the printed paper; the errata entry says where and why.",
        "",
    ]
    counts = {s: sum(e.status == s for e in ENTRIES) for s in STATUSES}
    lines.append("Summary: " + ", ".join(f"{n} {s}" for s, n in counts.items()) + f" (of {len(ENTRIES)}).")
    lines.append("")
    for paper, title in PAPERS.items():
        lines += [f"## {title}", "", "| id | item | result | status | chapter | errata |", "|---|---|---|---|---|---|"]
        for e in (e for e in ENTRIES if e.paper == paper):
            chap = f"{{ref}}`section <{e.label}>`" if e.label else "--"
            err = f"{{ref}}`erratum <{e.errata}>`" if e.errata else "--"
            lines.append(f"| `{e.id}` | {e.item} | {e.title} | {e.status} | {chap} | {err} |")
        lines.append("")
    return "\n".join(lines)
