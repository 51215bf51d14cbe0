"""The review's findings on the n-joint laws: each test showed one defect and failed on the code
before its fix."""

import numpy as np
import pytest

from tde_core.arms import ArmScenario, JointReference, TaskKinematics, arm_reference
from tde_core.laws import Measurement, make_law
from tde_core.laws import layout as ly
from tde_core.laws.tde import TimeDelayEstimator
from tde_core.robot import robot_kinematics
from tde_core.trajectory import circle, reference_samples
from tde_description import DESCRIPTIONS


def _arm(robot):
    kin = robot_kinematics(robot)
    home = np.array(DESCRIPTIONS[robot].home)
    return kin, home, arm_reference(robot, kin.position(home))


def test_make_law_refuses_a_trajectory_of_another_dimension():
    """A 2-D trajectory (6 numbers a sample) on the Panda's 3-axis task: law_step reads ref[0:9],
    so x_d's z is dx_d's x and ddx_d comes from past the end of the array (the compiled kernel has
    no bounds check); the law returns a torque from it instead of refusing the trajectory."""
    kin, home, _ = _arm("panda")
    with pytest.raises(ValueError, match="trajectory"):
        law = make_law(
            "task_ntsm", trajectory=circle(), kinematics=TaskKinematics(kin), mbar=[0.1] * 7, home=list(home)
        )
        law.update(0.0, Measurement(home, np.zeros(7), kin.position(home)))


@pytest.mark.parametrize("variant, provider", [("joint_ntsm", "task"), ("task_ntsm", "joint")])
def test_make_law_refuses_kinematics_of_the_other_space(variant, provider):
    """joint_ntsm with TaskKinematics reads theta_d = 0 from KIN (nobody fills it): it drives the
    arm to the stretched posture; task_ntsm with JointReference reads J_hat = 0 (a zero or NaN
    torque). Both are built and run without a word."""
    kin, home, traj = _arm("planar3")
    k = TaskKinematics(kin) if provider == "task" else JointReference(kin, home)
    params = {"mbar": [0.1] * 3} if variant == "joint_ntsm" else {"mbar": [0.1] * 3, "home": list(home)}
    with pytest.raises(ValueError, match="kinematics"):
        law = make_law(variant, trajectory=traj, kinematics=k, **params)
        law.update(0.0, Measurement(home, np.zeros(3), kin.position(home)))


def test_update_refuses_a_measured_pose_of_the_wrong_size():
    """x of 2 entries on a 3-axis task: task_space_errors reads x[2] past the end of the array."""
    kin, home, traj = _arm("panda")
    law = make_law("task_ntsm", trajectory=traj, kinematics=TaskKinematics(kin), mbar=[0.1] * 7, home=list(home))
    with pytest.raises(ValueError, match="x"):
        law.update(0.0, Measurement(home, np.zeros(7), kin.position(home)[:2]))


def test_update_names_theta_when_it_has_the_wrong_size():
    """theta of 6 entries on the Panda: the error is Pinocchio's C++ message (file, function
    template, 'expected 7, got 6'), not one naming theta and its valid shape."""
    kin, home, traj = _arm("panda")
    law = make_law("task_ntsm", trajectory=traj, kinematics=TaskKinematics(kin), mbar=[0.1] * 7, home=list(home))
    with pytest.raises(ValueError, match="theta"):
        law.update(0.0, Measurement(home[:6], np.zeros(6), kin.position(home)))


def test_joint_reference_out_of_reach_changes_nothing():
    """TDELaw's contract for fill: False means x_d out of reach, nothing changed. JointReference
    integrates theta_d and dtheta_d before the reach check and keeps them when it returns False
    (its t stays the old one), so a retry integrates the same interval twice."""
    kin, home, traj = _arm("planar3")
    jr = JointReference(kin, home, reach_tolerance=1e-9)  # any CLIK error counts as out of reach
    kin_row = np.zeros(ly.N_KIN)
    r0, r1 = reference_samples(traj, [0.0, 1e-3])
    assert jr.fill(0.0, home, np.zeros(3), r0, kin_row)
    before = jr.theta_d.copy(), jr.dtheta_d.copy()
    assert not jr.fill(1e-3, home, np.zeros(3), r1, kin_row)
    np.testing.assert_array_equal(jr.theta_d, before[0])
    np.testing.assert_array_equal(jr.dtheta_d, before[1])


@pytest.mark.parametrize(
    "bad, match",
    [
        ({"home": [0.3]}, "home"),  # broadcast silently to every joint
        ({"home": [0.0, 0.0]}, "home"),  # numpy's broadcast message, not naming home
        ({"bandwidth": -100.0}, "bandwidth"),  # K_d < 0: an unstable reference, accepted
        ({"null_gain": -1.0}, "null_gain"),  # 2 sqrt(k_n) is NaN: a NaN theta_d
        ({"reach_tolerance": -0.05}, "reach_tolerance"),  # every x_d out of reach
    ],
)
def test_joint_reference_checks_its_parameters(bad, match):
    kin, home, _ = _arm("planar3")
    args = {"home": home, **bad}
    with pytest.raises(ValueError, match=match):
        JointReference(kin, **args)


def test_time_delay_estimator_refuses_more_joints_than_the_layout_holds():
    """An 8-joint estimator writes mbar into P past MBAR (into GAIN_K) and its delay line into
    D past THETA_1 and TAU_1 (THETA_2[0] and T_1): its first joints' estimates differ from a
    7-joint estimator's on the same data, and blow up."""
    with pytest.raises(ValueError, match="joints"):
        TimeDelayEstimator(np.full(ly.MAX_JOINTS + 1, 0.1), 1e-3)


def test_arm_scenario_checks_the_size_of_scale_amplitude():
    """scale_centre's size is checked against the links with a message; scale_amplitude's is not
    (numpy's 'operands could not be broadcast' instead)."""
    with pytest.raises(ValueError, match="scale_amplitude"):
        ArmScenario("1", scale_amplitude=(0.02, 0.03)).length_scale(0.1, 3)


def test_the_paper_arms_parameters_are_refused_on_an_n_joint_arm():
    """make_law says l1_hat, l2_hat do not apply with `kinematics` (nor does elbow: CLIK picks
    the branch), but validate_params accepts and ignores them: a user who sets l1_hat on planar3
    believes the estimate changed."""
    kin, home, traj = _arm("planar3")
    with pytest.raises(ValueError, match="l1_hat"):
        make_law(
            "task_ntsm", trajectory=traj, kinematics=TaskKinematics(kin), mbar=[0.1] * 3, home=list(home), l1_hat=5.0
        )


@pytest.mark.parametrize("robot", ["planar3", "panda"])
def test_joint_ntsm_runs_at_a_100_hz_control_period(robot):
    """The closed-loop IK's bandwidth follows the law's period. At a fixed 100 rad/s its
    semi-implicit Euler step is unstable from 8.3 ms on (bandwidth x period >= 2 (sqrt 2 - 1)):
    at 10 ms theta_d diverged and x_d was out of reach after 0.15 s, a protective stop on an arm
    commanded at 100 Hz."""
    from tde_core.arms import arm_scenario, simulate_arm

    log = simulate_arm(robot, "joint_ntsm", arm_scenario(robot, "1"), 1.0, period=0.01)
    assert log.t[-1] == pytest.approx(1.0) and np.all(np.isfinite(log.tau))


def test_joint_reference_refuses_an_unstable_bandwidth_for_its_period():
    kin, home, _ = _arm("planar3")
    with pytest.raises(ValueError, match="bandwidth x period must be below 0.828"):
        JointReference(kin, home, bandwidth=100.0, period=0.01)
    jr = JointReference(kin, home, period=0.01)  # the default: 0.1 / period
    assert jr.kd == pytest.approx(20.0) and jr.reach_tolerance == pytest.approx(0.5)
    assert JointReference(kin, home).kd == 200.0  # 1 kHz: 100 rad/s, as before


def test_inverse_kinematics_stays_near_its_start_and_inside_the_joint_limits():
    """Undamped full Newton steps took planar3 from its stretched posture to (1, 1) by a 10.6 rad
    multi-turn solution, and the Panda to a posture beyond joint 1's limit, both returned as
    solutions (joint_ntsm's first theta_d, the start posture)."""
    from tde_core.arms import inverse_kinematics

    kin, _, _ = _arm("planar3")
    theta0 = np.array([0.3, 0.0, 0.0])
    theta = inverse_kinematics(kin, [1.0, 1.0], theta0)
    np.testing.assert_allclose(kin.position(theta), [1.0, 1.0], atol=1e-12)
    assert np.max(np.abs(theta - theta0)) < np.pi, theta
    panda, home, _ = _arm("panda")
    with pytest.raises(ValueError, match=r"only outside the joint limits: joint 1 at -2\.19"):
        inverse_kinematics(panda, panda.position(home) + [-0.6, 0.0, 0.0], home)
