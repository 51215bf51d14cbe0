"""A TDE control law in the ros2_control shape: reset() and
update(t, measurement) -> torque, with its internals readable for plotting.

    tau = H_hat + Mbar * map(a_ref + (q/p) K^-1 de^(2-p/q) + u_sw)

H_hat by TDE (eq 14), e/de/a_ref and `map` from the space (joint: identity,
eq 46; task: J_hat^-1(. - J_hat_dot dtheta), eqs 15/22, or for a redundant arm
the damped pseudo-inverse with a null-space posture term), u_sw from the
switching term (K_sw sat(s, Phi) or k + rho s), s from eq 11.

One compiled step, `law_step(P, D, ...)`, runs every variant on any arm of n
joints and m task axes: P holds the parameters, the sizes and the variant's
flags, D the state, KIN the estimated kinematics of the step (layout.py).
`planar_law_step` fills KIN in closed form for the paper's 2-link arm first;
an n-joint arm's model fills it from outside (tde_core.arms). `TDELaw` wraps it
for one law, `BatchLaw` for B laws of the 2-link arm at once.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike

from ..jit import njit, prange
from ..trajectory import LengthSignal, Trajectory, length_rows, reference_samples
from . import layout as ly
from .ntsm import ntsm_term_kernel, rate_factor_kernel, sliding_surface_kernel
from .spaces import joint_space_errors, planar_kinematics, task_space_errors, task_space_to_joint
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
    kin: np.ndarray,
    O: np.ndarray,
) -> int:
    """One update at time t: writes tau and the internals into O, moves the state D on, and
    returns layout.OK; or returns TIME_NOT_INCREASING (a time not after the previous one) and
    changes nothing.

    theta, dtheta: (n,) measurement; x: (m,) measured end-effector position taken at time tx (t
    for a pose at the control rate; unused in joint space); ref: (3 m,) task reference (x_d,
    dx_d, ddx_d); kin: the estimated kinematics at this measurement (layout.KIN), from
    `spaces.planar_kinematics` or a robot model. Differences and the adaptive integration use the
    time since the previous update (the period L when samples are uniform, more when one was
    skipped)."""
    started = D[ly.STARTED] > 0.5
    if started and not t > D[ly.T_PREV]:
        return ly.TIME_NOT_INCREASING
    dt = t - D[ly.T_PREV] if started else P[ly.PERIOD]
    task = P[ly.TASK_SPACE] > 0.5
    n, m = int(P[ly.JOINTS]), int(P[ly.AXES])
    if not task:
        joint_space_errors(P, theta, dtheta, kin, O)
    h_hat = O[ly.H_HAT : ly.H_HAT + n]
    tde_estimate(P, D, theta, dtheta, t, h_hat, O[ly.TDE_ACCEL : ly.TDE_ACCEL + n])  # eq 14
    if task:
        task_space_errors(P, D, theta, dtheta, x, tx, ref, kin, O)
    p, q = P[ly.P_EXP], P[ly.Q_EXP]
    for i in range(m):
        e, de, K = O[ly.E + i], O[ly.DE + i], P[ly.GAIN_K + i]
        s = sliding_surface_kernel(e, de, K, p, q)  # eq 11
        if P[ly.FUZZY] > 0.5:
            g, w = ly.GAMMA + i * ly.N_SETS, ly.PSI + i * ly.N_SETS
            u, k, rho, sigma = adaptive_fuzzy_switching(  # eqs 22, 26, 34
                s,
                rate_factor_kernel(de, K, p, q),
                dt,
                D[g : g + ly.N_SETS],
                D[ly.SIGMA + i],
                P[ly.CENTRES : ly.CENTRES + ly.N_SETS],
                P[ly.WIDTHS : ly.WIDTHS + ly.N_SETS],
                O[w : w + ly.N_SETS],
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
    accel = O[ly.JOINT_ACCEL : ly.JOINT_ACCEL + n]
    if task:
        task_space_to_joint(P, kin, theta, dtheta, O[ly.ACCEL : ly.ACCEL + m], accel)
    else:
        accel[:] = O[ly.ACCEL : ly.ACCEL + n]
    for i in range(n):
        tau = h_hat[i] + P[ly.MBAR + i] * accel[i]
        O[ly.TAU + i] = tau
        D[ly.TAU_1 + i] = tau  # tau(t-L) of the next step, unless `record_applied_torque` says otherwise
    D[ly.T_PREV], D[ly.STARTED] = t, 1.0
    return ly.OK


@njit
def planar_law_step(
    P: np.ndarray,
    D: np.ndarray,
    t: float,
    theta: np.ndarray,
    dtheta: np.ndarray,
    x: np.ndarray,
    tx: float,
    ref: np.ndarray,
    lhat: np.ndarray,
    kin: np.ndarray,
    O: np.ndarray,
) -> int:
    """law_step on the paper's 2-link arm, with its estimated kinematics in closed form under the
    estimated lengths lhat ((6,): l, dl/dt, d2l/dt2; trajectory.length_rows) into the scratch kin;
    OUT_OF_REACH (nothing changed) when x_d is out of reach of them in joint space."""
    if not planar_kinematics(P, theta, dtheta, ref, lhat, kin):
        return ly.OUT_OF_REACH
    return law_step(P, D, t, theta, dtheta, x, tx, ref, kin, O)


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
    kin: np.ndarray,
    O: np.ndarray,
    codes: np.ndarray,
) -> None:
    """planar_law_step for B laws (rows of P, D, theta, dtheta, x, lhat, kin, O; one ref), spread
    over the cores."""
    for b in prange(P.shape[0]):
        codes[b] = planar_law_step(P[b], D[b], t, theta[b], dtheta[b], x[b], t, ref, lhat[b], kin[b], O[b])


def not_after_previous(t: float, previous: float) -> str:
    """Why a measurement at time t cannot be used after one at `previous`."""
    return f"measurement time {t!r} s is not after the previous one ({previous!r} s)"


def raise_for(code: int, t: float, previous: float, lhat: ArrayLike | None) -> None:
    """Raise the ValueError that says why a law step returned `code`; nothing for layout.OK."""
    if code == ly.TIME_NOT_INCREASING:
        raise ValueError(not_after_previous(t, previous))
    if code == ly.OUT_OF_REACH:
        of = "" if lhat is None else f" (l1, l2) = {tuple(np.asarray(lhat, float)[:2].tolist())}"
        raise ValueError(f"target out of reach of the estimated kinematics{of} at t = {t} s")
    if code != ly.OK:
        raise ValueError(f"law step failed with code {code} at t = {t} s")


class TDELaw:
    """One law: parameters P, state D, and what it needs from outside (the trajectory, and the
    estimated kinematics) sampled at each update.

    The paper's 2-link arm (the default) gets its estimated kinematics in closed form from the
    estimated link lengths `estimated_lengths`; an n-joint arm from `kinematics`, an object with
    `fill(t, theta, dtheta, ref, kin) -> bool` that writes the layout.KIN entries of the law's
    space (False: x_d out of reach, nothing changed)."""

    def __init__(
        self,
        variant: str,
        P: np.ndarray,
        trajectory: Trajectory,
        estimated_lengths: LengthSignal | None,
        kinematics: object | None = None,
    ) -> None:
        self.variant = variant
        self.P = np.asarray(P, float)
        self.period = float(self.P[..., ly.PERIOD].flat[0])
        self.joints, self.axes = ly.sizes(self.P)
        self.task_axes = self.axes if self.P[..., ly.TASK_SPACE].flat[0] > 0.5 else None
        self.trajectory = trajectory
        self.estimated_lengths = estimated_lengths  # t -> lhat: (l1_hat, l2_hat) or its (6,) row with rates
        self.kinematics = kinematics
        self._O = np.zeros(ly.N_OUT)
        self._kin = np.zeros(ly.N_KIN)
        self._zero_x = np.zeros(self._task_size())
        self.reset()

    def _task_size(self) -> int:
        """m of the reference and the measured x (the joint-space law takes a task reference too)."""
        return 2 if self.kinematics is None else int(self.kinematics.task_size)

    def reset(self) -> None:
        """Forget all history: TDE delay line, velocity difference, adaptive states."""
        self.D = ly.initial_state(self.P)
        self._O[:] = 0.0
        self._updated = False
        self.reference = None  # the (x_d, dx_d, ddx_d) row of the last update
        if self.kinematics is not None and hasattr(self.kinematics, "reset"):
            self.kinematics.reset()

    def update(self, t: float, meas: Measurement) -> np.ndarray:
        """tau for the measurement at time t (a ValueError that changes nothing when t is not
        after the previous update's, or x_d is out of reach in joint space)."""
        t = float(t)
        ref = reference_samples(self.trajectory, [t])[0]
        x = self._zero_x if meas.x is None else np.asarray(meas.x, float)
        tx = t if meas.x_time is None else float(meas.x_time)
        theta, dtheta = np.asarray(meas.theta, float), np.asarray(meas.dtheta, float)
        if self.kinematics is None:
            lhat = length_rows(self.estimated_lengths(t))
            code = planar_law_step(self.P, self.D, t, theta, dtheta, x, tx, ref, lhat, self._kin, self._O)
        else:
            lhat = None
            self._check_sizes(theta, dtheta, None if meas.x is None else x)
            started = self.D[ly.STARTED] > 0.5
            if started and not t > self.D[ly.T_PREV]:
                code = ly.TIME_NOT_INCREASING
            elif not self.kinematics.fill(t, theta, dtheta, ref, self._kin):
                code = ly.OUT_OF_REACH
            else:
                code = law_step(self.P, self.D, t, theta, dtheta, x, tx, ref, self._kin, self._O)
        if code != ly.OK:
            raise_for(code, t, float(self.D[ly.T_PREV]), lhat)
        self._updated, self.reference = True, ref
        return self._O[..., ly.TAU : ly.TAU + self.joints].copy()

    def _check_sizes(self, theta: np.ndarray, dtheta: np.ndarray, x: np.ndarray | None) -> None:
        """An n-joint arm's measurement sizes (the compiled step reads n and m entries unchecked)."""
        n, m = self.joints, self._task_size()
        if theta.shape != (n,) or dtheta.shape != (n,):
            raise ValueError(
                f"theta and dtheta must have shape ({n},), one entry per joint of this arm; "
                f"got {theta.shape} and {dtheta.shape}"
            )
        if x is not None and x.shape != (m,):
            raise ValueError(f"x must have shape ({m},), the arm's task axes; got {x.shape}")

    def record_applied_torque(self, tau: ArrayLike) -> None:
        """The torque actually applied at this step (after limits, or as measured) becomes tau(t-L)
        of the TDE's next step (eq 14), in place of the law's own output."""
        self.D[..., ly.TAU_1 : ly.TAU_1 + self.joints] = tau

    def warm_up(self) -> None:
        """Load the compiled step now, not on the first state (numba loads a kernel's machine code
        on its first call; docs/performance.md says how long that takes): one update at t = 0, then
        the state as it was, at the kinematics' home posture when it has one (a closed-loop IK's
        start must be inside the joint limits), else at 0.1 rad on every joint."""
        saved = self.D.copy(), self._O.copy(), self._updated, self.reference
        batch = self._zero_x.shape[:-1]
        home = getattr(self.kinematics, "home", None)
        theta = (
            np.full(batch + (self.joints,), 0.1)
            if home is None
            else np.broadcast_to(home, batch + (self.joints,)).copy()
        )
        self.update(0.0, Measurement(theta, np.zeros_like(theta), np.ones(self._zero_x.shape)))
        self.D, self._O, self._updated, self.reference = saved
        if self.kinematics is not None and hasattr(self.kinematics, "reset"):
            self.kinematics.reset()

    @property
    def internals(self) -> dict:
        """The named internals of the last update (built when asked for); {} before the first."""
        return ly.internals_of(self.variant, self._O, self.joints, self.axes) if self._updated else {}

    def internal_values(self, index: ArrayLike) -> list:
        """The last update's outputs at `index` (layout.flat_internals), as Python floats."""
        return self._O[..., index].tolist()


class BatchLaw(TDELaw):
    """B laws of one variant on the 2-link arm stepped together: P (B, N_PARAMS); measurements of
    shape (B, 2) in, torques (B, 2) out."""

    def __init__(self, variant: str, P: np.ndarray, trajectory: Trajectory, estimated_lengths: LengthSignal) -> None:
        super().__init__(variant, P, trajectory, estimated_lengths)
        self._O = np.zeros((self.P.shape[0], ly.N_OUT))
        self._kin = np.zeros((self.P.shape[0], ly.N_KIN))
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
            self._kin,
            self._O,
            self._codes,
        )
        bad = np.flatnonzero(self._codes)
        if bad.size:
            self.D, self._O = D0, O0  # all or nothing
            raise_for(int(self._codes[bad[0]]), t, float(D0[bad[0], ly.T_PREV]), lhat[bad[0]])
        self._updated, self.reference = True, ref
        return self._O[:, ly.TAU : ly.TAU + 2].copy()
