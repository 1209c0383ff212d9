"""Registry entries ``pr-fig3.3`` (Putkaradze & Rogers Fig. 3.3), ``pr-obstacle-course`` and
``pr-obstacle-branches``: the reproductions (numbers, figures, exports) built on
:mod:`~rollingrobots.ball.obstacle.sides`, :mod:`~rollingrobots.ball.obstacle.course` and
:mod:`~rollingrobots.ball.obstacle.branches`; their figures are drawn by
:mod:`~rollingrobots.ball.obstacle.figures`."""

from __future__ import annotations

import json

import numpy as np

from rollingrobots.ball.obstacle.figures import (KINDS, bifurcation_figure, clearance_figure,
                                                continuation_figure, course_figure, fig33_figure,
                                                paths_figure)
from rollingrobots.ball.cost_order import lower_local_optimum
from rollingrobots.registry import Reproduction

def cold_numbers(cold: dict) -> dict:
    """The cold start's top-level keys: its costs on both meshes, the extremal solve_bvp reaches
    from the coarse one, ``cost_direct_cold_extrapolated`` and ``cold_meshes_same_extremal``, as
    :func:`~rollingrobots.ball.ball_maneuver.cold_comparison` decided them by
    :func:`rollingrobots.direct.richardson`: the Richardson value (4 J_300 - J_150) / 3 only when
    both meshes found the same extremal (their GC paths within
    :data:`rollingrobots.direct.SAME_EXTREMAL_PATH_TOL`), else null -- an extrapolation between
    two extremals is the value of none of them."""
    return {k: cold[k] for k in ("cost_direct_cold", "cost_direct_cold_fine", "cost_direct_cold_extrapolated",
                                 "cold_meshes_same_extremal", "cost_indirect_from_cold")}


def _params_json(man) -> str:
    """``pr-ball-free``'s params (the robot) plus the obstacles."""
    raw = man.robot.to_dict()
    raw["obstacles"] = [{"center": list(o.center), "radius": o.radius, "height": o.height, "kind": o.kind,
                         "eps": o.eps} for o in man.obstacles]
    return json.dumps(raw)


def _export_arrays(man, res, prefix: str = "", n: int = 2001) -> dict:
    """t, theta, theta_dot, u, quat (scalar first, body to spatial), Omega, z on n uniform points."""
    from rollingrobots.ball import ball_maneuver as bm

    s = bm.samples(man, res, n)
    Y = s["y"]
    out = {f"{prefix}theta": Y[:3].T, f"{prefix}theta_dot": Y[3:6].T, f"{prefix}u": s["u"].T,
           f"{prefix}quat": Y[6:10].T, f"{prefix}Omega": Y[10:13].T, f"{prefix}z": Y[13:15].T}
    return {"t": s["t"], **out}


# --- Fig. 3.3: the ball avoids obstacles ----------------------------------------------------


def _fig33_one(kind: str, from_scratch: bool, robot: dict | None = None, obstacle: dict | None = None,
               side: str = "left", checks_scope: str = "full", bvp_tol: float | None = None,
               path_step: float = 0.0):
    """One obstacle function of ``pr-fig3.3``: the solution on ``side`` at ``obstacle`` (overrides of
    the book's ``center``, ``radius``, ``height``), by
    :func:`~rollingrobots.ball.obstacle.sides.solve_side`; with ``checks_scope`` ``indirect`` only
    the checks that need no further solve or integration."""
    import dataclasses

    from rollingrobots.ball import ball_maneuver as bm
    from rollingrobots.ball.obstacle import sides

    man = bm.BallManeuver.from_json(kind=kind)
    if robot:       # the stored warm start is for the default robot: another robot starts from nothing
        man = dataclasses.replace(man, robot=man.robot.replace(**robot))
    if bvp_tol is not None:
        man = dataclasses.replace(man, bvp_tol=bvp_tol)
    ob = man.obstacles[0]
    target = {"center": ob.center, "radius": ob.radius, "height": ob.height, **(obstacle or {})}
    warm = None if (from_scratch or robot) else bm.load_warm(kind)
    out = sides.solve_side(man, side, target, warm=warm, path_step=path_step)
    man = out["maneuver"]
    full = checks_scope == "full"
    checks = bm.verify(man, out, integrations=full)
    cost = man.cost(out["result"])
    numbers = {
        "cost": cost, "min_clearance": checks["min_clearance"],
        "max_bvp_residual": checks["max_bvp_residual"], "max_abs_H_u": checks["max_abs_H_u"],
        "min_normal_force": checks["min_normal_force"], "z_final": checks["z_final"],
        "final_speed": checks["final_speed"],
        "continuation_steps": sum(1 for r in out["path"] if r.accepted),
        "solve_seconds": out["solve_seconds"],
        "from_stored_warm_start": warm is not None,
        "pipeline_seconds_when_stored": warm["pipeline_seconds"] if warm else None,
        "obstacle": {"center": list(man.obstacles[0].center), "radius": man.obstacles[0].radius,
                     "height": man.obstacles[0].height},
        "side": side, "side_taken": sides.side_taken(man, out["result"]),
        "reference_center": out["reference_center"],
        "position_steps": sum(1 for r in out["position_path"] if r["accepted"]),
        "checks_scope": checks_scope,
        "checks": {k: v for k, v in checks.items() if k != "samples"},
        "continuation": [r.as_dict() for r in out["path"]],
    }
    if full:
        direct = bm.direct_comparison(man, out)
        numbers.update({"cost_direct": direct["cost_direct"], "cost_direct_fine": direct["cost_direct_fine"],
                        "cost_direct_extrapolated": direct["cost_direct_extrapolated"],
                        "direct_meshes_same_extremal": direct["direct_meshes_same_extremal"],
                        "max_z_difference_direct_meshes": direct["max_z_difference_direct_meshes"],
                        "direct_intervals": direct["direct_intervals"],
                        "mesh_refinement": bm.mesh_refinement(man, out)})
        numbers.update(_second_order_keys(man, out["result"]))
    return man, out, checks, numbers


def _second_order_keys(man, res) -> dict:
    """``second_order`` (the interface's fields) of the extremal ``res`` and its details
    (:func:`rollingrobots.ball.obstacle.second_order.certificate`: the focal search's uncertified
    arc, the flat end's focal times, the reduced Hessian on each mesh, seconds)."""
    from rollingrobots.ball.obstacle import second_order as bso

    cert = bso.certificate(man, res)
    return {"second_order": cert.pop("second_order"), "second_order_details": cert}


def cheapest_certified(extremals: list) -> dict:
    """The headline of a list of certified extremals (each with ``name``, ``cost`` and
    ``second_order``): the cheapest certified local minimum, or the cheapest extremal when none is
    certified.  Returns ``headline_extremal`` (its name), ``cost_headline``, ``headline_certified``
    and ``second_order`` (the headline's), as ``pr-disk-tracking`` reports them.

    >>> so = {"local_minimum": True}
    >>> es = [{"name": "a", "cost": 2.0, "second_order": so},
    ...       {"name": "b", "cost": 1.0, "second_order": {"local_minimum": False}}]
    >>> {k: v for k, v in cheapest_certified(es).items() if k != "second_order"}
    {'headline_extremal': 'a', 'cost_headline': 2.0, 'headline_certified': True}
    """
    certified = [e for e in extremals if e["second_order"]["local_minimum"]]
    head = min(certified or extremals, key=lambda e: e["cost"])
    return {"headline_extremal": head["name"], "cost_headline": head["cost"],
            "headline_certified": bool(certified), "second_order": head["second_order"]}


def other_kind_at_fig33(man, numbers: dict | None = None) -> dict:
    """The second kind of extremal at the obstacle of ``man`` (Fig. 3.3's sigmoid by default):
    the second kind's cold starts of :func:`rollingrobots.ball.obstacle.cold_start.kind_at` on
    each side at that obstacle's offset, each side's cheapest kept (``pr-obstacle-branches`` runs
    it at its switch), each extremal kept certified (:func:`rollingrobots.ball.obstacle.second_order.certificate`).
    Also the plain tracking extremal (no obstacle) that solve_bvp reaches from the left cold
    start's first solve (:func:`~rollingrobots.ball.obstacle.cold_start.plain_extremal`), to set
    beside the plain extremal the height continuation starts from.  Returns the offset, the cold
    starts, ``extremals`` (name, kind, side, cost, checks, ``second_order`` and its details), the
    plain cost and the headline keys of :func:`cheapest_certified` over ``extremals``.  Given
    ``numbers`` (``pr-fig3.3``'s numbers of the same obstacle and function, full checks), the
    continuation's extremal comes first in ``extremals``, with its own certificate.  The book's
    chapter calls it beside ``pr-fig3.3`` (a cell of its own: its cold starts and certificates
    take about as long again)."""
    import time

    from rollingrobots.ball.obstacle import cold_start as ocold
    from rollingrobots.ball.obstacle import second_order as bso
    from rollingrobots.ball.obstacle.branches import OffsetFamily

    t0 = time.perf_counter()
    fam = OffsetFamily(man)
    s = fam.offset_of(man.obstacles[0].center)
    found = ocold.kind_at(fam, s)
    at = fam.at(s)
    extremals = []
    for sd in ("left", "right"):
        r, c = found["results"][sd], found["cold"][sd]
        cert = bso.certificate(at, r)
        extremals.append({"name": f"other kind, {sd}", "kind": "other kind", "side": c["side"],
                          "cost": found["extremals"][sd]["cost"], "cost_direct_cold": c["cost_direct_cold"],
                          **{k: v for k, v in found["extremals"][sd].items() if k != "cost"},
                          "second_order": cert.pop("second_order"), "second_order_details": cert})
    _, plain = ocold.plain_extremal(fam, found["cold"]["left"])
    if numbers is not None:
        extremals.insert(0, {"name": f"continuation, {numbers['side']}", "kind": "traced",
                             "side": numbers["side_taken"], "cost": numbers["cost"],
                             "max_abs_H_u": numbers["max_abs_H_u"],
                             "net_turns": numbers["cold_start"]["net_turns_indirect"],
                             "second_order": numbers["second_order"],
                             "second_order_details": numbers["second_order_details"]})
    return {"offset": s, "cold_start": {sd: ocold.public(c) for sd, c in found["cold"].items()},
            "starts": found["starts"], "extremals": extremals,
            "plain_cost_next_to_cold_start": float(fam.man.cost(plain)),
            **cheapest_certified(extremals), "seconds": time.perf_counter() - t0}


SETTINGS_FIG33 = ("relu4", "from_scratch", "obstacle_x", "obstacle_y", "obstacle_radius", "obstacle_height",
                  "side", "checks", "bvp_tol", "path_step")


def fig33(*, fast: bool = False, robot: dict | None = None, **settings) -> Reproduction:
    """``pr-fig3.3``: both obstacle functions; top-level keys for (3.46), or (3.47) with ``relu4=1``.

    ``from_scratch=1`` re-runs the whole pipeline (direct method, continuation) instead of starting
    from the stored warm start ``data/pr_ball_obstacles_warm.npz``; ``robot`` (overrides of the
    ball's parameters) does too, since the warm start is for the default robot.

    ``obstacle_x``, ``obstacle_y``, ``obstacle_radius`` move and resize the obstacle of both
    functions; ``obstacle_height`` sets the height of the selected function's obstacle (the other
    keeps its own); ``side`` (``left``, the stored solution's, or ``right``) picks the local optimum
    followed to that obstacle (:mod:`rollingrobots.ball.obstacle.sides`).  ``checks=indirect``
    computes only the selected function's solution with the checks that need no further solve
    (a sweep's point: no direct comparison, cold start, mesh refinement, costate re-integration,
    re-simulation, other function or figures); the default ``full`` computes everything.
    ``bvp_tol`` loosens (or tightens) solve_bvp's tolerance (the stored solution is at 1e-6).
    ``path_step`` h > 0 moves the obstacle from the side's reference along a lattice path of step h
    (:func:`~rollingrobots.ball.obstacle.sides.lattice_path`; a sweep on a grid of spacing h solves
    each grid node once per worker), 0 (default) in one straight segment.
    """
    unknown = set(settings) - set(SETTINGS_FIG33)
    if unknown:
        raise ValueError(f"unknown setting(s) {sorted(unknown)} for pr-fig3.3; valid: {', '.join(SETTINGS_FIG33)}")
    relu4, from_scratch = settings.get("relu4", 0), settings.get("from_scratch", 0)
    side, scope = settings.get("side", "left"), settings.get("checks", "full")
    tol = settings.get("bvp_tol")
    path_step = settings.get("path_step", 0.0)
    moved = {}
    if "obstacle_x" in settings or "obstacle_y" in settings:
        from rollingrobots.ball import ball_maneuver as bm

        c = bm.BallManeuver.from_json().obstacles[0].center
        moved["center"] = (settings.get("obstacle_x", c[0]), settings.get("obstacle_y", c[1]))
    if "obstacle_radius" in settings:
        moved["radius"] = settings["obstacle_radius"]
    first = "relu4" if relu4 else "tanh"
    other = "tanh" if relu4 else "relu4"
    own = {**moved, **({"height": settings["obstacle_height"]} if "obstacle_height" in settings else {})}
    if scope == "indirect":
        man, out, checks, numbers = _fig33_one(first, bool(from_scratch), robot, own, side, scope, tol, path_step)
        numbers = {"obstacle_function": KINDS[first], **numbers}
        return Reproduction(numbers=numbers)
    runs = {k: _fig33_one(k, bool(from_scratch), robot, own if k == first else moved, side, bvp_tol=tol,
                          path_step=path_step)
            for k in (first, other)}
    from rollingrobots.ball import ball_maneuver as bm

    for k, (man_k, out_k, _, numbers_k) in runs.items():
        # the direct method from a cold guess that knows nothing of the indirect solution
        cold = bm.cold_comparison(man_k, out_k)
        numbers_k.update(cold_numbers(cold))
        numbers_k["lower_local_optimum"] = lower_local_optimum(cold["cost_indirect_from_cold"], numbers_k["cost"])
        numbers_k["cold_start"] = cold
    man, out, checks, numbers = runs[first]
    numbers = dict(numbers)
    numbers["obstacle_function"] = KINDS[first]
    numbers["other_obstacle_function"] = {"name": KINDS[other], **runs[other][3]}
    s = checks["samples"]
    Y = s["y"]
    export = {"t": s["t"], "theta": Y[:3].T, "theta_dot": Y[3:6].T, "u": s["u"].T, "quat": Y[6:10].T,
              "Omega": Y[10:13].T, "z": Y[13:15].T, "lambda": Y[15:].T, "params": man.robot.to_json()}
    figures = {f"fig3.3_{k}": fig33_figure(runs[k][0], runs[k][2], k) for k in runs}
    for fig in figures.values():        # units: r = g = 1, lengths in radii, times in sqrt(r/g)
        a1, a2, a3, a4, a5, a6 = fig.axes
        a1.set_xlabel("$z_1$ (radii)")
        a1.set_ylabel("$z_2$ (radii)")
        for ax, ylab in ((a2, r"$\theta_i$ (rad)"), (a3, r"$\ddot\theta_i$ (rad, unit $g/r$)"),
                         (a4, "$N/(Mg)$"), (a5, "clearance (radii)"), (a6, r"$||\mathfrak{q}| - 1|$")):
            ax.set_xlabel(r"$t$ (nondimensional, unit $\sqrt{r/g}$)")
            ax.set_ylabel(ylab)
    figures["continuation"] = continuation_figure({k: runs[k][1]["path"] for k in runs})
    return Reproduction(numbers=numbers, figures=figures, data={k: v for k, v in export.items() if k != "params"},
                        export=export)


# --- pr-obstacle-course ----------------------------------------------------------------------------


def course(*, fast: bool = False, robot: dict | None = None, **settings) -> Reproduction:
    """``pr-obstacle-course``: Fig. 3.3's pipeline, checks and keys on three obstacles.

    Besides the continuation's extremal (``cost``, ``checks``, ``course``: its keys, as Fig.
    3.3's), the extremal that solve_bvp reaches from the cold start's 150-interval direct solution
    (:func:`~rollingrobots.ball.ball_maneuver.cold_comparison` from
    :data:`~rollingrobots.ball.obstacle.course.COLD_TURNS`; its cost is
    ``cost_indirect_from_cold``) is certified too
    (:func:`rollingrobots.ball.obstacle.second_order.certificate`: Jacobi fields and the reduced
    Hessian on two meshes).  ``extremals`` lists both with their certificates, passage of the gap
    and clearances, and the headline (``headline_extremal``, ``cost_headline``,
    ``headline_certified``, ``second_order`` and ``second_order_details``) is the cheapest certified
    local minimum (the cheapest extremal if none is; :func:`cheapest_certified`), as in
    ``pr-disk-tracking``.  The export and the figure are the headline's
    (``export_extremal`` names it; the figure's panel (a) shows the other path dotted).

    ``from_scratch=1`` runs the whole pipeline instead of re-solving from the stored
    ``data/pr_obstacle_course_warm.npz``; a changed robot does too.
    """
    import dataclasses
    import time

    from rollingrobots.ball import ball_maneuver as bm
    from rollingrobots.ball.obstacle import course as oc

    unknown = set(settings) - {"from_scratch"}
    if unknown:
        raise ValueError(f"unknown setting(s) {sorted(unknown)} for pr-obstacle-course; valid: from_scratch (0/1)")
    man = oc.maneuver()
    if robot:
        man = dataclasses.replace(man, robot=man.robot.replace(**robot))
    warm = None if (settings.get("from_scratch", 0) or robot) else oc.load_warm()
    out = man.solve(warm=warm)
    checks = bm.verify(man, out)
    direct = bm.direct_comparison(man, out)
    mesh = bm.mesh_refinement(man, out)
    cold, res_cold = bm.cold_comparison(man, out, oc.COLD_TURNS, with_result=True)
    cost = man.cost(out["result"])
    s = checks["samples"]
    turns = oc.gap_and_turns(man, s["y"][13:15].T)
    # both extremals certified; the headline is the cheapest certified local minimum
    t_cert = time.perf_counter()
    checks_cold = bm.verify(man, {"result": res_cold}, integrations=False)
    extremals, samples = [], {}
    for name, r, v in (("continuation", out["result"], checks), ("cold start", res_cold, checks_cold)):
        so_keys = _second_order_keys(man, r)
        samples[name] = v
        extremals.append({"name": name, "cost": man.cost(r), "net_turns": bm.net_turns(r.y),
                          "min_clearance": v["min_clearance"], "max_abs_H_u": v["max_abs_H_u"],
                          "max_bvp_residual": v["max_bvp_residual"],
                          "course": oc.gap_and_turns(man, v["samples"]["y"][13:15].T),
                          "second_order": so_keys["second_order"],
                          "certificate": so_keys["second_order_details"]})
    head = cheapest_certified(extremals)
    head_entry = next(e for e in extremals if e["name"] == head["headline_extremal"])
    numbers = {
        "cost": cost, "cost_direct": direct["cost_direct"], "min_clearance": checks["min_clearance"],
        "max_bvp_residual": checks["max_bvp_residual"], "max_abs_H_u": checks["max_abs_H_u"],
        "min_normal_force": checks["min_normal_force"], "z_final": checks["z_final"],
        "final_speed": checks["final_speed"],
        "continuation_steps": sum(1 for r in out["path"] if r.accepted),
        "solve_seconds": out["solve_seconds"],
        "from_stored_warm_start": warm is not None,
        "pipeline_seconds_when_stored": warm["pipeline_seconds"] if warm else None,
        "cost_direct_fine": direct["cost_direct_fine"], "cost_direct_extrapolated": direct["cost_direct_extrapolated"],
        "direct_meshes_same_extremal": direct["direct_meshes_same_extremal"],
        "max_z_difference_direct_meshes": direct["max_z_difference_direct_meshes"],
        "direct_intervals": direct["direct_intervals"],
        "checks": {k: v for k, v in checks.items() if k != "samples"}, "mesh_refinement": mesh,
        "continuation": [r.as_dict() for r in out["path"]],
        "obstacle_function": "(3.46) sigmoid",
        **cold_numbers(cold),
        "lower_local_optimum": lower_local_optimum(cold["cost_indirect_from_cold"], cost),
        "cold_start": cold,
        "course": turns,
        # the headline: the cheapest certified local minimum of the two extremals
        **head, "second_order_details": head_entry["certificate"],
        "extremals": extremals, "export_extremal": head["headline_extremal"],
        "second_order_seconds": time.perf_counter() - t_cert,
    }
    s_head = samples[head["headline_extremal"]]["samples"]
    Y = s_head["y"]
    export = {"t": s_head["t"], "theta": Y[:3].T, "theta_dot": Y[3:6].T, "u": s_head["u"].T,
              "quat": Y[6:10].T, "Omega": Y[10:13].T, "z": Y[13:15].T, "lambda": Y[15:].T,
              "obstacle_center": np.array([o.center for o in man.obstacles]), "params": _params_json(man)}
    fig = course_figure(man, samples[head["headline_extremal"]], head_entry["course"])
    a1 = fig.axes[0]
    a1.lines[1].set_label(f"GC path, {head['headline_extremal']} extremal (the headline)")
    for e in extremals:
        if e["name"] != head["headline_extremal"]:
            zo = samples[e["name"]]["samples"]["y"][13:15]
            a1.plot(zo[0], zo[1], ":", color="0.35", lw=1.5, label=f"GC path, {e['name']} extremal")
    a1.legend(fontsize=8, loc="lower right")
    figures = {"course": fig, "continuation": continuation_figure({"tanh": out["path"]})}
    return Reproduction(numbers=numbers, figures=figures,
                        data={k: v for k, v in export.items() if k != "params"}, export=export)


# --- pr-obstacle-branches --------------------------------------------------------------------------


def _sol_from(fam, s, cache, key):
    """solve_bvp at offset s from the stored arrays ``key_t``, ``key_y``, ``key_nu``."""
    res = fam.solve_at(float(s), cache[f"{key}_t"], cache[f"{key}_y"], cache[f"{key}_nu"])
    res.mu = 1.0
    return res


def branch_lists(cache) -> list[dict]:
    """The traced families as the JSON's ``branches``: each trace cut at its folds (a fold point
    belongs to both families it joins), in the order traced, each named by where most of its
    points pass (``middle``: through the obstacle, a negative clearance); a piece of a later
    trace that lands on an earlier trace's family is cut off there, with ``lands_on``
    (:func:`~rollingrobots.ball.obstacle.family_index.split_landings`)."""
    from rollingrobots.ball.obstacle.branches import BRANCH_NAMES

    code, tid = cache["trace_branch"], cache["trace_id"]
    folds = [int(i) for i in cache["fold_index"]]
    out = []
    for t in np.unique(tid):
        idx = np.flatnonzero(tid == t)
        cuts = [int(idx[0])] + [f for f in folds if idx[0] < f < idx[-1]] + [int(idx[-1])]
        for lo, hi in zip(cuts[:-1], cuts[1:]):
            sl = slice(lo, hi + 1)
            side = BRANCH_NAMES[int(np.bincount(code[sl], minlength=3).argmax())]   # where most points pass
            out.append({"side": side, "s": cache["trace_s"][sl].tolist(), "cost": cache["trace_cost"][sl].tolist(),
                        "min_clearance": cache["trace_min_clearance"][sl].tolist(),
                        "lateral": cache["trace_lateral"][sl].tolist(), "index": list(range(lo, hi + 1)),
                        "trace": int(t)})
    from rollingrobots.ball.obstacle.family_index import split_landings

    return split_landings(out)


def fold_checks(fam, cache) -> list[dict]:
    """Each fold: the traced turning point, the continuation's parabola (last three points), a
    least-squares parabola s(arclength) through five points, and the independent check -- the sign
    of det and the smallest singular value of the collocation Jacobian at fixed s on one mesh (the
    turning point's) at the points before, at and after the turn."""
    from types import SimpleNamespace

    from scipy.interpolate import make_interp_spline

    from rollingrobots.ball.obstacle import branches as obr

    code = cache["trace_branch"]
    families = branch_lists(cache)
    tr = SimpleNamespace(s=cache["trace_s"].tolist(), arclength=cache["trace_arclength"].tolist())
    out = []
    for k, i in enumerate(int(i) for i in cache["fold_index"]):
        s_fit = obr.fold_parabola_fit(tr, i)
        lo, hi = max(0, i - 2), min(code.size, i + 3)
        a = cache["trace_arclength"][lo:hi]
        c2 = np.polyfit(a - a.mean(), cache["trace_s"][lo:hi], 2)
        a_v = a.mean() - c2[1] / (2 * c2[0])
        cost_v = float(np.polyval(np.polyfit(a - a.mean(), cache["trace_cost"][lo:hi], 2), a_v - a.mean()))
        mesh = cache[f"fold{k}_1_t"]
        signs, sigmas, ss = [], [], []
        for j, d in enumerate((-1, 0, 1)):
            s_j = float(cache["trace_s"][i + d])
            sol = make_interp_spline(cache[f"fold{k}_{j}_t"], cache[f"fold{k}_{j}_y"], k=3, axis=1)
            sign, sigma = obr.jacobian_sign_and_sigma(fam, s_j, SimpleNamespace(sol=sol, p=cache[f"fold{k}_{j}_nu"]),
                                                      mesh)
            signs.append(sign)
            sigmas.append(sigma)
            ss.append(s_j)
        # the families it joins (each named by where most of its points pass)
        names = [next(b["side"] for b in families if b["index"][-1] == i),
                 next(b["side"] for b in families if b["index"][0] == i)]
        out.append({"s": s_fit, "cost": cost_v, "branch": "-".join(names),
                    "s_traced_turning_point": float(cache["trace_s"][i]),
                    "s_parabola_continuation": float(cache["fold_parabola_continuation"][k]),
                    "s_parabola_five_points": s_fit,
                    "jacobian_points_s": ss, "jacobian_det_signs": signs, "jacobian_sigma_min": sigmas,
                    "det_sign_changes": bool(signs[0] != signs[2])})
    return out


BRANCH_DEFAULTS = {"obstacle_x": None, "obstacle_y": None, "obstacle_radius": None, "obstacle_height": None}


def branches(*, fast: bool = False, robot: dict | None = None, **settings) -> Reproduction:
    """``pr-obstacle-branches``: both sides of the obstacle, the folds between them, the switch.

    From the stored cache ``data/pr_obstacle_branches.npz`` (the traced families and the solutions
    to re-solve) unless ``from_scratch=1``, a changed obstacle (``obstacle_x``, ``obstacle_y``: the
    reference centre, whose foot on the straight path fixes the line the centre moves on and whose
    offset starts the continuation; ``obstacle_radius``, ``obstacle_height``) or a changed robot,
    which run the whole pipeline: Fig. 3.3's from nothing at the reference centre, then the traces.
    """
    import dataclasses
    import time

    from rollingrobots.ball import ball_maneuver as bm
    from rollingrobots.ball.obstacle import branches as obr
    from rollingrobots.ball.obstacle import branches_cache as obc
    from rollingrobots.ball.obstacle import cold_start as ocold
    from rollingrobots.ball.obstacle.figures import morse_index_figure

    unknown = set(settings) - {"from_scratch", *BRANCH_DEFAULTS}
    if unknown:
        raise ValueError(f"unknown setting(s) {sorted(unknown)} for pr-obstacle-branches")
    man = bm.BallManeuver.from_json(kind="tanh")
    ob = man.obstacles[0]
    new_ob = dataclasses.replace(
        ob, center=(float(settings.get("obstacle_x", ob.center[0])), float(settings.get("obstacle_y", ob.center[1]))),
        radius=float(settings.get("obstacle_radius", ob.radius)), height=float(settings.get("obstacle_height",
                                                                                            ob.height)))
    changed = new_ob != ob or bool(robot)
    man = dataclasses.replace(man, obstacles=(new_ob,))
    if robot:
        man = dataclasses.replace(man, robot=man.robot.replace(**robot))
    fam = obr.OffsetFamily(man)
    t0 = time.perf_counter()
    cache = None if (changed or settings.get("from_scratch", 0)) else obc.load_cache()
    from_cache = cache is not None
    if cache is None:
        warm = None if changed else bm.load_warm("tanh")
        cache = obc.compute_cache(fam, obr.starting_solution(fam, warm), warm=warm)
    brs = branch_lists(cache)
    folds = fold_checks(fam, cache)
    s_sw = float(cache["switch_s"])
    has_switch = bool(np.isfinite(s_sw))
    offsets = cache["figure_offsets"].tolist()
    if has_switch:
        s_at, keys = s_sw, {side: f"switch_{side}" for side in ("left", "right")}
    else:                 # no crossing on the traced families: the figure's offset where both sides exist
        k = next(k for k in range(len(offsets)) if all(f"offset{k}_{sd}_t" in cache for sd in ("left", "right")))
        s_at, keys = offsets[k], {side: f"offset{k}_{side}" for side in ("left", "right")}
    sw = {side: _sol_from(fam, s_at, cache, keys[side]) for side in ("left", "right")}
    man_sw = fam.at(s_at)
    cost_sw = {side: man_sw.cost(r) for side, r in sw.items()}
    checked = {f"{'switch' if has_switch else 'pair'}_{side}": (s_at, r) for side, r in sw.items()}
    if "middle_s" in cache:
        checked["middle"] = (float(cache["middle_s"]), _sol_from(fam, float(cache["middle_s"]), cache, "middle"))
    checks, meshes = {}, {}
    for name, (s, r) in checked.items():
        v = bm.verify(fam.at(s), {"result": r})
        v["side"], v["cost"], v["s"] = obr.side_of(fam, s, r)[0], fam.at(s).cost(r), s
        checks[name] = v
        meshes[name] = bm.mesh_refinement(fam.at(s), {"result": r})
    cold = {side: ocold.public(ocold.cold_side(fam, s_at, side, sw[side], copies=ocold.PAIR_START_COPIES))
            for side in ("left", "right")}
    other = ocold.other_kind(fam, s_at, sw)
    other_results = other.pop("_results")
    solve_seconds = time.perf_counter() - t0
    from rollingrobots.ball.obstacle import family_index as ofi

    second_order = ofi.branch_second_order(fam, cache, brs, s_at, sw, other, other_results, has_switch)
    switch = {"s": s_sw if has_switch else None, "cost_left": cost_sw["left"] if has_switch else None,
              "cost_right": cost_sw["right"] if has_switch else None}
    numbers = {
        "offsets": cache["figure_offsets"].tolist(),
        "branches": [{k: br[k] for k in ("side", "s", "cost", "min_clearance", "lands_on") if k in br}
                     for br in brs],
        "folds": [{k: f[k] for k in ("s", "cost", "branch")} for f in folds],
        "switch_offset": switch["s"], "switch_cost_left": switch["cost_left"],
        "switch_cost_right": switch["cost_right"],
        "max_bvp_residual": max(c["max_bvp_residual"] for c in checks.values()),
        "max_abs_H_u": max(c["max_abs_H_u"] for c in checks.values()),
        "min_normal_force": min(c["min_normal_force"] for c in checks.values()),
        "solve_seconds": solve_seconds,
        # beyond the keys
        "fold_checks": folds,
        "checks": {name: {k: (v if not isinstance(v, np.ndarray) else v.tolist()) for k, v in c.items()
                          if k != "samples"} for name, c in checks.items()},
        "mesh_refinement": meshes,
        "cold_start": cold,
        "other_kind": other,
        "trace": {"points": int(cache["trace_s"].size), "tol": float(cache["trace_tol"]),
                  "max_residual": float(np.max(cache["trace_residual"])),
                  "max_abs_H_u": float(np.max(cache["trace_max_abs_H_u"])),
                  "min_normal_force": float(np.min(cache["trace_min_normal_force"])),
                  "s_range": [float(np.min(cache["trace_s"])), float(np.max(cache["trace_s"]))],
                  "seconds_when_computed": float(cache["seconds"])},
        "from_stored_cache": from_cache,
        "reference_offset": float(cache["s0"]),
        "line": {"p0": fam.p0.tolist(), "n": fam.n.tolist()},
        # where the pair (verification, cold starts, export) is taken: the switch, or without one the
        # figure's offset where both sides exist
        "pair_offset": s_at, "pair_cost_left": cost_sw["left"], "pair_cost_right": cost_sw["right"],
        "pair_at_switch": has_switch,
        # trace 4 (the near family): its reference at the mirrored centre, and the plain tracking path
        **({"near_reference_offset": float(cache["near_reference_s"]),
            "near_reference_cost": float(cache["trace_cost"][int(cache["near_start_index"])]),
            "plain_lateral_at_p0": float(cache["plain_lateral_at_p0"]), "plain_cost": float(cache["plain_cost"]),
            "switch_secant_steps": int(cache["switch_iterations"]) if "switch_iterations" in cache else None}
           if "near_start_index" in cache else {}),
        "trace_sides_by_trace": [sorted({b["side"] for b in brs if b["trace"] == t}) for t in
                                 sorted({b["trace"] for b in brs})],
        "second_order": second_order,
    }
    export = {"t": None}
    for side in ("left", "right"):
        arr = _export_arrays(man_sw, sw[side], prefix=f"{side}_")
        export["t"] = arr.pop("t")
        export.update(arr)
    export["obstacle_center"] = np.array(fam.center(s_at))
    export["params"] = _params_json(man_sw)
    figures = {"bifurcation": bifurcation_figure(brs, folds, switch, other),
               "paths": paths_figure(fam, cache, offsets,
                                     {"s": s_sw, **sw} if has_switch else None),
               "clearance": clearance_figure(brs, folds),
               "kinds": ocold.kinds_figure(fam, s_at, sw, other_results),
               "morse_index": morse_index_figure(second_order["families"], folds,
                                                 second_order["maxwell"], second_order["index_points"])}
    data = {"trace_s": cache["trace_s"], "trace_cost": cache["trace_cost"],
            "trace_min_clearance": cache["trace_min_clearance"], "trace_branch": cache["trace_branch"],
            "fold_s": np.array([f["s"] for f in folds]),
            "fold_center": np.array([fam.center(f["s"]) for f in folds]).reshape(-1, 2),
            "switch_center": np.array(fam.center(s_sw)) if has_switch else np.full(2, np.nan)}
    return Reproduction(numbers=numbers, figures=figures, data=data, export=export)
