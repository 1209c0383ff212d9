"""The figures of ``pr-fig3.3`` (Putkaradze & Rogers Fig. 3.3), ``pr-obstacle-course`` and
``pr-obstacle-branches``, drawn from what :mod:`~rollingrobots.ball.obstacle.results` computed
(solutions, checks, continuation paths, traced families); nothing here solves."""

from __future__ import annotations

import numpy as np

from rollingrobots.ball.maneuver_figures import masses_controls_normal_force

#: the two obstacle functions of Fig. 3.3, as the figures and the numbers (``obstacle_function``) name them
KINDS = {"tanh": "(3.46) sigmoid", "relu4": "(3.47) ReLU$^4$"}

#: the colour of each side's family in the figures of ``pr-obstacle-branches``
BRANCH_COLORS = {"left": "C0", "middle": "C7", "right": "C3"}


def fig33_figure(man, checks: dict, kind: str):
    from matplotlib.figure import Figure

    s = checks["samples"]
    t, Y = s["t"], s["y"]
    fig = Figure(figsize=(13, 7.5), layout="constrained")
    (a1, a2, a3), (a4, a5, a6) = fig.subplots(2, 3)
    a1.plot(s["z_d"][:, 0], s["z_d"][:, 1], "k--", lw=1, label="desired path (3.42)")
    a1.plot(Y[13], Y[14], lw=2, label="GC path")
    ang = np.linspace(0, 2 * np.pi, 200)
    for j, ob in enumerate(man.obstacles):
        a1.fill(ob.center[0] + ob.radius * np.cos(ang), ob.center[1] + ob.radius * np.sin(ang), color="crimson",
                alpha=0.3, label="obstacle" if j == 0 else None)
    a1.plot(*man.z_a, "go")
    a1.plot(*man.z_b, "rs")
    a1.set_aspect("equal")
    a1.set_xlabel("$z_1$ (nondimensional, units of $r$)")
    a1.set_ylabel("$z_2$ (nondimensional)")
    a1.legend(fontsize=8)
    a1.set_title(f"(a) GC path, obstacle {KINDS[kind]}")
    masses_controls_normal_force(a2, a3, a4, s, man.robot, 3)
    for j, ob in enumerate(man.obstacles):
        a5.plot(t, np.linalg.norm(Y[13:15].T - ob.center, axis=1) - ob.radius, label=f"obstacle {j + 1}")
    a5.axhline(0, color="crimson", lw=0.8)
    a5.set_title(r"(e) clearance $|z - v_j| - \rho_j$")
    a5.set_xlabel(r"$t$ (nondimensional, units of $\sqrt{r/g}$)")
    a5.set_ylabel("clearance (radii; < 0 inside)")
    a5.legend(fontsize=8)
    a6.semilogy(t, np.abs(np.linalg.norm(Y[6:10], axis=0) - 1) + 1e-17)
    a6.set_title(r"(f) versor drift $\,||\mathfrak{q}| - 1|$")
    a6.set_xlabel(r"$t$ (nondimensional, units of $\sqrt{r/g}$)")
    a6.set_ylabel(r"$||\mathfrak{q}| - 1|$ (nondimensional)")
    return fig


def continuation_figure(paths_by_kind: dict):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 3.8), layout="constrained")
    a1, a2 = fig.subplots(1, 2)
    for kind, path in paths_by_kind.items():
        acc = [r for r in path if r.accepted]
        rej = [r for r in path if not r.accepted]
        a1.plot([r.mu for r in acc], [r.cost for r in acc], "o-", label=KINDS[kind])
        a2.plot([r.mu for r in acc], [r.nodes for r in acc], "o-", label=KINDS[kind])
        if rej:
            a1.plot([r.mu for r in rej], [acc[0].cost] * len(rej), "x", color="crimson")
    a1.set_xlabel(r"$\mu$ (obstacle height / full height)")
    a1.set_ylabel("cost $J$ (nondimensional)")
    a1.set_title("continuation path (crosses: rejected steps)")
    a2.set_xlabel(r"$\mu$")
    a2.set_ylabel("mesh nodes")
    a2.set_title("mesh size along the path")
    for ax in (a1, a2):
        ax.legend(fontsize=8)
    return fig


def course_figure(man, checks: dict, turns: dict):
    from matplotlib.figure import Figure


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
        d = np.subtract(man.z_b, man.z_a) / np.linalg.norm(np.subtract(man.z_b, man.z_a))
        p = np.asarray(man.z_a) + tn["a"] * d + tn["l"] * np.array([-d[1], d[0]])
        a1.plot(*p, "kv", ms=6, label="turn (extremum of the lateral offset)" if k == 0 else None)
    a1.plot(*man.z_a, "go")
    a1.plot(*man.z_b, "rs")
    a1.set_aspect("equal")
    a1.set_xlabel("$z_1$ (radii)")
    a1.set_ylabel("$z_2$ (radii)")
    # below the axes: inside, it covered the path's start
    a1.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.2))
    a1.set_title("(a) GC path through the course")
    masses_controls_normal_force(a2, a3, a4, s, man.robot, 3)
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


def bifurcation_figure(branches, folds, switch, other=None):
    """Cost against the offset s of every traced family, its folds and the traced kind's switch:
    where each family of the TPBVP (3.65) exists and where it ends.  ``other`` (the
    ``other_kind`` numbers) is accepted for the callers' sake and not drawn: the second kind and
    the three switches near s = 0 are ``switches_figure``'s, one message per figure."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 5), layout="constrained")
    ax = fig.subplots()
    names = {"left": "passes left", "right": "passes right", "middle": "through the obstacle"}
    seen = set()
    for br in branches:
        lab = None if br["side"] in seen else names[br["side"]]
        seen.add(br["side"])
        ax.plot(br["s"], br["cost"], ".-", color=BRANCH_COLORS[br["side"]], label=lab, ms=3)
    for k, f in enumerate(folds):
        ax.plot(f["s"], f["cost"], "kx", ms=10, mew=2, label="fold" if k == 0 else None)
        ax.annotate(f"fold {k + 1}\ns = {f['s']:.3f}", (f["s"], f["cost"]),
                    textcoords="offset points", xytext=(8, -24), fontsize=8)
    if switch["s"] is not None:
        ax.plot(switch["s"], switch["cost_left"], "*", color="gold", mec="k", ms=14,
                label="switch (equal costs)")
    ax.set_xlabel(r"obstacle offset $s$ (radii; $s > 0$: obstacle left of the straight path)")
    ax.set_ylabel("cost $J$ (3.41) (nondimensional)")
    ax.set_title("the traced families of the TPBVP (3.65) as the obstacle moves across the path")
    ax.legend(fontsize=8)
    return fig


def switches_figure(branches, switch, other, window=(-0.07, 0.04)):
    """Near s = 0: the traced kind (solid) and the second kind (dashed) on each side, carried
    from the pair's offset to the second kind's switch, and the three switches -- the traced
    kind's, the second kind's and that of the cheapest solutions found (``other["cheapest"]``).
    ``window`` is the range of s drawn; the costs are those of ``branches`` (the traced families)
    and of ``other["switch"]`` (the second kind's steps)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 4.6), layout="constrained")
    ax = fig.subplots()
    lo, hi = window
    names = {"left": "passes left", "right": "passes right"}
    seen = set()
    costs = []
    for br in branches:
        if br["side"] not in names:
            continue
        s, c = np.asarray(br["s"], float), np.asarray(br["cost"], float)
        keep = (s >= lo) & (s <= hi)
        if not keep.any():
            continue
        lab = None if br["side"] in seen else f"{names[br['side']]}, the traced kind"
        seen.add(br["side"])
        ax.plot(s[keep], c[keep], ".-", color=BRANCH_COLORS[br["side"]], ms=4, label=lab)
        costs += list(c[keep])
    sw, ch = other["switch"], other["cheapest"]
    for side in names:
        c = np.asarray(sw[f"steps_cost_{side}"], float)
        ax.plot(sw["steps_s"], c, "o--", color=BRANCH_COLORS[side], ms=4, lw=1.5,
                label=f"{names[side]}, the second kind")
        costs += list(c)
    marks = [(switch["s"], switch["cost_left"], "*", "gold", "the traced kind's switch"),
             (sw["s"], sw["cost_left"], "D", "gold", "the second kind's switch"),
             (ch["s"], ch["cost_left"], "*", "lime", "switch of the cheapest found")]
    for k, (s, c, m, col, text) in enumerate(marks):
        if s is None:
            continue
        ax.plot(s, c, m, color=col, mec="k", ms=14 if m == "*" else 9, zorder=4)
        ax.annotate(f"{text}\ns = {s:+.4f}", (s, c), textcoords="offset points",
                    xytext=((14, 10), (-120, -30), (-10, 28))[k], fontsize=8,
                    arrowprops={"arrowstyle": "-", "color": "0.4", "lw": 0.8})
    ax.set_xlim(lo, hi)
    span = max(costs) - min(costs)
    ax.set_ylim(min(costs) - 0.1 * span, max(costs) + 0.1 * span)
    ax.set_xlabel(r"obstacle offset $s$ (radii; $s > 0$: obstacle left of the straight path)")
    ax.set_ylabel("cost $J$ (3.41) (nondimensional)")
    ax.set_title("near the straight path: two kinds of extremal on each side, three switches")
    ax.legend(fontsize=8, loc="upper left")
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


#: a colour per Morse index (0: local minimum), the others in order of the index
INDEX_COLORS = ("tab:green", "tab:orange", "tab:purple", "tab:brown")


def morse_index_figure(families, folds=None, maxwell=None, index_points=None):
    """The bifurcation diagram (cost against the obstacle's offset s) coloured by Morse index:
    each family of ``families`` (the JSON's ``second_order.families``: the traced ones solid, the
    second kind's dashed) in the colour of its index, the points where the index was counted
    (``index_points``: s, cost) as circles, the folds (``folds``: s, cost) as crosses, and the
    pair at the switch (``maxwell``: s, both costs and indices) as a star.  Drawn by
    ``pr-obstacle-branches`` and by the chapter on second-order conditions."""
    from matplotlib.figure import Figure

    def colour(i):
        return INDEX_COLORS[min(int(i), len(INDEX_COLORS) - 1)]

    fig = Figure(figsize=(9, 5), layout="constrained")
    ax = fig.subplots()
    seen = set()
    for f in families:
        i = int(f["morse_index"][0])
        second = f["name"].startswith("second kind")
        lab = None if (i, second) in seen else f"index {i}" + (", second kind" if second else "")
        seen.add((i, second))
        ax.plot(f["s"], f["cost"], "--" if second else "-", color=colour(i), lw=1.3 if second else 2.2,
                label=lab, zorder=2)
    for k, p in enumerate(index_points or []):
        ax.plot(p["s"], p["cost"], "o", mfc="none", mec="k", ms=7, zorder=3,
                label="index counted here" if k == 0 else None)
    for k, f in enumerate(folds or []):
        ax.plot(f["s"], f["cost"], "kx", ms=9, mew=2, zorder=4, label="fold" if k == 0 else None)
    if maxwell:
        both = maxwell["two_local_minima"]
        ax.plot(maxwell["s"], maxwell["cost_left"], "*", color="gold", mec="k", ms=15, zorder=5,
                label=("switch: two local minima of equal cost (Maxwell point)" if both else
                       f"switch: equal costs, indices {maxwell['morse_index_left']} (left) and "
                       f"{maxwell['morse_index_right']} (right)"))
    ax.set_xlabel(r"obstacle offset $s$ (radii; $s > 0$: obstacle left of the straight path)")
    ax.set_ylabel("cost $J$ (3.41) (nondimensional)")
    ax.set_title("the obstacle problem's extremals coloured by Morse index (reduced Hessian)")
    # outside the axes: inside, it covered the short stubs past the folds
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return fig
