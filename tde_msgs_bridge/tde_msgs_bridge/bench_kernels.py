"""Compiled loops that time one kernel alone (tde-bench's in-process profile)."""
import numpy as np

from tde_core.integrator import zoh_rk4
from tde_core.jit import njit
from tde_core.laws.law import law_step


@njit
def plant_loop(mp, dist, n, substeps):
    """n control periods of the arm under a varying torque."""
    q1, q2, v1, v2 = 0.3, -1.2, 0.0, 0.0
    for k in range(n):
        q1, q2, v1, v2 = zoh_rk4(mp, q1, q2, v1, v2, np.sin(1e-3 * k), 1.0, dist, 1e-3, substeps)
    return q1


@njit
def law_loop(P, D, n, O):
    """n law updates on a slowly moving measurement."""
    theta, dtheta = np.array([0.1, -0.5]), np.array([0.2, 0.1])
    x, ref, lhat = np.array([1.5, 0.9]), np.array([1.6, 1.0, 0.1, 0.2, 0.01, 0.02]), np.array([1.2, 1.3])
    for k in range(n):
        theta[0] += 1e-6
        law_step(P, D, k * 1e-3, theta, dtheta, x, ref, lhat, O)
    return O[0]
