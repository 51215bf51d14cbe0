"""Fuzzy switching term k of eqs 24-26: one input s_i, one output k_i per
task axis, five Gaussian sets (NB, NS, ZE, PS, PB), rule "IF s is A THEN k is
A", product inference, singleton fuzzification, centre-average
defuzzification."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..jit import FloatOrArray, njit, uncompiled

SET_NAMES = ("NB", "NS", "ZE", "PS", "PB")


@njit
def log_membership_kernel(x: FloatOrArray, centre: FloatOrArray, width: FloatOrArray) -> FloatOrArray:
    """ln mu_A(x) = -((x - alpha) / sigma)^2 of the Gaussian set of eq 25."""
    return -(((x - centre) / width) ** 2)


def gaussian_membership(x: ArrayLike, centres: ArrayLike, widths: ArrayLike) -> np.ndarray:
    """mu_A(x) = exp(-((x - alpha) / sigma)^2), eq 25; x (...,) -> (..., M)."""
    x = np.asarray(x, float)[..., None]
    return np.exp(uncompiled(log_membership_kernel)(x, np.asarray(centres, float), np.asarray(widths, float)))


@njit
def fuzzy_basis_kernel(s: float, centres: np.ndarray, widths: np.ndarray, psi: np.ndarray) -> None:
    """psi(s) of eq 26 into `psi` (M,): the normalised firing strengths (sum to 1) for one s.

    Computed as a softmax of the log-memberships, which is the same number
    but cannot become 0/0 when |s| is far outside every set."""
    m = centres.shape[0]
    z_max = -np.inf
    for j in range(m):
        z = log_membership_kernel(s, centres[j], widths[j])
        psi[j] = z
        z_max = max(z_max, z)
    total = 0.0
    for j in range(m):
        psi[j] = np.exp(psi[j] - z_max)
        total += psi[j]
    for j in range(m):
        psi[j] = psi[j] / total


@njit
def fuzzy_switching_kernel(gamma: np.ndarray, psi: np.ndarray) -> float:
    """k = gamma^T psi(s), eq 26 (a convex combination of gamma), for the basis values psi = psi(s)."""
    k = 0.0
    for j in range(psi.shape[0]):
        k += gamma[j] * psi[j]
    return k


def fuzzy_basis(s: ArrayLike, centres: ArrayLike, widths: ArrayLike) -> np.ndarray:
    """psi(s) for any array of s: (...,) -> (..., M)."""
    s = np.asarray(s, float)
    centres, widths = np.asarray(centres, float), np.asarray(widths, float)
    out = np.empty(s.shape + centres.shape[-1:])
    flat = out.reshape(-1, centres.shape[-1])
    for i, si in enumerate(s.ravel()):
        fuzzy_basis_kernel(float(si), centres, widths, flat[i])
    return out


def fuzzy_switching(s: ArrayLike, gamma: ArrayLike, centres: ArrayLike, widths: ArrayLike) -> np.ndarray:
    """k(s) of eq 26 for any array of s, with consequents gamma (M,)."""
    psi = fuzzy_basis(s, centres, widths)
    gamma = np.asarray(gamma, float)
    k = np.array([fuzzy_switching_kernel(gamma, p) for p in psi.reshape(-1, psi.shape[-1])])
    return k.reshape(psi.shape[:-1]) if psi.ndim > 1 else k[0]
