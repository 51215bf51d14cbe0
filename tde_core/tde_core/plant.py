"""The simulated plant: arm model + scenario + state, stepped once per
control period (the simulator node runs it). The in-process loop
(closed_loop.py) runs the same kernels and signals over a whole run at once,
so the two give the same numbers for the same seed."""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike

from .integrator import DEFAULT_SUBSTEPS, ArmState, rk4_step
from .kinematics import forward_kinematics, forward_kinematics_kernel, inverse_kinematics
from .model import ArmModel
from .scenarios import Scenario
from .trajectory import Trajectory, circle


@dataclasses.dataclass
class PlantOutput:
    """What the plant's sensors give at step k."""

    k: int
    t: float
    theta: np.ndarray
    dtheta: np.ndarray
    x_true: np.ndarray  # noise-free end-effector position (scoring only)
    x_measured: np.ndarray  # what the end-effector sensor reports


class Plant:
    """The arm (model and state) in a scenario, stepped once per control period."""

    def __init__(
        self,
        model: ArmModel = ArmModel(),
        scenario: Scenario = Scenario(),
        trajectory: Trajectory | None = None,
        period: float = 1e-3,
        substeps: int = DEFAULT_SUBSTEPS,
        initial_theta: np.ndarray | None = None,
        initial_dtheta: np.ndarray | None = None,
    ) -> None:
        self.model = model
        self.scenario = scenario
        self.trajectory = circle() if trajectory is None else trajectory
        self.period = float(period)
        self.period_ns = int(round(self.period * 1e9))
        self.substeps = int(substeps)
        if initial_theta is None:
            # At rest at the start of the reference, under the real arm's kinematics.
            x0 = self.trajectory.sample(0.0)[0]
            initial_theta = inverse_kinematics(self.lengths(0.0), x0, "up")
        self.initial_theta = np.asarray(initial_theta, float)
        self.initial_dtheta = np.zeros(2) if initial_dtheta is None else np.asarray(initial_dtheta, float)
        self.reset()

    def lengths(self, t: float | np.ndarray) -> np.ndarray:
        """The real arm's link lengths at t (Scenario.plant_lengths)."""
        return self.scenario.plant_lengths(t, self.model.link_lengths)

    def reset(self) -> None:
        self.k = 0
        self.state = ArmState(0.0, self.initial_theta.copy(), self.initial_dtheta.copy())
        self._noise = self.scenario.noise()
        self._disturbance = self.scenario.disturbance()
        self._output: PlantOutput | None = None

    def time(self, k: int | np.ndarray) -> float | np.ndarray:
        """t_k from integer nanoseconds, exactly what a ROS stamp of step k gives (k: an int or an
        integer array)."""
        return (k * self.period_ns) / 1e9

    def output(self) -> PlantOutput:
        """Sensor readings at the current step (computed once per step)."""
        if self._output is None or self._output.k != self.k:
            t = self.time(self.k)
            if self.state.theta.shape == (2,):  # one arm (the simulator node): eq 3, compiled
                (l1, l2), (th1, th2) = self.lengths(t), self.state.theta
                x_true = np.array(forward_kinematics_kernel(l1, l2, th1, th2))
            else:
                x_true = forward_kinematics(self.lengths(t), self.state.theta)
            x_meas = x_true if self._noise is None else x_true + self._noise.sample(t, self.period)
            self._output = PlantOutput(self.k, t, self.state.theta.copy(), self.state.dtheta.copy(), x_true, x_meas)
        return self._output

    def advance(self, torque: ArrayLike) -> None:
        """Apply `torque` (held over one period) and step k -> k+1."""
        self.output()  # the sensors sample every step, so the noise sequence does not depend on callers
        self.state = rk4_step(self.model, self.state, torque, self.period, self.substeps, self._disturbance)
        self.state.t = self.time(self.k + 1)
        self.k += 1

    def hold(self) -> None:
        """Brakes on: step k -> k+1 with the joints where they are, at rest (a real arm's brakes
        hold it while no one commands it)."""
        self.output()  # the sensors sample every step, as in advance()
        self.state = ArmState(self.time(self.k + 1), self.state.theta.copy(), np.zeros_like(self.state.dtheta))
        self.k += 1

    def warm_up(self) -> None:
        """Load the compiled integrator now, not on the first step (numba loads a kernel's machine
        code on its first call; docs/performance.md says how long that takes), without changing the
        plant's state."""
        rk4_step(self.model, self.state.copy(), np.zeros(2), self.period, self.substeps, self._disturbance)

    def disturbance_at(self, t: float) -> np.ndarray:
        return np.zeros(2) if self._disturbance is None else np.asarray(self._disturbance(t), float)
