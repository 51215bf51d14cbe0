"""Checks and limits on short vectors (a joint state, a torque command), for the controller and
the simulator alike."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def all_finite(values: np.ndarray | Sequence[float]) -> bool:
    """True when every value of a short 1-D vector is finite."""
    if isinstance(values, np.ndarray):
        values = values.tolist()  # Python floats: math.isfinite takes them faster than numpy scalars
    return all(map(math.isfinite, values))


def saturate(values: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """values clipped to [-limit, limit]: `values` itself (the same object) when every value is
    within its limit, so `saturate(v, limit) is not v` says that one was clipped."""
    if all(-lim <= v <= lim for v, lim in zip(values.tolist(), limit.tolist())):
        return values
    return np.minimum(np.maximum(values, -limit), limit)


def rate_limit(values: np.ndarray, previous: np.ndarray, max_step: float) -> np.ndarray:
    """values moved at most `max_step` from `previous`, element-wise: `values` itself (the same
    object) when no element moved further, as `saturate` does."""
    if all(abs(v - p) <= max_step for v, p in zip(values.tolist(), previous.tolist())):
        return values
    return previous + np.clip(values - previous, -max_step, max_step)
