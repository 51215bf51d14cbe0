"""The simulator's parameters (tde_msgs_bridge.parameters), in one table: a module of its own, free
of side effects, so that the bring-up and the docs read it without importing the node (which sets
the ROS environment)."""

from __future__ import annotations

import dataclasses

from tde_core.validation import require_choice
from tde_msgs_bridge.contract import JOINT_NAMES
from tde_msgs_bridge.parameters import Spec

ROBOT_DEFAULT = "planar2"
ENGINES = ("auto", "native", "mujoco")


def engine_of(robot: str, engine: str) -> str:
    """The physics `engine` resolves to on `robot` (auto: native for planar2, mujoco for the
    others); ValueError for an unknown engine, or native on an arm that has no closed-form model
    here."""
    require_choice("engine", engine, ENGINES)
    if engine == "auto":
        return "native" if robot == ROBOT_DEFAULT else "mujoco"
    if engine == "native" and robot != ROBOT_DEFAULT:
        raise ValueError(f"engine native is the paper's planar2 model; {robot} runs on engine mujoco (or auto)")
    return engine


# Every parameter of the simulator (tde_msgs_bridge.parameters): default, meaning, range. All are
# fixed once it has started. The range is the largest valid one: a typo is refused with it.
PARAMETERS = {
    "robot": Spec(
        ROBOT_DEFAULT,
        "the arm (tde_description): planar2 (the paper's), planar3, ur5e or panda; the per-joint defaults "
        "(joints, actuator_effort_limit, initial_theta, initial_offset) follow its description",
    ),
    "engine": Spec(
        "auto",
        "the physics: native (the paper's closed-form model, planar2 only), mujoco (the URDF on MuJoCo), or auto "
        "(native for planar2, mujoco for the other arms)",
    ),
    "case": Spec("nominal", "the paper's scenario: nominal, 1, 2 or 3 (section 4.2)", dynamic_typing=True),
    "reading": Spec(
        "plant", "whose link lengths vary in case 1: plant or estimate (on MuJoCo always the estimate: ArmScenario)"
    ),
    "cumulative": Spec(False, "cases 2 and 3 build on the case before (case 2 adds its disturbance to case 1's)"),
    "seed": Spec(0, "seed of all randomness of the scenario (case 3's noise)", (0, 2**32 - 1)),
    "duration_s": Spec(20.0, "length of the run [s]", (0.0, 1e6)),
    "period_s": Spec(0.001, "the control period [s]: one state per period", (0.0, 0.1)),
    "substeps": Spec(0, "RK4 sub-steps per period; 0: the engine's own (native 10, mujoco 1)", (0, 1000)),
    "lockstep": Spec(True, "true: step k -> k+1 only once the command of state k came; false: a 1 kHz wall clock"),
    "initial_theta": Spec(
        [0.0, 0.0], "the joint angles at the start [rad] (use_default_initial_state false)", (-100.0, 100.0)
    ),
    "use_default_initial_state": Spec(True, "start at rest, elbow up, on x_d(0) + initial_offset"),
    "initial_offset": Spec(
        [0.0, 0.0],
        "where the arm starts off the circle's x_d(0) [m] (use_default_initial_state true): a real arm sits "
        "wherever it was left",
        (-10.0, 10.0),
    ),
    "stamp_clock": Spec(
        "sim",
        "the stamps' clock: sim (the run's time from 0, and /clock) or wall (the wall clock's epoch from the start "
        "of the run, no /clock: as a real arm's driver stamps)",
    ),
    "expected_subscribers": Spec(1, "readers of its topics to wait for before the run (2 with a recorder)", (0, 100)),
    "command_timeout_s": Spec(
        0.1, "real time: no valid command for that long -> zero torque [s], >= 2 periods", (0.0, 60.0)
    ),
    "startup_timeout_s": Spec(30.0, "the longest wait for the expected readers [s]", (0.0, 3600.0)),
    "startup_settle_s": Spec(0.3, "how long the readers must stay matched before the run starts [s]", (0.0, 60.0)),
    "clock_decimation": Spec(1, "/clock every N steps", (1, 1_000_000)),
    "actuator_effort_limit": Spec(
        [1000.0, 1000.0], "the actuator limit [N m], per joint: beyond it a command saturates", (0.0, 1e5)
    ),
    "joints": Spec(list(JOINT_NAMES), "the arm's joint names (one per joint of robot), as the controller's"),
    "brake": Spec(
        False,
        "real time: while no valid command came for command_timeout_s (and before the first) the brakes hold "
        "the joints still and states flow, as a real arm's driver does; false: zero torque (the arm falls), and "
        "the run waits for the first command",
    ),
    "max_lag_s": Spec(
        0.1, "real time: behind the wall clock by more than this, resync instead of catching up [s]", (0.0, 10.0)
    ),
}


def parameters_for(robot: str) -> dict:
    """PARAMETERS with `robot`'s per-joint defaults: for planar2 the table as it is; for the other
    arms the description's joint names and effort limits (tde_core.arms.joint_limits), its start
    posture as initial_theta, and a zero initial_offset of its task's size. ValueError naming
    the valid robots for an unknown one."""
    if robot == ROBOT_DEFAULT:
        return PARAMETERS
    from tde_core.arms import joint_limits, start_posture
    from tde_description import DESCRIPTIONS

    limits, m = joint_limits(robot), DESCRIPTIONS[robot].m
    defaults = {
        "joints": limits["joints"],
        "actuator_effort_limit": limits["effort"],
        "initial_theta": start_posture(robot).tolist(),
        "initial_offset": [0.0] * m,
    }
    return {k: dataclasses.replace(v, default=defaults[k]) if k in defaults else v for k, v in PARAMETERS.items()}
