"""The registry entries of Ohsawa (2020), and what ``--set`` may change in each.

Each :class:`~rollingrobots.registry.Entry` names its run function in
:mod:`rollingrobots.sphero.results` or :mod:`rollingrobots.sphero.gait_results`, the ledger items
it covers, the criteria its status rests on, and its settings: the Sphero's parameters (Ohsawa
Sec. 2, the Fig. 5 caption's values in ``data/ohsawa_parameters.json``, read when asked) and the
loop or target a result takes.  :mod:`rollingrobots.catalogue` collects them.

>>> [e.id for e in ENTRIES][:3]
['ohsawa-kinematics', 'ohsawa-curvature', 'ohsawa-thm4.1']
>>> [s.name for s in sphero_settings()[0].settings]
['r', 'rho', 'h', 'w', 'I_s', 'J']
"""

from __future__ import annotations

from rollingrobots.registry import BOOK_ITEM, L, Entry
from rollingrobots.registry import Criterion as C
from rollingrobots.settable import Setting, flat, from_signature, positive

__all__ = ["ENTRIES", "sphero_settings", "SYMBOLIC"]

#: Why a symbolic result takes no settings.
SYMBOLIC = "symbolic: the result holds for every parameter value"

_SPHERO_MEANING = {"r": "sphere radius", "rho": "wheel radius",
                   "h": "centre to the plane of the wheel contacts", "w": "half the track width",
                   "I_s": "moment of inertia of the shell", "J": "moment of inertia of the unit"}


def _sphero() -> list[Setting]:
    """Ohsawa Sec. 2, the Fig. 5 caption's values (``data/ohsawa_parameters.json``)."""
    from rollingrobots import paths

    raw = paths.load_json("ohsawa_parameters.json")
    return [positive(k, raw[k], m, inclusive=(k == "J")) for k, m in _SPHERO_MEANING.items()]


def sphero_settings():
    """The Sphero's parameters, passed to the run function as keywords."""
    return [flat(_sphero())]


def _fig5_settings():
    return [flat(_sphero() + [from_signature("alpha", "loop width (phi_1 side)"),
                              from_signature("beta", "loop height (phi_2 side)")])]


def _fig6_settings():
    return [flat(_sphero() + [from_signature("alpha", "diamond loop (21): alpha"),
                              from_signature("beta", "diamond loop (21): beta")])]


def _gait() -> list[Setting]:
    """ohsawa-optimal-gait: the steering target (entries of R_target, x_target, T) and the multistart.
    Whether R11..R33 form a rotation is checked by the run function (a relation, like the models')."""
    from rollingrobots.sphero import gait_results as gr

    d = gr.steering_defaults()
    out = [Setting("T_steering", gr.T_STEERING, "horizon of the steering target", low=0.0)]
    out += [Setting(n, d[n], f"steering target R_target[{n[1]},{n[2]}] (a rotation)") for n in gr.R_NAMES]
    out += [Setting(n, d[n], f"steering target x_target[{n[1]}]") for n in ("x1", "x2")]
    out += [Setting("n_starts", 0, "random starts of a fresh multistart (0: re-certify the stored ones)",
                    low=0, low_inclusive=True, kind="int"),
            Setting("seed", 0, "seed of the multistart", low=0, low_inclusive=True, kind="int")]
    return out


def _gait_settings():
    return [flat(_sphero() + _gait())]


ENTRIES: list[Entry] = [
    Entry("ohsawa-kinematics", "ohsawa", "Eqs. (3)-(9), (13)-(15)",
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
                   "ohsawa_kinematics:max_ground_contact_velocity")),
       settings=sphero_settings),
    Entry("ohsawa-curvature", "ohsawa", "Eqs. (16)-(17)", "Curvature of the principal connection",
       ledger_items=L("ohsawa", "(16)", "(17)"),
       chapter="chapters/ohsawa_geometry", label="sec-ohsawa-curvature", run="rollingrobots.sphero.results:curvature",
       criteria=(C("the curvature by the Cartan structure equation against the printed (16)-(17), at 20 random "
                   "shapes and parameter sets",
                   "tests/test_ohsawa_geometry.py::test_generated_curvature_matches_printed_16_17",
                   "equal within rtol 1e-12, atol 1e-15"),),
       settings=sphero_settings),
    Entry("ohsawa-thm4.1", "ohsawa", "Theorem 4.1", "Fiber controllability",
       ledger_items=L("ohsawa", "Theorem 4.1"),
       chapter="chapters/ohsawa_geometry", label="sec-ohsawa-thm41", errata="errata-ohsawa-thm41",
       run="rollingrobots.sphero.results:fiber_controllability",
       criteria=(C("the rank in g of the printed span condition {A_1, A_2, B} (the theorem needs 5)",
                   "ohsawa_geometry:rank_in_g_of_A1_A2_B"),
                 C("the rank on TQ of the brackets up to length 5 (controllability on Q)",
                   "ohsawa_geometry:rank_TQ_length_5")),
       settings=sphero_settings),
    Entry("ohsawa-fig5", "ohsawa", "Example 5.1, Eq. (18), Fig. 5", "Translational holonomy and the area rule",
       ledger_items=L("ohsawa", "Example 5.1", "(18)", "Fig. 5"),
       chapter="chapters/ohsawa_geometry", label="sec-ohsawa-fig5",
       errata="errata-ohsawa-ex51", run="rollingrobots.sphero.results:fig5",
       criteria=(C("the displacement by integrating the kinematics against the area rule's value",
                   "ohsawa_geometry:fig5_displacement_ode"),
                 C("the book's closed form of the area rule", "ohsawa_geometry:fig5_displacement_closed_form"),
                 C("the printed closed form minus the derived one",
                   "tests/test_ohsawa_geometry.py::test_printed_example51_formula_differs_exactly_by_the_spurious_term",
                   "exactly (SymPy) the spurious term r rho / (c h) in the second component")),
       settings=_fig5_settings),
    Entry("ohsawa-fig6", "ohsawa", "Sec. 5.2, Eqs. (19)-(21), Fig. 6", "Rotational holonomy",
       ledger_items=L("ohsawa", "(19)..(21)", "Fig. 6"),
       chapter="chapters/ohsawa_geometry", label="sec-ohsawa-fig6", errata="errata-ohsawa-pure-rotation",
       run="rollingrobots.sphero.results:fig6",
       criteria=(C("the holonomy of the loop (21) against the product of the paper's four exponentials",
                   "ohsawa_geometry:fig6_max_abs_R_T_minus_printed"),
                 C("the rotation angle of the paper's 'pure rotation' loop beta = 2 pi / c at the caption's "
                   "parameters (the paper claims a nonzero rotation)",
                   "ohsawa_geometry:fig6_pure_rotation_angle_caption_params")),
       settings=_fig6_settings),
    Entry("ohsawa-integrability", "ohsawa", "Sec. 6.1-6.3, Eqs. (22)-(24)",
       "Optimal control Hamiltonian and complete integrability",
       ledger_items=L("ohsawa", "(22)..(24)"),
       chapter="chapters/ohsawa_optimal", label="sec-ohsawa-integrability", errata="errata-ohsawa-eq24",
       run="rollingrobots.sphero.results:integrability",
       criteria=(C("the derived canonical equations against the printed (24) at random states",
                   "tests/test_ohsawa_optimal.py::test_canonical_rhs_matches_printed_24_except_the_xdot_sign",
                   "equal within 1e-11 except x', which has the opposite sign"),
                 C("the six Poisson brackets of the first integrals", "ohsawa_optimal:n_nonzero_brackets")),
       no_settings=SYMBOLIC),
    Entry("ohsawa-thm6.1", "ohsawa", "Theorem 6.1, Eqs. (25)-(31)", "Exact solution via the pendulum",
       ledger_items=L("ohsawa", "Theorem 6.1", "Theorem 6.1 (proof)", "(25)..(31)"),
       chapter="chapters/ohsawa_optimal", label="sec-ohsawa-thm61",
       errata="errata-ohsawa-thm61", run="rollingrobots.sphero.results:thm61",
       criteria=(C("the (corrected) elliptic-function solution against integration of (24), oscillating case",
                   "ohsawa_optimal:thm61_oscillating_max_error"),
                 C("the same, rotating case", "ohsawa_optimal:thm61_rotating_max_error")),
       settings=sphero_settings),
    Entry("ohsawa-ex6.3", "ohsawa", "Example 6.3, Fig. 7", "The deformed elastica",
       ledger_items=L("ohsawa", "Example 6.3", "Fig. 7"),
       chapter="chapters/ohsawa_optimal", label="sec-ohsawa-ex63", errata="errata-ohsawa-thm61",
       run="rollingrobots.sphero.results:example63",
       criteria=(C("the cheapest extremal found reaches the target", "ohsawa_optimal:ex63_endpoint_error"),
                 C("the exact solution against the integrated extremal", "ohsawa_optimal:ex63_exact_minus_ode"),
                 C("the shooting cost is not above the direct transcription's",
                   "ohsawa_optimal:ex63_direct_minus_extremal_cost"),
                 C("the cheapest extremal found is a strict local minimum: the strengthened Legendre condition, "
                   "no focal time of the free attitude in (0, T], Morse index 0 (the reduced Hessian of the direct "
                   "transcription agrees)", "ohsawa_optimal:ex63_cheapest_local_minimum"),
                 C("its Morse index", "ohsawa_optimal:ex63_cheapest_morse_index"),
                 C("the Jacobi fields and the reduced Hessian give the same index on every extremal found",
                   "ohsawa_optimal:ex63_index_disagreements")),
       settings=sphero_settings),
    Entry("ohsawa-optimal-gait", "ohsawa", "Sec. 6 extended to Q (book)",
       "The cheapest certified loops found: least-effort control of position and attitude",
       ledger_items=BOOK_ITEM("least-effort loops to a full state of Q") + L("ohsawa", "(22)"),
       chapter="chapters/ohsawa_optimal_gait", label="sec-ohsawa-gait-results",
       run="rollingrobots.sphero.gait_results:optimal_gait",
       reason="the paper poses only the problem with the attitude free (Sec. 6); the full-state problem, its two "
              "targets (the holonomy of the Fig. 6 loop, the steering target of the geometry chapter) and the "
              "steering horizon T = 20 are the book's",
       criteria=(C("the cheapest extremal found of the fig6 target reaches R_target", "ohsawa_optimal_gait:fig6_endpoint_error_R"),
                 C("the least-cost extremal found costs less than the paper's loop (21) in the same T",
                   "ohsawa_optimal_gait:fig6_cost_over_loop_cost"),
                 C("with the attitude released the machinery recovers Example 6.3's least cost",
                   "ohsawa_optimal_gait:ex63_recovered_cost"),
                 C("each target's least-cost extremal is a strict local minimum: no conjugate time in (0, T], "
                   "index 0 by the Jacobi fields", "ohsawa_optimal_gait:fig6_local_minimum"),
                 C("the same for the steering target", "ohsawa_optimal_gait:steering_local_minimum"),
                 C("the reduced Hessian of the gait's transcription has no negative eigenvalue at any extremal "
                   "found, on two meshes", "ohsawa_optimal_gait:max_reduced_hessian_negative")),
       settings=_gait_settings),
]
