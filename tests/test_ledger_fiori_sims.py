"""Ledger checks for Fiori (seed 002), Sec. 5.3: what the captions of Figs. 3 and 5 and the text of
Secs. 5.3.1-5.3.2 claim about the inclinations, on the book's simulations (data/fiori_simulations.json:
Sec. 5.2's parameters, T = 0.01 s).

Shares code with the library: the runs are ``rollingrobots.yoke.simulate`` (RKMK4 with the paper's route
(110), which tests/test_ledger_fiori_eom.py checks against the Lagrange-d'Alembert equations). The
inclinations are computed here from the attitudes: the pendulum shaft's angle to -e_z in the inertial frame
(R_S R_Y R_P (-e_z)), the yoke frame's angle to the horizon (of its y axis R_S R_Y e_y). Horizons are cut to
10 s (Sec. 5.3.1: 100 s) and 30 s (Sec. 5.3.2: 50 s) to keep the test fast; the claims concern the decay,
which is visible there. Bounds: "stays still" is exact (the initial states keep the motion planar, so the
other joint's angle is exactly 0); "comes to rest" is a decay of the inclination's envelope (observed: the
shaft from 0.785 rad to 5e-4 rad within 9 s; the yoke's envelope halves about every 9 s).
"""

import functools

import numpy as np
import pytest


def _run(sim_id, T):
    from rollingrobots.yoke import simulations as S
    from rollingrobots.yoke.simulate import simulate

    p, raw = S.load()
    fr, cfg = raw["friction"], raw["simulations"][sim_id]
    s = simulate(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], T=T, n_steps=int(round(T / raw["dt"])),
                 k=(fr["k_S"], fr["k_Y"], fr["k_P"]), tau=S.torque_schedule(cfg["torques"]))
    c, si = np.cos, np.sin
    RY = np.array([[[1, 0, 0], [0, c(a), -si(a)], [0, si(a), c(a)]] for a in s["theta_Y"]])
    RP = np.array([[[c(b), 0, si(b)], [0, 1, 0], [-si(b), 0, c(b)]] for b in s["theta_P"]])
    shaft = np.einsum("nij,njk,nkl,l->ni", s["R_S"], RY, RP, [0, 0, -1.0])
    yoke_y = np.einsum("nij,njk,k->ni", s["R_S"], RY, [0, 1.0, 0])
    return s, np.arccos(np.clip(-shaft[:, 2], -1, 1)), np.arcsin(np.clip(yoke_y[:, 2], -1, 1))


@pytest.mark.ledger("fiori", "Fig. 2", "Fig. 3")
def test_fig_3_sim1_yoke_still_pendulum_comes_to_rest():
    """Fig. 3 / Sec. 5.3.1: the yoke stays still (theta_Y = 0 exactly, no motion along y), the pendulum shaft,
    tilted pi/4 from -e_z, swings and comes to rest vertical (absolute inclination below 1e-3 rad after 9 s),
    while the robot rolls along x."""
    s, incl_P, _ = _run("fiori-sim1", 10.0)
    t = s["t"]
    assert np.max(np.abs(s["theta_Y"])) == 0.0 and np.max(np.abs(s["q"][:, 1])) == 0.0
    assert incl_P[0] == pytest.approx(np.pi / 4)
    assert np.max(incl_P[t >= 9.0]) < 1e-3
    assert np.max(np.abs(s["q"][:, 0])) > 5e-3


@pytest.mark.ledger("fiori", "Fig. 4", "Fig. 5")
def test_fig_5_sim2_pendulum_still_yoke_decays_to_horizontal():
    """Fig. 5 / Sec. 5.3.2: the pendulum stays still in its own frame (theta_P = 0 exactly, no motion along x);
    the yoke frame, tilted pi/4 from the horizon, swings back and forth with a decaying envelope (each 10 s
    window's maximum below 0.6 times the previous one), while the robot rolls along y."""
    s, _, incl_Y = _run("fiori-sim2", 30.0)
    t = s["t"]
    assert np.max(np.abs(s["theta_P"])) == 0.0 and np.max(np.abs(s["q"][:, 0])) == 0.0
    assert abs(incl_Y[0]) == pytest.approx(np.pi / 4)
    env = [np.max(np.abs(incl_Y[(t >= a) & (t < a + 10)])) for a in (0.0, 10.0, 20.0)]
    assert env[1] < 0.6 * env[0] and env[2] < 0.6 * env[1], env
    signs = np.sign(incl_Y[np.abs(incl_Y) > 1e-3])
    assert np.count_nonzero(np.diff(signs)) >= 2                 # back and forth, not a creep
    assert np.max(np.abs(s["q"][:, 1])) > 5e-3


# --- Sec. 5.3.3, Figs. 6-7 (issue 10 item 5: the two rows that were 'not checked') -------------------------


@functools.lru_cache(maxsize=None)
def _sim3(integrator, pairing):
    """Simulation 3 over the paper's whole 100 s (10,000 steps of 0.01 s; ~2 s of CPU each) under one reading
    of (85) (``pairing``: the torques and friction as physical couples, or doubled by the trace pairing,
    errata-fiori-85-pairing) with the adaptive RKMK or the paper's own rule (111) at its step; the absolute
    inclinations are computed here from the attitudes as above.  Shares the library's simulators (on (110))
    and its torque schedule with ``fiori-sim3``."""
    from rollingrobots.yoke import simulations as S

    r = S.run("fiori-sim3", integrator, fast=False, pairing=pairing)
    shaft = np.einsum("nij,njk,nkl,l->ni", r["R_S"], r["R_Y"], r["R_P"], [0, 0, -1.0])
    yoke_y = np.einsum("nij,njk,k->ni", r["R_S"], r["R_Y"], [0, 1.0, 0])
    return r, np.arccos(np.clip(-shaft[:, 2], -1, 1)), np.arcsin(np.clip(yoke_y[:, 2], -1, 1))


@pytest.mark.parametrize("integrator, pairing", [("rkmk-adaptive", "physical"), ("rkmk-adaptive", "trace"),
                                                 ("rule111", "physical")], ids=["physical", "trace", "rule111"])
@pytest.mark.ledger("fiori", "Fig. 6")
def test_fig_6_sim3_first_pulse_rolls_straight_along_y_then_one_sided_along_x(integrator, pairing):
    """Fig. 6 / Sec. 5.3.3.  (i) "From t = 0 to t = 0.8 s the motor connected to the yoke exerts a constant
    torque [...] the robot is supposed to roll along a straight path parallel to the y axis": until the
    first pendulum pulse (t = 1.6 s) x = 0 exactly (the yoke torque keeps the motion planar) while y grows
    by more than 5 mm (observed 8.2 mm physical and with rule (111), 15.4 mm trace).  (ii) The "T-shaped" trajectory: the
    sideways run after the pendulum pulses goes one way only, an "L": x reaches below -5 cm (observed
    -10.4 cm under both readings, -10.5 cm with rule (111)) while it never exceeds +1 cm (observed +2.7 mm,
    +4.9 mm trace), so no bar
    extends on both sides of the stem (errata-fiori-fig6)."""
    r, _, _ = _sim3(integrator, pairing)
    t, q = r["t"], r["q"]
    first = t < 1.6
    assert np.max(np.abs(q[first, 0])) == 0.0
    assert q[first, 1].max() > 5e-3
    assert q[:, 0].min() < -5e-2
    assert q[:, 0].max() < 1e-2


@pytest.mark.parametrize("pairing", ["physical", "trace"])
@pytest.mark.ledger("fiori", "Fig. 7")
def test_fig_7_sim3_swinging_dies_out_within_the_100_s_and_moves_the_robot(pairing):
    """Fig. 7 / Sec. 5.3.3: "The chosen overall time-frame of 100 s is sufficient to observe the whole
    dynamics. The net effect of the complex swinging motion of the yoke and of the pendulum along orthogonal
    axes is to cause locomotion".  Both inclinations swing (above 0.05 rad in the first 10 s: observed
    0.088 and 0.086 rad physical, 0.16 trace) and have died out by the last 10 s (below 1e-3 of their first
    10 s' maximum: observed 2.5e-4 physical, 6e-7 trace); the robot has moved more than 5 cm (observed
    11 cm) and moves less than 1 mm in the last 10 s (observed 0.26 mm physical, 2e-3 mm trace).  (On the
    adaptive RKMK: rule (111) at the paper's step leaves 6e-4 rad of swing after 100 s.)"""
    r, incl_P, incl_Y = _sim3("rkmk-adaptive", pairing)
    t, q = r["t"], r["q"]
    start, end = t < 10.0, t >= 90.0
    for incl in (incl_P, incl_Y):
        swing = np.max(np.abs(incl[start]))
        assert swing > 0.05
        assert np.max(np.abs(incl[end])) < 1e-3 * swing
    assert np.hypot(*q[-1, :2]) > 5e-2
    assert np.hypot(*(q[-1, :2] - q[np.argmax(end), :2])) < 1e-3
