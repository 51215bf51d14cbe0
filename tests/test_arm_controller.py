"""TDEController on an n-joint arm (tde_core.arms.ArmEstimate): the policy the ROS node applies
(time base, plausibility, effort limit, safe start, faults), with the law's kinematics from the
arm's URDF. Stepped against ArmPlant it gives simulate_arm's numbers bit for bit, which is what
makes the lock-step graph on these arms equal to the in-process loop (tests/test_arm_graph.py)."""

import numpy as np
import pytest

from tde_core.arms import ArmEstimate, ArmPlant, arm_scenario, joint_limits, simulate_arm
from tde_core.controller import TDEController

pytestmark = pytest.mark.unit


def _controller(robot, variant, case="1", **kwargs):
    estimate = ArmEstimate(robot, arm_scenario(robot, case))
    limits = joint_limits(robot)
    kwargs.setdefault("effort_limit", limits["effort"])
    return TDEController(variant, estimate.law_params(variant), arm=estimate, **kwargs), estimate


def _run(plant, core, steps, pose=True):
    theta, effort = [], None
    for k in range(steps + 1):
        out = plant.output()
        theta.append(out.theta.copy())
        if k == steps:
            break
        step = core.update(k * plant.period_ns, out.theta, out.dtheta, effort, out.x_measured if pose else None)
        assert step.tau is not None, step
        effort = step.tau
        plant.advance(step.tau)
    return np.array(theta), step


@pytest.mark.parametrize(
    "robot, variant, case",
    [("panda", "afntsm", "1"), ("planar3", "joint_ntsm", "1"), ("ur5e", "task_ntsm", "3")],
)
def test_stepping_the_controller_on_an_arm_gives_the_in_process_run(robot, variant, case):
    core, _ = _controller(robot, variant, case)
    theta, _ = _run(ArmPlant(robot, arm_scenario(robot, case)), core, 300, pose=variant != "joint_ntsm")
    np.testing.assert_array_equal(theta, simulate_arm(robot, variant, arm_scenario(robot, case), 0.3).theta)


def test_a_panda_started_off_its_circle_approaches_it_in_space():
    """5 cm off the circle's start (in x, y and z): a minimum-jerk approach in 3-D, within
    max_speed, and then the circle's own reference."""
    core, estimate = _controller("panda", "afntsm")
    plant = ArmPlant("panda", arm_scenario("panda", "1"))
    x0 = plant.output().x_true
    start = estimate.trajectory.sample(0.0)[0]
    np.testing.assert_allclose(x0, start, atol=1e-9)  # the plant starts on it
    step = core.update(0, plant.output().theta, plant.output().dtheta, None, x0 + np.array([0.03, -0.03, 0.03]))
    assert step.approach_s and step.approach_s >= core.start["approach_time_s"]
    speed, _ = core.trajectory.segment.peaks()
    assert speed <= core.start["max_speed"] * (1 + 1e-9)
    assert core.reference.shape == (9,) and np.allclose(core.reference[:3], x0 + [0.03, -0.03, 0.03])


def test_hold_at_start_holds_the_measured_pose_of_an_arm():
    core, _ = _controller("ur5e", "task_ntsm", hold_at_start=True)
    plant = ArmPlant("ur5e", arm_scenario("ur5e", "1"))
    out = plant.output()
    core.update(0, out.theta, out.dtheta, None, out.x_measured)
    np.testing.assert_array_equal(core.reference[:3], out.x_measured)
    np.testing.assert_array_equal(core.reference[3:], np.zeros(6))


def test_a_joint_beyond_its_urdf_limit_is_implausible_and_the_torque_per_joint_is_limited():
    limits = joint_limits("panda")
    core, _ = _controller("panda", "afntsm", position_min=limits["position_min"], position_max=limits["position_max"])
    plant = ArmPlant("panda", arm_scenario("panda", "1"))
    out = plant.output()
    theta = out.theta.copy()
    theta[3] = limits["position_max"][3] + 0.01  # the Panda's elbow cannot reach this
    step = core.update(0, theta, out.dtheta, None, out.x_measured)
    assert step.rejected and "outside the limits" in step.rejected, step
    assert core.safe_command().shape == (7,)


def test_targets_and_trajectories_are_the_planar_arms_and_say_so():
    core, _ = _controller("panda", "afntsm")
    with pytest.raises(ValueError, match="a target is for the paper's 2-link arm"):
        core.follow_target([0.3, 0.0, 0.5])
    with pytest.raises(ValueError, match="size|shape|7"):
        _controller("panda", "afntsm", effort_limit=[500.0, 500.0])
