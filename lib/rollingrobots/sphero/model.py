"""Numerical drivers of the Sphero kinematic model (Ohsawa Sections 2--3).

The vector field is the generated :mod:`rollingrobots.generated.sphero_kinematics`;
this module only integrates it and checks the raw constraints along the result.

>>> p = SpheroParameters.paper()
>>> round(p.c, 6)                      # rho I_s / (2 w (I_s + J)) = 0.3 / (1.6 * 6)
0.03125
>>> traj = simulate(p, constant_control(1.0, 1.0), T=5.0, n_samples=11)
>>> [round(float(v), 9) + 0.0 for v in traj.x[-1]]  # straight roll: x2 = r rho T / h
[0.0, 2.0]
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np
from scipy.integrate import solve_ivp

from rollingrobots import paths, so3
from rollingrobots.generated import sphero_kinematics as gen

__all__ = [
    "SpheroParameters",
    "Trajectory",
    "simulate",
    "constant_control",
    "slalom_control",
    "constraint_residuals",
]


@dataclass(frozen=True)
class SpheroParameters:
    """Geometry and inertia of the Sphero model (Ohsawa Sec. 2).

    r: sphere radius; rho: wheel radius; h: distance from the centre to the
    plane of the wheel contact points; w: half the track width; I_s, J:
    moments of inertia of the shell and of the electromechanical unit.
    All must be finite and positive (J may be 0: the limit of Remark 2.1).
    """

    r: float
    rho: float
    h: float
    w: float
    I_s: float
    J: float

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                raise TypeError(f"parameter {f.name} must be a real number, got {v!r}")
            if not math.isfinite(v):
                raise ValueError(f"parameter {f.name} = {v} is not finite (valid range: {_RANGES[f.name]})")
            low_ok = v >= 0 if f.name == "J" else v > 0
            if not low_ok:
                raise ValueError(f"parameter {f.name} = {v} is out of range (valid range: {_RANGES[f.name]})")
            object.__setattr__(self, f.name, float(v))

    @classmethod
    def paper(cls, **overrides) -> "SpheroParameters":
        """The parameters of Ohsawa's Fig. 5 caption (``data/ohsawa_parameters.json``), with overrides."""
        raw = {k: v for k, v in paths.load_json("ohsawa_parameters.json").items() if not k.startswith("_")}
        unknown = set(overrides) - set(raw)
        if unknown:
            raise ValueError(f"unknown parameter(s) {sorted(unknown)}; valid: {', '.join(raw)}")
        raw.update(overrides)
        return cls(**raw)

    def as_array(self) -> np.ndarray:
        """The ``params`` argument of the generated functions: (r, rho, h, w, I_s, J)."""
        return np.array([self.r, self.rho, self.h, self.w, self.I_s, self.J])

    @property
    def c(self) -> float:
        """c = rho I_s / (2 w (I_s + J)), Ohsawa (7)."""
        return float(gen.coupling_constant(self.as_array()))

    @property
    def contact_radius_mismatch(self) -> float:
        """|y_w| - r: how far the wheel contact points are from the shell (0 for a consistent geometry).

        The wheels touch the inside of the sphere, so |y_w^(i)| = sqrt(w^2 + h^2)
        should equal r.  The kinematic model never uses this relation, so it is
        reported, not enforced.
        """
        return math.hypot(self.w, self.h) - self.r

    def to_dict(self) -> dict:
        return asdict(self)


_RANGES = {"r": "r > 0", "rho": "rho > 0", "h": "h > 0 (h = 0 makes Y^T Y singular)", "w": "w > 0",
           "I_s": "I_s > 0", "J": "J >= 0"}


@dataclass
class Trajectory:
    """A solution of the kinematic control system (9), sampled at ``t``.

    Arrays: ``t`` (N), ``phi``/``u`` (N, 2), ``quat`` (N, 4, scalar first, body to
    spatial), ``R`` (N, 3, 3), ``x`` (N, 2), ``psi`` (N), ``omega`` (N, 3, spatial).
    """

    t: np.ndarray
    phi: np.ndarray
    u: np.ndarray
    quat: np.ndarray
    R: np.ndarray
    x: np.ndarray
    psi: np.ndarray
    omega: np.ndarray
    xdot: np.ndarray
    params: SpheroParameters

    def as_arrays(self) -> dict:
        return {k: getattr(self, k) for k in ("t", "phi", "u", "quat", "R", "x", "psi", "omega", "xdot")}


def constant_control(u1: float, u2: float):
    """u(t) = (u1, u2) for all t (vectorized over t)."""
    def u(t):
        t = np.asarray(t, dtype=float)
        return np.stack(np.broadcast_arrays(np.full_like(t, u1), np.full_like(t, u2)), axis=-1)
    return u


def slalom_control(mean: float = 1.0, amplitude: float = 4.0, frequency: float = 0.25):
    """u = (mean + a sin(f t), mean - a sin(f t)): constant forward speed, oscillating heading."""
    def u(t):
        t = np.asarray(t, dtype=float)
        s = amplitude * np.sin(frequency * t)
        return np.stack([mean + s, mean - s], axis=-1)
    return u


def simulate(params: SpheroParameters, control, T: float, n_samples: int = 501, *,
             phi0=(0.0, 0.0), x0=(0.0, 0.0), quat0=(1.0, 0.0, 0.0, 0.0),
             rtol: float = 1e-10, atol: float = 1e-12) -> Trajectory:
    """Integrate (9) under ``u = control(t)`` on [0, T].

    The rotation is carried as a unit quaternion (q' = 1/2 (0, omega) * q for the
    spatial angular velocity), integrated with DOP853; the norm drift is part of
    the result (``quat``) and :func:`rollingrobots.so3.quat_to_rot` refuses a drift
    above 1e-6 rather than normalising it away.  psi(0) = phi(0) = 0 is assumed by (8),
    so ``phi0`` must satisfy psi = c (phi1 - phi2) with the unit's heading measured from it.
    """
    if not (isinstance(T, (int, float)) and math.isfinite(T) and T > 0):
        raise ValueError(f"T = {T!r} is out of range (valid range: finite T > 0)")
    if int(n_samples) != n_samples or n_samples < 2:
        raise ValueError(f"n_samples = {n_samples!r} is out of range (valid range: integer >= 2)")
    p = params.as_array()

    def rhs(t, y):
        phi, q, x = y[0:2], y[2:6], y[6:8]
        u = control(t)
        om = gen.angular_velocity(phi, u, p)
        qd = 0.5 * so3.quat_multiply(np.concatenate([[0.0], om]), q)
        xd = gen.center_velocity(phi, u, p)
        return np.concatenate([u, qd, xd])

    y0 = np.concatenate([np.asarray(phi0, float), np.asarray(quat0, float), np.asarray(x0, float)])
    t_eval = np.linspace(0.0, float(T), int(n_samples))
    sol = solve_ivp(rhs, (0.0, float(T)), y0, method="DOP853", t_eval=t_eval, rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"integration of (9) failed at t = {sol.t[-1]:.6g}: {sol.message}")
    Y = sol.y.T
    phi, quat, x = Y[:, 0:2], Y[:, 2:6], Y[:, 6:8]
    u = control(sol.t)
    return Trajectory(t=sol.t, phi=phi, u=u, quat=quat, R=so3.quat_to_rot(quat), x=x,
                      psi=gen.unit_heading(phi, p), omega=gen.angular_velocity(phi, u, p),
                      xdot=gen.center_velocity(phi, u, p), params=params)


def constraint_residuals(traj: Trajectory) -> dict:
    """Maximum violations of the *raw* constraints of Sec. 2 along a trajectory.

    Computed from the physical definitions, not from (9): the ground contact
    velocity [x'; 0] + omega x (-r e3) (Sec. 2.3), the two wheel--sphere contact
    velocity mismatches omega x y_w^(i) - v_wheel^(i), the vertical angular momentum
    I_s omega_3 + J psi' (Sec. 2.4), and the SO(3) defect of R.
    """
    p = traj.params
    om, u, psi = traj.omega, traj.u, traj.psi
    dpsi = p.c * (u[:, 0] - u[:, 1])
    e3 = np.array([0.0, 0.0, 1.0])
    v_ground = np.concatenate([traj.xdot, np.zeros((len(traj.t), 1))], axis=1) + np.cross(om, -p.r * e3)
    cps, sps = np.cos(psi), np.sin(psi)
    e_psi = np.stack([-sps, cps, np.zeros_like(psi)], axis=1)
    y1 = np.stack([p.w * cps, p.w * sps, -p.h * np.ones_like(psi)], axis=1)
    y2 = np.stack([-p.w * cps, -p.w * sps, -p.h * np.ones_like(psi)], axis=1)
    v1 = np.cross(om, y1) - (p.w * dpsi - p.rho * u[:, 0])[:, None] * e_psi
    v2 = np.cross(om, y2) + (p.w * dpsi + p.rho * u[:, 1])[:, None] * e_psi
    spin = p.I_s * om[:, 2] + p.J * dpsi
    RtR = np.swapaxes(traj.R, -1, -2) @ traj.R
    return {
        "ground_contact_velocity": float(np.max(np.linalg.norm(v_ground, axis=1))),
        "wheel_contact_velocity": float(max(np.max(np.linalg.norm(v1, axis=1)), np.max(np.linalg.norm(v2, axis=1)))),
        "vertical_angular_momentum": float(np.max(np.abs(spin))),
        "so3_defect": float(np.max(np.abs(RtR - np.eye(3)))),
        "quaternion_norm_drift": float(np.max(np.abs(np.linalg.norm(traj.quat, axis=1) - 1.0))),
    }
