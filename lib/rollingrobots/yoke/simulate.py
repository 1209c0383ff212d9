"""Simulation of the yoke-pendulum robot with RKMK4 on SO(3) x R^n (the accurate integrator of the book).

State: R_S (rotation, updated by exponentials), and y = (theta_Y, theta_P, Omega_S (3, body frame),
theta_Y', theta_P', x, y, W) with W(t) = int (k_S |Omega_S|^2 + k_Y theta_Y'^2 + k_P theta_P'^2
- tau_Y theta_Y' - tau_P theta_P') dt, the energy dissipated minus the motors' work, so that
E(t) + W(t) is constant along exact solutions (the energy balance the tests check).

``equations`` chooses the accelerations: ``"paper"`` (default), the paper's (110) by matrix calculus
(:mod:`rollingrobots.yoke.euler_poincare`, its plain-Python generated backend: ~12x faster per call), or
``"lagrange-dalembert"``, the book's independent route (:mod:`rollingrobots.yoke.lagrange_dalembert`).
The two agree to 1e-15 at random states (tests/test_fiori_euler_poincare.py) and along whole runs.
"""

from __future__ import annotations

import numpy as np

from rollingrobots.liegroup import rkmk4
from rollingrobots.progress import progress as _bar
from rollingrobots.yoke import euler_poincare as EP
from rollingrobots.yoke import lagrange_dalembert as LD

__all__ = ["simulate", "derivation", "EQUATIONS"]

EQUATIONS = ("paper", "lagrange-dalembert")
E_Z = np.array([0.0, 0.0, 1.0])


def derivation(equations: str):
    """``(acc, energy)`` of one derivation: ``acc(p, R_S, theta_Y, theta_P, Omega_S, thd_Y, thd_P, k, tau)``
    -> dict of accelerations, ``energy(p, R_S, theta_Y, theta_P, Omega_S, thd_Y, thd_P)`` -> E."""
    if equations == "paper":
        return (lambda p, R, *a: EP.accelerations(p, R.T @ E_Z, *a),
                lambda p, R, *a: EP.energy(p, R.T @ E_Z, *a))
    if equations == "lagrange-dalembert":
        return LD.accelerations, LD.energy
    raise ValueError(f"equations = {equations!r}; valid: {', '.join(EQUATIONS)}")


def simulate(p, R0, theta_Y0, theta_P0, Omega_S0=(0.0, 0.0, 0.0), thd_Y0=0.0, thd_P0=0.0, *, T: float, n_steps: int,
             k=(0.0, 0.0, 0.0), tau=lambda t: (0.0, 0.0), xy0=(0.0, 0.0), equations: str = "paper") -> dict:
    """Integrate from the given state for time T in n_steps RKMK4 steps; ``tau(t)`` -> (tau_Y, tau_P).

    A piecewise-constant ``tau`` that lists its ``switch_times`` (:func:`~rollingrobots.yoke.simulations.torque_schedule`
    does) is integrated segment by segment, so that no step straddles a jump of the right-hand side
    (which would cost RKMK4 its order); each segment gets the step nearest to T / n_steps.
    """
    if not (np.isfinite(T) and T > 0):
        raise ValueError(f"T = {T!r} is out of range (valid range: T > 0)")
    if int(n_steps) != n_steps or n_steps < 1:
        raise ValueError(f"n_steps = {n_steps!r} is out of range (valid range: integer >= 1)")
    acc, energy = derivation(equations)
    h = T / n_steps
    cuts = sorted({0.0, float(T), *(float(c) for c in getattr(tau, "switch_times", ()) if 0.0 < c < T)})
    # switching times closer than rounding to a grid point are that grid point
    cuts = [c for i, c in enumerate(cuts) if i == 0 or c - cuts[i - 1] > 1e-9 * h]
    segment_tau = None
    # a long run shows its steps on stderr (silent unless stderr is a terminal); the step is
    # read off the time of the right-hand side's evaluations (rkmk4 takes no callback)
    bar = _bar(total=int(n_steps), desc="simulation (RKMK4)", unit="step")

    def f(t, R, y):
        if not bar.disable and (step := min(int(t / h + 1e-9), int(n_steps))) > bar.n:
            bar.update(step - bar.n)
        tY, tP, W, dY, dP = y[0], y[1], y[2:5], y[5], y[6]
        tq = segment_tau if segment_tau is not None else tuple(tau(t))
        a = acc(p, R, tY, tP, W, dY, dP, k, tq)
        w = R @ W
        out = k[0] * W @ W + k[1] * dY**2 + k[2] * dP**2 - tq[0] * dY - tq[1] * dP
        return w, np.r_[dY, dP, a["Omega_S_dot"], a["theta_Y_ddot"], a["theta_P_ddot"], p.r * w[1], -p.r * w[0], out]

    y0 = np.r_[theta_Y0, theta_P0, np.asarray(Omega_S0, float), thd_Y0, thd_P0, xy0, 0.0]
    if len(cuts) == 2:
        t, R, Y = rkmk4(f, (0.0, T), np.asarray(R0, float), y0, n_steps)
    else:
        ts, Rs, Ys = [np.zeros(1)], [np.asarray(R0, float)[None]], [y0[None]]
        for a, b in zip(cuts[:-1], cuts[1:]):
            segment_tau = tuple(tau(0.5 * (a + b)))          # constant on the segment
            ta, Ra, Ya = rkmk4(f, (a, b), Rs[-1][-1], Ys[-1][-1], max(1, round((b - a) / h)))
            ts.append(ta[1:])
            Rs.append(Ra[1:])
            Ys.append(Ya[1:])
        t, R, Y = np.concatenate(ts), np.concatenate(Rs), np.concatenate(Ys)
    bar.close()
    E = np.array([energy(p, R[i], Y[i, 0], Y[i, 1], Y[i, 2:5], Y[i, 5], Y[i, 6]) for i in range(len(t))])
    return {"t": t, "R_S": R, "theta_Y": Y[:, 0], "theta_P": Y[:, 1], "omega_S": Y[:, 2:5], "theta_Y_dot": Y[:, 5],
            "theta_P_dot": Y[:, 6], "q": np.column_stack([Y[:, 7:9], np.full(len(t), p.r)]), "energy": E,
            "dissipated_minus_work": Y[:, 9]}
