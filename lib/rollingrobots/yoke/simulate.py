"""Simulation of the yoke-pendulum robot on SO(3) x R^n: fixed-step RKMK4 or the adaptive RKMK 8(5, 3).

State: R_S (rotation, updated by exponentials), and y = (theta_Y, theta_P, Omega_S (3, body frame),
theta_Y', theta_P', x, y, W) with W(t) = int (k_S |Omega_S|^2 + k_Y theta_Y'^2 + k_P theta_P'^2
- tau_Y theta_Y' - tau_P theta_P') dt, the energy dissipated minus the motors' work, so that
E(t) + W(t) is constant along exact solutions (the energy balance the tests check).

``equations`` chooses the accelerations: ``"paper"`` (default), the paper's (110) by matrix calculus
(:mod:`rollingrobots.yoke.euler_poincare`, its plain-Python generated backend: ~12x faster per call), or
``"lagrange-dalembert"``, the book's independent route (:mod:`rollingrobots.yoke.lagrange_dalembert`).
The two agree to 1e-15 at random states (tests/test_fiori_euler_poincare.py) and along whole runs.

``pairing`` chooses the reading of the torques in (42)/(85) (Fiori Sec. 3, 5.2-5.3):

* ``"physical"`` (default): the printed k_S, k_Y, k_P and tau_Y, tau_P are physical couples
  (N m s/rad, N m): friction -k_S omega_S on the shell, tau_Y - k_Y theta_Y', tau_P - k_P theta_P'
  at the joints;
* ``"trace"``: the paper's matrices -k_S Omega_S, tau_Y - k_Y Omega_Y, ... paired with the trace
  inner product <A, B> = tr(A^T B), under which the matrix T = tau Sigma does the virtual work
  2 tau d(theta): every friction coefficient and every motor torque is multiplied by
  ``PAIRING_FACTOR["trace"] = 2`` before it enters (110) (:func:`effective_forces`).

``method``: ``"rkmk4"`` (fixed steps, segment by segment between torque switching times) or
``"adaptive"`` (:func:`rollingrobots.liegroup_adaptive.rkmk_adaptive`, error control, stepping onto
the switching times, output on the uniform grid by its continuous extension).
:func:`simulate_dop853` integrates the same right-hand side (:func:`right_hand_side`) in vector
form with SciPy's DOP853 (R_S as nine numbers): the reference solution and the benchmark.
"""

from __future__ import annotations

import numpy as np

from rollingrobots.liegroup import rkmk4
from rollingrobots.liegroup_adaptive import rkmk_adaptive
from rollingrobots.progress import progress as _bar
from rollingrobots.yoke import euler_poincare as EP
from rollingrobots.yoke import lagrange_dalembert as LD

__all__ = ["simulate", "simulate_dop853", "right_hand_side", "effective_forces", "derivation", "energies", "EQUATIONS",
           "PAIRINGS", "PAIRING_FACTOR", "METHODS"]

EQUATIONS = ("paper", "lagrange-dalembert")
PAIRINGS = ("physical", "trace")
#: the factor applied to (k_S, k_Y, k_P) and (tau_Y, tau_P) before they enter (110), per reading
PAIRING_FACTOR = {"physical": 1.0, "trace": 2.0}
METHODS = ("rkmk4", "adaptive")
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


def effective_forces(k, tau, pairing: str = "physical"):
    """``(k_S, k_Y, k_P), (tau_Y, tau_P)`` as physical couples under the reading ``pairing`` of (85):
    the printed values times ``PAIRING_FACTOR[pairing]`` (1 physical, 2 trace).

    >>> effective_forces((0.08, 0.02, 0.05), (0.05, 0.0), "trace")
    ((0.16, 0.04, 0.1), (0.1, 0.0))
    >>> effective_forces((0.08, 0.02, 0.05), (0.05, 0.0), "matrix")
    Traceback (most recent call last):
    ...
    ValueError: pairing = 'matrix' is out of range (valid: physical, trace)
    """
    if pairing not in PAIRING_FACTOR:
        raise ValueError(f"pairing = {pairing!r} is out of range (valid: {', '.join(PAIRINGS)})")
    c = PAIRING_FACTOR[pairing]
    return tuple(c * float(x) for x in k), tuple(c * float(x) for x in tau)


def right_hand_side(p, *, k=(0.0, 0.0, 0.0), tau=lambda t: (0.0, 0.0), pairing: str = "physical",
                    equations: str = "paper"):
    """``f(t, R_S, y) -> (w, y')`` for the integrators of :mod:`rollingrobots.liegroup` and
    :mod:`rollingrobots.liegroup_adaptive`: w = R_S Omega_S the spatial angular velocity, y as in the
    module docstring (10 entries), ``tau(t) -> (tau_Y, tau_P)`` the printed torques, ``k`` the printed
    friction coefficients; both are scaled by the reading ``pairing`` (:func:`effective_forces`)."""
    acc, _ = derivation(equations)
    k_eff, _ = effective_forces(k, (0.0, 0.0), pairing)
    c = PAIRING_FACTOR[pairing]

    def f(t, R, y):
        tY, tP, W, dY, dP = y[0], y[1], y[2:5], y[5], y[6]
        t_Y, t_P = tau(t)
        tq = (c * t_Y, c * t_P)
        a = acc(p, R, tY, tP, W, dY, dP, k_eff, tq)
        w = R @ W
        yd = np.empty(10)                                 # (np.r_ would cost a fifth of the call)
        yd[0], yd[1], yd[2:5], yd[5], yd[6] = dY, dP, a["Omega_S_dot"], a["theta_Y_ddot"], a["theta_P_ddot"]
        yd[7], yd[8] = p.r * w[1], -p.r * w[0]
        yd[9] = k_eff[0] * W @ W + k_eff[1] * dY**2 + k_eff[2] * dP**2 - tq[0] * dY - tq[1] * dP
        return w, yd

    return f


def energies(p, R, Y, equations: str = "paper") -> np.ndarray:
    """E(t) along a run: R (m, 3, 3) and Y (m, >= 7) as in the module docstring.  The paper's E (101)
    is evaluated for all m states in one call of the generated array function (the same expression
    as :func:`rollingrobots.yoke.euler_poincare.energy`, whose scalar form a loop would call m times);
    the Lagrange-d'Alembert one state by state.

    >>> from rollingrobots.yoke.lagrangian import YokeParameters
    >>> p = YokeParameters(m_S=2, r=0.3, m_b=2, b=0.2, m_h=5, h=0.5, m_P=1, l=0.2)
    >>> R = np.stack([np.eye(3), np.diag([1.0, -1.0, -1.0])])
    >>> Y = np.array([[0.1, 0.2, 0.3, -0.1, 0.2, 0.5, -0.4],
    ...               [0.0, 1.0, 0.0, 0.0, 1.0, 0.0, 2.0]])
    >>> one = [EP.energy(p, R[i].T @ E_Z, *Y[i, :2], Y[i, 2:5], *Y[i, 5:7])
    ...        for i in range(2)]
    >>> bool(np.allclose(energies(p, R, Y), one, rtol=1e-14, atol=0))
    True
    >>> # the independent Lagrange-d'Alembert route's energy at the same states
    >>> ld = energies(p, R, Y, "lagrange-dalembert")
    >>> bool(np.allclose(energies(p, R, Y), ld, rtol=1e-13, atol=0))
    True
    """
    from rollingrobots.generated import yoke_euler_poincare as gen

    if equations == "paper":
        gamma = R[:, 2, :]                                   # R^T e_z, row by row
        return gen.energy(np.concatenate([gamma, Y[:, :7]], axis=1), p.as_array())
    energy = derivation(equations)[1]
    return np.array([energy(p, R[i], Y[i, 0], Y[i, 1], Y[i, 2:5], Y[i, 5], Y[i, 6]) for i in range(len(R))])


def _result(p, t, R, Y, equations):
    E = np.full(len(t), np.nan) if equations is None else energies(p, R, Y, equations)
    return {"t": t, "R_S": R, "theta_Y": Y[:, 0], "theta_P": Y[:, 1], "omega_S": Y[:, 2:5], "theta_Y_dot": Y[:, 5],
            "theta_P_dot": Y[:, 6], "q": np.column_stack([Y[:, 7:9], np.full(len(t), p.r)]), "energy": E,
            "dissipated_minus_work": Y[:, 9]}


def _check_run(T, n_steps):
    if not (np.isfinite(T) and T > 0):
        raise ValueError(f"T = {T!r} is out of range (valid range: T > 0)")
    if int(n_steps) != n_steps or n_steps < 1:
        raise ValueError(f"n_steps = {n_steps!r} is out of range (valid range: integer >= 1)")


def simulate_dop853(p, R0, theta_Y0, theta_P0, Omega_S0=(0.0, 0.0, 0.0), thd_Y0=0.0, thd_P0=0.0, *, T: float,
                    n_steps: int, k=(0.0, 0.0, 0.0), tau=lambda t: (0.0, 0.0), xy0=(0.0, 0.0),
                    pairing: str = "physical", rtol: float = 1e-12, atol: float = 1e-14,
                    equations: str = "paper", record_energy: bool = True, scipy_method: str = "DOP853") -> dict:
    """The same motion by SciPy's DOP853 (or ``scipy_method``, e.g. ``"RK45"``) on the vector form
    (R_S' = [[w]] R_S as nine numbers), the same
    :func:`right_hand_side`, segment by segment between ``tau.switch_times``; output on the uniform grid
    of ``n_steps`` intervals.  The result as :func:`simulate` (``R_S`` is not re-orthonormalized) plus
    ``nfev``.  Raises ``RuntimeError`` with SciPy's message if a segment fails."""
    from scipy.integrate import solve_ivp

    _check_run(T, n_steps)
    f = right_hand_side(p, k=k, tau=tau, pairing=pairing, equations=equations)
    cuts = sorted({0.0, float(T), *(float(c) for c in getattr(tau, "switch_times", ()) if 0.0 < c < T)})
    grid = T * np.arange(n_steps + 1) / n_steps
    z = np.r_[np.asarray(R0, float).ravel(), theta_Y0, theta_P0, np.asarray(Omega_S0, float), thd_Y0, thd_P0, xy0,
              0.0]
    ts, zs, nfev, start = [grid[:1]], [z[None]], 0, z
    for a, b in zip(cuts[:-1], cuts[1:]):
        b_in = np.nextafter(b, a)

        def fun(t, zz):
            R = zz[:9].reshape(3, 3)
            w, v = f(min(t, b_in), R, zz[9:])
            hw = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
            out = np.empty(19)
            out[:9], out[9:] = (hw @ R).ravel(), v
            return out

        inside = grid[(grid > a) & (grid <= b)]
        on_grid = len(inside) > 0 and inside[-1] == b
        t_ask = inside if on_grid else np.r_[inside, b]      # the segment's end state starts the next
        sol = solve_ivp(fun, (a, b), start, method=scipy_method, rtol=rtol, atol=atol, t_eval=t_ask)
        if sol.status != 0:
            raise RuntimeError(f"{scipy_method} failed on [{a}, {b}]: {sol.message}")
        nfev += sol.nfev
        start = sol.y[:, -1]
        ts.append(inside), zs.append(sol.y.T[:len(inside)])
    t, Z = np.concatenate(ts), np.concatenate(zs)
    R = Z[:, :9].reshape(-1, 3, 3)
    out = _result(p, t, R, Z[:, 9:], equations if record_energy else None)
    out["nfev"] = nfev
    return out


def simulate(p, R0, theta_Y0, theta_P0, Omega_S0=(0.0, 0.0, 0.0), thd_Y0=0.0, thd_P0=0.0, *, T: float, n_steps: int,
             k=(0.0, 0.0, 0.0), tau=lambda t: (0.0, 0.0), xy0=(0.0, 0.0), equations: str = "paper",
             pairing: str = "physical", method: str = "rkmk4", rtol: float = 1e-10, atol: float = 1e-12,
             record_energy: bool = True, pair: str = "DOP853") -> dict:
    """Integrate from the given state for time T; ``tau(t)`` -> (tau_Y, tau_P), the printed torques.

    ``method="rkmk4"``: n_steps RKMK4 steps.  A piecewise-constant ``tau`` that lists its ``switch_times``
    (:func:`~rollingrobots.yoke.simulations.torque_schedule` does) is integrated segment by segment, so
    that no step straddles a jump of the right-hand side (which would cost RKMK4 its order); each
    segment gets the step nearest to T / n_steps.
    ``method="adaptive"``: :func:`~rollingrobots.liegroup_adaptive.rkmk_adaptive` at ``rtol``, ``atol``,
    stepping onto ``tau.switch_times``, with the embedded ``pair`` (``"DOP853"`` or ``"RK45"``); the
    output is on the uniform grid of n_steps intervals, and the
    result has ``stats`` (evaluations of (110), accepted and rejected steps, step ends).
    ``pairing``: ``"physical"`` or ``"trace"`` (the module docstring; :func:`effective_forces`).
    ``record_energy=False``: skip E(t) (``energy`` is NaN), for timing the integration alone.
    """
    _check_run(T, n_steps)
    if method not in METHODS:
        raise ValueError(f"method = {method!r} is out of range (valid: {', '.join(METHODS)})")
    effective_forces(k, (0.0, 0.0), pairing)                 # validates the pairing
    derivation(equations)                                    # validates the equations
    energy = equations if record_energy else None            # what _result evaluates E(t) by
    cuts = sorted({0.0, float(T), *(float(c) for c in getattr(tau, "switch_times", ()) if 0.0 < c < T)})
    y0 = np.r_[theta_Y0, theta_P0, np.asarray(Omega_S0, float), thd_Y0, thd_P0, xy0, 0.0]
    R0 = np.asarray(R0, float)
    # a long run shows its progress on stderr (silent unless stderr is a terminal); the integrators
    # take no callback, so the bar reads the time of the right-hand side's evaluations
    bar = _bar(total=int(n_steps), desc=f"simulation ({method})", unit="step")

    def watched(f):
        if bar.disable:
            return f

        def g(t, R, y):
            if (step := min(int(t * n_steps / T + 1e-9), int(n_steps))) > bar.n:
                bar.update(step - bar.n)
            return f(t, R, y)
        return g

    if method == "adaptive":
        f = watched(right_hand_side(p, k=k, tau=tau, pairing=pairing, equations=equations))
        sol = rkmk_adaptive(f, (0.0, T), R0, y0, rtol=rtol, atol=atol, t_eval=T * np.arange(n_steps + 1) / n_steps,
                            switch_times=cuts[1:-1], pair=pair)
        bar.close()
        out = _result(p, sol.t, sol.R, sol.y, energy)
        out["stats"] = {"nfev": sol.nfev, "n_accepted": sol.n_accepted, "n_rejected": sol.n_rejected,
                        "t_steps": sol.t_steps}
        return out
    h = T / n_steps
    # switching times closer than rounding to a grid point are that grid point
    cuts = [c for i, c in enumerate(cuts) if i == 0 or c - cuts[i - 1] > 1e-9 * h]
    ts, Rs, Ys = [np.zeros(1)], [R0[None]], [y0[None]]
    for a, b in zip(cuts[:-1], cuts[1:]):
        if len(cuts) == 2:
            seg_tau = tau
        else:
            value = tuple(tau(0.5 * (a + b)))               # constant on the segment, also at its end
            seg_tau = lambda t, v=value: v                  # noqa: E731
        f = watched(right_hand_side(p, k=k, tau=seg_tau, pairing=pairing, equations=equations))
        ta, Ra, Ya = rkmk4(f, (a, b), Rs[-1][-1], Ys[-1][-1], n_steps if len(cuts) == 2 else max(1, round((b - a) / h)))
        ts.append(ta[1:])
        Rs.append(Ra[1:])
        Ys.append(Ya[1:])
    t, R, Y = np.concatenate(ts), np.concatenate(Rs), np.concatenate(Ys)
    bar.close()
    return _result(p, t, R, Y, energy)
