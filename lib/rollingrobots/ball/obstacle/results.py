"""Registry entries ``pr-obstacle-course`` and ``pr-obstacle-branches``:
the reproductions (numbers, figures, exports) built on :mod:`~rollingrobots.ball.obstacle_course` and
:mod:`~rollingrobots.ball.obstacle_branches`."""

from __future__ import annotations

import json

import numpy as np

from rollingrobots.registry import Reproduction

BRANCH_COLORS = {"left": "C0", "middle": "C7", "right": "C3"}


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


# --- pr-obstacle-course ----------------------------------------------------------------------------


def course_figure(man, checks: dict, turns: dict):
    from matplotlib.figure import Figure

    from rollingrobots.ball.results import _masses_controls_normal_force

    s = checks["samples"]
    t, Y = s["t"], s["y"]
    fig = Figure(figsize=(13, 7.5), layout="constrained")
    (a1, a2, a3), (a4, a5, a6) = fig.subplots(2, 3)
    a1.plot(s["z_d"][:, 0], s["z_d"][:, 1], "k--", lw=1, label="desired path (3.42)")
    a1.plot(Y[13], Y[14], lw=2, label="GC path")
    ang = np.linspace(0, 2 * np.pi, 200)
    for j, ob in enumerate(man.obstacles):
        a1.fill(ob.center[0] + ob.radius * np.cos(ang), ob.center[1] + ob.radius * np.sin(ang), color="crimson",
                alpha=0.3)
        a1.annotate("ABC"[j], ob.center, ha="center", va="center")
    for k, tn in enumerate(turns["turns"]):
        from rollingrobots.ball.obstacle_course import path_coordinates

        d = np.subtract(man.z_b, man.z_a) / np.linalg.norm(np.subtract(man.z_b, man.z_a))
        p = np.asarray(man.z_a) + tn["a"] * d + tn["l"] * np.array([-d[1], d[0]])
        a1.plot(*p, "kv", ms=6, label="turn (extremum of the lateral offset)" if k == 0 else None)
        del path_coordinates
    a1.plot(*man.z_a, "go")
    a1.plot(*man.z_b, "rs")
    a1.set_aspect("equal")
    a1.set_xlabel("$z_1$ (radii)")
    a1.set_ylabel("$z_2$ (radii)")
    a1.legend(fontsize=8, loc="lower right")
    a1.set_title("(a) GC path through the course")
    _masses_controls_normal_force(a2, a3, a4, s, man.robot, 3)
    for j, ob in enumerate(man.obstacles):
        a5.plot(t, np.linalg.norm(Y[13:15].T - ob.center, axis=1) - ob.radius, label=f"obstacle {'ABC'[j]}")
    a5.axhline(0, color="crimson", lw=0.8)
    a5.set_ylim(-0.05, 0.6)
    a5.set_title(r"(e) clearance $|z - v_j| - \rho_j$")
    a5.legend(fontsize=8)
    a6.semilogy(t, np.abs(np.linalg.norm(Y[6:10], axis=0) - 1) + 1e-17)
    a6.set_title(r"(f) versor drift $\,||\mathfrak{q}| - 1|$")
    for ax, ylab in ((a2, r"$\theta_i$ (rad)"), (a3, r"$\ddot\theta_i$ (rad, unit $g/r$)"),
                     (a4, "$N/(Mg)$"), (a5, "clearance (radii)"), (a6, r"$||\mathfrak{q}| - 1|$")):
        ax.set_xlabel(r"$t$ (nondimensional, unit $\sqrt{r/g}$)")
        ax.set_ylabel(ylab)
    return fig


def course(*, fast: bool = False, robot: dict | None = None, **settings) -> Reproduction:
    """``pr-obstacle-course``: Fig. 3.3's pipeline, checks, keys and export on three obstacles.

    ``from_scratch=1`` runs the whole pipeline instead of re-solving from the stored
    ``data/pr_obstacle_course_warm.npz``; a changed robot does too.
    """
    import dataclasses

    from rollingrobots.ball import ball_maneuver as bm
    from rollingrobots.ball import obstacle_course as oc
    from rollingrobots.ball.results import continuation_figure, lower_local_optimum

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
    cold = bm.cold_comparison(man, out)
    cost = man.cost(out["result"])
    s = checks["samples"]
    turns = oc.gap_and_turns(man, s["y"][13:15].T)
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
        "direct_intervals": direct["direct_intervals"],
        "checks": {k: v for k, v in checks.items() if k != "samples"}, "mesh_refinement": mesh,
        "continuation": [r.as_dict() for r in out["path"]],
        "obstacle_function": "(3.46) sigmoid",
        **{k: cold[k] for k in ("cost_direct_cold", "cost_direct_cold_fine", "cost_direct_cold_extrapolated",
                                "cost_indirect_from_cold")},
        "lower_local_optimum": lower_local_optimum(cold["cost_indirect_from_cold"], cost),
        "cold_start": cold,
        "course": turns,
    }
    Y = s["y"]
    export = {"t": s["t"], "theta": Y[:3].T, "theta_dot": Y[3:6].T, "u": s["u"].T, "quat": Y[6:10].T,
              "Omega": Y[10:13].T, "z": Y[13:15].T, "lambda": Y[15:].T,
              "obstacle_center": np.array([o.center for o in man.obstacles]), "params": _params_json(man)}
    figures = {"course": course_figure(man, checks, turns),
               "continuation": continuation_figure({"tanh": out["path"]})}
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
    points pass (``middle``: through the obstacle, a negative clearance)."""
    from rollingrobots.ball.obstacle_branches import BRANCH_NAMES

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
    return out


def fold_checks(fam, cache) -> list[dict]:
    """Each fold: the traced turning point, the continuation's parabola (last three points), a
    least-squares parabola s(arclength) through five points, and the independent check -- the sign
    of det and the smallest singular value of the collocation Jacobian at fixed s on one mesh (the
    turning point's) at the points before, at and after the turn."""
    from types import SimpleNamespace

    from scipy.interpolate import make_interp_spline

    from rollingrobots.ball import obstacle_branches as obr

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


def bifurcation_figure(branches, folds, switch, other=None):
    """Cost against s of every traced family, the folds and the switch; given ``other`` (the
    ``other_kind`` numbers), that kind's two sides as carried to its switch (dashed), its switch
    and the switch of the cheapest solutions found."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 5), layout="constrained")
    ax = fig.subplots()
    seen = set()
    for br in branches:
        lab = None if br["side"] in seen else f"passes {br['side']}" if br["side"] != "middle" else \
            "through the obstacle (middle)"
        seen.add(br["side"])
        ax.plot(br["s"], br["cost"], ".-", color=BRANCH_COLORS[br["side"]], label=lab, ms=3)
    for k, f in enumerate(folds):
        ax.plot(f["s"], f["cost"], "kx", ms=10, mew=2, label="fold" if k == 0 else None)
        ax.annotate(f"fold {k + 1}\ns = {f['s']:.3f}", (f["s"], f["cost"]), textcoords="offset points",
                    xytext=(8, -24), fontsize=8)
    if switch["s"] is not None:
        ax.plot(switch["s"], switch["cost_left"], "*", color="gold", mec="k", ms=14, label="switch (equal costs)")
    if other is not None:
        sw, ch = other["switch"], other["cheapest"]
        # the switches lie within 0.035 of each other: an inset shows them apart
        axins = ax.inset_axes([0.33, 0.55, 0.24, 0.4])
        for a, big in ((ax, True), (axins, False)):
            if not big:
                for br in branches:
                    a.plot(br["s"], br["cost"], ".-", color=BRANCH_COLORS[br["side"]], ms=3)
                a.plot(switch["s"], switch["cost_left"], "*", color="gold", mec="k", ms=12)
            for side in ("left", "right"):
                a.plot(sw["steps_s"], sw[f"steps_cost_{side}"], "o--", color=BRANCH_COLORS[side], lw=1.5, ms=3,
                       label=f"second kind, passes {side}" if big else None)
            a.plot(sw["s"], sw["cost_left"], "D", color="gold", mec="k", ms=8,
                   label="the second kind's switch" if big else None)
            a.plot(ch["s"], ch["cost_left"], "*", color="lime", mec="k", ms=14 if big else 12,
                   label="switch of the cheapest solutions found" if big else None)
        axins.set_xlim(-0.045, 0.015)
        axins.set_ylim(12.5, 17.5)
        axins.tick_params(labelsize=7)
        axins.set_title("near the switches", fontsize=8)
        ax.indicate_inset_zoom(axins, edgecolor="0.4")
    ax.set_xlabel(r"obstacle offset $s$ (radii; $s > 0$: obstacle left of the straight path)")
    ax.set_ylabel("cost $J$ (3.40) (nondimensional)")
    ax.set_title("the TPBVP's solutions as the obstacle moves across the path")
    ax.legend(fontsize=8)
    return fig


def paths_figure(fam, cache, offsets, switch=None):
    """The paths of every family stored at each of ``offsets`` (the cache's ``offset{k}_{side}``)
    and, given ``switch`` (s and both solutions), the left and the right one at the switch."""
    from matplotlib.figure import Figure
    from scipy.interpolate import make_interp_spline

    panels = [(s, {side: make_interp_spline(cache[f"offset{k}_{side}_t"], cache[f"offset{k}_{side}_y"][13:15], k=3,
                                            axis=1)
                   for side in ("left", "middle", "right") if f"offset{k}_{side}_t" in cache}, f"offset s = {s:+.2f}")
              for k, s in enumerate(offsets)]
    if switch is not None:
        panels.append((switch["s"], {side: (lambda tt, r=switch[side]: r.sol(tt)[13:15]) for side in ("left", "right")},
                       f"the switch, s = {switch['s']:+.4f}"))
    fig = Figure(figsize=(3.4 * len(panels) + 0.8, 4.4), layout="constrained")
    axes = fig.subplots(1, len(panels), sharey=True)
    ang = np.linspace(0, 2 * np.pi, 200)
    tt = np.linspace(fam.man.a, fam.man.b, 801)
    zd = fam.man.z_d(tt)
    for ax, (s, paths, title) in zip(axes, panels):
        c = fam.center(s)
        ax.fill(c[0] + fam.obstacle.radius * np.cos(ang), c[1] + fam.obstacle.radius * np.sin(ang),
                color="crimson", alpha=0.3, label="obstacle")
        ax.plot(zd[:, 0], zd[:, 1], "k--", lw=1, label="desired path (3.42)")
        for side, path in paths.items():
            z = path(tt)
            ax.plot(z[0], z[1], color=BRANCH_COLORS[side], lw=2,
                    label=f"passes {side}" if side != "middle" else "through the obstacle")
        ax.set_aspect("equal")
        ax.set_xlabel("$z_1$ (radii)")
        ax.set_title(title)
    axes[0].set_ylabel("$z_2$ (radii)")
    for ax in axes:
        ax.legend(fontsize=7, loc="upper left")
    return fig


def clearance_figure(branches, folds):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 4), layout="constrained")
    ax = fig.subplots()
    seen = set()
    for br in branches:
        ax.plot(br["s"], br["min_clearance"], ".-", ms=3, color=BRANCH_COLORS[br["side"]],
                label=None if br["side"] in seen else br["side"])
        seen.add(br["side"])
    for f in folds:
        ax.axvline(f["s"], color="k", lw=0.6, ls=":")
    ax.axhline(0, color="crimson", lw=0.8)
    ax.set_xlabel(r"obstacle offset $s$ (radii; dotted: the folds)")
    ax.set_ylabel(r"least clearance $\min_t |z - v| - \rho$ (radii)")
    ax.set_title("clearance along each family (below 0: the path enters the obstacle)")
    ax.legend(fontsize=8)
    return fig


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
    from rollingrobots.ball import obstacle_branches as obr
    from rollingrobots.ball import obstacle_branches_cache as obc
    from rollingrobots.ball import obstacle_cold as ocold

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
    cold = {side: ocold.public(ocold.cold_side(fam, s_at, side, sw[side])) for side in ("left", "right")}
    other = ocold.other_kind(fam, s_at, sw)
    other_results = other.pop("_results")
    solve_seconds = time.perf_counter() - t0
    switch = {"s": s_sw if has_switch else None, "cost_left": cost_sw["left"] if has_switch else None,
              "cost_right": cost_sw["right"] if has_switch else None}
    numbers = {
        "offsets": cache["figure_offsets"].tolist(),
        "branches": [{k: br[k] for k in ("side", "s", "cost", "min_clearance")} for br in brs],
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
               "kinds": ocold.kinds_figure(fam, s_at, sw, other_results)}
    data = {"trace_s": cache["trace_s"], "trace_cost": cache["trace_cost"],
            "trace_min_clearance": cache["trace_min_clearance"], "trace_branch": cache["trace_branch"],
            "fold_s": np.array([f["s"] for f in folds]),
            "fold_center": np.array([fam.center(f["s"]) for f in folds]).reshape(-1, 2),
            "switch_center": np.array(fam.center(s_sw)) if has_switch else np.full(2, np.nan)}
    return Reproduction(numbers=numbers, figures=figures, data=data, export=export)
