"""The ball's obstacle problem from a cold start on each side: the direct method
(CasADi/IPOPT) reaches the pair at the switch with no help from the indirect solutions, and a second
kind of extremal with its own switch.

:func:`cold_side` runs natural-parameter continuation in the offset s *within the direct method*:
from an obstacle that just touches the straight path on the other side, solved from a guess that
knows no solution, to s.  From the pipeline's own first guess (rest on the desired path) it reaches
the kind of extremal the traces of :mod:`~rollingrobots.ball.obstacle.branches` follow; from the
constant-speed guess of ``pr-fig3.3``'s cold start it reaches another kind, whose masses turn
otherwise (net turns about -0.7 to -1.0, +0.8 to +1.1, -1.7 against +0.1 to +0.25, +0.2, -0.5).
Where rounding could decide which of several solutions IPOPT reaches, a stated rule picks one:
the second kind starts from guesses whose masses turn (:data:`KIND_TURNS`, each side keeping
the cheaper, :func:`kind_at`), the pair from its guess and two seeded copies
(:data:`PAIR_START_COPIES`).  :func:`indirect_from_cold` makes an extremal of (3.65) from a direct
solution, and :func:`kind_switch` finds where that kind's two sides cost the same.
"""

from __future__ import annotations

import time

import numpy as np

from rollingrobots.ball import cost_order
from rollingrobots.ball.ball_maneuver import BallManeuver, net_turns
from rollingrobots.ball.obstacle.branches import OffsetFamily, switch_offset
from rollingrobots.perturb import moved

__all__ = ["COLD_GUESSES", "KIND_TURNS", "PAIR_START_COPIES", "COPY_SPREAD", "cold_side", "indirect_from_cold",
           "kind_switch", "plain_extremal", "kind_at", "other_kind", "public", "kinds_figure"]

COLD_GUESSES = ("desired path", "constant speed")

#: The second kind's cold starts: the constant-speed guess with the masses turning by these net
#: turns (:meth:`~rollingrobots.ball.ball_maneuver.BallManeuver.cold_guess`), one start per entry
#: on each side; :func:`kind_at` keeps each side's cheaper extremal.  Why not the masses at rest:
#: from them (turns 0) IPOPT's landing at s_0 is decided by rounding.  At the branches' switch,
#: the rest guess moved by 1e-12 to 1e-10 relative (eight seeded starts a side) reached start costs
#: 5.526 or 4.791 passing right and 5.565 or 4.827 passing left: two extremals of the second kind,
#: the masses turning about (-0.99, +1.09, -1.72) and (-0.74, +0.85, -1.67).  From each of these
#: guesses all eight reached the one whose turns it names, in 12 to 19 iterations where the rest
#: guess took 30 to 55, and so did the whole cold start to s under the library's own switch
#: (:mod:`rollingrobots.perturb`, 1e-12 to 1e-10) at the switch and at Fig. 3.3's obstacle.  make
#: test-portable checks it for the chapters' claims.
KIND_TURNS = ((-1.0, 1.0, -1.7), (-0.75, 0.85, -1.67))

#: The pair's cold starts (``guess="desired path"``) solve at s_0 from the guess and from this many
#: copies of it moved by :data:`COPY_SPREAD` relative (seeded, :func:`rollingrobots.perturb.moved`),
#: and go on from the cheapest.  Why: from the masses at rest on the desired path IPOPT reaches the
#: traced kind's start (5.214 passing left, 5.228 right) from nearly every guess moved at the level
#: of rounding, but not from all: one of twenty seeded starts moved by 1e-12 reached 14.33 on the
#: left.  That one is far dearer, so keeping the cheapest of three starts fails only if all three
#: go astray together.
PAIR_START_COPIES = 2
#: Far above rounding, so that each copy is a start of its own; far below anything that changes the
#: guess as a reader sees it.
COPY_SPREAD = 1e-9


def cold_side(fam: OffsetFamily, s: float, side: str, res_indirect=None, *, steps: int = 4,
              guess: str = "desired path", turns=(0.0, 0.0, 0.0), copies: int = 0) -> dict:
    """The direct method at offset s from a cold start that knows only the side: the obstacle is put
    where it just touches the straight path on the *other* side (s_0 = -s_untouched to pass left,
    +s_untouched to pass right;
    :attr:`~rollingrobots.ball.obstacle.branches.OffsetFamily.s_untouched`), IPOPT solves there on
    ``direct_intervals`` (150) intervals from a guess that knows no solution, and the centre then
    moves to s in ``steps`` equal steps, each solve started from the last.  This is natural-parameter
    continuation within the direct method: no indirect solution, costate or pseudo-arclength step
    enters it, so it checks the traced families independently.

    ``guess`` is the guess at s_0: ``"desired path"`` is the pipeline's own first guess
    (:meth:`~rollingrobots.ball.ball_maneuver.BallManeuver.direct` with no guess: rest, the masses
    at their initial angles, the GC on the desired path z_d(t)); ``"constant speed"`` is
    :meth:`~rollingrobots.ball.ball_maneuver.BallManeuver.cold_guess` (the GC on the
    straight line at constant speed, the masses turning by ``turns``), which IPOPT takes to another
    kind of extremal (the masses turning otherwise: ``net_turns_cold``); :data:`KIND_TURNS` says
    why its masses should turn.

    With ``copies`` > 0, IPOPT at s_0 also starts from that many copies of the guess moved by
    :data:`COPY_SPREAD` and the continuation goes on from the cheapest
    (:func:`rollingrobots.ball.cost_order.cheapest_start`; ``start_costs`` lists them, the guess's
    first): :data:`PAIR_START_COPIES` says why.

    Returns the cost at s, the side taken, the masses' net turns, the costs along the way and, given
    the indirect solution ``res_indirect`` of that side, the largest distance of the two GC paths.
    (A guess at s itself -- the straight line through an obstacle on it, or a bump around one side --
    let IPOPT forget the side: an earlier version's two such starts at the switch both ended left,
    at dearer extremals.)

    >>> fam = OffsetFamily(BallManeuver.from_json())
    >>> cold_side(fam, 0.0, "up")
    Traceback (most recent call last):
    ...
    ValueError: side must be 'left' or 'right'; got 'up'
    """
    if side not in ("left", "right"):
        raise ValueError(f"side must be 'left' or 'right'; got {side!r}")
    if guess not in COLD_GUESSES:
        raise ValueError(f"guess must be one of {COLD_GUESSES}; got {guess!r}")
    if int(steps) < 1:
        raise ValueError(f"steps must be >= 1; got {steps}")
    if int(copies) < 0:
        raise ValueError(f"copies must be >= 0; got {copies}")
    if guess == "desired path" and tuple(turns) != (0.0, 0.0, 0.0):
        raise ValueError(f"turns belong to the 'constant speed' guess; got turns = {list(turns)} with 'desired path'")
    s0 = (-1.0 if side == "left" else 1.0) * fam.s_untouched
    N = fam.man.direct_intervals
    t0 = time.perf_counter()
    m = fam.at(s0)
    g0 = m.cold_guess(N, turns)
    if guess == "desired path":       # what direct() starts from when given no guess
        g0["x"][:, 13:15] = m.z_d(g0["t"])
    guesses = [g0] + [{"t": g0["t"], "x": moved(g0["x"], COPY_SPREAD, 2 * k),
                       "u": moved(g0["u"], COPY_SPREAD, 2 * k + 1)} for k in range(1, int(copies) + 1)]
    firsts = [m.direct(1.0, N, guess=g) for g in guesses]
    sol = start = firsts[cost_order.cheapest_start([f["cost"] for f in firsts])]
    path = [(s0, sol["cost"])]
    iterations = [sol["iterations"]]
    for sk in np.linspace(s0, s, int(steps) + 1)[1:]:
        sol = fam.at(sk).direct(1.0, N, guess={"t": sol["t"], "x": sol["x"], "u": sol["u"]})
        path.append((float(sk), sol["cost"]))
        iterations.append(sol["iterations"])
    seconds = time.perf_counter() - t0
    z = sol["x"][:, 13:15]
    d = z - np.asarray(fam.center(s))
    k = int(np.argmin(np.linalg.norm(d, axis=1)))
    out = {"cost_direct_cold": sol["cost"], "direct_intervals": N, "guess": guess,
           "guess_turns": [float(v) for v in turns], "start_costs": [f["cost"] for f in firsts],
           "side": "left" if d[k] @ fam.n > 0 else "right", "start_offset": s0,
           "steps_s": [p[0] for p in path], "steps_cost": [p[1] for p in path],
           "net_turns_cold": net_turns(sol["x"].T), "direct_cold_iterations": iterations,
           "direct_cold_seconds": seconds, "solution": sol, "start": start}
    if res_indirect is not None:
        out["max_z_difference_cold_vs_indirect"] = float(np.max(np.abs(z - res_indirect.sol(sol["t"])[13:15].T)))
        out["net_turns_indirect"] = net_turns(res_indirect.sol(sol["t"]))
    return out


def indirect_from_cold(fam: OffsetFamily, s: float, cold: dict):
    """solve_bvp at s started from a :func:`cold_side` solution (the costate from IPOPT's defect
    multipliers): the extremal of (3.65) the cold start lies next to."""
    sol = cold["solution"]
    man = fam.at(s)
    y0 = np.vstack([sol["x"].T, sol["lambda"].T])
    return man.indirect(1.0, sol["t"], y0, man.nu_estimate(1.0, y0[:, -1]))


def plain_extremal(fam: OffsetFamily, cold: dict):
    """The plain tracking problem (no obstacle, mu = 0) from a :func:`cold_side` start: IPOPT at
    mu = 0 from the solution at the start offset (where the obstacle barely touches the path), then
    solve_bvp from it.  Returns (direct solution, solve_bvp result); the result's cost is
    ``BallManeuver.cost`` at mu = 0."""
    man = fam.man
    s0 = cold["start"]
    sol = man.direct(0.0, man.direct_intervals, guess={"t": s0["t"], "x": s0["x"], "u": s0["u"]})
    y0 = np.vstack([sol["x"].T, sol["lambda"].T])
    res = man.indirect(0.0, sol["t"], y0, man.nu_estimate(0.0, y0[:, -1]))
    return sol, res


def _thinned(res):
    # solve_bvp refines a mesh but never coarsens it: a guess carried along s is thinned first
    # (to about 300 nodes, as the sweep's guesses: sides.GUESS_NODES)
    from rollingrobots.ball.obstacle.branches_cache import _subsample
    from rollingrobots.ball.obstacle.sides import GUESS_NODES

    return _subsample(res, max_nodes=GUESS_NODES)


def kind_switch(fam: OffsetFamily, s: float, left, right, *, step: float = 0.01, max_steps: int = 30,
                say=None, carried: dict | None = None) -> dict:
    """Where one kind of extremal costs the same on both sides: from its left and right solve_bvp
    solutions ``left``, ``right`` at s, both are carried along s in steps of ``step`` (natural
    parameter, each solve from the last, thinned) towards the side the dearer one gets cheaper on --
    a left-passing path gets cheaper as the obstacle moves right (s decreases), a right-passing one
    as it moves left -- until J_left - J_right changes sign; then the secant iteration of
    :func:`~rollingrobots.ball.obstacle.branches.switch_offset` on the carried solutions.  Raises
    RuntimeError, naming the last offset reached, if no sign change comes within ``max_steps``.

    ``carried``: a dict shared between calls at the same s and step that carry one solution
    (the same object) in the same direction; each step's solve of it is kept there and reused,
    since it would repeat the same arithmetic on the same guess."""
    if not step > 0:
        raise ValueError(f"step must be > 0; got {step}")
    cost = {side: [fam.at(s).cost(r)] for side, r in (("left", left), ("right", right))}
    sols = {"left": [left], "right": [right]}
    ss = [float(s)]
    sign = -1.0 if cost["left"][0] > cost["right"][0] else 1.0
    for _ in range(int(max_steps)):
        if np.sign(cost["left"][-1] - cost["right"][-1]) != np.sign(cost["left"][0] - cost["right"][0]):
            break
        sk = ss[-1] + sign * step
        for side, start in (("left", left), ("right", right)):
            key = (id(start), sign, len(ss))
            if carried is not None and key in carried:
                r = carried[key]
            else:
                r = fam.solve_at(sk, *_thinned(sols[side][-1]))
                if carried is not None:
                    carried[key] = r
            sols[side].append(r)
            cost[side].append(fam.at(sk).cost(r))
        ss.append(float(sk))
        if say:
            say(f"  s = {sk:.4f}: left {cost['left'][-1]:.6g}, right {cost['right'][-1]:.6g}")
    else:
        raise RuntimeError(f"the two sides' costs did not cross within {max_steps} steps of {step} from s = {s:.4g} "
                           f"(last s = {ss[-1]:.4g}: left {cost['left'][-1]:.6g}, right {cost['right'][-1]:.6g})")

    def family(side):
        def guess(sq):
            k = int(np.argmin(np.abs(np.array(ss) - sq)))
            return _thinned(sols[side][k])
        return {"s": ss, "cost": cost[side], "guess": guess}

    # the last two steps bracket the crossing, their costs solved at the maneuver's tolerance: the
    # secant starts there (switch_offset would interpolate and solve two points of its own)
    d = [jl - jr for jl, jr in zip(cost["left"], cost["right"])]
    bracket = ((ss[-2], d[-2]), (ss[-1], d[-1], (sols["left"][-1], cost["left"][-1], sols["right"][-1],
                                                  cost["right"][-1])))
    sw = switch_offset(fam, family("left"), family("right"), say=say, bracket=bracket)
    return {**sw, "steps_s": ss, "steps_cost_left": cost["left"], "steps_cost_right": cost["right"]}


def public(cold: dict) -> dict:
    """A :func:`cold_side` record without its solutions (for the JSON numbers)."""
    return {k: v for k, v in cold.items() if k not in ("solution", "start")}


def cheaper_kind(cost_traced: float, cost_other: float) -> str:
    """"other kind" when the other kind's extremal is cheaper than the traced one beyond the costs'
    accuracy (:data:`rollingrobots.ball.cost_order.COST_ORDER_RTOL`, which says where its size comes
    from, read at call time), else "traced": within it the two cannot be ordered, and the traced
    kind is kept."""
    return "other kind" if cost_other < cost_traced * (1 - cost_order.COST_ORDER_RTOL) else "traced"


def kind_at(fam: OffsetFamily, s: float, starts=KIND_TURNS) -> dict:
    """The second kind's extremals at offset s, one per side: on each side :func:`cold_side` from
    the constant-speed guess with the masses turning by each entry of ``starts``, the extremal of
    (3.65) next to each (:func:`indirect_from_cold`), and the cheapest of them kept
    (:func:`rollingrobots.ball.cost_order.cheapest_start`: the first start's unless a later one is
    cheaper beyond the costs' accuracy), so that which extremal a side names is decided by the
    costs, not by rounding (:data:`KIND_TURNS`).  The kept extremal comes with
    its checks that need no integration (H_u with the hand-written (2.3), the clearance, the side
    it passes, the masses' net turns, solve_bvp's residual).  Returns ``cold`` (the kept
    :func:`cold_side` records, solutions included), ``results`` (side -> solve_bvp result),
    ``extremals`` (side -> checks) and ``starts`` (side -> one record per start: its turns, the
    cost reached, the direct cost, the masses' net turns, whether kept).

    >>> fam = OffsetFamily(BallManeuver.from_json())
    >>> kind_at(fam, 0.0, starts=())
    Traceback (most recent call last):
    ...
    ValueError: starts needs at least one entry of 3 net turns; got []
    """
    from rollingrobots.ball import ball_maneuver as bm
    from rollingrobots.ball.obstacle.branches import side_of

    starts = [tuple(float(v) for v in t) for t in starts]     # each checked by cold_guess
    if not starts:
        raise ValueError(f"starts needs at least one entry of 3 net turns; got {[list(t) for t in starts]}")
    man = fam.at(s)
    cold, ind, checks, tried = {}, {}, {}, {}
    for side in ("left", "right"):
        runs = []
        for turns in starts:
            c = cold_side(fam, s, side, guess="constant speed", turns=turns)
            r = indirect_from_cold(fam, s, c)
            runs.append((c, r, man.cost(r)))
        keep = cost_order.cheapest_start([cost for _, _, cost in runs])
        c, r, cost = runs[keep]
        cold[side], ind[side] = c, r
        v = bm.verify(man, {"result": r}, integrations=False)
        checks[side] = {"cost": cost, "max_abs_H_u": v["max_abs_H_u"], "min_clearance": v["min_clearance"][0],
                        "lateral": side_of(fam, s, r)[0], "net_turns": net_turns(r.y),
                        "max_bvp_residual": float(np.max(r.rms_residuals))}
        tried[side] = [{"turns": list(t), "cost": float(cj), "cost_direct_cold": cc["cost_direct_cold"],
                        "net_turns": net_turns(rj.y), "kept": k == keep}
                       for k, (t, (cc, rj, cj)) in enumerate(zip(starts, runs))]
    return {"cold": cold, "results": ind, "extremals": checks, "starts": tried}


def other_kind(fam: OffsetFamily, s: float, pair: dict, say=None) -> dict:
    """The second kind of extremal at offset s, against the traced ``pair`` ({"left": result,
    "right": result} at s): on each side the cheapest extremal of (3.65) reached from the
    second kind's cold starts (:func:`kind_at`, with its H_u check and every start's cost), that kind's
    own switch (:func:`kind_switch`), the plain tracking extremal each side's cold start began
    near (:func:`plain_extremal`), and the switch of the cheapest known extremal of each side
    (the cheaper of the traced and the other kind at s, carried along s by :func:`kind_switch`)."""
    man = fam.at(s)
    found = kind_at(fam, s)
    cold, ind, checks = found["cold"], found["results"], found["extremals"]
    carried = {}      # the other kind's right solution may be carried by both switches below
    own = kind_switch(fam, s, ind["left"], ind["right"], say=say, carried=carried)
    plain = {}
    for side in ("left", "right"):
        d, r = plain_extremal(fam, cold[side])
        plain[side] = {"cost_direct": d["cost"], "cost_indirect": fam.man.cost(r), "net_turns": net_turns(r.y)}
    traced = {side: man.cost(pair[side]) for side in ("left", "right")}
    best = {side: cheaper_kind(traced[side], checks[side]["cost"]) for side in ("left", "right")}
    pick = {side: pair[side] if best[side] == "traced" else ind[side] for side in ("left", "right")}
    cheapest = kind_switch(fam, s, pick["left"], pick["right"], say=say, carried=carried)
    # "_results" (the other kind's solve_bvp results) is for kinds_figure, not for the JSON numbers
    return {"_results": ind, "cold_start": {side: public(c) for side, c in cold.items()}, "extremals": checks,
            "starts": found["starts"],
            "switch": {k: own[k] for k in ("s", "cost_left", "cost_right", "iterations", "steps_s", "steps_cost_left",
                                           "steps_cost_right")},
            "plain": plain,
            "cheapest": {"kinds": best, **{k: cheapest[k] for k in ("s", "cost_left", "cost_right", "iterations")}}}


def kinds_figure(fam: OffsetFamily, s: float, pair: dict, other: dict):
    """At offset s: the GC paths of the traced pair and of the other kind's two extremals (left
    panel), and the three masses' angles theta_i(t) - theta_i(a) of the two right-passing ones
    (right panel), where the kinds differ."""
    from matplotlib.figure import Figure

    man = fam.man
    tt = np.linspace(man.a, man.b, 801)
    fig = Figure(figsize=(10, 4.4), layout="constrained")
    ax, bx = fig.subplots(1, 2, width_ratios=[1, 1.4])
    ang = np.linspace(0, 2 * np.pi, 200)
    c = fam.center(s)
    ax.fill(c[0] + fam.obstacle.radius * np.cos(ang), c[1] + fam.obstacle.radius * np.sin(ang),
            color="crimson", alpha=0.3, label="obstacle")
    zd = man.z_d(tt)
    ax.plot(zd[:, 0], zd[:, 1], "k:", lw=1, label="desired path (3.42)")
    colours = {"left": "tab:blue", "right": "tab:orange"}
    for kind, sols, style in (("traced", pair, "-"), ("other kind", other, "--")):
        for side in ("left", "right"):
            r = sols[side]
            z = r.sol(tt)[13:15]
            ax.plot(z[0], z[1], style, color=colours[side], lw=2,
                    label=f"{kind}, passes {side} (J = {fam.at(s).cost(r):.2f})")
    ax.set_aspect("equal")
    ax.set_xlabel("$z_1$ (radii)")
    ax.set_ylabel("$z_2$ (radii)")
    ax.set_title(f"s = {s:+.4f}")
    ax.legend(fontsize=7, loc="upper left")
    for kind, r, style in (("traced", pair["right"], "-"), ("other kind", other["right"], "--")):
        th = r.sol(tt)[:3]
        for i, col in enumerate(("tab:green", "tab:purple", "tab:brown")):
            bx.plot(tt, (th[i] - th[i, 0]) / (2 * np.pi), style, color=col, lw=1.8,
                    label=rf"$\theta_{i + 1}$, {kind}")
    bx.axhline(0, color="k", lw=0.5)
    bx.set_xlabel(r"$t$ (nondimensional, unit $\sqrt{r/g}$)")
    bx.set_ylabel(r"$(\theta_i(t) - \theta_i(a))/2\pi$ (turns)")
    bx.set_title("the masses of the two right-passing extremals")
    bx.legend(fontsize=7, ncol=2)
    return fig
