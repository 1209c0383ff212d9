"""Numerical side of the disk's controlled equations (3.28): evaluate the generated TPBVP on a mesh.

``DiskProblem`` bundles the physical parameters (a :class:`~rollingrobots.ball.parameters.BallParameters` whose rails lie in the
body e1-e3 plane) and the weights of (3.10); :meth:`DiskProblem.rhs` and :meth:`DiskProblem.jacobian`
take y of shape (4n + 4, N) (the layout of ``scipy.integrate.solve_bvp``) and evaluate the
generated functions on all nodes at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rollingrobots.ball.parameters import BallParameters
from rollingrobots.generated import disk_control_n2 as gen2

__all__ = ["DiskProblem"]


@dataclass(frozen=True)
class DiskProblem:
    params: BallParameters
    gamma: tuple
    alpha: float = 0.0
    beta: float = 0.0
    delta: float = 0.0
    z_a: float = 0.0
    phi_a: float = 0.0
    Fe1: float = 0.0

    def __post_init__(self):
        if self.params.n != 2:
            raise ValueError(f"the generated disk module is for n = 2 masses; got n = {self.params.n}")
        probe = np.linspace(0, 2 * np.pi, 17)
        for i, rail in enumerate(self.params.rails):
            if np.max(np.abs(rail.zeta(probe)[:, 1])) > 1e-12:
                raise ValueError(f"disk rail {i} leaves the body e1-e3 plane (nonzero e2 component)")
        if len(self.gamma) != 2 or not all(g > 0 for g in self.gamma):
            raise ValueError(f"gamma = {list(self.gamma)} must be two positive weights (regularity, (3.25))")

    @property
    def vector(self) -> np.ndarray:
        p = self.params
        return np.array([p.r, p.g, p.d[1], p.m0, *p.masses, p.zeta0[0], p.zeta0[2], *self.gamma, self.alpha,
                         self.beta, self.delta, self.z_a, self.phi_a, self.Fe1])

    def rails_at(self, theta) -> list:
        """Z0..Z4 of shape (N, 2, 2): derivatives of (zeta_1, zeta_3) of each rail at theta (N, 2)."""
        theta = np.atleast_2d(theta)
        return [np.stack([rail.derivative(theta[:, i], k)[:, [0, 2]] for i, rail in enumerate(self.params.rails)], 1)
                for k in range(5)]

    def _args(self, y, z_d):
        y = np.asarray(y, float)
        Y = y.T                                  # (N, 4n + 4)
        Z = self.rails_at(Y[:, :2])
        return Y, Z, np.broadcast_to(np.asarray(z_d, float), Y.shape[:1])

    def rhs(self, y, z_d=0.0):
        """(3.28) at every node: y (4n + 4, N) -> (4n + 4, N)."""
        Y, Z, zd = self._args(y, z_d)
        return gen2.tpbvp_rhs(Y, *Z, self.vector, zd).T

    def jacobian(self, y, z_d=0.0):
        """d rhs / d y at every node: (4n + 4, 4n + 4, N), as ``solve_bvp``'s ``fun_jac`` wants."""
        Y, Z, zd = self._args(y, z_d)
        return np.moveaxis(gen2.tpbvp_jacobian(Y, *Z, self.vector, zd), 0, -1)

    def control(self, y, z_d=0.0):
        Y, Z, zd = self._args(y, z_d)
        return gen2.optimal_control(Y, Z[0], Z[1], self.vector, zd).T

    def regular_hamiltonian(self, y, z_d=0.0):
        Y, Z, zd = self._args(y, z_d)
        return gen2.regular_hamiltonian(Y, Z[0], Z[1], Z[2], self.vector, zd)
