"""Parameter checks shared by every module: a ValueError names the field,
the value it got and the valid range."""

from __future__ import annotations

import math
from collections.abc import Collection

import numpy as np


def _as_float(name: str, value) -> float:
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    return x


def require_finite(name: str, value: object) -> float:
    x = _as_float(name, value)
    if not math.isfinite(x):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return x


def require_positive(name: str, value: object, high: float = math.inf) -> float:
    x = require_finite(name, value)
    if not 0.0 < x <= high:
        raise ValueError(
            f"{name} must be > 0{_upto(high)} (valid range: (0, {_num(high)}{_close(high)}), got {value!r}"
        )
    return x


def require_nonnegative(name: str, value: object, high: float = math.inf) -> float:
    x = require_finite(name, value)
    if not 0.0 <= x <= high:
        raise ValueError(
            f"{name} must be >= 0{_upto(high)} (valid range: [0, {_num(high)}{_close(high)}), got {value!r}"
        )
    return x


def _num(x: float) -> str:
    return "inf" if x == math.inf else f"{x:g}"


def _upto(high: float) -> str:
    return "" if high == math.inf else f" and <= {high:g}"


def _close(high: float) -> str:
    return ")" if high == math.inf else "]"


def require_in_range(name: str, value: object, low: float, high: float) -> float:
    """low <= value <= high."""
    x = require_finite(name, value)
    if not low <= x <= high:
        raise ValueError(f"{name} must be in [{low}, {high}], got {value!r}")
    return x


def require_vector(
    name: str, value: object, size: int, *, positive: bool = False, low: float = -math.inf, high: float = math.inf
) -> np.ndarray:
    """A finite float vector of exactly `size` entries (a scalar is broadcast), each in
    [low, high] (and > 0 when `positive`)."""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a list of {size} real numbers, got {value!r}") from None
    if a.ndim == 0:
        a = np.full(size, float(a))
    if a.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    if positive and not np.all(a > 0.0):
        raise ValueError(
            f"{name} must be > 0 element-wise (valid range: (0, {_num(high)}{_close(high)}), got {a.tolist()}"
        )
    if not np.all((a >= low) & (a <= high)):
        lo = "(0" if positive else ("(-inf" if low == -math.inf else f"[{low:g}")
        raise ValueError(f"{name} must be in {lo}, {_num(high)}{_close(high)} element-wise, got {a.tolist()}")
    return a


def require_int(name: str, value: object, low: int, high: int) -> int:
    """A whole number in [low, high] (a float with no fraction is accepted)."""
    try:
        ok = not isinstance(value, bool) and float(value).is_integer() and low <= int(value) <= high
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise ValueError(f"{name} must be an integer in [{low}, {high}], got {value!r}")
    return int(value)


def require_choice(name: str, value: object, choices: Collection) -> str:
    if value not in choices:
        raise ValueError(f"{name} must be one of {', '.join(map(str, choices))}; got {value!r}")
    return value
