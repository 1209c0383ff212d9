"""Numerical side of the ball's controlled equations (3.65): the generated pieces assembled on a mesh.

At each node (vectorized over all nodes at once) with y = (x, lambda):

1. A(x) (generated), eta = A^{-1} lambda_Omega (3x3 solve);
2. pi(x, lambda, eta) (3.63) (generated);
3. b(x, pi) (generated), kappa = A^{-1} b = Omega' (3x3 solve);
4. (x', lambda') = (f, -Phi_x)(y, pi, eta, kappa) (generated).

The Jacobian d(x', lambda')/dy is assembled by the chain rule through pi, eta, kappa with the
implicit rule for the two solves: d eta = A^{-1}(d lambda_Omega - dA eta), d kappa =
A^{-1}(db - dA kappa) -- see :mod:`rollingrobots.ball.ball_control` for why this is H_x.
Arrays follow ``scipy.integrate.solve_bvp``: y of shape (2(2n+9), N).

The right-hand side and its Jacobian are each one function of a node, built from the CasADi
transcription of the generated pieces (:mod:`rollingrobots.generated.ball_control_n3_casadi`,
the same expressions and common subexpressions as the NumPy module) with the two 3x3 solves and
the chain rule, compiled once per process and mapped over the nodes
(:class:`rollingrobots.compiled.NodeMap`).  The control and Omega' use the pieces one by one.
"""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from rollingrobots.ball import paths
from rollingrobots.ball.parameters import BallParameters
from rollingrobots.compiled import NodeMap
from rollingrobots.generated import ball_control_n3 as gen
from rollingrobots.generated import ball_control_n3_casadi as gen_casadi

__all__ = ["BallProblem", "Obstacle"]

N_MASSES = 3

#: the sizes of the node functions' arguments (the ball with N_MASSES masses), by argument name
_SIZES = {"y": 2 * (2 * N_MASSES + 9), "params": 12 + 3 * N_MASSES, "u": N_MASSES, "eta": 3, "kappa": 3,
          "z_d": 2, "V_z": 2, "V_zz": 3, **{f"Z{k}": 3 * N_MASSES for k in range(5)}}


def _symbols(*names):
    """CasADi columns named as the node functions' arguments, sized by :data:`_SIZES`."""
    import casadi as ca

    return {a: ca.SX.sym(a, _SIZES[a]) for a in names}


def _node_map(name: str, args: dict, out) -> NodeMap:
    """``out`` (an SX matrix of the columns ``args``, by name) as a compiled :class:`NodeMap`
    whose output is the matrix row by row, as the NumPy module lays out its matrices, and whose
    ``params`` is the same at every node."""
    import casadi as ca

    names = list(args)
    F = ca.Function(name, list(args.values()), [ca.densify(ca.vec(out.T))], names, [name])
    return NodeMap(F, shared=[names.index("params")])


@lru_cache(maxsize=None)
def _node_function(name: str):
    """``gen_casadi.<name>`` as a :class:`rollingrobots.compiled.NodeMap` (compiled once per
    process) and its output shape.  The same expressions and CSE as ``gen.<name>``, evaluated in
    C: at the few hundred nodes of a mesh NumPy's per-operation overhead made the generated
    Jacobian cost 5 ms a call, and a single point 0.24 ms in plain Python, against 2 ms and
    0.02 ms compiled (measured on this machine; equal to rounding, tests/test_pr_ball_control.py)."""
    f = getattr(gen_casadi, name)
    args = _symbols(*inspect.signature(f).parameters)
    out = f(*args.values())
    shape = (out.shape[0],) if out.shape[1] == 1 else out.shape
    return _node_map(name, args, out), shape


def _gen(name: str, *args):
    """``gen.<name>(*args)`` (arrays with the nodes first; ``params`` one vector), compiled."""
    fn, shape = _node_function(name)
    N = args[0].shape[0]
    return fn(N, *args).reshape(N, *shape)


@lru_cache(maxsize=None)
def _node_system(which: str) -> NodeMap:
    """(3.65) at one node, ``which`` = "rhs" (its 2(2n+9) entries) or "jacobian" (d rhs / d y, row
    by row), as one compiled CasADi function of y, Z0..Z3 (Z0..Z4 for the Jacobian), params,
    z_d, V_z (and V_zz): steps 1-4 of the module's recipe and the chain rule, the same
    operations as :meth:`BallProblem._solve` and the NumPy assembly, except that the 3x3 solves
    go through A^{-1} by minors (what CasADi's ``solve`` does at 3x3; A = sum m_i hat(s_i)^2 - I is
    negative definite).  One call a mesh, with no NumPy operation a node: at the one or two nodes
    of a Magnus step (the focal and conjugate searches) the ~30 array operations of the NumPy
    assembly were most of a call."""
    import casadi as ca

    g, n, nx = gen_casadi, N_MASSES, 2 * N_MASSES + 9
    ny = 2 * nx
    args = _symbols("y", "Z0", "Z1", "Z2", "Z3", *(["Z4"] if which == "jacobian" else []), "params", "z_d",
                    "V_z", *(["V_zz"] if which == "jacobian" else []))
    y, par, zd, Vz = args["y"], args["params"], args["z_d"], args["V_z"]
    Z = [args[f"Z{k}"] for k in range(5) if f"Z{k}" in args]
    W = slice(nx + 2 * n + 4, nx + 2 * n + 7)          # lambda_Omega in y
    A = g.inertia_matrix(y, Z[0], par)
    A_inv = ca.inv(A)
    eta = A_inv @ y[W]
    pi = g.optimal_control(y, eta, Z[0], Z[1], par)
    kappa = A_inv @ g.torque(y, pi, Z[0], Z[1], Z[2], par)
    if which == "rhs":
        return _node_map(which, args, g.tpbvp_rhs_partial(y, pi, eta, kappa, *Z, par, zd, Vz))
    P = g.tpbvp_rhs_partial_jacobian(y, pi, eta, kappa, *Z, par, zd, Vz, args["V_zz"])
    A_y = g.inertia_matrix_jacobian(y, Z[0], Z[1], par)             # rows: A's entries row by row

    def dA(v):                                                      # d(A v)/dy at fixed v
        return ca.vertcat(*(sum(A_y[3 * i + k, :] * v[k] for k in range(3)) for i in range(3)))

    E = ca.SX.zeros(3, ny)
    E[:, W] = ca.SX.eye(3)
    deta = A_inv @ (E - dA(eta))
    PI = g.optimal_control_jacobian(y, eta, Z[0], Z[1], Z[2], par)
    dpi = PI[:, :ny] + PI[:, ny:] @ deta
    B = g.torque_jacobian(y, pi, *Z[:4], par)
    dkap = A_inv @ (B[:, :ny] + B[:, ny:] @ dpi - dA(kappa))
    return _node_map(which, args, P[:, :ny] + P[:, ny:ny + n] @ dpi + P[:, ny + n:ny + n + 3] @ deta
                     + P[:, ny + n + 3:] @ dkap)


@dataclass(frozen=True)
class Obstacle:
    """V_j = h_j S(|z - v_j| - rho_j) of (3.45); ``kind`` 'tanh' (3.46) or 'relu4' (3.47)."""

    center: tuple
    radius: float
    height: float
    kind: str = "tanh"
    eps: float = 0.01

    def __post_init__(self):
        if len(self.center) != 2:
            raise ValueError(f"obstacle center = {list(self.center)} must have 2 components")
        if not self.radius > 0 or not self.height >= 0 or not self.eps > 0:
            raise ValueError(f"obstacle radius = {self.radius} (> 0), height = {self.height} (>= 0), "
                             f"eps = {self.eps} (> 0) out of range")
        if self.kind not in ("tanh", "relu4"):
            raise ValueError(f"obstacle kind = {self.kind!r}; valid: 'tanh' (3.46), 'relu4' (3.47)")


@dataclass(frozen=True)
class BallProblem:
    params: BallParameters
    gamma: tuple
    alpha: float = 0.0
    beta: float = 0.0
    delta: float = 0.0
    Fe: tuple = (0.0, 0.0, 0.0)
    obstacles: tuple = field(default=())

    def __post_init__(self):
        if self.params.n != N_MASSES:
            raise ValueError(f"the generated ball module is for n = {N_MASSES} masses; got n = {self.params.n}")
        if len(self.gamma) != N_MASSES or not all(g > 0 for g in self.gamma):
            raise ValueError(f"gamma = {list(self.gamma)} must be {N_MASSES} positive weights (regularity, (3.62))")
        for name in ("alpha", "beta", "delta"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} = {getattr(self, name)} is out of range (valid range: >= 0)")

    n = N_MASSES
    nx = 2 * N_MASSES + 9

    @property
    def vector(self) -> np.ndarray:
        p = self.params
        return np.array([p.r, p.g, *p.d, p.m0, *p.masses, *p.zeta0, *self.gamma, self.alpha, self.beta, self.delta,
                         *self.Fe])

    def rails_at(self, theta) -> list:
        """Z0..Z4, each (N, n, 3): derivatives of each rail at theta (N, n)."""
        theta = np.atleast_2d(theta)
        # a rail with all its derivatives at once (cos and sin once) where it has them
        per_rail = [rail.derivatives(theta[:, i], 5) if hasattr(rail, "derivatives")
                    else [rail.derivative(theta[:, i], k) for k in range(5)]
                    for i, rail in enumerate(self.params.rails)]
        return [np.stack([d[k] for d in per_rail], 1) for k in range(5)]

    def potential(self, z):
        """V, grad V, hess V (as (11, 12, 22)) of the obstacles at z (N, 2)."""
        z = np.atleast_2d(z)
        V, G, Hs = np.zeros(len(z)), np.zeros((len(z), 2)), np.zeros((len(z), 2, 2))
        for ob in self.obstacles:
            v, g, h = paths.obstacle_derivatives(z, ob.center, ob.radius, ob.height, kind=ob.kind, eps=ob.eps)
            V, G, Hs = V + v, G + g, Hs + h
        return V, G, np.stack([Hs[:, 0, 0], Hs[:, 0, 1], Hs[:, 1, 1]], -1)

    def _nodes(self, y, z_d):
        Y = np.asarray(y, float).T                     # (N, ny)
        Z = self.rails_at(Y[:, :self.n])
        zd = np.broadcast_to(np.asarray(z_d, float), (Y.shape[0], 2))
        return Y, Z, zd

    def _solve(self, Y, Z):
        """A, eta, pi, b, kappa at the nodes."""
        par = self.vector
        A = _gen("inertia_matrix", Y, Z[0], par)
        lam_W = Y[:, self.nx + 2 * self.n + 4: self.nx + 2 * self.n + 7]
        eta = np.linalg.solve(A, lam_W[..., None])[..., 0]
        pi = _gen("optimal_control", Y, eta, Z[0], Z[1], par)
        b = _gen("torque", Y, pi, Z[0], Z[1], Z[2], par)
        kappa = np.linalg.solve(A, b[..., None])[..., 0]
        return A, eta, pi, b, kappa

    def rhs(self, y, z_d=(0.0, 0.0)):
        """(3.65) at every node: y (2(2n+9), N) -> same shape."""
        Y, Z, zd = self._nodes(y, z_d)
        _, Vz, _ = self.potential(Y[:, 2 * self.n + 7: 2 * self.n + 9])
        return _node_system("rhs")(len(Y), Y, *Z[:4], self.vector, zd, Vz).T

    def jacobian(self, y, z_d=(0.0, 0.0)):
        """d rhs / d y at every node, (ny, ny, N), by the chain rule through pi, eta, kappa."""
        Y, Z, zd = self._nodes(y, z_d)
        _, Vz, Vzz = self.potential(Y[:, 2 * self.n + 7: 2 * self.n + 9])
        J = _node_system("jacobian")(len(Y), Y, *Z, self.vector, zd, Vz, Vzz)
        return np.moveaxis(J.reshape(len(Y), self.nx * 2, self.nx * 2), 0, -1)

    def control(self, y, z_d=(0.0, 0.0)):
        Y, Z, _ = self._nodes(y, z_d)
        return self._solve(Y, Z)[2].T

    def omega_dot(self, y, z_d=(0.0, 0.0)):
        Y, Z, _ = self._nodes(y, z_d)
        return self._solve(Y, Z)[4].T

    def regular_hamiltonian(self, y, z_d=(0.0, 0.0)):
        """H^ of (3.64) at every node."""
        Y, Z, zd = self._nodes(y, z_d)
        A, eta, pi, b, kappa = self._solve(Y, Z)
        V, _, _ = self.potential(Y[:, 2 * self.n + 7: 2 * self.n + 9])
        return gen.hamiltonian(Y, pi, eta, kappa, *Z[:3], self.vector, zd, V)

    def running_cost(self, y, z_d=(0.0, 0.0)):
        Y, Z, zd = self._nodes(y, z_d)
        pi = self._solve(Y, Z)[2]
        V, _, _ = self.potential(Y[:, 2 * self.n + 7: 2 * self.n + 9])
        return gen.running_cost(Y, pi, self.vector, zd, V)
