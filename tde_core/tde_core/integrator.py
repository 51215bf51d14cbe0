"""Fixed-step integration of eq 1 over one control period.

The torque is held constant over the period (zero-order hold, as a digital
controller applies it); the period is split into `substeps` classical RK4
steps. The disturbance torque may depend on time and is evaluated at every
RK4 stage.

Coulomb friction: `friction` is evaluated at every stage. With the default
regularised sign (ArmModel.stiction_tolerance = 0.01 rad/s) the right-hand
side is smooth and RK4 converges at 4th order in the sub-step count; with the
exact sgn (stiction_tolerance = 0, sgn(0) = 0) a sticking joint chatters
around zero velocity inside the period and convergence drops to 1st order.
tests/test_integrator.py measures both.

A single arm (theta of shape (2,)) is integrated on plain floats (fast
path); a batch (theta of shape (N, 2)) with numpy. Both evaluate the same
formulas (`model.acceleration_components`) and give the same numbers.
"""
from __future__ import annotations

import dataclasses
from typing import Callable, Union

import numpy as np

from .model import SCALAR, ArmModel, acceleration_components

DEFAULT_SUBSTEPS = 10

Disturbance = Union[None, np.ndarray, Callable[[float], np.ndarray]]


@dataclasses.dataclass
class ArmState:
    """Mutable state of the arm (the `data` beside the `model`)."""

    t: float
    theta: np.ndarray
    dtheta: np.ndarray

    def copy(self) -> "ArmState":
        return ArmState(self.t, np.array(self.theta, float), np.array(self.dtheta, float))


def rk4_step(model: ArmModel, state: ArmState, torque, dt: float,
             substeps: int = DEFAULT_SUBSTEPS, disturbance: Disturbance = None) -> ArmState:
    """Advance `state` by dt with `torque` held (ZOH); returns a new state."""
    if substeps < 1:
        raise ValueError(f"substeps must be >= 1, got {substeps}")
    theta = np.asarray(state.theta, float)
    dtheta = np.asarray(state.dtheta, float)
    torque = np.asarray(torque, float)
    scalar = theta.shape == (2,)
    xp = SCALAR if scalar else np
    if scalar:
        q1, q2, v1, v2 = (float(a) for a in (theta[0], theta[1], dtheta[0], dtheta[1]))
        tau1, tau2 = float(torque[0]), float(torque[1])
    else:
        q1, q2, v1, v2 = theta[..., 0], theta[..., 1], dtheta[..., 0], dtheta[..., 1]
        tau1, tau2 = torque[..., 0], torque[..., 1]

    def acc(t, q1, q2, v1, v2):
        u1, u2 = tau1, tau2
        if disturbance is not None:
            d = disturbance(t) if callable(disturbance) else disturbance
            d = np.asarray(d, float)
            d1, d2 = (float(d[0]), float(d[1])) if scalar else (d[..., 0], d[..., 1])
            u1, u2 = u1 - d1, u2 - d2
        return acceleration_components(model, q1, q2, v1, v2, u1, u2, xp)

    h = dt / substeps
    t0 = state.t
    for i in range(substeps):
        t = t0 + i * h
        a1, b1 = acc(t, q1, q2, v1, v2)
        a2, b2 = acc(t + 0.5 * h, q1 + 0.5 * h * v1, q2 + 0.5 * h * v2, v1 + 0.5 * h * a1, v2 + 0.5 * h * b1)
        a3, b3 = acc(t + 0.5 * h, q1 + 0.5 * h * (v1 + 0.5 * h * a1), q2 + 0.5 * h * (v2 + 0.5 * h * b1),
                     v1 + 0.5 * h * a2, v2 + 0.5 * h * b2)
        a4, b4 = acc(t + h, q1 + h * (v1 + 0.5 * h * a2), q2 + h * (v2 + 0.5 * h * b2), v1 + h * a3, v2 + h * b3)
        # position increments: k1q = v, k2q = v + h/2 k1v, k3q = v + h/2 k2v, k4q = v + h k3v
        dq1 = v1 + 2.0 * (v1 + 0.5 * h * a1) + 2.0 * (v1 + 0.5 * h * a2) + (v1 + h * a3)
        dq2 = v2 + 2.0 * (v2 + 0.5 * h * b1) + 2.0 * (v2 + 0.5 * h * b2) + (v2 + h * b3)
        q1, q2 = q1 + (h / 6.0) * dq1, q2 + (h / 6.0) * dq2
        v1 = v1 + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
        v2 = v2 + (h / 6.0) * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
    if scalar:
        return ArmState(t0 + dt, np.array([q1, q2]), np.array([v1, v2]))
    return ArmState(t0 + dt, np.stack([q1, q2], -1), np.stack([v1, v2], -1))
