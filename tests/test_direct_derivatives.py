"""The node-by-node derivatives IPOPT is given (rollingrobots.direct_derivatives) against CasADi's
own differentiation of the whole transcription (an independent method: CasADi's algorithmic
differentiation of the MX graph that rollingrobots.direct builds, which shares with the checked
code only that graph's definition of the defects and the cost), and the compiled node functions
(rollingrobots.compiled) against CasADi's virtual machine."""

import casadi as ca
import numpy as np
import pytest

from rollingrobots import compiled, direct


def _solvers(monkeypatch, **problem):
    """The IPOPT solvers solve_trapezoidal builds with each kind of derivatives."""
    made = {}
    real = ca.nlpsol

    def spy(name, plugin, prob, opts):
        made["last"] = real(name, plugin, prob, opts)
        return made["last"]

    monkeypatch.setattr(ca, "nlpsol", spy)
    out = {}
    for kind in ("structured", "casadi"):
        sol = direct.solve_trapezoidal(**problem, derivatives=kind)
        out[kind] = (made["last"], sol)
    return out


def _compare(solvers, seed=0, draws=3):
    rng = np.random.default_rng(seed)
    (s1, _), (s0, _) = solvers["structured"], solvers["casadi"]
    H1, H0 = s1.get_function("nlp_hess_l"), s0.get_function("nlp_hess_l")
    J1, J0 = s1.get_function("nlp_jac_g"), s0.get_function("nlp_jac_g")
    nz, ng = H0.size1_in(0), J0.size1_out(0)
    worst = 0.0
    for _ in range(draws):
        z, lf, lg = rng.normal(size=nz), rng.uniform(0.5, 2.0), rng.normal(size=ng)
        a, b = (np.array(ca.densify(H(z, [], lf, lg))) for H in (H0, H1))
        assert np.abs(a).max() > 0                         # a Hessian that is not empty
        worst = max(worst, np.abs(a - b).max() / np.abs(a).max())
        (g0, j0), (g1, j1) = J0(z, []), J1(z, [])
        j0, j1 = np.array(ca.densify(j0)), np.array(ca.densify(j1))
        assert np.abs(j0).max() > 0
        worst = max(worst, np.abs(j0 - j1).max() / np.abs(j0).max())
        assert np.array_equal(np.array(g0), np.array(g1))
    return worst


def test_structured_derivatives_equal_casadis_own_on_a_small_problem(monkeypatch):
    # uneven nodes, a per-node input, parameters, a cost in x and u, a boundary coupling x_0, x_N
    x, u, w, p = ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("w", 1), ca.SX.sym("p", 2)
    rng = np.random.default_rng(1)
    t = np.sort(np.r_[0.0, rng.uniform(0, 1, 9), 1.0])
    problem = dict(f=ca.vertcat(x[1], p[0] * u * ca.sin(x[0]) + w - x[0] * x[1] ** 2),
                   L=0.5 * u ** 2 + p[1] * x[0] ** 2 * w, x=x, u=u, w=w, t=t,
                   W=rng.uniform(size=(t.size, 1)), p=p, P=[1.3, 0.7],
                   boundary=lambda xa, xb: ca.vertcat(xa[0], xa[1], xb[0] - 1.0 + xb[1] ** 2 * xa[0]))
    solvers = _solvers(monkeypatch, **problem)
    assert _compare(solvers) < 1e-13
    # and the two solves agree: same iterations, same solution up to rounding
    (_, a), (_, b) = solvers["structured"], solvers["casadi"]
    assert a["iterations"] == b["iterations"]
    assert np.abs(a["x"] - b["x"]).max() < 1e-10


def test_structured_derivatives_equal_casadis_own_on_the_ball(monkeypatch):
    from rollingrobots.ball import ball_maneuver as bm

    man = bm.BallManeuver.from_json(kind="tanh")
    captured = {}
    real = direct.solve_trapezoidal

    def keep(**kw):
        captured.update(kw)
        return {"t": kw["t"], "x": np.zeros((kw["t"].size, bm.NX)), "u": np.zeros((kw["t"].size, 3)),
                "mu": np.zeros((kw["t"].size - 1, bm.NX))}

    monkeypatch.setattr(direct, "solve_trapezoidal", keep)
    man.direct(1.0, 20)                        # the problem the ball's direct method poses, 20 intervals
    problem = {k: v for k, v in captured.items() if k not in ("max_iter",)}
    problem["max_iter"] = 1                    # the derivatives are compared, not the solve
    made = {}
    real_nlpsol = ca.nlpsol

    def spy(name, plugin, prob, opts):
        made[opts.get("hess_lag") is not None] = real_nlpsol(name, plugin, prob, opts)
        return made[opts.get("hess_lag") is not None]

    monkeypatch.setattr(ca, "nlpsol", spy)
    for kind in ("structured", "casadi"):
        with pytest.raises(RuntimeError, match="did not converge"):
            real(**problem, derivatives=kind)
    solvers = {"structured": (made[True], None), "casadi": (made[False], None)}
    assert _compare(solvers, draws=2) < 1e-12


def test_compiled_function_gives_the_virtual_machines_numbers():
    x = ca.SX.sym("x", 3)
    e = ca.vertcat(ca.tanh(x[0] / x[2]) * ca.sqrt(x[1] ** 2 + 1), ca.sin(x[0]) ** 3 - x[1] * x[2])
    f = ca.Function("f", [x], [ca.jacobian(e, x)])
    g = compiled.jit(f)
    if compiled.compiler() is None:
        pytest.skip("no C compiler: jit returns the function itself")
    assert g is not f and compiled.jit(f) is g          # compiled once, then reused
    pts = np.random.default_rng(2).normal(size=(3, 50))
    pts[2] += 3.0
    assert np.array_equal(np.array(f.map(50)(pts)), np.array(g.map(50)(pts)))


def test_solve_trapezoidal_rejects_unknown_derivatives_and_wrong_parameters():
    x, u, w = ca.SX.sym("x", 1), ca.SX.sym("u", 1), ca.SX.sym("w", 0)
    kw = dict(f=u, L=0.5 * u ** 2, x=x, u=u, w=w, t=np.linspace(0, 1, 5),
              boundary=lambda xa, xb: ca.vertcat(xa[0], xb[0] - 1.0))
    with pytest.raises(ValueError, match="derivatives must be"):
        direct.solve_trapezoidal(**kw, derivatives="finite differences")
    with pytest.raises(ValueError, match="P has 1 values for the 2 parameters"):
        direct.solve_trapezoidal(**kw, p=ca.SX.sym("p", 2), P=[1.0])
