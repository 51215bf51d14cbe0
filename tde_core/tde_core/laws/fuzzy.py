"""Fuzzy switching term k of eqs 24-26: one input s_i, one output k_i per
task axis, five Gaussian sets (NB, NS, ZE, PS, PB), rule "IF s is A THEN k is
A", product inference, singleton fuzzification, centre-average
defuzzification."""
from __future__ import annotations

import numpy as np

SET_NAMES = ("NB", "NS", "ZE", "PS", "PB")


def gaussian_membership(x, centres, widths) -> np.ndarray:
    """mu_A(x) = exp(-((x - alpha) / sigma)^2), eq 25; x (...,) -> (..., M)."""
    x = np.asarray(x, float)[..., None]
    return np.exp(-(((x - centres) / widths) ** 2))


def fuzzy_basis(s, centres, widths) -> np.ndarray:
    """psi(s): normalised firing strengths (sum to 1), eq 26.

    Computed as a softmax of the log-memberships, which is the same number
    but cannot become 0/0 when |s| is far outside every set.
    """
    z = -(((np.asarray(s, float)[..., None] - centres) / widths) ** 2)
    w = np.exp(z - np.max(z, axis=-1, keepdims=True))
    return w / np.sum(w, axis=-1, keepdims=True)


def fuzzy_switching(s, gamma, centres, widths) -> np.ndarray:
    """k = gamma^T psi(s), eq 26 (a convex combination of gamma)."""
    return np.sum(np.asarray(gamma, float) * fuzzy_basis(s, centres, widths), axis=-1)
