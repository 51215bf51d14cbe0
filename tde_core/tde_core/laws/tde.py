"""Time-delay estimation, eq 14: H_hat(t) = tau(t-L) - Mbar theta_ddot(t-L).

theta_ddot(t-L) comes from the second difference of the measured theta over the last three
samples; when the samples are not one period apart (a skipped message) the non-uniform second
difference over the actual times is used. Before the first sample the arm is taken to move at
its measured velocity, theta(-L) = theta(0) - L dtheta(0) and theta(-2L) = theta(0) - 2 L dtheta(0),
with tau(-L) = tau_init: the first estimate of theta_ddot is 0 (H_hat = tau_init) and the second
the arm's own from its first two samples, so a law started on a moving arm (after a reset, an
activation, a fall) makes no jump of -Mbar dtheta(0) / L at its second step. An arm at rest gives
theta(-L) = theta(-2L) = theta(0) exactly.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..jit import njit
from . import layout as ly


@njit
def tde_estimate(
    P: np.ndarray,
    D: np.ndarray,
    theta: np.ndarray,
    dtheta: np.ndarray,
    t: float,
    h_hat: np.ndarray,
    acceleration: np.ndarray,
) -> None:
    """H_hat at time t from the measured theta (eq 14) into h_hat (n,), and theta_ddot(t-L) into
    acceleration (n,), for the n = P[JOINTS] joints; moves the delay line of the state D on
    (theta(t-L) becomes theta(t-2L), theta becomes theta(t-L)). dtheta, the measured velocity,
    only fills the delay line at the first sample (the module's docstring)."""
    L, n = P[ly.PERIOD], int(P[ly.JOINTS])
    if D[ly.STARTED] == 0.0:
        for i in range(n):
            D[ly.THETA_1 + i] = theta[i] - L * dtheta[i]
            D[ly.THETA_2 + i] = theta[i] - 2.0 * L * dtheta[i]
        D[ly.T_1], D[ly.T_2] = t - L, t - 2.0 * L
    h1, h2 = t - D[ly.T_1], D[ly.T_1] - D[ly.T_2]
    for i in range(n):
        th, th1, th2 = theta[i], D[ly.THETA_1 + i], D[ly.THETA_2 + i]
        if h1 == L and h2 == L:
            acc = (th - 2.0 * th1 + th2) / L**2
        else:
            acc = 2.0 * ((th - th1) / h1 - (th1 - th2) / h2) / (h1 + h2)
        acceleration[i] = acc
        h_hat[i] = D[ly.TAU_1 + i] - P[ly.MBAR + i] * acc
        D[ly.THETA_2 + i], D[ly.THETA_1 + i] = th1, th
    D[ly.T_2], D[ly.T_1] = D[ly.T_1], t


class TimeDelayEstimator:
    """Eq 14 alone, with its delay line (the laws run `tde_estimate` inside their step)."""

    def __init__(self, mbar: ArrayLike, period: float, tau_init: ArrayLike | None = None) -> None:
        mbar = np.atleast_1d(np.asarray(mbar, float))
        self.n = mbar.shape[0]
        if not 1 <= self.n <= ly.MAX_JOINTS or mbar.ndim != 1:
            raise ValueError(f"mbar must have one entry per joint, 1 to {ly.MAX_JOINTS} joints; got shape {mbar.shape}")
        self.P = np.zeros(ly.N_PARAMS)
        self.P[ly.PERIOD], self.P[ly.JOINTS] = float(period), self.n
        self.P[ly.MBAR : ly.MBAR + self.n] = mbar
        if tau_init is not None:
            self.P[ly.TAU_INIT : ly.TAU_INIT + self.n] = tau_init
        self.reset()

    def reset(self) -> None:
        self.D = ly.initial_state(self.P)
        self.acceleration = np.zeros(self.n)  # theta_ddot(t-L) of the last estimate

    def tde_estimate(self, theta: ArrayLike, t: float | None = None, dtheta: ArrayLike | None = None) -> np.ndarray:
        """H_hat from the current measured theta at time t; without t the samples are taken to be
        one period apart. dtheta: the measured velocity, which fills the delay line at the first
        sample (none: at rest)."""
        if t is None:
            t = 0.0 if self.D[ly.STARTED] == 0.0 else self.D[ly.T_1] + self.P[ly.PERIOD]
        dtheta = np.zeros(self.n) if dtheta is None else np.asarray(dtheta, float)
        h_hat = np.empty(self.n)
        tde_estimate(self.P, self.D, np.asarray(theta, float), dtheta, float(t), h_hat, self.acceleration)
        self.D[ly.STARTED] = 1.0
        return h_hat

    def record_applied_torque(self, tau: ArrayLike) -> None:
        """The torque actually applied at this step becomes tau(t-L) of the next estimate (eq 14)."""
        self.D[ly.TAU_1 : ly.TAU_1 + self.n] = tau
