"""Registry entry ``ohsawa-optimal-gait``: the cheapest loops for the two targets (the book's
extension of Sec. 6, where the paper leaves the attitude free).

Targets (the caption's parameters, ``data/ohsawa_parameters.json``):

* ``fig6``: the holonomy (R_T, x(T)) of the loop (21) with the book's Fig. 6 values
  alpha = pi, beta = 3 pi / 2, in T = 2 (alpha + beta), the duration of that loop;
* ``steering``: the target of the loop-composition steering (``data/ohsawa_steering.json``) in
  T = 20 (the book's choice: a horizon of the order of the Fig. 6 loop's, far shorter than the
  142.8 the three composed loops take at the pace |u_1| + |u_2| = 1).

What is recomputed every run (CI included): for each target, the direct transcription from the
cold guess (a circle in the shape plane), the multiple-shooting solve it warm-starts, and the
re-certification by shooting of every extremal stored in ``data/ohsawa_optimal_gait.json`` (the
multistart cache; :func:`store` rewrites it, ``--set n_starts=K`` re-runs the multistart instead),
and the second-order certificate of every extremal found
(:func:`rollingrobots.sphero.gait_second_order.certify`: Jacobi fields on SO(3) x R^4 and the
reduced Hessian of the direct transcription on two meshes).  Each target's ``second_order`` is its
least-cost extremal's; each element of its ``extremals`` carries its own, and
``second_order_checks`` the least-cost one's details (trusted start of the Jacobi test, measured
integration error, the reduced Hessian's inertia and KKT residual per mesh).
"""

from __future__ import annotations

import json

import numpy as np
from scipy.integrate import solve_ivp
from scipy.interpolate import CubicSpline

from rollingrobots import paths, so3
from rollingrobots.generated import sphero_kinematics as gen
from rollingrobots.registry import Reproduction
from rollingrobots.sphero import gait, gait_second_order, holonomy, model

CACHE = "ohsawa_optimal_gait.json"

#: Two extremals are the same (counted once, their ``source`` joined) when their initial costates
#: differ by less than this relative to the larger.  Its size: two solves of one extremal agree to
#: the shooting's accuracy (residual 1e-9, amplified by the multiple-shooting Jacobian's
#: conditioning; the cold start and the stored fig6 extremal merge into "cold+cache" at every
#: build), while the distinct extremals stored differ by at least 0.58 relative (steering; 0.99
#: for fig6).  1e-5 lies between the two by orders of magnitude.
DISTINCT_COSTATE_RTOL = 1e-5
FIG6_ALPHA, FIG6_BETA = np.pi, 1.5 * np.pi
T_STEERING = 20.0
#: The settable entries of the steering target (defaults from data/ohsawa_steering.json).
R_NAMES = tuple(f"R{i}{j}" for i in range(1, 4) for j in range(1, 4))


def steering_defaults() -> dict:
    st = paths.load_json("ohsawa_steering.json")
    R = so3.expm_so3(st["R_target_rotation_vector"])
    out = {n: float(R[(k // 3), k % 3]) for k, n in enumerate(R_NAMES)}
    out.update(x1=float(st["x_target"][0]), x2=float(st["x_target"][1]))
    return out


def fig6_target(p: model.SpheroParameters, alpha=FIG6_ALPHA, beta=FIG6_BETA) -> dict:
    """The holonomy of the loop (21) (RKMK4, 40 steps per unit time) and the loop's Euclidean length."""
    loop = holonomy.diamond_loop(alpha, beta)
    tr = holonomy.traverse(p, loop, steps_per_unit_time=40.0)
    length = float(np.sum(np.linalg.norm(np.diff(loop, axis=0), axis=1)))
    return {"name": "fig6", "R_target": tr["R_T"], "x_target": tr["displacement"], "T": 2 * (alpha + beta),
            "loop_length": length, "loops": {"loop (21)": loop}}


def steering_target(p: model.SpheroParameters, R_target, x_target, T=T_STEERING) -> dict:
    """The steering target and the three composed loops of the stored steering solution.

    ``loop_length`` is the sum of the three loops' Euclidean lengths; the loops reach the
    *default* target (the geometry chapter's key number), a changed target keeps their length
    as the reference."""
    st = paths.load_json("ohsawa_steering.json")
    s = np.asarray(st["warm_start"], float).reshape(3, 2)
    loops = {"rectangle 1": holonomy.rectangle_loop(*s[0]), "diamond (21)": holonomy.diamond_loop(*s[1]),
             "rectangle 2": holonomy.rectangle_loop(*s[2])}
    length = float(sum(np.sum(np.linalg.norm(np.diff(c, axis=0), axis=1)) for c in loops.values()))
    return {"name": "steering", "R_target": np.asarray(R_target, float), "x_target": np.asarray(x_target, float),
            "T": float(T), "loop_length": length, "loops": loops}


def _load_cache() -> dict:
    try:
        return paths.load_json(CACHE)
    except FileNotFoundError:
        return {}


def _same_target(entry: dict, tg: dict, p) -> bool:
    return (entry.get("params") == p.to_dict() and abs(entry.get("T", -1) - tg["T"]) < 1e-12
            and np.allclose(entry.get("R_target", np.zeros((3, 3))), tg["R_target"], atol=1e-12)
            and np.allclose(entry.get("x_target", [np.nan, np.nan]), tg["x_target"], atol=1e-12))


def _distinct(sols: list[dict]) -> list[dict]:
    """Distinct extremals (initial costates apart by more than :data:`DISTINCT_COSTATE_RTOL`
    relative), cheapest first; a duplicate adds its ``source`` to the one kept (e.g. ``cold+cache``)."""
    out: list[dict] = []
    for s in sorted(sols, key=lambda s: s["cost"]):
        k = s["z"][:7]
        same = [o for o in out
                if np.max(np.abs(k - o["z"][:7])) < DISTINCT_COSTATE_RTOL * max(1.0, np.max(np.abs(k)))]
        if same:
            if s["source"] not in same[0]["source"].split("+"):
                same[0]["source"] += "+" + s["source"]
        else:
            out.append(s)
    return out


def resimulate(p: model.SpheroParameters, t, u, T) -> dict:
    """Integrate (9) under u(t) (a cubic spline through the samples) with SciPy's DOP853 on the
    matrix ODE R' = hat(omega) R (nine entries, no re-orthonormalisation): independent of RKMK4 and
    of the generated gait module (it uses the generated kinematics (9b))."""
    spl = CubicSpline(t, u, axis=0)
    pa = p.as_array()

    def rhs(tt, z):
        phi, R, x = z[0:2], z[2:11].reshape(3, 3), z[11:13]
        uu = spl(tt)
        om = gen.angular_velocity(phi, uu, pa)
        return np.concatenate([uu, (so3.hat(om) @ R).ravel(), gen.center_velocity(phi, uu, pa)])

    z0 = np.concatenate([[0.0, 0.0], np.eye(3).ravel(), [0.0, 0.0]])
    sol = solve_ivp(rhs, (0.0, T), z0, method="DOP853", rtol=1e-11, atol=1e-12)
    if not sol.success:
        raise RuntimeError(f"re-simulation failed: {sol.message}")
    zT = sol.y[:, -1]
    return {"phi_T": zT[0:2], "R_T": zT[2:11].reshape(3, 3), "x_T": zT[11:13]}


def rotation_error(R, R_target) -> float:
    """The rotation angle of R^T R_target (rad)."""
    return float(np.linalg.norm(so3.logm_so3(np.asarray(R).T @ R_target)))


def solve_target(p, tg: dict, *, fast: bool, n_starts: int = 0, seed: int = 0, use_cache: bool | None = None) -> dict:
    """Cold direct -> indirect, plus the cached extremals re-certified (by default only when no fresh
    multistart is asked for: ``n_starts = 0``) and the fresh multistart's."""
    kw = dict(N=80 if fast else 100, M=8, steps_per_segment=30 if fast else 40)
    R_t, x_t, T = tg["R_target"], tg["x_target"], tg["T"]
    dsol, cold = gait.solve_from_cold(p, R_t, x_t, T, conditioning=False, **kw)
    cold["source"] = "cold"
    sols = [cold]
    stored = []
    if n_starts > 0:
        sols += gait.multistart(p, R_t, x_t, T, n_starts=n_starts, seed=seed, desc=f"multistart {tg['name']}", **kw)
    if use_cache if use_cache is not None else n_starts == 0:
        entry = _load_cache().get(tg["name"], {})
        if _same_target(entry, tg, p):
            stored = entry["extremals"]
            from rollingrobots.progress import progress

            for e in progress(stored, total=len(stored), desc=f"re-certify {tg['name']}"):
                try:
                    s = gait.solve_indirect(p, R_t, x_t, T, e["z"], M=kw["M"],
                                            steps_per_segment=kw["steps_per_segment"], conditioning=False)
                except gait.ShootingError:
                    continue
                s["source"] = "cache"
                sols.append(s)
    for s in sols:
        s.setdefault("source", "multistart")
    found = _distinct(sols)
    # the least-cost extremal polished on a finer grid (RKMK4's error at the coarse one is ~1e-6
    # at the end of the long steering horizon); the others keep the coarse grid's certificate
    best = gait.solve_indirect(p, R_t, x_t, T, found[0]["z"], M=kw["M"],
                               steps_per_segment=80 if fast else 120)
    best["source"] = found[0]["source"]
    found[0] = best
    return {"direct": dsol, "cold": cold, "found": found, "n_stored": len(stored)}


def _attitude_axes(R):
    return R[:, :, 2], R[:, :, 0]       # R e3, R e1: body axes in the spatial frame


def optimal_gait(*, fast: bool = False, T_steering: float = T_STEERING, n_starts: int = 0, seed: int = 0,
                 **settings) -> Reproduction:
    """``ohsawa-optimal-gait``: least-effort loops reaching (R_target, x_target) for both targets."""
    sph = {k: v for k, v in settings.items() if k in ("r", "rho", "h", "w", "I_s", "J")}
    tgt = {**steering_defaults(), **{k: v for k, v in settings.items() if k not in sph}}
    p = model.SpheroParameters.paper(**sph)
    R_steer = np.array([tgt[n] for n in R_NAMES]).reshape(3, 3)
    gait.validate_target(R_steer, [tgt["x1"], tgt["x2"]], T_steering)
    targets = [fig6_target(p), steering_target(p, R_steer, [tgt["x1"], tgt["x2"]], T_steering)]
    numbers = {"targets": [], "params": p.to_dict()}
    export = {"params": json.dumps(p.to_dict())}
    details = {}
    n_out = 2001                       # the export's uniform points (at least 2001)
    for tg in targets:
        res = solve_target(p, tg, fast=fast, n_starts=n_starts, seed=seed)
        best = res["found"][0]
        ex = gait.extremal_path(p, best, n_points=2001)
        rs = resimulate(p, ex["t"], ex["u"], tg["T"])
        from rollingrobots.progress import progress

        certs = [gait_second_order.certify(p, s, fast=fast)
                 for s in progress(res["found"], total=len(res["found"]), desc=f"second order {tg['name']}")]
        name = tg["name"]
        loop_cost = tg["loop_length"] ** 2 / (2 * tg["T"])
        numbers["targets"].append({
            "name": name, "T": tg["T"], "R_target": tg["R_target"].tolist(), "x_target": tg["x_target"].tolist(),
            "cost": best["cost"], "cost_direct_cold": res["direct"]["cost"], "cost_loop": loop_cost,
            "endpoint_error_R": rotation_error(ex["R"][-1], tg["R_target"]),
            "endpoint_error_x": float(np.linalg.norm(ex["x"][-1] - tg["x_target"])),
            "loop_closure_error": float(np.linalg.norm(ex["phi"][-1])),
            "H_drift": float(np.ptp(ex["H"])),
            "n_extremals_found": len(res["found"]),
            # beyond the keys
            "H": best["H"], "loop_length": tg["loop_length"],
            "cold_cost": res["cold"]["cost"], "cold_is_least": "cold" in best["source"].split("+"),
            "resim_error_R": rotation_error(rs["R_T"], tg["R_target"]),
            "resim_error_x": float(np.linalg.norm(rs["x_T"] - tg["x_target"])),
            "resim_closure": float(np.linalg.norm(rs["phi_T"])),
            "shooting_residual": best["residual"], "cond_single": best["cond_single"],
            "cond_multiple": best["cond_multiple"], "cond_multiple_scaled": best["cond_multiple_scaled"],
            "singular_values_single": best["singular_values_single"].tolist(),
            "quat_norm_drift_direct": res["direct"]["quat_norm_drift"],
            "direct_N": len(res["direct"]["t"]) - 1, "shooting_M": best["M"],
            "steps_per_segment": best["steps_per_segment"], "n_stored_extremals": res["n_stored"],
            "extremals": [{"cost": s["cost"], "z": s["z"][:7].tolist(), "source": s["source"],
                           "second_order": c.second_order, "second_order_checks": c.checks()}
                          for s, c in zip(res["found"], certs)],
            "second_order": certs[0].second_order,
            "second_order_checks": certs[0].checks(),
        })
        t_u, u_u = gait.resample(ex["t"], ex["u"], n_out)
        export[f"{name}_t"] = t_u
        export[f"{name}_u"] = u_u
        export[f"{name}_phi"] = gait.resample(ex["t"], ex["phi"], n_out)[1]
        export[f"{name}_x"] = gait.resample(ex["t"], ex["x"], n_out)[1]
        Rr = gait.resample(ex["t"], ex["R"], n_out)[1]
        # linear interpolation leaves SO(3) between samples; project back (polar decomposition)
        Uu, _, Vt = np.linalg.svd(Rr)
        export[f"{name}_R"] = Uu @ Vt
        details[name] = {"target": tg, "extremal": ex, "found": res["found"], "direct": res["direct"]}
    # Example 6.3 with the attitude released: the general machinery, mu(T) = 0
    d63, s63 = gait.solve_from_cold(p, None, [1.0, 1.0], 10.0, phi_T=(10 * np.pi, 10 * np.pi),
                                    N=80 if fast else 100, guess_coeffs=(0.0, 0.0, 0.0, 0.0),
                                    steps_per_segment=60, conditioning=False)
    s63 = gait.solve_indirect(p, None, [1.0, 1.0], 10.0, s63["z"], phi_T=(10 * np.pi, 10 * np.pi),
                              steps_per_segment=120, conditioning=False)
    numbers["ex63_recovered_cost"] = s63["cost"]
    numbers["ex63_recovered_max_abs_mu0"] = float(np.max(np.abs(s63["mu0"])))
    numbers["ex63_direct_cold_cost"] = d63["cost"]
    figs = {"loops": loops_figure(p, details), "attitude": attitude_figure(details),
            "centre": centre_figure(details), "controls": controls_figure(details)}
    return Reproduction(numbers=numbers, figures=figs, data={k: v for k, v in export.items() if k != "params"},
                        export=export)


def store(*, n_starts: int = 10, seed: int = 0) -> None:
    """Run the multistart for both targets (default parameters) and write ``data/ohsawa_optimal_gait.json``."""
    p = model.SpheroParameters.paper()
    targets = [fig6_target(p), steering_target(p, np.array([steering_defaults()[n] for n in R_NAMES]).reshape(3, 3),
                                               [steering_defaults()["x1"], steering_defaults()["x2"]])]
    old = _load_cache()
    run = (f"{n_starts} random two-harmonic Fourier-loop cold guesses per target (scale 4, seed {seed}) and "
           f"{n_starts} three-harmonic ones (scale 6, seed {seed + 1}), plus the cold guess")
    out = {"_about": ("Multistart cache of ohsawa-optimal-gait (rollingrobots.sphero.gait_results.store): the "
                      "initial costates z = (gamma1, gamma2, mu1, mu2, mu3, p1, p2) of every distinct extremal "
                      "found by the runs listed in _runs (each run keeps the extremals of the earlier ones for "
                      "the same target). The reproduction re-certifies each by multiple shooting every run."),
           "_runs": old.get("_runs", []) + [run]}
    for tg in targets:
        res = solve_target(p, tg, fast=False, n_starts=n_starts, seed=seed, use_cache=True)
        # a second batch of wider loops (three harmonics, coefficients 1.5 times as large, the next seed)
        wide = gait.multistart(p, tg["R_target"], tg["x_target"], tg["T"], n_starts=n_starts, seed=seed + 1,
                               scale=6.0, n_modes=3, desc=f"wide multistart {tg['name']}", N=100, M=8,
                               steps_per_segment=40)
        for w in wide:
            w["source"] = "multistart"
        res["found"] = _distinct(res["found"] + wide)        # (found includes the earlier cache)
        out[tg["name"]] = {"params": p.to_dict(), "T": tg["T"], "R_target": tg["R_target"].tolist(),
                           "x_target": tg["x_target"].tolist(),
                           "extremals": [{"z": s["z"].tolist(), "cost": s["cost"]} for s in res["found"]]}
    (paths.data_dir() / CACHE).write_text(json.dumps(out, indent=1) + "\n")


# --- figures -------------------------------------------------------------------------------------

def loops_figure(p, details: dict):
    """Each target's cheapest loop found (and the other extremals, thin) in the shape plane, with its
    reference loops dashed, over the heading psi = c (phi1 - phi2) of Ohsawa (8): a panel per
    target.

    The background is psi and not a component of the curvature: by (17) the translational
    curvature B^{R^2} = |B^{R^2}| (cos psi, sin psi) has a constant magnitude, so a component
    of it varies little over the loops (psi stays within about 75 degrees), while psi is all of its variation
    (and of B^so(3), (16), which turns with the same angle).  The magnitude is in the title.
    """
    from matplotlib.figure import Figure

    from rollingrobots.generated import sphero_geometry as geo

    fig = Figure(figsize=(11, 5), layout="constrained")
    axes = fig.subplots(1, len(details))
    for ax, (name, dt) in zip(axes, details.items()):
        ph = dt["extremal"]["phi"]
        others = [gait.extremal_path(p, s, n_points=401)["phi"] for s in dt["found"][1:]]
        allp = np.concatenate([ph, *others, *[np.asarray(c) for c in dt["target"]["loops"].values()]])
        lo, hi = allp.min(axis=0) - 1.0, allp.max(axis=0) + 1.0
        g1, g2 = np.linspace(lo[0], hi[0], 240), np.linspace(lo[1], hi[1], 240)
        P1, P2 = np.meshgrid(g1, g2)
        psi_deg = np.degrees(p.c * (P1 - P2))      # Ohsawa (8), c of (7)
        B = geo.curvature_r2(np.stack([P1, P2], -1), p.as_array())
        B_norm = np.linalg.norm(B, axis=-1)
        # the drawn angle is B's direction: a check of (17) at every pixel, not decoration
        psi = np.radians(psi_deg)
        if not np.allclose(B / B_norm[..., None], np.stack([np.cos(psi), np.sin(psi)], -1), atol=1e-9):
            raise RuntimeError("the curvature B^{R^2} does not point along the heading psi")
        vmax = float(np.max(np.abs(psi_deg)))
        im = ax.pcolormesh(P1, P2, psi_deg, cmap="RdBu_r", vmin=-vmax, vmax=vmax, shading="auto")
        levels = np.arange(-180.0, 181.0, 10.0)
        levels = levels[(levels > psi_deg.min()) & (levels < psi_deg.max())]
        cs = ax.contour(P1, P2, psi_deg, levels=levels, colors="0.35", linewidths=0.5)
        ax.clabel(cs, fmt="%d°", fontsize=6)
        for lname, lc in dt["target"]["loops"].items():
            ax.plot(lc[:, 0], lc[:, 1], "--", lw=1.2, label=f"{lname} (reference)")
        for k, o in enumerate(others):
            ax.plot(o[:, 0], o[:, 1], lw=0.8, color="tab:orange", label="other extremals" if k == 0 else None)
        ax.plot(ph[:, 0], ph[:, 1], lw=2.2, color="k", label="cheapest extremal found")
        ax.plot(0, 0, "ko")
        ax.set_aspect("equal")
        ax.set_xlabel(r"$\varphi_1$ [rad]")
        ax.set_ylabel(r"$\varphi_2$ [rad]")
        if np.ptp(B_norm) > 1e-12 * B_norm.max():       # (17): the title's "constant"
            raise RuntimeError(f"|B^{{R^2}}| varies by {np.ptp(B_norm):.1e} over the panel")
        ax.set_title(f"target {name}: " + r"$|\mathbf{B}^{\mathbb{R}^2}|$"
                     + f" = {float(B_norm.max()):.4f} (constant)")
        ax.legend(fontsize=7, loc="best")
        cb = fig.colorbar(im, ax=ax, shrink=0.7)
        cb.set_label(r"heading $\psi = c(\varphi_1-\varphi_2)$, the direction of "
                     r"$\mathbf{B}^{\mathbb{R}^2}$ [deg]")
    return fig


def attitude_figure(details: dict):
    """The body axes R(t) e3 (solid) and R(t) e1 (dashed) on the unit sphere, per target."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 5), layout="constrained")
    uu, vv = np.meshgrid(np.linspace(0, 2 * np.pi, 37), np.linspace(0, np.pi, 19))
    for k, (name, dt) in enumerate(details.items()):
        ax = fig.add_subplot(1, len(details), k + 1, projection="3d")
        ax.plot_wireframe(np.cos(uu) * np.sin(vv), np.sin(uu) * np.sin(vv), np.cos(vv), lw=0.3, color="0.8")
        e3, e1 = _attitude_axes(dt["extremal"]["R"])
        ax.plot(*e3.T, color="tab:blue", lw=2, label=r"$R(t)\,\mathbf{e}_3$")
        ax.plot(*e1.T, "--", color="tab:green", lw=2, label=r"$R(t)\,\mathbf{e}_1$")
        ax.scatter(*e3[0], color="tab:blue", marker="o", s=30)
        ax.scatter(*e1[0], color="tab:green", marker="o", s=30)
        Rt = dt["target"]["R_target"]
        ax.scatter(*Rt[:, 2], color="tab:blue", marker="*", s=80)
        ax.scatter(*Rt[:, 0], color="tab:green", marker="*", s=80)
        ax.set_xlabel("$X$ (unit sphere)")
        ax.set_ylabel("$Y$")
        ax.set_zlabel("$Z$")
        ax.set_box_aspect((1, 1, 1))
        ax.set_title(f"target {name}: body axes (circles: $R = I$, "
                     + r"stars: $R_{\rm target}$)")
        ax.legend(fontsize=8, loc="upper left")
    return fig


def centre_figure(details: dict):
    """x(t) of the least-cost extremal per target, start (circle) and target (star)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4.5), layout="constrained")
    axes = fig.subplots(1, len(details))
    for ax, (name, dt) in zip(axes, details.items()):
        x = dt["extremal"]["x"]
        ax.plot(x[:, 0], x[:, 1], lw=2)
        ax.plot(0, 0, "go", label=r"$\mathbf{x}(0)$")
        ax.plot(*dt["target"]["x_target"], "r*", ms=12, label=r"$\mathbf{x}_{\rm target}$")
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("$x_1$ (nondimensional, units of $r$)")
        ax.set_ylabel("$x_2$ (nondimensional)")
        ax.set_title(f"target {name}: centre of the sphere")
        ax.legend()
    return fig


def controls_figure(details: dict):
    """u(t) of the least-cost extremal per target."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4), layout="constrained")
    axes = fig.subplots(1, len(details))
    for ax, (name, dt) in zip(axes, details.items()):
        ex = dt["extremal"]
        ax.plot(ex["t"], ex["u"][:, 0], label=r"$u_1 = \dot\varphi_1$")
        ax.plot(ex["t"], ex["u"][:, 1], label=r"$u_2 = \dot\varphi_2$")
        ax.set_xlabel("$t$ (nondimensional)")
        ax.set_ylabel("wheel rate [rad per unit time]")
        ax.set_title(f"target {name}: control of the cheapest extremal found")
        ax.legend()
    return fig


def _cli():   # python -m rollingrobots.sphero.gait_results --store [n_starts [seed]]
    import sys

    if "--store" in sys.argv:
        k = sys.argv.index("--store")
        n = int(sys.argv[k + 1]) if len(sys.argv) > k + 1 else 10
        seed = int(sys.argv[k + 2]) if len(sys.argv) > k + 2 else 0
        store(n_starts=n, seed=seed)


if __name__ == "__main__":
    _cli()
