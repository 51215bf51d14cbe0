"""Where the error is measured: joint space (controller 1, eq 46) or task
space (controllers 2 and 3, eqs 15 and 22).

A space turns a measurement into the tracking error e, its rate de and the
reference acceleration, and maps a commanded acceleration of its own space to
joint space. Kinematics use the *estimated* link lengths (paper 4.1).
"""
from __future__ import annotations

import numpy as np

from ..kinematics import jacobian, jacobian_dot
from ..linalg import matvec, solve2
from ..trajectory import joint_reference

VELOCITY_SOURCES = ("difference", "jacobian")


class JointSpace:
    """e_theta = theta_d - theta with theta_d = IK(x_d) under the estimated lengths (eq 46)."""

    name = "joint"

    def __init__(self, trajectory, lengths, elbow: str = "up"):
        self.trajectory = trajectory
        self.lengths = lengths          # callable t -> (l1, l2)
        self.elbow = elbow

    def reset(self) -> None:
        pass

    def errors(self, t, meas, dt):
        th_d, dth_d, ddth_d = joint_reference(self.lengths(t), self.trajectory.sample(t), self.elbow)
        return th_d - meas.theta, dth_d - meas.dtheta, ddth_d, {"theta_d": th_d}

    def to_joint(self, t, accel, meas) -> np.ndarray:
        return accel


class TaskSpace:
    """e = x_d - x with x the measured end-effector position (eq 11).

    dx: `velocity_source="difference"`: backward difference of the measured x
    over one period (captures what the sensor sees, including motion that the
    estimated kinematics cannot explain); "jacobian": J_hat(theta) dtheta.
    At the first step the difference has no history and J_hat dtheta is used.
    """

    name = "task"

    def __init__(self, trajectory, lengths, velocity_source: str = "difference"):
        if velocity_source not in VELOCITY_SOURCES:
            raise ValueError(f"velocity_source must be one of {', '.join(VELOCITY_SOURCES)}; got {velocity_source!r}")
        self.trajectory = trajectory
        self.lengths = lengths
        self.velocity_source = velocity_source
        self.reset()

    def reset(self) -> None:
        self._x_prev = None

    def errors(self, t, meas, dt):
        """dt: the time since the previous measurement."""
        x_d, dx_d, ddx_d = self.trajectory.sample(t)
        x = np.asarray(meas.x, float)
        if self.velocity_source == "difference" and self._x_prev is not None:
            dx = (x - self._x_prev) / dt
        else:
            dx = matvec(jacobian(self.lengths(t), meas.theta), meas.dtheta)
        self._x_prev = x.copy()
        return x_d - x, dx_d - dx, ddx_d, {"x_d": x_d, "dx": dx}

    def to_joint(self, t, accel, meas) -> np.ndarray:
        """J_hat^-1 (accel - J_hat_dot dtheta), eqs 6, 15, 22."""
        lengths = self.lengths(t)
        jd = matvec(jacobian_dot(lengths, meas.theta, meas.dtheta), meas.dtheta)
        return solve2(jacobian(lengths, meas.theta), accel - jd)
