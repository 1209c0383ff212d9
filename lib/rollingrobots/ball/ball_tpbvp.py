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
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rollingrobots.ball import paths
from rollingrobots.ball.parameters import BallParameters
from rollingrobots.generated import ball_control_n3 as gen

__all__ = ["BallProblem", "Obstacle"]

N_MASSES = 3

#: At most this many nodes, the generated pieces are evaluated point by point by their scalar
#: backends (``gen.<name>_scalar``, plain Python floats): at a handful of points NumPy's
#: per-operation overhead dominates, and the Jacobian's vectorised call at 2 points cost 6.6 ms
#: against about 1 ms point by point (measured on the Magnus steps of the focal search).  The
#: same expressions, equal to rounding (tests/test_pr_ball_control.py).
SCALAR_NODES = 4


def _gen(name: str, par, *args):
    """``gen.<name>(*args)`` (``args`` with the nodes first, ``par`` the parameter vector, placed
    where it stands among them as the object ``par``), point by point by its scalar backend when
    there are at most :data:`SCALAR_NODES` nodes."""
    N = args[0].shape[0]
    if N > SCALAR_NODES:
        return getattr(gen, name)(*args)
    f = getattr(gen, f"{name}_scalar")
    return np.stack([f(*(a if a is par else a[k] for a in args)) for k in range(N)])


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
        A = _gen("inertia_matrix", par, Y, Z[0], par)
        lam_W = Y[:, self.nx + 2 * self.n + 4: self.nx + 2 * self.n + 7]
        eta = np.linalg.solve(A, lam_W[..., None])[..., 0]
        pi = _gen("optimal_control", par, Y, eta, Z[0], Z[1], par)
        b = _gen("torque", par, Y, pi, Z[0], Z[1], Z[2], par)
        kappa = np.linalg.solve(A, b[..., None])[..., 0]
        return A, eta, pi, b, kappa

    def rhs(self, y, z_d=(0.0, 0.0)):
        """(3.65) at every node: y (2(2n+9), N) -> same shape."""
        Y, Z, zd = self._nodes(y, z_d)
        A, eta, pi, b, kappa = self._solve(Y, Z)
        _, Vz, _ = self.potential(Y[:, 2 * self.n + 7: 2 * self.n + 9])
        par = self.vector
        return _gen("tpbvp_rhs_partial", par, Y, pi, eta, kappa, *Z[:4], par, zd, Vz).T

    def jacobian(self, y, z_d=(0.0, 0.0)):
        """d rhs / d y at every node, (ny, ny, N), by the chain rule through pi, eta, kappa."""
        Y, Z, zd = self._nodes(y, z_d)
        par = self.vector
        A, eta, pi, b, kappa = self._solve(Y, Z)
        _, Vz, Vzz = self.potential(Y[:, 2 * self.n + 7: 2 * self.n + 9])
        ny, n = 2 * self.nx, self.n
        P = _gen("tpbvp_rhs_partial_jacobian", par, Y, pi, eta, kappa, *Z, par, zd, Vz, Vzz)
        P_y, P_u, P_eta, P_kap = P[..., :ny], P[..., ny:ny + n], P[..., ny + n:ny + n + 3], P[..., ny + n + 3:]
        A_y = _gen("inertia_matrix_jacobian", par, Y, Z[0], Z[1], par).reshape(len(Y), 3, 3, ny)
        E = np.zeros((3, ny))
        E[:, self.nx + 2 * n + 4: self.nx + 2 * n + 7] = np.eye(3)
        deta = np.linalg.solve(A, E - np.einsum("nikj,nk->nij", A_y, eta))
        PI = _gen("optimal_control_jacobian", par, Y, eta, Z[0], Z[1], Z[2], par)
        dpi = PI[..., :ny] + PI[..., ny:] @ deta
        B = _gen("torque_jacobian", par, Y, pi, *Z[:4], par)
        dkap = np.linalg.solve(A, B[..., :ny] + B[..., ny:] @ dpi - np.einsum("nikj,nk->nij", A_y, kappa))
        J = P_y + P_u @ dpi + P_eta @ deta + P_kap @ dkap
        return np.moveaxis(J, 0, -1)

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
