"""Reference trajectories in task space.

A trajectory is any object with `sample(t) -> (x_d, dx_d, ddx_d)` (each a
length-2 array) and a `period` (s, or None). Adding a trajectory is one small
class; `circle()` is the paper's eq 45. `reference_samples` samples one on a
time grid: through the trajectory's `rows(times)` when it has one (Circle's is
compiled, so a controller's one-sample call is cheap and the in-process loop's
whole-run call gives the same numbers), else through `sample`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from .jit import FloatOrArray, njit, uncompiled
from .kinematics import (
    ELBOWS,
    IK_TOLERANCE,
    inverse_kinematics_kernel,
    jacobian_dot_kernel,
    jacobian_kernel,
    length_jacobian_dot_kernel,
    length_jacobian_kernel,
    out_of_reach_message,
)
from .linalg import solve2_kernel
from .signals import sample_on_grid
from .validation import require_in_range, require_positive, require_vector

Sample = tuple[np.ndarray, np.ndarray, np.ndarray]
# The estimated link lengths as a signal of time (a law's `estimated_lengths`): t, a time or an
# array of times, -> lhat: (l1_hat, l2_hat), or the rows of `length_rows` with their rates.
LengthSignal = Callable[[FloatOrArray], ArrayLike]


class Trajectory(Protocol):
    """`sample(t)` is required. Optional: `rows(times) -> (len(times), 6)`, the same numbers as
    rows (x_d, dx_d, ddx_d), which `reference_samples` then uses (a subclass that changes `sample`
    must change `rows` too)."""

    period: float | None

    def sample(self, t: float) -> Sample: ...


@dataclasses.dataclass(frozen=True)
class Circle:
    """x_d = centre + radius [cos(omega t + phase), sin(omega t + phase)]."""

    centre: tuple[float, float] = (1.0, 1.0)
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

    def _args(self):
        return self.centre[0], self.centre[1], self.radius, self.omega, self.phase

    def sample(self, t: FloatOrArray) -> Sample:
        """(x_d, dx_d, ddx_d) at t: a time (each of shape (2,)) or an array of times (t.shape + (2,))."""
        x, y, dx, dy, ddx, ddy = uncompiled(circle_sample_kernel)(*self._args(), np.asarray(t, float))
        return tuple(np.stack(np.broadcast_arrays(a, b), axis=-1) for a, b in ((x, y), (dx, dy), (ddx, ddy)))

    def rows(self, times: ArrayLike) -> np.ndarray:
        """(times.size, 6) rows (x_d, dx_d, ddx_d) at `times` (flattened), compiled."""
        times = np.ascontiguousarray(np.ravel(times), float)
        out = np.empty((times.size, 6))
        circle_rows(*self._args(), times, out)
        return out


@njit
def circle_sample_kernel(
    cx: float, cy: float, r: float, w: float, phase: float, t: FloatOrArray
) -> tuple[FloatOrArray, ...]:
    """eq 45, x_d = centre + r [cos(w t + phase), sin(w t + phase)], and its first two time
    derivatives: (x, y, dx, dy, ddx, ddy)."""
    a = w * t + phase
    c, s = np.cos(a), np.sin(a)
    return cx + r * c, cy + r * s, -r * w * s, r * w * c, -r * w * w * c, -r * w * w * s


@njit
def circle_rows(cx: float, cy: float, r: float, w: float, phase: float, times: np.ndarray, out: np.ndarray) -> None:
    """circle_sample_kernel at each of `times` (n,) into the rows of `out` (n, 6)."""
    for i in range(times.size):
        out[i, 0], out[i, 1], out[i, 2], out[i, 3], out[i, 4], out[i, 5] = circle_sample_kernel(
            cx, cy, r, w, phase, times[i]
        )


def reference_samples(trajectory: Trajectory, times: ArrayLike) -> np.ndarray:
    """(len(times), 6) rows (x_d, dx_d, ddx_d) of `trajectory` at `times`."""
    rows = getattr(trajectory, "rows", None)
    if rows is not None:
        return rows(times)
    return sample_on_grid(
        trajectory.sample,
        np.ravel(times),
        6,
        lambda parts: np.concatenate([np.asarray(v, float) for v in parts], axis=-1),
    )


# Bounds of a circle's parameters: beyond them no arm of this project's scale follows it.
CIRCLE_MAX = {"centre": 100.0, "radius": 100.0, "omega": 100.0, "phase": 100.0}  # m, m, rad/s, rad


def circle(
    centre: ArrayLike = (1.0, 1.0), radius: float = 0.6, omega: float = math.pi / 5.0, phase: float = 0.0
) -> Circle:
    """The paper's desired circle, eq 45 (period 10 s). ValueError for a value out of CIRCLE_MAX
    (|centre| element-wise, radius > 0, |omega|, |phase|)."""
    M = CIRCLE_MAX
    centre = require_vector("trajectory_centre", centre, 2, low=-M["centre"], high=M["centre"])
    radius = require_positive("trajectory_radius", radius, M["radius"])
    omega = require_in_range("trajectory_omega", omega, -M["omega"], M["omega"])
    phase = require_in_range("trajectory_phase", phase, -M["phase"], M["phase"])
    return Circle((float(centre[0]), float(centre[1])), radius, omega, phase)


@njit
def joint_reference_kernel(
    l1: FloatOrArray,
    l2: FloatOrArray,
    dl1: FloatOrArray,
    dl2: FloatOrArray,
    ddl1: FloatOrArray,
    ddl2: FloatOrArray,
    x: FloatOrArray,
    y: FloatOrArray,
    dx: FloatOrArray,
    dy: FloatOrArray,
    ddx: FloatOrArray,
    ddy: FloatOrArray,
    elbow_up: bool,
) -> tuple[FloatOrArray, ...]:
    """(theta_d, dtheta_d, ddtheta_d) components and c2 (|c2| > 1: out of reach) for a task-space
    sample under the lengths (l1, l2), which may vary in time at rates (dl1, dl2), (ddl1, ddl2):
    theta_d = IK(x_d, l), and from x_d = h(theta_d, l) (eq 3) differentiated (eqs 4-6 with the
    length terms, B = dh/dl):
    dtheta_d = J^-1 (dx_d - B dl); ddtheta_d = J^-1 (ddx_d - Jdot dtheta_d - 2 Bdot dl - B ddl)
    (dJ/dl dl dtheta equals Bdot dl, hence the 2). Constant lengths drop the length terms."""
    th1, th2, c2 = inverse_kinematics_kernel(l1, l2, x, y, elbow_up)
    j11, j12, j21, j22 = jacobian_kernel(l1, l2, th1, th2)
    b11, b12, b21, b22 = length_jacobian_kernel(th1, th2)
    w1, w2 = solve2_kernel(j11, j12, j21, j22, dx - (b11 * dl1 + b12 * dl2), dy - (b21 * dl1 + b22 * dl2))
    k11, k12, k21, k22 = jacobian_dot_kernel(l1, l2, th1, th2, w1, w2)
    n11, n12, n21, n22 = length_jacobian_dot_kernel(th1, th2, w1, w2)
    r1 = ddx - (k11 * w1 + k12 * w2) - 2.0 * (n11 * dl1 + n12 * dl2) - (b11 * ddl1 + b12 * ddl2)
    r2 = ddy - (k21 * w1 + k22 * w2) - 2.0 * (n21 * dl1 + n22 * dl2) - (b21 * ddl1 + b22 * ddl2)
    a1, a2 = solve2_kernel(j11, j12, j21, j22, r1, r2)
    return th1, th2, w1, w2, a1, a2, c2


def joint_reference(lengths: ArrayLike, sample: Sample, elbow: str = "up") -> Sample:
    """Map a task-space sample to joint space with the given kinematics (used by controller 1,
    eq 46); ValueError when x_d is out of reach. `lengths`: (..., 2) constant link lengths, or
    (..., 6) rows (l1, l2, dl1/dt, dl2/dt, d2l1/dt2, d2l2/dt2) of lengths that vary in time."""
    if elbow not in ELBOWS:
        raise ValueError(f"elbow must be one of {', '.join(ELBOWS)}; got {elbow!r}")
    rows = length_rows(lengths)
    x, dx, ddx = (np.asarray(v, float) for v in sample)
    l1, l2 = rows[..., 0], rows[..., 1]
    with np.errstate(invalid="ignore"):
        *out, c2 = uncompiled(joint_reference_kernel)(
            l1,
            l2,
            rows[..., 2],
            rows[..., 3],
            rows[..., 4],
            rows[..., 5],
            x[..., 0],
            x[..., 1],
            dx[..., 0],
            dx[..., 1],
            ddx[..., 0],
            ddx[..., 1],
            elbow == "up",
        )
    if np.any(np.abs(c2) > 1.0 + IK_TOLERANCE) or not np.all(np.isfinite(c2)):
        raise ValueError(out_of_reach_message(l1, l2, np.sqrt(x[..., 0] ** 2 + x[..., 1] ** 2)))
    th, dth, ddth = (np.stack(np.broadcast_arrays(out[i], out[i + 1]), -1) for i in (0, 2, 4))
    return th, dth, ddth


def length_rows(lengths: ArrayLike) -> np.ndarray:
    """(..., 6) rows (l1, l2, dl1, dl2, ddl1, ddl2) of link lengths given as (..., 2) constant
    lengths (rates zero) or already as (..., 6) rows: what a law takes as its estimate lhat."""
    lengths = np.asarray(lengths, float)
    if lengths.shape[-1:] == (6,):
        return lengths
    if lengths.shape[-1:] != (2,):
        raise ValueError(
            f"link lengths must be (l1, l2) or rows (l1, l2, dl1, dl2, ddl1, ddl2), got shape {lengths.shape}"
        )
    return np.concatenate([lengths, np.zeros(lengths.shape[:-1] + (4,))], axis=-1)
