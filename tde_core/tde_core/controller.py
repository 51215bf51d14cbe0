"""A TDE law as a hardware-agnostic controller, in ros2_control's shape: configured once, then
`update(stamp_ns, theta, dtheta, effort, x) -> Step` for every state (`Step.rejected` says why
the law could not use it; then command `safe_command()`, as when the states stop). The ROS node
(tde_controller_node) is glue around it; counterfactual replay (tde_analysis.replay) feeds it
a bag's states, so both apply the same policy:

- the law's time t from the state stamps (`trajectory_time`, `time_origin_ns`);
- a new run when a stamp goes back after a new run was announced (a restarted simulator, a replay
  from the start), and a fresh start after a reset: TDE history and adaptive states restart,
  tau(t-L) at the torque being applied, so there is no spike from a stale delay line;
- tau(t-L) of eq 14 from the effort reported with the state (`tde_torque_source="measured"`:
  the torque really applied) or the law's own last output (`"commanded"`);
- the plausibility of each state (tde_core.plausibility: joint limits, position steps against the
  velocities, an effort bound, the pose against its own recent motion): an implausible state is
  rejected; a torque source that falls back (no finite effort in the state) is said (Step.torque_source);
- the effort limit, a non-finite output replaced by the safe command and the law restarted;
- faults and the protective stop (industrial drives' and ros2_control's rule: lost feedback or an
  implausible run stops the arm, and only an explicit reset re-arms it): a step in time back
  (unless a new run was announced, `announce_new_run`) or forward beyond `max_time_step_s`, a
  following error beyond `max_tracking_error_m`, the effort limit held longer than
  `max_saturation_s`, rejected inputs for more than `hold_max_periods` states in a row, or the
  states stopping (`protective_stop`, the node's watchdog). Then `update` answers no state, and
  `stop_command(now)` ramps the torque being applied to zero over `safe_ramp_s` and then gives
  None: the node stops publishing, so the driver's own command timeout fires. `reset()` re-arms.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike

from .kinematics import forward_kinematics, jacobian
from .laws import Measurement, default_params, make_law
from .laws import layout as ly
from .laws.law import not_after_previous
from .limits import all_finite, rate_limit, saturate
from .plausibility import PLAUSIBILITY_DEFAULTS, InputCheck, validate_plausibility
from .references import (
    Shifted,
    approach,
    approach_duration,
    first_outside,
    hold,
    plan_to_target,
    quintic_spline,
)
from .timebase import TRAJECTORY_TIMES, time_origin_ns
from .trajectory import LengthSignal, Trajectory
from .validation import require_choice, require_in_range, require_vector

TORQUE_SOURCES = ("measured", "commanded")
PLANAR_EFFORT_LIMIT = (500.0, 500.0)  # [N m]: the paper's arm's effort_limit by default
EFFORT_LIMIT_MAX = 1e4  # [N m]: the largest effort_limit (a typo such as 1e308 is refused)
ON_BAD_INPUT = ("hold", "zero")

# The fault limits (docs/reliability.md): every run of the paper stays inside them
# (joint_ntsm's error reaches 0.38 m by design, torques peak at ~120 N m against 500).
SAFETY_DEFAULTS = {
    "safe_ramp_s": 0.2,
    "hold_max_periods": 20,
    "max_time_step_s": 0.25,
    "max_tracking_error_m": 0.5,
    "max_saturation_s": 0.1,
    # [N m/s] well above every run of the paper (afntsm in case 3 peaks near 4e4 N m/s from the
    # pose noise, docs/reliability.md), so that it stops a step of the command (a start off the
    # reference) and leaves those runs alone
    "effort_rate_limit": 1e5,
}
SAFETY_RANGES = {
    "safe_ramp_s": (0.0, 10.0),
    "hold_max_periods": (0, 100_000),
    "max_time_step_s": (1e-6, 10.0),
    "max_tracking_error_m": (1e-6, 100.0),
    "max_saturation_s": (0.0, 60.0),
    "effort_rate_limit": (1.0, 1e7),
}

# The safe start (docs/real_arm.md): tracking that starts away from the reference's start first
# follows a minimum-jerk approach from the measured x to it (tde_core.references.approach). The
# paper's runs start on x_d(0), within approach_min_distance_m, and are left as they are.
START_DEFAULTS = {
    "approach": True,
    "approach_time_s": 2.0,
    "approach_min_distance_m": 0.005,
    "max_speed": 0.5,
    "max_accel": 2.0,
}
START_RANGES = {
    "approach_time_s": (0.0, 600.0),
    "approach_min_distance_m": (0.0, 10.0),
    "max_speed": (1e-6, 100.0),
    "max_accel": (1e-6, 1000.0),
}

APPROACH_MIN_SPEED = 1e-3  # [m/s]: an arm moving faster than this at the start is taken by an approach
APPROACH_GROWTH, APPROACH_STRETCHES = 1.1, 50  # an approach beyond the limits: 10 % longer, up to 117 times
# a planned path is checked against the workspace and the limits at every period, up to this many
# samples (two minutes at 1 kHz; a longer path more coarsely)
PATH_CHECK_SAMPLES = 120_000


def validate_start(settings: dict) -> dict:
    """The safe start's settings over START_DEFAULTS, each checked (ValueError names it)."""
    unknown = sorted(set(settings) - set(START_DEFAULTS))
    if unknown:
        raise ValueError(f"unknown start setting(s) {unknown}; valid: {sorted(START_DEFAULTS)}")
    out = {**START_DEFAULTS, **settings}
    if not isinstance(out["approach"], bool):
        raise ValueError(f"approach must be true or false, got {out['approach']!r}")
    for name, (low, high) in START_RANGES.items():
        out[name] = require_in_range(name, out[name], low, high)
    return out


def validate_safety(settings: dict) -> dict:
    """The fault limits over SAFETY_DEFAULTS, each checked against its range (ValueError names it)."""
    unknown = sorted(set(settings) - set(SAFETY_DEFAULTS))
    if unknown:
        raise ValueError(f"unknown safety setting(s) {unknown}; valid: {sorted(SAFETY_DEFAULTS)}")
    out = {}
    for name, default in SAFETY_DEFAULTS.items():
        low, high = SAFETY_RANGES[name]
        value = require_in_range(name, settings.get(name, default), low, high)
        if name == "hold_max_periods":
            if value != int(value):
                raise ValueError(f"hold_max_periods must be a whole number of states, got {value!r}")
            value = int(value)
        out[name] = value
    return out


@dataclasses.dataclass
class Step:
    """What one update gave: the torque to command (None when rejected), and what happened on the
    way (also when rejected: a new run begins with its first state, usable or not)."""

    tau: np.ndarray | None
    t: float  # the law's time [s]
    rejected: str | None = None  # why the law could not use the state: command safe_command()
    restarted: str | None = None  # why the law restarted before this update, or None
    went_back: bool = False  # the stamp was before the last one: a new run
    origin_changed: bool = False  # time_origin_ns was (re)set by this state
    clamped: bool = False  # the law's torque was beyond effort_limit
    rate_limited: bool = False  # the torque moved faster than effort_rate_limit from the last one
    fault: str | None = None  # this state started a protective stop, and why
    approach_s: float | None = None  # tracking started with this state, by an approach this long [s]
    torque_source: str | None = None  # tau(t-L)'s source changed with this state, and how


def _norm(v: ArrayLike) -> float:
    """|v| of a 2- or 3-vector (math.hypot of its entries: for 2, the value the planar code had)."""
    return math.hypot(*np.asarray(v, float).tolist())


class TDEController:
    def __init__(
        self,
        variant: str,
        gains: dict,
        trajectory: Trajectory | None = None,
        estimated_lengths: LengthSignal | None = None,
        effort_limit: ArrayLike | None = None,
        trajectory_time: str = "auto",
        tde_torque_source: str = "measured",
        on_bad_input: str = "hold",
        time_origin: int | None = None,
        hold_at_start: bool = False,
        arm: object | None = None,
        **limits,
    ) -> None:
        """`gains`: make_law's parameters of `variant` (validated there); `estimated_lengths`: the
        estimated link lengths lhat as a callable of t (case 1's estimate reading) or None;
        `time_origin`: a known time origin [stamp ns] (offline replay of a recorded run), else the
        first state sets it; `limits`: the fault limits (SAFETY_DEFAULTS), the safe start's
        settings (START_DEFAULTS) and the plausibility settings (plausibility.PLAUSIBILITY_DEFAULTS).
        `hold_at_start`: the reference is the pose where tracking starts, held (`trajectory` is
        not used). `arm`: an n-joint arm's estimate (tde_core.arms.ArmEstimate) in place of the
        paper's 2-link closed form: the law's kinematics come from it, `trajectory` defaults to
        its reference, `estimated_lengths` does not apply, and `effort_limit` and the plausibility
        vectors have one entry per joint."""
        self.variant = variant
        self.arm = arm
        if arm is not None:
            if estimated_lengths is not None:
                raise ValueError("an arm's estimate takes its length scales from its scenario, not estimated_lengths")
            trajectory = arm.trajectory if trajectory is None else trajectory
        self.joints = 2 if arm is None else arm.n
        self.task_size = 2 if arm is None else arm.m
        if arm is not None:  # the arm's own limits where none are given (arms.controller_limits)
            limits = {**{k: v for k, v in arm.limits.items() if k != "effort_limit"}, **limits}
            effort_limit = arm.limits["effort_limit"] if effort_limit is None else effort_limit
        elif effort_limit is None:
            effort_limit = PLANAR_EFFORT_LIMIT
        self.trajectory, self.estimated_lengths = trajectory, estimated_lengths
        self.effort_limit = require_vector(
            "effort_limit", effort_limit, self.joints, positive=True, high=EFFORT_LIMIT_MAX
        )
        self.trajectory_time = require_choice("trajectory_time", trajectory_time, TRAJECTORY_TIMES)
        self.use_measured_torque = require_choice("tde_torque_source", tde_torque_source, TORQUE_SOURCES) == "measured"
        self.hold_on_bad = require_choice("on_bad_input", on_bad_input, ON_BAD_INPUT) == "hold"
        self.gains = dict(gains)
        self.law = self._build(self.gains)
        self.last_tau = np.zeros(self.joints)
        self.time_origin_ns = time_origin
        self.last_stamp_ns: int | None = None
        self.stale = False
        self.safety = validate_safety(
            {k: v for k, v in limits.items() if k not in PLAUSIBILITY_DEFAULTS and k not in START_DEFAULTS}
        )
        self.start = validate_start({k: v for k, v in limits.items() if k in START_DEFAULTS})
        self.hold_at_start = bool(hold_at_start)
        self.base_reference = self.law.trajectory  # what to track once started (trajectory, or the circle)
        self._start_pending = True  # the next usable state starts tracking (begin_tracking)
        self.started_once = False  # tracking started before (a start now is a restart)
        self.last_t: float | None = None  # the law's time of the last update
        self.plausibility = validate_plausibility(
            {k: v for k, v in limits.items() if k in PLAUSIBILITY_DEFAULTS}, self.joints
        )
        self.input_check = InputCheck(self.plausibility)
        self.torque_fallback = False  # tde_torque_source measured, but tau(t-L) from the command
        self.fault: str | None = None  # a protective stop, and why: no state is answered
        self.new_run_announced = False
        self.saturated_since_ns: int | None = None
        self.rejected_in_a_row = 0
        self._ramp = None  # (start [s], torque at the stop) once stop_command ran
        self._ramp_done = False
        self._ramping_down = False  # deactivated: the ramp to zero, no fault

    def _build(self, gains, tau_init=None):
        g = dict(gains)
        if tau_init is not None:
            g["tau_init"] = list(tau_init)
        if self.arm is not None:  # a fresh kinematics: joint_ntsm's IK starts again from the state
            kinematics = self.arm.kinematics(self.variant, g.get("period", default_params(self.variant)["period"]))
            return make_law(self.variant, trajectory=self.trajectory, kinematics=kinematics, **g)
        return make_law(self.variant, trajectory=self.trajectory, estimated_lengths=self.estimated_lengths, **g)

    def set_gains(self, gains: dict) -> None:
        """New gains at run time: a new law, tau(t-L) at the last command (ValueError, nothing
        changed, when a value is invalid)."""
        law = self._build(gains, tau_init=self.last_tau)
        self.gains, self.law = dict(gains), law

    def safe_command(self) -> np.ndarray:
        """What to command when an input is rejected (`on_bad_input`); it becomes the last command,
        from which the next one is rate-limited and a ramp starts."""
        if not self.hold_on_bad:
            self.last_tau = np.zeros(self.joints)
        return self.last_tau

    def reject(self, reason: str) -> str | None:
        """An input the law cannot use (the node answers it with safe_command()). Past
        hold_max_periods rejections in a row the controller stops: returns that fault, else None."""
        self.rejected_in_a_row += 1
        if self.fault is None and self.rejected_in_a_row > self.safety["hold_max_periods"]:
            return self.protective_stop(
                f"{self.rejected_in_a_row} inputs in a row rejected (hold_max_periods = "
                f"{self.safety['hold_max_periods']}); the last: {reason}"
            )
        return None

    # -- faults -------------------------------------------------------------------
    def protective_stop(self, reason: str) -> str:
        """Stop: no state is answered until reset(); stop_command ramps the torque to zero."""
        if self.fault is None:
            self.fault = reason
            if not self._ramping_down:  # a deactivation's ramp in progress goes on as it is
                self._ramp, self._ramp_done = None, False
        return self.fault

    def stop_command(self, now_s: float) -> np.ndarray | None:
        """During a protective stop, the torque to command at wall time `now_s` [s]: the torque
        being applied when it stopped, ramped linearly to zero over safe_ramp_s from the first call,
        then zero once; after that None (command nothing: the driver's command timeout takes
        over). None also when there is no protective stop."""
        if (self.fault is None and not self._ramping_down) or self._ramp_done:
            return None
        if self._ramp is None:
            self._ramp = (now_s, self.last_tau.copy())
        start, tau0 = self._ramp
        ramp = self.safety["safe_ramp_s"]
        left = 1.0 - (now_s - start) / ramp if ramp > 0 else 0.0
        if left <= 0.0:
            self._ramp_done = True
            self.last_tau = np.zeros(self.joints)
            return self.last_tau
        self.last_tau = tau0 * left  # what is commanded: a restart is rate-limited from it
        return self.last_tau

    def activate(self) -> None:
        """Start tracking (again): a deactivation's ramp ends, and the next state restarts the law
        (tau(t-L) at its measured effort) whatever its stamp, as after reset(). Before the first
        state there is nothing to restart: the first state starts the law as it is."""
        self._ramp, self._ramp_done, self._ramping_down = None, False, False
        if self.last_stamp_ns is not None:
            self.stale, self.last_stamp_ns = True, None
        self.saturated_since_ns, self.rejected_in_a_row = None, 0
        self._start_pending, self.last_t = True, None

    def ramp_down(self) -> None:
        """A deactivation, no fault: stop_command ramps the torque being applied to zero."""
        self._ramping_down, self._ramp, self._ramp_done = True, None, False

    def announce_new_run(self) -> None:
        """A new run starts (the simulator's status says so): the next state may be stamped before
        the last one, and then restarts the law instead of faulting."""
        self.new_run_announced = True

    def reset(self) -> bool:
        """Re-arm after a protective stop: the next state restarts the law (tau(t-L) at the applied
        torque) whatever its stamp; the time origin is kept. False (nothing done) when not stopped."""
        if self.fault is None:
            return False
        self.fault, self.stale, self.last_stamp_ns = None, True, None
        self.saturated_since_ns, self.rejected_in_a_row, self._ramp = None, 0, None
        self._start_pending, self.last_t = True, None  # the arm may be anywhere now: start again
        return True

    def _stop(self, step: Step, reason: str) -> Step:
        step.rejected = step.fault = self.protective_stop(reason)
        return step

    def update(
        self,
        stamp_ns: int,
        theta: np.ndarray,
        dtheta: np.ndarray,
        effort: np.ndarray | None = None,
        x: np.ndarray | None = None,
        x_stamp_ns: int | None = None,
    ) -> Step:
        """The torque for the state stamped `stamp_ns`, or why it was rejected (a stamp equal to the
        last one, x_d out of reach, a non-finite torque: nothing of the law changed but what the
        Step says), or the fault that stopped the controller (Step.fault). `x_stamp_ns`: the stamp
        of the pose x (a tracker at its own rate); None: the state's."""
        if self.fault is not None:
            t = (stamp_ns - (self.time_origin_ns or 0)) / 1e9
            return Step(None, t, rejected=f"protective stop ({self.fault}); call reset to re-arm")
        if stamp_ns == self.last_stamp_ns:
            t = (stamp_ns - self.time_origin_ns) / 1e9
            return Step(None, t, rejected=not_after_previous(t, t))
        went_back = self.last_stamp_ns is not None and stamp_ns < self.last_stamp_ns
        if self.last_stamp_ns is not None:
            jump = (stamp_ns - self.last_stamp_ns) / 1e9
            t = (stamp_ns - self.time_origin_ns) / 1e9
            if went_back and not self.new_run_announced:
                return self._stop(
                    Step(None, t),
                    f"time went back by {-jump:.6g} s (from {self.last_stamp_ns / 1e9:.3f} s "
                    f"to {stamp_ns / 1e9:.3f} s) and no new run was announced",
                )
            if jump > self.safety["max_time_step_s"]:
                return self._stop(
                    Step(None, t),
                    f"time stepped forward by {jump:.6g} s (max_time_step_s = {self.safety['max_time_step_s']} s)",
                )
        self.new_run_announced = False
        origin_changed = self.time_origin_ns is None or went_back
        if origin_changed:
            self.time_origin_ns = time_origin_ns(self.trajectory_time, stamp_ns)
        t = (stamp_ns - self.time_origin_ns) / 1e9
        restarted = None
        fresh = self.stale or went_back  # the law restarts with this state
        if fresh:
            self.input_check.forget()
        implausible = self.input_check.problem(stamp_ns, theta, dtheta, effort, x, x_stamp_ns)
        measured = effort is not None and all_finite(effort) and implausible is None
        if fresh:
            restarted = (
                f"time went back from {self.last_stamp_ns / 1e9:.3f} s to {stamp_ns / 1e9:.3f} s"
                if went_back
                else "fresh state again"
            )
            self.law = self._build(self.gains, tau_init=effort if measured else self.last_tau)
            if measured:  # the torque the arm has now: the next command is rate-limited from it
                self.last_tau = np.array(effort, float)
            self.stale, self.saturated_since_ns = False, None
        self.last_stamp_ns = stamp_ns
        step = Step(None, t, None, restarted, went_back, origin_changed)
        if implausible:
            step.rejected = f"implausible state: {implausible}"
            return step
        if self.use_measured_torque:
            if measured:
                self.law.record_applied_torque(effort)
            if self.torque_fallback == measured:  # the source changes
                self.torque_fallback = not measured
                step.torque_source = (
                    "tde_torque_source measured: the state has no finite effort "
                    f"({effort if effort is None else effort.tolist()}); tau(t-L) is the commanded torque until it has"
                    if not measured
                    else "tde_torque_source measured: the state has an effort again; tau(t-L) is it"
                )
        if self._start_pending or went_back:
            step.approach_s = self.begin_tracking(t, theta, dtheta, x)
        try:
            x_time = None if x_stamp_ns is None else (int(x_stamp_ns) - self.time_origin_ns) / 1e9
            tau = self.law.update(t, Measurement(theta, dtheta, x, x_time))
        except ValueError as exc:  # x_d out of reach of the estimated kinematics
            step.rejected = str(exc)
            return step
        if not all_finite(tau):
            self.law = self._build(self.gains, tau_init=self.last_tau)
            step.rejected = f"the law produced a non-finite torque {tau.tolist()}; restarting it"
            return step
        error = self.following_error(theta, x)
        if error > self.safety["max_tracking_error_m"]:
            return self._stop(
                step,
                f"following error {error:.4g} m beyond max_tracking_error_m = {self.safety['max_tracking_error_m']} m",
            )
        limited = saturate(tau, self.effort_limit)
        if limited is not tau:
            step.clamped, tau = True, limited
            self.law.record_applied_torque(tau)
            if self.saturated_since_ns is None:
                self.saturated_since_ns = stamp_ns
            elif (stamp_ns - self.saturated_since_ns) / 1e9 > self.safety["max_saturation_s"]:
                return self._stop(
                    step,
                    f"torque at the effort limit {self.effort_limit.tolist()} N m for over "
                    f"max_saturation_s = {self.safety['max_saturation_s']} s",
                )
        else:
            self.saturated_since_ns = None
        stepped = rate_limit(tau, self.last_tau, self.safety["effort_rate_limit"] * self.law.period)
        if stepped is not tau:
            step.rate_limited, tau = True, stepped
            self.law.record_applied_torque(tau)
        self.rejected_in_a_row = 0
        self.last_tau = step.tau = tau
        self.last_t = t
        return step

    # -- what to track --------------------------------------------------------------
    def begin_tracking(self, t0: float, theta: np.ndarray, dtheta: np.ndarray, x: np.ndarray | None) -> float:
        """Tracking starts with the state at t0 (the first, or the first after activate() or
        reset()): the reference (the configured one, or the pose held with hold_at_start) is
        reached first by a minimum-jerk approach from the measured x and velocity when x is over
        approach_min_distance_m from the reference's start or the arm moves. The reference then
        starts at t0, but at the first start without an approach, which keeps x_d(t) on
        trajectory_time's clock. A law without a measured x (joint_ntsm) has no approach: its
        effort limits guard the start. Returns the approach's duration [s] (0: none)."""
        self._start_pending = False
        base = self.base_reference
        if self.hold_at_start:
            base = hold(x if x is not None else self.estimated_position(t0, theta))
        first = not self.started_once
        self.started_once = True
        # the point tracked next without an approach: on the first start x_d(t0), on trajectory_time's
        # clock; on a restart the reference's own start
        tracked = base.sample(t0 if first else 0.0)[0]
        reference, duration = base, 0.0
        if x is not None and self.start["approach"]:
            distance = math.dist(np.asarray(x, float).tolist(), tracked.tolist())
            # the arm's velocity in the law's kinematics: an approach starts with it, so that a
            # moving arm (one that fell while no one commanded it) is taken from where it goes
            v = self.estimated_velocity(t0, theta, dtheta)
            speed = _norm(v)
            if distance > self.start["approach_min_distance_m"] or speed > APPROACH_MIN_SPEED:
                s = self.start
                # a moving start first needs its stopping distance v^2 / (2 a) more room; then the
                # approach is lengthened until its peaks are within the limits (a start already
                # faster than max_speed cannot be, and gets the longest tried)
                room = distance + speed * speed / (2.0 * s["max_accel"])
                duration = approach_duration(room, s["max_speed"], s["max_accel"], s["approach_time_s"])
                # no slower than what it starts from and joins: a reference may start faster
                _, dx0, ddx0 = base.sample(0.0)
                top_speed = max(s["max_speed"], speed, _norm(dx0))
                top_accel = max(s["max_accel"], _norm(ddx0))
                for _ in range(APPROACH_STRETCHES):
                    reference = approach(base, x, duration, v)
                    peak_speed, peak_accel = reference.segment.peaks()
                    if peak_speed <= top_speed * (1 + 1e-9) and peak_accel <= top_accel * (1 + 1e-9):
                        break
                    duration *= APPROACH_GROWTH
        if reference is base and (first or t0 == 0.0):  # no approach: x_d(t) on trajectory_time's clock
            self.set_reference(base)
        else:  # a restart, or an approach: the reference starts at t0
            self.set_reference(reference if t0 == 0.0 else Shifted(reference, t0))
        return duration

    def set_reference(self, reference: Trajectory) -> None:
        """Track `reference` (in the law's time) from the next update on; the law goes on as it is."""
        self.trajectory = self.law.trajectory = reference

    def estimated_position(self, t: float, theta: ArrayLike) -> np.ndarray:
        """Where the estimated kinematics at time t put the end effector (the task axes)."""
        if self.arm is not None:
            return self.arm.position(t, theta)
        return forward_kinematics(self.law.estimated_lengths(t)[:2], theta)

    def estimated_velocity(self, t: float, theta: ArrayLike, dtheta: ArrayLike) -> np.ndarray:
        """J_hat(theta) dtheta at time t: the end effector's velocity in the law's kinematics."""
        if self.arm is not None:
            return self.arm.task_velocity(t, theta, dtheta)
        return jacobian(self.law.estimated_lengths(t)[:2], theta) @ np.asarray(dtheta, float)

    def _require_planar(self, what: str) -> None:
        if self.arm is not None:
            raise ValueError(
                f"{what} is for the paper's 2-link arm (its workspace check is the 2-link annulus); "
                f"on {self.arm.robot} the reference is its circle or the pose held at the start"
            )

    def lhat_now(self) -> np.ndarray:
        """The estimated link lengths at the last update (its time, or 0 before any)."""
        self._require_planar("lhat_now")
        return np.asarray(self.law.estimated_lengths(self.last_t or 0.0), float)

    def _current_reference(self) -> tuple[float, np.ndarray]:
        """(t, (x_d, dx_d, ddx_d) row) of the last update: what a new path starts from. ValueError
        when there is none to start from (no state since the start, an activation or a reset)."""
        if self.fault is not None:
            raise ValueError(f"protective stop ({self.fault})")
        if self._start_pending or self.last_t is None or self.law.reference is None:
            raise ValueError("no state tracked yet since the start: a path starts from the current reference")
        return self.last_t, np.asarray(self.law.reference, float)

    def _path_problem(self, path: Trajectory, t0: float, t1: float, margin: float) -> str | None:
        """The first sample of `path` over [t0, t1] outside the estimated workspace less `margin`,
        or beyond max_speed or max_accel, or None."""
        s = self.start
        times = np.linspace(t0, t1, max(2, min(PATH_CHECK_SAMPLES, int((t1 - t0) / self.law.period) + 1)))
        x, dx, ddx = path.sample(times)
        found = first_outside(x, self.lhat_now()[:2], margin)
        if found is not None:
            return f"the path at t = {times[found[0]]:.6g} s: {found[1]}"
        speed, accel = np.hypot(*dx.T).max(), np.hypot(*ddx.T).max()
        if speed > s["max_speed"] * (1 + 1e-9) or accel > s["max_accel"] * (1 + 1e-9):
            return (
                f"the path needs {speed:.4g} m/s and {accel:.4g} m/s^2, beyond max_speed = {s['max_speed']:g} m/s "
                f"or max_accel = {s['max_accel']:g} m/s^2"
            )
        return None

    def follow_target(self, x1: ArrayLike, margin: float = 0.0) -> float:
        """Go to the set point x1: a minimum-jerk path from the current reference (its position,
        velocity and acceleration at the last update) to rest at x1 within max_speed and max_accel,
        every point of it inside the estimated workspace less `margin` [m]. Returns its duration
        [s]; ValueError (nothing changed) when there is no such path."""
        self._require_planar("a target")
        t0, ref = self._current_reference()
        s = self.start
        path = plan_to_target(ref[0:2], ref[2:4], ref[4:6], x1, t0, s["max_speed"], s["max_accel"])
        problem = self._path_problem(path, t0, path.end, margin)
        if problem:
            raise ValueError(problem)
        self.set_reference(path)
        return path.end - t0

    def follow_trajectory(
        self,
        times: ArrayLike,
        points: ArrayLike,
        velocities: ArrayLike | None,
        accelerations: ArrayLike | None,
        margin: float = 0.0,
    ) -> float:
        """Follow time-stamped points (the law's time), by quintic splines blended from the
        current reference, inside the estimated workspace less `margin` [m] and within max_speed
        and max_accel all along. Returns the time of the last point; ValueError (nothing changed)
        for times that do not increase or lie before now, non-finite values, mismatched lengths,
        a path out of the workspace or beyond the limits."""
        self._require_planar("a trajectory")
        t0, ref = self._current_reference()
        spline = quintic_spline(times, points, velocities, accelerations, start=(t0, ref[0:2], ref[2:4], ref[4:6]))
        problem = self._path_problem(spline, t0, spline.end, margin)
        if problem:
            raise ValueError(problem)
        self.set_reference(spline)
        return spline.end

    def following_error(self, theta: ArrayLike, x: ArrayLike | None = None) -> float:
        """||x_d - x|| of the last update: x measured, or for a law without a pose (joint_ntsm) the
        end-effector where the estimated kinematics put it."""
        ref = self.law.reference
        if x is None:
            x = self.estimated_position(self.law.D[ly.T_PREV], theta)
        return math.hypot(*[ref[i] - x[i] for i in range(self.task_size)])

    @property
    def reference(self) -> np.ndarray | None:
        """The (x_d, dx_d, ddx_d) row of the last update (None before the first)."""
        return self.law.reference

    def internal_values(self, index: ArrayLike) -> list:
        """The law's last outputs at `index` (layout.flat_internals), as Python floats."""
        return self.law.internal_values(index)

    def warm_up(self) -> None:
        """Load the law's compiled step now (TDELaw.warm_up)."""
        self.law.warm_up()
