"""Small dense helpers for 2x2 systems (batch-friendly, no LAPACK call)."""

from __future__ import annotations

import numpy as np

from .jit import njit, python_version


@njit
def solve2_components(a11, a12, a21, a22, b1, b2):
    """A^-1 b for A = [[a11, a12], [a21, a22]] by Cramer's rule, component-wise."""
    det = a11 * a22 - a12 * a21
    return (a22 * b1 - a12 * b2) / det, (a11 * b2 - a21 * b1) / det


def solve2(A, b) -> np.ndarray:
    """A^-1 b for 2x2 A over leading batch axes."""
    A = np.asarray(A, float)
    b = np.asarray(b, float)
    x1, x2 = python_version(solve2_components)(
        A[..., 0, 0], A[..., 0, 1], A[..., 1, 0], A[..., 1, 1], b[..., 0], b[..., 1]
    )
    return np.stack([x1, x2], axis=-1)


def matvec(A, b) -> np.ndarray:
    """A @ b over leading batch axes."""
    return np.einsum("...ij,...j->...i", A, b)
