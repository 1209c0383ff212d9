"""The registry entry ``fiori-optimal``: the optimal rest-to-rest maneuver and its verification figures."""

from __future__ import annotations

import numpy as np

from rollingrobots.direct import mesh_richardson
from rollingrobots.registry import Reproduction
from rollingrobots.yoke import optimal as O
from rollingrobots.yoke import optimal_indirect as OI

__all__ = ["fiori_optimal", "DEFAULTS", "maneuver_figure", "verification_figure", "riccati_figure", "run",
           "motor_work"]

#: the book's task: a target that needs both joints, and the horizon (book/chapters/fiori_optimal.md)
DEFAULTS = {"target_x": 0.20, "target_y": 0.10, "T": 10.0, "pairing": "physical", "tau_max": 0.5}
#: least output points per collocation interval in the re-simulation (h = 0.005 s at 20 intervals per
#: second); the finer mesh's torques get half as many per (shorter) interval, the same step
RESIM_STEPS = 10
#: The shell's configuration in the state x of :mod:`rollingrobots.yoke.optimal` (its versor q and
#: its position x, y): the path :func:`rollingrobots.direct.richardson` compares between the two
#: meshes before it extrapolates their costs (measured 1.0e-4 apart on 200 / 400 intervals, 4.9e-4
#: on fast mode's 80 / 160; the pendulum's angles, 3.0e-3 and 1.5e-2 rad, would leave fast mode
#: no margin below the tolerance 2e-2)
SHELL_PATH = [0, 1, 2, 3, 11, 12]


def run(*, fast: bool = False, target_x=DEFAULTS["target_x"], target_y=DEFAULTS["target_y"], T=DEFAULTS["T"],
        pairing=DEFAULTS["pairing"], tau_max=DEFAULTS["tau_max"], **robot) -> dict:
    """The pipeline and every verification of one maneuver (what the chapter and the CLI show).

    ``robot``: the yoke model's parameters of Fiori Sec. 2.3 (``m_S, r, m_b, b, m_h, h, m_P, l, g``)
    overriding Sec. 5.2's values, as for ``fiori-sim1/2/3``; an unknown name or an invalid value
    raises ``ValueError`` naming it."""
    from rollingrobots import paths
    from rollingrobots.yoke.parameters import sec52_parameters

    raw = paths.load_json("fiori_simulations.json")
    fr = raw["friction"]
    man = O.Maneuver(target=(target_x, target_y), T=float(T), p=sec52_parameters(robot),
                     k=(fr["k_S"], fr["k_Y"], fr["k_P"]), pairing=pairing, tau_max=float(tau_max))
    n = O.intervals_for(man.T, fast)
    sols = O.pipeline(man, n)
    main, fine = sols["main"], sols["fine"]
    sim = O.resimulate(man, main, O.resimulation_steps(n, RESIM_STEPS))
    sim_fine = O.resimulate(man, fine, O.resimulation_steps(2 * n, RESIM_STEPS // 2))
    opt, opt_fine = O.optimality(man, main), O.optimality(man, fine)
    # Pontryagin on the Lie group: multiple shooting from IPOPT's costates; the direct
    # second-order check on both meshes (the transcription's reduced Hessian inertia)
    # (both assume the motor bound inactive: with it active, as for a short T, they are skipped)
    active = max(float(np.max(np.abs(s["u"]))) for s in (main, fine)) >= man.tau_max * (1 - 1e-6)
    shot = None if active else OI.shoot(man, main)
    ind = None if active else OI.confirm(man, shot)
    # the Jacobi half: the accessory problem's Riccati equation backward from the penalised end
    ric = None if active else OI.riccati_certificate(man, shot)
    rh, rh_fine = (None, None) if active else (OI.reduced_hessian_inertia(man, main),
                                               OI.reduced_hessian_inertia(man, fine))
    w = np.einsum("ij,j->i", sim["R_S"][-1], sim["omega_S"][-1])
    rich = mesh_richardson(main, fine, SHELL_PATH)       # null if the meshes found two extremals
    numbers = {
        "pairing": man.pairing, "target": list(man.target), "T": man.T,
        "cost": main["cost"], "cost_fine": fine["cost"], "cost_direct_cold": sols["cold"]["cost"],
        "cost_extrapolated": rich["extrapolated"], "meshes_same_extremal": rich["same_extremal"],
        "max_path_difference_meshes": rich["path_difference"],
        "q_final": sim["q"][-1].tolist(),
        # the joint angles at T (the pendulum hangs plumb in the rolled shell, not at zero)
        "final_joint_angles": [float(sim["theta_Y"][-1]), float(sim["theta_P"][-1])],
        "final_speed": float(man.p.r * np.hypot(w[0], w[1])),
        "max_abs_tau_Y": float(np.max(np.abs(main["u"][:, 0]))),
        "max_abs_tau_P": float(np.max(np.abs(main["u"][:, 1]))),
        "resimulation_error": O.resimulation_error(main, sim),
        "optimality_residual": opt["H_u_residual"],
        "solve_seconds": sols["solve_seconds"],
        # beyond the keys: the mesh and the same checks on the finer mesh
        "n_intervals": n, "iterations": main["iterations"] + sols["coarse"]["iterations"],
        "iterations_cold": sols["cold"]["iterations"],
        "resimulation_error_fine": O.resimulation_error(fine, sim_fine),
        "optimality_residual_fine": opt_fine["H_u_residual"],
        "optimality_max_residual": opt["H_u_max_residual"],
        "target_miss_resimulated": float(np.hypot(*(sim["q"][-1, :2] - np.asarray(man.target)))),
        "max_constraint_violation": main["max_violation"], "tau_max": man.tau_max,
        "motor_work": float(motor_work(man, main, sim)[-1]),
        "friction_loss": float(motor_work(man, main, sim)[-1] + sim["dissipated_minus_work"][-1]),
        "cost_indirect": None if active else ind["cost_indirect"],
        # beyond the interface: the shooting's checks, the Riccati test for each penalty and
        # the reduced Hessian's inertia (negative, zero, positive) on N and 2N intervals
        "indirect": ({"skipped": "the motor bound is active"} if active else
                     {k: ind[k] for k in ("shooting_residual", "newton_steps", "max_abs_tau",
                                          "hamiltonian", "hamiltonian_spread")}),
        "reduced_hessian_inertia": None if active else [rh["negative"], rh["zero"], rh["positive"]],
        "reduced_hessian_inertia_fine": (None if active else
                                         [rh_fine["negative"], rh_fine["zero"], rh_fine["positive"]]),
        "riccati": None if active else _riccati_numbers(ric),
        "second_order": None if active else _second_order(man, rh, rh_fine, ric),
    }
    return {"maneuver": man, "solutions": sols, "sim": sim, "optimality": opt, "numbers": numbers,
            "n_intervals": n, "riccati": ric}


def _riccati_numbers(ric) -> dict:
    """The JSON part of :func:`rollingrobots.yoke.optimal_indirect.riccati_certificate`: per
    penalty, bounded or the blow-up time, and the largest |K| over |K(T)|; the Lagrangian defects
    at t = 0 (largest over the bounded runs) and at T."""
    runs = ric["runs"]
    bounded = [r for r in runs if r["bounded"]]
    return {"penalties": [r["penalty"] for r in runs], "bounded": [r["bounded"] for r in runs],
            "blow_up_time": [r["blow_up_time"] for r in runs],
            "max_norm_over_end_norm": [r["max_norm_over_end_norm"] for r in runs],
            "lagrangian_defect": max((r["lagrangian_defect"] for r in bounded), default=None),
            "end_lagrangian_defect": ric["end_lagrangian_defect"], "certified": ric["certified"]}


#: How fiori-optimal's second-order verdict is reached: both halves of the certificate.
SECOND_ORDER_METHOD = ("Riccati equation of the accessory problem on SO(3) x R^9, backward from the "
                       "penalised end S + c C^T C (bounded on [0, T]: no focal time, index 0; "
                       "rollingrobots.riccati, blow-up at RICCATI_BLOWUP); reduced Hessian of the "
                       "trapezoidal transcription on N and 2N intervals")


def _second_order(man, rh, rh_fine, ric) -> dict:
    """The interface's ``second_order`` for the headline: Legendre from the canonical system's H_uu
    (constant, 2 I: the torques enter (110) linearly and the cost is quadratic in them); the Jacobi
    half from the Riccati test (a bounded solution for one penalty: no focal time in (0, T], index
    0; ``conjugate_times`` and ``morse_index`` are None when no penalty gives one, the test then
    deciding nothing); the reduced Hessian's negative eigenvalues on N intervals (reported only
    when 2N gives the same count).  ``local_minimum``: strict Legendre
    (:data:`rollingrobots.second_order.LEGENDRE_RTOL`), the Riccati certificate
    (:data:`rollingrobots.riccati.RICCATI_BLOWUP`), and both indices 0: they agree."""
    import casadi as ca

    from rollingrobots import second_order as so

    H_uu = OI.canonical_system(man)["H_uu"]
    args = [np.zeros(H_uu.size_in(i)) for i in range(H_uu.n_in())]
    args[0] = np.r_[1.0, np.zeros(args[0].size - 1)].reshape(args[0].shape)   # the unit quaternion
    lam = np.linalg.eigvalsh(np.asarray(ca.DM(H_uu(*args))))
    negative = rh["negative"] if rh["negative"] == rh_fine["negative"] else None
    certified = bool(ric["certified"])
    strict = float(lam[0]) > so.LEGENDRE_RTOL * float(np.max(np.abs(lam)))
    return {"method": SECOND_ORDER_METHOD, "legendre_min_eig": float(lam[0]),
            "conjugate_times": [] if certified else None, "morse_index": 0 if certified else None,
            "local_minimum": bool(strict and certified and negative == 0),
            "reduced_hessian_negative_eigenvalues": negative}


def riccati_figure(res: dict):
    """|K(t)| of the Riccati test for each penalty, on a log scale, with the blow-up bound."""
    from matplotlib.figure import Figure

    from rollingrobots.riccati import RICCATI_BLOWUP

    fig = Figure(figsize=(8.5, 3.6), layout="constrained")
    ax = fig.subplots()
    for k, r in enumerate(res["riccati"]["runs"]):
        end = r["norm"][0]
        what = (f"blows up at t = {r['blow_up_time']:.2f} s" if not r["bounded"]
                else "bounded on [0, T]")
        ax.semilogy(r["t"], r["norm"] / end, color=f"C{k}",
                    label=f"$c$ = {r['penalty']:g}: {what}")
    ax.axhline(RICCATI_BLOWUP, color="0.5", ls=":",
               label=rf"blow-up bound, $10^{{{np.log10(RICCATI_BLOWUP):.0f}}}$")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$|K(t)|_F\, /\, |K(T)|_F$")
    ax.set_title("Riccati test of the accessory problem, backward from the penalised end")
    ax.legend(fontsize=8, loc="center left")
    return fig


def motor_work(man, sol, sim):
    """int_0^t (tau_Y theta_Y' + tau_P theta_P') dt (physical J) along the re-simulation, by the trapezoidal
    rule on its grid (the re-simulation's own record is the friction loss minus this work)."""
    tau = O.torque_function(sol, man.forces_scale)(sim["t"])
    power = tau[0] * sim["theta_Y_dot"] + tau[1] * sim["theta_P_dot"]
    return np.r_[0.0, np.cumsum(0.5 * np.diff(sim["t"]) * (power[1:] + power[:-1]))]


def maneuver_figure(res: dict):
    """Path, torques, joint angles, energy balance of the re-simulated maneuver."""
    from matplotlib.figure import Figure

    man, main, sim = res["maneuver"], res["solutions"]["main"], res["sim"]
    fig = Figure(figsize=(11, 7), layout="constrained")
    (a1, a2), (a3, a4) = fig.subplots(2, 2)
    a1.plot(sim["q"][:, 0], sim["q"][:, 1], "C0", label="adaptive RKMK re-simulation")
    a1.plot(main["x"][::4, 11], main["x"][::4, 12], "k.", ms=3, label="collocation nodes (every 4th)")
    a1.plot(*man.target, "rx", ms=10, label=f"target ({man.target[0]:g}, {man.target[1]:g}) m")
    a1.plot(0, 0, "ko", mfc="none")
    a1.set_xlabel("x [m]")
    a1.set_ylabel("y [m]")
    a1.set_title("(a) path of the contact point")
    a1.axis("equal")
    a1.legend(fontsize=8)
    unit = "N m" if man.pairing == "physical" else "paper's units"
    a2.plot(main["t"], main["u"][:, 0], label=r"$\tau_Y$ (yoke)")
    a2.plot(main["t"], main["u"][:, 1], label=r"$\tau_P$ (pendulum)")
    a2.set_xlabel("t [s]")
    a2.set_ylabel(f"torque [{unit}]")
    a2.set_title("(b) motor torques")
    a2.legend(fontsize=8)
    a3.plot(sim["t"], sim["theta_Y"], label=r"$\theta_Y$")
    a3.plot(sim["t"], sim["theta_P"], label=r"$\theta_P$")
    a3.set_xlabel("t [s]")
    a3.set_ylabel("angle [rad]")
    a3.set_title("(c) yoke and pendulum angles")
    a3.legend(fontsize=8)
    E = sim["energy"] - sim["energy"][0]
    work = motor_work(man, main, sim)
    a4.plot(sim["t"], E, label=r"$E(t) - E(0)$ (kinetic + potential)")
    a4.plot(sim["t"], work, "--", label="work of the motors")
    a4.plot(sim["t"], work + sim["dissipated_minus_work"], ":", label="lost to friction")
    a4.set_xlabel("t [s]")
    a4.set_ylabel("energy [J]")
    a4.set_title("(d) energy: the motors' work minus the friction loss")
    a4.legend(fontsize=8)
    return fig


def verification_figure(res: dict):
    """H_u along the solution on the two meshes, and the re-simulation's distance from the nodes."""
    from matplotlib.figure import Figure

    man, sols, opt = res["maneuver"], res["solutions"], res["optimality"]
    fine_opt = O.optimality(man, sols["fine"])
    fig = Figure(figsize=(11, 3.8), layout="constrained")
    a1, a2 = fig.subplots(1, 2)
    for o, sol, lab in ((opt, sols["main"], "N"), (fine_opt, sols["fine"], "2N")):
        scale = np.max(2 * np.abs(sol["u"]))
        a1.semilogy(o["t_mid"], np.max(np.abs(o["H_u"]), axis=1) / scale + 1e-18,
                    label=f"{lab} = {len(sol['t']) - 1} intervals")
    a1.set_xlabel("t [s]")
    a1.set_ylabel(r"$|H_u| / \max|L_u|$")
    a1.set_title(r"(a) Pontryagin's $H_u$ at the interval midpoints")
    a1.legend(fontsize=8)
    sim, main = res["sim"], sols["main"]
    q = np.column_stack([np.interp(main["t"], sim["t"], sim["q"][:, i]) for i in range(2)])
    a2.semilogy(main["t"], np.linalg.norm(q - main["x"][:, 11:13], axis=1) + 1e-18)
    a2.set_xlabel("t [s]")
    a2.set_ylabel("distance [m]")
    a2.set_title("(b) adaptive RKMK re-simulation minus collocated centre")
    return fig


def fiori_optimal(*, fast: bool = False, **settings) -> Reproduction:
    """``fiori-optimal``: the minimum-effort rest-to-rest maneuver (the book's addition to Sec. 5)."""
    res = run(fast=fast, **settings)
    man = res["maneuver"]
    export = O.export_arrays(man, res["solutions"]["main"], res["sim"],
                             {"target_x": man.target[0], "target_y": man.target[1], "T": man.T, "tau_max": man.tau_max,
                              "n_intervals": res["n_intervals"]})
    return Reproduction(numbers=res["numbers"],
                        figures={"fiori-optimal": maneuver_figure(res),
                                 "fiori-optimal-verification": verification_figure(res),
                                 **({} if res["riccati"] is None else
                                    {"fiori-optimal-riccati": riccati_figure(res)})},
                        data={k: v for k, v in export.items() if k != "params"}, export=export)
