"""A TDE control law in the ros2_control shape: reset() and
update(t, measurement) -> torque, with its internals readable for plotting.

    tau = H_hat + Mbar * map(a_ref + (q/p) K^-1 de^(2-p/q) + u_sw)

H_hat by TDE (eq 14), e/de/a_ref and `map` from the space (joint: identity,
eq 46; task: J_hat^-1(. - J_hat_dot dtheta), eqs 15/22), u_sw from the
switching term (K_sw sat(s, Phi) or k + rho s), s from eq 11.
"""
from __future__ import annotations

import dataclasses
from typing import Optional

import numpy as np

from .ntsm import ntsm_term, rate_factor, sliding_surface
from .tde import TimeDelayEstimator


@dataclasses.dataclass
class Measurement:
    """What the controller sees at one step: joint position and velocity,
    and (task-space laws) the measured end-effector position."""

    theta: np.ndarray
    dtheta: np.ndarray
    x: Optional[np.ndarray] = None


class TDELaw:
    def __init__(self, variant: str, space, switching, mbar, K, p: int, q: int, period: float, tau_init=None):
        self.variant = variant
        self.space = space
        self.switching = switching
        self.mbar = np.asarray(mbar, float)
        self.K = np.asarray(K, float)
        self.p, self.q = p, q
        self.period = float(period)
        self.tde = TimeDelayEstimator(self.mbar, self.period, tau_init)
        self.reset()

    def reset(self) -> None:
        """Forget all history: TDE delay line, velocity difference, adaptive states."""
        self.tde.reset()
        self.space.reset()
        self.switching.reset()
        self._internals: dict = {}
        self._t_prev = None

    def update(self, t: float, meas: Measurement) -> np.ndarray:
        """tau for the measurement at time t. Differences and the adaptive integration use the time
        since the previous update (the period L when samples are uniform, more when one was
        skipped); a time that does not increase is a ValueError and changes nothing."""
        if self._t_prev is not None and not t > self._t_prev:
            raise ValueError(f"measurement time {t!r} s is not after the previous one ({self._t_prev!r} s)")
        dt = self.period if self._t_prev is None else t - self._t_prev
        h_hat = self.tde.tde_estimate(meas.theta, t)                       # eq 14
        e, de, a_ref, extra = self.space.errors(t, meas, dt)
        s = sliding_surface(e, de, self.K, self.p, self.q)                 # eq 11
        u_sw = self.switching.output(s, de, rate_factor(de, self.K, self.p, self.q), dt)
        accel = a_ref + ntsm_term(de, self.K, self.p, self.q) + u_sw      # brackets of eqs 15/22/46
        tau = h_hat + self.mbar * self.space.to_joint(t, accel, meas)
        self.tde.record_torque(tau)
        self._internals = {"e": e, "de": de, "s": s, "u_sw": u_sw, "h_hat": h_hat, **extra,
                           **self.switching.internals()}
        self._t_prev = t
        return tau

    def applied(self, tau) -> None:
        """Tell the law the torque actually applied (after limits) for the TDE delay line."""
        self.tde.record_torque(tau)

    @property
    def internals(self) -> dict:
        return self._internals
