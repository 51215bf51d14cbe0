"""The TDE laws on n-joint arms from their robot descriptions (tde_description), on MuJoCo.

The laws are the paper's (tde_core.laws, one compiled `law_step`); what changes with the arm is
where the estimated kinematics come from. The paper's 2-link arm has them in closed form
(`spaces.planar_kinematics`); here a Pinocchio model of the arm's URDF gives them, with the link
lengths scaled (`length_scale`): the paper's case 1, kinematic uncertainty, for any arm.

- `TaskKinematics` (task_ntsm, afntsm, eqs 15 and 22): J_hat and J_hat_dot dtheta at the
  measured theta.
- `JointReference` (joint_ntsm, eq 46): theta_d from closed-loop inverse kinematics (CLIK) of the
  task reference on the estimated model, integrated along with the run.

The plant is MuJoCo (`tde_core.mujoco_engine`), the true URDF with torque motors, viscous damping
and Coulomb friction loss per joint. `simulate_arm` runs one closed loop in-process: its
exogenous signals (reference, noise, disturbance, the estimate's length scales) are sampled on
the time grid first, as `closed_loop.simulate` does for the 2-link arm.

Scenarios (`ArmScenario`), following the paper's three cases on the paper's 2-link arm:
- case 1: the estimate's link lengths are off by +-`scale_offset` (alternating per link, the
  first longer) and vary by `scale_amplitude` sin(2 pi f t) on top (the "estimate" reading of
  the paper's case 1; MuJoCo's true model keeps the URDF's lengths);
- case 2: case 1's fixed offsets, plus a joint-torque disturbance: on joint j the paper's
  case-2 pattern of joint j mod 2 (sinusoids and steps), scaled to peak at
  `disturbance_fraction` of the joint's effort limit (the planar arms: the paper's own peaks);
- case 3: case 1's fixed offsets, plus the paper's case-3 noise on every measured end-effector
  coordinate.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from .closed_loop import Log
from .integrator import ArmState
from .jit import njit
from .laws import layout as ly
from .laws import make_law
from .laws.law import law_step, raise_for
from .laws.spaces import task_space_to_joint
from .plant import PlantOutput
from .references import Circle3D, circle_3d
from .scenarios import MeasurementNoise, disturbance_torque
from .trajectory import Trajectory, circle, reference_samples
from .validation import require_choice, require_in_range, require_nonnegative, require_positive, require_vector

ARM_CASES = ("nominal", "1", "2", "3")

# The paper's case-2 pattern peaks at |tau_d| <= 4.5 N m (joint 1) and 2.8 N m (joint 2).
_PATTERN_PEAK = (4.5, 2.8)


@dataclasses.dataclass(frozen=True)
class ArmScenario:
    """One of the three cases on an n-joint arm (module docstring)."""

    case: str = "1"
    seed: int = 0
    scale_offset: float = 0.08  # the estimate's link lengths: 1 +- scale_offset, alternating
    scale_centre: tuple | None = None  # or these scales, one per link, in place of 1 +- scale_offset
    scale_amplitude: float | tuple = 0.02  # case 1: + scale_amplitude sin(2 pi f t) (per link, or one for all)
    scale_frequency: float = 1.0  # [Hz]
    disturbance_fraction: float = 0.05  # case 2: of each joint's effort limit
    noise_power: float = 4e-8  # case 3, as the paper's (scenarios.Scenario)
    noise_sample_time: float = 0.1
    noise_filter_cutoff: float = 50.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "case", str(self.case))
        require_choice("case", self.case, ARM_CASES)
        require_in_range("scale_offset", self.scale_offset, 0.0, 0.5)
        if self.scale_centre is not None:
            centre = require_vector("scale_centre", self.scale_centre, len(self.scale_centre), low=0.5, high=2.0)
            object.__setattr__(self, "scale_centre", tuple(centre.tolist()))
        amplitude = np.atleast_1d(np.asarray(self.scale_amplitude, float))
        require_vector("scale_amplitude", amplitude, amplitude.size, low=0.0, high=0.5)
        require_positive("scale_frequency", self.scale_frequency)
        require_in_range("disturbance_fraction", self.disturbance_fraction, 0.0, 1.0)
        require_nonnegative("noise_power", self.noise_power)

    @property
    def scale_varies(self) -> bool:
        """The estimate's link lengths vary in time (case 1 with an amplitude)."""
        return self.case == "1" and bool(np.any(np.asarray(self.scale_amplitude) > 0.0))

    def _scale_parts(self, links: int) -> tuple[np.ndarray, np.ndarray | None]:
        """The centre of each link's length scale and, when it varies (case 1), its amplitude."""
        if self.scale_centre is None:
            centre = 1.0 + np.where(np.arange(links) % 2 == 0, 1.0, -1.0) * self.scale_offset
        elif len(self.scale_centre) != links:
            raise ValueError(f"scale_centre has {len(self.scale_centre)} entries for an arm of {links} links")
        else:
            centre = np.asarray(self.scale_centre)
        if self.case != "1":
            return centre, None
        amplitude = np.atleast_1d(np.asarray(self.scale_amplitude, float))
        if amplitude.size not in (1, links):
            raise ValueError(
                f"scale_amplitude has {amplitude.size} entries for an arm of {links} links: give one, or one per link"
            )
        return centre, amplitude

    def length_scale(self, t: ArrayLike, links: int) -> np.ndarray:
        """The estimate's length scale of each link at t: shape t.shape + (links,)."""
        t = np.asarray(t, float)
        centre, amplitude = self._scale_parts(links)
        if amplitude is None:
            return np.broadcast_to(centre, t.shape + (links,)).copy()
        wave = np.sin(2.0 * math.pi * self.scale_frequency * t)[..., None]
        return centre + amplitude * wave

    def length_scale_signal(self, links: int) -> Callable[[float], np.ndarray] | None:
        """length_scale(t, links) as a function of one time t, its parts made once (a controller
        takes the scales at every period), with the same numbers; None when they do not vary."""
        if not self.scale_varies:
            return None
        centre, amplitude = self._scale_parts(links)
        rate, sin = 2.0 * math.pi * self.scale_frequency, np.sin
        return lambda t: centre + amplitude * sin(rate * t)

    def disturbance(self, t: ArrayLike, peaks: ArrayLike) -> np.ndarray:
        """tau_d [N m] at t on each joint, the paper's case-2 pattern of joint j mod 2 scaled to
        peak at peaks[j] (`disturbance_peaks`): shape t.shape + (n,); zero outside case 2."""
        t = np.asarray(t, float)
        peaks = np.asarray(peaks, float)
        if self.case != "2":
            return np.zeros(t.shape + peaks.shape)
        pattern = disturbance_torque(t)
        cols = [pattern[..., j % 2] / _PATTERN_PEAK[j % 2] for j in range(peaks.shape[0])]
        return peaks * np.stack(cols, axis=-1)

    def disturbance_peaks(self, robot: str, effort_limits: ArrayLike) -> np.ndarray:
        """The peak of tau_d on each joint: `disturbance_fraction` of the joint's effort limit
        (the manufacturers' for ur5e and panda); on the planar arms, whose limits are not a real
        actuator's, the paper's own peaks (4.5 N m on odd joints, 2.8 N m on even ones)."""
        n = len(effort_limits)
        if robot.startswith("planar"):
            return np.array([_PATTERN_PEAK[j % 2] for j in range(n)])
        return self.disturbance_fraction * np.asarray(effort_limits, float)

    def noise(self, dims: int) -> MeasurementNoise | None:
        if self.case != "3":
            return None
        return MeasurementNoise(self.noise_power, self.noise_sample_time, self.noise_filter_cutoff, self.seed, dims)


# The paper's estimate on its own arm (section 4.1: l_hat = 1.2, 1.3 m for l = 1.0, 1.2 m) and case 1
# (l_hat_i + 0.1 sin(2 pi t) m), as length scales of the planar2 description.
PAPER_SCALE_CENTRE = (1.2 / 1.0, 1.3 / 1.2)
PAPER_SCALE_AMPLITUDE = (0.1 / 1.0, 0.1 / 1.2)


def arm_scenario(robot: str, case: str | int = "1", seed: int = 0) -> ArmScenario:
    """The scenario of `case` on `robot`: for planar2 with the paper's estimate and its case-1
    variation, so that planar2 on MuJoCo runs the paper's nominal case and case 1 (estimate
    reading); for the other arms ArmScenario's defaults."""
    if robot == "planar2":
        return ArmScenario(str(case), seed, scale_centre=PAPER_SCALE_CENTRE, scale_amplitude=PAPER_SCALE_AMPLITUDE)
    return ArmScenario(str(case), seed)


class TaskKinematics:
    """The estimated kinematics the task-space laws need (layout.KIN: J_hat, J_hat_dot dtheta) at
    the measured theta, from a Pinocchio model whose link lengths may follow a signal of time."""

    space = "task"  # the laws it serves (variants.SPACE)

    def __init__(self, model: object, length_scale: Callable[[float], np.ndarray] | None = None) -> None:
        self.model = model
        self.joints, self.task_size = int(model.n), int(model.m)
        ly.require_sizes(self.joints, self.task_size)
        self.length_scale = length_scale
        n, m = self.joints, self.task_size
        self._kin_views = None
        self._shape = (m, n)

    def _views(self, kin: np.ndarray):
        if self._kin_views is None or self._kin_views[0].base is not kin:
            m, n = self._shape
            J = kin[ly.J_HAT : ly.J_HAT + m * n].reshape(m, n)
            self._kin_views = (J, kin[ly.JDOT_DTHETA : ly.JDOT_DTHETA + m])
        return self._kin_views

    def fill(self, t: float, theta: np.ndarray, dtheta: np.ndarray, ref: np.ndarray, kin: np.ndarray) -> bool:
        if self.length_scale is not None:
            self.model.set_length_scale(self.length_scale(t))
        J, jdq = self._views(kin)
        self.model.update(theta, dtheta, None, J, jdq)
        return True


# The closed-loop IK of JointReference: its bandwidth at most (100 rad/s at 1 kHz keeps bandwidth
# x period at 0.1), and the bound on bandwidth x period of its semi-implicit Euler step, critically
# damped (K_p = w^2, K_d = 2 w): stable while 4 - 2 K_d dt - K_p dt^2 > 0, i.e. w dt < 2 (sqrt 2 - 1).
MAX_CLIK_BANDWIDTH = 100.0
CLIK_STABLE = 2.0 * (math.sqrt(2.0) - 1.0)


# inverse_kinematics: the largest joint move of one of its Newton steps [rad]
IK_MAX_STEP = 0.2


def inverse_kinematics(
    model: object, x: ArrayLike, theta0: ArrayLike, iterations: int = 200, tolerance: float = 1e-12
) -> np.ndarray:
    """theta with h(theta) = x on `model` (robot.RobotKinematics), by Newton steps from theta0:
    the inverse of J_hat (n = m) or its least-squares inverse with lambda = 1e-6 (n > m) of
    `spaces.task_space_to_joint`, each step scaled down to move no joint by more than IK_MAX_STEP,
    so the solution is one reached from theta0 along the way (not a turn or a flip away); a
    redundant arm's self-motion stays near theta0. ValueError when x is not reached to `tolerance`
    [m], or only outside the URDF's joint limits (the model's lower and upper position limits)."""
    n, m = int(model.n), int(model.m)
    ly.require_sizes(n, m)
    P = np.zeros(ly.N_PARAMS)
    P[ly.JOINTS], P[ly.AXES], P[ly.DLS_DAMPING] = n, m, 1e-6
    kin, xh = np.zeros(ly.N_KIN), np.zeros(m)
    J, jdq = kin[ly.J_HAT : ly.J_HAT + m * n].reshape(m, n), kin[ly.JDOT_DTHETA : ly.JDOT_DTHETA + m]
    theta, zero, step = np.array(theta0, float), np.zeros(n), np.zeros(n)
    x = np.asarray(x, float)
    for _ in range(iterations):
        model.update(theta, zero, xh, J, jdq)
        err = x - xh
        if np.linalg.norm(err) <= tolerance:
            _require_within_limits(model, x, theta)
            return theta
        jdq[:] = 0.0
        task_space_to_joint(P, kin, theta, zero, err, step)
        largest = float(np.max(np.abs(step)))
        theta = theta + (step * (IK_MAX_STEP / largest) if largest > IK_MAX_STEP else step)
    raise ValueError(
        f"x = {np.round(x, 6).tolist()} m is out of reach of the arm's kinematics from theta0 = "
        f"{np.round(np.asarray(theta0, float), 4).tolist()} (residual {np.linalg.norm(err):.3g} m)"
    )


def _require_within_limits(model: object, x: np.ndarray, theta: np.ndarray) -> None:
    pin_model = getattr(model, "model", None)
    if pin_model is None:
        return
    lower, upper = np.asarray(pin_model.lowerPositionLimit), np.asarray(pin_model.upperPositionLimit)
    outside = [j for j in range(theta.size) if not lower[j] <= theta[j] <= upper[j]]
    if outside:
        j = outside[0]
        raise ValueError(
            f"x = {np.round(x, 6).tolist()} m is reached only outside the joint limits: joint {j} at "
            f"{theta[j]:.4f} rad, its limits [{lower[j]:.4f}, {upper[j]:.4f}] rad"
        )


class JointReference:
    """theta_d, dtheta_d, ddtheta_d for joint_ntsm on an n-joint arm (eq 46): closed-loop inverse
    kinematics of the task reference on the estimated model,

        ddtheta_d = J+ (ddx_d + K_d (dx_d - J dtheta_d) + K_p (x_d - h(theta_d)) - J_dot dtheta_d)
                    + the null-space posture term (n > m),

    with J+ and the posture term of `spaces.task_space_to_joint` (one formula), integrated from
    one update to the next (semi-implicit Euler). It starts at the inverse kinematics of x_d from
    the first measured theta. K_p = bandwidth^2, K_d = 2 bandwidth (critically damped). That Euler
    step is stable only while bandwidth x period < 2 (sqrt 2 - 1) = 0.83, so by default the
    bandwidth is 0.1 / period, at most MAX_CLIK_BANDWIDTH (100 rad/s, from a 1 kHz period down):
    10 rad/s at 100 Hz. The estimate's own variation in time (case 1) is not fed forward: theta_d
    lags it by about 2 |dh/dt| / bandwidth (5 mm for the planar3 arm's 0.25 m/s at 100 rad/s).
    x_d counts as out of reach when the CLIK error exceeds `reach_tolerance` [m], by default ten
    times that lag (0.05 m at 100 rad/s, in proportion to 1 / bandwidth below)."""

    space = "joint"  # the law it serves (variants.SPACE)

    def __init__(
        self,
        model: object,
        home: ArrayLike,
        length_scale: Callable[[float], np.ndarray] | None = None,
        bandwidth: float | None = None,
        null_gain: float = 25.0,
        dls_damping: float = 0.01,
        reach_tolerance: float | None = None,
        period: float = 0.001,
    ) -> None:
        self.model = model
        self.joints, self.task_size = int(model.n), int(model.m)
        n, m = self.joints, self.task_size
        ly.require_sizes(n, m)
        # one entry per joint (a single number is not broadcast: a posture has n angles)
        home = require_vector("home", np.atleast_1d(home), n, low=-2 * math.pi, high=2 * math.pi)
        self.home = home  # the null-space posture, and where TDELaw.warm_up puts the arm
        period = require_positive("period", period, 1.0)
        if bandwidth is None:
            bandwidth = min(MAX_CLIK_BANDWIDTH, 0.1 / period)
        bandwidth = require_positive("bandwidth", bandwidth, 1e4)
        if bandwidth * period >= CLIK_STABLE:
            raise ValueError(
                f"bandwidth x period must be below {CLIK_STABLE:.3f} for the closed-loop IK to be stable; "
                f"got {bandwidth:g} rad/s x {period:g} s"
            )
        if reach_tolerance is None:
            reach_tolerance = 0.05 * MAX_CLIK_BANDWIDTH / bandwidth
        null_gain = require_in_range("null_gain", null_gain, 0.0, 1e4)
        dls_damping = require_in_range("dls_damping", dls_damping, 0.0, 1.0)
        self.reach_tolerance = require_positive("reach_tolerance", reach_tolerance, 10.0)
        self.length_scale = length_scale
        self.kp, self.kd = bandwidth**2, 2.0 * bandwidth
        self.P = np.zeros(ly.N_PARAMS)  # for task_space_to_joint: sizes, posture term, damping
        self.P[ly.JOINTS], self.P[ly.AXES] = n, m
        self.P[ly.HOME : ly.HOME + n] = home
        self.P[ly.NULL_GAIN], self.P[ly.DLS_DAMPING] = (null_gain, dls_damping) if n > m else (0.0, 0.0)
        self._kin = np.zeros(ly.N_KIN)
        self._J = self._kin[ly.J_HAT : ly.J_HAT + m * n].reshape(m, n)
        self._jdq = self._kin[ly.JDOT_DTHETA : ly.JDOT_DTHETA + m]
        self._x = np.zeros(m)
        self._a = np.zeros(m)
        self.reset()

    def reset(self) -> None:
        self.theta_d = None
        self.dtheta_d = self.ddtheta_d = np.zeros(self.joints)
        self.t = None

    def _kinematics_at(self, t, theta, dtheta) -> None:
        if self.length_scale is not None:
            self.model.set_length_scale(self.length_scale(t))
        self.model.update(theta, dtheta, self._x, self._J, self._jdq)

    def fill(self, t: float, theta: np.ndarray, dtheta: np.ndarray, ref: np.ndarray, kin: np.ndarray) -> bool:
        m, n = self.task_size, self.joints
        x_d, dx_d, ddx_d = ref[:m], ref[m : 2 * m], ref[2 * m : 3 * m]
        if self.theta_d is None:
            if self.length_scale is not None:
                self.model.set_length_scale(self.length_scale(t))
            try:
                theta_d = inverse_kinematics(self.model, x_d, theta)
            except ValueError:
                return False
            self._kinematics_at(t, theta_d, np.zeros(n))
            dtheta_d = np.linalg.lstsq(self._J, dx_d, rcond=None)[0]
        else:
            dt = t - self.t
            dtheta_d = self.dtheta_d + self.ddtheta_d * dt
            theta_d = self.theta_d + dtheta_d * dt
        self._kinematics_at(t, theta_d, dtheta_d)
        err = x_d - self._x
        if not np.linalg.norm(err) <= self.reach_tolerance:
            return False  # nothing of the state changed
        self._a[:] = ddx_d + self.kd * (dx_d - self._J @ dtheta_d) + self.kp * err
        dd = np.zeros(n)
        task_space_to_joint(self.P, self._kin, theta_d, dtheta_d, self._a, dd)
        self.theta_d, self.dtheta_d, self.ddtheta_d, self.t = theta_d, dtheta_d, dd, t
        kin[ly.THETA_D : ly.THETA_D + n] = theta_d
        kin[ly.DTHETA_D : ly.DTHETA_D + n] = dtheta_d
        kin[ly.DDTHETA_D : ly.DDTHETA_D + n] = dd
        return True


def arm_reference(robot: str, start: ArrayLike) -> Trajectory:
    """The reference of each arm: the paper's circle for the planar arms (centre (1, 1), radius
    0.6 m, period 10 s); for the arms in space a circle of radius 0.15 m and period 10 s in the
    vertical plane facing x (normal (1, 0, 0)), through `start` (the end effector at the home
    posture) at t = 0, so the arm starts on it at rest."""
    if len(start) == 2:
        return circle()
    return circle_3d(start=start, normal=(1.0, 0.0, 0.0), radius=0.15, period=10.0)


def mbar_of(model: object, home: ArrayLike, fraction: float = 0.05) -> np.ndarray:
    """A constant diag(Mbar) for the TDE (eq 14) from the estimated model: `fraction` of the
    diagonal of its inertia matrix at home. The paper's Mbar = 0.15 on its arm is 2-5 % of
    M(theta)'s diagonal; TDE's stability condition ||I - M^-1 Mbar|| < 1 asks for
    0 < Mbar < 2 M over the workspace, and a small Mbar keeps the noise of the second difference
    of theta out of the torque."""
    return fraction * np.diag(model.mass_matrix(np.asarray(home, float)))


class ArmPlant:
    """An arm of tde_description on MuJoCo in an ArmScenario, stepped once per control period:
    `plant.Plant`'s interface (output, advance, hold, reset, time, warm_up) for an n-joint arm.

    It starts at rest on the reference (`arm_reference`), at the inverse kinematics of its start
    from the home posture (the home posture itself for the arms in space), unless given
    initial_theta. Step k's sensors: theta, dtheta (noise-free) and the end-effector position on
    the task axes, with case 3's noise; advance(tau) holds tau plus case 2's disturbance at t_k
    over the period."""

    def __init__(
        self,
        robot: str,
        scenario: ArmScenario = ArmScenario(),
        period: float = 1e-3,
        substeps: int | None = None,
        initial_theta: ArrayLike | None = None,
        friction: bool = True,
    ) -> None:
        from tde_description import DESCRIPTIONS

        from .mujoco_engine import mujoco_arm
        from .robot import robot_kinematics

        self.robot, self.scenario, self.description = robot, scenario, DESCRIPTIONS[robot]
        kwargs = {} if substeps is None else {"substeps": substeps}
        self.arm = mujoco_arm(robot, period=period, friction=friction, **kwargs)
        self.period, self.substeps = self.arm.period, self.arm.substeps
        self.period_ns = int(round(self.period * 1e9))
        self.n, self.task_axes = self.arm.n, tuple(self.description.task_axes)
        self.m = len(self.task_axes)
        self.kinematics = robot_kinematics(robot)  # the true arm's
        self.trajectory = arm_reference(robot, self.kinematics.position(np.asarray(self.description.home, float)))
        if initial_theta is None:
            initial_theta = start_posture(robot, self.kinematics)
        self.initial_theta = require_vector("initial_theta", np.atleast_1d(initial_theta), self.n)
        self.initial_dtheta = np.zeros(self.n)
        self.disturbance_peaks = scenario.disturbance_peaks(robot, self.kinematics.model.effortLimit)
        self._rows = list(self.task_axes)
        self.reset()

    def reset(self) -> None:
        self.k = 0
        self.arm.reset(self.initial_theta, self.initial_dtheta)
        self._noise = self.scenario.noise(self.m)
        self._output: PlantOutput | None = None

    def time(self, k: int | np.ndarray) -> float | np.ndarray:
        """t_k from integer nanoseconds, as plant.Plant.time."""
        return (k * self.period_ns) / 1e9

    @property
    def state(self) -> ArmState:
        return ArmState(self.time(self.k), self.arm.q, self.arm.dq)

    def output(self) -> PlantOutput:
        """Sensor readings at the current step (computed once per step)."""
        if self._output is None or self._output.k != self.k:
            t = self.time(self.k)
            x_true = self.arm.ee_position()[self._rows]
            x_meas = x_true if self._noise is None else x_true + self._noise.sample(t, self.period)
            self._output = PlantOutput(self.k, t, self.arm.q, self.arm.dq, x_true, x_meas)
        return self._output

    def disturbance_at(self, t: float) -> np.ndarray:
        return self.scenario.disturbance(t, self.disturbance_peaks)

    def advance(self, torque: ArrayLike) -> None:
        """Apply `torque` (held over one period, with tau_d of t_k added: eq 1) and step k -> k+1."""
        self.output()  # the sensors sample every step, so the noise sequence does not depend on callers
        self.arm.step(np.asarray(torque, float) + self.disturbance_at(self.time(self.k)))
        self.k += 1

    def hold(self) -> None:
        """Brakes on: step k -> k+1 with the joints where they are, at rest."""
        self.output()
        self.arm.reset(self.arm.q, np.zeros(self.n))
        self.k += 1

    def warm_up(self) -> None:
        """Nothing to load: MuJoCo and Pinocchio are compiled libraries."""


def start_posture(robot: str, model: object | None = None) -> np.ndarray:
    """Where each arm starts, at rest on its reference (`arm_reference`): the inverse kinematics
    of the reference's start from the home posture on the description's own kinematics (`model`,
    or robot_kinematics(robot)); for the arms in space the home posture itself, since their
    circle passes through it."""
    from tde_description import DESCRIPTIONS

    from .robot import robot_kinematics

    home = np.asarray(DESCRIPTIONS[robot].home, float)
    model = robot_kinematics(robot) if model is None else model
    x0 = reference_samples(arm_reference(robot, model.position(home)), [0.0])[0, : int(model.m)]
    return inverse_kinematics(model, x0, home)


POSITION_LIMIT_MARGIN = 0.1  # [rad]: a joint reading this far beyond its URDF limit is implausible


def joint_limits(robot: str) -> dict:
    """The description's per-joint values the nodes take as defaults on `robot`: "joints" (the
    URDF's names), "effort" (its effort limits [N m]) and "position_min", "position_max" (its
    position limits widened by POSITION_LIMIT_MARGIN [rad]), as lists."""
    from tde_description import DESCRIPTIONS

    from .robot import robot_kinematics

    model = robot_kinematics(robot).model
    return {
        "joints": list(DESCRIPTIONS[robot].joint_names),
        "effort": [float(v) for v in model.effortLimit],
        "position_min": [float(v) - POSITION_LIMIT_MARGIN for v in model.lowerPositionLimit],
        "position_max": [float(v) + POSITION_LIMIT_MARGIN for v in model.upperPositionLimit],
    }


EFFORT_READING_FACTOR = 2.0  # an effort reading beyond this many times the URDF's limit is implausible


def controller_limits(robot: str) -> dict:
    """The controller's per-joint limits on `robot` by default: its URDF's effort limits
    (`effort_limit`), position limits widened by POSITION_LIMIT_MARGIN (`position_min`,
    `position_max`), and EFFORT_READING_FACTOR times the effort limits (`effort_reading_limit`)."""
    limits = joint_limits(robot)
    return {
        "effort_limit": limits["effort"],
        "position_min": limits["position_min"],
        "position_max": limits["position_max"],
        "effort_reading_limit": [EFFORT_READING_FACTOR * v for v in limits["effort"]],
    }


class ArmEstimate:
    """What a controller knows of an arm: its description's kinematics with case 1's length
    scales (ArmScenario.length_scale, varying in time when the scenario says so), the reference
    (`arm_reference`) and the start posture (`start_posture`) from which Mbar (`mbar_of`), the
    closed-loop IK's first guess and a redundant arm's null-space home are taken. One model
    object serves every kinematics made from it: each sets the scale of its time before use."""

    def __init__(self, robot: str, scenario: ArmScenario = ArmScenario(), start: ArrayLike | None = None) -> None:
        from tde_description import DESCRIPTIONS

        from .robot import robot_kinematics

        self.robot, self.scenario, self.description = robot, scenario, DESCRIPTIONS[robot]
        self.n, self.m = self.description.n, self.description.m
        n = self.n
        self.model = robot_kinematics(robot, length_scale=scenario.length_scale(0.0, n))
        self.length_scale = scenario.length_scale_signal(n)
        nominal = robot_kinematics(robot)
        self.trajectory = arm_reference(robot, nominal.position(np.asarray(self.description.home, float)))
        self.start = start_posture(robot, nominal) if start is None else require_vector("start", start, n)
        self.mbar = mbar_of(self.model, self.start)
        self.limits = controller_limits(robot)  # TDEController's defaults on this arm

    def kinematics(self, variant: str, period: float = 0.001) -> TaskKinematics | JointReference:
        """A fresh kinematics of `variant`'s space: JointReference (closed-loop IK from the start
        posture, its bandwidth from the law's `period`) for joint_ntsm, TaskKinematics for the
        task-space laws."""
        if variant == "joint_ntsm":
            return JointReference(self.model, self.start, self.length_scale, period=period)
        return TaskKinematics(self.model, self.length_scale)

    def law_params(self, variant: str, params: dict | None = None) -> dict:
        """`params` over this arm's defaults: Mbar (`mbar_of` at the start posture) and, for a
        redundant arm's task-space laws, the start posture as the null-space term's home."""
        out = dict(params or {})
        out.setdefault("mbar", self.mbar.tolist())
        if variant != "joint_ntsm" and self.n > self.m:
            out.setdefault("home", self.start.tolist())
        return out

    def scale_at(self, t: float) -> None:
        """Set the model's length scales to those of time t (when they vary)."""
        if self.length_scale is not None:
            self.model.set_length_scale(self.length_scale(t))

    def position(self, t: float, theta: ArrayLike) -> np.ndarray:
        """The estimated end-effector position on the task axes at time t."""
        self.scale_at(t)
        return self.model.position(theta)

    def task_velocity(self, t: float, theta: ArrayLike, dtheta: ArrayLike) -> np.ndarray:
        """J_hat(theta) dtheta at time t."""
        self.scale_at(t)
        return self.model.jacobian(theta) @ np.asarray(dtheta, float)


def arm_law(plant: ArmPlant, variant: str, law_params: dict | None = None) -> object:
    """The law `variant` for `plant`'s arm, with the estimated kinematics of its scenario
    (ArmEstimate from the plant's start posture) and the plant's period by default. A TDELaw
    (laws.law)."""
    estimate = ArmEstimate(plant.robot, plant.scenario, plant.initial_theta)
    params = estimate.law_params(variant, law_params)
    params.setdefault("period", plant.period)
    kinematics = estimate.kinematics(variant, params["period"])
    return make_law(variant, trajectory=plant.trajectory, kinematics=kinematics, **params)


DIVERGED = -1  # arm_loop_step: MuJoCo reset a diverged state in the previous step


@njit
def arm_loop_step(
    P: np.ndarray,
    D: np.ndarray,
    t: float,
    qpos: np.ndarray,
    qvel: np.ndarray,
    qadr: np.ndarray,
    dadr: np.ndarray,
    site: np.ndarray,
    axes: np.ndarray,
    noise: np.ndarray,
    ref: np.ndarray,
    kin: np.ndarray,
    dist: np.ndarray,
    warnings: np.ndarray,
    diverged: np.ndarray,
    theta: np.ndarray,
    dtheta: np.ndarray,
    x_true: np.ndarray,
    x_meas: np.ndarray,
    O: np.ndarray,
    tau: np.ndarray,
    ctrl: np.ndarray,
) -> int:
    """One step of `simulate_arm` at time t, on MuJoCo's data between its kinematics and its
    step, with the estimated kinematics (kin) at this state filled:

    - DIVERGED if any of MuJoCo's warning counters `warnings[diverged]` is set (it reset a
      diverged state in the step to t), and nothing else;
    - the sensors logged: theta = qpos[qadr], dtheta = qvel[dadr], x_true = the ee site's world
      position on the task axes, x_meas = x_true + noise (case 3);
    - law_step (tau and the internals into O), its code returned when it is not OK;
    - tau logged; NON_FINITE if it is not finite, else ctrl = tau + dist (tau_d adds to the motors'
      torque, eq 1; the motors are in q's order) and OK."""
    for i in range(diverged.shape[0]):
        if warnings[diverged[i]] != 0:
            return DIVERGED
    n, m = theta.shape[0], x_true.shape[0]
    for i in range(n):
        theta[i], dtheta[i] = qpos[qadr[i]], qvel[dadr[i]]
    for i in range(m):
        x_true[i] = site[axes[i]]
        x_meas[i] = x_true[i] + noise[i]
    code = law_step(P, D, t, theta, dtheta, x_meas, t, ref, kin, O)
    if code != ly.OK:
        return code
    for i in range(n):
        tau[i] = O[ly.TAU + i]
    for i in range(n):
        if not np.isfinite(tau[i]):
            return ly.NON_FINITE
    for i in range(n):
        ctrl[i] = tau[i] + dist[i]
    return ly.OK


def simulate_arm(
    robot: str,
    variant: str,
    scenario: ArmScenario = ArmScenario(),
    duration: float = 20.0,
    law_params: dict | None = None,
    period: float = 1e-3,
    substeps: int | None = None,
    friction: bool = True,
) -> Log:
    """One closed loop of `variant` on `robot` (tde_description.ROBOTS) simulated by MuJoCo: the
    ArmPlant and the arm_law stepped together in one loop, with the run's exogenous signals
    (reference, noise, disturbance, the estimate's length scales) sampled on the time grid first.
    Gives the numbers of stepping them one by one (ArmPlant.advance, TDELaw.update) bit for bit
    (tests/test_arms.py), as a lock-step graph does. Raises ValueError when the law stops (a time
    not increasing, out of reach) and FloatingPointError on a non-finite torque or a diverged
    arm."""
    import mujoco

    from .mujoco_engine import DIVERGED_WARNINGS

    plant = ArmPlant(robot, scenario, period, substeps, friction=friction)
    law = arm_law(plant, variant, law_params)
    arm, n, m, axes = plant.arm, plant.n, plant.m, plant.task_axes
    kinematics = law.kinematics
    estimate = kinematics.model
    steps = int(round(duration / period))
    t = plant.time(np.arange(steps + 1, dtype=np.int64))
    varying = scenario.scale_varies
    scales = scenario.length_scale(t, n) if varying else None
    ref = np.ascontiguousarray(reference_samples(plant.trajectory, t))
    noise_model = scenario.noise(m)
    noise = np.zeros((steps + 1, m)) if noise_model is None else noise_model.sequence(t, period)
    dist = scenario.disturbance(t, plant.disturbance_peaks)
    log = {k: np.zeros((steps + 1, n)) for k in ("theta", "dtheta", "tau")}
    x_true, x_meas = np.zeros((steps + 1, m)), np.zeros((steps + 1, m))
    O = np.zeros((steps + 1, ly.N_OUT))
    P, D, kin = law.P, law.D, law._kin
    # The loop below is the in-process path's hot loop (about 20 000 steps a run). Per step it
    # makes five calls: MuJoCo's kinematics (the site at the new state), the estimate's length
    # scale and kinematics (Pinocchio, in place), `arm_loop_step` (compiled: logs, the law, the
    # motors' torque) and MuJoCo's step. That is what ArmPlant.output/advance, TaskKinematics.fill
    # and TDELaw.update do with their argument checks, at a third of the Python overhead.
    thetas, dthetas, taus = log["theta"], log["dtheta"], log["tau"]
    md, dd = arm.model, arm.data
    qpos, qvel, ctrl, site = dd.qpos, dd.qvel, dd.ctrl, dd.site_xpos[arm.site_id]
    qadr, dadr, in_order = arm.qpos_index, arm.qvel_index, arm.in_order
    axes_idx = np.array(axes, dtype=np.int64)
    warnings, diverged = dd.warning.number, np.array(DIVERGED_WARNINGS, dtype=np.int64)
    kinematics_of, step, substeps = mujoco.mj_kinematics, mujoco.mj_step, arm.substeps
    direct = isinstance(kinematics, TaskKinematics)
    J, jdq = kin[ly.J_HAT : ly.J_HAT + m * n].reshape(m, n), kin[ly.JDOT_DTHETA : ly.JDOT_DTHETA + m]
    times = t.tolist()
    for k in range(steps + 1):
        tk = times[k]
        kinematics_of(md, dd)
        q, dq = (qpos, qvel) if in_order else (qpos[qadr], qvel[dadr])
        if direct:
            if varying:
                estimate.set_length_scale(scales[k])
            estimate.update(q, dq, None, J, jdq)
        elif not kinematics.fill(tk, q, dq, ref[k], kin):
            raise_for(ly.OUT_OF_REACH, tk, times[k - 1] if k else math.nan, None)
        code = arm_loop_step(
            P, D, tk, qpos, qvel, qadr, dadr, site, axes_idx, noise[k], ref[k], kin, dist[k], warnings, diverged,
            thetas[k], dthetas[k], x_true[k], x_meas[k], O[k], taus[k], ctrl,
        )  # fmt: skip
        if code != ly.OK:
            if code == ly.NON_FINITE:
                raise FloatingPointError(f"{variant} on {robot}: non-finite torque at t = {tk:.3f} s")
            if code == DIVERGED:
                where = f"in the step from t = {times[k - 1]:.3f} s" if k else "in its initial state"
                raise FloatingPointError(
                    f"{variant} on {robot}: the arm diverged {where} (MuJoCo found its state or torque "
                    "non-finite or beyond 1e10 and reset it)"
                )
            raise_for(code, tk, times[k - 1] if k else math.nan, None)
        if k < steps:
            step(md, dd, nstep=substeps)
    return Log(
        variant,
        scenario,
        t,
        log["theta"],
        log["dtheta"],
        log["tau"],
        x_true,
        x_meas,
        ref[:, :m].copy(),
        ly.internals_of(variant, O, n, law.axes),
    )


__all__ = [
    "ARM_CASES",
    "ArmPlant",
    "ArmScenario",
    "Circle3D",
    "JointReference",
    "TaskKinematics",
    "arm_law",
    "arm_loop_step",
    "arm_reference",
    "arm_scenario",
    "inverse_kinematics",
    "mbar_of",
    "simulate_arm",
]
