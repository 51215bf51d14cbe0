"""The controller's parameters (tde_msgs_bridge.parameters): one table, `PARAMETERS`, and the
law's gains for a variant, `law_parameters`. A module of its own, free of side effects, so that
the bring-up and the docs read it without importing the node (which sets the ROS environment)."""

from __future__ import annotations

import dataclasses
import math

from tde_core.controller import EFFORT_LIMIT_MAX, SAFETY_DEFAULTS, SAFETY_RANGES, START_DEFAULTS, START_RANGES
from tde_core.laws.factory import (
    DESCRIPTIONS,
    PLANAR_ONLY,
    REDUNDANT_DESCRIPTIONS,
    REDUNDANT_UPPER,
    default_params,
    parameter_range,
    validate_params,
)
from tde_core.plausibility import PLAUSIBILITY_DEFAULTS, PLAUSIBILITY_RANGES
from tde_core.scenarios import DEFAULT_READING
from tde_core.trajectory import CIRCLE_MAX
from tde_msgs_bridge.contract import JOINT_NAMES, MAX_JOINTS
from tde_msgs_bridge.parameters import Spec

_SAFETY_MEANING = {
    "safe_ramp_s": "a protective stop ramps the applied torque to zero over this time [s]",
    "hold_max_periods": "rejected inputs in a row before a protective stop",
    "max_time_step_s": "a state stamped more than this after the previous one is a fault [s]",
    "max_tracking_error_m": "a following error beyond this is a fault [m]",
    "max_saturation_s": "the torque held at the effort limit for longer than this is a fault [s]",
    "effort_rate_limit": "the command moves at most this fast [N m/s], per joint (counted as rate_limited)",
}
_START_MEANING = {
    "approach": "tracking that starts off the reference's start first follows a minimum-jerk approach to it",
    "approach_time_s": "the shortest approach [s] (longer when max_speed or max_accel need it)",
    "approach_min_distance_m": "a start closer than this to the reference's start needs no approach [m]",
    "max_speed": "the peak speed of an approach and of a path to a target [m/s]",
    "max_accel": "the peak acceleration of an approach and of a path to a target [m/s^2]",
}
_PLAUSIBILITY_MEANING = {
    "position_min": "the lowest plausible joint angle [rad], per joint",
    "position_max": "the highest plausible joint angle [rad], per joint",
    "position_step_margin_rad": "a position step beyond 2 max|dtheta| dt plus this is implausible [rad]",
    "effort_reading_limit": "an effort reading beyond this is implausible [N m], per joint",
    "pose_step_margin_m": "a pose beyond this (+ pose_accel_max dt^2 / 2) from its constant-velocity prediction "
    "is implausible [m]",
    "pose_accel_max": "the end-effector acceleration the pose check allows over dt, the time since the last "
    "plausible pose [m/s^2]",
}
M = CIRCLE_MAX

# Every parameter of the controller but the law's gains (tde_msgs_bridge.parameters): all are fixed
# at start-up. The range is the largest valid one: a typo is refused with it.
ROBOT_DEFAULT = "planar2"

PARAMETERS = {
    "variant": Spec("afntsm", "the law: joint_ntsm (eq 46), task_ntsm (eq 15 with eq 47), afntsm (eq 22)"),
    "robot": Spec(
        ROBOT_DEFAULT,
        "the arm (tde_description): planar2 (the paper's, closed-form kinematics), planar3, ur5e or panda "
        "(kinematics from the URDF); the per-joint defaults and the law's Mbar follow its description",
    ),
    "autostart": Spec(
        True, "configure and activate at start (as ros2_control's spawner does); false: wait for a lifecycle manager"
    ),
    "case": Spec(
        "nominal", "the scenario whose kinematic estimate the law takes: nominal, 1, 2 or 3", dynamic_typing=True
    ),
    "joints": Spec(
        list(JOINT_NAMES), "the arm's joints by name, in the order of the law's axes (one per joint of robot)"
    ),
    "reading": Spec(DEFAULT_READING, "case 1: whose link lengths vary, plant or estimate"),
    "cumulative": Spec(False, "cases 2 and 3 build on the case before"),
    "sync": Spec(
        "exact", "exact: a state and its pose paired by stamp; latest: the newest pose (a tracker at another rate)"
    ),
    "tde_torque_source": Spec("measured", "tau(t-L) of the TDE: measured (the state's effort) or commanded"),
    "diagnostics_decimation": Spec(1, "/tde/diagnostics every N states", (1, 1_000_000)),
    "trajectory_centre": Spec(
        [1.0, 1.0],
        "planar2: the circle's centre (eq 45) [m] (the other arms track their own circle)",
        (-M["centre"], M["centre"]),
    ),
    "trajectory_radius": Spec(0.6, "planar2: the circle's radius (eq 45) [m], > 0", (0.0, M["radius"])),
    "trajectory_omega": Spec(
        math.pi / 5.0, "planar2: the circle's angular rate (eq 45) [rad/s]", (-M["omega"], M["omega"])
    ),
    "on_bad_input": Spec("hold", "the safe command for a rejected input: hold (the last command) or zero"),
    "effort_limit": Spec(
        [500.0, 500.0], "commands are clamped to this [N m], per joint (counted)", (0.0, EFFORT_LIMIT_MAX)
    ),
    "state_timeout_s": Spec(0.25, "the watchdog: no fresh state for this long is a fault [s]; 0: off", (0.0, 60.0)),
    "input_queue_depth": Spec(1, "depth of the input subscriptions", (1, 1000)),
    "expected_subscribers": Spec(0, "readers of the command topic to wait for before taking inputs", (0, 100)),
    "startup_timeout_s": Spec(30.0, "the longest wait for those readers [s]", (0.0, 3600.0)),
    "trajectory_time": Spec("auto", "where the law's time starts: stamp, since_first_state or auto"),
    "reference": Spec(
        "circle",
        "what to track: circle (eq 45), figure_eight, line (through the circle's centre, along x), hold (the "
        "pose at activation) or topic (hold, then ~/target and ~/trajectory)",
    ),
    "workspace_margin_m": Spec(
        0.05, "reference=topic: a target or point must lie this far inside the estimated workspace [m]", (0.0, 10.0)
    ),
    **{k: Spec(v, _START_MEANING[k], START_RANGES.get(k)) for k, v in START_DEFAULTS.items()},
    "pose_max_age_s": Spec(
        0.1, "sync latest: a pose stamped further than this from its state is refused [s]", (0.0, 10.0)
    ),
    "max_joints": Spec(MAX_JOINTS, "a joint state with more names is rejected before any work", (2, 10_000)),
    **{
        k: Spec(v if k == "hold_max_periods" else float(v), _SAFETY_MEANING[k], SAFETY_RANGES[k])
        for k, v in SAFETY_DEFAULTS.items()
    },
    **{k: Spec(v, _PLAUSIBILITY_MEANING[k], PLAUSIBILITY_RANGES[k]) for k, v in PLAUSIBILITY_DEFAULTS.items()},
}


# the paper's circle on planar2 (eq 45); the other arms track their description's circle
# (tde_core.arms.arm_reference), so these are not theirs: given on such an arm, they are refused
PLANAR2_ONLY = ("trajectory_centre", "trajectory_radius", "trajectory_omega")


def parameters_for(robot: str) -> dict:
    """PARAMETERS with `robot`'s per-joint defaults: for planar2 the table as it is; for the other
    arms the description's joint names and tde_core.arms.controller_limits (its URDF's effort and
    position limits), without PLANAR2_ONLY. ValueError naming the valid robots for an unknown one."""
    if robot == ROBOT_DEFAULT:
        return PARAMETERS
    from tde_core.arms import controller_limits, joint_limits

    defaults = {"joints": joint_limits(robot)["joints"], **controller_limits(robot)}
    return {
        k: dataclasses.replace(v, default=defaults[k]) if k in defaults else v
        for k, v in PARAMETERS.items()
        if k not in PLANAR2_ONLY
    }


def _plain_value(value):
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def law_parameters(variant: str, robot: str = ROBOT_DEFAULT) -> dict:
    """The gains of `variant`'s law with the paper's defaults: the parameters that may change at
    run time (a change is validated, then rebuilds the law). On an arm other than planar2 the
    vectors have its sizes (the paper's default on every axis), Mbar and a redundant arm's
    null-space home are its own (tde_core.arms.ArmEstimate), and the 2-link arm's l1_hat,
    l2_hat and elbow do not apply."""
    if robot == ROBOT_DEFAULT:
        values = default_params(variant)
    else:
        from tde_core.arms import ArmEstimate

        estimate = ArmEstimate(robot)
        checked = validate_params(variant, estimate.law_params(variant), estimate.n, estimate.m)
        values = {k: _plain_value(v) for k, v in checked.items() if k not in PLANAR_ONLY}
    described = {**DESCRIPTIONS, **REDUNDANT_DESCRIPTIONS}
    return {
        name: Spec(
            value,
            described[name],
            None
            if isinstance(value, str)
            else ((-REDUNDANT_UPPER["home"], REDUNDANT_UPPER["home"]) if name == "home" else _range(name)),
            read_only=False,
        )
        for name, value in values.items()
    }


def _range(name: str) -> tuple:
    if name in REDUNDANT_UPPER:
        return 0.0, REDUNDANT_UPPER[name]
    return parameter_range(name)
