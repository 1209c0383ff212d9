"""The simulations of Fiori Sec. 5.3 with the paper's rule (111) and the book's accurate integrators.

Rule (111) is forward Euler on the velocities and the position and R <- R Exp(T Omega) on the
attitudes, every right-hand side taken at the old state (the paper lists the updates in sequence
without saying whether later lines use the new velocities; the book reads them as simultaneous).
The accurate method and the default is the adaptive RKMK 8(5, 3) (``"rkmk-adaptive"``,
:mod:`rollingrobots.liegroup_adaptive`, at rtol 1e-10, atol 1e-12); fixed-step RKMK4 (``"rkmk4"``,
:mod:`rollingrobots.liegroup`) is kept for the integrators chapter. All use the paper's (110)
(:mod:`rollingrobots.yoke.euler_poincare`) unless ``equations="lagrange-dalembert"`` asks for the
book's independent derivation (they agree to 1e-15).  ``pairing`` is the reading of the torques
(:mod:`rollingrobots.yoke.simulate`: ``"physical"`` or ``"trace"``, which doubles every friction
coefficient and motor torque).
"""

from __future__ import annotations

import json

import numpy as np

from rollingrobots import paths as rr_paths
from rollingrobots import so3
from rollingrobots.progress import progress as _bar
from rollingrobots.yoke.lagrangian import YokeParameters, rot_x, rot_y
from rollingrobots.yoke.simulate import E_Z, PAIRINGS, derivation, effective_forces, simulate

__all__ = ["load", "torque_schedule", "run", "rule_111", "rest_positions", "rest_position_closed_form"]

INTEGRATORS = ("rkmk-adaptive", "rkmk4", "rule111")
#: the tolerances of the book's accurate simulations (max |q error| ~1e-11 m against DOP853 at 1e-12)
RTOL, ATOL = 1e-10, 1e-12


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
             equations: str = "paper", pairing: str = "physical") -> dict:
    """The paper's stepping rule (111), all updates from the old state (``record_energy=False``: skip E(t));
    ``pairing`` as in :func:`rollingrobots.yoke.simulate.simulate`."""
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt = {dt!r} is out of range (valid range: dt > 0)")
    if int(n_steps) != n_steps or n_steps < 1:
        raise ValueError(f"n_steps = {n_steps!r} is out of range (valid range: integer >= 1)")
    acc, energy = derivation(equations)
    k, _ = effective_forces(k, (0.0, 0.0), pairing)
    c = effective_forces((0.0, 0.0, 0.0), (1.0, 1.0), pairing)[1][0]
    R = np.array(R0, float)                 # a copy: the output holds it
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
            out[key].append(val)         # every value is a new object each step: no copy needed
        if n == n_steps:
            break
        tq = tuple(c * x for x in tau(t))
        a = acc(p, R, tY, tP, W, dY, dP, k, tq)
        work += dt * (k[0] * W @ W + k[1] * dY**2 + k[2] * dP**2 - tq[0] * dY - tq[1] * dP)
        w0, w1, w2 = W.tolist()
        hatW = np.array([[0.0, -w2, w1], [w2, 0.0, -w0], [-w1, w0, 0.0]])      # so3.hat(W), unchecked
        qdot = p.r * (R @ hatW @ R.T) @ E_Z
        # Rodrigues on floats (so3.expm_so3_one: expm_so3's formula, ~30 us less a step)
        R, q = R @ np.array(so3.expm_so3_one(dt * w0, dt * w1, dt * w2)), q + dt * qdot
        tY, tP = tY + dt * dY, tP + dt * dP
        W, dY, dP = W + dt * a["Omega_S_dot"], dY + dt * a["theta_Y_ddot"], dP + dt * a["theta_P_ddot"]
    res = {key: np.array(v) for key, v in out.items()}
    res["t"] = dt * np.arange(n_steps + 1)
    return res


def run(sim_id: str, integrator: str = "rkmk-adaptive", *, fast: bool = False, p: YokeParameters | None = None,
        pairing: str = "physical") -> dict:
    """One simulation of Sec. 5.3 with the chosen integrator; adds R_Y, R_P and the energy-balance residual.

    ``p``: the robot (default: Sec. 5.2's parameters of the data file); ``pairing``: the reading of (85)."""
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator = {integrator!r}; valid: {', '.join(INTEGRATORS)}")
    if pairing not in PAIRINGS:
        raise ValueError(f"pairing = {pairing!r} is out of range (valid: {', '.join(PAIRINGS)})")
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
    if integrator == "rule111":
        s = rule_111(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], dt=dt, n_steps=n, k=k, tau=tau, pairing=pairing)
        s["q"] = np.asarray(s["q"])
    else:
        method = "adaptive" if integrator == "rkmk-adaptive" else "rkmk4"
        s = simulate(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], T=n * dt, n_steps=n, k=k, tau=tau,
                     pairing=pairing, method=method, rtol=RTOL, atol=ATOL)
    s["R_Y"] = np.stack([rot_x(a) for a in s["theta_Y"]])
    s["R_P"] = np.stack([rot_y(a) for a in s["theta_P"]])
    s["energy_balance_residual"] = s["energy"] - s["energy"][0] + s["dissipated_minus_work"]
    s["params"] = json.dumps({**{k: getattr(p, k) for k in YokeParameters.ORDER}, **raw["friction"], "dt": dt, **cfg,
                              "integrator": integrator, "pairing": pairing})
    return s


def rest_position_closed_form(p, k, theta_Y0: float, theta_P0: float) -> tuple[float, float]:
    """Where the planar runs of Sec. 5.3.1-5.3.2 come to rest, (x_inf, y_inf), from the shell angle's momentum.

    Planar motion about the shell's y axis (simulation 1): the shell angle phi (x = r phi) is cyclic when the
    pendulum is described by its absolute angle psi = phi + theta_P, and the friction forces in (phi, psi)
    are Q_phi = -k_S phi' + k_P theta_P', so that p_phi + (k_S + k_P) phi - k_P psi is constant; at rest
    at both ends (p_phi = 0, psi from theta_P(0) to 0): x_inf = -r theta_P(0) k_P / (k_S + k_P).  The
    same about the x axis (simulation 2, y = -r phi, the yoke's absolute angle): y_inf = r theta_Y(0)
    k_Y / (k_S + k_Y).  Scaling every k by the same factor (the trace reading) leaves both unchanged.

    >>> from rollingrobots.yoke.lagrangian import YokeParameters
    >>> p = YokeParameters(m_S=2, r=0.3, m_b=2, b=0.2, m_h=5, h=0.5, m_P=1, l=0.2)
    >>> rest = rest_position_closed_form(p, (0.08, 0.02, 0.05), 0.0, np.pi / 4)
    >>> [round(v, 6) for v in rest]
    [-0.090623, 0.0]
    """
    kS, kY, kP = map(float, k)
    return -p.r * theta_P0 * kP / (kS + kP), p.r * theta_Y0 * kY / (kS + kY)


def rest_positions(T: float = 300.0, *, p: YokeParameters | None = None, n_out: int = 300) -> dict:
    """Simulations 1 and 2 run to rest (``T`` s, adaptive RKMK) under both readings of (85), against the closed
    forms of :func:`rest_position_closed_form`: ``{pairing: {"x_inf": ..., "y_inf": ..., "speed_end": ...}}``
    and ``"closed_form": (x_inf, y_inf)``."""
    p_paper, raw = load()
    p = p or p_paper
    fr = raw["friction"]
    k = (fr["k_S"], fr["k_Y"], fr["k_P"])
    sims = raw["simulations"]
    c1, c2 = sims["fiori-sim1"], sims["fiori-sim2"]
    out = {"closed_form": (rest_position_closed_form(p, k, c1["theta_Y0"], c1["theta_P0"])[0],
                           rest_position_closed_form(p, k, c2["theta_Y0"], c2["theta_P0"])[1]), "T": T}
    for pairing in PAIRINGS:
        runs = [simulate(p, np.eye(3), c["theta_Y0"], c["theta_P0"], T=T, n_steps=n_out, k=k, tau=torque_schedule([]),
                         pairing=pairing, method="adaptive", rtol=RTOL, atol=ATOL) for c in (c1, c2)]
        speed = max(float(np.linalg.norm(np.r_[s["omega_S"][-1], s["theta_Y_dot"][-1], s["theta_P_dot"][-1]]))
                    for s in runs)
        out[pairing] = {"x_inf": float(runs[0]["q"][-1, 0]), "y_inf": float(runs[1]["q"][-1, 1]), "speed_end": speed,
                        "y_sim1": float(np.max(np.abs(runs[0]["q"][:, 1]))),
                        "x_sim2": float(np.max(np.abs(runs[1]["q"][:, 0])))}
    return out
