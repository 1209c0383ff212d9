"""A compiled canonical system for :func:`rollingrobots.second_order.jacobi_fields`: the field,
CasADi's exact Jacobian and the variational equations in one compiled call (an option added
beside the callables; the same DOP853 run and checks).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from rollingrobots.compiled import Buffered
from rollingrobots.second_order import ATOL, RTOL, JacobiFlow, _check_tolerances, _finite, _horizon
from rollingrobots.so3 import is_rotation

__all__ = ["CompiledSystem", "compile_system"]


class CompiledSystem:
    """A canonical system, its Jacobian and the variational equations of :func:`rollingrobots.second_order.jacobi_fields`
    compiled into one CasADi ``Function`` of the whole integrated vector (:func:`rollingrobots.second_order_compiled.compile_system`).

    ``function(Y)`` returns Y' for Y = (x, p, Phi) on R^n or (R, y, p, Phi) on SO(3) x R^k (R and
    the (2n, 2n) fundamental matrix Phi row by row, the layout of :class:`rollingrobots.second_order.JacobiFlow`);
    ``jacobian_at(w, R=None)`` the matrix A of the variational equations at w = (x, p) or
    (y, p), the chart's term included (for tests); ``n`` and ``group`` (None, ``"left"`` or
    ``"right"``) as in :class:`rollingrobots.second_order.JacobiFlow`.
    """

    def __init__(self, function, jacobian_function, n: int, group):
        self.function, self.jacobian_function, self.n, self.group = function, jacobian_function, n, group
        # CasADi's buffer interface, without the conversion to and from its matrix type (~80 us
        # a call, against ~30 us of work)
        self._call = Buffered(function)

    def rhs(self, t, Y):
        """Y' at Y (a new array; t unused: the book's canonical systems are autonomous)."""
        return self._call.nonzeros(Y)[0]

    def compiled_jacobi_fields(self, x0, p0, T, **options) -> JacobiFlow:
        """:func:`rollingrobots.second_order.jacobi_fields` of this system (it calls this)."""
        return _compiled_fields(self, x0, p0, T, **options)

    def jacobian_at(self, w, R=None):
        """A (2n, 2n) at w = (x, p), or at (R, w = (y, p)) on SO(3) x R^k."""
        w = _finite(w, "w").ravel()
        if self.group is None:
            return np.asarray(self.jacobian_function(w))
        return np.asarray(self.jacobian_function(_finite(R, "R").ravel(), w))


def compile_system(field, n, *, group=None, trivialisation="left") -> CompiledSystem:
    """The canonical system ``field`` and its variational equations as one CasADi Function, for
    :func:`rollingrobots.second_order.jacobi_fields` (pass the result as its ``field``).

    ``field`` takes and returns CasADi SX columns: on R^n (``group=None``) ``field(x, p) ->
    (x', p')``; on SO(3) x R^k (``group="SO3"``, n = 3 + k) ``field(R, y, p) -> (omega, y', p')``
    with R a 3 x 3 SX matrix and the trivialisation as in :func:`rollingrobots.second_order.jacobi_fields`.  The Jacobian is
    CasADi's exact derivative of ``field`` (in xi through R varied as Exp(xi) R or R Exp(xi) to
    first order), with the chart's own term -/+ hat(omega) xi: the same linearised system as
    :func:`rollingrobots.second_order.jacobi_fields` integrates from a callable ``field`` and ``jacobian``, without the
    Python work per right-hand side (one compiled call instead of the field, the Jacobian and
    A Phi assembled in NumPy).  DOP853, its tolerances and the flow it returns are the same.

    >>> import numpy as np
    >>> from rollingrobots.second_order import jacobi_fields
    >>> sys_ = compile_system(lambda x, p: (-p, x), 1)       # the harmonic oscillator
    >>> flow = jacobi_fields(sys_, [0.0], [1.0], np.pi / 2)
    >>> dx, dp = flow.variations(np.pi / 2)
    >>> round(float(dx[0, 0]), 9), flow.jacobian
    (-1.0, 'compiled (CasADi)')
    """
    import casadi as ca

    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1 \
            or (group is not None and n < 3):
        raise ValueError(f"n = {n!r} is out of range (valid: an integer >= 1; >= 3 on SO(3) x R^k)")
    if group not in (None, "SO3"):
        raise ValueError(f"group = {group!r} is out of range (valid: None or 'SO3')")
    if trivialisation not in ("left", "right"):
        raise ValueError(f"trivialisation = {trivialisation!r} is out of range (valid: 'left', 'right')")
    n = int(n)
    m = 2 * n
    if group is None:
        Y = ca.SX.sym("Y", m + m * m)
        w = Y[:m]
        dx, dp = field(w[:n], w[n:])
        head = ca.vertcat(ca.vec(dx), ca.vec(dp))
        A = ca.jacobian(head, w)
        jac_args = [w]
    else:
        Y = ca.SX.sym("Y", 6 + m + m * m)
        R = ca.reshape(Y[:9], 3, 3).T                 # numpy's row-by-row ravel
        w = Y[9:6 + m]
        xi = ca.SX.sym("xi", 3)
        E = ca.SX.eye(3) + ca.skew(xi)                # Exp(xi) to first order
        om_, dy_, dp_ = field(E @ R if trivialisation == "right" else R @ E, w[:n - 3], w[n - 3:])
        v_xi = ca.vertcat(ca.vec(om_), ca.vec(dy_), ca.vec(dp_))
        at0 = ca.SX.zeros(3)
        v = ca.substitute(v_xi, xi, at0)
        A = ca.substitute(ca.horzcat(ca.jacobian(v_xi, xi), ca.jacobian(v_xi, w)), xi, at0)
        om = v[:3]
        chart = ca.skew(om) if trivialisation == "right" else -ca.skew(om)
        A = A + ca.diagcat(chart, ca.SX.zeros(m - 3, m - 3))
        dR = ca.skew(om) @ R if trivialisation == "right" else R @ ca.skew(om)
        head = ca.vertcat(ca.vec(dR.T), v[3:])
        jac_args = [Y[:9], w]
    if head.numel() != Y.numel() - m * m:
        raise ValueError(f"field returned {head.numel() - (6 if group else 0)} entries "
                         f"(valid: {m - (3 if group else 0)} for n = {n})")
    Phi = ca.reshape(Y[Y.numel() - m * m:], m, m).T
    fn = ca.Function("jacobi_rhs", [Y], [ca.vertcat(head, ca.vec((A @ Phi).T))])
    jf = ca.Function("jacobi_A", jac_args, [A])
    return CompiledSystem(fn, jf, n, None if group is None else trivialisation)


def _compiled_fields(system: CompiledSystem, x0, p0, T, *, jacobian, R0, trivialisation, rtol, atol):
    """:func:`rollingrobots.second_order.jacobi_fields` for a :class:`rollingrobots.second_order_compiled.CompiledSystem` (same checks, same DOP853 run)."""
    if jacobian is not None:
        raise ValueError("jacobian given with a compiled system (valid: None; its Jacobian is "
                         "compiled with it)")
    T = _horizon(T)
    _check_tolerances(rtol, atol)
    p0 = _finite(p0, "p0").ravel()
    x0 = _finite(x0, "x0").ravel()
    n = system.n
    if p0.size != n:
        raise ValueError(f"p0 has {p0.size} entries (valid: n = {n}, the compiled system's)")
    if system.group is None:
        if R0 is not None:
            raise ValueError("R0 given for a system compiled on R^n (valid: None)")
        if x0.size != n:
            raise ValueError(f"x0 has {x0.size} entries and p0 {n} (valid: the same number, >= 1)")
        z0 = np.concatenate([x0, p0])
    else:
        if trivialisation != system.group:
            raise ValueError(f"trivialisation = {trivialisation!r} is out of range (valid: "
                             f"{system.group!r}, the compiled system's)")
        R0 = _finite(R0, "R0") if R0 is not None else None
        if R0 is None or R0.shape != (3, 3) or not is_rotation(R0, atol=1e-9):
            shown = None if R0 is None else R0.tolist()
            raise ValueError(f"R0 = {shown!r} is out of range (valid: a rotation matrix, 3 x 3)")
        if x0.size != n - 3:
            raise ValueError(f"x0 (y) has {x0.size} entries and p0 {n} (valid: len(p0) = 3 + len(y))")
        z0 = np.concatenate([R0.ravel(), x0, p0])

    def rhs(t, Y):
        d = system.rhs(t, Y)
        if not np.all(np.isfinite(d)):
            raise ValueError(f"the canonical system is not finite at t = {t!r} (valid: finite "
                             f"field and Jacobian along the extremal)")
        return d

    sol = solve_ivp(rhs, (0.0, T), np.concatenate([z0, np.eye(2 * n).ravel()]), method="DOP853",
                    rtol=RTOL if rtol is None else rtol, atol=ATOL if atol is None else atol,
                    dense_output=True)
    if not sol.success:
        raise RuntimeError(f"the Jacobi fields did not integrate to T = {T}: {sol.message}")
    return JacobiFlow(sol=sol.sol, T=T, n=n, group=system.group, steps=np.asarray(sol.t),
                      jacobian="compiled (CasADi)")
