"""Time delay estimation, eq 14: H_hat(t) = tau(t-L) - Mbar theta_ddot(t-L).

theta_ddot(t-L) comes from the measured joint positions by the second
backward difference (theta(t) - 2 theta(t-L) + theta(t-2L)) / L^2, in its
form for unequal spacing when a sample was skipped (a real-time controller
that fell behind): 2 [(th0 - th1)/h1 - (th1 - th2)/h2] / (h1 + h2).

History at start-up (the paper is silent): the arm is taken to be at rest
before t = 0 with torque `tau_init` (default zero), i.e. theta(-L) =
theta(-2L) = theta(0), tau(-L) = tau_init, so the first estimate is tau_init.
"""
from __future__ import annotations

import numpy as np


class TimeDelayEstimator:
    def __init__(self, mbar, period: float, tau_init=None):
        self.mbar = np.asarray(mbar, float)        # diagonal of Mbar
        self.period = float(period)
        self.tau_init = np.zeros_like(self.mbar) if tau_init is None else np.asarray(tau_init, float)
        self.reset()

    def reset(self) -> None:
        self._theta1 = None   # theta(t-L)
        self._theta2 = None   # theta(t-2L)
        self._t1 = self._t2 = None
        self._tau1 = self.tau_init.copy()   # tau(t-L)
        self.acceleration = np.zeros_like(self.mbar)   # theta_ddot(t-L), for logging
        self.estimate = self.tau_init.copy()

    def tde_estimate(self, theta, t: float | None = None) -> np.ndarray:
        """H_hat at the current step from the current measured theta at time t (eq 14).
        Without t the samples are taken to be one period apart."""
        theta = np.asarray(theta, float)
        if self._theta1 is None:
            self._theta1 = self._theta2 = theta.copy()
            t = 0.0 if t is None else t
            self._t1, self._t2 = t - self.period, t - 2.0 * self.period
        if t is None:
            t = self._t1 + self.period
        h1, h2 = t - self._t1, self._t1 - self._t2
        if h1 == h2 == self.period:
            self.acceleration = (theta - 2.0 * self._theta1 + self._theta2) / self.period**2
        else:
            self.acceleration = 2.0 * ((theta - self._theta1) / h1 - (self._theta1 - self._theta2) / h2) / (h1 + h2)
        self.estimate = self._tau1 - self.mbar * self.acceleration
        self._theta2, self._theta1 = self._theta1, theta.copy()
        self._t2, self._t1 = self._t1, t
        return self.estimate

    def record_torque(self, tau) -> None:
        """The torque actually applied at this step becomes tau(t-L) of the next."""
        self._tau1 = np.asarray(tau, float).copy()
