"""Sampling a signal of time (a reference, a disturbance) on a grid of times."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike


def sample_on_grid(
    fn: Callable, times: ArrayLike, width: int, pack: Callable[[object], np.ndarray] | None = None
) -> np.ndarray:
    """fn at each of `times` (any shape) -> times.shape + (width,). `pack` turns what fn returns
    into an array (default: np.asarray). fn is called once on the flattened times when it handles
    arrays (it returns one row per time), else once per time."""
    times = np.asarray(times, float)
    flat = times.ravel()
    pack = pack or (lambda value: np.asarray(value, float))
    try:
        out = pack(fn(flat))
        if out.shape == (flat.size, width):
            return out.reshape(times.shape + (width,))
    except (TypeError, ValueError):
        pass
    return np.array([pack(fn(float(t))) for t in flat]).reshape(times.shape + (width,))
