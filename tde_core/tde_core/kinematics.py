"""Planar 2-link kinematics: eq 3 (x = h(theta)), eq 42 (J), its time
derivative, and inverse kinematics.

Every function takes the link lengths explicitly, `lengths = (l1, l2)`, so
that the plant (true lengths) and a controller (estimated lengths, paper
section 4.1: l1 = 1.2, l2 = 1.3) use the same code. Leading batch axes
broadcast.
"""
from __future__ import annotations

import numpy as np

ELBOWS = ("up", "down")


def _split(lengths, theta):
    lengths = np.asarray(lengths, float)
    theta = np.asarray(theta, float)
    return lengths[..., 0], lengths[..., 1], theta[..., 0], theta[..., 0] + theta[..., 1]


def forward_kinematics(lengths, theta) -> np.ndarray:
    """End-effector position x = h(theta), eq 3."""
    l1, l2, t1, t12 = _split(lengths, theta)
    return np.stack([l1 * np.cos(t1) + l2 * np.cos(t12), l1 * np.sin(t1) + l2 * np.sin(t12)], axis=-1)


def jacobian(lengths, theta) -> np.ndarray:
    """J(theta), eq 42: dx = J dtheta. Shape (..., 2, 2)."""
    l1, l2, t1, t12 = _split(lengths, theta)
    s1, c1, s12, c12 = np.sin(t1), np.cos(t1), np.sin(t12), np.cos(t12)
    J = np.empty(np.broadcast(l1, t1).shape + (2, 2))
    J[..., 0, 0] = -l1 * s1 - l2 * s12
    J[..., 0, 1] = -l2 * s12
    J[..., 1, 0] = l1 * c1 + l2 * c12
    J[..., 1, 1] = l2 * c12
    return J


def jacobian_dot(lengths, theta, dtheta) -> np.ndarray:
    """dJ/dt for constant link lengths (the controller's view, eq 5)."""
    l1, l2, t1, t12 = _split(lengths, theta)
    dtheta = np.asarray(dtheta, float)
    w1 = dtheta[..., 0]
    w12 = dtheta[..., 0] + dtheta[..., 1]
    s1, c1, s12, c12 = np.sin(t1), np.cos(t1), np.sin(t12), np.cos(t12)
    Jd = np.empty(np.broadcast(l1, t1).shape + (2, 2))
    Jd[..., 0, 0] = -l1 * c1 * w1 - l2 * c12 * w12
    Jd[..., 0, 1] = -l2 * c12 * w12
    Jd[..., 1, 0] = -l1 * s1 * w1 - l2 * s12 * w12
    Jd[..., 1, 1] = -l2 * s12 * w12
    return Jd


def inverse_kinematics(lengths, x, elbow: str = "up") -> np.ndarray:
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
    r2 = x[..., 0] ** 2 + x[..., 1] ** 2
    c2 = (r2 - l1**2 - l2**2) / (2.0 * l1 * l2)
    tol = 1e-12
    if np.any(np.abs(c2) > 1.0 + tol) or not np.all(np.isfinite(c2)):
        r = np.sqrt(r2)
        raise ValueError(
            f"target out of reach: |x| = {np.array2string(np.asarray(r), precision=6)} m, "
            f"reachable range is [|l1 - l2|, l1 + l2] = "
            f"[{np.array2string(np.abs(l1 - l2), precision=6)}, {np.array2string(l1 + l2, precision=6)}] m"
        )
    c2 = np.clip(c2, -1.0, 1.0)
    s2 = np.sqrt(1.0 - c2**2)
    if elbow == "up":
        s2 = -s2
    theta2 = np.arctan2(s2, c2)
    theta1 = np.arctan2(x[..., 1], x[..., 0]) - np.arctan2(l2 * s2, l1 + l2 * c2)
    theta1 = (theta1 + np.pi) % (2.0 * np.pi) - np.pi
    return np.stack([theta1, theta2], axis=-1)
