"""The registry entries of Putkaradze & Rogers (2024) but the obstacle problem's, and what ``--set``
may change in each.

Each :class:`~rollingrobots.registry.Entry` names its run function in
:mod:`rollingrobots.ball.results`, the ledger items it covers, the criteria its status rests on,
and its settings: the robot's parameters (Sec. 2.1: r, g, m0, the principal moments d1..d3 and
the masses m1..mn of ``data/pr_disk_two_rails.json`` or ``data/pr_ball_three_rails.json``, read
when asked) and the maneuver's.  The obstacle problem's entries
(:mod:`rollingrobots.ball.obstacle.entries`) take the same robot settings from here.
:mod:`rollingrobots.catalogue` collects them.

>>> [s.name for s in ball_parameters("pr_disk_two_rails.json")]
['r', 'g', 'm0', 'd1', 'd2', 'd3', 'm1', 'm2']
>>> robot_group("pr_disk_two_rails.json").kwargs({"d2": 0.5, "m1": 2.0})  # doctest: +ELLIPSIS
{'robot': {'d': [..., 0.5, ...], 'masses': [2.0, ...]}}
"""

from __future__ import annotations

from rollingrobots.registry import BOOK_ITEM, L, Entry
from rollingrobots.registry import Criterion as C
from rollingrobots.settable import Setting, SettingGroup, flat, positive

__all__ = ["ENTRIES", "ball_parameters", "ball_overrides", "robot_group", "PATH_DATA"]

#: Why the paper's desired paths take no settings.
PATH_DATA = "the paper's path data; it depends on no model"


def ball_parameters(data_file: str, prefix: str = "") -> list[Setting]:
    """Putkaradze & Rogers Sec. 2.1: the scalars, the principal moments d1..d3 and the masses m1..mn.
    The rails and zeta0 (vectors) stay as the data file has them."""
    from rollingrobots import paths

    raw = paths.load_json(data_file)
    out = [positive(prefix + "r", raw["r"], "radius"),
           positive(prefix + "g", raw["g"], "gravity", inclusive=True),
           positive(prefix + "m0", raw["m0"], "mass of the shell and static structure")]
    out += [positive(f"{prefix}d{i + 1}", d, f"principal moment {i + 1} of m0") for i, d in enumerate(raw["d"])]
    out += [positive(f"{prefix}m{i + 1}", m, f"moving mass {i + 1}") for i, m in enumerate(raw["masses"])]
    return out


def ball_overrides(flat_values: dict, data_file: str, prefix: str = "") -> dict:
    """Flat names (d2, m1, ...) -> the keyword overrides of ``BallParameters.replace``."""
    from rollingrobots import paths

    raw = paths.load_json(data_file)
    out: dict = {}
    for name, v in flat_values.items():
        key = name[len(prefix):]
        if key in ("r", "g", "m0"):
            out[key] = v
        elif key[0] == "d":
            out.setdefault("d", list(raw["d"]))[int(key[1:]) - 1] = v
        else:
            out.setdefault("masses", list(raw["masses"]))[int(key[1:]) - 1] = v
    return out


def _ball_model(data_file: str):
    """The robot's parameters, passed as ``BallParameters.replace`` keywords."""
    return lambda: [SettingGroup(tuple(ball_parameters(data_file)),
                                 lambda v: ball_overrides(v, data_file))]


def robot_group(data_file: str) -> SettingGroup:
    """The robot's parameters, passed as one keyword ``robot`` (a maneuver's run function)."""
    return SettingGroup(tuple(ball_parameters(data_file)), lambda v: {"robot": ball_overrides(v, data_file)})


def _prefixed(key: str, data_file: str) -> SettingGroup:
    """The robot's parameters named ``KEY.NAME``, passed as one keyword ``KEY`` (two robots in one id)."""
    return SettingGroup(tuple(ball_parameters(data_file, key + ".")),
                        lambda v: {key: ball_overrides(v, data_file, prefix=key + ".")})


def _appendix_a_settings():
    return [_prefixed("disk", "pr_disk_two_rails.json"), _prefixed("ball", "pr_ball_three_rails.json")]


def _disk_maneuver() -> list[Setting]:
    """The scalar settings of ``data/pr_disk_tracking.json`` (Putkaradze & Rogers Sec. 3.1)."""
    from rollingrobots import paths

    raw = paths.load_json("pr_disk_tracking.json")
    spec = {"a": ("initial time", None, False), "b": ("final time (b > a)", None, False),
            "z_a": ("initial GC position", None, False), "z_b": ("final GC position", None, False),
            "a_e": ("start of the desired path", None, False), "b_e": ("end of the desired path", None, False),
            "eps": ("smoothing of the desired path", 0.0, False), "phi_a": ("initial disk angle", None, False),
            "alpha_start": ("tracking weight where continuation starts", 0.0, False),
            "alpha": ("tracking weight", 0.0, False), "beta": ("final-state weight", 0.0, True),
            "delta": ("mass-velocity weight", 0.0, True)}
    out = [Setting(k, raw[k], m, low=lo, low_inclusive=inc) for k, (m, lo, inc) in spec.items()]
    out.append(Setting("direct_intervals", raw["direct_intervals"], "collocation intervals of the direct method",
                       low=10, low_inclusive=True, kind="int"))
    out.append(Setting("bvp_tol", raw["bvp_tol"], "tolerance of the indirect (BVP) solve", low=0.0, high=1e-2))
    return out


def _disk_tracking_settings():
    return [robot_group("pr_disk_two_rails.json"), flat(_disk_maneuver())]


ENTRIES: list[Entry] = [
    Entry("pr-ball-free", "putkaradze-rogers", "Eq. (2.3)", "Uncontrolled ball with moving masses",
       ledger_items=L("pr", "(2.3)"),
       chapter="chapters/pr_dynamics", label="sec-pr-ball-free", run="rollingrobots.ball.results:ball_free",
       criteria=(C("(2.3) against an independent Newton-Euler derivation at random states",
                   "pr_dynamics:ball_vs_newton_euler_max_rel"),
                 C("the energy drift with the masses held fixed (a conservative motion)",
                   "pr_dynamics:fixed_masses_energy_drift")),
       settings=_ball_model("pr_ball_three_rails.json")),
    Entry("pr-disk-free", "putkaradze-rogers", "Eqs. (2.6)-(2.8)", "Uncontrolled rolling disk",
       ledger_items=L("pr", "(2.6)..(2.8)"),
       chapter="chapters/pr_dynamics", label="sec-pr-disk-free", run="rollingrobots.ball.results:disk_free",
       criteria=(C("(2.6) against the ball's (2.3) restricted to the plane", "pr_dynamics:disk_vs_ball_max_rel"),),
       settings=_ball_model("pr_disk_two_rails.json")),
    Entry("pr-fig3.1", "putkaradze-rogers", "Eqs. (3.12)-(3.17), Fig. 3.1", "Desired path of the disk",
       ledger_items=L("pr", "(3.12)..(3.17)", "Fig. 3.1"),
       chapter="chapters/pr_paths", label="sec-pr-fig31", errata="errata-pr-cubic",
       run="rollingrobots.ball.results:fig31",
       criteria=(C("the printed cubic's claimed end properties, checked one by one (the end velocities are "
                   "not zero)", "pr_paths:fig31_velocity_claims"),),
       no_settings=PATH_DATA),
    Entry("pr-fig3.2", "putkaradze-rogers", "Eqs. (3.42)-(3.44), Fig. 3.2", "Desired path of the ball",
       ledger_items=L("pr", "(3.42)..(3.44)", "Fig. 3.2"),
       chapter="chapters/pr_paths", label="sec-pr-fig32", errata="errata-pr-cubic",
       run="rollingrobots.ball.results:fig32",
       criteria=(C("the printed cubic's claimed end properties, checked one by one", "pr_paths:fig32_velocity_claims"),),
       no_settings=PATH_DATA),
    Entry("pr-obstacles", "putkaradze-rogers", "Eqs. (3.45)-(3.47)", "Obstacle potentials",
       ledger_items=L("pr", "(3.45)..(3.47)"),
       chapter="chapters/pr_paths", label="sec-pr-obstacles", run="rollingrobots.ball.results:obstacles",
       criteria=(C("the potentials' values at the centre (h, and h rho^4) and far away (0)",
                   "tests/test_pr_paths.py::test_obstacle_functions",
                   "equal to pytest.approx (relative 1e-6); far away below 1e-10"),),
       no_settings="the potentials' shape; it depends on no model"),
    Entry("pr-disk-controlled", "putkaradze-rogers", "Eqs. (3.18)-(3.28)", "Controlled equations of the disk",
       ledger_items=L("pr", "(3.18)..(3.28)"),
       chapter="chapters/pr_disk_control", label="sec-pr-disk-controlled", errata="errata-pr-extraction",
       run="rollingrobots.ball.results:disk_controlled",
       criteria=(C("the printed (3.23)-(3.26) against the SymPy derivation",
                   "pr_disk_control:printed_3_23_3_26_agree_symbolically"),
                 C("the control minimising the Hamiltonian against the printed (3.26) at random states",
                   "pr_disk_control:max_rel_error_pi_vs_printed_3_26")),
       settings=_ball_model("pr_disk_two_rails.json")),
    Entry("pr-disk-tracking", "putkaradze-rogers", "Sec. 3.1, (3.28) with Fig. 3.1's path",
       "A rest-to-rest maneuver of the disk: the cheapest certified local minimum found",
       ledger_items=BOOK_ITEM("a rest-to-rest maneuver of the disk within its reach") + L("pr", "(3.28)"),
       chapter="chapters/pr_disk_maneuver", label="sec-pr-disk-tracking",
       run="rollingrobots.ball.results:disk_tracking",
       reason="Fig. 3.1's path (10 radii in 2 time units) is far beyond what gravity's torque on the masses' "
              "offset centre of mass gives at rest (angular acceleration about 0.086; a heuristic that leaves "
              "out the masses' reaction torques; the direct method's first step tried at Fig. 3.1's parameters, "
              "b = b_e = 2 and z_b = 10, stops at IPOPT's iteration limit with the dynamics violated: "
              "evidence, not proof); the book "
              "moves it 1 radius in 10 time units along the same path shape (data/pr_disk_tracking.json)",
       criteria=(C("re-simulating the extremal's controls retraces the solution", "pr_disk_maneuver:resimulation_error"),
                 C("the stationarity of the Hamiltonian in the control", "pr_disk_maneuver:max_abs_H_u"),
                 C("the gap between the indirect cost and the Richardson-extrapolated direct cost",
                   "pr_disk_maneuver:relative_gap_direct_extrapolated"),
                 C("the headline is the cheapest certified local minimum found: no focal time in (0, T] with the "
                   "final-state weight's curvature, index 0", "pr_disk_maneuver:headline_local_minimum"),
                 C("the transcription's reduced Hessian has no negative eigenvalue at either extremal, on two "
                   "meshes", "pr_disk_maneuver:reduced_hessian_negative_by_extremal_and_mesh"),
                 C("the gap between the headline's indirect cost and its Richardson-extrapolated direct cost (both "
                   "meshes on the same extremal)", "pr_disk_maneuver:cold_relative_gap_extrapolated")),
       settings=_disk_tracking_settings),
    Entry("pr-ball-controlled", "putkaradze-rogers", "Eqs. (3.34)-(3.65)", "Controlled equations of the ball",
       ledger_items=L("pr", "(3.34)..(3.65)"),
       chapter="chapters/pr_ball_control", label="sec-pr-ball-controlled",
       errata="errata-pr-357", run="rollingrobots.ball.results:ball_controlled",
       criteria=(C("Omega' of the controlled equations against (2.3)", "pr_ball_control:max_rel_error_Omega_dot_vs_2_3"),
                 C("the Hamiltonian structure by central differences",
                   "pr_ball_control:max_error_hamiltonian_structure"),
                 C("the final conditions (3.38) (n + 5 + c rows, with Omega(b); the printed (3.57) has "
                   "c + n + 2 and omits Omega(b)) against a transcription of (3.38)",
                   "tests/test_pr_ball_control.py::test_final_conditions_match_the_paper",
                   "equal within atol 1e-14; their costate parts against central differences within rtol 1e-7")),
       settings=_ball_model("pr_ball_three_rails.json")),
    Entry("pr-appendixA", "putkaradze-rogers", "Appendix A, (A.5)-(A.71)", "Hand-derived H_x of the disk and ball",
       ledger_items=L("pr", "(A.5)..(A.71)"),
       chapter="chapters/pr_appendix_a", label="sec-pr-appendix-a", errata="errata-pr-a15",
       run="rollingrobots.ball.results:appendix_a",
       criteria=(C("the printed (A.15) against the derivation (a formula 'agrees' when its largest relative "
                   "error at random points is below appendix_a.audit.STATUS_RTOL = 1e-6)", "pr_appendix_a:A.15"),
                 C("the printed (A.64) against the derivation", "pr_appendix_a:A.64"),
                 C("(A.15)'s error as extracted", "tests/test_pr_appendix_a.py::test_A15_as_extracted_is_wrong",
                   "largest relative error > 1e-2")),
       settings=_appendix_a_settings),
]
