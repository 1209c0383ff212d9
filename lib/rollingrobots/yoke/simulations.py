"""The simulations of Fiori Sec. 5.3 with two integrators: the paper's rule (111) and RKMK4.

Rule (111) is forward Euler on the velocities and the position and R <- R Exp(T Omega) on the
attitudes, every right-hand side taken at the old state (the paper lists the updates in sequence
without saying whether later lines use the new velocities; the book reads them as simultaneous).
RKMK4 (:mod:`rollingrobots.liegroup`) is the accurate method and the default. Both use the paper's
(110) (:mod:`rollingrobots.yoke.euler_poincare`) unless ``equations="lagrange-dalembert"`` asks for
the book's independent derivation (they agree to 1e-15).
"""

from __future__ import annotations

import json

import numpy as np

from rollingrobots import paths as rr_paths
from rollingrobots import so3
from rollingrobots.progress import progress as _bar
from rollingrobots.yoke.lagrangian import YokeParameters, rot_x, rot_y
from rollingrobots.yoke.simulate import derivation, simulate

__all__ = ["load", "torque_schedule", "run", "rule_111"]

INTEGRATORS = ("rkmk4", "rule111")


def load(name: str = "fiori_simulations.json"):
    raw = rr_paths.load_json(name)
    return YokeParameters(**raw["parameters"]), raw


def torque_schedule(pulses):
    """tau(t) = (tau_Y, tau_P) from a list of {"joint", "from", "to", "value"} (piecewise constant)."""
    for pl in pulses:
        if pl["joint"] not in ("yoke", "pendulum") or not pl["to"] > pl["from"]:
            raise ValueError(f"torque pulse {pl} must have joint 'yoke' or 'pendulum' and to > from")

    def tau(t):
        tY = sum(pl["value"] for pl in pulses if pl["joint"] == "yoke" and pl["from"] <= t < pl["to"])
        tP = sum(pl["value"] for pl in pulses if pl["joint"] == "pendulum" and pl["from"] <= t < pl["to"])
        return tY, tP
    # the integrator steps onto these (rollingrobots.yoke.simulate.simulate)
    tau.switch_times = tuple(sorted({float(pl[key]) for pl in pulses for key in ("from", "to")}))
    return tau


def rule_111(p, R0, theta_Y0, theta_P0, *, dt: float, n_steps: int, k, tau, record_energy: bool = True,
             equations: str = "paper") -> dict:
    """The paper's stepping rule (111), all updates from the old state (``record_energy=False``: skip E(t))."""
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r} is out of range (valid range: dt > 0)")
    if int(n_steps) != n_steps or n_steps < 1:
        raise ValueError(f"n_steps = {n_steps!r} is out of range (valid range: integer >= 1)")
    acc, energy = derivation(equations)
    R = np.asarray(R0, float)
    tY, tP, W, dY, dP = float(theta_Y0), float(theta_P0), np.zeros(3), 0.0, 0.0
    q = np.array([0.0, 0.0, p.r])
    work = 0.0
    out = {key: [] for key in ("R_S", "theta_Y", "theta_P", "omega_S", "theta_Y_dot", "theta_P_dot", "q", "energy",
                                "dissipated_minus_work")}
    for n in _bar(range(n_steps + 1), total=n_steps + 1, desc="simulation (rule 111)", unit="step"):
        t = n * dt
        for key, val in (("R_S", R), ("theta_Y", tY), ("theta_P", tP), ("omega_S", W), ("theta_Y_dot", dY),
                         ("theta_P_dot", dP), ("q", q),
                         ("energy", energy(p, R, tY, tP, W, dY, dP) if record_energy else np.nan),
                         ("dissipated_minus_work", work)):
            out[key].append(np.array(val, copy=True))
        if n == n_steps:
            break
        tq = tau(t)
        a = acc(p, R, tY, tP, W, dY, dP, k, tq)
        work += dt * (k[0] * W @ W + k[1] * dY**2 + k[2] * dP**2 - tq[0] * dY - tq[1] * dP)
        qdot = p.r * (R @ so3.hat(W) @ R.T) @ np.array([0.0, 0.0, 1.0])
        R, q = R @ so3.expm_so3(dt * W), q + dt * qdot
        tY, tP = tY + dt * dY, tP + dt * dP
        W, dY, dP = W + dt * a["Omega_S_dot"], dY + dt * a["theta_Y_ddot"], dP + dt * a["theta_P_ddot"]
    res = {key: np.array(v) for key, v in out.items()}
    res["t"] = dt * np.arange(n_steps + 1)
    return res


def run(sim_id: str, integrator: str = "rkmk4", *, fast: bool = False, p: YokeParameters | None = None) -> dict:
    """One simulation of Sec. 5.3 with the chosen integrator; adds R_Y, R_P and the energy-balance residual.

    ``p``: the robot (default: Sec. 5.2's parameters of the data file)."""
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator = {integrator!r}; valid: {', '.join(INTEGRATORS)}")
    p_paper, raw = load()
    p = p or p_paper
    sims = raw["simulations"]
    if sim_id not in sims:
        raise ValueError(f"unknown simulation {sim_id!r}; valid: {', '.join(sims)}")
    cfg = sims[sim_id]
    dt = raw["dt"]
    n = cfg["steps"] if not fast else min(cfg["steps"], 1000)
    fr = raw["friction"]
    k = (fr["k_S"], fr["k_Y"], fr["k_P"])
    tau = torque_schedule(cfg["torques"])
    if integrator == "rkmk4":
        s = simulate(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], T=n * dt, n_steps=n, k=k, tau=tau)
    else:
        s = rule_111(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], dt=dt, n_steps=n, k=k, tau=tau)
        s["q"] = np.asarray(s["q"])
    s["R_Y"] = np.stack([rot_x(a) for a in s["theta_Y"]])
    s["R_P"] = np.stack([rot_y(a) for a in s["theta_P"]])
    s["energy_balance_residual"] = s["energy"] - s["energy"][0] + s["dissipated_minus_work"]
    s["params"] = json.dumps({**{k: getattr(p, k) for k in YokeParameters.ORDER}, **raw["friction"], "dt": dt, **cfg,
                              "integrator": integrator})
    return s
