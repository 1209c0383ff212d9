"""Registry entries of Fiori's yoke-pendulum robot (seed 002)."""

from __future__ import annotations

import numpy as np
import sympy as sp

from rollingrobots import so3
from rollingrobots.registry import Reproduction
from rollingrobots.yoke import inertia
from rollingrobots.yoke import lagrangian as Lg
# the robot's parameter values live with the model (Sec. 5.2's and the audit's generic ones)
from rollingrobots.yoke.parameters import AUDIT_PARAMETERS
from rollingrobots.yoke.parameters import sec52_parameters as _sec52_parameters

#: ``fiori-lagrangian`` labels a formula "agrees" when its largest relative error over the samples is
#: below this, "differs" otherwise.  Its size: every comparison evaluates the same energy two ways and
#: agrees to rounding (measured <= 1.3e-14 over the 100 samples), except (39), checked by a central
#: difference with h = 1e-6 whose rounding error is ~eps/h = 2e-10 (measured 1.6e-10; truncation
#: h^2 ~ 1e-12).  1e-8 sits 60 times above that quotient's error and far below the printed slips,
#: which are O(1) (measured 1.6 to 5.7).
LAGRANGIAN_AGREES_RTOL = 1e-8

#: Lemma 1's quadratic form counts as positive definite at a sample when its smallest eigenvalue
#: exceeds this times its largest.  Its size: ``eigvalsh`` is backward stable, so each computed
#: eigenvalue of the symmetric 5 x 5 form is within a few n eps |Q|_2 ~ 1e-15 |Q|_2 of the exact
#: one; 1e-12 is 1000 times that, so a smallest eigenvalue above it is positive beyond rounding
#: (measured: the smallest ratio over the 200 samples is 5.4e-3).
POSITIVE_DEFINITE_RTOL = 1e-12


def lagrangian_status(max_rel_error: float) -> str:
    """"agrees" below :data:`LAGRANGIAN_AGREES_RTOL` (read at call time), else "differs"."""
    return "agrees" if max_rel_error < LAGRANGIAN_AGREES_RTOL else "differs"


def positive_definite(Q) -> bool:
    """Whether the symmetric part of ``Q`` is positive definite beyond rounding: its smallest
    eigenvalue exceeds :data:`POSITIVE_DEFINITE_RTOL` times its largest in magnitude (Lemma 1 of
    Fiori's paper, checked at a sample)."""
    eig = np.linalg.eigvalsh(0.5 * (np.asarray(Q, float) + np.asarray(Q, float).T))
    return bool(eig[0] > POSITIVE_DEFINITE_RTOL * np.max(np.abs(eig)))


def fiori_inertia(*, fast: bool = False, **params) -> Reproduction:
    """``fiori-inertia``: (8)-(17) and the tensors of Sec. 2.3 integrated from the mass distributions."""
    sh, yk, pe = inertia.shell(), inertia.yoke_frame(), inertia.pendulum()
    mb, mh, b, h, mP, l, mS, r = sp.symbols("m_b m_h b h m_P l m_S r", positive=True)
    jxx, jyy = (mb / 6 + mh / 2) * b**2, (mb / 2 + mh / 6) * h**2
    checks = {}

    def same(A, B):
        return bool(sp.simplify(sp.Matrix(A) - sp.Matrix(B)) == sp.zeros(*sp.Matrix(A).shape))

    for name, body in (("shell", sh), ("yoke", yk), ("pendulum", pe)):
        checks[f"(12) J = tr(J^) I - J^, {name}"] = same(body["J"], inertia.standard_from_nonstandard(body["Jhat"]))
        checks[f"(13) J^ = tr(J)/2 I - J, {name}"] = same(body["Jhat"], inertia.nonstandard_from_standard(body["J"]))
    checks["shell J_S = 2/3 m_S r^2 I"] = same(sh["J"], sp.Rational(2, 3) * mS * r**2 * sp.eye(3))
    checks["shell J^_S = j_S/2 I"] = same(sh["Jhat"], sp.Rational(1, 3) * mS * r**2 * sp.eye(3))
    checks["yoke J_Y = diag(j_xx, j_yy, j_xx + j_yy)"] = same(yk["J"], sp.diag(jxx, jyy, jxx + jyy))
    checks["yoke J^_Y = diag(j_yy, j_xx, 0)"] = same(yk["Jhat"], sp.diag(jyy, jxx, 0))
    checks["yoke m_Y = 2 (m_b + m_h)"] = bool(sp.simplify(yk["m"] - 2 * (mb + mh)) == 0)
    checks["pendulum J_P = diag(j_P, j_P, 0), j_P = m_P l^2/3"] = same(pe["J"], sp.diag(mP * l**2 / 3, mP * l**2 / 3, 0))
    checks["pendulum J^_P = diag(0, 0, j_P)"] = same(pe["Jhat"], sp.diag(0, 0, mP * l**2 / 3))
    checks["pendulum c_P = -l/2 e_z"] = same(pe["first_moment"] / pe["m"], [0, 0, -l / 2])
    # (17) Huygens-Steiner: each yoke rod about the yoke centre = about its own centre - m [[p]]^2
    for k, part in enumerate(yk["parts"]):
        c = part["first_moment"] / part["m"]
        centred = {kk: vv for kk, vv in part.items()}
        # the same rod centred at the origin
        length = b if k < 2 else h
        direction = [0, 1, 0] if k < 2 else [1, 0, 0]
        own = inertia.rod(part["m"], length, [0, 0, 0], direction)
        checks[f"(17) Huygens-Steiner, yoke rod {k + 1}"] = same(centred["J"], own["J"] - part["m"] * inertia.hat(c) ** 2)
    own = inertia.rod(mP, l, [0, 0, 0], [0, 0, 1])
    checks["(17) Huygens-Steiner, pendulum about its pivot"] = same(pe["J"], own["J"] - mP * inertia.hat([0, 0, -l / 2]) ** 2)
    return Reproduction(numbers={"checks": checks, "all_hold": all(checks.values()),
                                 "J_Y": str(yk["J"]), "Jhat_Y": str(yk["Jhat"]), "J_P": str(pe["J"])})


def fiori_lagrangian(*, fast: bool = False, **params) -> Reproduction:
    """``fiori-lagrangian``: the energies from the bodies' positions against the printed (31), (34), (36)-(41)."""
    p = Lg.YokeParameters(**{**AUDIT_PARAMETERS, **params})
    rng = np.random.default_rng(0)
    rel = {k: [] for k in ("moment expansion vs quadrature", "(31) as printed", "(31) with m_P, R_Y Omega_P R_Y^T",
                           "(34) as printed", "(34) with R_Y Omega_P R_Y^T", "(36)", "(37) as printed", "(38)",
                           "(39)", "(41)")}
    ez = np.array([0.0, 0.0, 1.0])
    for _ in range(10 if fast else 100):
        RS = so3.expm_so3(rng.normal(size=3) * 2)
        w = rng.normal(size=3)
        OS = Lg.hat(w)
        tY, tP, dY, dP = rng.normal(size=4)
        gam = RS.T @ ez
        # rolling without slipping: the centre moves with omega x (r e_z), omega^ = R_S Omega_S R_S^T
        qd = r_qd = p.r * RS @ OS @ RS.T @ ez
        v = RS.T @ qd
        l = Lg.reduced_lagrangian(p, gam, tY, tP, OS, dY, dP, v)
        U = p.m_P * p.g * gam @ (Lg.rot_x(tY) @ Lg.rot_y(tP) @ p.c_P)
        K = Lg.kinetic_energy_by_quadrature(p, tY, tP, OS, dY, dP, v)

        def r_(a, b):
            return abs(a - b) / max(abs(b), 1e-300)

        rel["moment expansion vs quadrature"].append(r_(l + U, K))
        # (31): the pendulum's kinetic energy alone
        RY, RP = Lg.rot_x(tY), Lg.rot_y(tP)
        OY, OP = Lg.hat([dY, 0, 0]), Lg.hat([0, dP, 0])
        WP = OS @ RY @ RP + RY @ OY @ RP + RY @ RP @ OP
        KP = 0.5 * p.m_P * v @ v + p.m_P * v @ (WP @ p.c_P) + 0.5 * np.trace(WP @ p.Jhat_P @ WP.T)
        rel["(31) as printed"].append(r_(Lg.printed_K_P_31(p, RS, qd, tY, tP, OS, dY, dP), KP))
        rel["(31) with m_P, R_Y Omega_P R_Y^T"].append(r_(Lg.printed_K_P_31(p, RS, qd, tY, tP, OS, dY, dP, False), KP))
        rel["(34) as printed"].append(r_(Lg.printed_L_34(p, RS, qd, tY, tP, OS, dY, dP), l))
        rel["(34) with R_Y Omega_P R_Y^T"].append(r_(Lg.printed_L_34(p, RS, qd, tY, tP, OS, dY, dP, False), l))
        rel["(36)"].append(r_(Lg.printed_l_36(p, gam, tY, tP, OS, dY, dP, v), l))
        rel["(37) as printed"].append(float(np.linalg.norm(p.r * OS @ OS.T @ RS.T @ ez - r_qd) / np.linalg.norm(r_qd)))
        rel["(38)"].append(float(np.linalg.norm(v - p.r * OS @ gam) / np.linalg.norm(v)))
        # (39) gamma' + Omega_S gamma = 0, by a central difference along R_S(t) = R_S expm(t Omega_S)
        hh = 1e-6
        gdot = ((RS @ so3.expm_so3(hh * w)).T @ ez - (RS @ so3.expm_so3(-hh * w)).T @ ez) / (2 * hh)
        rel["(39)"].append(float(np.linalg.norm(gdot + OS @ gam) / np.linalg.norm(OS @ gam)))
        rel["(41)"].append(r_(Lg.printed_lc_41(p, gam, tY, tP, OS, dY, dP), l))
    worst = {k: float(max(v)) for k, v in rel.items()}
    status = {k: lagrangian_status(v) for k, v in worst.items()}
    return Reproduction(numbers={"max_rel_error": worst, "status": status,
                                 "parameters": {**AUDIT_PARAMETERS, **params}})


# --- Sec. 5.3: the simulations ---------------------------------------------------------------


def _sim_figure(sim_id, a, b):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 7), layout="constrained")
    (a1, a2), (a3, a4) = fig.subplots(2, 2)
    for s, lab, st in ((a, "adaptive RKMK", "-"), (b, "rule (111)", "--")):
        a1.plot(s["q"][:, 0], s["q"][:, 1], st, label=lab)
        a2.plot(s["t"], s["theta_Y"], st, label=rf"$\theta_Y$, {lab}")
        a2.plot(s["t"], s["theta_P"], st, label=rf"$\theta_P$, {lab}")
        a4.semilogy(s["t"], np.abs(s["energy_balance_residual"]) + 1e-18, st, label=lab)
    a1.plot(0, 0, "o", mfc="none", color="k")
    a1.set_xlabel("x [m]")
    a1.set_ylabel("y [m]")
    a1.set_title(f"(a) trajectory of the centre ({sim_id})")
    a1.legend(fontsize=8)
    a1.axis("equal")
    a2.set_xlabel("t [s]")
    a2.set_title("(b) inclinations of yoke and pendulum [rad]")
    a2.legend(fontsize=7)
    a3.semilogy(a["t"], np.linalg.norm(a["q"] - b["q"], axis=1) + 1e-18, label="|q difference| [m]")
    a3.semilogy(a["t"], np.abs(a["theta_Y"] - b["theta_Y"]) + np.abs(a["theta_P"] - b["theta_P"]) + 1e-18,
                label=r"$|\Delta\theta_Y| + |\Delta\theta_P|$ [rad]")
    a3.set_xlabel("t [s]")
    a3.set_title("(c) adaptive RKMK minus rule (111)")
    a3.legend(fontsize=8)
    a4.set_xlabel("t [s]")
    a4.set_title("(d) energy-balance residual [J]")
    a4.legend(fontsize=8)
    return fig


def _sim_numbers(s, integrator):
    return {"q_final": s["q"][-1].tolist(), "max_abs_x": float(np.max(np.abs(s["q"][:, 0]))),
            "max_abs_y": float(np.max(np.abs(s["q"][:, 1]))), "theta_Y_final": float(s["theta_Y"][-1]),
            "theta_P_final": float(s["theta_P"][-1]),
            "max_energy_balance_residual": float(np.max(np.abs(s["energy_balance_residual"]))),
            "integrator": integrator}


def _fiori_sim(sim_id: str, fast: bool, settings: dict) -> Reproduction:
    from rollingrobots.yoke import simulations as S
    from rollingrobots.yoke.simulate import PAIRINGS

    settings = dict(settings)
    rule111 = settings.pop("rule111", 0)
    pairing = settings.pop("pairing", "physical")
    if pairing not in PAIRINGS:
        raise ValueError(f"parameter pairing = {pairing!r} is out of range (valid range: pairing = "
                         + " or ".join(PAIRINGS) + ")")
    params = _sec52_parameters(settings)            # the model's parameters; unknown names raise
    accurate = S.run(sim_id, "rkmk-adaptive", fast=fast, p=params, pairing=pairing)
    paper = S.run(sim_id, "rule111", fast=fast, p=params, pairing=pairing)
    main_, other = (paper, accurate) if rule111 else (accurate, paper)
    name = "rule111" if rule111 else "rkmk-adaptive"
    numbers = _sim_numbers(main_, name)
    numbers["pairing"] = pairing
    numbers["other_integrator"] = _sim_numbers(other, "rkmk-adaptive" if name == "rule111" else "rule111")
    numbers["max_difference_q_between_integrators"] = float(np.max(np.linalg.norm(accurate["q"] - paper["q"], axis=1)))
    numbers["T"] = float(main_["t"][-1])
    export = {k: main_[k] for k in ("t", "R_S", "R_Y", "R_P", "omega_S", "theta_Y", "theta_P", "theta_Y_dot",
                                    "theta_P_dot", "q", "params")}
    return Reproduction(numbers=numbers, figures={sim_id: _sim_figure(sim_id, accurate, paper)},
                        data={k: v for k, v in export.items() if k != "params"}, export=export)


def fiori_sim1(*, fast: bool = False, **settings) -> Reproduction:
    """``fiori-sim1``: Sec. 5.3.1, pendulum tilted pi/4, no torques."""
    return _fiori_sim("fiori-sim1", fast, settings)


def fiori_sim2(*, fast: bool = False, **settings) -> Reproduction:
    """``fiori-sim2``: Sec. 5.3.2, yoke tilted pi/4, no torques."""
    return _fiori_sim("fiori-sim2", fast, settings)


def fiori_sim3(*, fast: bool = False, **settings) -> Reproduction:
    """``fiori-sim3``: Sec. 5.3.3, piecewise-constant motor torques."""
    return _fiori_sim("fiori-sim3", fast, settings)


def fiori_lemma1(*, fast: bool = False, **params) -> Reproduction:
    """``fiori-lemma1``: (97)-(101) against the kinetic energy, Lemma 1 sampled, Appendix C against a direct solve."""
    from rollingrobots.yoke import inertia_operator as IO

    p = Lg.YokeParameters(**{**dict(m_S=2.0, r=0.3, m_b=2.0, b=0.2, m_h=5.0, h=0.5, m_P=1.0, l=0.2), **params})
    rng = np.random.default_rng(3)
    err101, min_eig, asym, errC, errC_fixed, definite = [], [], [], [], [], []
    for _ in range(20 if fast else 200):
        RS = so3.expm_so3(rng.normal(size=3) * 2)
        g = RS.T @ [0.0, 0.0, 1.0]
        tY, tP, dY, dP = rng.normal(size=4) * 2
        w = rng.normal(size=3)
        B = IO.blocks(p, g, tY, tP)
        OS, OY, OP = Lg.hat(w), Lg.hat([dY, 0, 0]), Lg.hat([0, dP, 0])
        U = p.m_P * p.g * g @ (Lg.rot_x(tY) @ Lg.rot_y(tP) @ p.c_P)
        K = Lg.reduced_lagrangian(p, g, tY, tP, OS, dY, dP, p.r * OS @ g) + U
        err101.append(abs(IO.kinetic_energy_101(B, OS, OY, OP) - K) / K)
        Q = IO.quadratic_form_matrix(B)
        asym.append(float(np.max(np.abs(Q - Q.T))))
        min_eig.append(float(np.linalg.eigvalsh(0.5 * (Q + Q.T)).min()))
        definite.append(positive_definite(Q))
        x = rng.normal(size=5)
        H, Kk, W = IO._from_coords(IO.linear_map_matrix(B) @ x)
        direct = np.linalg.solve(IO.linear_map_matrix(B), IO._coords(H, Kk, W))
        errC.append(float(np.max(np.abs(IO.invert_appendix_c(B, H, Kk, W) - direct)) / np.max(np.abs(direct))))
        errC_fixed.append(float(np.max(np.abs(IO.invert_appendix_c(B, H, Kk, W, corrected=True) - direct))
                                / np.max(np.abs(direct))))
    numbers = {"max_rel_error_101": float(max(err101)), "min_eigenvalue_quadratic_form": float(min(min_eig)),
               "max_asymmetry_quadratic_form": float(max(asym)), "appendix_c_as_printed_max_rel_error": float(max(errC)),
               "appendix_c_corrected_max_rel_error": float(max(errC_fixed)),
               "lemma1_positive_definite_at_all_samples": all(definite)}
    return Reproduction(numbers=numbers)


def work_precision(T: float = 1.0, fast: bool = False, p: Lg.YokeParameters | None = None):
    """Errors at t = T of simulation 2 against RKMK4 at T/3200, and wall times, for both integrators
    (``p``: the robot, default Sec. 5.2's)."""
    import time as _time

    from rollingrobots.yoke import simulations as S
    from rollingrobots.yoke.simulate import simulate

    p_paper, raw = S.load()
    p = p or p_paper
    cfg = raw["simulations"]["fiori-sim2"]
    fr = raw["friction"]
    k = (fr["k_S"], fr["k_Y"], fr["k_P"])
    tau = S.torque_schedule([])

    def final(s):
        return np.r_[s["q"][-1][:2], s["theta_Y"][-1], s["omega_S"][-1]]

    ref = final(simulate(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], T=T, n_steps=3200, k=k, tau=tau))
    out = {"rule111": [], "rkmk4": []}
    for n in ((50, 100, 200, 400) if fast else (50, 100, 200, 400, 800, 1600)):
        t0 = _time.perf_counter()
        s = S.rule_111(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], dt=T / n, n_steps=n, k=k, tau=tau,
                       record_energy=False)
        out["rule111"].append((n, float(np.linalg.norm(final(s) - ref)), _time.perf_counter() - t0))
    for n in ((12, 25, 50, 100) if fast else (12, 25, 50, 100, 200, 400)):
        t0 = _time.perf_counter()
        s = simulate(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], T=T, n_steps=n, k=k, tau=tau)
        out["rkmk4"].append((n, float(np.linalg.norm(final(s) - ref)), _time.perf_counter() - t0))
    orders = {m: [float(np.log2(a[1] / b[1])) for a, b in zip(v[:-1], v[1:])] for m, v in out.items()}
    return out, orders


def work_precision_figure(out):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(10, 4), layout="constrained")
    a1, a2 = fig.subplots(1, 2)
    # the cost that does not depend on the machine: evaluations of (110), one per step of rule (111),
    # four per step of RKMK4 (simulation 2 has no torque switches, so one segment)
    for m, lab, per_step in (("rule111", "rule (111)", 1), ("rkmk4", "RKMK4", 4)):
        n, e = (np.array([row[i] for row in out[m]]) for i in (0, 1))
        a1.loglog(1.0 / n, e, "o-", label=lab)
        a2.loglog(per_step * n, e, "o-", label=lab)
    h = np.array([1 / 1600, 1 / 50])
    a1.loglog(h, 2e1 * h, "k:", lw=0.8, label="slope 1")
    a1.loglog(h, 5e1 * h**4, "k--", lw=0.8, label="slope 4")
    err_label = r"error at $t = 1$ s, $|\Delta(x, y, \theta_Y, \omega_S)|$ (m, rad, rad/s)"
    a1.set_xlabel("step T [s]")
    a1.set_ylabel(err_label)
    a1.set_title("convergence")
    a2.set_xlabel("evaluations of (110)")
    a2.set_ylabel(err_label)
    a2.set_title("work-precision")
    for ax in (a1, a2):
        ax.legend(fontsize=8)
    return fig


# --- Sec. 3-4: the equations of motion by the paper's route -------------------------------------------

def _random_states(rng, n):
    for _ in range(n):
        RS = so3.expm_so3(rng.normal(size=3) * 2)
        yield RS, RS.T @ [0.0, 0.0, 1.0], *rng.uniform(-np.pi, np.pi, 2), rng.normal(size=3), *rng.normal(size=2)


def _acc_vec(a):
    return np.r_[a["Omega_S_dot"], a["theta_Y_ddot"], a["theta_P_ddot"]]


def eom_audit_figure(rows):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.subplots()
    labels = [r["eq"] for r in rows]
    vals = [max(r["max_rel_error"], 1e-17) for r in rows]
    colors = ["tab:green" if r["status"] == "agrees" else "tab:red" for r in rows]
    ax.barh(range(len(rows)), vals, color=colors)
    ax.set_yticks(range(len(rows)), labels, fontsize=8)
    ax.invert_yaxis()
    ax.set_xscale("log")
    from rollingrobots.yoke.euler_poincare import AGREES_RTOL

    ax.axvline(AGREES_RTOL, color="k", ls=":", lw=0.8)
    ax.set_xlabel("max. relative error at random states (green: agrees, red: differs)")
    ax.set_title("Printed (87)-(95) and (105) against the matrix calculus")
    return fig


def fiori_eom(*, fast: bool = False, **params) -> Reproduction:
    """``fiori-eom``: the printed fiber derivatives (87)-(95) and the equations (85)/(105)/(110) against SymPy
    matrix calculus and against the independent Lagrange-d'Alembert equations."""
    from rollingrobots.generated import yoke_euler_poincare as gen
    from rollingrobots.yoke import euler_poincare as EP
    from rollingrobots.yoke import inertia_operator as IO
    from rollingrobots.yoke import lagrange_dalembert as LD

    p = _sec52_parameters(params)
    n = 20 if fast else 100
    rows = EP.audit(p, np.random.default_rng(5), n)
    rng = np.random.default_rng(6)
    k = (0.08, 0.02, 0.05)
    route, printed105, rate, op99 = [], [], [], []
    par = p.as_array()
    for RS, g, tY, tP, W, dY, dP in _random_states(rng, n):
        tau = tuple(rng.normal(size=2))
        a = _acc_vec(LD.accelerations(p, RS, tY, tP, W, dY, dP, k, tau))
        route.append(np.max(np.abs(_acc_vec(EP.accelerations(p, g, tY, tP, W, dY, dP, k, tau)) - a)) / np.max(np.abs(a)))
        printed105.append(np.max(np.abs(_acc_vec(EP.accelerations(p, g, tY, tP, W, dY, dP, k, tau, as_printed=True)) - a))
                          / np.max(np.abs(a)))
        st = np.r_[g, tY, tP, W, dY, dP]
        st_dot = np.r_[-np.cross(W, g), dY, dP, a]
        hh = 1e-5
        fd = (gen.momenta(st + hh * st_dot, par) - gen.momenta(st - hh * st_dot, par)) / (2 * hh)
        exact = gen.inertia_operator(st, par) @ a + gen.operator_rate(st, par)
        rate.append(np.max(np.abs(fd - exact)) / np.max(np.abs(exact)))
        J = gen.inertia_operator(st, par)
        op99.append(np.max(np.abs(J - IO.linear_map_matrix(IO.blocks(p, g, tY, tP)))) / np.max(np.abs(J)))
    e105 = float(max(printed105))
    rows.append({"eq": "(105) as printed", "quantity": "accelerations with J Omega (printed) for Jdot Omega",
                 "max_rel_error": e105, "status": EP.status(e105),
                 "reference": "the Lagrange-d'Alembert equations"})
    e110 = float(max(route))
    rows.append({"eq": "(105)/(110) with Jdot Omega", "quantity": "accelerations from the matrix calculus",
                 "max_rel_error": e110, "status": EP.status(e110),
                 "reference": "the Lagrange-d'Alembert equations"})
    numbers = {"formulas": rows, "samples": n,
               "ad_star_derived_equals_bracket": EP.ad_star_rule() == sp.zeros(3, 3),
               "paper_route_vs_lagrange_dalembert_max_rel": e110,
               "printed_105_min_rel_error": float(min(printed105)),
               "operator_rate_vs_central_difference_max_rel": float(max(rate)),
               "operator_vs_printed_99_max_rel": float(max(op99))}
    return Reproduction(numbers=numbers, figures={"fiori-eom": eom_audit_figure(rows)})


def _planar_linearization(p, up: bool):
    """Hand linearization of the planar motion about (108) (shell angle phi about y, pendulum's absolute
    angle psi; x = r phi): returns omega^2 (> 0 oscillation, < 0 instability)."""
    M11 = p.m_R * p.r**2 + 2 * p.m_S * p.r**2 / 3 + (p.m_b / 2 + p.m_h / 6) * p.h**2
    M12 = (1 if up else -1) * p.m_P * p.r * p.l / 2
    M22 = p.m_P * p.l**2 / 3
    K22 = (-1 if up else 1) * p.m_P * p.g * p.l / 2
    return K22 * M11 / (M11 * M22 - M12**2)


def fiori_equilibria(*, fast: bool = False, **params) -> Reproduction:
    """``fiori-equilibria``: (106)-(108) at random headings and joint angles, the zero-holding-torque claim,
    and the stability of the two equilibria (hand linearization vs simulation)."""
    from matplotlib.figure import Figure

    from rollingrobots.yoke import euler_poincare as EP
    from rollingrobots.yoke import lagrange_dalembert as LD
    from rollingrobots.yoke.simulate import simulate

    p = _sec52_parameters(params)
    rng = np.random.default_rng(7)
    at_eq, sym107, held, off_acc, off107 = [], [], [], [], []
    ez = np.array([0.0, 0.0, 1.0])
    for _ in range(10 if fast else 50):
        tY, tP, alpha = rng.uniform(-np.pi, np.pi, 3)
        Q = Lg.rot_x(tY) @ Lg.rot_y(tP)
        for up in (False, True):
            RS = (Lg.rot_x(np.pi) if up else np.eye(3)) @ so3.expm_so3([0, 0, alpha]) @ Q.T
            g = RS.T @ ez
            a1 = _acc_vec(LD.accelerations(p, RS, tY, tP, np.zeros(3), 0.0, 0.0))
            a2 = _acc_vec(EP.accelerations(p, g, tY, tP, np.zeros(3), 0.0, 0.0))
            at_eq.append(max(np.max(np.abs(a1)), np.max(np.abs(a2))))
            M = RS.T @ np.outer(ez, ez) @ Q.T
            sym107.append(np.max(np.abs(M - M.T)))
            held.append(np.max(np.abs(_acc_vec(EP.accelerations(p, g, tY, tP, np.zeros(3), 0.0, 0.0,
                                                                tau=tuple(0.05 * rng.normal(size=2)))))))
        RS = so3.expm_so3(rng.normal(size=3))
        if abs((RS @ Q @ ez)[2]) < 0.99:
            M = RS.T @ np.outer(ez, ez) @ Q.T
            off107.append(np.max(np.abs(M - M.T)))
            off_acc.append(np.max(np.abs(_acc_vec(EP.accelerations(p, RS.T @ ez, tY, tP, np.zeros(3), 0.0, 0.0)))))
    # stability, planar (simulation 1's plane): hanging oscillates, upright diverges at the same rate
    w2_down, w2_up = _planar_linearization(p, False), _planar_linearization(p, True)
    T = 4.0
    down = simulate(p, np.eye(3), 0.0, 1e-3, T=T, n_steps=4000)
    v = down["theta_P_dot"]
    i = np.nonzero(np.sign(v[1:]) != np.sign(v[:-1]))[0]
    tc = down["t"][i] - v[i] * (down["t"][i + 1] - down["t"][i]) / (v[i + 1] - v[i])
    period_sim = 2 * float(np.mean(np.diff(tc)))
    up = simulate(p, Lg.rot_y(np.pi), 0.0, 1e-9, T=2.0, n_steps=2000)
    dev = np.abs(up["theta_P"])                 # the pendulum's angle from upright (R_S = rot_y(pi))
    win = (up["t"] > 1.0) & (up["t"] < 1.5) & (dev > 0)
    rate_sim = float(np.polyfit(up["t"][win], np.log(dev[win]), 1)[0])
    fig = Figure(figsize=(10, 3.5), layout="constrained")
    a1, a2 = fig.subplots(1, 2)
    a1.plot(down["t"], down["theta_P"])
    a1.set_title(f"hanging: period {period_sim:.6f} s (hand {2 * np.pi / np.sqrt(w2_down):.6f} s)")
    a1.set_xlabel("t [s]")
    a1.set_ylabel(r"$\theta_P$ [rad]")
    a2.semilogy(up["t"], dev + 1e-18)
    a2.semilogy(up["t"], 1e-9 * np.cosh(np.sqrt(-w2_up) * up["t"]), "k:", label="hand: cosh")
    a2.set_title(f"upright: growth rate {rate_sim:.4f} 1/s (hand {np.sqrt(-w2_up):.4f})")
    a2.set_xlabel("t [s]")
    a2.set_ylabel(r"$|\theta_P|$, distance from upright [rad]")
    a2.legend(fontsize=8)
    numbers = {"max_abs_acceleration_at_108": float(max(at_eq)), "max_asymmetry_107_at_108": float(max(sym107)),
               "min_abs_acceleration_with_holding_torque": float(min(held)),
               "min_abs_acceleration_off_108": float(min(off_acc)), "min_asymmetry_107_off_108": float(min(off107)),
               "hanging_period_hand": float(2 * np.pi / np.sqrt(w2_down)), "hanging_period_simulated": period_sim,
               "upright_growth_rate_hand": float(np.sqrt(-w2_up)), "upright_growth_rate_simulated": rate_sim}
    return Reproduction(numbers=numbers, figures={"fiori-equilibria": fig})


def fiori_integrator(*, fast: bool = False, **params) -> Reproduction:
    """``fiori-integrator``: rule (111) -- observed order, work-precision against RKMK4, attitudes on SO(3),
    the energy-balance residual's order."""
    from rollingrobots.yoke import simulations as S

    p = _sec52_parameters(params)
    wp, orders = work_precision(fast=fast, p=p)
    _, raw = S.load()
    fr = raw["friction"]
    k = (fr["k_S"], fr["k_Y"], fr["k_P"])
    cfg = raw["simulations"]["fiori-sim1"]
    n = 2000 if fast else 10_000
    s = S.rule_111(p, np.eye(3), cfg["theta_Y0"], cfg["theta_P0"], dt=raw["dt"], n_steps=n, k=k,
                   tau=S.torque_schedule([]), record_energy=False)
    R = np.asarray(s["R_S"])
    orth = float(np.max(np.abs(np.einsum("nij,nkj->nik", R, R) - np.eye(3))))
    det = float(np.max(np.abs(np.linalg.det(R) - 1)))
    cfg2 = raw["simulations"]["fiori-sim2"]
    res = []
    for m in (100, 200, 400, 800):
        r = S.rule_111(p, np.eye(3), cfg2["theta_Y0"], cfg2["theta_P0"], dt=1.0 / m, n_steps=m, k=k,
                       tau=S.torque_schedule([]))
        res.append(float(np.max(np.abs(r["energy"] - r["energy"][0] + r["dissipated_minus_work"]))))
    numbers = {"observed_orders": orders, "steps_checked_on_SO3": n, "max_orthogonality_error": orth,
               "max_determinant_error": det, "energy_balance_residual_vs_steps": dict(zip(("100", "200", "400", "800"), res)),
               "energy_balance_residual_orders": [float(np.log2(a / b)) for a, b in zip(res[:-1], res[1:])],
               "work_precision": {m: [list(t) for t in v] for m, v in wp.items()}}
    return Reproduction(numbers=numbers, figures={"fiori-integrator": work_precision_figure(wp)})
