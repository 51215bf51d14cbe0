"""The paper's simulation cases (section 4.2), seeded and deterministic.

nominal  Table 1 plant, controllers with the estimated lengths l1 = 1.2, l2 = 1.3.
case 1   kinematic uncertainty l1 = 1.2 + 0.1 sin(2 pi t), l2 = 1.3 + 0.1 sin(2 pi t);
         reading "plant": the real arm's link lengths vary (its end-effector,
         and so the measured x, follows them; the dynamics keep Table 1), the
         controllers keep the fixed estimate; reading "estimate": the plant is
         Table 1 and the controllers' kinematic estimate varies.
case 2   external disturbance torque tau_d (eq 1): sinusoids and steps of a few
         N m (the copy of the paper at hand lacks Fig. 10), see `disturbance_torque`.
case 3   measurement noise on the end-effector position x: Simulink's
         band-limited white noise (power 4e-8; sample time 0.1 s, the block's
         default, as 4.2.3 leaves "other parameters at default values":
         N(0, P/Ts) samples, sigma = 0.63 mm, held for Ts), then a first-order
         discrete low-pass filter (50 Hz) run at the control rate. Joint
         encoders stay noise-free.

Cases 2 and 3 stand alone by default. `cumulative=True` reads them as each
built on the case before (4.2.3 adds the noise "based on the above
simulation"): case 2 adds its disturbance to case 1's kinematic uncertainty
(in the scenario's reading), case 3 its noise to that.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from .jit import FloatOrArray, njit
from .trajectory import LengthSignal
from .validation import require_choice, require_nonnegative, require_positive

CASES = ("nominal", "1", "2", "3")
READINGS = ("plant", "estimate")
DEFAULT_READING = "plant"


@dataclasses.dataclass(frozen=True)
class Scenario:
    case: str = "nominal"
    reading: str = DEFAULT_READING
    seed: int = 0
    lhat: tuple = (1.2, 1.3)  # the controllers' estimated lengths (paper 4.1)
    length_centre: tuple = (1.2, 1.3)  # case 1: l_i = centre_i + amplitude sin(2 pi f t) (paper 4.2.1)
    length_amplitude: float = 0.1  # case 1
    length_frequency: float = 1.0  # case 1 [Hz]
    noise_power: float = 4e-8  # case 3, Simulink "noise power" [m^2 s]
    # case 3 [s]: the Simulink block's default, as paper 4.2.3 says ("other parameters remain at
    # default values"); sigma = sqrt(noise_power / noise_sample_time) = 0.63 mm
    noise_sample_time: float = 0.1
    noise_filter_cutoff: float = 50.0  # case 3, low-pass cutoff [Hz]
    # cases 2, 3: each adds to the case before it (paper 4.2.3: "based on the above simulation"):
    # case 2 on case 1's kinematic uncertainty (in `reading`), case 3 on case 2's
    cumulative: bool = False

    def __post_init__(self):
        object.__setattr__(self, "case", str(self.case))
        require_choice("case", self.case, CASES)
        require_choice("reading", self.reading, READINGS)
        if not isinstance(self.length_centre, (tuple, list)) or len(self.length_centre) != 2:
            raise ValueError(f"length_centre must be two link lengths [m], got {self.length_centre!r}")
        object.__setattr__(
            self,
            "length_centre",
            tuple(require_positive(f"length_centre[{i}]", length) for i, length in enumerate(self.length_centre)),
        )
        require_nonnegative("length_amplitude", self.length_amplitude)
        require_positive("length_frequency", self.length_frequency)
        require_nonnegative("noise_power", self.noise_power)
        require_positive("noise_sample_time", self.noise_sample_time)
        require_positive("noise_filter_cutoff", self.noise_filter_cutoff)
        if not isinstance(self.cumulative, (bool, np.bool_)):
            raise ValueError(f"cumulative must be true or false, got {self.cumulative!r}")
        object.__setattr__(self, "cumulative", bool(self.cumulative))
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or self.seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {self.seed!r}")

    @property
    def kinematic_uncertainty(self) -> bool:
        """Case 1's varying link lengths act: case 1, or cases 2 and 3 when cumulative."""
        return self.case == "1" or (self.cumulative and self.case in ("2", "3"))

    @property
    def dynamic_uncertainty(self) -> bool:
        """Case 2's disturbance torque acts: case 2, or case 3 when cumulative."""
        return self.case == "2" or (self.cumulative and self.case == "3")

    def _varying_lengths(self, t) -> np.ndarray:
        w = self.length_amplitude * np.sin(2.0 * np.pi * self.length_frequency * np.asarray(t, float))
        l1, l2 = self.length_centre[0] + w, self.length_centre[1] + w
        return np.array((l1, l2)) if w.ndim == 0 else np.stack([l1, l2], axis=-1)

    def _varying_length_rows(self, t) -> np.ndarray:
        """(l1, l2, dl1, dl2, ddl1, ddl2) of the varying lengths at t: shape t.shape + (6,)."""
        t = np.asarray(t, float)
        w = 2.0 * np.pi * self.length_frequency
        rate = self.length_amplitude * w * np.cos(w * t)
        accel = -self.length_amplitude * w * w * np.sin(w * t)
        return np.concatenate([self._varying_lengths(t), np.stack([rate, rate, accel, accel], axis=-1)], axis=-1)

    def plant_lengths(self, t: FloatOrArray, nominal: ArrayLike) -> np.ndarray:
        """The real arm's link lengths at t, a time or an array of times (what the end-effector
        sensor sees): shape t.shape + (2,)."""
        if self.kinematic_uncertainty and self.reading == "plant":
            return self._varying_lengths(t)
        if np.ndim(t) == 0:
            return np.array(nominal, float)
        return np.broadcast_to(np.asarray(nominal, float), np.shape(t) + (2,)).copy()

    def estimated_lengths(self) -> LengthSignal | None:
        """None (controllers keep their constant lhat) or a callable t -> the estimate's rows
        (l1, l2, dl1/dt, dl2/dt, d2l1/dt2, d2l2/dt2), shape t.shape + (6,): the controller's
        own signal, so it knows its rates."""
        if self.kinematic_uncertainty and self.reading == "estimate":
            return self._varying_length_rows
        return None

    def disturbance(self) -> Callable[[FloatOrArray], np.ndarray] | None:
        """None or a callable t -> tau_d (case 2; case 3 when cumulative)."""
        return disturbance_torque if self.dynamic_uncertainty else None

    def noise(self) -> MeasurementNoise | None:
        if self.case != "3":
            return None
        return MeasurementNoise(self.noise_power, self.noise_sample_time, self.noise_filter_cutoff, self.seed)


def disturbance_torque(t: FloatOrArray) -> np.ndarray:
    """Case 2 tau_d [N m]: a slow and a fast sinusoid on each joint, plus steps
    at t = 3 s (joint 1, +2 N m), t = 7 s (joint 2, -1.5 N m) and their release
    at t = 13 s and t = 17 s, so the scoring window [10, 20] s sees a step too.
    t: a time or an array of times -> shape t.shape + (2,)."""
    t = np.asarray(t, float)
    d1 = 2.0 * np.sin(0.8 * np.pi * t) + 0.5 * np.sin(6.0 * np.pi * t)
    d2 = 1.0 * np.cos(0.6 * np.pi * t) + 0.3 * np.sin(8.0 * np.pi * t)
    d1 = d1 + np.where((3.0 <= t) & (t < 13.0), 2.0, 0.0)
    d2 = d2 + np.where((7.0 <= t) & (t < 17.0), -1.5, 0.0)
    return np.stack([d1, d2], axis=-1)


class MeasurementNoise:
    """Band-limited white noise + first-order low-pass, per task axis, seeded.

    `sample(k, dt)` must be called for consecutive steps k = 0, 1, 2, ...
    """

    def __init__(self, power: float, sample_time: float, cutoff_hz: float, seed: int, dims: int = 2) -> None:
        self.dims = int(dims)  # the task axes (2 on the paper's planar arm)
        self.std = math.sqrt(power / sample_time)
        self.sample_time = sample_time
        self.cutoff_hz = cutoff_hz
        self.rng = np.random.default_rng(seed)
        self._held = np.zeros(self.dims)
        self._hold_index = -1
        self._filtered = None

    def held(self, t: float) -> np.ndarray:
        """The band-limited white noise sample held at time t (drawn every sample_time)."""
        index = int(math.floor(t / self.sample_time + 1e-9))
        while self._hold_index < index:
            self._held = self.rng.normal(0.0, self.std, self.dims)
            self._hold_index += 1
        return self._held

    def sample(self, t: float, dt: float) -> np.ndarray:
        """Filtered noise to add to x at time t (one call per control step)."""
        self._filtered = lowpass_step(self._filtered, self.held(t), self.cutoff_hz, dt)
        return self._filtered.copy()

    def sequence(self, times: ArrayLike, dt: float) -> np.ndarray:
        """What `sample` returns at each of the control steps `times` (t_0 = 0, t_k = k dt), in one
        go: (len(times), dims). Same numbers, same stream: the held samples are drawn in order."""
        times = np.asarray(times, float)
        index = np.floor(times / self.sample_time + 1e-9).astype(np.int64)
        fresh = self.rng.normal(0.0, self.std, (int(index[-1]) + 1 - (self._hold_index + 1), self.dims))
        held = np.concatenate([self._held[None, :], fresh])[index - self._hold_index]
        self._hold_index = int(index[-1])
        self._held = held[-1].copy()
        out = lowpass_sequence(
            held,
            lowpass_alpha(self.cutoff_hz, dt),
            np.full(self.dims, np.nan) if self._filtered is None else self._filtered,
        )
        self._filtered = out[-1].copy()
        return out


def lowpass_alpha(cutoff_hz: float, dt: float) -> float:
    """The gain of the first-order discrete low-pass at cutoff_hz, run every dt."""
    return 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt)


def lowpass_step(previous: ArrayLike | None, u: ArrayLike, cutoff_hz: float, dt: float) -> np.ndarray:
    """One step of the first-order discrete low-pass y += alpha (u - y), started at alpha u."""
    prev = np.full(np.shape(u), np.nan) if previous is None else np.asarray(previous, float)
    return lowpass_sequence(np.asarray(u, float)[None, :], lowpass_alpha(cutoff_hz, dt), prev)[0]


@njit
def lowpass_sequence(u: np.ndarray, alpha: float, previous: np.ndarray) -> np.ndarray:
    """The low-pass over the rows of u (n, 2); previous: the filter state before, NaN if none."""
    y = np.empty_like(u)
    for k in range(u.shape[0]):
        for i in range(u.shape[1]):
            prev = previous[i] if k == 0 else y[k - 1, i]
            y[k, i] = alpha * u[k, i] if np.isnan(prev) else prev + alpha * (u[k, i] - prev)
    return y


def make_scenario(
    case: str | int = "nominal", reading: str = DEFAULT_READING, seed: int = 0, cumulative: bool = False, **overrides
) -> Scenario:
    """A Scenario of `case` (a number is taken as its name: 1 -> "1")."""
    return Scenario(case=str(case), reading=reading, seed=seed, cumulative=cumulative, **overrides)
