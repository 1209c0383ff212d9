"""Registry entries of Putkaradze & Rogers (called by the CLI, the chapters and the tests)."""

from __future__ import annotations

import numpy as np

from rollingrobots import so3
from rollingrobots.ball import dynamics
from rollingrobots.ball.parameters import BallParameters
from rollingrobots.registry import Reproduction

#: The printed cubic's claims hold when the value (or central-difference velocity) misses its target
#: by less than this times max(1, |z_b - z_a|).  Its size: the values are polynomial evaluations,
#: exact to rounding (measured 0); the velocity's central difference with h = 1e-6 (b_e - a_e) has a
#: rounding error ~eps |z| / h ~ 2e-10 |z| / (b_e - a_e) and a truncation error ~h^2 ~ 1e-12; the
#: failing claims miss by O(1) (measured velocities 3, 15 and 45 where 0 is claimed).
PATH_CLAIM_TOL = 1e-6

#: Two extremals' costs count as ordered (``lower_local_optimum``) only when they differ by more
#: than this relative to the larger; closer, the label is "tie".  Its size: each cost is an integral
#: over a solve_bvp solution at relative tolerance 1e-6 (ball) or 1e-8 (disk); loosening it a
#: hundredfold moves the cost by 1e-6 relative at most (the chapters' mesh-refinement key numbers;
#: measured 9e-8 on the obstacle course), so 1e-4 is 100 times the cost's own uncertainty.  The
#: extremals compared so far differ by 5 % to 50 %.
COST_ORDER_RTOL = 1e-4


def lower_local_optimum(cost_cold: float, cost_continuation: float) -> str:
    """Which extremal is cheaper: "cold start", "continuation", or "tie" when their costs differ by
    no more than :data:`COST_ORDER_RTOL` (read at call time) relative to the larger."""
    if abs(cost_cold - cost_continuation) <= COST_ORDER_RTOL * max(abs(cost_cold), abs(cost_continuation)):
        return "tie"
    return "cold start" if cost_cold < cost_continuation else "continuation"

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

    fig = Figure(figsize=(5, 5), dpi=72, layout="constrained")
    ax = fig.add_subplot(projection="3d")
    idx = np.linspace(0, len(sim["t"]) - 1, n_frames).astype(int)
    R = so3.quat_to_rot(sim["quat"] / np.linalg.norm(sim["quat"], axis=1, keepdims=True))
    s = np.linspace(0, 2 * np.pi, 60)
    circles = [np.stack([np.cos(s), np.sin(s), 0 * s], -1), np.stack([np.cos(s), 0 * s, np.sin(s)], -1),
               np.stack([0 * s, np.cos(s), np.sin(s)], -1)]

    def draw(k):
        ax.cla()
        j = idx[k]
        c = np.array([*sim["z"][j], 0.0])
        for circ in circles:
            pts = c + p.r * circ @ R[j].T
            ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], color="0.6", lw=0.8)
        for i, rail in enumerate(p.rails):
            pts = c + rail.zeta(s) @ R[j].T
            ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], lw=1.2, color=f"C{i}")
            m = c + R[j] @ rail.zeta(sim["theta"][j, i])
            ax.scatter(*m, color=f"C{i}", s=30)
        trail = sim["z"][: j + 1]
        trail = trail[np.all(np.abs(trail - c[:2]) <= 1.5 * p.r, axis=1)]   # 3-D axes do not clip
        ax.plot(trail[:, 0], trail[:, 1], -p.r + 0 * trail[:, 0], "k", lw=1)
        for ob in obstacles:             # obstacle discs on the floor (radius for the GC)
            ax.plot(ob.center[0] + ob.radius * np.cos(s), ob.center[1] + ob.radius * np.sin(s), -p.r + 0 * s,
                    color="crimson", lw=1.5)
        # the camera follows the ball; the trail shows where it came from
        ax.set_xlim(c[0] - 1.5 * p.r, c[0] + 1.5 * p.r)
        ax.set_ylim(c[1] - 1.5 * p.r, c[1] + 1.5 * p.r)
        ax.set_zlim(-p.r, 2 * p.r)
        ax.set_box_aspect((1, 1, 1))
        ax.set_title(f"t = {sim['t'][j]:.2f}")
        ax.set_xlabel("$e_1$ (radii)", fontsize=8)
        ax.set_ylabel("$e_2$ (radii)", fontsize=8)
        ax.set_zlabel("$e_3$ (radii)", fontsize=8)
        return []

    return FuncAnimation(fig, draw, frames=n_frames, interval=150, blit=False)


# --- Sec. 3.1: the disk's optimal maneuver ---------------------------------------------


def _masses_controls_normal_force(a2, a3, a4, s, robot, n: int, control_is_pi: bool = False):
    """Panels (b)-(d) shared by the maneuver figures: mass angles, controls, normal force N/(Mg)."""
    t, Y = s["t"], s["y"]
    for i in range(n):
        a2.plot(t, Y[i], label=rf"$\theta_{i + 1}$")
        label = rf"$\ddot\theta_{i + 1} = \pi_{i + 1}$" if control_is_pi else rf"$\ddot\theta_{i + 1}$"
        a3.plot(t, s["u"][i], label=label)
    a2.set_title(r"(b) control masses $\theta_i(t)$")
    a3.set_title(r"(c) controls $\ddot\theta_i(t)$")
    a2.set_ylabel(r"$\theta_i$ (rad)")
    a3.set_ylabel(r"$\ddot\theta_i$ (rad, units of $g/r$)")
    for ax in (a2, a3):
        ax.set_xlabel(r"$t$ (nondimensional, units of $\sqrt{r/g}$)")
        ax.legend(fontsize=8)
    a4.plot(t, s["normal_force"] / (robot.M * robot.g))
    a4.axhline(0, color="k", lw=0.5)
    a4.set_xlabel(r"$t$ (nondimensional, units of $\sqrt{r/g}$)")
    a4.set_ylabel(r"$N/(Mg)$ (ratio)")
    a4.set_title(r"(d) normal force $N/(Mg)$")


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
    _masses_controls_normal_force(a2, a3, a4, s, man.robot, n, control_is_pi=True)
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
    out of reach of two 0.1 masses; data/pr_disk_tracking.json).  Besides the pipeline's extremal,
    the direct method is started cold (rest, straight line) at the final alpha on the same mesh pair;
    the extremal of (3.28) it leads to is reported beside the pipeline's.
    ``robot``: overrides of the disk's parameters (``BallParameters.replace``); ``settings``: of the maneuver.
    """
    import dataclasses

    from rollingrobots.ball.disk_maneuver import DiskManeuver, cold_comparison, mesh_refinement, verify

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
    richardson = (4 * fine["cost"] - out["direct"]["cost"]) / 3      # trapezoidal cost error is O(h^2)
    s = checks.pop("samples")
    n = man.robot.n
    numbers = {
        "cost_indirect": cost, "cost_direct": out["direct"]["cost"],
        "cost_direct_fine": fine["cost"], "cost_direct_extrapolated": richardson,
        "cost_direct_cold": cold["cost_direct_cold"], "cost_direct_cold_fine": cold["cost_direct_cold_fine"],
        "cost_direct_cold_extrapolated": cold["cost_direct_cold_extrapolated"],
        "cost_indirect_from_cold": cold["cost_indirect_from_cold"],
        "lower_local_optimum": lower_local_optimum(cold["cost_indirect_from_cold"], cost),
        "direct_intervals": [man.direct_intervals, 2 * man.direct_intervals],
        "max_bvp_residual": checks["max_bvp_residual"], "max_abs_H_u": checks["max_abs_H_u"],
        "min_normal_force": checks["min_normal_force"], "z_final": checks["z_final"],
        "solve_seconds": out["solve_seconds"],
        "checks": checks, "mesh_refinement": mesh,
        "cold_start": {k: v for k, v in cold.items() if k not in ("result_from_cold", "direct_cold")},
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
    for i in range(n):
        a2.plot(s["t"], yc[i], ":", color=f"C{i}", lw=1)
    tlabel = r"$t$ (nondimensional, unit $\sqrt{r/g}$)"
    for ax, ylab in ((a1, "$z$ (radii)"), (a2, r"$\theta_i$ (rad; dotted: cold start)"),
                     (a3, r"$\ddot\theta_i$ (rad, unit $g/r$)"), (a4, "$N/(Mg)$"), (a5, "$z - z_d$ (radii)")):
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


# --- Fig. 3.3: the ball avoids obstacles ----------------------------------------------------

KINDS = {"tanh": "(3.46) sigmoid", "relu4": "(3.47) ReLU$^4$"}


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
    _masses_controls_normal_force(a2, a3, a4, s, man.robot, 3)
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


def _fig33_one(kind: str, from_scratch: bool, robot: dict | None = None, obstacle: dict | None = None,
               side: str = "left", checks_scope: str = "full", bvp_tol: float | None = None,
               path_step: float = 0.0):
    """One obstacle function of ``pr-fig3.3``: the solution on ``side`` at ``obstacle`` (overrides of
    the book's ``center``, ``radius``, ``height``), by :func:`obstacle_sides.solve_side`; with
    ``checks_scope`` ``indirect`` only the checks that need no further solve or integration."""
    import dataclasses

    from rollingrobots.ball import ball_maneuver as bm
    from rollingrobots.ball import obstacle_sides

    man = bm.BallManeuver.from_json(kind=kind)
    if robot:       # the stored warm start is for the default robot: another robot starts from nothing
        man = dataclasses.replace(man, robot=man.robot.replace(**robot))
    if bvp_tol is not None:
        man = dataclasses.replace(man, bvp_tol=bvp_tol)
    ob = man.obstacles[0]
    target = {"center": ob.center, "radius": ob.radius, "height": ob.height, **(obstacle or {})}
    warm = None if (from_scratch or robot) else bm.load_warm(kind)
    out = obstacle_sides.solve_side(man, side, target, warm=warm, path_step=path_step)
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
        "side": side, "side_taken": obstacle_sides.side_taken(man, out["result"]),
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
                        "direct_intervals": direct["direct_intervals"],
                        "mesh_refinement": bm.mesh_refinement(man, out)})
    return man, out, checks, numbers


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
    followed to that obstacle (:mod:`rollingrobots.ball.obstacle_sides`).  ``checks=indirect``
    computes only the selected function's solution with the checks that need no further solve
    (a sweep's point: no direct comparison, cold start, mesh refinement, costate re-integration,
    re-simulation, other function or figures); the default ``full`` computes everything.
    ``bvp_tol`` loosens (or tightens) solve_bvp's tolerance (the stored solution is at 1e-6).
    ``path_step`` h > 0 moves the obstacle from the side's reference along a lattice path of step h
    (:func:`~rollingrobots.ball.obstacle_sides.lattice_path`; a sweep on a grid of spacing h solves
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
        numbers_k.update({key: cold[key] for key in ("cost_direct_cold", "cost_direct_cold_fine",
                                                     "cost_direct_cold_extrapolated", "cost_indirect_from_cold")})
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
