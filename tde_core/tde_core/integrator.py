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

One compiled kernel (`zoh_rk4`, over the formulas of
`model.forward_dynamics_kernel`) integrates a single arm (B = 1) and a batch
(theta of shape (B, 2)), so both give the same numbers.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from .jit import njit
from .model import ArmModel, ArmParams, forward_dynamics_kernel
from .signals import sample_on_grid

DEFAULT_SUBSTEPS = 10

Disturbance = None | np.ndarray | Callable[[float], np.ndarray]


@dataclasses.dataclass
class ArmState:
    """Mutable state of the arm (the `data` beside the `model`)."""

    t: float
    theta: np.ndarray
    dtheta: np.ndarray

    def copy(self) -> ArmState:
        return ArmState(self.t, np.array(self.theta, float), np.array(self.dtheta, float))


def stage_count(substeps: int) -> int:
    """RK4 evaluates the right-hand side at 2 substeps + 1 distinct times over one period."""
    return 2 * substeps + 1


def stage_times(t0: float | np.ndarray, dt: float, substeps: int) -> np.ndarray:
    """The 2 substeps + 1 times at which RK4 evaluates the right-hand side over [t0, t0 + dt]:
    t0 + j h / 2, j = 0..2 substeps, with h = dt / substeps (t0 may be an array: shape t0.shape + (2 substeps + 1,)
    for t0 of shape (..., 1))."""
    return t0 + (0.5 * (dt / substeps)) * np.arange(stage_count(substeps))


def disturbance_samples(disturbance: Disturbance, times: ArrayLike) -> np.ndarray:
    """tau_d at `times` (any shape) -> times.shape + (2,). A callable is called once on the whole
    array when it handles arrays (scenarios.disturbance_torque does), else once per time."""
    times = np.asarray(times, float)
    if disturbance is None:
        return np.zeros(times.shape + (2,))
    if not callable(disturbance):
        return np.broadcast_to(np.asarray(disturbance, float), times.shape + (2,)).copy()
    return sample_on_grid(disturbance, times, 2)


@njit
def zoh_rk4(
    mp: ArmParams,
    theta: np.ndarray,
    dtheta: np.ndarray,
    torque: np.ndarray,
    dist: np.ndarray,
    dt: float,
    substeps: int,
    scratch: np.ndarray,
) -> None:
    """Advance B arms by dt with their torques held: `substeps` classical RK4 steps, in place.

    mp: ArmModel.params; theta, dtheta, torque: (B, 2) (B = 1 for one arm); dist: (2 substeps + 1, 2)
    disturbance torques at stage_times; scratch: (3, B, 2). Each RK4 stage is evaluated for all B
    arms before the next stage: the arms are independent, so the CPU overlaps their evaluations
    (docs/performance.md, "In-process")."""
    h = dt / substeps
    k1, k2, k3 = scratch[0], scratch[1], scratch[2]
    for i in range(substeps):
        j = 2 * i
        for b in range(theta.shape[0]):
            k1[b, 0], k1[b, 1] = forward_dynamics_kernel(
                mp,
                theta[b, 0],
                theta[b, 1],
                dtheta[b, 0],
                dtheta[b, 1],
                torque[b, 0] - dist[j, 0],
                torque[b, 1] - dist[j, 1],
            )
        for b in range(theta.shape[0]):
            q1, q2, v1, v2, a1, b1 = theta[b, 0], theta[b, 1], dtheta[b, 0], dtheta[b, 1], k1[b, 0], k1[b, 1]
            k2[b, 0], k2[b, 1] = forward_dynamics_kernel(
                mp,
                q1 + 0.5 * h * v1,
                q2 + 0.5 * h * v2,
                v1 + 0.5 * h * a1,
                v2 + 0.5 * h * b1,
                torque[b, 0] - dist[j + 1, 0],
                torque[b, 1] - dist[j + 1, 1],
            )
        for b in range(theta.shape[0]):
            q1, q2, v1, v2, a1, b1 = theta[b, 0], theta[b, 1], dtheta[b, 0], dtheta[b, 1], k1[b, 0], k1[b, 1]
            a2, b2 = k2[b, 0], k2[b, 1]
            k3[b, 0], k3[b, 1] = forward_dynamics_kernel(
                mp,
                q1 + 0.5 * h * (v1 + 0.5 * h * a1),
                q2 + 0.5 * h * (v2 + 0.5 * h * b1),
                v1 + 0.5 * h * a2,
                v2 + 0.5 * h * b2,
                torque[b, 0] - dist[j + 1, 0],
                torque[b, 1] - dist[j + 1, 1],
            )
        for b in range(theta.shape[0]):
            q1, q2, v1, v2, a1, b1 = theta[b, 0], theta[b, 1], dtheta[b, 0], dtheta[b, 1], k1[b, 0], k1[b, 1]
            a2, b2, a3, b3 = k2[b, 0], k2[b, 1], k3[b, 0], k3[b, 1]
            a4, b4 = forward_dynamics_kernel(
                mp,
                q1 + h * (v1 + 0.5 * h * a2),
                q2 + h * (v2 + 0.5 * h * b2),
                v1 + h * a3,
                v2 + h * b3,
                torque[b, 0] - dist[j + 2, 0],
                torque[b, 1] - dist[j + 2, 1],
            )
            # position increments: k1q = v, k2q = v + h/2 k1v, k3q = v + h/2 k2v, k4q = v + h k3v
            dq1 = v1 + 2.0 * (v1 + 0.5 * h * a1) + 2.0 * (v1 + 0.5 * h * a2) + (v1 + h * a3)
            dq2 = v2 + 2.0 * (v2 + 0.5 * h * b1) + 2.0 * (v2 + 0.5 * h * b2) + (v2 + h * b3)
            theta[b, 0], theta[b, 1] = q1 + (h / 6.0) * dq1, q2 + (h / 6.0) * dq2
            dtheta[b, 0] = v1 + (h / 6.0) * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            dtheta[b, 1] = v2 + (h / 6.0) * (b1 + 2.0 * b2 + 2.0 * b3 + b4)


def rk4_step(
    model: ArmModel,
    state: ArmState,
    torque: ArrayLike,
    dt: float,
    substeps: int = DEFAULT_SUBSTEPS,
    disturbance: Disturbance = None,
) -> ArmState:
    """Advance `state` (theta of shape (2,), or (B, 2) for a batch) by dt with `torque` held (ZOH);
    returns a new state. `disturbance`: None, a constant (2,) or a callable t -> (2,)."""
    if int(substeps) != substeps or substeps < 1:
        raise ValueError(f"substeps must be an integer >= 1, got {substeps}")
    substeps = int(substeps)
    theta = np.array(state.theta, float)
    dtheta = np.array(state.dtheta, float)
    torque = np.asarray(torque, float)
    if disturbance is None:  # (the common case, one arm per call in the simulator node: no stage times)
        dist = np.zeros((stage_count(substeps), 2))
    else:
        dist = disturbance_samples(disturbance, stage_times(state.t, dt, substeps))
    single = theta.shape == (2,)
    theta, dtheta = theta.reshape(-1, 2), dtheta.reshape(-1, 2)
    torque = np.ascontiguousarray(
        torque.reshape(theta.shape) if torque.shape == np.shape(state.theta) else np.broadcast_to(torque, theta.shape),
        float,
    )
    zoh_rk4(model.params, theta, dtheta, torque, dist, float(dt), substeps, np.empty((3,) + theta.shape))
    if single:
        return ArmState(state.t + dt, theta[0], dtheta[0])
    return ArmState(state.t + dt, theta, dtheta)
