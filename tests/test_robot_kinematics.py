"""tde_core.robot (Pinocchio): on the paper's arm it is the closed form of tde_core.kinematics
(eqs 3, 5, 6, 42) and tde_core.model (eq 43's M and C exactly; G up to eq 43's misprint, which
this file pins down); on every arm its Jacobian and Jdot dq are the derivatives of its position;
`length_scale` is the estimated kinematics of case 1; bad input is refused by name."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from tde_core import kinematics, model
from tde_core.robot import RobotKinematics, robot_kinematics
from tde_description import DESCRIPTIONS, ROBOTS, urdf_text

RNG_STATES = 200


def random_states(n, count=RNG_STATES, seed=0):
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-math.pi, math.pi, n), rng.uniform(-2.0, 2.0, n)) for _ in range(count)]


@pytest.fixture(scope="module")
def arms():
    return {robot: robot_kinematics(robot) for robot in ROBOTS}


def updated(kin, q, dq):
    x, J, jdq = np.empty(kin.m), np.empty((kin.m, kin.n)), np.empty(kin.m)
    kin.update(np.asarray(q, float), np.asarray(dq, float), x, J, jdq)
    return x, J, jdq


@pytest.mark.parametrize("scale, lengths", [(None, (1.0, 1.2)), ((1.2, 1.3 / 1.2), (1.2, 1.3))])
def test_planar2_is_the_closed_form(scale, lengths):
    """FK (eq 3), J (eq 42) and Jdot dq at Table 1's lengths, and at the controllers' estimate
    l = (1.2, 1.3) by length_scale (section 4.1, case 1)."""
    kin = robot_kinematics("planar2", scale)
    assert (kin.n, kin.m, kin.joint_names, kin.task_axes) == (2, 2, ("joint1", "joint2"), (0, 1))
    for q, dq in random_states(2):
        x, J, jdq = updated(kin, q, dq)
        fk = kinematics.forward_kinematics(lengths, q)
        jac = kinematics.jacobian(lengths, q)
        np.testing.assert_allclose(kin.position(q), fk, rtol=0, atol=1e-12)
        np.testing.assert_allclose(kin.jacobian(q), jac, rtol=0, atol=1e-12)
        np.testing.assert_allclose(x, fk, rtol=0, atol=1e-12)
        np.testing.assert_allclose(J, jac, rtol=0, atol=1e-12)
        np.testing.assert_allclose(jdq, kinematics.jacobian_dot(lengths, q, dq) @ dq, rtol=0, atol=1e-12)


def test_planar2_dynamics_are_eq_43():
    """M(theta) and C(theta, dtheta) dtheta are eq 43's to 1e-12 (this checks planar2.urdf's
    inertials against Table 1). G is the rigid body's: eq 43's first entry as printed (e1 below
    eq 44 has m1 l1^2 where the rigid body has m1 lc1^2) is short of it by
    g m1 (l1^2 - lc1^2) / l1 cos(theta1), 7.4 N m at theta1 = 0 with Table 1's numbers."""
    arm, kin = model.ArmModel(), robot_kinematics("planar2")
    misprint = arm.g * arm.m1 * (arm.l1**2 - arm.lc1**2) / arm.l1
    assert misprint == pytest.approx(7.3575)
    for q, dq in random_states(2):
        g_pin = kin.gravity_torque(q)
        np.testing.assert_allclose(kin.mass_matrix(q), model.mass_matrix(arm, q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(
            kin.nonlinear_effects(q, dq) - g_pin, model.coriolis_vector(arm, q, dq), rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(g_pin, model.gravity(arm, q) + [misprint * math.cos(q[0]), 0.0], rtol=0, atol=1e-12)
        # the rigid body's G: the gradient of g (m1 y1 + me ye), y the centres' heights
        c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
        rigid = arm.g * np.array(
            [arm.m1 * arm.lc1 * c1 + arm.me * (arm.l1 * c1 + arm.lce * c12), arm.me * arm.lce * c12]
        )
        np.testing.assert_allclose(g_pin, rigid, rtol=0, atol=1e-12)


def test_planar_arms_kinematics_are_the_sum_of_their_links():
    """planar3 (and planar2) by length_scale against the closed form of a planar chain."""
    rng = np.random.default_rng(3)
    for robot, lengths in (("planar2", (1.0, 1.2)), ("planar3", (1.0, 0.8, 0.6))):
        scale = rng.uniform(0.8, 1.2, len(lengths))
        for s, ls in ((None, np.array(lengths)), (scale, np.array(lengths) * scale)):
            kin = robot_kinematics(robot, s)
            for q, _ in random_states(len(lengths), 50):
                phi = np.cumsum(q)
                np.testing.assert_allclose(kin.position(q), [ls @ np.cos(phi), ls @ np.sin(phi)], rtol=0, atol=1e-12)


@pytest.mark.parametrize("robot", ROBOTS)
def test_jacobian_and_drift_are_the_derivatives_of_the_position(robot, arms):
    """J = dh/dq and Jdot dq = d^2/dt^2 h(q + t dq) at t = 0 (eq 6 with ddq = 0), by central
    differences (errors O(eps^2)); update() equals position() and jacobian()."""
    kin = arms[robot]
    assert kin.joint_names == DESCRIPTIONS[robot].joint_names
    eps = 1e-4
    for q, dq in random_states(kin.n, 30, seed=1):
        x, J, jdq = updated(kin, q, dq)
        np.testing.assert_array_equal(x, kin.position(q))
        np.testing.assert_allclose(J, kin.jacobian(q), rtol=0, atol=1e-15)
        fd = np.column_stack(
            [(kin.position(q + eps * e) - kin.position(q - eps * e)) / (2 * eps) for e in np.eye(kin.n)]
        )
        np.testing.assert_allclose(J, fd, rtol=0, atol=1e-8)
        second = (kin.position(q + eps * dq) - 2 * x + kin.position(q - eps * dq)) / eps**2
        np.testing.assert_allclose(jdq, second, rtol=0, atol=1e-6 * max(1.0, np.abs(jdq).max()))


@pytest.mark.parametrize("robot", ROBOTS)
def test_dynamics_are_consistent(robot, arms):
    """M is symmetric positive definite; C dq + G at dq = 0 is G; M and C are the derivatives of the
    kinetic energy (the Euler-Lagrange check of C: dq' C dq = dq' (dM/dt) dq / 2)."""
    kin = arms[robot]
    eps = 1e-6
    for q, dq in random_states(kin.n, 20, seed=2):
        M = kin.mass_matrix(q)
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0
        np.testing.assert_allclose(kin.nonlinear_effects(q, 0 * dq), kin.gravity_torque(q), rtol=0, atol=1e-12)
        c = kin.nonlinear_effects(q, dq) - kin.gravity_torque(q)
        mdot = (kin.mass_matrix(q + eps * dq) - kin.mass_matrix(q - eps * dq)) / (2 * eps)
        assert dq @ c == pytest.approx(0.5 * dq @ mdot @ dq, rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("robot", ROBOTS)
def test_home_is_well_conditioned(robot, arms):
    kin, home = arms[robot], np.array(DESCRIPTIONS[robot].home)
    sigma = np.linalg.svd(kin.jacobian(home), compute_uv=False)
    assert sigma.min() > 0.2, f"{robot} home: smallest singular value {sigma.min():.3f} m"
    if robot.startswith("planar"):  # on the centre of the paper's circle
        np.testing.assert_allclose(kin.position(home), [1.0, 1.0], rtol=0, atol=1e-12)


def test_length_scale_moves_each_links_outgoing_placement():
    """On the Panda: scaling link k by s moves joint k+1 (and, for link 7, the flange) s times as
    far from joint k, in joint k's frame; the base's offset d1 stays."""
    import pinocchio as pin

    base = robot_kinematics("panda")
    scale = np.linspace(0.7, 1.3, 7)
    kin = robot_kinematics("panda", scale)
    for j in range(2, 8):
        np.testing.assert_allclose(
            kin.model.jointPlacements[j].translation,
            scale[j - 2] * base.model.jointPlacements[j].translation,
            rtol=0,
            atol=1e-15,
        )
    np.testing.assert_array_equal(kin.model.jointPlacements[1].translation, [0, 0, 0.333])
    ee = kin.model.frames[kin.frame_id].placement.translation
    np.testing.assert_allclose(ee, [0, 0, 0.107 * scale[6]], rtol=0, atol=1e-15)
    q = np.array(DESCRIPTIONS["panda"].home)
    pin.forwardKinematics(kin.model, kin.data, q)
    np.testing.assert_allclose(kin.position(q), pin.updateFramePlacement(kin.model, kin.data, kin.frame_id).translation)
    assert not np.allclose(kin.position(q), base.position(q))


def test_gravity_is_the_descriptions():
    for robot in ROBOTS:
        np.testing.assert_array_equal(robot_kinematics(robot).model.gravity.linear, DESCRIPTIONS[robot].gravity)
    kin = RobotKinematics(urdf_text("panda"), "panda_ee", (0, 1, 2))
    np.testing.assert_array_equal(kin.gravity, [0.0, 0.0, -9.81])


def test_bad_input_is_refused_by_name():
    text = urdf_text("planar2")
    with pytest.raises(ValueError, match="unknown robot 'kuka': valid robots are planar2, planar3, ur5e, panda"):
        robot_kinematics("kuka")
    with pytest.raises(ValueError, match="unknown ee_frame 'tool0': the URDF's links are base_link, link1, link2, ee"):
        RobotKinematics(text, "tool0", (0, 1))
    with pytest.raises(ValueError, match=r"length_scale must have shape \(2,\), got shape \(3,\)"):
        robot_kinematics("planar2", (1.0, 1.0, 1.0))
    with pytest.raises(ValueError, match=r"length_scale must be finite, got \[1.0, nan\]"):
        robot_kinematics("planar2", (1.0, float("nan")))
    with pytest.raises(ValueError, match=r"length_scale must be > 0 element-wise"):
        robot_kinematics("planar2", (1.0, -1.0))
    with pytest.raises(ValueError, match=r"gravity must be finite, got \[0.0, inf, 0.0\]"):
        RobotKinematics(text, "ee", (0, 1), gravity=(0.0, math.inf, 0.0))
    for axes in ((0, 3), (), (1, 1), ("x",), (0.5,)):
        with pytest.raises(ValueError, match="task_axes must be distinct world axes among 0, 1, 2"):
            RobotKinematics(text, "ee", axes)
    kin = robot_kinematics("planar2")
    with pytest.raises(ValueError, match=r"q must be finite, got \[0.0, nan\]"):
        kin.position([0.0, math.nan])
    with pytest.raises(ValueError, match=r"q must have shape \(2,\), got shape \(3,\)"):
        kin.jacobian([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=r"dq must be finite"):
        kin.nonlinear_effects([0.0, 0.0], [math.inf, 0.0])
    with pytest.raises(ValueError, match="not well-formed XML"):
        RobotKinematics("<robot>", "ee", (0, 1))
    continuous = text.replace('name="joint2" type="revolute"', 'name="joint2" type="continuous"')
    with pytest.raises(ValueError, match="joints joint2 have more than one coordinate"):
        RobotKinematics(continuous, "ee", (0, 1))


def test_importing_tde_core_loads_neither_engine():
    """Pinocchio and MuJoCo load with tde_core.robot / tde_core.mujoco_engine only (start-up time)."""
    code = (
        "import sys, tde_core, tde_core.model, tde_core.kinematics;"
        "print(sorted({'pinocchio', 'mujoco'} & set(sys.modules)))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
