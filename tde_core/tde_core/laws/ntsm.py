"""Nonsingular terminal sliding mode pieces: eqs 11, 12, 20 and 47."""
from __future__ import annotations

import numpy as np


def validate_pq(p, q) -> tuple[int, int]:
    """p, q positive odd integers with 1 < p/q < 2 (below eq 11)."""
    for name, v in (("p", p), ("q", q)):
        if isinstance(v, bool) or not float(v).is_integer() or int(v) <= 0 or int(v) % 2 == 0:
            raise ValueError(f"{name} must be a positive odd integer (with 1 < p/q < 2), got {v!r}")
    p, q = int(p), int(q)
    if not 1.0 < p / q < 2.0:
        raise ValueError(f"p/q must lie in (1, 2) (p, q positive odd integers), got p={p}, q={q}, p/q={p / q:.4g}")
    return p, q


def fractional_power(x, r: float) -> np.ndarray:
    """Sign-preserving power sign(x) |x|^r: x^(p/q) for odd p, q."""
    x = np.asarray(x, float)
    return np.sign(x) * np.abs(x) ** r


def sliding_surface(e, de, K, p: int, q: int) -> np.ndarray:
    """s = e + K de^(p/q), eq 11."""
    return np.asarray(e, float) + np.asarray(K, float) * fractional_power(de, p / q)


def ntsm_term(de, K, p: int, q: int) -> np.ndarray:
    """(q/p) K^-1 de^(2 - p/q), the equivalent-control part of eq 12."""
    return (q / p) / np.asarray(K, float) * fractional_power(de, 2.0 - p / q)


def rate_factor(de, K, p: int, q: int) -> np.ndarray:
    """(p/q) K de^(p/q - 1) >= 0 (eqs 20, 34): p - q is even, so de^(p/q-1) = |de|^(p/q-1)."""
    return (p / q) * np.asarray(K, float) * np.abs(np.asarray(de, float)) ** (p / q - 1.0)


def sat(s, phi) -> np.ndarray:
    """Saturation, eq 47: s/|s| outside the boundary layer |s| >= phi, s/phi inside."""
    return np.clip(np.asarray(s, float) / np.asarray(phi, float), -1.0, 1.0)
