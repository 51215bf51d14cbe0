"""Nonsingular terminal sliding mode pieces: eqs 11, 12, 20 and 47.

Each formula is written once (compiled for the kernels, on floats); the public functions apply it
element-wise to numpy arrays."""

from __future__ import annotations

import numpy as np

from ..jit import njit, python_version


def validate_pq(p, q) -> tuple[int, int]:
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
def fractional_power_of(x, r):
    """Sign-preserving power sign(x) |x|^r: x^(p/q) for odd p, q."""
    return np.sign(x) * np.abs(x) ** r


@njit
def sliding_surface_of(e, de, K, p, q):
    """s = e + K de^(p/q), eq 11."""
    return e + K * fractional_power_of(de, p / q)


@njit
def ntsm_term_of(de, K, p, q):
    """(q/p) K^-1 de^(2 - p/q), the equivalent-control part of eq 12."""
    return (q / p) / K * fractional_power_of(de, 2.0 - p / q)


@njit
def rate_factor_of(de, K, p, q):
    """(p/q) K de^(p/q - 1) >= 0 (eqs 20, 34): p - q is even, so de^(p/q-1) = |de|^(p/q-1)."""
    return (p / q) * K * np.abs(de) ** (p / q - 1.0)


@njit
def sat_of(s, phi):
    """Saturation, eq 47: s/|s| outside the boundary layer |s| >= phi, s/phi inside."""
    return np.minimum(np.maximum(s / phi, -1.0), 1.0)


def _arrays(*args):
    return [np.asarray(a, float) for a in args]


def fractional_power(x, r: float) -> np.ndarray:
    return python_version(fractional_power_of)(*_arrays(x), float(r))


def sliding_surface(e, de, K, p: int, q: int) -> np.ndarray:
    return python_version(sliding_surface_of)(*_arrays(e, de, K), p, q)


def ntsm_term(de, K, p: int, q: int) -> np.ndarray:
    return python_version(ntsm_term_of)(*_arrays(de, K), p, q)


def rate_factor(de, K, p: int, q: int) -> np.ndarray:
    return python_version(rate_factor_of)(*_arrays(de, K), p, q)


def sat(s, phi) -> np.ndarray:
    return python_version(sat_of)(*_arrays(s, phi))
