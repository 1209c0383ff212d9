"""What tools/mutation.py (the runners) and tools/mutation_report.py (the record and the estimates)
both need: the paths of the staging and of the record, mutmut's exit codes, the scope (setup.cfg
``[mutmut]`` and ``OWN_TESTS``), the equivalence judgments and the seeded sample order.  Both import
it; neither imports the other's callers (the report module never imports the runners)."""

from __future__ import annotations

import configparser
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STAGE = ROOT / "build" / "mutation"
EQUIVALENT = ROOT / "tools" / "mutation_equivalent.json"
OUT = ROOT / "data" / "benchmarks" / "mutation.json"

STATUS = {1: "killed", 3: "killed", 0: "survived", 5: "no tests", 33: "no tests", 34: "skipped",
          36: "timeout", -24: "timeout", 24: "timeout", 152: "timeout", 255: "timeout", None: "not checked"}

def configured_modules() -> list[str]:
    """The dotted names of the files ``[mutmut] only_mutate`` of setup.cfg lists (``rollingrobots.so3``, ...)."""
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / "setup.cfg")
    files = [x.strip() for x in cfg.get("mutmut", "only_mutate").splitlines() if x.strip()]
    return [p.removeprefix("src/").removesuffix(".py").replace("/", ".") for p in files]


VERDICTS = STAGE / "verdicts.json"
SAMPLES = STAGE / "samples.json"


def _function_of(mutant: str) -> str:
    return mutant.rsplit(".", 1)[-1].split("__mutmut_")[0]


def _carried(statuses=("killed", "timeout")) -> dict[str, str]:
    """Earlier verdicts (of the given statuses) of mutants whose function is unchanged."""
    verdicts = json.loads(VERDICTS.read_text()) if VERDICTS.exists() else {}
    current = {}
    for meta in sorted((STAGE / "mutants" / "src").rglob("*.py.meta")) if (STAGE / "mutants").exists() else ():
        hashes = json.loads(meta.read_text()).get("hash_by_function_name", {})
        current.update({f"{_module_of(meta)}.{f}": h for f, h in hashes.items()})
    return {k: st for k, (st, h) in verdicts.items()
            if st in statuses and current.get(f"{k.rsplit('.', 1)[0]}.{_function_of(k)}") == h}


def _carried_kills() -> set[str]:
    """Mutants killed in an earlier run whose function is unchanged."""
    return set(_carried())


def _module_of(meta: Path) -> str:
    return str(meta.relative_to(STAGE / "mutants" / "src")).removesuffix(".py.meta").replace("/", ".")


DIRECT = STAGE / "direct.json"
CLEAN = STAGE / "clean_seconds.json"
TIMES = STAGE / "times_of_direct_runs.json"   # wall and CPU time of each direct run (not direct*.json)
# the unit test file(s) of each module's own paper section / concept, for ``direct``: the module's own
# test module where it has one, else the test module of the paper section that exercises it.  The clean
# (unmutated) run time of each selection is measured once per staging (build/mutation/clean_seconds.json)
# and sets the per-mutant timeout, TIMEOUT(clean) below.
OWN_TESTS = {
    "rollingrobots.so3": ["tests/test_so3.py", "tests/test_so3_exact.py"],
    "rollingrobots.liegroup": ["tests/test_liegroup.py"],
    "rollingrobots.liegroup_adaptive": ["tests/test_liegroup_adaptive.py"],
    # with the three obstacle-branch tests whose pseudo-arclength steps must land on the stored trace's
    # points and fold: they pin the step control (its growth after an easy corrector), which
    # test_continuation's own problems do not
    "rollingrobots.continuation": [
        "tests/test_continuation.py",
        "tests/test_pr_obstacle_branches.py::test_continuation_from_fig33_lands_on_the_stored_family",
        "tests/test_pr_obstacle_branches.py::test_near_family_from_the_mirrored_reference",
        "tests/test_pr_obstacle_branches.py::test_continuation_turns_at_the_stored_fold"],
    # of the nine re-derivations of the committed generated modules (about 20 s each) only the one with a
    # CasADi backend: the fast tests exercise the printers on small expressions
    "rollingrobots.codegen": ["tests/test_codegen.py", "-k", "not committed_generated_module or yoke_casadi"],
    # its own test (the double integrator solved by hand) and the disk maneuver of Putkaradze & Rogers
    # (2018) sec. 5
    "rollingrobots.direct": ["tests/test_direct.py", "tests/test_pr_disk_maneuver.py"],
    "rollingrobots.perturb": ["tests/test_perturb.py"],
    # the second-order conditions: the hand-solved problems (oscillator, sphere, SO(3), Heisenberg)
    "rollingrobots.second_order": ["tests/test_second_order.py"],
    "rollingrobots.reduced_hessian": ["tests/test_second_order.py"],
    "rollingrobots.sphero.model": ["tests/test_ohsawa_kinematics.py"],
    # the holonomy half of the file (sec. 5): its first half, the symbolic curvature, bracket and rank
    # checks of sec. 4, takes minutes and calls no holonomy function
    "rollingrobots.sphero.holonomy": ["tests/test_ohsawa_geometry.py", "-k", "area_rule or stokes or open_loops or "
                                      "holonomy or beta_two_pi or composed_loops or pure_rotation or example51"],
    "rollingrobots.sphero.extremals": ["tests/test_ohsawa_optimal.py"],
    # without the SymPy re-derivations of (2.3) and (2.6)-(2.8) (most of the file's 90 s), which check the
    # derivation, not the numerical module
    "rollingrobots.ball.dynamics": ["tests/test_pr_dynamics.py", "-k", "not step_by_step and not disk_derived"],
    "rollingrobots.ball.rails": ["tests/test_pr_rails.py", "tests/test_pr_rails_names.py"],
    # with the central-difference check of the obstacle potential's derivatives, the one test that calls
    # obstacle_derivatives (the ball's obstacle TPBVP uses them)
    "rollingrobots.ball.paths": ["tests/test_pr_paths.py",
                                 "tests/test_pr_ball_control.py::test_obstacle_derivatives_by_central_differences"],
    # newton_euler is the independent check of dynamics: test_pr_dynamics compares the two
    "rollingrobots.ball.newton_euler": ["tests/test_pr_dynamics.py", "tests/test_pr_rails.py", "-k",
                                        "newton_euler or disk_2_6"],
    # the disk and ball TPBVPs without the SymPy checks of their derivation (regularity, the structured
    # costate rows): those test ball/disk_control, not the numerical problem classes
    "rollingrobots.ball.disk_tpbvp": ["tests/test_pr_disk_control.py", "-k",
                                      "not derivation_is_regular and not structured_costate"],
    "rollingrobots.ball.ball_tpbvp": ["tests/test_pr_ball_control.py", "-k", "not derivation_is_regular and not "
                                      "direct_model_is_the_derivations and not costate_theta_blocks"],
    "rollingrobots.yoke.simulate": ["tests/test_fiori_simulations.py"],
    "rollingrobots.yoke.simulations": ["tests/test_fiori_simulations.py"],
    # with the re-derivation of the committed yoke_equations module, the check of codegen_functions
    "rollingrobots.yoke.lagrange_dalembert": [
        "tests/test_fiori_equations.py",
        "tests/test_codegen.py::test_committed_generated_module_is_what_the_derivation_produces[yoke_equations]"],
    # Lemma 1 on (so(3))^3, with the two tests elsewhere that call the operator: Appendix C's inversion
    # against a direct solve, and (99) against the generated operator and the kinetic energy
    "rollingrobots.yoke.inertia_operator": [
        "tests/test_fiori_variations.py", "tests/test_fiori_lagrangian.py::test_inertia_operator_lemma1_and_appendix_c",
        "tests/test_fiori_euler_poincare.py::test_generated_operator_equals_the_printed_99_and_gives_the_kinetic_energy"],
    # the tests of the file that call invariants (the others check the Euler-Poincare derivation)
    "rollingrobots.yoke.invariants": ["tests/test_fiori_euler_poincare.py", "-k",
                                      "contact_angular_momentum_balance or equilibria"],
    # --- the modules that decide status labels and key numbers: the results modules (what the
    # registry reproduces), Appendix A's audit, the obstacle and gait modules; each with the unit test
    # file(s) that call it
    "rollingrobots.yoke.euler_poincare": ["tests/test_fiori_euler_poincare.py"],
    "rollingrobots.yoke.results": ["tests/test_fiori_lagrangian.py", "tests/test_fiori_optimal.py"],
    # the same selection as yoke.results (one clean run for both)
    "rollingrobots.yoke.optimal_results": ["tests/test_fiori_lagrangian.py", "tests/test_fiori_optimal.py"],
    "rollingrobots.sphero.results": ["tests/test_ohsawa_optimal.py"],
    "rollingrobots.sphero.gait": ["tests/test_ohsawa_optimal_gait.py"],
    "rollingrobots.sphero.gait_results": ["tests/test_ohsawa_optimal_gait.py"],
    # no unit test file of its own: the two tests that reproduce its entries (pr-ball-free's export,
    # pr-disk-free's settings); the rest of it runs only in the chapters
    "rollingrobots.ball.results": ["tests/test_pr_dynamics.py::test_free_export_has_the_documented_arrays",
                                   "tests/test_cli.py::test_settings_are_used"],
    # Appendix A: the two transcriptions, the audit and the display share one selection (one clean
    # run), the one of the module they were split from; appendix_a.table is data only, not mutated
    # the label that orders two extremals' costs (it decides lower_local_optimum and the
    # obstacle problem's cheaper kind): the tests of its rule and of its constant
    "rollingrobots.ball.cost_order": ["tests/test_status_labels.py", "-k",
                                      "lower_local_optimum or cheaper_kind"],
    "rollingrobots.ball.appendix_a.disk": ["tests/test_pr_appendix_a.py", "tests/test_ledger_pr_appendix.py"],
    "rollingrobots.ball.appendix_a.ball": ["tests/test_pr_appendix_a.py", "tests/test_ledger_pr_appendix.py"],
    "rollingrobots.ball.appendix_a.audit": ["tests/test_pr_appendix_a.py", "tests/test_ledger_pr_appendix.py"],
    "rollingrobots.ball.appendix_a.display": ["tests/test_pr_appendix_a.py", "tests/test_ledger_pr_appendix.py"],
    "rollingrobots.ball.obstacle.results": ["tests/test_pr_obstacle_branches.py"],
    # the branch tests only (test_pr_obstacle_edges calls it too, but another 190 s clean run a mutant)
    "rollingrobots.ball.obstacle.branches": ["tests/test_pr_obstacle_branches.py"],
    "rollingrobots.ball.obstacle.branches_cache": ["tests/test_pr_obstacle_branches.py"],
    "rollingrobots.ball.obstacle.course": ["tests/test_pr_obstacle_branches.py"],
    "rollingrobots.ball.obstacle.map_edges": ["tests/test_pr_obstacle_edges.py"],
    "rollingrobots.ball.obstacle.cold_start": ["tests/test_pr_obstacle_edges.py"],
    "rollingrobots.ball.obstacle.cost_map": ["tests/test_pr_obstacle_edges.py"],
    # the sweep tests that call it (the stored Fig. 3.3 points, the right side's branch, a stored
    # failure, the path step), without the Dask cluster runs
    "rollingrobots.ball.obstacle.sides": ["tests/test_sweep.py", "-k", "stored_fig33_points or right_side or "
                                          "stored_failed or path_step"],
}


def TIMEOUT(clean: float) -> float:
    """The per-mutant timeout of a selection whose clean run took ``clean`` seconds (wall time, at most
    its CPU time on an idle machine): a mutant whose test process uses five times as much CPU time (at
    least a minute) is taken to hang, and counts as caught ('timeout'), as mutmut counts it.  It is a
    limit on CPU time (RLIMIT_CPU), not on wall time, so a loaded machine cannot turn a slow survivor
    into a timeout; a wall limit of 20 times as much is the last resort."""
    return max(60.0, 5.0 * clean)


def equivalent_judgments() -> dict[str, str]:
    """Mutant -> the reason it is judged equivalent (tools/mutation_equivalent.json; empty without it)."""
    return json.loads(EQUIVALENT.read_text())["equivalent"] if EQUIVALENT.exists() else {}


def run_prefix(order: list[str], counted) -> list[str]:
    """The longest prefix of the seeded ``order`` whose every mutant ``counted`` accepts (run, or judged
    equivalent and so skipped by the runner): itself a uniform random sample (a run stopped early, or a
    sample being extended, never counts a mutant beyond it)."""
    n = 0
    while n < len(order) and counted(order[n]):
        n += 1
    return order[:n]


def shuffle_order(module: str, names: list[str], seed: int) -> list[str]:
    """Every one of ``names`` in the seeded random order whose first n are ``draw_sample``'s sample of n."""
    import random

    order = sorted(names)
    random.Random(f"{seed}:{module}").shuffle(order)
    return order
