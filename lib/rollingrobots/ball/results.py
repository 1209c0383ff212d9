"""Registry entries of Putkaradze & Rogers (called by the CLI, the chapters and the tests)."""

from __future__ import annotations

import numpy as np

from rollingrobots import so3
from rollingrobots.ball import dynamics
from rollingrobots.ball.parameters import BallParameters
from rollingrobots.registry import Reproduction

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
    a1.set_xlabel("$z_1$")
    a1.set_ylabel("$z_2$")
    a1.legend()
    a1.set_title("(a) path of the geometric centre")
    for i in range(p.n):
        a2.plot(sim["t"], sim["theta"][:, i], label=rf"$\theta_{i + 1}$")
    a2.set_xlabel("$t$")
    a2.set_title(r"(b) prescribed mass motions $\theta_i(t)$")
    a2.legend()
    for k in range(3):
        a3.plot(sim["t"], sim["Omega"][:, k], label=rf"$\Omega_{k + 1}$")
    a3.set_xlabel("$t$")
    a3.set_title(r"(c) body angular velocity $\Omega$")
    a3.legend()
    a4.plot(sim["t"], sim["normal_force"] / (p.M * p.g))
    a4.axhline(0, color="k", lw=0.5)
    a4.set_xlabel("$t$")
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
