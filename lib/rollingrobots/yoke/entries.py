"""The registry entries of Fiori (2024), and what ``--set`` may change in each.

Each :class:`~rollingrobots.registry.Entry` names its run function in
:mod:`rollingrobots.yoke.results` or :mod:`rollingrobots.yoke.optimal_results`, the ledger items
it covers, the criteria its status rests on, and its settings: the robot's parameters (Fiori
Sec. 2.3; Sec. 5.2's values from ``data/fiori_simulations.json`` or the Lagrangian audit's generic
ones, ``AUDIT_PARAMETERS`` of :mod:`rollingrobots.yoke.parameters`, read when asked), the simulations'
integrator and torque pairing, and the optimal maneuver's target.  :mod:`rollingrobots.catalogue`
collects them.

>>> [s.name for s in yoke_parameters("sec52")][:4]
['m_S', 'r', 'm_b', 'b']
"""

from __future__ import annotations

from rollingrobots.registry import BOOK_ITEM, L, Entry
from rollingrobots.registry import Criterion as C
from rollingrobots.settable import Setting, flag, flat, positive

__all__ = ["ENTRIES", "yoke_parameters", "SYMBOLIC"]

#: Why a symbolic result takes no settings.
SYMBOLIC = "symbolic: the result holds for every parameter value"

_YOKE_MEANING = {"m_S": "shell mass", "r": "shell radius", "m_b": "yoke rod mass (length b)", "b": "yoke rod length",
                 "m_h": "yoke rod mass (length h)", "h": "yoke rod length", "m_P": "pendulum mass",
                 "l": "pendulum length (l <= r)", "g": "gravity"}


def yoke_parameters(which: str) -> list[Setting]:
    """Fiori Sec. 2.3: Sec. 5.2's values (``sec52``) or the Lagrangian audit's generic ones (``audit``)."""
    if which == "sec52":
        from rollingrobots import paths

        values = paths.load_json("fiori_simulations.json")["parameters"]
    else:
        from rollingrobots.yoke.parameters import AUDIT_PARAMETERS

        values = {**AUDIT_PARAMETERS, "g": 9.81}
    return [positive(k, values.get(k, 9.81), _YOKE_MEANING[k], inclusive=(k == "g")) for k in _YOKE_MEANING]


def _yoke_model(which: str):
    return lambda: [flat(yoke_parameters(which))]


def _pairing() -> Setting:
    """Fiori (85): the torques as physical couples, or as matrices under the trace pairing (twice as large)."""
    return Setting("pairing", "physical", "reading of the torques in (85): physical couples, or the trace "
                                          "pairing (friction and motor torques doubled)", kind="choice",
                   choices=("physical", "trace"))


def _simulation_settings():
    return [flat(yoke_parameters("sec52") + [flag("rule111", "the paper's rule (111) as the main integrator "
                                                             "instead of the adaptive RKMK"),
                                             _pairing()])]


def _fiori_optimal() -> list[Setting]:
    """The maneuver of ``fiori-optimal`` (rollingrobots.yoke.optimal_results.DEFAULTS): the target
    (m), the horizon (s), the reading of Fiori (85), the motors' limit. A target out of reach in T is not refused here:
    the solver reports it (``reproduce`` exits 4 with IPOPT's status and residual)."""
    from rollingrobots.yoke.optimal_results import DEFAULTS

    return [Setting("target_x", DEFAULTS["target_x"], "target x of the contact point [m]", low=-1.0,
                    low_inclusive=True, high=1.0),
            Setting("target_y", DEFAULTS["target_y"], "target y of the contact point [m]", low=-1.0,
                    low_inclusive=True, high=1.0),
            Setting("T", DEFAULTS["T"], "horizon [s] (20 collocation intervals per second)", low=1.0,
                    low_inclusive=True, high=30.0),
            Setting("pairing", DEFAULTS["pairing"], "reading of (85): physical couples (N m) or the trace "
                    "pairing (torques and friction act doubled)", kind="choice", choices=("physical", "trace")),
            Setting("tau_max", DEFAULTS["tau_max"], "motor limit |tau_Y|, |tau_P| <= tau_max (N m when physical)",
                    low=0.0, high=100.0)]


def _optimal_settings():
    return [flat(yoke_parameters("sec52") + _fiori_optimal())]


ENTRIES: list[Entry] = [
    Entry("fiori-inertia", "fiori", "Eqs. (8)-(17), Sec. 2.3", "Inertia tensors of shell, yoke and pendulum",
       ledger_items=L("fiori", "(8)..(17)"),
       chapter="chapters/fiori_lagrangian", label="sec-fiori-inertia",
       run="rollingrobots.yoke.results:fiori_inertia",
       criteria=(C("every printed tensor and identity against the integrals of the mass distributions (SymPy)",
                   "fiori_lagrangian:inertia_identities_hold"),),
       no_settings=SYMBOLIC),
    Entry("fiori-lagrangian", "fiori", "Eqs. (31), (34), (36)-(41)", "Lagrangian, reduced and constrained",
       ledger_items=L("fiori", "(31)", "(34)", "(36)..(41)"),
       chapter="chapters/fiori_lagrangian", label="sec-fiori-lagrangian",
       errata="errata-fiori-31", run="rollingrobots.yoke.results:fiori_lagrangian",
       criteria=(C("the printed (31) against the pendulum's kinetic energy from its mass distribution (a "
                   "formula 'agrees' when its largest relative error at random states is below 1e-8)",
                   "fiori_lagrangian:(31) as printed"),
                 C("the printed (34)", "fiori_lagrangian:(34) as printed"),
                 C("the reduced Lagrangian (36)", "fiori_lagrangian:(36)")),
       settings=_yoke_model("audit")),
    Entry("fiori-eom", "fiori", "Eqs. (85), (87)-(95), (102)-(105), (110)", "Non-holonomic Euler-Poincare equations",
       ledger_items=L("fiori", "(85)", "(87)..(95)", "(102)..(105)", "(110)"),
       chapter="chapters/fiori_equations", label="sec-fiori-eom", errata="errata-fiori-105",
       run="rollingrobots.yoke.results:fiori_eom",
       criteria=(C("the paper's route (110) with J' Omega against the independent Lagrange-d'Alembert equations",
                   "fiori_equations:paper_route_vs_lagrange_dalembert_max_rel"),
                 C("(105) as printed (J Omega for J' Omega) fails at every sampled state",
                   "fiori_equations:printed_105_min_rel_error")),
       settings=_yoke_model("sec52")),
    Entry("fiori-lemma1", "fiori", "Eqs. (97)-(101), Lemma 1, Appendix C", "Generalized inertia operator",
       ledger_items=L("fiori", "(97)..(101)", "Lemma 1", "Appendix C"),
       chapter="chapters/fiori_equations", label="sec-fiori-lemma1", errata="errata-fiori-appc",
       run="rollingrobots.yoke.results:fiori_lemma1",
       criteria=(C("(101) against the kinetic energy", "fiori_equations:max_rel_error_101"),
                 C("Appendix C's inversion as printed fails", "fiori_equations:appendix_c_as_printed_max_rel_error"),
                 C("the corrected inversion against a direct solve",
                   "fiori_equations:appendix_c_corrected_max_rel_error")),
       settings=_yoke_model("sec52")),
    Entry("fiori-equilibria", "fiori", "Eqs. (106)-(108)", "Equilibria",
       ledger_items=L("fiori", "(106)..(108)"),
       chapter="chapters/fiori_equations",
       label="sec-fiori-equilibria", run="rollingrobots.yoke.results:fiori_equilibria",
       criteria=(C("the accelerations at the equilibria (108)", "fiori_equations:max_abs_acceleration_at_108"),
                 C("the hanging period, simulated against the hand linearization",
                   "fiori_equations:hanging_period_rel_error")),
       settings=_yoke_model("sec52")),
    Entry("fiori-integrator", "fiori", "Eq. (111)", "Forward-Euler Lie-group integrator",
       ledger_items=L("fiori", "(111)"),
       chapter="chapters/fiori_integrators", label="sec-fiori-integrator", run="rollingrobots.yoke.results:fiori_integrator",
       criteria=(C("rule (111)'s observed order is near 1", "fiori_integrators:rule111_observed_orders"),
                 C("its attitudes stay on SO(3)", "fiori_integrators:rule111_stays_on_SO3")),
       settings=_yoke_model("sec52")),
    Entry("fiori-sim1", "fiori", "Sec. 5.3.1, Figs. 2-3", "Simulation 1: pendulum tilted, motors off",
       ledger_items=L("fiori", "Fig. 2", "Fig. 3"),
       chapter="chapters/fiori_simulations", label="sec-fiori-sim1", run="rollingrobots.yoke.results:fiori_sim1",
       criteria=(C("the paper's 'no motion along the y axis'", "fiori_simulations:sim1_max_abs_y"),
                 C("the paper's 'a motion of a few centimeters along the x axis'",
                   "fiori_simulations:sim1_max_abs_x")),
       settings=_simulation_settings),
    Entry("fiori-sim2", "fiori", "Sec. 5.3.2, Figs. 4-5", "Simulation 2: yoke tilted, motors off",
       ledger_items=L("fiori", "Fig. 4", "Fig. 5"),
       chapter="chapters/fiori_simulations", label="sec-fiori-sim2", run="rollingrobots.yoke.results:fiori_sim2",
       criteria=(C("the paper's 'no motion along the x axis'", "fiori_simulations:sim2_max_abs_x"),
                 C("the paper's 'a motion of a few centimeters along the y axis'",
                   "fiori_simulations:sim2_max_abs_y")),
       settings=_simulation_settings),
    Entry("fiori-sim3", "fiori", "Sec. 5.3.3, Figs. 6-7", "Simulation 3: piecewise-constant motor torques",
       ledger_items=L("fiori", "Fig. 6", "Fig. 7"),
       chapter="chapters/fiori_simulations", label="sec-fiori-sim3",
       # Fig. 6's 'T-shaped' trajectory is an L with a hook under both readings of the torques
       # (data/fiori_simulations.json states the book's): an erratum of the figure, not a setup of the book's
       errata="errata-fiori-fig6", run="rollingrobots.yoke.results:fiori_sim3",
       criteria=(C("the robot moves along both axes", "fiori_simulations:sim3_min_of_max_abs_x_y"),
                 C("the adaptive RKMK's energy balance is better than rule (111)'s",
                   "fiori_simulations:rule111_over_adaptive_balance_residual_min")),
       settings=_simulation_settings),
    Entry("fiori-optimal", "fiori", "Sec. 5.2 robot, (110) (the book's addition)",
       "A rest-to-rest maneuver of least torque effort to a target: a strict local minimum, confirmed "
       "indirectly",
       ledger_items=BOOK_ITEM("a rest-to-rest maneuver of least torque effort") + L("fiori", "(110)"),
       chapter="chapters/fiori_optimal", label="sec-fiori-optimal", run="rollingrobots.yoke.optimal_results:fiori_optimal",
       reason="the paper has no optimal control (Sec. 5.3 only simulates open-loop torques): the book chose the "
              "task, target (0.20, 0.10) m in T = 10 s from rest to rest, with Sec. 5.2's robot and friction",
       criteria=(C("re-simulating the extremal's torques with the adaptive RKMK retraces the collocated path",
                   "fiori_optimal:resimulation_error"),
                 C("Pontryagin's H_u with the costates from IPOPT's multipliers (relative L2 norm)",
                   "fiori_optimal:optimality_residual"),
                 C("the cost on a twice finer mesh (relative change)", "fiori_optimal:cost_refinement_relative"),
                 C("a solve from the resting robot finds the same cost", "fiori_optimal:cost_cold_relative"),
                 C("Pontryagin's principle on the Lie group, by multiple shooting from IPOPT's costates, reaches "
                   "an extremal whose cost equals the direct one within the mesh error",
                   "fiori_optimal:cost_indirect_relative"),
                 C("the shooting residual of that extremal", "fiori_optimal:shooting_residual"),
                 C("the transcription's reduced Hessian has no negative eigenvalue on N and 2N intervals",
                   "fiori_optimal:reduced_hessian_negative_fine"),
                 C("the Riccati equation of the accessory problem stays bounded on [0, T] from the penalised "
                   "end for two penalties (no focal time, Morse index 0)", "fiori_optimal:riccati_bounded_count"),
                 C("Legendre strict, no conjugate time and both indices 0: a strict local minimum",
                   "fiori_optimal:local_minimum")),
       settings=_optimal_settings),
]
