"""Registry entries of Ohsawa's paper (called by the CLI, the chapters and the tests)."""

from __future__ import annotations

import numpy as np

from rollingrobots.registry import Reproduction
from rollingrobots.sphero import model

#: The demonstration manoeuvre of the kinematics chapter: a slalom (see ``model.slalom_control``).
SLALOM = dict(mean=1.0, amplitude=4.0, frequency=0.25)
SLALOM_T = 50.0


def kinematics_figure(traj: model.Trajectory):
    """Two panels: wheel angles and unit heading against time; the centre's path in the plane."""
    # A bare Figure (no pyplot): nothing is registered with a GUI or shown twice in a notebook.
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(traj.t, traj.phi[:, 0], label=r"$\varphi_1$")
    ax1.plot(traj.t, traj.phi[:, 1], label=r"$\varphi_2$")
    ax1.set_xlabel("$t$ (nondimensional)")
    ax1.set_ylabel("wheel angle [rad]")
    ax1b = ax1.twinx()
    ax1b.plot(traj.t, traj.psi, "k--", label=r"$\psi = c(\varphi_1-\varphi_2)$")
    ax1b.set_ylabel(r"unit heading $\psi$ [rad]")
    h1, l1 = ax1.get_legend_handles_labels()
    h2, l2 = ax1b.get_legend_handles_labels()
    ax1.legend(h1 + h2, l1 + l2, loc="upper left")
    ax1.set_title("(a) shape variables")
    ax2.plot(traj.x[:, 0], traj.x[:, 1])
    ax2.plot(*traj.x[0], "go", label="start")
    ax2.plot(*traj.x[-1], "rs", label="end")
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.set_xlabel("$x_1$ (nondimensional, units of $r$)")
    ax2.set_ylabel("$x_2$ (nondimensional)")
    ax2.legend()
    ax2.set_title("(b) path of the centre")
    return fig


def kinematics(*, fast: bool = False, **params) -> Reproduction:
    """``ohsawa-kinematics``: the kinematic control system (9) under a slalom control.

    Key numbers: the constant ``c`` of (7); a straight roll (u = (1, 1), T = 5)
    whose endpoint is known by hand, x(T) = (0, r rho T / h); the slalom's end
    state; and the worst violation of every raw constraint along the slalom.
    """
    p = model.SpheroParameters.paper(**params)
    n = 201 if fast else 2001
    straight = model.simulate(p, model.constant_control(1.0, 1.0), T=5.0, n_samples=11)
    traj = model.simulate(p, model.slalom_control(**SLALOM), T=SLALOM_T, n_samples=n)
    res = model.constraint_residuals(traj)
    holonomic = float(np.max(np.abs(traj.psi - p.c * (traj.phi[:, 0] - traj.phi[:, 1]))))
    numbers = {
        "params": p.to_dict(),
        "c": p.c,
        "contact_radius_mismatch": p.contact_radius_mismatch,
        "straight_roll_x_final": straight.x[-1].tolist(),
        "straight_roll_x_final_hand": [0.0, p.r * p.rho * 5.0 / p.h],
        "slalom": {"control": SLALOM, "T": SLALOM_T, "x_final": traj.x[-1].tolist(),
                   "psi_final": float(traj.psi[-1]), "R_final": traj.R[-1].tolist()},
        "max_constraint_residuals": res,
        "max_holonomic_residual": holonomic,
    }
    export = dict(traj.as_arrays())
    import json

    export["params"] = json.dumps(p.to_dict())
    return Reproduction(numbers=numbers, figures={"trajectory": kinematics_figure(traj)},
                        data={k: v for k, v in traj.as_arrays().items()}, export=export)


# --- Section 4: curvature and fiber controllability -------------------------------------


def curvature_figure(p: model.SpheroParameters, loops: dict, n: int = 241):
    """Colour maps of the two components of B^{R^2} over the (covering of the) shape torus, loops overlaid.

    The "constraint curvature function" picture of Hatton and Choset: by the area rule the
    displacement of a loop is minus the curvature integrated over what it encloses.
    """
    from matplotlib.figure import Figure

    from rollingrobots.generated import sphero_geometry as geo

    allc = np.concatenate([np.asarray(c) for c in loops.values()]) if loops else np.zeros((1, 2))
    lo = min(allc.min(), 0.0) - 2.0
    hi = max(allc.max(), 2 * np.pi) + 2.0
    g = np.linspace(lo, hi, n)
    P1, P2 = np.meshgrid(g, g)
    B = geo.curvature_r2(np.stack([P1, P2], -1), p.as_array())
    fig = Figure(figsize=(11, 4.6), layout="constrained")
    axes = fig.subplots(1, 2)
    vmax = float(np.max(np.abs(B)))
    for k, ax in enumerate(axes):
        im = ax.pcolormesh(P1, P2, B[..., k], cmap="RdBu_r", vmin=-vmax, vmax=vmax, shading="auto")
        for name, corners in loops.items():
            c = np.asarray(corners)
            ax.plot(c[:, 0], c[:, 1], lw=2, label=name)
            ax.annotate("", xy=(c[1] + c[0]) / 2 + 0.01 * (c[1] - c[0]), xytext=(c[1] + c[0]) / 2,
                        arrowprops=dict(arrowstyle="->", lw=2))
        ax.set_aspect("equal")
        ax.set_xlabel(r"$\varphi_1$ [rad]")
        ax.set_ylabel(r"$\varphi_2$ [rad]")
        ax.set_title(rf"$(\mathbf{{B}}^{{\mathbb{{R}}^2}})_{k + 1}(\varphi)$")
        cb = fig.colorbar(im, ax=ax, shrink=0.8)
        cb.set_label(rf"$(\mathbf{{B}}^{{\mathbb{{R}}^2}})_{k + 1}$ (nondimensional, per rad$^2$)")
    axes[0].legend(loc="upper left", fontsize=8)
    return fig


def curvature(*, fast: bool = False, **params) -> Reproduction:
    """``ohsawa-curvature``: B^so(3), B^{R^2} by the Cartan structure equation vs the printed (16)-(17)."""
    import sympy as sp

    from rollingrobots.generated import sphero_geometry as geo
    from rollingrobots.sphero import curvature as cv
    from rollingrobots.sphero import holonomy, printed

    p = model.SpheroParameters.paper(**params)
    B_so3, B_R2 = cv.local_curvature()
    agree16 = sp.simplify(B_so3 - printed.eq16()) == sp.zeros(3, 1)
    agree17 = sp.simplify(B_R2 - printed.eq17()) == sp.zeros(2, 1)
    phi = np.array([0.3, -0.2])
    loops = {"Fig. 5 loop (7 pi, 6 pi)": holonomy.rectangle_loop(7 * np.pi, 6 * np.pi),
             "Fig. 6 loop (pi, 3 pi / 2)": holonomy.diamond_loop(np.pi, 1.5 * np.pi)}
    numbers = {"agrees_with_printed_16": bool(agree16), "agrees_with_printed_17": bool(agree17),
               "B_so3_at_phi": geo.curvature_so3(phi, p.as_array()).tolist(),
               "B_R2_at_phi": geo.curvature_r2(phi, p.as_array()).tolist(), "phi": phi.tolist(),
               "params": p.to_dict()}
    fig = curvature_figure(p, loops, n=81 if fast else 241)
    return Reproduction(numbers=numbers, figures={"curvature": fig})


def fiber_controllability(*, fast: bool = False, **params) -> Reproduction:
    """``ohsawa-thm4.1``: the printed span condition in g, and the Lie algebra rank condition on Q."""
    import sympy as sp

    from rollingrobots.sphero import curvature as cv
    from rollingrobots.sphero import derivation as d

    p = model.SpheroParameters.paper(**params)
    _, rank_g = cv.span_in_g()
    ranks = cv.bracket_ranks(p.as_array(), [0.3, -0.2])
    exact = {s: sp.nsimplify(v) for s, v in zip(d.PARAMETER_ORDER, p.as_array())}
    det = cv.larc_determinant(exact)
    numbers = {
        "rank_in_g_of_A1_A2_B": int(rank_g),
        "dim_g": 5,
        "ranks_by_bracket_length": {str(k): v for k, v in ranks.items()},
        "larc_basis": list(cv.LARC_BASIS),
        "larc_determinant_at_params": float(det),
        "larc_determinant_depends_on_shape": bool(sp.sympify(det).free_symbols),
        "params": p.to_dict(),
    }
    return Reproduction(numbers=numbers)


# --- Section 5: holonomy ----------------------------------------------------------------


def fig5(*, fast: bool = False, alpha: float = 7 * np.pi, beta: float = 6 * np.pi, **params) -> Reproduction:
    """``ohsawa-fig5``: Example 5.1, the displacement of the rectangular loop three ways."""
    from matplotlib.figure import Figure

    from rollingrobots.generated import sphero_geometry as geo
    from rollingrobots.sphero import holonomy, printed

    for name, v in (("alpha", alpha), ("beta", beta)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v} is out of range (valid range: {name} > 0)")
    p = model.SpheroParameters.paper(**params)
    loop = holonomy.rectangle_loop(alpha, beta)
    tr = holonomy.traverse(p, loop, steps_per_unit_time=4.0 if fast else 20.0)
    stokes = holonomy.stokes_displacement(p, loop)
    closed = holonomy.area_rule_rectangle_stable(p, alpha, beta)
    closed_sum = geo.area_rule_rectangle([alpha, beta], p.as_array())
    import sympy as sp

    from rollingrobots.sphero import derivation as d

    printed_formula = sp.lambdify([printed.alpha, printed.beta, *d.PARAMETER_ORDER], printed.example51_closed_form())
    printed_formula_value = np.asarray(printed_formula(alpha, beta, *p.as_array()), float).ravel()
    numbers = {
        "alpha": alpha, "beta": beta, "loop": loop.tolist(),
        "displacement_ode": tr["displacement"].tolist(),
        "displacement_area_rule": stokes.tolist(),
        "displacement_closed_form": closed.tolist(),
        "displacement_closed_form_sum": np.asarray(closed_sum, float).tolist(),
        "paper_printed": list(printed.EXAMPLE51_PRINTED_VALUE),
        "paper_printed_formula_value": printed_formula_value.tolist(),
        "T": float(tr["t"][-1]),
        "params": p.to_dict(),
    }
    fig = Figure(figsize=(10, 4.4), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(loop[:, 0], loop[:, 1], "-o")
    for k in range(4):
        mid = (loop[k] + loop[k + 1]) / 2
        ax1.annotate("", xy=mid + 0.05 * (loop[k + 1] - loop[k]), xytext=mid, arrowprops=dict(arrowstyle="->"))
    ax1.set_xlabel(r"$\varphi_1$ [rad]")
    ax1.set_ylabel(r"$\varphi_2$ [rad]")
    ax1.set_title(r"(a) loop $\Gamma$ in the shape space")
    ax1.set_aspect("equal")
    ax2.plot(tr["x"][:, 0], tr["x"][:, 1])
    ax2.plot(*tr["x"][0], "go", label="x(0)")
    ax2.plot(*tr["x"][-1], "rs", label="x(T)")
    ax2.plot(*printed.EXAMPLE51_PRINTED_VALUE, "kx", ms=10, label="printed x(T)")
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.set_xlabel("$x_1$ (nondimensional, units of $r$)")
    ax2.set_ylabel("$x_2$ (nondimensional)")
    ax2.legend()
    ax2.set_title("(b) trajectory of the centre")
    data = {"t": tr["t"], "phi": tr["phi"], "x": tr["x"]}
    return Reproduction(numbers=numbers, figures={"fig5": fig}, data=data, export=data)


def fig6_printed_product(p: model.SpheroParameters, alpha: float, beta: float) -> np.ndarray:
    """R(2(alpha + beta)) as the product of the paper's four exponentials (Sec. 5.2), R(0) = I."""
    import sympy as sp

    from rollingrobots import so3
    from rollingrobots.sphero import derivation as d
    from rollingrobots.sphero import printed

    R = np.eye(3)
    for v in printed.fig6_holonomy_factors():
        f = sp.lambdify([printed.alpha, printed.beta, *d.PARAMETER_ORDER], v)
        R = so3.expm_so3(np.asarray(f(alpha, beta, *p.as_array()), float).ravel()) @ R
    return R


def fig6(*, fast: bool = False, alpha: float = np.pi, beta: float = 1.5 * np.pi, **params) -> Reproduction:
    """``ohsawa-fig6``: rotational holonomy of the loop (21); the pure-rotation claim for beta = 2 pi / c."""
    from matplotlib.figure import Figure

    from rollingrobots.sphero import holonomy

    p = model.SpheroParameters.paper(**params)
    spu = 5.0 if fast else 20.0
    tr = holonomy.traverse(p, holonomy.diamond_loop(alpha, beta), steps_per_unit_time=spu)
    warped = holonomy.traverse(p, holonomy.diamond_loop(alpha, beta), steps_per_unit_time=spu, warp=0.6)
    R_prod = fig6_printed_product(p, alpha, beta)
    angle, axis = holonomy.rotation_angle_axis(tr["R_T"])
    beta_pure = 2 * np.pi / p.c
    pure = holonomy.traverse(p, holonomy.diamond_loop(alpha, beta_pure), steps_per_unit_time=2.0 if fast else 5.0)
    angle_p, axis_p = holonomy.rotation_angle_axis(pure["R_T"])
    numbers = {
        "alpha": alpha, "beta": beta,
        "R_T": tr["R_T"].tolist(),
        "rotation_angle": angle, "rotation_axis": axis.tolist(),
        "R_T_printed_product": R_prod.tolist(),
        "max_abs_R_T_minus_printed": float(np.max(np.abs(tr["R_T"] - R_prod))),
        "max_abs_R_T_minus_reparametrized": float(np.max(np.abs(tr["R_T"] - warped["R_T"]))),
        "displacement": tr["displacement"].tolist(),
        "beta_pure_rotation": beta_pure,
        "R_T_pure_rotation": pure["R_T"].tolist(),
        "rotation_angle_pure_rotation": angle_p, "rotation_axis_pure_rotation": axis_p.tolist(),
        "displacement_pure_rotation": pure["displacement"].tolist(),
        "params": p.to_dict(),
    }
    fig = Figure(figsize=(10, 4.6), layout="constrained")
    ax1 = fig.add_subplot(1, 2, 1)
    loop = holonomy.diamond_loop(alpha, beta)
    ax1.plot(loop[:, 0], loop[:, 1], "-o")
    for k in range(4):
        mid = (loop[k] + loop[k + 1]) / 2
        ax1.annotate("", xy=mid + 0.05 * (loop[k + 1] - loop[k]), xytext=mid, arrowprops=dict(arrowstyle="->"))
    ax1.set_aspect("equal")
    ax1.set_xlabel(r"$\varphi_1$ [rad]")
    ax1.set_ylabel(r"$\varphi_2$ [rad]")
    ax1.set_title("(a) the loop (21) in the shape space")
    ax2 = fig.add_subplot(1, 2, 2, projection="3d")
    e = tr["R"] @ np.array([0.0, 1.0, 0.0])
    u, v = np.mgrid[0:2 * np.pi:40j, 0:np.pi:20j]
    ax2.plot_wireframe(np.cos(u) * np.sin(v), np.sin(u) * np.sin(v), np.cos(v), color="0.85", lw=0.5)
    ax2.plot(e[:, 0], e[:, 1], e[:, 2], lw=2)
    ax2.scatter(*e[0], color="g", label="e(0)")
    ax2.scatter(*e[-1], color="r", label="e(T)")
    ax2.set_box_aspect((1, 1, 1))
    ax2.set_xlabel("spatial $x_1$ (unit sphere)")
    ax2.set_ylabel("spatial $x_2$")
    ax2.set_zlabel("spatial $x_3$")
    ax2.legend()
    ax2.set_title(r"(b) body point $\mathbf{e}(t) = R(t)\mathbf{e}(0)$")
    data = {"t": tr["t"], "phi": tr["phi"], "R": tr["R"], "e": e}
    return Reproduction(numbers=numbers, figures={"fig6": fig}, data=data, export=data)


# --- Section 6: optimal control ---------------------------------------------------------

#: Initial states (phi1, phi2, x1, x2, gamma1, gamma2, p1, p2) illustrating Theorem 6.1's cases.
THM61_CASES = {
    "oscillating": [0.0, 0.0, 0.0, 0.0, 3.4631181148, 25.9715163905, -66.0330390984, -66.0330390984],
    "rotating": [0.0, 0.0, 0.0, 0.0, 0.5, -0.5, 3.0, 1.0],
    "hypothesis fails": [0.0, 0.0, 0.0, 0.0, 3.0, -3.0, 0.1, 0.0],
}


def integrability(*, fast: bool = False, **params) -> Reproduction:
    """``ohsawa-integrability``: u*, H (23), (24) by SymPy vs printed; the six Poisson brackets."""
    import sympy as sp

    from rollingrobots.sphero import optimal, printed

    pm = optimal.pontryagin()
    diff24 = sp.simplify(pm["rhs"] - printed.eq24())
    names = ["phi1'", "phi2'", "x1'", "x2'", "gamma1'", "gamma2'", "p1'", "p2'"]
    numbers = {
        "u_star_agrees": bool(sp.simplify(pm["u_star"] - printed.u_star()) == sp.zeros(2, 1)),
        "H_agrees_with_23": bool(sp.simplify(pm["H"] - printed.eq23()) == 0),
        "eq24_components_agreeing": [n for n, e in zip(names, diff24) if e == 0],
        "eq24_components_differing": [n for n, e in zip(names, diff24) if e != 0],
        "poisson_brackets": {k: str(v) for k, v in optimal.involution_brackets().items()},
    }
    return Reproduction(numbers=numbers)


def thm61(*, fast: bool = False, **params) -> Reproduction:
    """``ohsawa-thm6.1``: the elliptic-function solution against numerical integration of (24)."""
    from rollingrobots.sphero import extremals

    p = model.SpheroParameters.paper(**params)
    t = np.linspace(0.0, 10.0, 201 if fast else 1001)
    cases = {}
    for name, z0 in THM61_CASES.items():
        try:
            ex = extremals.exact_extremal(p, z0, t)
        except extremals.HypothesisError as exc:
            cases[name] = {"z0": z0, "error": str(exc)}
            continue
        num = extremals.integrate_extremal(p, z0, t)
        k = ex["constants"]
        cases[name] = {"z0": z0, "case": k["case"], "E": k["E"], "A": k["A"], "hypothesis": k["hypothesis"],
                       "max_abs_phi_error": float(np.max(np.abs(ex["phi"] - num[:, :2]))),
                       "max_abs_x_error": float(np.max(np.abs(ex["x"] - num[:, 2:4])))}
    return Reproduction(numbers={"t_final": float(t[-1]), "cases": cases, "params": p.to_dict()})


def _certificate(cert: dict) -> dict:
    """The interface's keys of one Example 6.3 extremal (``conjugate_times``, ``morse_index``,
    ``local_minimum``) and the evidence behind them, from :func:`rollingrobots.sphero.conjugate.certify`."""
    keys = ("conjugate_times", "morse_index", "local_minimum", "legendre_min_eig", "t_min",
            "conjugate_times_forward", "t_min_forward", "morse_index_forward",
            "reduced_hessian_negative_eigenvalues", "method")
    out = {k: cert[k] for k in keys}
    out["reduced_hessian"] = [{"N": d["N"], "negative": d["negative"]} for d in cert["reduced_hessian"]]
    return out


def example63(*, fast: bool = False, **params) -> Reproduction:
    """``ohsawa-ex6.3``: the boundary-value problem of Example 6.3 and Fig. 7."""
    from matplotlib.figure import Figure

    from rollingrobots.sphero import conjugate, extremals

    p = model.SpheroParameters.paper(**params)
    T = 10.0
    direct = extremals.direct_transcription(p, N=30 if fast else 40, n_starts=2 if fast else 4)
    found = extremals.find_extremals(p, n_starts=6 if fast else 60, extra_guesses=[direct["costate_guess"]])
    if not found:
        raise RuntimeError("no extremal of Example 6.3 found")
    best = found[0]
    # second order: focal times of the free attitude, Morse index, the reduced Hessian's check
    certs = [conjugate.certify(p, f["z0"], T=T) for f in found]
    t = np.linspace(0.0, T, 2001 if not fast else 401)
    num = extremals.integrate_extremal(p, best["z0"], t)
    exact = extremals.exact_extremal(p, best["z0"], t)
    target = np.array([10 * np.pi, 10 * np.pi, 1.0, 1.0])
    k = best["constants"]
    # the Euler elastica: the same pendulum angle vartheta used directly as the tangent angle
    sH = np.sqrt(best["H"])
    vt = exact["vartheta"]
    cap = extremals._gauss_cumulative(lambda tt: np.stack([2 * sH * np.cos(extremals._vartheta(k, tt)[0]),
                                                           2 * sH * np.sin(extremals._vartheta(k, tt)[0])], -1), t)
    elastica = np.stack([(cap[:, 0] + cap[:, 1]) / 2, (cap[:, 0] - cap[:, 1]) / 2], axis=1)
    numbers = {
        "gamma0": best["gamma0"].tolist(), "p": best["p"].tolist(), "cost": best["cost"], "H": best["H"],
        "case": k["case"], "E": k["E"], "A": k["A"],
        "endpoint_error": float(np.max(np.abs(num[-1, :4] - target))),
        "n_extremals_found": len(found),
        "extremals": [{"cost": f["cost"], "gamma0": f["gamma0"].tolist(), "p": f["p"].tolist(),
                       "case": f["constants"]["case"], **_certificate(c)}
                      for f, c in zip(found, certs)],
        "direct_transcription_cost": direct["cost"], "direct_transcription_N": direct["N"],
        "max_abs_exact_minus_ode": float(max(np.max(np.abs(exact["phi"] - num[:, :2])),
                                             np.max(np.abs(exact["x"] - num[:, 2:4])))),
        "max_H_drift": float(np.max(np.abs(extremals.first_integrals(p, num)["H"] - best["H"]))),
        "params": p.to_dict(),
    }
    fig = Figure(figsize=(11, 4.6), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(num[:, 0], num[:, 1], lw=2, label="wheel path, cheapest extremal found")
    ax1.plot(elastica[:, 0], elastica[:, 1], "--", label=r"Euler elastica: tangent angle $\vartheta$ of (30) instead of $\theta$")
    ax1.plot(0, 0, "go")
    ax1.plot(10 * np.pi, 10 * np.pi, "rs")
    ax1.set_xlabel(r"$\varphi_1$ [rad]")
    ax1.set_ylabel(r"$\varphi_2$ [rad]")
    ax1.set_aspect("equal", adjustable="datalim")
    ax1.legend(fontsize=8)
    ax1.set_title("(a) wheels in the covering of the shape space")
    ax2.plot(num[:, 2], num[:, 3], lw=2)
    ax2.plot(0, 0, "go", label="x(0)")
    ax2.plot(1, 1, "rs", label="x(T) = (1, 1)")
    ax2.set_aspect("equal", adjustable="datalim")
    ax2.set_xlabel("$x_1$ (nondimensional, units of $r$)")
    ax2.set_ylabel("$x_2$ (nondimensional)")
    ax2.legend()
    ax2.set_title("(b) centre of the sphere")
    data = {"t": t, "z": num, "elastica_phi": elastica}
    return Reproduction(numbers=numbers, figures={"fig7": fig}, data=data, export=data)
