"""Registry entries of Putkaradze & Rogers (called by the CLI, the chapters and the tests): the
ball's and the disk's dynamics, paths and optimal maneuvers; the obstacle problem's (Fig. 3.3 and
the book's continuations of it) are in :mod:`rollingrobots.ball.obstacle.results`."""

from __future__ import annotations

import numpy as np

from rollingrobots import so3
from rollingrobots.ball import dynamics
from rollingrobots.ball.cost_order import lower_local_optimum
from rollingrobots.ball.maneuver_figures import masses_controls_normal_force
from rollingrobots.ball.parameters import BallParameters
from rollingrobots.registry import Reproduction

#: The printed cubic's claims hold when the value (or central-difference velocity) misses its target
#: by less than this times max(1, |z_b - z_a|).  Its size: the values are polynomial evaluations,
#: exact to rounding (measured 0); the velocity's central difference with h = 1e-6 (b_e - a_e) has a
#: rounding error ~eps |z| / h ~ 2e-10 |z| / (b_e - a_e) and a truncation error ~h^2 ~ 1e-12; the
#: failing claims miss by O(1) (measured velocities 3, 15 and 45 where 0 is claimed).
PATH_CLAIM_TOL = 1e-6

#: The demonstration of the dynamics chapter: the three masses spin up to these rates.
FREE_RATES = (1.0, -0.7, 0.5)
FREE_PHASES = (-np.pi / 2, -np.pi / 2, 0.0)
FREE_T = 20.0


def free_figure(sim: dict, p: BallParameters):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 7), layout="constrained")
    (a1, a2), (a3, a4) = fig.subplots(2, 2)
    a1.plot(sim["z"][:, 0], sim["z"][:, 1])
    a1.plot(*sim["z"][0], "go", label="start")
    a1.plot(*sim["z"][-1], "rs", label="end")
    a1.set_aspect("equal", adjustable="datalim")
    a1.set_xlabel("$z_1$ (nondimensional, units of $r$)")
    a1.set_ylabel("$z_2$ (nondimensional)")
    a1.legend()
    a1.set_title("(a) path of the geometric centre")
    for i in range(p.n):
        a2.plot(sim["t"], sim["theta"][:, i], label=rf"$\theta_{i + 1}$")
    a2.set_xlabel(r"$t$ (nondimensional, units of $\sqrt{r/g}$)")
    a2.set_ylabel(r"$\theta_i$ (rad)")
    a2.set_title(r"(b) prescribed mass motions $\theta_i(t)$")
    a2.legend()
    for k in range(3):
        a3.plot(sim["t"], sim["Omega"][:, k], label=rf"$\Omega_{k + 1}$")
    a3.set_xlabel(r"$t$ (nondimensional)")
    a3.set_ylabel(r"$\Omega_k$ (units of $\sqrt{g/r}$)")
    a3.set_title(r"(c) body angular velocity $\Omega$")
    a3.legend()
    a4.plot(sim["t"], sim["normal_force"] / (p.M * p.g))
    a4.axhline(0, color="k", lw=0.5)
    a4.set_xlabel(r"$t$ (nondimensional)")
    a4.set_ylabel(r"$N / (Mg)$")
    a4.set_title(r"(d) normal force $N / (Mg)$ (rolling needs $N > 0$)")
    return fig


def ball_free(*, fast: bool = False, **params) -> Reproduction:
    """``pr-ball-free``: (2.3) with three masses on orthogonal circular rails, started at rest."""
    p = BallParameters.from_json("pr_ball_three_rails.json")
    if params:
        p = p.replace(**params)
    T = 5.0 if fast else FREE_T
    sim = dynamics.simulate(p, dynamics.ramped_motion(FREE_RATES, FREE_PHASES), T=T, dt=0.01)
    drift = float(np.max(sim["quaternion_norm_drift"]))
    numbers = {
        "T": T, "z_final": sim["z"][-1].tolist(), "min_normal_force": float(np.min(sim["normal_force"])),
        "max_quaternion_norm_drift": drift, "n_samples": len(sim["t"]), "params": p.to_dict(),
    }
    export = {k: sim[k] for k in ("t", "theta", "theta_dot", "theta_ddot", "quat", "Omega", "Omega_dot", "z",
                                  "normal_force", "params")}
    return Reproduction(numbers=numbers, figures={"free": free_figure(sim, p)},
                        data={k: v for k, v in export.items() if k != "params"}, export=export)


def disk_free(*, fast: bool = False, **params) -> Reproduction:
    """``pr-disk-free``: (2.6)-(2.8) against the ball's (2.3) restricted to the plane, at random states."""
    p = BallParameters.from_json("pr_disk_two_rails.json")
    if params:
        p = p.replace(**params)
    rng = np.random.default_rng(0)
    rel = []
    for _ in range(20 if fast else 200):
        phi, phid = rng.uniform(-np.pi, np.pi), rng.normal()
        th, thd, thdd = rng.uniform(0, 2 * np.pi, p.n), rng.normal(size=p.n), rng.normal(size=p.n)
        Lam = so3.expm_so3([0.0, -phi, 0.0])       # E1 at angle phi counterclockwise from e1 (e2 into the page)
        Wd = dynamics.omega_dot(p, Lam[2], [0.0, -phid, 0.0], th, thd, thdd)
        k = dynamics.disk_phi_ddot(p, phi, phid, th, thd, thdd)
        rel.append(abs(k - (-Wd[1])) / max(abs(k), 1e-300))
        rel.append(max(abs(Wd[0]), abs(Wd[2])) / max(abs(k), 1e-300))   # the motion stays planar
    return Reproduction(numbers={"max_relative_difference_2_6_vs_2_3": float(max(rel)), "n_states": len(rel) // 2,
                                 "params": p.to_dict()})


# --- Sec. 3: desired paths and obstacles ------------------------------------------------


def _path_claims(z_a, z_b, a_e, b_e):
    """Check each property the paper claims for the printed cubic z~_d."""
    from rollingrobots.ball import paths

    def zt(t):
        return paths.desired_path(np.array([t]), z_a, z_b, a_e, b_e, printed=True)[1][0]

    h = 1e-6 * (b_e - a_e)
    vel = lambda t: (zt(t + h) - zt(t - h)) / (2 * h)  # noqa: E731  central difference
    tol = PATH_CLAIM_TOL * max(1.0, float(np.max(np.abs(np.asarray(z_b, float) - np.asarray(z_a, float)))))
    return {
        "z_tilde(a_e) = z_a": bool(np.allclose(zt(a_e), z_a, atol=tol)),
        "z_tilde'(a_e) = 0": bool(np.allclose(vel(a_e), 0.0, atol=tol)),
        "z_tilde(b_e) = z_b": bool(np.allclose(zt(b_e), z_b, atol=tol)),
        "z_tilde'(b_e) = 0": bool(np.allclose(vel(b_e), 0.0, atol=tol)),
    }


def _path_reproduction(z_a, z_b, a_e, b_e, title, fig_key):
    from matplotlib.figure import Figure

    from rollingrobots.ball import paths

    t = np.linspace(a_e - 0.1 * (b_e - a_e), b_e + 0.1 * (b_e - a_e), 1201)
    zd, _ = paths.desired_path(t, z_a, z_b, a_e, b_e)
    zd_pr, _ = paths.desired_path(t, z_a, z_b, a_e, b_e, printed=True)
    ts = a_e + (b_e - a_e) * np.array([0.0, 0.25, 0.5, 0.75, 1.0])
    samples, _ = paths.desired_path(ts, z_a, z_b, a_e, b_e)
    samples_pr, _ = paths.desired_path(ts, z_a, z_b, a_e, b_e, printed=True)
    fig = Figure(figsize=(9, 4), layout="constrained")
    ax = fig.subplots()
    if np.ndim(z_a):
        for k in range(2):
            ax.plot(t, zd[:, k], label=f"$z_{{d,{k + 1}}}$ (corrected cubic)")
            ax.plot(t, zd_pr[:, k], "--", label=f"$z_{{d,{k + 1}}}$ (printed cubic)")
    else:
        ax.plot(t, zd, label="$z_d$ (corrected cubic)")
        ax.plot(t, zd_pr, "--", label="$z_d$ (printed cubic)")
    ax.axvline(a_e, color="0.7", lw=0.6)
    ax.axvline(b_e, color="0.7", lw=0.6)
    ax.set_xlabel(r"$t$ (nondimensional; vertical lines at $a_e$ and $b_e$)")
    ax.set_ylabel(r"desired position of the GC (nondimensional)")
    ax.legend()
    ax.set_title(title)
    numbers = {"z_d_samples": {"t": ts.tolist(), "z_d": np.asarray(samples).tolist()},
               "z_d_samples_printed_cubic": {"t": ts.tolist(), "z_d": np.asarray(samples_pr).tolist()},
               "claims": _path_claims(z_a, z_b, a_e, b_e),
               "a_e": a_e, "b_e": b_e, "z_a": np.asarray(z_a).tolist(), "z_b": np.asarray(z_b).tolist(), "eps": 0.01}
    return Reproduction(numbers=numbers, figures={fig_key: fig}, data={"t": t, "z_d": zd, "z_d_printed": zd_pr})


def fig31(*, fast: bool = False) -> Reproduction:
    """``pr-fig3.1``: the disk's desired path (3.12)-(3.17), a_e = 0, z_a = 0, b_e = 2, z_b = 10."""
    return _path_reproduction(0.0, 10.0, 0.0, 2.0, "desired path of the disk's GC (Fig. 3.1)", "fig3.1")


def fig32(*, fast: bool = False) -> Reproduction:
    """``pr-fig3.2``: the ball's desired path (3.42)-(3.44), a_e = 0, z_a = (0, 0), b_e = 0.5, z_b = (1, 1)."""
    return _path_reproduction(np.zeros(2), np.ones(2), 0.0, 0.5, "desired path of the ball's GC (Fig. 3.2)", "fig3.2")


def obstacles(*, fast: bool = False) -> Reproduction:
    """``pr-obstacles``: V_j of (3.45) with both S of (3.46) and (3.47); smoothness of each."""
    from matplotlib.figure import Figure

    from rollingrobots.ball import paths

    center, rho, h = np.array([0.5, 0.5]), 0.3, 1.0
    d = np.linspace(-0.3, 0.3, 2001)
    fig = Figure(figsize=(11, 4), layout="constrained")
    a1, a2, a3 = fig.subplots(1, 3)
    g = np.linspace(0, 1, 201)
    Z = np.stack(np.meshgrid(g, g), -1)
    for ax, kind in ((a1, "tanh"), (a2, "relu4")):
        im = ax.pcolormesh(g, g, paths.obstacle_potential(Z, center, rho, h, kind=kind, eps=0.05), shading="auto")
        ax.set_aspect("equal")
        ax.set_title(f"$V_j$ with S of ({'3.46' if kind == 'tanh' else '3.47'})"
                     + (r", $\ell_j = 0.05$" if kind == "tanh" else ""))
        ax.set_xlabel("$z_1$ (nondimensional)")
        ax.set_ylabel("$z_2$ (nondimensional)")
        fig.colorbar(im, ax=ax, shrink=0.8, label=r"$V_j(\mathbf{z})$ (units of $h_j$)")
    pts = center + np.stack([rho + d, np.zeros_like(d)], -1)
    for kind, eps in (("tanh", 0.05), ("tanh", 0.01), ("relu4", 0.01)):
        a3.plot(d, paths.obstacle_potential(pts, center, rho, h, kind=kind, eps=eps),
                label=rf"sigmoid (3.46), $\ell_j = {eps}$" if kind == "tanh" else r"ReLU$^4$ (3.47)")
    a3.set_xlabel(r"$|\mathbf{z} - \mathbf{v}_j| - \rho_j$ (nondimensional)")
    a3.set_ylabel(r"$V_j$ (units of $h_j$)")
    a3.legend()
    a3.set_title(r"radial profile, $\rho_j = 0.3$")
    numbers = {"center": center.tolist(), "rho": rho, "height": h,
               "V_inside_tanh": float(paths.obstacle_potential(center, center, rho, h, kind="tanh")),
               "V_inside_relu4": float(paths.obstacle_potential(center, center, rho, h, kind="relu4"))}
    return Reproduction(numbers=numbers, figures={"obstacles": fig})


def animate_ball(sim: dict, p: BallParameters, n_frames: int = 40, obstacles=()):
    """A matplotlib animation of the ball rolling: shell great circles, rails and masses, and the path.

    Returns a ``FuncAnimation`` (the chapter embeds it with ``to_jshtml``, frames as data URIs).
    """
    from matplotlib.animation import FuncAnimation
    from matplotlib.figure import Figure

    # fixed margins, no layout engine: with one, every frame's savefig draws the figure twice
    # (once to lay it out), and the one 3-D axes never moves
    fig = Figure(figsize=(5, 5), dpi=72)
    fig.subplots_adjust(left=0.02, right=0.93, bottom=0.06, top=0.95)
    ax = fig.add_subplot(projection="3d")
    idx = np.linspace(0, len(sim["t"]) - 1, n_frames).astype(int)
    R = so3.quat_to_rot(sim["quat"] / np.linalg.norm(sim["quat"], axis=1, keepdims=True))
    s = np.linspace(0, 2 * np.pi, 60)
    circles = [np.stack([np.cos(s), np.sin(s), 0 * s], -1), np.stack([np.cos(s), 0 * s, np.sin(s)], -1),
               np.stack([0 * s, np.cos(s), np.sin(s)], -1)]

    # the artists are made once and moved at every frame (clearing and re-creating the 3-D axes,
    # ticks and labels every frame cost most of the animation's time)
    shell = [ax.plot([], [], [], color="0.6", lw=0.8)[0] for _ in circles]
    rails = [ax.plot([], [], [], lw=1.2, color=f"C{i}")[0] for i in range(len(p.rails))]
    masses = [ax.plot([], [], [], "o", ms=30 ** 0.5, color=f"C{i}")[0] for i in range(len(p.rails))]
    path, = ax.plot([], [], [], "k", lw=1)
    for ob in obstacles:                 # obstacle discs on the floor (radius for the GC)
        ax.plot(ob.center[0] + ob.radius * np.cos(s), ob.center[1] + ob.radius * np.sin(s), -p.r + 0 * s,
                color="crimson", lw=1.5)
    ax.set_zlim(-p.r, 2 * p.r)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("$e_1$ (radii)", fontsize=8)
    ax.set_ylabel("$e_2$ (radii)", fontsize=8)
    ax.set_zlabel("$e_3$ (radii)", fontsize=8)

    def draw(k):
        j = idx[k]
        c = np.array([*sim["z"][j], 0.0])
        for line, circ in zip(shell, circles):
            line.set_data_3d(*(c + p.r * circ @ R[j].T).T)
        for i, rail in enumerate(p.rails):
            rails[i].set_data_3d(*(c + rail.zeta(s) @ R[j].T).T)
            masses[i].set_data_3d(*(c + R[j] @ rail.zeta(sim["theta"][j, i]))[:, None])
        trail = sim["z"][: j + 1]
        trail = trail[np.all(np.abs(trail - c[:2]) <= 1.5 * p.r, axis=1)]   # 3-D axes do not clip
        path.set_data_3d(trail[:, 0], trail[:, 1], -p.r + 0 * trail[:, 0])
        # the camera follows the ball; the trail shows where it came from
        ax.set_xlim(c[0] - 1.5 * p.r, c[0] + 1.5 * p.r)
        ax.set_ylim(c[1] - 1.5 * p.r, c[1] + 1.5 * p.r)
        ax.set_title(f"t = {sim['t'][j]:.2f}")
        return []

    return FuncAnimation(fig, draw, frames=n_frames, interval=150, blit=False)


# --- Sec. 3.1: the disk's optimal maneuver ---------------------------------------------


def disk_tracking_figure(man, out: dict, checks: dict):
    from matplotlib.figure import Figure

    s = checks["samples"]
    t, Y, n = s["t"], s["y"], man.robot.n
    fig = Figure(figsize=(12, 7), layout="constrained")
    (a1, a2, a3), (a4, a5, a6) = fig.subplots(2, 3)
    a1.plot(t, s["z_d"], "k--", label="$z_d$ (3.12), corrected cubic")
    a1.plot(t, man.z(Y[2 * n]), label="$z$ (indirect)")
    dr = out["direct"]
    a1.plot(dr["t"][::8], man.z(dr["x"][::8, 2 * n]), "o", ms=3, mfc="none", label="$z$ (direct)")
    a1.set_xlabel(r"$t$ (nondimensional, units of $\sqrt{r/g}$)")
    a1.set_ylabel("$z$ (radii)")
    a1.set_title("(a) GC position vs desired path")
    a1.legend(fontsize=8)
    masses_controls_normal_force(a2, a3, a4, s, man.robot, n, control_is_pi=True)
    a5.plot(t, man.z(Y[2 * n]) - s["z_d"])
    a5.set_xlabel(r"$t$ (nondimensional, units of $\sqrt{r/g}$)")
    a5.set_ylabel("$z - z_d$ (radii)")
    a5.set_title(r"(e) tracking error $z - z_d$")
    acc = [p for p in out["path"] if p.accepted]
    rej = [p for p in out["path"] if not p.accepted]
    a6.plot([man.alpha_at(p.mu) for p in acc], [p.cost for p in acc], "o-", label="converged")
    if rej:
        a6.plot([man.alpha_at(p.mu) for p in rej], [0 * p.mu + min(q.cost for q in acc) for p in rej], "rx",
                label="rejected step")
    a6.set_xscale("log")
    a6.set_xlabel(r"tracking weight $\alpha$ (nondimensional)")
    a6.set_ylabel("cost $J$ (nondimensional)")
    a6.set_title("(f) continuation path")
    a6.legend(fontsize=8)
    return fig


def disk_tracking(*, fast: bool = False, robot: dict | None = None, **settings) -> Reproduction:
    """``pr-disk-tracking``: the disk's rest-to-rest maneuver along the Fig. 3.1 path, direct + indirect.

    Re-created with the book's parameters (1 radius in 10 time units instead of Fig. 3.1's 10 in 2,
    far too fast for two 0.1 masses by a heuristic, gravity's torque at rest; data/pr_disk_tracking.json).  Besides the pipeline's extremal,
    the direct method is started cold (rest, straight line) at the final alpha on the same mesh pair;
    the extremal of (3.28) it leads to is reported beside the pipeline's.  Both are certified
    (:func:`rollingrobots.ball.disk_second_order.certificate`: Jacobi fields with the end condition
    of (3.8), and the reduced Hessian of the transcription on both meshes); ``extremals`` lists
    them with their certificates, and the headline (``headline_extremal``, ``cost_headline``,
    ``second_order``) is the cheapest certified local minimum (the cheapest extremal if none is,
    ``headline_certified`` False).  ``cost_indirect`` stays the continuation's extremal.
    ``cost_direct_extrapolated`` and ``cost_direct_cold_extrapolated`` are Richardson values of
    one extremal on two meshes (:func:`rollingrobots.ball.disk_maneuver.direct_richardson`): null
    when the meshes reached different extremals, with the paths' difference in
    ``max_path_difference_direct_meshes`` and ``max_path_difference_cold_meshes``.
    ``robot``: overrides of the disk's parameters (``BallParameters.replace``); ``settings``: of the maneuver.
    """
    import dataclasses
    import time

    from rollingrobots.ball.disk_maneuver import (DiskManeuver, cold_comparison, direct_richardson,
                                                  mesh_refinement, verify)
    from rollingrobots.ball.disk_second_order import certificate

    man = DiskManeuver.from_json(**settings)
    if robot:
        man = dataclasses.replace(man, robot=man.robot.replace(**robot))
    out = man.solve()
    checks = verify(man, out)
    mesh = mesh_refinement(man, out)
    fine = man.direct(man.alpha, 2 * man.direct_intervals, guess=out["direct"])
    cold = cold_comparison(man, out)
    res = out["result"]
    cost = man.cost(res)
    richardson = direct_richardson(man, out["direct"], fine)    # null across two extremals
    t_cert = time.perf_counter()
    extremals = []
    for name, r, directs, J, turns in (
            ("continuation", res, [out["direct"], fine], cost, cold["net_turns_continuation"]),
            ("cold start", cold["result_from_cold"], [cold["direct_cold"], cold["direct_cold_fine"]],
             cold["cost_indirect_from_cold"], cold["net_turns_cold"])):
        c = certificate(man, r, directs)
        extremals.append({"name": name, "cost": J, "net_turns": turns, "second_order": c.pop("second_order"),
                          "certificate": c})
    certified = [e for e in extremals if e["second_order"]["local_minimum"]]
    headline = min(certified or extremals, key=lambda e: e["cost"])
    s = checks.pop("samples")
    n = man.robot.n
    numbers = {
        "cost_indirect": cost, "cost_direct": out["direct"]["cost"],
        "cost_direct_fine": fine["cost"], "cost_direct_extrapolated": richardson["extrapolated"],
        "direct_meshes_same_extremal": richardson["same_extremal"],
        "max_path_difference_direct_meshes": richardson["path_difference"],
        "cost_direct_cold": cold["cost_direct_cold"], "cost_direct_cold_fine": cold["cost_direct_cold_fine"],
        "cost_direct_cold_extrapolated": cold["cost_direct_cold_extrapolated"],
        "cold_meshes_same_extremal": cold["cold_meshes_same_extremal"],
        "max_path_difference_cold_meshes": cold["max_path_difference_cold_meshes"],
        "cost_indirect_from_cold": cold["cost_indirect_from_cold"],
        "lower_local_optimum": lower_local_optimum(cold["cost_indirect_from_cold"], cost),
        "direct_intervals": [man.direct_intervals, 2 * man.direct_intervals],
        "max_bvp_residual": checks["max_bvp_residual"], "max_abs_H_u": checks["max_abs_H_u"],
        "min_normal_force": checks["min_normal_force"], "z_final": checks["z_final"],
        "solve_seconds": out["solve_seconds"],
        "checks": checks, "mesh_refinement": mesh,
        "cold_start": {k: v for k, v in cold.items() if k not in ("result_from_cold", "direct_cold",
                                                                   "direct_cold_fine")},
        "headline_extremal": headline["name"], "cost_headline": headline["cost"],
        "headline_certified": bool(certified), "second_order": headline["second_order"],
        "extremals": extremals, "second_order_seconds": time.perf_counter() - t_cert,
        "continuation": [p.as_dict() | {"alpha": man.alpha_at(p.mu)} for p in out["path"]],
        "settings": {k: getattr(man, k) for k in ("a", "b", "z_a", "z_b", "a_e", "b_e", "eps", "gamma",
                                                     "alpha_start", "alpha", "beta", "delta", "bvp_tol")},
    }
    export = {"t": s["t"], "theta": s["y"][:n].T, "theta_dot": s["y"][n:2 * n].T, "u": s["u"].T,
              "phi": s["y"][2 * n], "phi_dot": s["y"][2 * n + 1], "z": man.z(s["y"][2 * n]), "z_d": s["z_d"],
              "lambda": s["y"][2 * n + 2:].T, "normal_force": s["normal_force"], "params": man.robot.to_json()}
    fig = disk_tracking_figure(man, out, {**checks, "samples": s})
    # the cold start's extremal beside the pipeline's, and the axes' units (r = g = 1: lengths in
    # radii r, times in sqrt(r/g), angles in rad, mass accelerations in rad (g/r))
    a1, a2, a3, a4, a5, a6 = fig.axes
    yc = cold["result_from_cold"].sol(s["t"])
    a1.plot(s["t"], man.z(yc[2 * n]), ":", color="C3", lw=1.5, label="$z$ (extremal from the cold start)")
    a1.legend(fontsize=8)
    uc = man.problem(cold["result_from_cold"].alpha).control(yc, s["z_d"])
    for i in range(n):
        a2.plot(s["t"], yc[i], ":", color=f"C{i}", lw=1)
        a3.plot(s["t"], uc[i], ":", color=f"C{i}", lw=1)
    a5.plot(s["t"], man.z(yc[2 * n]) - s["z_d"], ":", color="C3", lw=1.5)
    tlabel = r"$t$ (nondimensional, unit $\sqrt{r/g}$)"
    for ax, ylab in ((a1, "$z$ (radii)"), (a2, r"$\theta_i$ (rad; dotted: cold start)"),
                     (a3, r"$\ddot\theta_i$ (rad, unit $g/r$; dotted: cold start)"), (a4, "$N/(Mg)$"), (a5, "$z - z_d$ (radii)")):
        ax.set_xlabel(tlabel)
        ax.set_ylabel(ylab)
    return Reproduction(numbers=numbers, figures={"disk_tracking": fig},
                        data={k: v for k, v in export.items() if k != "params"}, export=export)


def disk_controlled(*, fast: bool = False, **settings) -> Reproduction:
    """``pr-disk-controlled``: (3.18)-(3.28) derived by SymPy, checked against the printed (3.21)-(3.26)."""
    from rollingrobots.ball import disk_control
    from rollingrobots.ball.disk_tpbvp import DiskProblem

    d = disk_control.derive(2)
    p = BallParameters.from_json("pr_disk_two_rails.json")
    if settings:
        p = p.replace(**settings)
    prob = DiskProblem(p, gamma=(0.3, 0.7), alpha=2.0, beta=0.5, delta=0.1, z_a=0.2, phi_a=0.1)
    rng = np.random.default_rng(1)
    N = 50 if fast else 500
    y = np.vstack([rng.uniform(0, 2 * np.pi, (2, N)), rng.normal(size=(2, N)), rng.uniform(-np.pi, np.pi, (1, N)),
                   rng.normal(size=(1, N)), rng.normal(size=(6, N))])
    zd = rng.normal(size=N)
    u = prob.control(y, zd)
    rhs = prob.rhs(y, zd)
    # (3.21) at u = pi against the hand-written (2.6) of the dynamics module
    kappa = dynamics.disk_phi_ddot(p, y[4], y[5], y[:2].T, y[2:4].T, u.T)
    # (3.26) transcribed from the paper
    Z = prob.rails_at(y[:2].T)
    m = np.array([p.m0, *p.masses])
    phi = y[4]
    z1 = np.column_stack([np.full(N, p.zeta0[0]), Z[0][:, :, 0]])
    z3 = np.column_stack([np.full(N, p.zeta0[2]), Z[0][:, :, 1]])
    den = p.d[1] + np.sum(m * ((p.r * np.sin(phi)[:, None] + z1) ** 2 + (p.r * np.cos(phi)[:, None] + z3) ** 2), 1)
    pi_printed = np.array([-(y[8 + i] + y[11] * m[i + 1] * ((p.r * np.cos(phi) + Z[0][:, i, 1]) * Z[1][:, i, 0]
                                                              - (p.r * np.sin(phi) + Z[0][:, i, 0]) * Z[1][:, i, 1])
                             / den) / prob.gamma[i] for i in range(2)])

    def rel(a, b):
        return float(np.max(np.abs(a - b) / (np.abs(b) + 1e-300)))

    numbers = {"derivation_seconds_n2": d["seconds"], "H_uu_is_diag_gamma": d["H_uu"] == sp_diag(d),
               "max_rel_error_pi_vs_printed_3_26": rel(u, pi_printed),
               "max_rel_error_kappa_vs_2_6": rel(rhs[5], kappa),
               "n_states": N}
    return Reproduction(numbers=numbers)


def sp_diag(d):
    import sympy as sp

    return sp.diag(*d["symbols"]["gamma"])


# --- Appendix A: the hand-derived H_x -------------------------------------------------------


def appendix_a(*, fast: bool = False, disk: dict | None = None, ball: dict | None = None) -> Reproduction:
    """``pr-appendixA``: every printed formula of A.1 (disk) and A.2 (ball) against an independent reference.

    ``disk``, ``ball``: overrides of the two robots' parameters (``BallParameters.replace``).
    """
    from rollingrobots.ball.appendix_a.audit import audit_ball, audit_disk

    disk = BallParameters.from_json("pr_disk_two_rails.json").replace(**(disk or {}))
    ball = BallParameters.from_json("pr_ball_three_rails.json").replace(**(ball or {}))
    npts = 10 if fast else 50
    rows = audit_disk(disk, n_points=npts) + audit_ball(ball, n_points=npts)
    return Reproduction(numbers={"formulas": rows, "n_points": npts})


def ball_controlled(*, fast: bool = False, **settings) -> Reproduction:
    """``pr-ball-controlled``: (3.34)-(3.65) derived by SymPy, checked against (2.3), (3.63) and central differences."""
    from rollingrobots.ball import ball_control
    from rollingrobots.ball.ball_tpbvp import BallProblem, Obstacle

    d = ball_control.derive(3)
    p = BallParameters.from_json("pr_ball_three_rails.json")
    if settings:
        p = p.replace(**settings)
    prob = BallProblem(p, gamma=(0.3, 0.7, 0.5), alpha=2.0, beta=0.5, delta=0.1, Fe=(0.1, -0.2, 0.05),
                       obstacles=(Obstacle((0.4, 0.5), 0.3, 1.5, "tanh", 0.1), Obstacle((0.8, 0.3), 0.3, 2.0, "relu4")))
    rng = np.random.default_rng(2)
    N = 20 if fast else 200
    q = rng.normal(size=(4, N))
    q /= np.linalg.norm(q, axis=0)
    y = np.vstack([rng.uniform(0, 2 * np.pi, (3, N)), rng.normal(size=(3, N)), q, rng.normal(size=(3, N)),
                   rng.uniform(0.2, 1.0, (2, N)), rng.normal(size=(15, N))])
    zd = (0.5, 0.5)
    rhs = prob.rhs(y, zd)
    u = prob.control(y, zd)
    R = so3.quat_to_rot(q.T)
    Wd = dynamics.omega_dot(p, R[:, 2, :], y[10:13].T, y[:3].T, y[3:6].T, u.T,
                            Fe_body=np.einsum("nji,j->ni", R, prob.Fe))
    rel_2_3 = float(np.max(np.abs(rhs[10:13].T - Wd)) / np.max(np.abs(Wd)))
    # Hamiltonian structure and the Jacobian, by central differences at a few nodes
    k = 3
    yk = y[:, :k]
    h = 1e-6
    ham, jac = [], []
    J = prob.jacobian(yk, zd)
    for j in range(30):
        e = np.zeros((30, 1))
        e[j] = h
        dH = (prob.regular_hamiltonian(yk + e, zd) - prob.regular_hamiltonian(yk - e, zd)) / (2 * h)
        target = rhs[15 + j, :k] if j < 15 else rhs[j - 15, :k]
        want = -dH if j < 15 else dH
        ham.append(np.max(np.abs(target - want)) / (1 + np.max(np.abs(want))))
        num = (prob.rhs(yk + e, zd) - prob.rhs(yk - e, zd)) / (2 * h)
        jac.append(np.max(np.abs(J[:, j, :] - num)) / (1 + np.max(np.abs(num))))
    numbers = {"derivation_seconds_n3": d["seconds"], "H_uu_is_diag_gamma": d["H_uu"] == sp_diag(d),
               "max_rel_error_Omega_dot_vs_2_3": rel_2_3,
               "max_error_hamiltonian_structure": float(max(ham)), "max_error_jacobian_vs_central": float(max(jac)),
               "max_abs_q_dot_q": float(np.max(np.abs(np.sum(y[6:10] * rhs[6:10], 0)))),
               "tpbvp_dimension": int(y.shape[0]), "n_states": N}
    return Reproduction(numbers=numbers)
