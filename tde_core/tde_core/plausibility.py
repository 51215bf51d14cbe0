"""Plausibility of a state before the law uses it: a reading can be finite and still impossible.

Each state (theta, dtheta, effort, x) is checked against
- joint position limits (`position_min`, `position_max` [rad]; from the robot description later);
- its own recent motion: the position change since the last plausible state against the
  velocities at both ends, |theta_k - theta_j| <= 2 max(|dtheta_k|, |dtheta_j|) dt + `position_step_margin_rad`
  (the factor 2 covers a lagging velocity filter; an integrated joint moves at most
  max |dtheta| dt);
- an effort bound (`effort_reading_limit` [N m]): the effort field is the torque applied;
- the end-effector position against its own recent motion, a constant-velocity prediction from
  the last two plausible poses, within `pose_step_margin_m` + `pose_accel_max` dt^2 / 2 on all
  task axes, dt the time since the last plausible pose, all by the poses' own stamps (a tracker
  at its own rate, whose newest pose serves several states, is checked once per pose, and a pose
  stamped before the last plausible one is rejected; dt is at most the states' time since that
  pose, so a pose stamped ahead earns no wider margin) (not against the kinematic estimate:
  case 1's mismatch is 0.2-0.3 m by design). The second term is what an acceleration can move
  the pose off the prediction: 10 um over one period, but 0.17 m over a 130 ms stall of the
  controller's process, after which the arm has moved on and a fixed margin would reject every
  pose to come.

A state with a non-finite position, velocity or pose is rejected first (NaN passes every
comparison). A state that fails is rejected (the controller answers it with the safe command, and stops
after hold_max_periods in a row); the next is compared with the last plausible one, so a
one-sample glitch costs one state and a real jump becomes a protective stop. With `sync` latest
a bad pose is rejected with every state it serves: from a tracker slower than hold_max_periods + 1
states per pose (33 Hz against 1 kHz states and the default 20), one bad sample is a protective
stop, since the law has had no plausible pose for longer than that budget. The defaults are
far outside every run of the paper (all variants, cases and readings, 20 s: |theta| <= 2.54 rad,
the position step within 3e-7 rad of max |dtheta| dt, the pose 0.88 mm at most from its
prediction, |effort| <= 117 N m), so those runs are untouched, bit for bit.
"""

from __future__ import annotations

import math

import numpy as np

from .limits import all_finite
from .validation import require_in_range, require_vector

PLAUSIBILITY_DEFAULTS = {
    "position_min": [-2.0 * math.pi, -2.0 * math.pi],  # one turn either way: the paper's arm has no stops
    "position_max": [2.0 * math.pi, 2.0 * math.pi],
    "position_step_margin_rad": 0.002,
    "effort_reading_limit": [1000.0, 1000.0],  # the simulator's actuator limit
    "pose_step_margin_m": 0.01,
    # [m/s^2], 2 g: above the end-effector accelerations of every run (the safe start's 2 m/s^2,
    # the circle's 0.24 m/s^2); a pose that jumps by 2 cm and stays is still rejected for 20 ms
    "pose_accel_max": 20.0,
}
POSITION_LIMIT_MAX = 1000.0  # [rad], |position_min|, |position_max|
# each setting's valid range (of each element, for the lists)
PLAUSIBILITY_RANGES = {
    "position_min": (-POSITION_LIMIT_MAX, POSITION_LIMIT_MAX),
    "position_max": (-POSITION_LIMIT_MAX, POSITION_LIMIT_MAX),
    "position_step_margin_rad": (0.0, 10.0),
    "effort_reading_limit": (0.0, 1e5),
    "pose_step_margin_m": (0.0, 10.0),
    "pose_accel_max": (0.0, 1e4),
}


def validate_plausibility(settings: dict, joints: int = 2) -> dict:
    """The plausibility settings over PLAUSIBILITY_DEFAULTS, each checked (ValueError names it).
    The per-joint settings have `joints` entries; on an arm of other than 2 joints the 2-entry
    defaults are broadcast from their first entry."""
    unknown = sorted(set(settings) - set(PLAUSIBILITY_DEFAULTS))
    if unknown:
        raise ValueError(f"unknown plausibility setting(s) {unknown}; valid: {sorted(PLAUSIBILITY_DEFAULTS)}")
    s = {**PLAUSIBILITY_DEFAULTS, **settings}
    if joints != 2:
        for name in ("position_min", "position_max", "effort_reading_limit"):
            if name not in settings:
                s[name] = [PLAUSIBILITY_DEFAULTS[name][0]] * joints
    out = {
        name: require_vector(name, s[name], joints, low=PLAUSIBILITY_RANGES[name][0], high=PLAUSIBILITY_RANGES[name][1])
        for name in ("position_min", "position_max")
    }
    if not np.all(out["position_min"] < out["position_max"]):
        raise ValueError(
            f"position_min must be < position_max element-wise, got {out['position_min'].tolist()}, "
            f"{out['position_max'].tolist()}"
        )
    out["position_step_margin_rad"] = require_in_range(
        "position_step_margin_rad", s["position_step_margin_rad"], *PLAUSIBILITY_RANGES["position_step_margin_rad"]
    )
    out["effort_reading_limit"] = require_vector(
        "effort_reading_limit",
        s["effort_reading_limit"],
        joints,
        positive=True,
        high=PLAUSIBILITY_RANGES["effort_reading_limit"][1],
    )
    for name in ("pose_step_margin_m", "pose_accel_max"):
        out[name] = require_in_range(name, s[name], *PLAUSIBILITY_RANGES[name])
    return out


def as_settings(checked: dict) -> dict:
    """validate_plausibility's result as plain values (for a recorded configuration)."""
    return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in checked.items()}


class InputCheck:
    """The limits (validate_plausibility's result) and the last plausible state."""

    def __init__(self, settings: dict) -> None:
        self.s = settings
        self.forget()

    def forget(self) -> None:
        """A new run or a fresh start: no motion to compare with."""
        self.last = None  # (stamp ns, theta, dtheta)
        self.poses = []  # up to two (pose stamp ns, x, stamp ns of the state it came with), oldest first

    def problem(
        self,
        stamp_ns: int,
        theta: np.ndarray,
        dtheta: np.ndarray,
        effort: np.ndarray | None,
        x: np.ndarray | None,
        x_stamp_ns: int | None = None,
    ) -> str | None:
        """Why the state is implausible, or None (then it is remembered as the last plausible).
        `x_stamp_ns`: the stamp of the pose x when it is not the state's (a tracker at its own
        rate, paired by `sync` latest): the pose is checked on its own time line, and a pose seen
        before (its stamp again, with its position) is not checked again. The margin's time is
        the poses' gap, but no more than the states' time since the state that brought the last
        plausible pose: a pose stamped ahead of its state earns no wider margin."""
        s = self.s
        if not (all_finite(theta) and all_finite(dtheta) and (x is None or all_finite(x))):
            pose = "" if x is None else f", end-effector position {x.tolist()} m"
            return f"non-finite state: joint position {theta.tolist()} rad, velocity {dtheta.tolist()} rad/s{pose}"
        pose_ns = stamp_ns
        if x_stamp_ns is not None:
            try:
                pose_ns = int(x_stamp_ns)
            except (TypeError, ValueError, OverflowError):
                return f"end-effector pose stamp {x_stamp_ns!r} is not a whole number of nanoseconds"
        out = (theta < s["position_min"]) | (theta > s["position_max"])
        if out.any():
            return (
                f"joint position {theta.tolist()} rad outside the limits [{s['position_min'].tolist()}, "
                f"{s['position_max'].tolist()}] (position_min, position_max)"
            )
        if effort is not None and all_finite(effort) and np.any(np.abs(effort) > s["effort_reading_limit"]):
            return f"effort {effort.tolist()} N m beyond effort_reading_limit {s['effort_reading_limit'].tolist()}"
        if self.last is not None:
            t_last, theta_last, dtheta_last = self.last
            dt = (stamp_ns - t_last) / 1e9
            allowed = 2.0 * np.maximum(np.abs(dtheta), np.abs(dtheta_last)) * dt + s["position_step_margin_rad"]
            step = np.abs(theta - theta_last)
            if np.any(step > allowed):
                return (
                    f"joint position stepped by {step.tolist()} rad in {dt:.6g} s, more than velocity x dt "
                    f"allows ({allowed.tolist()} rad with position_step_margin_rad = "
                    f"{s['position_step_margin_rad']})"
                )
        seen = False  # the pose of the last plausible state again (a tracker slower than the states)
        if x is not None and self.poses:
            t_last, x_last, state_ns = self.poses[-1]
            if pose_ns < t_last:
                return (
                    f"end-effector pose stamped {(t_last - pose_ns) / 1e9:.6g} s before the last plausible one "
                    f"({pose_ns / 1e9:.6f} s against {t_last / 1e9:.6f} s)"
                )
            seen = pose_ns == t_last
            if seen and not np.array_equal(x, x_last):
                return (
                    f"end-effector position {x.tolist()} m with the stamp of the last plausible pose, "
                    f"which was at {x_last.tolist()} m"
                )
            if not seen:
                predicted = x_last
                if len(self.poses) == 2:
                    (t0, x0, _), (t1, x1, _) = self.poses
                    predicted = x1 + (x1 - x0) * ((pose_ns - t1) / (t1 - t0))
                miss = math.hypot(*[x[i] - predicted[i] for i in range(len(x))])
                gap = min(pose_ns - t_last, stamp_ns - state_ns) / 1e9
                allowed = s["pose_step_margin_m"] + 0.5 * s["pose_accel_max"] * gap * gap
                if miss > allowed:
                    return (
                        f"end-effector position {x.tolist()} m is {miss:.4g} m from where its recent motion "
                        f"puts it, more than {allowed:.4g} m (pose_step_margin_m = {s['pose_step_margin_m']} m "
                        f"+ pose_accel_max = {s['pose_accel_max']} m/s^2 x ({gap:.4g} s)^2 / 2)"
                    )
        self.last = (stamp_ns, theta, dtheta)
        if x is not None and not seen:
            self.poses = (self.poses + [(pose_ns, x, stamp_ns)])[-2:]
        return None
