"""MuJoCo physics of a URDF arm: the plant of eq 1 for an n-joint arm, stepped once per control
period with the torque held (zero-order hold, as `integrator.rk4_step` does for the paper's arm).

The model is the URDF itself, loaded by MuJoCo's URDF importer (`mujoco.MjSpec.from_string`)
and completed here:
- one torque motor per movable joint (`mjTRN_JOINT`, gear 1), with neither a control range nor
  the joint's actuator-force range that the importer takes from the URDF's effort limit: the
  controller clamps, and the arm gets exactly the torque commanded;
- joint damping and Coulomb friction from the URDF's `<dynamics damping friction>`
  (`dof_damping`, `dof_frictionloss`), or none (`friction=False`);
- a site at the origin of `ee_frame`'s link, added to that link's body before compiling, so it
  survives MuJoCo's fusing of fixed links into their parents;
- gravity from the caller (a URDF has none) and `timestep = period / substeps`;
- the pipeline's stages that such an arm has no use for switched off (`UNUSED_STAGES`: contacts,
  equality constraints, sensors, springs, island discovery), and the energy computed only when
  `energy()` asks (`mjENBL_ENERGY` on for that call). Each of these leaves the arm's motion the
  same bit for bit (tests/test_mujoco_engine.py) and saves about 10 % of a Panda step.
The URDF has no collision geometry, so nothing collides; joint limits act as MuJoCo's limit
constraints.

MuJoCo's profiler: the Python bindings time each stage of every step (`mjData.timer`) with a
clock read, about 20 reads a Panda step and 10 % of its cost. Unless the process has set a timer
callback of its own, importing this module sets one that returns 0 (a compiled function, when
numba is installed): `mjData.timer` then counts calls but no time.

Joint order: q, dq and tau are in Pinocchio's order of the URDF's joints (tde_core.robot,
`RobotKinematics.joint_names`: base to tip) or in the order `joint_names` gives, and mapped to
MuJoCo's qpos/qvel addresses by name (the actuators are added in that order).

Integrator: MuJoCo's RK4, one substep per 1 ms period (`DEFAULT_SUBSTEPS`). The arms are
smooth (no contacts; dry friction is a soft constraint), so the 4th-order method is accurate at
a step where the first-order ones are not. Measured on the Panda under a PD-plus-gravity loop at
1 kHz over 2 s, against RK4 at 20 substeps: RK4 at 1 substep is within 4e-10 rad (friction off)
and 2e-6 rad (friction on: the constraint costs RK4 its order); implicitfast is 2e-3 rad off at
1 substep and still 2e-4 rad at 10 (first order), which at 62 us a period also costs more than
RK4. In a free swing without friction RK4 holds the energy to 1.4e-7 of the largest kinetic
energy at 1 substep (4th order in the step, tests/test_mujoco_engine.py) where implicitfast
drifts by 3 to 12 %.

Cost (Panda, mujoco 3.17.0, this project's 2-core machine): `step()` takes 16 to 30 us in motion,
with the machine's load (7 friction constraints solved at each of RK4's 4 stages); implicitfast
takes 6 to 11 us.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence

import mujoco
import numpy as np
from numpy.typing import ArrayLike

import tde_description

from . import jit
from .limits import all_finite
from .robot import require_ee_frame
from .validation import require_int, require_positive, require_vector

DEFAULT_SUBSTEPS = 1
EE_SITE = "tde_ee"  # the site added at ee_frame


# What an arm of a URDF does not use (MujocoArm): contacts (the URDF has no collision geometry;
# with them go the collision pipeline's mid-phase and parent filter), equality constraints,
# sensors, springs (a URDF has none) and island discovery (one kinematic tree is one island).
UNUSED_STAGES = int(
    mujoco.mjtDisableBit.mjDSBL_CONTACT
    | mujoco.mjtDisableBit.mjDSBL_MIDPHASE
    | mujoco.mjtDisableBit.mjDSBL_FILTERPARENT
    | mujoco.mjtDisableBit.mjDSBL_EQUALITY
    | mujoco.mjtDisableBit.mjDSBL_SENSOR
    | mujoco.mjtDisableBit.mjDSBL_SPRING
    | mujoco.mjtDisableBit.mjDSBL_ISLAND
)
_ENERGY = int(mujoco.mjtEnableBit.mjENBL_ENERGY)

_log = logging.getLogger("mujoco")


def _log_warning(message: str) -> None:
    _log.warning(message)


# MuJoCo's own warning handler prints and appends to MUJOCO_LOG.TXT in the working directory;
# unless the process has set one, MuJoCo's warnings go to the `mujoco` logger instead (a diverged
# step raises FloatingPointError here anyway).
if mujoco.get_mju_user_warning() is None:
    mujoco.set_mju_user_warning(_log_warning)

if jit.COMPILED and mujoco.get_mjcb_time() is None:

    @jit.numba.cfunc("float64()", cache=True)
    def _no_time() -> float:
        """MuJoCo's timer callback that reads no clock (the module docstring)."""
        return 0.0

    mujoco.set_mjcb_time(_no_time.ctypes)

# MuJoCo's warnings that it has reset the state (mj_step's checks of qpos, qvel, qacc and ctrl)
DIVERGED_WARNINGS = tuple(
    int(w)
    for w in (
        mujoco.mjtWarning.mjWARN_BADQPOS,
        mujoco.mjtWarning.mjWARN_BADQVEL,
        mujoco.mjtWarning.mjWARN_BADQACC,
        mujoco.mjtWarning.mjWARN_BADCTRL,
    )
)


def urdf_joint_order(urdf_text: str) -> tuple[str, ...]:
    """The URDF's movable joints in Pinocchio's order (what RobotKinematics.joint_names gives)."""
    import pinocchio as pin

    return tuple(pin.buildModelFromXML(urdf_text).names[1:])


class MujocoArm:
    """The arm of `urdf_text` on MuJoCo, stepped one control period at a time.

    urdf_text: the URDF; ee_frame: the link whose origin `ee_position` reports; gravity: the
    world's gravity [m/s^2], (3,); period: the control period [s]; substeps: MuJoCo steps per
    period (timestep = period / substeps); friction: keep the URDF's joint damping and Coulomb
    friction (False: none, for tests); joint_names: the order of q, dq and tau (default: the
    URDF's movable joints in Pinocchio's order).

    Attributes: model, data (MuJoCo's MjModel, MjData), n, joint_names, period, substeps, site_id,
    warnings (MuJoCo's warning counters, a view of data.warning.number), qpos_index and qvel_index
    (joint_names' places in data.qpos and data.qvel), in_order (data.qpos and data.qvel are q and
    dq in joint_names' order).
    """

    def __init__(
        self,
        urdf_text: str,
        ee_frame: str,
        gravity: ArrayLike,
        period: float = 1e-3,
        substeps: int = DEFAULT_SUBSTEPS,
        friction: bool = True,
        joint_names: Sequence[str] | None = None,
    ) -> None:
        require_ee_frame(urdf_text, ee_frame)
        self.period = require_positive("period", period, high=1.0)
        self.substeps = require_int("substeps", substeps, 1, 100_000)
        gravity = require_vector("gravity", gravity, 3)
        spec = mujoco.MjSpec.from_string(urdf_text)
        movable = [j.name for j in spec.joints]
        if joint_names is None:
            joint_names = urdf_joint_order(urdf_text)
        joint_names = tuple(joint_names)
        if sorted(joint_names) != sorted(movable):
            raise ValueError(
                f"joint_names must order the URDF's movable joints, {', '.join(movable)}; got {', '.join(joint_names)}"
            )
        for joint in spec.joints:
            joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
            if not friction:
                joint.damping = np.zeros(3)  # the linear coefficient and two of a polynomial
                joint.frictionloss = 0.0
        for name in joint_names:
            spec.add_actuator(
                name=name,
                target=name,
                trntype=mujoco.mjtTrn.mjTRN_JOINT,
                gear=[1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                ctrllimited=mujoco.mjtLimited.mjLIMITED_FALSE,
                forcelimited=mujoco.mjtLimited.mjLIMITED_FALSE,
            )
        spec.body(ee_frame).add_site(name=EE_SITE, pos=[0.0, 0.0, 0.0])
        spec.option.gravity = gravity
        spec.option.timestep = self.period / self.substeps
        spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
        spec.option.disableflags |= UNUSED_STAGES
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        # MuJoCo's warning counters (a live view into data) and those that say it reset a
        # diverged state
        self.warnings, self._diverged = self.data.warning.number, list(DIVERGED_WARNINGS)
        self.n = len(joint_names)
        self.joint_names = joint_names
        self.friction = bool(friction)
        self.site_id = self.model.site(EE_SITE).id
        qadr = [int(self.model.joint(name).qposadr[0]) for name in joint_names]
        dadr = [int(self.model.joint(name).dofadr[0]) for name in joint_names]
        identity = list(range(self.n))
        # where joint_names' positions and velocities are in data.qpos and data.qvel
        self.qpos_index, self.qvel_index = np.array(qadr, dtype=np.int64), np.array(dadr, dtype=np.int64)
        # data.qpos and data.qvel are q and dq themselves (a serial chain in joint_names' order)
        self.in_order = qadr == identity and dadr == identity and self.model.nq == self.model.nv == self.n
        # MuJoCo's own order when it is the caller's: slices, no gather
        self._qadr = slice(0, self.n) if self.in_order else self.qpos_index
        self._dadr = slice(0, self.n) if self.in_order else self.qvel_index
        self._jacp = np.zeros((3, self.model.nv))
        self.reset(np.zeros(self.n), np.zeros(self.n))

    def reset(self, q: ArrayLike, dq: ArrayLike) -> None:
        """Start again at time 0 from (q, dq), in joint_names' order, with no torque."""
        q, dq = require_vector("q", q, self.n), require_vector("dq", dq, self.n)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self._qadr] = q
        self.data.qvel[self._dadr] = dq
        mujoco.mj_forward(self.model, self.data)

    def step(self, tau: ArrayLike) -> None:
        """Apply the joint torques tau (n,) [N m or N], held over one control period
        (`substeps` MuJoCo steps)."""
        ctrl = self.data.ctrl
        try:
            if len(tau) != self.n:
                raise TypeError
            ctrl[:] = tau
        except (TypeError, ValueError):
            raise ValueError(f"tau must have shape ({self.n},), got {np.shape(tau)}") from None
        if not all_finite(ctrl):
            ctrl[:] = 0.0
            raise ValueError(f"tau must be finite, got {np.asarray(tau).tolist()}")
        t0 = self.data.time
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        if self.warnings[self._diverged].any():
            raise FloatingPointError(
                f"the arm diverged in the step from t = {t0:.4f} s: MuJoCo found a position, velocity, "
                "acceleration or torque non-finite or beyond 1e10 (mjMAXVAL) and reset its state"
            )

    @property
    def time(self) -> float:
        """The simulated time since `reset` [s]."""
        return float(self.data.time)

    @property
    def q(self) -> np.ndarray:
        """Joint positions (n,), joint_names' order (a copy)."""
        return self.data.qpos[self._qadr].copy()

    @property
    def dq(self) -> np.ndarray:
        """Joint velocities (n,), joint_names' order (a copy)."""
        return self.data.qvel[self._dadr].copy()

    def ee_position(self) -> np.ndarray:
        """The ee frame's origin in the world frame (3,), at the current state."""
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self.site_id].copy()

    def ee_jacobian(self) -> np.ndarray:
        """The ee frame origin's linear Jacobian in the world frame (3, n), joint_names' order,
        at the current state (`mj_jacSite`)."""
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        mujoco.mj_jacSite(self.model, self.data, self._jacp, None, self.site_id)
        return self._jacp[:, self._dadr].copy()

    def energy(self) -> float:
        """Potential (gravity) plus kinetic energy [J] at the current state (MuJoCo's
        mjENBL_ENERGY, on for one `mj_forward`; data.energy holds the two parts after)."""
        opt = self.model.opt
        opt.enableflags |= _ENERGY
        try:
            mujoco.mj_forward(self.model, self.data)
        finally:
            opt.enableflags &= ~_ENERGY
        return float(self.data.energy[0] + self.data.energy[1])


def mujoco_arm(robot: str, period: float = 1e-3, substeps: int = DEFAULT_SUBSTEPS, friction: bool = True) -> MujocoArm:
    """MujocoArm of a robot of tde_description (its URDF, ee frame, gravity and joint order).

    An unknown robot raises a ValueError naming the valid ones."""
    d = tde_description.DESCRIPTIONS[robot]
    return MujocoArm(tde_description.urdf_text(robot), d.ee_frame, d.gravity, period, substeps, friction, d.joint_names)
