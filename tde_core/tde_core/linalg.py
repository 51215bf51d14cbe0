"""Small dense helpers for 2x2 systems (batch-friendly, no LAPACK call)."""
from __future__ import annotations

import numpy as np


def solve2(A, b) -> np.ndarray:
    """A^-1 b for 2x2 A by Cramer's rule (batch-friendly, no LAPACK call)."""
    A = np.asarray(A, float)
    b = np.asarray(b, float)
    det = A[..., 0, 0] * A[..., 1, 1] - A[..., 0, 1] * A[..., 1, 0]
    return np.stack(
        [
            (A[..., 1, 1] * b[..., 0] - A[..., 0, 1] * b[..., 1]) / det,
            (A[..., 0, 0] * b[..., 1] - A[..., 1, 0] * b[..., 0]) / det,
        ],
        axis=-1,
    )


def matvec(A, b) -> np.ndarray:
    """A @ b over leading batch axes."""
    return np.einsum("...ij,...j->...i", A, b)
