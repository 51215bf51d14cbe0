"""Reference trajectories in task space.

A trajectory is any object with `sample(t) -> (x_d, dx_d, ddx_d)` (each a
length-2 array) and a `period` (s, or None). Adding a trajectory is one small
class; `circle()` is the paper's eq 45.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Protocol, Tuple

import numpy as np

from .kinematics import inverse_kinematics, jacobian, jacobian_dot
from .linalg import matvec, solve2
from .validation import require_positive, require_vector

Sample = Tuple[np.ndarray, np.ndarray, np.ndarray]


class Trajectory(Protocol):
    period: float | None

    def sample(self, t: float) -> Sample: ...


@dataclasses.dataclass(frozen=True)
class Circle:
    """x_d = centre + radius [cos(omega t + phase), sin(omega t + phase)]."""

    centre: Tuple[float, float] = (1.0, 1.0)
    radius: float = 0.6
    omega: float = math.pi / 5.0
    phase: float = 0.0

    def __post_init__(self):
        require_vector("centre", self.centre, 2)
        require_positive("radius", self.radius)
        require_positive("omega", self.omega)

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    def sample(self, t: float) -> Sample:
        a = self.omega * t + self.phase
        c, s = math.cos(a), math.sin(a)
        r, w = self.radius, self.omega
        x = np.array([self.centre[0] + r * c, self.centre[1] + r * s])
        dx = np.array([-r * w * s, r * w * c])
        ddx = np.array([-r * w * w * c, -r * w * w * s])
        return x, dx, ddx


def circle(centre=(1.0, 1.0), radius: float = 0.6, omega: float = math.pi / 5.0, phase: float = 0.0) -> Circle:
    """The paper's desired circle, eq 45 (period 10 s)."""
    return Circle(tuple(float(c) for c in centre), float(radius), float(omega), float(phase))


def joint_reference(lengths, sample: Sample, elbow: str = "up") -> Sample:
    """Map a task-space sample to joint space with the given kinematics.

    theta_d = IK(x_d); dtheta_d = J^-1 dx_d; ddtheta_d = J^-1 (ddx_d - Jdot dtheta_d)
    (eqs 4-6 applied to the reference). Used by controller 1 (eq 46).
    """
    x, dx, ddx = sample
    th = inverse_kinematics(lengths, x, elbow)
    J = jacobian(lengths, th)
    dth = solve2(J, dx)
    ddth = solve2(J, ddx - matvec(jacobian_dot(lengths, th, dth), dth))
    return th, dth, ddth
