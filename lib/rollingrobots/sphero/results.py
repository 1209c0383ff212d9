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
    ax1.set_xlabel("$t$")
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
    ax2.set_xlabel("$x_1$")
    ax2.set_ylabel("$x_2$")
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
