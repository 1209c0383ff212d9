"""Putkaradze & Rogers Sec. 2 (seed 000): the uncontrolled ball (2.3) and disk (2.6)-(2.8)
against an independent Newton-Euler derivation, energy conservation, the normal force, the export."""

import json

import numpy as np
import pytest

from rollingrobots import so3
from rollingrobots.ball import dynamics, newton_euler
from rollingrobots.ball.parameters import BallParameters
from rollingrobots.ball.rails import CircularRail

BALL = BallParameters.from_json("pr_ball_three_rails.json")
DISK = BallParameters.from_json("pr_disk_two_rails.json")


def _random_ball(rng):
    """A random valid ball: random inertia (triangle inequality), offset CM, tilted rails."""
    d = rng.uniform(0.4, 0.8, 3)
    rails = []
    for _ in range(3):
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        v = np.cross(u, rng.normal(size=3))
        v /= np.linalg.norm(v)
        rails.append(CircularRail(center=rng.uniform(-0.1, 0.1, 3), radius=rng.uniform(0.3, 0.7), u=u, v=v))
    return BallParameters(r=rng.uniform(0.8, 1.5), g=9.81, m0=rng.uniform(0.5, 2), d=tuple(d),
                          zeta0=tuple(rng.uniform(-0.1, 0.1, 3)), masses=tuple(rng.uniform(0.05, 0.5, 3)),
                          rails=tuple(rails))


@pytest.mark.ledger("pr", "(2.3)")
def test_ball_2_3_matches_newton_euler_at_random_states(rng):
    worst = 0.0
    for p in (BALL, _random_ball(rng)):
        for _ in range(5):
            L = so3.expm_so3(rng.normal(size=3) * 2)
            W, Fe = rng.normal(size=3), rng.normal(size=3)
            th, thd, thdd = rng.uniform(0, 2 * np.pi, 3), rng.normal(size=3), rng.normal(size=3)
            a = dynamics.omega_dot(p, L[2], W, th, thd, thdd, Fe_body=L.T @ Fe)
            b = newton_euler.omega_dot_newton_euler(p, L, W, th, thd, thdd, Fe)
            worst = max(worst, np.max(np.abs(a - b)) / np.max(np.abs(b)))
    assert worst < 1e-10


def test_disk_2_6_matches_the_planar_ball(rng):
    for _ in range(30):
        phi, phid = rng.uniform(-np.pi, np.pi), rng.normal()
        th, thd, thdd = rng.uniform(0, 2 * np.pi, 2), rng.normal(size=2), rng.normal(size=2)
        L = so3.expm_so3([0.0, -phi, 0.0])
        Wd = newton_euler.omega_dot_newton_euler(DISK, L, [0.0, -phid, 0.0], th, thd, thdd)
        k = dynamics.disk_phi_ddot(DISK, phi, phid, th, thd, thdd)
        assert k == pytest.approx(-Wd[1], rel=1e-10, abs=1e-13)
        assert abs(Wd[0]) < 1e-12 and abs(Wd[2]) < 1e-12


def test_disk_2_6_is_vectorized_over_a_batch_of_states(rng):
    # the maneuver code evaluates (2.6) on every mesh node at once: a batch of states must give, row
    # by row, what the single states give (each checked against Newton-Euler above)
    n = 6
    phi, phid = rng.uniform(-np.pi, np.pi, n), rng.normal(size=n)
    th, thd, thdd = rng.uniform(0, 2 * np.pi, (n, 2)), rng.normal(size=(n, 2)), rng.normal(size=(n, 2))
    batch = dynamics.disk_phi_ddot(DISK, phi, phid, th, thd, thdd)
    assert batch.shape == (n,)
    one = [dynamics.disk_phi_ddot(DISK, phi[i], phid[i], th[i], thd[i], thdd[i]) for i in range(n)]
    np.testing.assert_allclose(batch, one, rtol=1e-13, atol=1e-13)
    assert np.ptp(batch) > 1e-3                       # the states differ, and so do their phi''


@pytest.mark.ledger("pr", "(2.8)")
def test_disk_2_8_position_from_the_rolling_condition():
    """z = z_a - r (phi - phi_a): the planar ball's centre moves by -r dphi."""
    motion = dynamics.ramped_motion([1.0, -0.5], [0.0, 1.0])
    sim = dynamics.simulate(DISK, motion, T=3.0)
    R = so3.quat_to_rot(sim["quat"])
    phi = np.unwrap(np.arctan2(R[:, 2, 0], R[:, 0, 0]))           # angle of E1 from e1 towards e3
    np.testing.assert_allclose(sim["z"][:, 0], -DISK.r * (phi - phi[0]), atol=1e-8)
    np.testing.assert_allclose(sim["z"][:, 1], 0.0, atol=1e-10)


def test_energy_is_conserved_with_fixed_masses():
    motion = dynamics.circular_motion(rates=[0, 0, 0], phases=[0.3, 1.0, 2.0])
    sim = dynamics.simulate(BALL, motion, T=10.0, Omega0=(0.4, -0.3, 0.8))
    E = sim["energy"]
    assert np.max(np.abs(E - E[0])) < 1e-9 * abs(E[0]) + 1e-10
    # something moved: the ball rocks, trading kinetic against potential energy
    Gamma = so3.quat_to_rot(sim["quat"] / np.linalg.norm(sim["quat"], axis=1, keepdims=True))[:, 2]
    E_pot = dynamics.energy(BALL, Gamma, 0 * sim["Omega"], sim["theta"], 0 * sim["theta"])
    assert np.ptp(E_pot) > 0.01 * abs(E[0])


def test_normal_force_equals_the_vertical_contact_force(rng):
    """N from Remark 3.2.1 against the contact force of the Newton-Euler momentum balance."""
    L = so3.expm_so3(rng.normal(size=3))
    W = rng.normal(size=3)
    th, thd, thdd = rng.uniform(0, 6, 3), rng.normal(size=3), rng.normal(size=3)
    Wd = dynamics.omega_dot(BALL, L[2], W, th, thd, thdd)
    N = dynamics.normal_force(BALL, L[2], W, Wd, th, thd, thdd)
    # independent: finite-difference the height of the centre of mass along a short simulated arc
    motion = dynamics.circular_motion(rates=thd, phases=th, accelerations=thdd)
    sim = dynamics.simulate(BALL, motion, T=0.002, dt=0.001, quat0=so3.rot_to_quat(L)[()], Omega0=W, rtol=1e-13,
                            atol=1e-14)
    R = so3.quat_to_rot(sim["quat"])
    m = np.array([BALL.m0, *BALL.masses])

    def height(k):
        zs = [BALL.zeta0] + [rail.zeta(sim["theta"][k, i]) for i, rail in enumerate(BALL.rails)]
        return sum(mi * (R[k] @ z)[2] for mi, z in zip(m, zs)) / BALL.M
    a3 = (height(2) - 2 * height(1) + height(0)) / 0.001**2    # ~ e3 . a_CM at t = 0.001
    N1 = sim["normal_force"][1]
    assert N1 == pytest.approx(BALL.M * (BALL.g + a3), rel=1e-5)
    assert np.isfinite(N)


def test_a_vertical_external_force_carries_part_of_the_weight(rng):
    """The vertical momentum balance N + F_e3 - M g = M e3 . a_CM: at rest (no rates, no accelerations)
    N = M g - F_e3, and in any motion an upward pull F_e3 lowers N by exactly F_e3 (mutation testing,
    issue 10 item 7: the sign of F_e went unseen, every test had F_e3 = 0)."""
    L = so3.expm_so3(rng.normal(size=3))
    zero = np.zeros(3)
    for F in (0.7, -1.3):
        assert dynamics.normal_force(BALL, L[2], zero, zero, rng.uniform(0, 6, 3), zero, zero, F) == \
            pytest.approx(BALL.M * BALL.g - F, rel=1e-12)
    W, th, thd, thdd = rng.normal(size=3), rng.uniform(0, 6, 3), rng.normal(size=3), rng.normal(size=3)
    Wd = dynamics.omega_dot(BALL, L[2], W, th, thd, thdd)
    N0 = dynamics.normal_force(BALL, L[2], W, Wd, th, thd, thdd)
    assert dynamics.normal_force(BALL, L[2], W, Wd, th, thd, thdd, 2.5) == pytest.approx(N0 - 2.5, rel=1e-12)


def test_free_export_has_the_documented_arrays(tmp_path):
    from rollingrobots import catalogue

    rep = catalogue.reproduce("pr-ball-free", fast=True)
    e = rep.export
    n = len(e["t"])
    assert np.max(np.diff(e["t"])) <= 0.01 + 1e-12
    for k, shape in {"theta": (n, 3), "theta_dot": (n, 3), "theta_ddot": (n, 3), "quat": (n, 4),
                     "Omega": (n, 3), "Omega_dot": (n, 3), "z": (n, 2), "normal_force": (n,)}.items():
        assert e[k].shape == shape, k
    params = json.loads(e["params"])
    assert set(params) == {"r", "g", "m0", "d", "zeta0", "masses", "rails"}
    assert set(params["rails"][0]) == {"center", "radius", "u", "v"}
    np.testing.assert_allclose(np.linalg.norm(e["quat"], axis=1), 1.0, atol=1e-8)


@pytest.mark.parametrize("change, match", [
    (dict(m0=-1.0), r"m0 = -1.0 is out of range"),
    (dict(d=[0.1, 0.1, 0.5]), "triangle inequality"),
    (dict(r=0.5), "outside the ball"),
    (dict(masses=[0.1, -0.2, 0.1]), r"masses\[1\] = -0.2 is out of range"),
])
def test_invalid_parameters_name_the_value(change, match):
    with pytest.raises(ValueError, match=match):
        BALL.replace(**change)


def test_step_by_step_derivation_reaches_2_3():
    """ball/derivation.py: each step's residual vanishes identically (SymPy, expanded)."""
    import sympy as sp

    from rollingrobots.ball import derivation

    d = derivation.derive_ball()
    for key in ("v_minus_printed", "a_minus_printed", "r_terms", "hat_identity", "b_minus_printed"):
        assert d[key] == sp.zeros(3, 1), key
    assert d["A_minus_printed"] == sp.zeros(3, 3)
    # and the derivation did something: the acceleration depends on Omega' and the rail's zeta''
    S = d["symbols"]
    assert set(S["Omega_dot"]) <= d["a"].free_symbols and set(S["zeta"][2]) <= d["a"].free_symbols


def test_step_by_step_derivation_agrees_numerically_with_the_transcribed_2_3(rng):
    """The derived A, b of one generic term, summed over the masses (with I, Omega x I Omega and the
    force term once), solved for Omega', against dynamics.omega_dot (the transcription of the
    printed (2.3)).  Independent algebra: the derivation starts from the kinematics (D.1)-(D.3)."""
    import sympy as sp

    from rollingrobots.ball import derivation

    d = derivation.derive_ball()
    S = d["symbols"]
    p = _random_ball(rng)
    L = so3.expm_so3(rng.normal(size=3))
    G, W, Fb = L[2], rng.normal(size=3), rng.normal(size=3)
    th, thd, thdd = rng.uniform(0, 2 * np.pi, 3), rng.normal(size=3), rng.normal(size=3)
    common = {**dict(zip(S["Gamma"], G)), **dict(zip(S["Omega"], W)), S["r"]: p.r, S["g"]: p.g}
    no_body = {**{S["I"][k, k]: 0 for k in range(3)}, **dict(zip(S["Gamma_F"], [0, 0, 0]))}
    zetas = [(p.m0, np.asarray(p.zeta0), np.zeros(3), np.zeros(3), 0.0, 0.0)]
    for i, rail in enumerate(p.rails):
        zetas.append((p.masses[i], rail.zeta(th[i]), rail.dzeta(th[i]), rail.ddzeta(th[i]), thd[i], thdd[i]))
    A, b = np.zeros((3, 3)), np.zeros(3)
    for m, z0, z1, z2, td, tdd in zetas:
        sub = {**common, **no_body, S["m"]: m, S["theta_dot"]: td, S["theta_ddot"]: tdd,
               **dict(zip(S["zeta"][0], z0)), **dict(zip(S["zeta"][1], z1)), **dict(zip(S["zeta"][2], z2))}
        A += np.array(d["A"].subs(sub), dtype=float)
        b += np.array(d["b"].subs(sub), dtype=float).ravel()
    body = {**common, S["m"]: 0, **{S["I"][k, k]: p.d[k] for k in range(3)}, **dict(zip(S["Gamma_F"], Fb)),
            S["theta_dot"]: 0, S["theta_ddot"]: 0, **{z: 0 for z in sp.Matrix.vstack(*S["zeta"][:3])}}
    A += np.array(d["A"].subs(body), dtype=float)
    b += np.array(d["b"].subs(body), dtype=float).ravel()
    got = np.linalg.solve(A, b)
    want = dynamics.omega_dot(p, G, W, th, thd, thdd, Fe_body=Fb)
    assert np.max(np.abs(want)) > 1e-2
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)


def test_disk_derived_from_the_ball_is_2_6_to_2_8():
    """derive_disk: the out-of-plane rows vanish, phi'' is the printed (2.6)-(2.7), z' = -r phi'."""
    import sympy as sp

    from rollingrobots.ball import derivation

    dd = derivation.derive_disk()
    assert dd["planar_rows"] == sp.zeros(2, 1)
    assert dd["phi_ddot_minus_printed"] == 0
    assert sp.simplify(dd["z_dot"] + derivation.display_symbols()["r"] * dd["phi_dot"]) == 0


def test_schematic_draws_every_rail_and_rejects_bad_angles():
    import matplotlib

    matplotlib.use("Agg")
    from rollingrobots.ball.schematic import ball_schematic

    fig = ball_schematic(BALL, theta=[0.1, 0.2, 0.3])
    side = fig.axes[1]
    labels = [t.get_text() for t in side.get_legend().get_texts()]
    assert sum(lab.startswith("rail") for lab in labels) == BALL.n
    with pytest.raises(ValueError, match="n = 3"):
        ball_schematic(BALL, theta=[0.0, 0.0])


@pytest.mark.parametrize("motion, theta_exact", [
    (dynamics.circular_motion([1.0, -2.0, 0.5], [0.1, 0.2, 0.3], accelerations=[0.3, 0.0, -1.0]),
     lambda t: np.array([0.1, 0.2, 0.3]) + np.array([1.0, -2.0, 0.5]) * t + 0.5 * np.array([0.3, 0.0, -1.0]) * t**2),
    (dynamics.ramped_motion([1.0, -2.0, 0.5], [0.1, 0.2, 0.3], tau=0.7),
     lambda t: np.array([0.1, 0.2, 0.3]) + np.array([1.0, -2.0, 0.5]) * (t - 0.7 * (1 - np.exp(-t / 0.7)))),
])
def test_prescribed_motions_are_theta_and_its_derivatives(motion, theta_exact):
    """Sec. 2.1's prescribed motions: theta(t) is the documented formula, and the returned theta', theta'' are
    its derivatives (checked by central differences, independent of the closed forms)."""
    t = np.linspace(0.0, 3.0, 7)
    th, thd, thdd = motion(t)
    np.testing.assert_allclose(th, np.array([theta_exact(x) for x in t]), rtol=1e-14, atol=1e-14)
    e = 1e-5
    np.testing.assert_allclose(thd, (motion(t + e)[0] - motion(t - e)[0]) / (2 * e), rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(thdd, (motion(t + e)[1] - motion(t - e)[1]) / (2 * e), rtol=1e-8, atol=1e-8)
    assert th.shape == thd.shape == thdd.shape == (7, 3)


def test_ramped_motion_starts_at_rest_and_spins_up_to_the_rates():
    motion = dynamics.ramped_motion([1.0, -2.0], [0.5, 0.0], tau=0.5)
    th, thd, thdd = motion(np.array([0.0, 40.0]))
    np.testing.assert_allclose(th[0], [0.5, 0.0], atol=1e-15)
    np.testing.assert_allclose(thd[0], 0.0, atol=1e-15)
    np.testing.assert_allclose(thdd[0], [2.0, -4.0])              # rate / tau at t = 0
    np.testing.assert_allclose(thd[1], [1.0, -2.0], rtol=1e-15)
    for tau in (0.0, -1.0):
        with pytest.raises(ValueError, match=f"tau = {tau}"):
            dynamics.ramped_motion([1.0], [0.0], tau=tau)


def test_energy_against_the_velocities_of_the_masses_by_finite_differences(rng):
    """Kinetic + potential energy with moving masses, against the spatial positions x_i = (z, 0) + Lambda zeta_i
    differentiated numerically along a simulated motion: T = sum_i m_i |x_i'|^2 / 2 + Omega . D Omega / 2 (the
    rotational term is the only part shared with dynamics.energy), V = g sum_i m_i e3 . Lambda zeta_i.  A random
    ball (m0 != 1) and masses driven around their rails; also one state at a time (no batch axis)."""
    p = _random_ball(rng)
    motion = dynamics.circular_motion(rates=[1.0, -0.7, 0.4], phases=[0.3, 1.0, 2.0])
    sim = dynamics.simulate(p, motion, T=0.5, dt=0.001, Omega0=(0.2, -0.1, 0.3))
    R = so3.quat_to_rot(sim["quat"] / np.linalg.norm(sim["quat"], axis=1, keepdims=True))
    th = sim["theta"]
    zetas = [np.broadcast_to(np.asarray(p.zeta0), (len(th), 3))] + [rail.zeta(th[:, i]) for i, rail in
                                                                     enumerate(p.rails)]
    masses = [p.m0, *p.masses]
    centre = np.concatenate([sim["z"], np.zeros((len(th), 1))], axis=1)
    x = [centre + np.einsum("nij,nj->ni", R, z) for z in zetas]
    dt = sim["t"][1] - sim["t"][0]
    v = [(xi[2:] - xi[:-2]) / (2 * dt) for xi in x]
    W = sim["Omega"][1:-1]
    T = sum(0.5 * m * np.sum(vi**2, 1) for m, vi in zip(masses, v)) + 0.5 * np.einsum("ni,i,ni->n", W, p.d, W)
    V = p.g * sum(m * xi[1:-1, 2] for m, xi in zip(masses, x))
    E = sim["energy"][1:-1]
    assert np.ptp(E) > 1e-3 * np.max(np.abs(E))                   # the motors do work: E is not constant
    np.testing.assert_allclose(E, T + V, rtol=1e-5, atol=1e-6 * np.max(np.abs(E)))
    Gamma = R[:, 2]
    for n in (0, 250):
        one = dynamics.energy(p, Gamma[n], sim["Omega"][n], th[n], sim["theta_dot"][n])
        assert np.shape(one) == () and one == pytest.approx(sim["energy"][n], rel=1e-12)


@pytest.mark.parametrize("T, dt", [(np.inf, 0.01), (0.0, 0.01), (-1.0, 0.01), (np.nan, 0.01), (1.0, 0.0),
                                   (1.0, 0.02)])
def test_simulate_rejects_a_bad_horizon_or_step_naming_it(T, dt):
    motion = dynamics.circular_motion(rates=[0, 0, 0], phases=[0, 0, 0])
    name, value = ("T", T) if not (np.isfinite(T) and T > 0) else ("dt", dt)
    with pytest.raises(ValueError, match=rf"{name} = {value!r} is out of range"):
        dynamics.simulate(BALL, motion, T=T, dt=dt)
