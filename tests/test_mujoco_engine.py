"""tde_core.mujoco_engine: MuJoCo's model of each URDF is Pinocchio's (kinematics at the ee site,
mass matrix, bias forces, energy), in Pinocchio's joint order also where MuJoCo's differs; the
actuators and friction are what the module says; RK4 conserves energy to its order; and on the
paper's arm MuJoCo follows the native model (tde_core.integrator) to stated bounds."""

from __future__ import annotations

import math
import subprocess
import sys

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from tde_core.integrator import ArmState, rk4_step
from tde_core.model import ArmModel
from tde_core.model import gravity as paper_gravity
from tde_core.mujoco_engine import DEFAULT_SUBSTEPS, UNUSED_STAGES, MujocoArm, mujoco_arm, urdf_joint_order
from tde_core.robot import RobotKinematics, robot_kinematics
from tde_description import DESCRIPTIONS, ROBOTS, urdf_text


def limits(kin):
    lo, hi = kin.model.lowerPositionLimit, kin.model.upperPositionLimit
    return np.maximum(lo, -math.pi), np.minimum(hi, math.pi)


def random_states(kin, count, seed=0):
    rng = np.random.default_rng(seed)
    lo, hi = limits(kin)
    return [(rng.uniform(lo, hi), rng.uniform(-2.0, 2.0, kin.n)) for _ in range(count)]


@pytest.fixture(scope="module", params=ROBOTS)
def pair(request):
    robot = request.param
    return robot, mujoco_arm(robot), robot_kinematics(robot)


def test_kinematics_are_pinocchios(pair):
    """The ee site's position (site_xpos) and Jacobian (mj_jacSite) against tde_core.robot."""
    robot, arm, kin = pair
    assert arm.joint_names == kin.joint_names == DESCRIPTIONS[robot].joint_names
    axes = list(kin.task_axes)
    for q, dq in random_states(kin, 100):
        arm.reset(q, dq)
        np.testing.assert_array_equal(arm.q, q)
        np.testing.assert_array_equal(arm.dq, dq)
        np.testing.assert_allclose(arm.ee_position()[axes], kin.position(q), rtol=0, atol=1e-9)
        np.testing.assert_allclose(arm.ee_jacobian()[axes], kin.jacobian(q), rtol=0, atol=1e-9)
        if robot.startswith("planar"):  # the plane: z stays 0 and no joint moves the point out of it
            assert arm.ee_position()[2] == 0.0 and np.all(arm.ee_jacobian()[2] == 0.0)


def test_dynamics_are_pinocchios(pair):
    """MuJoCo's mass matrix and bias forces (C dq + G) from the same URDF against Pinocchio's:
    both read the same inertials (this checks MuJoCo's URDF import)."""
    robot, arm, kin = pair
    m, d = arm.model, arm.data
    M = np.zeros((m.nv, m.nv))
    for q, dq in random_states(kin, 50, seed=1):
        arm.reset(q, dq)
        mujoco.mj_fullM(m, d, M)
        scale = max(1.0, np.abs(kin.mass_matrix(q)).max())
        np.testing.assert_allclose(M, kin.mass_matrix(q), rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(d.qfrc_bias, kin.nonlinear_effects(q, dq), rtol=0, atol=1e-9 * scale)
        pin_energy = pin.computeKineticEnergy(kin.model, kin.data, q, dq) + pin.computePotentialEnergy(
            kin.model, kin.data, q
        )
        assert arm.energy() == pytest.approx(pin_energy, rel=1e-12, abs=1e-9)


def test_actuators_friction_and_options(pair):
    robot, arm, kin = pair
    m = arm.model
    assert m.nu == arm.n == kin.n and m.nq == m.nv == arm.n
    assert [m.actuator(i).name for i in range(m.nu)] == list(arm.joint_names)
    assert np.all(m.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT)
    np.testing.assert_array_equal(m.actuator_gear[:, 0], 1.0)
    assert not m.actuator_ctrllimited.any() and not m.actuator_forcelimited.any()
    assert not m.jnt_actfrclimited.any()  # the URDF's effort limit is the controller's to apply
    np.testing.assert_array_equal(m.dof_damping, kin.model.damping)  # the URDF's <dynamics damping>
    np.testing.assert_array_equal(m.dof_frictionloss, kin.model.friction)  # and friction
    np.testing.assert_array_equal(m.opt.gravity, DESCRIPTIONS[robot].gravity)
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert m.opt.timestep == 1e-3 / DEFAULT_SUBSTEPS
    off = mujoco_arm(robot, period=2e-3, substeps=4, friction=False)
    assert not off.model.dof_damping.any() and not off.model.dof_frictionloss.any()
    assert off.model.opt.timestep == 5e-4
    off.reset(DESCRIPTIONS[robot].home, np.zeros(off.n))
    off.step(np.zeros(off.n))
    assert off.time == pytest.approx(2e-3, abs=1e-15)  # one step is one control period


# A branched tree whose joints MuJoCo orders (depth first, file order) as zeta, beta, alpha, gamma
# and Pinocchio as zeta, alpha, gamma, beta; the ee is on the alpha-gamma branch.
TREE = """<robot name="tree">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.1 0.02 0"/><mass value="2"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial></link>
  <link name="c"><inertial><origin xyz="0.1 0 0.05"/><mass value="1.5"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.02"/></inertial></link>
  <link name="tip"><inertial><origin xyz="0.05 0 0"/><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="zeta" type="revolute"><parent link="base"/><child link="a"/><origin xyz="0 0 0.1"/>
    <axis xyz="0 0 1"/><limit effort="10" velocity="1" lower="-3" upper="3"/></joint>
  <joint name="beta" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0.3 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/><limit effort="10" velocity="1" lower="-3" upper="3"/></joint>
  <joint name="alpha" type="revolute"><parent link="a"/><child link="c"/>
    <origin xyz="0 0.2 0" rpy="0 1.5707963267948966 0"/>
    <axis xyz="0 0 1"/><limit effort="10" velocity="1" lower="-3" upper="3"/></joint>
  <joint name="gamma" type="revolute"><parent link="c"/><child link="tip"/><origin xyz="0.25 0 0"/>
    <axis xyz="0 1 0"/><limit effort="10" velocity="1" lower="-3" upper="3"/></joint>
</robot>"""


def test_joint_order_is_mapped_by_name():
    """Where MuJoCo's joint order is not Pinocchio's, q, dq and tau still follow Pinocchio's."""
    kin = RobotKinematics(TREE, "tip", (0, 1, 2), gravity=(0, 0, -9.81))
    arm = MujocoArm(TREE, "tip", (0, 0, -9.81))
    mj_order = [arm.model.joint(i).name for i in range(arm.model.njnt)]
    assert mj_order == ["zeta", "beta", "alpha", "gamma"]
    assert arm.joint_names == kin.joint_names == urdf_joint_order(TREE) == ("zeta", "alpha", "gamma", "beta")
    M = np.zeros((4, 4))
    for q, dq in random_states(kin, 50, seed=3):
        arm.reset(q, dq)
        np.testing.assert_array_equal(arm.q, q)
        np.testing.assert_array_equal(arm.dq, dq)
        np.testing.assert_allclose(arm.ee_position(), kin.position(q), rtol=0, atol=1e-12)
        np.testing.assert_allclose(arm.ee_jacobian(), kin.jacobian(q), rtol=0, atol=1e-12)
        mujoco.mj_fullM(arm.model, arm.data, M)
        # Pinocchio's order of MuJoCo's dofs: the gather that MujocoArm applies
        order = [arm.model.joint(name).dofadr[0] for name in kin.joint_names]
        np.testing.assert_allclose(M[np.ix_(order, order)], kin.mass_matrix(q), rtol=0, atol=1e-12)
    # a torque on one joint (by name) accelerates that joint's MuJoCo dof
    arm.reset(np.zeros(4), np.zeros(4))
    tau = np.zeros(4)
    tau[kin.joint_names.index("beta")] = 1.0
    arm.step(tau)
    assert arm.data.qfrc_actuator[arm.model.joint("beta").dofadr[0]] == 1.0
    assert np.count_nonzero(arm.data.qfrc_actuator) == 1
    explicit = MujocoArm(TREE, "tip", (0, 0, -9.81), joint_names=("beta", "gamma", "zeta", "alpha"))
    explicit.reset([1.0, 2.0, 3.0, 4.0], np.zeros(4))
    assert explicit.data.qpos[explicit.model.joint("gamma").qposadr[0]] == 2.0


ENERGY_BOUND = 1e-6  # |E(t) - E(0)| / max kinetic energy over 2 s at 1 ms RK4 steps


def energy_drift(robot, substeps):
    """max |E(t) - E(0)| over 2 s of a free swing (no torque, friction and damping off, joint
    limits off: their soft constraints take energy when reached) and the largest kinetic energy."""
    arm = mujoco_arm(robot, substeps=substeps, friction=False)
    arm.model.opt.disableflags = int(arm.model.opt.disableflags) | int(mujoco.mjtDisableBit.mjDSBL_LIMIT)
    arm.reset(np.array(DESCRIPTIONS[robot].home) + 0.3, np.linspace(1.0, -1.0, arm.n))
    e0, drift, kinetic = arm.energy(), 0.0, 0.0
    for _ in range(2000):  # 2 s of 1 ms control periods
        arm.step(np.zeros(arm.n))
        drift = max(drift, abs(arm.energy() - e0))
        kinetic = max(kinetic, arm.data.energy[1])
    assert arm.time == pytest.approx(2.0)
    return drift, kinetic


@pytest.mark.parametrize("robot", ROBOTS)
def test_energy_is_conserved_to_rk4s_order(robot):
    """RK4's global error is O(h^4): at h = 1 ms the energy stays within 1e-6 of the swing's
    largest kinetic energy (measured: 1.4e-7 on planar2, the fastest swing, 2e-8 to 1e-7 on the
    others), and halving h shrinks the drift about 2^4 = 16 times (measured 15 to 17)."""
    drift1, kinetic = energy_drift(robot, 1)
    drift2, _ = energy_drift(robot, 2)
    assert kinetic > 10.0  # a real swing
    assert drift1 <= ENERGY_BOUND * kinetic, (drift1, kinetic)
    assert 10.0 < drift1 / drift2 < 25.0, (drift1, drift2)


def signal(t, amplitude):
    return amplitude * np.array([math.sin(2 * math.pi * 0.5 * t), math.cos(2 * math.pi * 0.8 * t)])


def native_vs_mujoco(viscous, coulomb, gravity, amplitude, seconds=5.0):
    """Max |theta_native - theta_mujoco| [rad] and the largest excursion from home over a run of
    planar2 at 1 kHz: the native plant (tde_core.integrator.rk4_step, 10 RK4 substeps, eq 44's
    friction with the regularised sgn) and MuJoCo (RK4, 1 substep) under the same sinusoidal
    torque, plus, with gravity, each one's own gravity compensation G(theta_k) (eq 43 as printed
    for the native arm, the rigid body's for MuJoCo; test_robot_kinematics.py)."""
    native = ArmModel(g=9.81 if gravity else 0.0)
    native = native.replace(Fv1=10.0 * viscous, Fv2=10.0 * viscous, Fc1=10.0 * coulomb, Fc2=10.0 * coulomb)
    arm, kin = mujoco_arm("planar2"), robot_kinematics("planar2")
    arm.model.dof_damping[:] *= viscous
    arm.model.dof_frictionloss[:] *= coulomb
    if not gravity:
        arm.model.opt.gravity[:] = 0.0
    home = np.array(DESCRIPTIONS["planar2"].home)
    state = ArmState(0.0, home.copy(), np.zeros(2))
    arm.reset(home, np.zeros(2))
    error = excursion = 0.0
    for k in range(int(round(seconds / 1e-3))):
        tau = signal(k * 1e-3, amplitude)
        tau_native = tau + (paper_gravity(native, state.theta) if gravity else 0.0)
        tau_mujoco = tau + (kin.gravity_torque(arm.q) if gravity else 0.0)
        state = rk4_step(native, state, tau_native, 1e-3)
        arm.step(tau_mujoco)
        error = max(error, np.abs(state.theta - arm.q).max())
        excursion = max(excursion, np.abs(state.theta - home).max())
    return error, excursion


@pytest.mark.parametrize(
    "viscous, coulomb, gravity, amplitude, bound, measured",
    [
        # no friction: the two integrators alone (RK4 at 1 ms and at 0.1 ms), 1.5e-12 rad measured
        (False, False, False, 5.0, 1e-9, 1.5e-12),
        # viscous damping only: exact in both, 2.0e-10 rad measured
        (True, False, False, 30.0, 1e-8, 2.0e-10),
        # and each one's gravity compensation held over the period: the two G differ (eq 43's
        # misprint), so do their changes within a period: 2.8e-4 rad measured
        (True, False, True, 30.0, 1e-3, 2.8e-4),
        # Coulomb friction on: MuJoCo's frictionloss is a soft constraint (linear below about
        # 0.04 rad/s at 250 N m s/rad, then Fc), the native one Fc dq / sqrt(dq^2 + 0.01^2):
        # 1.4e-2 rad measured over a 0.93 rad swing
        (True, True, False, 30.0, 3e-2, 1.4e-2),
        (True, True, True, 30.0, 3e-2, 1.4e-2),
    ],
)
def test_planar2_follows_the_native_model(viscous, coulomb, gravity, amplitude, bound, measured):
    error, excursion = native_vs_mujoco(viscous, coulomb, gravity, amplitude)
    assert excursion > 0.5  # the arm moves
    assert error <= bound, (error, excursion)
    assert error >= measured / 10  # the stated number is current


def test_bad_input_is_refused_by_name():
    with pytest.raises(ValueError, match="unknown robot 'kuka': valid robots are planar2, planar3, ur5e, panda"):
        mujoco_arm("kuka")
    text, g = urdf_text("panda"), DESCRIPTIONS["panda"].gravity
    with pytest.raises(ValueError, match="unknown ee_frame 'tool0': the URDF's links are panda_link0, "):
        MujocoArm(text, "tool0", g)
    with pytest.raises(ValueError, match=r"gravity must be finite, got \[0.0, 0.0, nan\]"):
        MujocoArm(text, "panda_ee", (0.0, 0.0, math.nan))
    with pytest.raises(ValueError, match=r"period must be > 0"):
        MujocoArm(text, "panda_ee", g, period=0.0)
    with pytest.raises(ValueError, match=r"substeps must be an integer in \[1, 100000\], got 0"):
        MujocoArm(text, "panda_ee", g, substeps=0)
    with pytest.raises(ValueError, match="joint_names must order the URDF's movable joints, panda_joint1, "):
        MujocoArm(text, "panda_ee", g, joint_names=("panda_joint1",))
    arm = mujoco_arm("planar2")
    with pytest.raises(ValueError, match=r"q must have shape \(2,\), got shape \(3,\)"):
        arm.reset(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match=r"dq must be finite, got \[inf, 0.0\]"):
        arm.reset(np.zeros(2), [math.inf, 0.0])
    arm.reset(np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match=r"tau must be finite, got \[nan, 1.0\]"):
        arm.step([math.nan, 1.0])
    assert arm.time == 0.0 and np.all(arm.data.ctrl == 0.0)  # refused: no step, no torque left behind
    for tau in (1.0, [1.0, 2.0, 3.0], [[1.0, 2.0]]):
        with pytest.raises(ValueError, match=r"tau must have shape \(2,\), got \("):
            arm.step(tau)
    assert arm.time == 0.0


def test_a_diverged_step_raises_instead_of_starting_over(tmp_path, monkeypatch):
    """MuJoCo resets an arm whose state or torque blows up and carries on from the reset; the
    engine says so instead, and a reset clears it. MuJoCo's warning goes to the `mujoco` logger,
    not to a MUJOCO_LOG.TXT in the working directory."""
    monkeypatch.chdir(tmp_path)
    arm = mujoco_arm("ur5e")
    arm.reset(np.zeros(arm.n), np.zeros(arm.n))
    with pytest.raises(FloatingPointError, match="the arm diverged in the step from t = 0.0000 s"):
        arm.step(np.full(arm.n, 1e12))
    arm.reset(np.zeros(arm.n), np.zeros(arm.n))
    arm.step(np.zeros(arm.n))
    assert arm.time == pytest.approx(arm.period)
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


@pytest.mark.parametrize("robot", ROBOTS)
def test_the_stages_switched_off_leave_the_motion_the_same_bit_for_bit(robot):
    """UNUSED_STAGES and the energy computed only on demand: the arm moves as with MuJoCo's whole
    pipeline on, bit for bit, over 1 s of random torques with friction and joint limits."""
    arm, full = mujoco_arm(robot), mujoco_arm(robot)
    assert int(arm.model.opt.disableflags) & UNUSED_STAGES == UNUSED_STAGES
    assert not int(arm.model.opt.enableflags) & int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    full.model.opt.disableflags = int(full.model.opt.disableflags) & ~UNUSED_STAGES
    full.model.opt.enableflags = int(full.model.opt.enableflags) | int(mujoco.mjtEnableBit.mjENBL_ENERGY)
    effort = robot_kinematics(robot).model.effortLimit
    torques = 0.3 * effort * np.random.default_rng(1).uniform(-1.0, 1.0, (1000, arm.n))
    home = np.array(DESCRIPTIONS[robot].home)
    for a in (arm, full):
        a.reset(home, np.zeros(arm.n))
    for tau in torques:
        arm.step(tau)
        full.step(tau)
    np.testing.assert_array_equal(arm.data.qpos, full.data.qpos)
    np.testing.assert_array_equal(arm.data.qvel, full.data.qvel)
    assert np.abs(arm.q - home).max() > 0.1  # it moved
    assert arm.energy() == full.energy()


PROFILER = (
    "import mujoco, numpy as np{before}; from tde_core.mujoco_engine import mujoco_arm; arm = mujoco_arm('panda');"
    "[arm.step(np.zeros(7)) for _ in range(10)]; s = arm.data.timer[mujoco.mjtTimer.mjTIMER_STEP];"
    "print(s.number, s.duration, mujoco.get_mjcb_time() is {check})"
)


def test_mujocos_profiler_reads_no_clock_unless_the_process_set_a_timer():
    """Importing tde_core.mujoco_engine sets a timer callback that returns 0 (MuJoCo's profiler
    then counts the steps and times none), and keeps one that the process set first."""
    ours = PROFILER.format(before="", check="not None")
    out = subprocess.run([sys.executable, "-c", ours], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["10", "0.0", "True"]
    theirs = PROFILER.format(
        before="; import time; mujoco.set_mjcb_time(own := lambda: time.perf_counter() * 1e3)", check="own"
    )
    number, duration, kept = subprocess.run(
        [sys.executable, "-c", theirs], capture_output=True, text=True, check=True
    ).stdout.split()
    assert (number, kept) == ("10", "True") and float(duration) > 0.0
