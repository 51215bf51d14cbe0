"""Planar 2-link kinematics: eq 3 (x = h(theta)), eq 42 (J), its time
derivative, and inverse kinematics.

Every function takes the link lengths explicitly, `lengths = (l1, l2)`, so
that the plant (true lengths) and a controller (estimated lengths, paper
section 4.1: l1 = 1.2, l2 = 1.3) use the same code. Leading batch axes
broadcast.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .jit import FloatOrArray, njit, uncompiled

ELBOWS = ("up", "down")


@njit
def forward_kinematics_kernel(
    l1: FloatOrArray, l2: FloatOrArray, th1: FloatOrArray, th2: FloatOrArray
) -> tuple[FloatOrArray, FloatOrArray]:
    """x = h(theta), eq 3, component-wise."""
    t12 = th1 + th2
    return l1 * np.cos(th1) + l2 * np.cos(t12), l1 * np.sin(th1) + l2 * np.sin(t12)


@njit
def jacobian_kernel(
    l1: FloatOrArray, l2: FloatOrArray, th1: FloatOrArray, th2: FloatOrArray
) -> tuple[FloatOrArray, ...]:
    """(J11, J12, J21, J22) of eq 42."""
    t12 = th1 + th2
    s1, c1, s12, c12 = np.sin(th1), np.cos(th1), np.sin(t12), np.cos(t12)
    return -l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12


@njit
def jacobian_dot_kernel(
    l1: FloatOrArray, l2: FloatOrArray, th1: FloatOrArray, th2: FloatOrArray, d1: FloatOrArray, d2: FloatOrArray
) -> tuple[FloatOrArray, ...]:
    """(Jd11, Jd12, Jd21, Jd22): dJ/dt for constant link lengths (eq 5)."""
    t12, w12 = th1 + th2, d1 + d2
    s1, c1, s12, c12 = np.sin(th1), np.cos(th1), np.sin(t12), np.cos(t12)
    return (-l1 * c1 * d1 - l2 * c12 * w12, -l2 * c12 * w12, -l1 * s1 * d1 - l2 * s12 * w12, -l2 * s12 * w12)


@njit
def length_jacobian_kernel(th1: FloatOrArray, th2: FloatOrArray) -> tuple[FloatOrArray, ...]:
    """(B11, B12, B21, B22): B = dh/dl, how x = h(theta, l) of eq 3 moves with the link lengths."""
    t12 = th1 + th2
    return np.cos(th1), np.cos(t12), np.sin(th1), np.sin(t12)


@njit
def length_jacobian_dot_kernel(
    th1: FloatOrArray, th2: FloatOrArray, d1: FloatOrArray, d2: FloatOrArray
) -> tuple[FloatOrArray, ...]:
    """(Bd11, Bd12, Bd21, Bd22): dB/dt along dtheta = (d1, d2)."""
    t12, w12 = th1 + th2, d1 + d2
    return -np.sin(th1) * d1, -np.sin(t12) * w12, np.cos(th1) * d1, np.cos(t12) * w12


@njit
def inverse_kinematics_kernel(
    l1: FloatOrArray, l2: FloatOrArray, x: FloatOrArray, y: FloatOrArray, elbow_up: bool
) -> tuple[FloatOrArray, FloatOrArray, FloatOrArray]:
    """(theta1, theta2, c2) with h(theta) = (x, y); c2 = cos(theta2) before clipping, so the
    caller can tell an out-of-reach target (|c2| > 1) apart. See inverse_kinematics."""
    c2_raw = (x * x + y * y - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    c2 = np.minimum(np.maximum(c2_raw, -1.0), 1.0)
    s2 = np.sqrt(1.0 - c2 * c2)
    if elbow_up:
        s2 = -s2
    theta2 = np.arctan2(s2, c2)
    theta1 = np.arctan2(y, x) - np.arctan2(l2 * s2, l1 + l2 * c2)
    theta1 = (theta1 + np.pi) % (2.0 * np.pi) - np.pi
    return theta1, theta2, c2_raw


IK_TOLERANCE = 1e-12  # |c2| may exceed 1 by this much (rounding) and still count as reachable


def _split(lengths, theta):
    lengths = np.asarray(lengths, float)
    theta = np.asarray(theta, float)
    return lengths[..., 0], lengths[..., 1], theta[..., 0], theta[..., 1]


def _matrix(a11, a12, a21, a22) -> np.ndarray:
    return np.stack([np.stack(np.broadcast_arrays(a11, a12), -1), np.stack(np.broadcast_arrays(a21, a22), -1)], -2)


def forward_kinematics(lengths: ArrayLike, theta: ArrayLike) -> np.ndarray:
    """End-effector position x = h(theta), eq 3."""
    return np.stack(np.broadcast_arrays(*uncompiled(forward_kinematics_kernel)(*_split(lengths, theta))), axis=-1)


def jacobian(lengths: ArrayLike, theta: ArrayLike) -> np.ndarray:
    """J(theta), eq 42: dx = J dtheta. Shape (..., 2, 2)."""
    return _matrix(*uncompiled(jacobian_kernel)(*_split(lengths, theta)))


def jacobian_dot(lengths: ArrayLike, theta: ArrayLike, dtheta: ArrayLike) -> np.ndarray:
    """dJ/dt for constant link lengths (the controller's view, eq 5)."""
    dtheta = np.asarray(dtheta, float)
    return _matrix(*uncompiled(jacobian_dot_kernel)(*_split(lengths, theta), dtheta[..., 0], dtheta[..., 1]))


def inverse_kinematics(lengths: ArrayLike, x: ArrayLike, elbow: str = "up") -> np.ndarray:
    """theta with forward_kinematics(lengths, theta) == x.

    elbow="up": theta2 <= 0 (for a target in front of the base the elbow lies
    above the base-target line); elbow="down": theta2 >= 0.
    Raises ValueError if x is outside the annulus |l1 - l2| <= |x| <= l1 + l2.
    """
    if elbow not in ELBOWS:
        raise ValueError(f"elbow must be one of {', '.join(ELBOWS)}; got {elbow!r}")
    lengths = np.asarray(lengths, float)
    x = np.asarray(x, float)
    l1, l2 = lengths[..., 0], lengths[..., 1]
    with np.errstate(invalid="ignore"):
        theta1, theta2, c2 = uncompiled(inverse_kinematics_kernel)(l1, l2, x[..., 0], x[..., 1], elbow == "up")
    if np.any(np.abs(c2) > 1.0 + IK_TOLERANCE) or not np.all(np.isfinite(c2)):
        raise ValueError(out_of_reach_message(l1, l2, np.sqrt(x[..., 0] ** 2 + x[..., 1] ** 2)))
    return np.stack(np.broadcast_arrays(theta1, theta2), axis=-1)


def out_of_reach_message(l1: ArrayLike, l2: ArrayLike, r: ArrayLike) -> str:
    """Why a target at distance r from the base is out of reach of links l1, l2."""
    return (
        f"target out of reach: |x| = {np.array2string(np.asarray(r), precision=6)} m, "
        f"reachable range is [|l1 - l2|, l1 + l2] = "
        f"[{np.array2string(np.abs(l1 - l2), precision=6)}, {np.array2string(np.asarray(l1 + l2), precision=6)}] m"
    )
