"""Compiled loops that time one kernel alone (tde-bench's in-process profile)."""

import numpy as np

from tde_core.integrator import zoh_rk4
from tde_core.jit import njit
from tde_core.laws import layout as ly
from tde_core.laws.law import planar_law_step


@njit
def plant_loop(mp, dist, n, substeps, arms):
    """n control periods of `arms` arms stepped together under a varying torque."""
    theta, dtheta, torque = np.empty((arms, 2)), np.zeros((arms, 2)), np.ones((arms, 2))
    scratch = np.empty((3, arms, 2))
    for b in range(arms):
        theta[b, 0], theta[b, 1] = 0.3 + 1e-3 * b, -1.2
    for k in range(n):
        torque[:, 0] = np.sin(1e-3 * k)
        zoh_rk4(mp, theta, dtheta, torque, dist, 1e-3, substeps, scratch)
    return theta[0, 0]


@njit
def law_loop(P, D, n, O):
    """n law updates on a slowly moving measurement."""
    theta, dtheta = np.array([0.1, -0.5]), np.array([0.2, 0.1])
    x, ref = np.array([1.5, 0.9]), np.array([1.6, 1.0, 0.1, 0.2, 0.01, 0.02])
    lhat, kin = np.array([1.2, 1.3, 0.0, 0.0, 0.0, 0.0]), np.zeros(ly.N_KIN)
    for k in range(n):
        theta[0] += 1e-6
        planar_law_step(P, D, k * 1e-3, theta, dtheta, x, k * 1e-3, ref, lhat, kin, O)
    return O[0]
