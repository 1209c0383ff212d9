"""Fiori Sec. 5 (seed 002): the integrators and the simulations.

Observed orders of convergence on a 1 s horizon of simulation 2 (smooth motion, no torques), against
RKMK4 at T = 1/1600 s: rule (111) is first order (observed order in [0.8, 1.2]), RKMK4 fourth order
([3.5, 4.5]); the shell attitude stays in SO(3) to 1e-12 with both.
"""

import numpy as np
import pytest

from rollingrobots.yoke import simulations as S
from rollingrobots.yoke.simulate import simulate


def _final(integrator, n, T=1.0):
    p, raw = S.load()
    cfg = raw["simulations"]["fiori-sim2"]
    fr = raw["friction"]
    k = (fr["k_S"], fr["k_Y"], fr["k_P"])
    tau = S.torque_schedule([])
    if integrator == "rkmk4":
        s = simulate(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], T=T, n_steps=n, k=k, tau=tau)
    else:
        s = S.rule_111(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], dt=T / n, n_steps=n, k=k, tau=tau)
    return np.r_[s["q"][-1][:2], s["theta_Y"][-1], s["omega_S"][-1]], s


@pytest.fixture(scope="module")
def reference():
    return _final("rkmk4", 1600)[0]


@pytest.mark.parametrize("integrator,low,high,steps", [("rule111", 0.8, 1.2, (100, 200, 400)),
                                                       ("rkmk4", 3.5, 4.5, (25, 50, 100))])
def test_observed_order(reference, integrator, low, high, steps):
    errs = [np.linalg.norm(_final(integrator, n)[0] - reference) for n in steps]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > low) & (orders < high)), (errs, orders)


def test_attitudes_stay_in_SO3():
    for integ in ("rkmk4", "rule111"):
        s = _final(integ, 200)[1]
        R = np.asarray(s["R_S"])
        assert np.max(np.abs(np.einsum("nij,nkj->nik", R, R) - np.eye(3))) < 1e-12


def test_export_has_the_documented_arrays(tmp_path):
    from rollingrobots import registry

    rep = registry.reproduce("fiori-sim2", fast=True)
    for key in ("t", "R_S", "R_Y", "R_P", "omega_S", "theta_Y", "theta_P", "theta_Y_dot", "theta_P_dot", "q", "params"):
        assert key in rep.export, key
    assert rep.export["R_S"].shape[1:] == (3, 3) and np.max(np.diff(rep.export["t"])) <= 0.01 + 1e-12
    assert set(rep.numbers) >= {"q_final", "max_abs_x", "max_abs_y", "theta_Y_final", "theta_P_final",
                                "max_energy_balance_residual", "integrator"}
    assert rep.numbers["integrator"] == "rkmk4"
    assert registry.reproduce("fiori-sim2", fast=True, rule111=1).numbers["integrator"] == "rule111"


def test_bad_requests_are_rejected():
    with pytest.raises(ValueError, match="integrator"):
        S.run("fiori-sim1", "euler")
    with pytest.raises(ValueError, match="unknown simulation"):
        S.run("fiori-sim9")
    with pytest.raises(ValueError, match="joint"):
        S.torque_schedule([{"joint": "shell", "from": 0, "to": 1, "value": 1}])


def test_rkmk4_keeps_its_order_across_torque_switches():
    """Simulation 3's piecewise-constant torques: stepping onto the switching times keeps the energy-balance
    residual fourth order (observed 3.8-3.9 over 500/1000/2000 steps in 10 s); straddling them does not
    (observed 2.0-2.9), which the second half checks so that the first cannot pass by accident."""
    p, raw = S.load()
    cfg, fr = raw["simulations"]["fiori-sim3"], raw["friction"]
    k = (fr["k_S"], fr["k_Y"], fr["k_P"])
    tau = S.torque_schedule(cfg["torques"])
    assert tau.switch_times == (0.0, 0.8, 1.6, 1.8, 2.5, 3.0, 3.4, 4.5)

    def residual(n, t):
        s = simulate(p, np.eye(3), 0.0, 0.0, T=10.0, n_steps=n, k=k, tau=t)
        return np.max(np.abs(s["energy"] - s["energy"][0] + s["dissipated_minus_work"]))

    on = [residual(n, tau) for n in (500, 1000, 2000)]
    straddling = [residual(n, lambda t: tau(t)) for n in (500, 1000, 2000)]
    assert np.all(np.log2(np.array(on[:-1]) / np.array(on[1:])) > 3.5), on
    assert np.all(np.log2(np.array(straddling[:-1]) / np.array(straddling[1:])) < 3.2), straddling
