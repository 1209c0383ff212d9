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
@pytest.mark.ledger("fiori", "(111)", ids="rule111-0.8-1.2-steps0")
def test_observed_order(reference, integrator, low, high, steps):
    errs = [np.linalg.norm(_final(integrator, n)[0] - reference) for n in steps]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((orders > low) & (orders < high)), (errs, orders)


@pytest.mark.ledger("fiori", "(111)")
def test_attitudes_stay_in_SO3():
    for integ in ("rkmk4", "rule111"):
        s = _final(integ, 200)[1]
        R = np.asarray(s["R_S"])
        assert np.max(np.abs(np.einsum("nij,nkj->nik", R, R) - np.eye(3))) < 1e-12


def test_run_gives_the_joint_rotations_by_hand():
    # the yoke's and the pendulum's attitudes that run() adds are the rotations about the x and the
    # y axis by their joint angles (Sec. 2 of the paper), written out here by hand
    s = S.run("fiori-sim3", "rule111", fast=True)
    tY, tP = np.asarray(s["theta_Y"]), np.asarray(s["theta_P"])
    assert np.ptp(tY) > 1e-3 and np.ptp(tP) > 1e-3          # both joints moved
    c, d = np.cos(tY), np.sin(tY)
    one, zero = np.ones_like(tY), np.zeros_like(tY)
    RY = np.stack([np.stack([one, zero, zero], -1), np.stack([zero, c, -d], -1),
                   np.stack([zero, d, c], -1)], -2)
    c, d = np.cos(tP), np.sin(tP)
    RP = np.stack([np.stack([c, zero, d], -1), np.stack([zero, one, zero], -1),
                   np.stack([-d, zero, c], -1)], -2)
    np.testing.assert_allclose(np.asarray(s["R_Y"]), RY, rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.asarray(s["R_P"]), RP, rtol=0, atol=1e-15)


def test_run_reports_the_energy_balance_from_the_initial_energy():
    """run()'s energy-balance residual E(t) - E(0) + (dissipated - work)(t) stays at the adaptive
    integrator's tolerance (measured 2.4e-11) over simulation 1, whose energy moves by 0.29 J in all and by
    4.4e-5 J in its first step: a balance taken from any other reference energy is off by at least that
    (mutation testing, issue 10 item 7: the residual from E at the first step went unseen)."""
    s = S.run("fiori-sim1", "rkmk-adaptive", fast=True)
    E, res = np.asarray(s["energy"]), np.asarray(s["energy_balance_residual"])
    assert np.ptp(E) > 0.1 and abs(E[1] - E[0]) > 1e-5          # the energy moved, from the first step on
    assert np.max(np.abs(res)) < 1e-9, np.max(np.abs(res))


def test_every_integrator_of_run_applies_the_torques():
    """Simulation 3 starts at rest and moves only by its torques (the yoke's from t = 0 to 0.8 s): with each
    of run()'s integrators (fast mode: 1000 steps of 10 ms) the yoke turns by 0.138 rad in all, and the
    three agree, RKMK4 with the adaptive RKMK to its fourth-order error (measured 2.5e-9 rad) and rule
    (111) to its first-order error (measured 8.5e-3 rad, 6 % of the motion); so does rule (111)'s record
    of the energy dissipated minus the motors' work (measured 2.2e-3 J off, where the yoke's motor alone
    does 4.3e-3 J in its first 0.8 s) (mutation testing, issue 10 item 7: the RKMK integrators' runs
    without the torques, and rule (111) counting the yoke motor's work with the wrong sign, went unseen;
    the torque tests called simulate directly)."""
    runs = {integ: S.run("fiori-sim3", integ, fast=True) for integ in S.INTEGRATORS}
    ref = np.asarray(runs["rkmk-adaptive"]["theta_Y"])
    assert np.ptp(ref) > 0.1
    assert np.max(np.abs(np.asarray(runs["rkmk4"]["theta_Y"]) - ref)) < 1e-7
    assert np.max(np.abs(np.asarray(runs["rule111"]["theta_Y"]) - ref)) < 0.1 * np.ptp(ref)
    t = np.asarray(runs["rkmk-adaptive"]["t"])
    motor_work = 0.05 * (ref[np.searchsorted(t, 0.8)] - ref[0])          # tau_Y = 0.05 N m on [0, 0.8]
    D = {integ: np.asarray(r["dissipated_minus_work"]) for integ, r in runs.items()}
    assert motor_work > 4e-3
    assert np.max(np.abs(D["rule111"] - D["rkmk-adaptive"])) < 0.75 * motor_work


def test_export_has_the_documented_arrays(tmp_path):
    from rollingrobots import catalogue

    rep = catalogue.reproduce("fiori-sim2", fast=True)
    for key in ("t", "R_S", "R_Y", "R_P", "omega_S", "theta_Y", "theta_P", "theta_Y_dot", "theta_P_dot", "q", "params"):
        assert key in rep.export, key
    assert rep.export["R_S"].shape[1:] == (3, 3) and np.max(np.diff(rep.export["t"])) <= 0.01 + 1e-12
    assert set(rep.numbers) >= {"q_final", "max_abs_x", "max_abs_y", "theta_Y_final", "theta_P_final",
                                "max_energy_balance_residual", "integrator"}
    assert rep.numbers["integrator"] == "rkmk-adaptive"
    assert catalogue.reproduce("fiori-sim2", fast=True, rule111=1).numbers["integrator"] == "rule111"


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


# --- issue 14: the two readings of (85), the adaptive RKMK ------------------------------------------


def _sec52():
    p, raw = S.load()
    fr = raw["friction"]
    return p, raw, (fr["k_S"], fr["k_Y"], fr["k_P"])


@pytest.mark.ledger("fiori", "(85)")
def test_pairings_differ_exactly_by_the_documented_factor(rng):
    """The trace reading is the physical one with every k and torque doubled (PAIRING_FACTOR["trace"] = 2),
    bit for bit at random states; and it is what the independent Lagrange-d'Alembert equations give with
    the doubled physical couples (to 1e-12), while the undoubled ones differ by O(1)."""
    from rollingrobots import so3
    from rollingrobots.yoke import lagrange_dalembert as LD
    from rollingrobots.yoke.simulate import PAIRING_FACTOR, right_hand_side

    assert PAIRING_FACTOR == {"physical": 1.0, "trace": 2.0}
    p, _, k = _sec52()
    tq = (0.05, -0.03)
    trace = right_hand_side(p, k=k, tau=lambda t: tq, pairing="trace")
    doubled = right_hand_side(p, k=tuple(2 * x for x in k), tau=lambda t: (2 * tq[0], 2 * tq[1]))
    plain = right_hand_side(p, k=k, tau=lambda t: tq)
    for _ in range(10):
        R = so3.expm_so3(rng.normal(size=3))
        y = np.r_[rng.normal(size=7), 0.0, 0.0, 0.0]
        (w1, v1), (w2, v2), (_, v3) = trace(0.0, R, y), doubled(0.0, R, y), plain(0.0, R, y)
        assert np.array_equal(w1, w2) and np.array_equal(v1, v2)
        a = LD.accelerations(p, R, y[0], y[1], y[2:5], y[5], y[6], tuple(2 * x for x in k), (2 * tq[0], 2 * tq[1]))
        ld = np.r_[a["Omega_S_dot"], a["theta_Y_ddot"], a["theta_P_ddot"]]
        assert np.max(np.abs(v1[2:7] - ld)) < 1e-12 * max(1.0, np.max(np.abs(ld)))
        assert np.max(np.abs(v3[2:7] - v1[2:7])) > 1e-3


@pytest.mark.ledger("fiori", "(85)")
def test_rest_positions_match_their_closed_forms():
    """Simulations 1 and 2 run to rest (300 s): x_inf = -r theta_P(0) k_P/(k_S + k_P), y_inf = r theta_Y(0)
    k_Y/(k_S + k_Y) (the shell angle's momentum balance, by hand in rest_position_closed_form's docstring;
    the simulation knows nothing of it) under both readings (observed within 1e-9 m); the paths differ
    between the readings at 100 s (the trace reading settles faster), so the agreement is not a
    robot that never moved."""
    from rollingrobots.yoke.simulations import rest_positions

    p, _, k = _sec52()
    by_hand = (-p.r * (np.pi / 4) * k[2] / (k[0] + k[2]), p.r * (np.pi / 4) * k[1] / (k[0] + k[1]))
    rest = rest_positions(300.0, n_out=30)
    assert np.allclose(rest["closed_form"], by_hand, rtol=1e-14, atol=0)
    assert abs(by_hand[0]) > 0.05 and abs(by_hand[1]) > 0.02
    for pairing in ("physical", "trace"):
        assert abs(rest[pairing]["x_inf"] - by_hand[0]) < 1e-8, rest[pairing]
        assert abs(rest[pairing]["y_inf"] - by_hand[1]) < 1e-8, rest[pairing]
        assert rest[pairing]["speed_end"] < 1e-7
    early = {pr: S.run("fiori-sim1", fast=True, pairing=pr)["q"][-1, 0] for pr in ("physical", "trace")}
    assert abs(early["physical"] - early["trace"]) > 0.01


def test_rest_speed_is_the_speed_at_T_whatever_the_output_grid():
    """``speed_end`` is the robot's speed at the final time T.  At T = 1 s, long before rest, it is far from 0
    (so the rest bound of the test above can fail for a robot still moving) and the same for 10 and 13
    output samples (the integration steps onto T either way; the samples before T differ, and the yoke's
    pitch rate, which dominates simulation 1's speed then, changes by a third between them); at rest (60 s)
    it is smaller (mutation testing, issue 10 item 7: a rate read one sample before T went unseen)."""
    from rollingrobots.yoke.simulations import rest_positions

    a, b = rest_positions(1.0, n_out=10), rest_positions(1.0, n_out=13)
    for pairing in ("physical", "trace"):
        assert a[pairing]["speed_end"] > 0.1
        assert abs(a[pairing]["speed_end"] - b[pairing]["speed_end"]) < 1e-9 * a[pairing]["speed_end"]
    assert rest_positions(60.0, n_out=10)["trace"]["speed_end"] < a["trace"]["speed_end"] / 10


def test_adaptive_rkmk_against_dop853_on_simulation_3():
    """Piecewise-constant torques: the adaptive RKMK (rtol 1e-10) and SciPy's DOP853 on the vector form
    (rtol 1e-12), both stepping onto the switching times, agree in q to 1e-9 m over 6 s (they share the
    right-hand side, right_hand_side, not the integrator); every switching time is a step's end, and R_S
    stays on SO(3) to 1e-12 (the vector form's drift is what it is)."""
    from rollingrobots.yoke.simulate import simulate, simulate_dop853

    p, raw, k = _sec52()
    cfg = raw["simulations"]["fiori-sim3"]
    tau = S.torque_schedule(cfg["torques"])
    kw = dict(T=6.0, n_steps=600, k=k, tau=tau, record_energy=False)
    a = simulate(p, np.eye(3), 0.0, 0.0, method="adaptive", rtol=1e-10, atol=1e-12, **kw)
    d = simulate_dop853(p, np.eye(3), 0.0, 0.0, rtol=1e-12, atol=1e-14, **kw)
    assert np.max(np.abs(a["q"] - d["q"])) < 1e-9
    assert np.max(np.abs(a["q"][:, :2])) > 0.01
    assert set(tau.switch_times[1:]) <= set(a["stats"]["t_steps"].tolist())
    R = a["R_S"]
    assert np.max(np.abs(np.einsum("nij,nkj->nik", R, R) - np.eye(3))) < 1e-12


def test_the_progress_bar_shows_the_simulated_fraction_of_T(drawn_bars):
    """With a bar drawn (a terminal; forced here), simulate's bar stands at floor(t n_steps / T) whenever
    the right-hand side is evaluated at time t (the torque schedule, called once per evaluation, reads it),
    and ends at n_steps, for a horizon T != 1 (mutation testing, issue 10 item 7: the tests' stderr is no
    terminal, so no test had drawn the bar)."""
    from rollingrobots.yoke import simulate as sim

    bars, seen = drawn_bars(sim), []

    def tau(t):
        seen.append((t, bars[0].n))
        return (0.0, 0.0)

    p, raw, k = _sec52()
    cfg = raw["simulations"]["fiori-sim2"]
    T, n = 2.5, 20
    sim.simulate(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], T=T, n_steps=n, k=k, tau=tau, record_energy=False)
    t, shown = np.array(seen).T
    assert t.max() == pytest.approx(T) and len(t) >= 4 * n          # RKMK4: four stages a step
    np.testing.assert_array_equal(shown, np.minimum(np.floor(t * n / T + 1e-9), n))
    assert bars[0].n == n and "rkmk4" in bars[0].desc                  # the bar names the integrator


def test_the_equations_setting_reaches_every_segment(monkeypatch):
    """simulate(equations="lagrange-dalembert") integrates the book's independent equations on every segment
    between simulation 3's torque switches, never the default (110): each right-hand side asks the
    derivation for the chosen equations (the two agree to 1e-15, so only asking can tell) (mutation
    testing, issue 10 item 7: the segments of fixed-step RKMK4 dropped the setting unseen)."""
    from rollingrobots.yoke import simulate as sim

    asked, derivation = [], sim.derivation
    monkeypatch.setattr(sim, "derivation", lambda equations: (asked.append(equations), derivation(equations))[1])
    p, raw, k = _sec52()
    tau = S.torque_schedule(raw["simulations"]["fiori-sim3"]["torques"])
    for method in ("rkmk4", "adaptive"):
        asked.clear()
        s = sim.simulate(p, np.eye(3), 0.0, 0.0, T=2.0, n_steps=40, k=k, tau=tau, method=method,
                         equations="lagrange-dalembert")
        assert np.ptp(s["theta_Y"]) > 1e-3
        assert len(asked) >= 2 and set(asked) == {"lagrange-dalembert"}, (method, asked)


def test_dop853_without_a_torque_schedule_is_the_torque_free_run():
    """simulate_dop853's default torque (a plain function, zero, with no switching times) gives the run of
    the empty torque schedule, sample for sample (mutation testing, issue 10 item 7: the default torque
    was never used, and a plain function without ``switch_times`` was not tried)."""
    from rollingrobots.yoke.simulate import simulate_dop853

    p, raw, k = _sec52()
    cfg = raw["simulations"]["fiori-sim2"]
    kw = dict(T=0.5, n_steps=10, k=k, record_energy=False, rtol=1e-10, atol=1e-12)
    plain = simulate_dop853(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], **kw)
    sched = simulate_dop853(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], tau=S.torque_schedule([]), **kw)
    assert np.ptp(plain["theta_Y"]) > 0.1 and np.ptp(plain["q"][:, 1]) > 1e-3   # the yoke swung, the shell rolled
    for name in ("R_S", "theta_Y", "omega_S", "q"):
        np.testing.assert_array_equal(plain[name], sched[name])


def test_dop853_counts_the_evaluations_of_every_segment():
    """simulate_dop853's ``nfev`` is the number of right-hand-side evaluations over all segments between
    the switching times, counted here by the torque schedule, which every evaluation calls once
    (mutation testing, issue 10 item 7: a count of the last segment only went unseen)."""
    from rollingrobots.yoke.simulate import simulate_dop853

    p, _, k = _sec52()

    class Tau:
        switch_times = (0.0, 0.3, 0.7)
        calls = 0

        def __call__(self, t):
            self.calls += 1
            return (0.05, 0.0) if t < 0.3 else ((-0.05, 0.02) if t < 0.7 else (0.0, 0.0))

    tau = Tau()
    d = simulate_dop853(p, np.eye(3), 0.0, 0.0, T=1.0, n_steps=10, k=k, tau=tau, record_energy=False, rtol=1e-8,
                        atol=1e-10)
    assert d["nfev"] == tau.calls > 3 * 13        # three segments, each at least DOP853's 13 per step


def test_rule_111_records_the_energy_of_each_state():
    """Released at rest from theta_P = 0.3 (R_S = I, theta_Y = 0): the recorded E(0) is the pendulum's
    potential alone, U = m_P g e_z . R_P c_P = -m_P g l cos(0.3) / 2 (Lagrangian's U, its constant 0), and
    without friction or torques the first-order rule keeps E within 1e-3 over 0.2 s at dt = 1e-3
    (measured 6.6e-4) (mutation testing, issue 10 item 7: the energy record was never checked)."""
    p, _, _ = _sec52()
    out = S.rule_111(p, np.eye(3), 0.0, 0.3, dt=1e-3, n_steps=200, k=(0.0, 0.0, 0.0), tau=lambda t: (0.0, 0.0))
    E = out["energy"]
    assert E[0] == pytest.approx(-p.m_P * p.g * p.l * np.cos(0.3) / 2, rel=1e-12)
    assert np.all(np.isfinite(E)) and np.ptp(E) < 1e-3


def test_pairing_setting_is_validated_and_reported():
    from rollingrobots import catalogue, settable

    for sid in ("fiori-sim1", "fiori-sim2", "fiori-sim3"):
        assert catalogue.validate(sid, {"pairing": "trace"}) == {"pairing": "trace"}
        with pytest.raises(ValueError, match="physical or trace"):
            catalogue.validate(sid, {"pairing": "matrix"})
    with pytest.raises(ValueError, match="physical, trace"):
        S.run("fiori-sim1", pairing="matrix")
    rep = catalogue.reproduce("fiori-sim2", fast=True, pairing="trace")
    assert rep.numbers["pairing"] == "trace" and '"pairing": "trace"' in rep.export["params"]
    assert catalogue.reproduce("fiori-sim2", fast=True).numbers["pairing"] == "physical"
