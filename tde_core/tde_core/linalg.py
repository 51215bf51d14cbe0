"""Small dense helpers for 2x2 systems (batch-friendly, no LAPACK call)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .jit import FloatOrArray, njit, uncompiled


@njit
def solve2_kernel(
    a11: FloatOrArray, a12: FloatOrArray, a21: FloatOrArray, a22: FloatOrArray, b1: FloatOrArray, b2: FloatOrArray
) -> tuple[FloatOrArray, FloatOrArray]:
    """A^-1 b for A = [[a11, a12], [a21, a22]] by Cramer's rule, component-wise."""
    det = a11 * a22 - a12 * a21
    return (a22 * b1 - a12 * b2) / det, (a11 * b2 - a21 * b1) / det


def solve2(A: ArrayLike, b: ArrayLike) -> np.ndarray:
    """A^-1 b for 2x2 A over leading batch axes."""
    A = np.asarray(A, float)
    b = np.asarray(b, float)
    x1, x2 = uncompiled(solve2_kernel)(A[..., 0, 0], A[..., 0, 1], A[..., 1, 0], A[..., 1, 1], b[..., 0], b[..., 1])
    return np.stack([x1, x2], axis=-1)


def matvec(A: ArrayLike, b: ArrayLike) -> np.ndarray:
    """A @ b over leading batch axes."""
    return np.einsum("...ij,...j->...i", A, b)
