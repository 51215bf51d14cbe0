"""Nonsingular terminal sliding mode pieces: eqs 11, 12, 20 and 47.

Each formula is written once (compiled for the kernels, on floats); the public functions apply it
element-wise to numpy arrays."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..jit import FloatOrArray, njit, uncompiled


def validate_pq(p: object, q: object) -> tuple[int, int]:
    """p, q positive odd integers with 1 < p/q < 2 (below eq 11)."""
    for name, v in (("p", p), ("q", q)):
        try:
            odd = not isinstance(v, bool) and float(v).is_integer() and int(v) > 0 and int(v) % 2 == 1
        except (TypeError, ValueError, OverflowError):  # None, "abc", inf
            odd = False
        if not odd:
            raise ValueError(f"{name} must be a positive odd integer (with 1 < p/q < 2), got {v!r}")
    p, q = int(p), int(q)
    if not 1.0 < p / q < 2.0:
        raise ValueError(f"p/q must lie in (1, 2) (p, q positive odd integers), got p={p}, q={q}, p/q={p / q:.4g}")
    return p, q


@njit
def fractional_power_kernel(x: FloatOrArray, r: float) -> FloatOrArray:
    """Sign-preserving power sign(x) |x|^r: x^(p/q) for odd p, q."""
    return np.sign(x) * np.abs(x) ** r


@njit
def sliding_surface_kernel(e: FloatOrArray, de: FloatOrArray, K: FloatOrArray, p: float, q: float) -> FloatOrArray:
    """s = e + K de^(p/q), eq 11."""
    return e + K * fractional_power_kernel(de, p / q)


@njit
def ntsm_term_kernel(de: FloatOrArray, K: FloatOrArray, p: float, q: float) -> FloatOrArray:
    """(q/p) K^-1 de^(2 - p/q), the equivalent-control part of eq 12."""
    return (q / p) / K * fractional_power_kernel(de, 2.0 - p / q)


@njit
def rate_factor_kernel(de: FloatOrArray, K: FloatOrArray, p: float, q: float) -> FloatOrArray:
    """(p/q) K de^(p/q - 1) >= 0 (eqs 20, 34): p - q is even, so de^(p/q-1) = |de|^(p/q-1)."""
    return (p / q) * K * np.abs(de) ** (p / q - 1.0)


@njit
def sat_kernel(s: FloatOrArray, phi: FloatOrArray) -> FloatOrArray:
    """Saturation, eq 47: s/|s| outside the boundary layer |s| >= phi, s/phi inside."""
    return np.minimum(np.maximum(s / phi, -1.0), 1.0)


def _arrays(*args):
    return [np.asarray(a, float) for a in args]


def fractional_power(x: ArrayLike, r: float) -> np.ndarray:
    """sign(x) |x|^r element-wise."""
    return uncompiled(fractional_power_kernel)(*_arrays(x), float(r))


def sliding_surface(e: ArrayLike, de: ArrayLike, K: ArrayLike, p: int, q: int) -> np.ndarray:
    """s = e + K de^(p/q), eq 11, element-wise."""
    return uncompiled(sliding_surface_kernel)(*_arrays(e, de, K), p, q)


def ntsm_term(de: ArrayLike, K: ArrayLike, p: int, q: int) -> np.ndarray:
    """(q/p) K^-1 de^(2 - p/q) of eq 12, element-wise."""
    return uncompiled(ntsm_term_kernel)(*_arrays(de, K), p, q)


def rate_factor(de: ArrayLike, K: ArrayLike, p: int, q: int) -> np.ndarray:
    """(p/q) K de^(p/q - 1) of eqs 20 and 34, element-wise."""
    return uncompiled(rate_factor_kernel)(*_arrays(de, K), p, q)


def sat(s: ArrayLike, phi: ArrayLike) -> np.ndarray:
    """sat(s, Phi) of eq 47, element-wise."""
    return uncompiled(sat_kernel)(*_arrays(s, phi))
