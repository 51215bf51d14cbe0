"""A TDE control law in the ros2_control shape: reset() and
update(t, measurement) -> torque, with its internals readable for plotting.

    tau = H_hat + Mbar * map(a_ref + (q/p) K^-1 de^(2-p/q) + u_sw)

H_hat by TDE (eq 14), e/de/a_ref and `map` from the space (joint: identity,
eq 46; task: J_hat^-1(. - J_hat_dot dtheta), eqs 15/22), u_sw from the
switching term (K_sw sat(s, Phi) or k + rho s), s from eq 11.

One compiled step, `law_step(P, D, ...)`, runs every variant: P holds the
parameters and the variant's flags, D the state (layout.py). `TDELaw` wraps it
for one law, `BatchLaw` for B laws at once.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike

from ..jit import njit, prange
from ..trajectory import LengthSignal, Trajectory, length_rows, reference_samples
from . import layout as ly
from .ntsm import ntsm_term_kernel, rate_factor_kernel, sliding_surface_kernel
from .spaces import joint_space_errors, task_space_errors, task_space_to_joint
from .switching import adaptive_fuzzy_switching, sat_switching
from .tde import tde_estimate


@dataclasses.dataclass
class Measurement:
    """What the controller sees at one step: joint position and velocity,
    and (task-space laws) the measured end-effector position."""

    theta: np.ndarray
    dtheta: np.ndarray
    x: np.ndarray | None = None
    x_time: float | None = None  # the time x was taken (its stamp); None: the state's time


@njit
def law_step(
    P: np.ndarray,
    D: np.ndarray,
    t: float,
    theta: np.ndarray,
    dtheta: np.ndarray,
    x: np.ndarray,
    tx: float,
    ref: np.ndarray,
    lhat: np.ndarray,
    O: np.ndarray,
) -> int:
    """One update at time t: writes tau and the internals into O, moves the state D on, and
    returns layout.OK; or returns an error code and changes nothing (a time not after the previous
    one; x_d out of reach of the estimated kinematics, joint space).

    theta, dtheta, x: (2,) measurement, x taken at time tx (t for a pose at the control rate);
    ref: (6,) reference (x_d, dx_d, ddx_d); lhat: (6,) estimated link lengths and their first two
    time derivatives (trajectory.length_rows). Differences and the adaptive integration use the
    time since the previous update (the period L when samples are uniform, more when one was skipped)."""
    started = D[ly.STARTED] > 0.5
    if started and not t > D[ly.T_PREV]:
        return ly.TIME_NOT_INCREASING
    dt = t - D[ly.T_PREV] if started else P[ly.PERIOD]
    task = P[ly.TASK_SPACE] > 0.5
    if not task and not joint_space_errors(P, theta, dtheta, ref, lhat, O):
        return ly.OUT_OF_REACH
    h_hat = O[ly.H_HAT : ly.H_HAT + 2]
    tde_estimate(P, D, theta, t, h_hat, O[ly.TDE_ACCEL : ly.TDE_ACCEL + 2])  # eq 14
    if task:
        task_space_errors(P, D, theta, dtheta, x, tx, ref, lhat, O)
    p, q = P[ly.P_EXP], P[ly.Q_EXP]
    for i in range(ly.N_AXES):
        e, de, K = O[ly.E + i], O[ly.DE + i], P[ly.GAIN_K + i]
        s = sliding_surface_kernel(e, de, K, p, q)  # eq 11
        if P[ly.FUZZY] > 0.5:
            g, m = ly.GAMMA + i * ly.N_SETS, ly.PSI + i * ly.N_SETS
            u, k, rho, sigma = adaptive_fuzzy_switching(  # eqs 22, 26, 34
                s,
                rate_factor_kernel(de, K, p, q),
                dt,
                D[g : g + ly.N_SETS],
                D[ly.SIGMA + i],
                P[ly.CENTRES : ly.CENTRES + ly.N_SETS],
                P[ly.WIDTHS : ly.WIDTHS + ly.N_SETS],
                O[m : m + ly.N_SETS],
                P[ly.A + i],
                P[ly.ETA_GAMMA + i],
                P[ly.ETA_SIGMA + i],
                P[ly.SIGMA_MAX + i],
                P[ly.GAMMA_MAX + i],
            )
            D[ly.SIGMA + i] = sigma
            O[ly.FUZZY_K + i], O[ly.RHO + i], O[ly.SIGMA_OUT + i] = k, rho, sigma
            for j in range(ly.N_SETS):
                O[ly.GAMMA_OUT + i * ly.N_SETS + j] = D[g + j]
        else:
            u = sat_switching(s, P[ly.K_SW + i], P[ly.PHI + i])  # eq 47
        O[ly.S + i], O[ly.U_SW + i] = s, u
        O[ly.ACCEL + i] = O[ly.A_REF + i] + ntsm_term_kernel(de, K, p, q) + u  # brackets of eqs 15/22/46
    a1, a2 = O[ly.ACCEL], O[ly.ACCEL + 1]
    if task:
        a1, a2 = task_space_to_joint(lhat, theta, dtheta, a1, a2)
    for i, a in ((0, a1), (1, a2)):
        tau = h_hat[i] + P[ly.MBAR + i] * a
        O[ly.TAU + i] = tau
        D[ly.TAU_1 + i] = tau  # tau(t-L) of the next step, unless `record_applied_torque` says otherwise
    D[ly.T_PREV], D[ly.STARTED] = t, 1.0
    return ly.OK


@njit(parallel=True)
def law_step_batch(
    P: np.ndarray,
    D: np.ndarray,
    t: float,
    theta: np.ndarray,
    dtheta: np.ndarray,
    x: np.ndarray,
    ref: np.ndarray,
    lhat: np.ndarray,
    O: np.ndarray,
    codes: np.ndarray,
) -> None:
    """law_step for B laws (rows of P, D, theta, dtheta, x, lhat, O; one ref), spread over the cores."""
    for b in prange(P.shape[0]):
        codes[b] = law_step(P[b], D[b], t, theta[b], dtheta[b], x[b], t, ref, lhat[b], O[b])


def not_after_previous(t: float, previous: float) -> str:
    """Why a measurement at time t cannot be used after one at `previous`."""
    return f"measurement time {t!r} s is not after the previous one ({previous!r} s)"


def raise_for(code: int, t: float, previous: float, lhat: ArrayLike) -> None:
    """Raise the ValueError that says why a law step returned `code`; nothing for layout.OK."""
    if code == ly.TIME_NOT_INCREASING:
        raise ValueError(not_after_previous(t, previous))
    if code == ly.OUT_OF_REACH:
        raise ValueError(
            f"target out of reach of the estimated kinematics (l1, l2) = "
            f"{tuple(np.asarray(lhat, float)[:2].tolist())} at t = {t} s"
        )
    if code != ly.OK:
        raise ValueError(f"law step failed with code {code} at t = {t} s")


class TDELaw:
    """One law: parameters P, state D, and what it needs from outside (the trajectory and the
    estimated link lengths) sampled at each update."""

    def __init__(self, variant: str, P: np.ndarray, trajectory: Trajectory, estimated_lengths: LengthSignal) -> None:
        self.variant = variant
        self.P = np.asarray(P, float)
        self.period = float(self.P[..., ly.PERIOD].flat[0])
        self.trajectory = trajectory
        self.estimated_lengths = estimated_lengths  # t -> lhat: (l1_hat, l2_hat) or its (6,) row with rates
        self._O = np.zeros(ly.N_OUT)
        self._zero_x = np.zeros(2)
        self.reset()

    def reset(self) -> None:
        """Forget all history: TDE delay line, velocity difference, adaptive states."""
        self.D = ly.initial_state(self.P)
        self._O[:] = 0.0
        self._updated = False
        self.reference = None  # the (x_d, dx_d, ddx_d) row of the last update

    def update(self, t: float, meas: Measurement) -> np.ndarray:
        """tau for the measurement at time t (a ValueError that changes nothing when t is not
        after the previous update's, or x_d is out of reach in joint space)."""
        t = float(t)
        ref = reference_samples(self.trajectory, [t])[0]
        lhat = length_rows(self.estimated_lengths(t))
        x = self._zero_x if meas.x is None else np.asarray(meas.x, float)
        tx = t if meas.x_time is None else float(meas.x_time)
        code = law_step(
            self.P, self.D, t, np.asarray(meas.theta, float), np.asarray(meas.dtheta, float), x, tx, ref, lhat, self._O
        )
        if code != ly.OK:
            raise_for(code, t, float(self.D[ly.T_PREV]), lhat)
        self._updated, self.reference = True, ref
        return self._O[..., ly.TAU : ly.TAU + 2].copy()

    def record_applied_torque(self, tau: ArrayLike) -> None:
        """The torque actually applied at this step (after limits, or as measured) becomes tau(t-L)
        of the TDE's next step (eq 14), in place of the law's own output."""
        self.D[..., ly.TAU_1 : ly.TAU_1 + 2] = tau

    def warm_up(self) -> None:
        """Load the compiled step now, not on the first state (numba loads a kernel's machine code
        on its first call; docs/performance.md says how long that takes): one update at t = 0, then
        the state as it was."""
        saved = self.D.copy(), self._O.copy(), self._updated, self.reference
        shape = self._zero_x.shape
        self.update(0.0, Measurement(np.full(shape, 0.1), np.zeros(shape), np.ones(shape)))
        self.D, self._O, self._updated, self.reference = saved

    @property
    def internals(self) -> dict:
        """The named internals of the last update (built when asked for); {} before the first."""
        return ly.internals_of(self.variant, self._O) if self._updated else {}

    def internal_values(self, index: ArrayLike) -> list:
        """The last update's outputs at `index` (layout.flat_internals), as Python floats."""
        return self._O[..., index].tolist()


class BatchLaw(TDELaw):
    """B laws of one variant stepped together: P (B, N_PARAMS); measurements of shape (B, 2) in,
    torques (B, 2) out."""

    def __init__(self, variant: str, P: np.ndarray, trajectory: Trajectory, estimated_lengths: LengthSignal) -> None:
        super().__init__(variant, P, trajectory, estimated_lengths)
        self._O = np.zeros((self.P.shape[0], ly.N_OUT))
        self._zero_x = np.zeros((self.P.shape[0], 2))
        self._codes = np.zeros(self.P.shape[0], np.int64)

    def update(self, t: float, meas: Measurement) -> np.ndarray:
        t = float(t)
        ref = reference_samples(self.trajectory, [t])[0]
        lhat = np.ascontiguousarray(np.broadcast_to(length_rows(self.estimated_lengths(t)), (self.P.shape[0], 6)))
        D0, O0 = self.D.copy(), self._O.copy()
        x = self._zero_x if meas.x is None else np.ascontiguousarray(meas.x, float)
        law_step_batch(
            self.P,
            self.D,
            t,
            np.ascontiguousarray(meas.theta, float),
            np.ascontiguousarray(meas.dtheta, float),
            x,
            ref,
            lhat,
            self._O,
            self._codes,
        )
        bad = np.flatnonzero(self._codes)
        if bad.size:
            self.D, self._O = D0, O0  # all or nothing
            raise_for(int(self._codes[bad[0]]), t, float(D0[bad[0], ly.T_PREV]), lhat[bad[0]])
        self._updated, self.reference = True, ref
        return self._O[:, ly.TAU : ly.TAU + 2].copy()
