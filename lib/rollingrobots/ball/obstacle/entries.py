"""The registry entries of the ball's obstacle problem (Putkaradze & Rogers Fig. 3.3 and the book's
extensions), and what ``--set`` may change in each.

Each :class:`~rollingrobots.registry.Entry` names its run function in
:mod:`rollingrobots.ball.obstacle.results`, the ledger items it covers, the criteria its status
rests on, and its settings: the robot's parameters (from :mod:`rollingrobots.ball.entries`), the
obstacle's centre, radius and height (defaults from the sigmoid obstacle (3.46) of
``data/pr_ball_obstacles.json``, read when asked), and the side or pipeline a result takes.
:mod:`rollingrobots.catalogue` collects them.

>>> [s.name for s in _obstacle("pr_ball_obstacles.json")]
['obstacle_x', 'obstacle_y', 'obstacle_radius', 'obstacle_height']
"""

from __future__ import annotations

from rollingrobots.ball.entries import robot_group
from rollingrobots.registry import BOOK_ITEM, L, Entry
from rollingrobots.registry import Criterion as C
from rollingrobots.settable import Setting, flag, flat, positive

__all__ = ["ENTRIES"]

_ROBOT = "pr_ball_three_rails.json"


def _obstacle(data_file: str) -> list[Setting]:
    """The obstacle's centre, radius and height (``obstacle_x``, ``obstacle_y``, ``obstacle_radius``,
    ``obstacle_height``), defaults from the sigmoid obstacle of ``data_file``.  The centre stays in
    the square the maneuver crosses, widened by one unit; the radius below 1 (the course is about
    1.4 long)."""
    from rollingrobots import paths

    ob = paths.load_json(data_file)["obstacles"]["tanh"][0]
    return [Setting("obstacle_x", ob["center"][0], "obstacle centre, first coordinate (radii)", low=-1.0,
                    low_inclusive=True, high=2.0),
            Setting("obstacle_y", ob["center"][1], "obstacle centre, second coordinate (radii)", low=-1.0,
                    low_inclusive=True, high=2.0),
            Setting("obstacle_radius", ob["radius"], "obstacle radius for the GC (radii)", low=0.0, high=1.0),
            Setting("obstacle_height", ob["height"], "obstacle height h of (3.46)", low=0.0)]


def _fig33_obstacle() -> list[Setting]:
    """The obstacle of ``pr-fig3.3`` (``data/pr_ball_obstacles.json``; the same names, shared by every
    id with an obstacle), and the side of it the solution is followed on
    (:mod:`rollingrobots.ball.obstacle.sides`).  Lengths in radii (the model has r = 1)."""
    from rollingrobots import paths

    ob = paths.load_json("pr_ball_obstacles.json")["obstacles"]["tanh"][0]
    return [Setting("obstacle_x", ob["center"][0], "obstacle centre, first coordinate (radii)"),
            Setting("obstacle_y", ob["center"][1], "obstacle centre, second coordinate (radii)"),
            positive("obstacle_radius", ob["radius"], "obstacle radius for the GC (radii), both functions"),
            positive("obstacle_height", ob["height"], "height of the selected function's obstacle "
                                                      "(default 20 for (3.46); (3.47) keeps 1e6 unless set)"),
            Setting("side", "left", "the extremal followed: left (the stored solution's side of the "
                                    "obstacle, seen from z_a) or right", kind="choice", choices=("left", "right")),
            Setting("checks", "full", "full (every check, both functions, figures) or indirect (the selected "
                                      "function's solution and its residual checks: a sweep's point)",
                    kind="choice", choices=("full", "indirect")),
            Setting("bvp_tol", paths.load_json("pr_ball_obstacles.json")["bvp_tol"],
                    "relative tolerance of solve_bvp (a looser one thins the stored mesh first)", low=0.0, high=1e-2),
            Setting("path_step", 0.0, "0: the obstacle moves from the side's reference in one straight segment; "
                                      "h > 0: first along v_1, then v_2, in steps of at most h (radii) through "
                                      "the nodes of a grid of spacing h, each node solved once per process",
                    low=0.0, low_inclusive=True, high=1.0)]


def _fig33_settings():
    return [robot_group(_ROBOT),
            flat([flag("relu4", "top-level keys for (3.47) instead of (3.46)"),
                  flag("from_scratch", "re-run the whole pipeline (any robot change does so: the stored warm "
                                       "start is for the default robot)")] + _fig33_obstacle())]


def _branches_settings():
    return [robot_group(_ROBOT),
            flat(_obstacle("pr_ball_obstacles.json")
                 + [flag("from_scratch", "re-run the whole pipeline (Fig. 3.3 from nothing, then the traces; "
                                         "any obstacle or robot change does so)")])]


def _course_settings():
    return [robot_group(_ROBOT),
            flat([flag("from_scratch", "re-run the whole pipeline (any robot change does so)")])]


ENTRIES: list[Entry] = [
    Entry("pr-fig3.3", "putkaradze-rogers", "Fig. 3.3, (3.65)", "Obstacle avoidance of the ball",
       ledger_items=L("pr", "Fig. 3.3", "(3.65)"),
       chapter="chapters/pr_obstacle_avoidance", label="sec-pr-fig33",
       run="rollingrobots.ball.obstacle.results:fig33",
       reason="the figure's parameters are not in the paper (they are in the authors' later numerical paper, "
              "not available here): the book chose the robot, the horizon T = 10 and the obstacles "
              "(data/pr_ball_obstacles.json); the paper gives no horizon for Fig. 3.3 (T = 0.5 is Fig. 3.2's "
              "desired path), and by a heuristic (gravity's torque on the displaced centre of mass at rest, "
              "leaving out the masses' reaction torques) T = 0.5 would need about 200 times the acceleration "
              "gravity gives (the book has not solved at T = 0.5; orthogonal rails cannot all move the centre "
              "of mass the same way, which the heuristic also ignores)",
       criteria=(C("re-simulating the extremal's controls with the hand-written (2.3) retraces the path", "pr_obstacle_avoidance:tanh_resimulation"),
                 C("the stationarity of the Hamiltonian in the control", "pr_obstacle_avoidance:tanh_max_abs_H_u"),
                 C("the sigmoid obstacle is avoided (the least clearance stays positive)",
                   "pr_obstacle_avoidance:tanh_min_clearance"),
                 C("the gap between the indirect cost and the extrapolated direct cost",
                   "pr_obstacle_avoidance:tanh_direct_extrapolated_gap"),
                 C("the sigmoid obstacle's extremal is a strict local minimum: no focal time past the short arc "
                   "before b, index 0", "pr_obstacle_avoidance:tanh_local_minimum"),
                 C("the same for the cutoff (3.47)", "pr_obstacle_avoidance:relu4_local_minimum"),
                 C("the transcription's reduced Hessian has no negative eigenvalue (sigmoid, 75 and 150 intervals)",
                   "pr_obstacle_avoidance:tanh_reduced_hessian_negative_150"),
                 C("a Richardson value of the cold start's two meshes only when their paths agree (which "
                   "extremals the cold start reaches, rounding decides)",
                   "pr_obstacle_avoidance:tanh_cold_richardson_follows_paths"),
                 C("at the sigmoid obstacle the second kind of extremal (both sides) is a certified local minimum "
                   "and dearer: the cheapest certified local minimum found is the continuation's",
                   "pr_obstacle_avoidance:tanh_headline_extremal")),
       settings=_fig33_settings),
    Entry("pr-obstacle-branches", "putkaradze-rogers", "Fig. 3.3 extended, (3.46), (3.65)",
       "Both sides of the obstacle: the families in the obstacle's offset, their folds, the switch",
       ledger_items=L("pr", "Fig. 3.3", "(3.46)", "(3.65)"),
       chapter="chapters/pr_obstacle_branches",
       label="sec-pr-obstacle-branches", run="rollingrobots.ball.obstacle.results:branches",
       reason="an extension of Fig. 3.3 on the book's maneuver (data/pr_ball_obstacles.json): the paper shows "
              "one solution; the families, folds and switch are the book's, and the switch is the traced "
              "kind of extremal's: a second kind, found from a cold start, is cheaper on the right there",
       criteria=(C("a fold found by the continuation is a fold of the BVP: the determinant of its collocation "
                   "Jacobian at fixed s changes sign across it", "pr_obstacle_branches:folds_det_sign_changes"),
                 C("the stationarity of the Hamiltonian in the control on the verified members",
                   "pr_obstacle_branches:max_abs_H_u"),
                 C("re-simulating the extremal's controls with the hand-written (2.3) retraces the paths",
                   "pr_obstacle_branches:max_resimulation"),
                 C("the direct method from a cold start on each side reaches the switch pair (the largest "
                   "distance between its paths and the indirect ones)", "pr_obstacle_branches:pair_cold_max_z_difference"),
                 C("the Morse index of every traced family, read by the reduced Hessian at the extremal on 75 and "
                   "150 intervals, changes by exactly one across each fold",
                   "second_order:obstacle_fold_index_changes"),
                 C("the switch pair are two local minima (index 0) of equal cost: a Maxwell point",
                   "second_order:obstacle_switch_indices")),
       settings=_branches_settings),
    Entry("pr-obstacle-course", "putkaradze-rogers", "(3.45) with three obstacles, (3.65)",
       "An obstacle course: a gap threaded, a second turn",
       ledger_items=BOOK_ITEM("an obstacle course of three obstacles") + L("pr", "(3.45)", "(3.65)"),
       chapter="chapters/pr_obstacle_branches", label="sec-pr-obstacle-course",
       run="rollingrobots.ball.obstacle.results:course",
       reason="the paper sums (3.45) over K obstacles but solves none with K > 1: the course is the book's "
              "(data/pr_ball_obstacle_course.json)",
       criteria=(C("re-simulating the extremal's controls with the hand-written (2.3) retraces the path",
                   "pr_obstacle_branches:course_resimulation"),
                 C("the stationarity of the Hamiltonian in the control", "pr_obstacle_branches:course_max_abs_H_u"),
                 C("the path threads the gap between A and B", "pr_obstacle_branches:course_threads_gap"),
                 C("the gap between the indirect cost and the extrapolated direct cost",
                   "pr_obstacle_branches:course_direct_extrapolated_gap"),
                 C("the headline is the cheapest certified local minimum found: both extremals (the "
                   "continuation's and the cold start's) have no focal time past the short arc before b, index "
                   "0, and no negative reduced-Hessian eigenvalue on 75 and 150 intervals",
                   "pr_obstacle_branches:course_headline_extremal")),
       settings=_course_settings),
]
