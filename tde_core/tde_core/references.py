"""More reference trajectories, how to start one safely, and workspace checks.

Each reference has the `trajectory.Trajectory` interface: `sample(t) -> (x_d, dx_d, ddx_d)` (each of
shape (m,) for a scalar t, t.shape + (m,) for an array of times) and a `period` (s, or None), and
`rows(times)`, those numbers as rows for `trajectory.reference_samples`. m, the task size, is 2
(x, y: the planar arm) or 3 (x, y, z: an arm in space), taken from the inputs (a point, the
spline's columns, the reference an approach joins); the inputs of one reference share it, and a
size outside TASK_SIZES, or two sizes in one call, is a ValueError naming the input. The figure
eight of the plane and the workspace checks (the planar 2-link arm's annulus) take m = 2 only.

Periodic paths, like the paper's circle (eq 45), with phase a = omega t and period 2 pi / omega:
- figure eight (lemniscate of Gerono): x_d = c + r [sin a, sin a cos a]; in space
  (`figure_eight_3d`) x_d = c + r (sin a u + sin a cos a v), in the basis of the circle below;
- line, back and forth: x_d = start + (end - start) (1 - cos a) / 2, at rest at both ends;
- hold: x_d constant, zero velocity and acceleration (period None);
- circle in space (an arm with a 3-D task): x_d = c + r (cos a u + sin a v), with u, v an
  orthonormal basis of the plane normal to n (u: x, y or z, whichever is least along n,
  projected on the plane); `circle_3d` builds one from its centre or from the point where it
  starts.

Point to point, with p(s), s = (t - t_a) / T, the quintic (degree 5) Hermite polynomial that meets
position, velocity and acceleration at both ends of [t_a, t_a + T]; outside its span a segment
reports its boundary state unchanged (give zero end velocity and acceleration to end at rest):
- minimum jerk: one quintic; from rest to rest it is x0 + d (10 s^3 - 15 s^4 + 6 s^5), whose peaks are
  speed 15/8 |d| / T and acceleration 10/sqrt(3) |d| / T^2 (on 2 axes or 3: the path is straight),
  so `minimum_jerk_duration` is the shorter T meeting both limits. From a moving start
  `plan_to_target` lengthens T from that value (or from |v0| / max_accel, the least time any stop
  needs) by 1 % a step until the segment's exact peaks (at the real roots of d|v|^2/ds and
  d|a|^2/ds, |v|^2 the sum of the axes' squared velocity polynomials, and on a grid) are within
  both limits.
- quintic spline: one quintic per interval through time-stamped points, continuous in position,
  velocity and acceleration (C2) because neighbours share each knot's three values. Velocities not
  given are zero at the ends (start and end at rest) and v_i = (p_{i+1} - p_{i-1}) / (t_{i+1} - t_{i-1})
  inside (central difference of the neighbouring chords: exact for a straight line at constant
  speed, local, no overshoot from a global solve); accelerations not given are zero.
  `start=(t0, x0, v0, a0)` blends from the current reference: it becomes the first knot.

Starting: `approach` moves the arm from where it is, at rest, to the reference's state at its own
t = 0 by a minimum-jerk segment over `duration`, then follows the reference delayed by `duration`
(`Shifted`). Workspace: with link lengths l1, l2 a point x is reachable when
|l1 - l2| <= |x| <= l1 + l2; `workspace_problem` asks for `margin` inside both bounds.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import ArrayLike

from .jit import FloatOrArray
from .signals import sample_on_grid
from .trajectory import Sample, Trajectory, circle, reference_samples
from .validation import (
    require_choice,
    require_finite,
    require_int,
    require_nonnegative,
    require_positive,
    require_vector,
)

MJ_PEAK_SPEED = 15.0 / 8.0  # rest-to-rest minimum jerk: peak speed = 1.875 d / T (at s = 1/2)
MJ_PEAK_ACCEL = 10.0 / math.sqrt(3.0)  # and peak acceleration = 5.7735 d / T^2 (at s = (3 -+ sqrt 3) / 6)
PLAN_GROWTH = 1.01  # plan_to_target lengthens its duration by this factor a step
PLAN_MAX_STRETCH = 1e3  # ... up to this multiple of its first duration, then gives up
PLAN_MIN_DURATION_S = 1e-3  # one control step at 1 kHz: the shortest plan from a moving start
PEAK_GRID = 257  # grid points of [0, 1] added to the critical points when finding a segment's peaks
DENSE_SAMPLES_PER_SEGMENT = 64  # trajectory_problem's samples of each spline interval
TASK_SIZES = (2, 3)  # a reference's task axes: (x, y) for the planar arm, (x, y, z) for one in space


def _stack(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(x, y) of one shape -> x.shape + (2,)."""
    return np.stack([x, y], axis=-1)


def _shape(name: str, value: ArrayLike) -> tuple[int, ...]:
    try:
        return np.shape(np.array(value, dtype=float))
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a list of 2 or 3 real numbers, got {value!r}") from None


def _task_vectors(
    named: list[tuple[str, ArrayLike]], size: int | None = None, source: str | None = None
) -> list[np.ndarray]:
    """The values of `named`, (name, value) pairs, as finite float vectors of one task size m:
    `size` (that of `source`) when given, else the size of the first value that is not a scalar,
    which must be in TASK_SIZES (m = 2 when all are scalars; a scalar is that number on every
    axis). A ValueError names the first value of another size, never a broadcast error."""
    valid = "valid sizes are 2 or 3: (x, y) or (x, y, z)"
    if size is None:
        for name, value in named:
            shape = _shape(name, value)
            if shape != ():
                if len(shape) != 1 or shape[0] not in TASK_SIZES:
                    raise ValueError(f"{name} must be a vector of 2 or 3 entries ({valid}), got shape {shape}")
                size, source = shape[0], name
                break
        else:
            size = TASK_SIZES[0]
    out = []
    for name, value in named:
        shape = _shape(name, value)
        if shape not in ((), (size,)):
            like = f" like {source}" if source else ""
            raise ValueError(f"{name} must have shape ({size},){like} ({valid}), got shape {shape}")
        out.append(require_vector(name, value, size))
    return out


def _point(name: str, value: ArrayLike, size: int | None = None, source: str | None = None) -> tuple[float, ...]:
    return tuple(float(v) for v in _task_vectors([(name, value)], size, source)[0])


def _norm(v: np.ndarray) -> float:
    """|v| of a 2- or 3-vector: np.hypot for 2, whose rounding the planar runs' digests pin (a sum
    of squares may round otherwise), math.hypot for 3."""
    return float(np.hypot(*v)) if len(v) == 2 else math.hypot(*v)


class _Rows:
    """`rows(times)`: (times.size, 3 m) rows (x_d, dx_d, ddx_d) of `sample` at the flattened times,
    the numbers trajectory.reference_samples would build from `sample` for m = 2, and for m = 3
    too (its fallback without `rows` takes m = 2)."""

    def rows(self, times: ArrayLike) -> np.ndarray:
        parts = self.sample(np.ravel(np.asarray(times, float)))
        return np.concatenate([np.asarray(part, float) for part in parts], axis=-1)


@dataclasses.dataclass(frozen=True)
class FigureEight(_Rows):
    """Lemniscate of Gerono in the plane: x_d = centre + radius [sin(omega t), sin(omega t) cos(omega t)]
    (in space: FigureEight3D)."""

    centre: tuple[float, float] = (1.0, 1.0)
    radius: float = 0.6
    omega: float = math.pi / 5.0

    def __post_init__(self) -> None:
        c = require_vector("centre", self.centre, 2)
        object.__setattr__(self, "centre", (float(c[0]), float(c[1])))
        object.__setattr__(self, "radius", require_positive("radius", self.radius))
        object.__setattr__(self, "omega", require_positive("omega", self.omega))

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    def sample(self, t: ArrayLike) -> Sample:
        """(x_d, dx_d, ddx_d) at t: (2,) each for a scalar t, t.shape + (2,) for an array."""
        r, w = self.radius, self.omega
        a = w * np.asarray(t, float)
        s, c = np.sin(a), np.cos(a)
        return (
            _stack(self.centre[0] + r * s, self.centre[1] + r * s * c),
            _stack(r * w * c, r * w * (c * c - s * s)),
            _stack(-r * w * w * s, -4.0 * r * w * w * s * c),
        )


@dataclasses.dataclass(frozen=True)
class Line(_Rows):
    """Back and forth along a segment: x_d = start + (end - start) (1 - cos(omega t)) / 2, start
    and end of one size m."""

    start: tuple[float, ...]
    end: tuple[float, ...]
    omega: float = math.pi / 5.0

    def __post_init__(self) -> None:
        start, end = _task_vectors([("start", self.start), ("end", self.end)])
        object.__setattr__(self, "start", tuple(float(v) for v in start))
        object.__setattr__(self, "end", tuple(float(v) for v in end))
        object.__setattr__(self, "omega", require_positive("omega", self.omega))
        if self.start == self.end:
            raise ValueError(f"line start and end must differ, got {list(self.start)} for both (hold(x) stays put)")

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    def sample(self, t: ArrayLike) -> Sample:
        """(x_d, dx_d, ddx_d) at t: (m,) each for a scalar t, t.shape + (m,) for an array."""
        w = self.omega
        a = w * np.asarray(t, float)[..., None]
        start, span = np.array(self.start), np.subtract(self.end, self.start)
        return start + span * (1.0 - np.cos(a)) / 2.0, span * w * np.sin(a) / 2.0, span * w * w * np.cos(a) / 2.0


@dataclasses.dataclass(frozen=True)
class Hold(_Rows):
    """x_d = x constant (m = 2 or 3 entries), dx_d = ddx_d = 0."""

    x: tuple[float, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", _point("x", self.x))

    @property
    def period(self) -> None:
        return None

    def sample(self, t: ArrayLike) -> Sample:
        """(x, 0, 0) at t: (m,) each for a scalar t, t.shape + (m,) for an array."""
        shape = np.shape(t) + (len(self.x),)
        return np.broadcast_to(np.array(self.x), shape).copy(), np.zeros(shape), np.zeros(shape)


def figure_eight(centre: ArrayLike = (1.0, 1.0), radius: float = 0.6, omega: float = math.pi / 5.0) -> FigureEight:
    """A figure eight of half-width `radius` (m) about `centre`, period 2 pi / omega (10 s by default)."""
    return FigureEight(centre, radius, omega)


def line(start: ArrayLike, end: ArrayLike, omega: float = math.pi / 5.0) -> Line:
    """From `start` to `end` (both (x, y) or both (x, y, z)) and back, period 2 pi / omega, at rest
    at both ends."""
    return Line(start, end, omega)


def hold(x: ArrayLike) -> Hold:
    """Stay at x, (x, y) or (x, y, z)."""
    return Hold(x)


# ---- quintic segments ----------------------------------------------------------------------------

_K = np.arange(6.0)


def _quintic_coefficients(x0, v0, a0, x1, v1, a1, T) -> np.ndarray:
    """(..., 6, m) coefficients c_k of p(s) = sum c_k s^k, s in [0, 1] over a time T, with
    (p, p'/T, p''/T^2) = (x0, v0, a0) at s = 0 and (x1, v1, a1) at s = 1."""
    T = np.asarray(T, float)[..., None]
    d, V0, V1, A0, A1 = x1 - x0, v0 * T, v1 * T, a0 * T * T, a1 * T * T
    return np.stack(
        [
            x0,
            V0,
            A0 / 2.0,
            10.0 * d - 6.0 * V0 - 4.0 * V1 - 1.5 * A0 + 0.5 * A1,
            -15.0 * d + 8.0 * V0 + 7.0 * V1 + 1.5 * A0 - A1,
            6.0 * d - 3.0 * V0 - 3.0 * V1 - 0.5 * A0 + 0.5 * A1,
        ],
        axis=-2,
    )


def _quintic_state(c: np.ndarray, s: np.ndarray, T: np.ndarray) -> np.ndarray:
    """(3, n, m): position, velocity and acceleration of the quintics c (n, 6, m) at s (n,)."""
    powers = (s[:, None] ** _K)[:, None, :]  # (n, 1, 6)
    x = powers @ c
    dx = (_K[1:] * powers[..., :5]) @ c[:, 1:] / T[:, None, None]
    ddx = (_K[2:] * _K[1:5] * powers[..., :4]) @ c[:, 2:] / (T * T)[:, None, None]
    return np.concatenate([x, dx, ddx], axis=1).transpose(1, 0, 2)


def _piecewise_sample(knots: np.ndarray, coeffs: np.ndarray, states: np.ndarray, t: ArrayLike) -> Sample:
    """Sample of quintics `coeffs` (n - 1, 6, m) between `knots` (n,), holding the knot `states`
    (3, n, m) before the first knot and from the last one on."""
    t = np.asarray(t, float)
    flat = t.ravel()
    i = np.searchsorted(knots, flat, side="right") - 1  # -1 before the first knot, at most n - 1
    out = states[:, np.maximum(i, 0)]
    inside = (i >= 0) & (i < len(knots) - 1)
    if inside.any():
        j = i[inside]
        T = knots[j + 1] - knots[j]
        out[:, inside] = _quintic_state(coeffs[j], (flat[inside] - knots[j]) / T, T)
    return tuple(part.reshape(t.shape + states.shape[-1:]) for part in out)


def _peak_norm(*f: np.polynomial.Polynomial) -> float:
    """max over s in [0, 1] of |(f_1(s), ..., f_m(s))|: at the real parts of the roots of d|f|^2/ds,
    |f|^2 = f_1^2 + ... + f_m^2 (summed in that order), clipped to [0, 1], and on a grid, which
    also covers the ends."""
    f2 = f[0] * f[0]
    for g in f[1:]:
        f2 = f2 + g * g
    f2 = f2.trim()
    s = np.linspace(0.0, 1.0, PEAK_GRID)
    if f2.degree() > 0:
        s = np.concatenate([s, np.clip(f2.deriv().roots().real, 0.0, 1.0)])
    return math.sqrt(max(float(np.max(f2(s))), 0.0))


def _segment_peaks(c: np.ndarray, T: float) -> tuple[float, float]:
    """(peak speed, peak acceleration) of the quintic c (6, m) over a time T."""
    v = [np.polynomial.Polynomial(c[:, k]).deriv() for k in range(c.shape[1])]
    return _peak_norm(*v) / T, _peak_norm(*(f.deriv() for f in v)) / (T * T)


def _freeze(a: np.ndarray) -> np.ndarray:
    a = np.array(a, float)
    a.setflags(write=False)
    return a


@dataclasses.dataclass(frozen=True, eq=False)
class MinimumJerk(_Rows):
    """The quintic from (x0, v0, a0) at t0 to (x1, v1, a1) at t0 + duration, on m = 2 or 3 axes
    (x0's size; a scalar velocity or acceleration is that value on every axis). Before t0 it
    reports (x0, v0, a0), from t0 + duration on (x1, v1, a1). duration 0 (a hold) needs equal
    states."""

    x0: np.ndarray
    v0: np.ndarray
    a0: np.ndarray
    x1: np.ndarray
    v1: np.ndarray
    a1: np.ndarray
    t0: float
    duration: float
    _knots: np.ndarray = dataclasses.field(init=False, repr=False)
    _coeffs: np.ndarray = dataclasses.field(init=False, repr=False)
    _states: np.ndarray = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        names = ("x0", "v0", "a0", "x1", "v1", "a1")
        for name, value in zip(names, _task_vectors([(n, getattr(self, n)) for n in names])):
            object.__setattr__(self, name, _freeze(value))
        t0 = require_finite("t0", self.t0)
        T = require_nonnegative("duration", self.duration)
        object.__setattr__(self, "t0", t0)
        object.__setattr__(self, "duration", T)
        start, end = np.stack([self.x0, self.v0, self.a0]), np.stack([self.x1, self.v1, self.a1])
        if T == 0.0 and not np.array_equal(start, end):
            raise ValueError(
                "a minimum-jerk segment of duration 0 needs (x1, v1, a1) equal to (x0, v0, a0), got "
                f"{start.tolist()} and {end.tolist()}"
            )
        coeffs = _quintic_coefficients(self.x0, self.v0, self.a0, self.x1, self.v1, self.a1, T)
        object.__setattr__(self, "_knots", np.array([t0, t0 + T]))
        object.__setattr__(self, "_coeffs", coeffs[None] if T > 0.0 else np.zeros((0, 6, len(self.x0))))
        object.__setattr__(self, "_states", np.stack([start, end], axis=1))

    @property
    def period(self) -> None:
        return None

    @property
    def end(self) -> float:
        """t0 + duration (s)."""
        return self.t0 + self.duration

    def sample(self, t: ArrayLike) -> Sample:
        """(x_d, dx_d, ddx_d) at t: (m,) each for a scalar t, t.shape + (m,) for an array."""
        return _piecewise_sample(self._knots, self._coeffs, self._states, t)

    def peaks(self) -> tuple[float, float]:
        """(peak speed m/s, peak acceleration m/s^2) over [t0, t0 + duration], exact to rounding."""
        if self.duration == 0.0:
            return _norm(self.v0), _norm(self.a0)
        return _segment_peaks(self._coeffs[0], self.duration)


def minimum_jerk(
    x0: ArrayLike,
    v0: ArrayLike,
    a0: ArrayLike,
    x1: ArrayLike,
    t0: float,
    duration: float,
    v1: ArrayLike = 0.0,
    a1: ArrayLike = 0.0,
) -> MinimumJerk:
    """The quintic from (x0, v0, a0) at t0 to (x1, v1, a1) at t0 + duration, all of one size, 2 or
    3 (a scalar v0, a0, v1 or a1 applies to every axis; by default the segment ends at rest)."""
    return MinimumJerk(x0, v0, a0, x1, v1, a1, t0, duration)


def minimum_jerk_duration(distance: float, max_speed: float, max_accel: float) -> float:
    """The shortest rest-to-rest minimum-jerk duration over `distance` (m) with peak speed at most
    `max_speed` (m/s) and peak acceleration at most `max_accel` (m/s^2):
    max(1.875 d / max_speed, sqrt(5.7735 d / max_accel)); 0 for distance 0."""
    d = require_nonnegative("distance", distance)
    v = require_positive("max_speed", max_speed)
    a = require_positive("max_accel", max_accel)
    return max(MJ_PEAK_SPEED * d / v, math.sqrt(MJ_PEAK_ACCEL * d / a))


def plan_to_target(
    x0: ArrayLike, v0: ArrayLike, a0: ArrayLike, x1: ArrayLike, t0: float, max_speed: float, max_accel: float
) -> MinimumJerk:
    """A minimum-jerk segment from (x0, v0, a0) at t0 to rest at x1, on x0's 2 or 3 axes, whose
    peak speed and acceleration are within the limits. From rest its duration is
    `minimum_jerk_duration` (0, a hold, when x0 = x1); from a moving start it is the first of D,
    D g, D g^2, ... whose exact peaks are within the limits (D = max(that, |v0| / max_accel,
    PLAN_MIN_DURATION_S), g = PLAN_GROWTH). ValueError when |v0| or |a0| already exceeds its
    limit, or when no duration up to PLAN_MAX_STRETCH times the first will do (a start
    acceleration that carries the speed past max_speed before it can be turned)."""
    x0, v0, a0, x1 = _task_vectors([("x0", x0), ("v0", v0), ("a0", a0), ("x1", x1)])
    t0 = require_finite("t0", t0)
    max_speed = require_positive("max_speed", max_speed)
    max_accel = require_positive("max_accel", max_accel)
    speed, accel = _norm(v0), _norm(a0)
    if speed > max_speed:
        raise ValueError(f"the start speed |v0| = {speed:g} m/s exceeds max_speed = {max_speed:g} m/s")
    if accel > max_accel:
        raise ValueError(f"the start acceleration |a0| = {accel:g} m/s^2 exceeds max_accel = {max_accel:g} m/s^2")
    rest = minimum_jerk_duration(_norm(x1 - x0), max_speed, max_accel)
    if speed == 0.0 and accel == 0.0:
        return minimum_jerk(x0, v0, a0, x1, t0, rest)
    first = max(rest, speed / max_accel, PLAN_MIN_DURATION_S)
    steps = math.ceil(math.log(PLAN_MAX_STRETCH) / math.log(PLAN_GROWTH))
    for k in range(steps + 1):
        segment = minimum_jerk(x0, v0, a0, x1, t0, first * PLAN_GROWTH**k)
        peak_speed, peak_accel = segment.peaks()
        if peak_speed <= max_speed and peak_accel <= max_accel:
            return segment
    raise ValueError(
        f"no minimum-jerk stop from v0 = {v0.tolist()} m/s, a0 = {a0.tolist()} m/s^2 to x1 = {x1.tolist()} "
        f"within max_speed = {max_speed:g} m/s and max_accel = {max_accel:g} m/s^2 (tried durations "
        f"{first:g} to {first * PLAN_GROWTH**steps:g} s)"
    )


# ---- quintic spline ------------------------------------------------------------------------------


def _require_times(times: ArrayLike) -> np.ndarray:
    try:
        a = np.array(times, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"times must be a list of real numbers, got {times!r}") from None
    if a.ndim != 1:
        raise ValueError(f"times must be a 1-D list of times, got shape {a.shape}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"times must be finite: times[{bad[0]}] = {a[bad[0]]}")
    back = np.flatnonzero(np.diff(a) <= 0.0)
    if back.size:
        k = int(back[0]) + 1
        raise ValueError(
            f"times must be strictly increasing: times[{k}] = {a[k]:g} is not after times[{k - 1}] = {a[k - 1]:g}"
        )
    return a


def _require_rows(name: str, value: ArrayLike, n: int | None = None, size: int | None = None) -> np.ndarray:
    """An (n, m) finite float array (n >= 1; n rows when n is given, to match the times; m columns,
    `size` when given, to match the points, else 2 or 3)."""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a list of (x, y) or (x, y, z) rows, got {value!r}") from None
    if a.size == 0:
        raise ValueError(f"{name} must hold at least one point, got none")
    if a.ndim != 2 or a.shape[1] not in TASK_SIZES:
        raise ValueError(
            f"{name} must be a list of (x, y) or (x, y, z) rows (shape (n, 2) or (n, 3): valid sizes are 2 "
            f"or 3), got shape {a.shape}"
        )
    if size is not None and a.shape[1] != size:
        raise ValueError(
            f"{name} must be rows of {size} entries like points (valid sizes are 2 or 3), got shape {a.shape}"
        )
    if n is not None and a.shape[0] != n:
        raise ValueError(f"{name} has {a.shape[0]} rows but times has {n} entries")
    bad = np.flatnonzero(~np.all(np.isfinite(a), axis=1))
    if bad.size:
        raise ValueError(f"{name} must be finite: {name}[{bad[0]}] = {a[bad[0]].tolist()}")
    return a


@dataclasses.dataclass(frozen=True, eq=False)
class QuinticSpline(_Rows):
    """Quintic Hermite pieces through (times[i], points[i]) with velocities[i] and accelerations[i]
    there ((n, m) each, m = 2 or 3): C2. Before times[0] it reports the first knot's state, from times[-1] on the
    last one's (at rest for the estimated velocities and the default accelerations)."""

    times: np.ndarray
    points: np.ndarray
    velocities: np.ndarray
    accelerations: np.ndarray
    _coeffs: np.ndarray = dataclasses.field(init=False, repr=False)
    _states: np.ndarray = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        times = _require_times(self.times)
        n = len(times)
        p = _require_rows("points", self.points, n)
        v, a = (_require_rows(name, getattr(self, name), n, p.shape[1]) for name in ("velocities", "accelerations"))
        for name, value in (("times", times), ("points", p), ("velocities", v), ("accelerations", a)):
            object.__setattr__(self, name, _freeze(value))
        coeffs = _quintic_coefficients(p[:-1], v[:-1], a[:-1], p[1:], v[1:], a[1:], np.diff(times))
        object.__setattr__(self, "_coeffs", coeffs)
        object.__setattr__(self, "_states", np.stack([p, v, a]))

    @property
    def period(self) -> None:
        return None

    @property
    def end(self) -> float:
        """The last knot's time (s)."""
        return float(self.times[-1])

    def sample(self, t: ArrayLike) -> Sample:
        """(x_d, dx_d, ddx_d) at t: (m,) each for a scalar t, t.shape + (m,) for an array."""
        return _piecewise_sample(self.times, self._coeffs, self._states, t)


def estimated_velocities(times: ArrayLike, points: ArrayLike) -> np.ndarray:
    """(n, m) knot velocities of the points (n, m): zero at the first and the last knot, and the central difference
    (p[i+1] - p[i-1]) / (t[i+1] - t[i-1]) of the neighbouring chords inside."""
    t = _require_times(times)
    p = _require_rows("points", points, len(t))
    v = np.zeros_like(p)
    if len(t) > 2:
        v[1:-1] = (p[2:] - p[:-2]) / (t[2:] - t[:-2])[:, None]
    return v


def quintic_spline(
    times: ArrayLike,
    points: ArrayLike,
    velocities: ArrayLike | None = None,
    accelerations: ArrayLike | None = None,
    start: tuple[float, ArrayLike, ArrayLike, ArrayLike] | None = None,
) -> QuinticSpline:
    """A C2 quintic spline through (times[i], points[i]), points of 2 or 3 columns (velocities,
    accelerations and start of that size); velocities default to
    `estimated_velocities`, accelerations to zero. `start = (t0, x0, v0, a0)`, t0 before times[0],
    prepends that state (the current reference's) as the first knot: the spline then leaves it
    continuous in position, velocity and acceleration (for estimated velocities the first given
    point's is then the central difference with x0)."""
    t = _require_times(times)
    p = _require_rows("points", points, len(t))
    m = p.shape[1]
    v = None if velocities is None else _require_rows("velocities", velocities, len(t), m)
    a = np.zeros_like(p) if accelerations is None else _require_rows("accelerations", accelerations, len(t), m)
    if start is not None:
        try:
            t0, x0, v0, a0 = start
        except (TypeError, ValueError):
            raise ValueError(f"start must be (t0, x0, v0, a0), got {start!r}") from None
        t0 = require_finite("start time t0", t0)
        if not t0 < t[0]:
            raise ValueError(f"start time t0 = {t0:g} must be before times[0] = {t[0]:g}")
        x0, v0, a0 = _task_vectors([(f"start {n}", s) for n, s in (("x0", x0), ("v0", v0), ("a0", a0))], m, "points")
        t, p, a = np.r_[t0, t], np.vstack([x0, p]), np.vstack([a0, a])
        v = None if v is None else np.vstack([v0, v])
    if v is None:
        v = estimated_velocities(t, p)
        if start is not None:
            v[0] = v0
    return QuinticSpline(t, p, v, a)


# ---- starting and shifting -----------------------------------------------------------------------


def _require_reference(reference: Trajectory) -> Trajectory:
    if not callable(getattr(reference, "sample", None)):
        raise ValueError(f"reference must have a sample(t) method, got {reference!r}")
    return reference


def _reference_start(reference: Trajectory) -> list[np.ndarray]:
    """[x_d, dx_d, ddx_d] of `reference` at its t = 0, finite vectors of its task size, 2 or 3
    (x_d's)."""
    x, dx, ddx = reference.sample(0.0)
    (x,) = _task_vectors([("reference x_d(0)", x)])
    named = [("reference dx_d(0)", dx), ("reference ddx_d(0)", ddx)]
    return [x, *_task_vectors(named, len(x), "reference x_d(0)")]


def _pack(parts: Sample) -> np.ndarray:
    return np.concatenate([np.asarray(part, float) for part in parts], axis=-1)


def _sample_at(reference: Trajectory, t: np.ndarray, m: int) -> Sample:
    """`reference`, of m task axes, at t (any shape): through trajectory.reference_samples for an
    array (whose fallback, for a reference without `rows`, takes m = 2; for m = 3 the same
    sampling on 9 columns)."""
    if t.ndim == 0:
        return tuple(np.asarray(part, float) for part in reference.sample(float(t)))
    if m == 2 or getattr(reference, "rows", None) is not None:
        rows = reference_samples(reference, t)
    else:
        rows = sample_on_grid(reference.sample, np.ravel(t), 3 * m, _pack)
    return tuple(rows[:, k : k + m].reshape(t.shape + (m,)) for k in (0, m, 2 * m))


@dataclasses.dataclass(frozen=True, eq=False)
class Shifted(_Rows):
    """`reference` started at t0: sample(t) = reference.sample(t - t0), same period and task size
    (read from reference.sample(0.0))."""

    reference: Trajectory
    t0: float
    _size: int = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        reference = _require_reference(self.reference)
        object.__setattr__(self, "t0", require_finite("t0", self.t0))
        object.__setattr__(self, "_size", len(_reference_start(reference)[0]))

    @property
    def period(self) -> float | None:
        return self.reference.period

    def sample(self, t: ArrayLike) -> Sample:
        """reference.sample(t - t0)."""
        return _sample_at(self.reference, np.asarray(t, float) - self.t0, self._size)


@dataclasses.dataclass(frozen=True, eq=False)
class Approach(_Rows):
    """From x_start at t = 0 (moving at v_start; at rest by default, v_start None), a minimum-jerk
    segment to the reference's state at its own t = 0, reached at t = duration (> 0); from then on
    the reference delayed by `duration`. x_start and v_start have the reference's task size (2 or
    3). period is None (the whole is not periodic; `reference.period` holds after `duration`)."""

    reference: Trajectory
    x_start: tuple[float, ...]
    duration: float
    v_start: tuple[float, ...] | None = None
    _segment: MinimumJerk = dataclasses.field(init=False, repr=False)
    _shifted: Shifted = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        reference = _require_reference(self.reference)
        x, dx, ddx = _reference_start(reference)
        m, source = len(x), "the reference's x_d(0)"
        object.__setattr__(self, "x_start", _point("x_start", self.x_start, m, source))
        v_start = np.zeros(m) if self.v_start is None else self.v_start
        object.__setattr__(self, "v_start", _point("v_start", v_start, m, source))
        duration = require_positive("duration", self.duration)
        object.__setattr__(self, "duration", duration)
        segment = MinimumJerk(np.array(self.x_start), np.array(self.v_start), np.zeros(m), x, dx, ddx, 0.0, duration)
        object.__setattr__(self, "_segment", segment)
        object.__setattr__(self, "_shifted", Shifted(reference, duration))

    @property
    def period(self) -> None:
        return None

    @property
    def segment(self) -> MinimumJerk:
        """The minimum-jerk part, over [0, duration]."""
        return self._segment

    def sample(self, t: ArrayLike) -> Sample:
        """(x_d, dx_d, ddx_d) at t: (m,) each for a scalar t, t.shape + (m,) for an array."""
        t = np.asarray(t, float)
        before = t < self.duration
        if np.all(before):
            return self._segment.sample(t)
        if not np.any(before):
            return self._shifted.sample(t)
        before = before[..., None]
        return tuple(np.where(before, a, b) for a, b in zip(self._segment.sample(t), self._shifted.sample(t)))


def approach(
    reference: Trajectory, x_start: ArrayLike, duration: float, v_start: ArrayLike | None = None
) -> Trajectory:
    """`reference` reached from x_start (moving at v_start, at rest by default, at t = 0) over
    `duration` s (see Approach; both of the reference's task size); duration 0 returns `reference`
    itself, the same object (a run that starts on x_d(0))."""
    duration = require_nonnegative("duration", duration)
    if duration == 0.0:
        return _require_reference(reference)
    return Approach(reference, x_start, duration, v_start)


def approach_duration(distance: float, max_speed: float, max_accel: float, approach_time_s: float) -> float:
    """max(approach_time_s, minimum_jerk_duration(distance, max_speed, max_accel)): the rest-to-rest
    bound; the reference's own velocity at t = 0 is not counted in it."""
    return max(
        require_nonnegative("approach_time_s", approach_time_s), minimum_jerk_duration(distance, max_speed, max_accel)
    )


# ---- workspace -----------------------------------------------------------------------------------


def _annulus(lengths: ArrayLike, margin: float) -> tuple[float, float, str]:
    """(inner, outer) reachable radii with the margin, and a phrase naming them."""
    l1, l2 = require_vector("lengths", lengths, 2, positive=True)
    margin = require_nonnegative("margin", margin)
    inner, outer = abs(l1 - l2) + margin, l1 + l2 - margin
    if inner > outer:
        raise ValueError(
            f"margin = {margin:g} m leaves no reachable radius: |l1 - l2| + margin = {inner:g} m > "
            f"l1 + l2 - margin = {outer:g} m"
        )
    phrase = (
        f"reachable radii [|l1 - l2| + margin, l1 + l2 - margin] = [{inner:.6g}, {outer:.6g}] m "
        f"(l1 = {l1:g} m, l2 = {l2:g} m, margin = {margin:g} m)"
    )
    return inner, outer, phrase


def _require_planar(name: str, value: ArrayLike) -> None:
    """ValueError unless `value` is a scalar or has 2 entries last, (x, y): the annulus is the
    planar arm's."""
    shape = _shape(name, value)
    if shape and shape[-1] != 2:
        raise ValueError(f"the 2-link workspace check takes 2-D points (x, y): {name} has shape {shape}")


def _outside(x: np.ndarray, phrase: str) -> str:
    return f"x = [{x[0]:.6g}, {x[1]:.6g}] m, |x| = {math.hypot(x[0], x[1]):.6g} m, is outside the {phrase}"


def workspace_problem(x: ArrayLike, lengths: ArrayLike, margin: float) -> str | None:
    """None when |l1 - l2| + margin <= |x| <= l1 + l2 - margin, else what is wrong. ValueError for
    bad inputs (a point not 2-D among them), or a margin that leaves no radius."""
    _require_planar("x", x)
    found = first_outside(require_vector("x", x, 2), lengths, margin)
    return None if found is None else found[1]


def first_outside(points: ArrayLike, lengths: ArrayLike, margin: float) -> tuple[int, str] | None:
    """The first of `points` (rows (x, y)) not within |l1 - l2| + margin <= |x| <= l1 + l2 - margin,
    as (its index, what is wrong), or None; one numpy pass, for a path sampled densely. ValueError
    for points of another size than 2."""
    _require_planar("points", points)
    x = np.asarray(points, float).reshape(-1, 2)
    inner, outer, phrase = _annulus(lengths, margin)
    r = np.hypot(x[:, 0], x[:, 1])
    bad = np.flatnonzero(~((r >= inner) & (r <= outer)))
    return None if bad.size == 0 else (int(bad[0]), _outside(x[int(bad[0])], phrase))


def trajectory_problem(
    times: ArrayLike,
    points: ArrayLike,
    lengths: ArrayLike,
    margin: float,
    velocities: ArrayLike | None = None,
    accelerations: ArrayLike | None = None,
    samples_per_segment: int = DENSE_SAMPLES_PER_SEGMENT,
) -> str | None:
    """The first workspace problem of the points, then of quintic_spline(times, points,
    velocities, accelerations) sampled `samples_per_segment` times an interval (a spline can leave
    the annulus between knots); None when there is none. The points are (x, y): ValueError for
    (x, y, z) ones."""
    spline = quintic_spline(times, points, velocities, accelerations)
    found = first_outside(spline.points, lengths, margin)
    if found is not None:
        return f"points[{found[0]}]: {found[1]}"
    m = require_int("samples_per_segment", samples_per_segment, 1, 100_000)
    t = spline.times
    s = np.arange(1, m + 1) / (m + 1)
    dense = (t[:-1, None] + np.diff(t)[:, None] * s).ravel()
    found = first_outside(spline.sample(dense)[0], lengths, margin)
    if found is None:
        return None
    k, i = found[0], found[0] // m
    return f"the spline at t = {dense[k]:.6g} s (between times[{i}] and times[{i + 1}]): {found[1]}"


# ---- by name ---------------------------------------------------------------------------------------


def _plane_basis(normal: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """(u, v): orthonormal, in the plane normal to the unit vector `normal`, u x v = normal; u is
    the axis (x, y or z) least along the normal, projected on the plane."""
    n = np.array(normal)
    axis = np.eye(3)[int(np.argmin(np.abs(n)))]
    u = axis - (axis @ n) * n
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _unit_normal(normal: ArrayLike) -> tuple[float, float, float]:
    n = require_vector("normal", normal, 3)
    if not np.linalg.norm(n) > 1e-9:
        raise ValueError(f"normal must be a non-zero vector, got {n.tolist()}")
    return tuple((n / np.linalg.norm(n)).tolist())


@dataclasses.dataclass(frozen=True)
class _PathInPlane:
    """A periodic path in the plane through `centre` normal to `normal` (unit after checks), of
    size `radius` at angular rate `omega`; its basis (u, v) of the plane (_plane_basis) is made
    once: a controller samples the path at every period."""

    centre: tuple[float, float, float]
    normal: tuple[float, float, float]
    radius: float
    omega: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", tuple(require_vector("centre", self.centre, 3).tolist()))
        object.__setattr__(self, "normal", _unit_normal(self.normal))
        object.__setattr__(self, "radius", require_positive("radius", self.radius))
        object.__setattr__(self, "omega", require_positive("omega", self.omega))
        object.__setattr__(self, "_basis", tuple(_freeze(a) for a in _plane_basis(self.normal)))
        object.__setattr__(self, "_centre", _freeze(self.centre))
        u, v = self._basis
        object.__setattr__(self, "_uv", tuple((float(u[i]), float(v[i])) for i in range(3)))  # per axis

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    @property
    def basis(self) -> tuple[np.ndarray, np.ndarray]:
        """(u, v): orthonormal, in the path's plane, u x v = normal (see _plane_basis)."""
        return self._basis


def circle_axis_kernel(
    centre: float, u: float, v: float, r: float, w: float, c: FloatOrArray, s: FloatOrArray
) -> tuple:
    """One world axis of Circle3D at cos(omega t) = c, sin(omega t) = s: (x_d, dx_d, ddx_d) for
    the axis's components centre, u, v of the centre and the basis. Plain arithmetic, so the
    numbers are the same whether c and s are floats (one time) or arrays (a time grid)."""
    x = centre + r * (c * u + s * v)
    return x, r * w * (-s * u + c * v), -(w * w) * (x - centre)


@dataclasses.dataclass(frozen=True)
class Circle3D(_PathInPlane):
    """x_d = centre + radius (cos(omega t) u + sin(omega t) v), in the plane normal to `normal`."""

    def rows(self, times: ArrayLike) -> np.ndarray:
        """(times.size, 9) rows (x_d, dx_d, ddx_d) at `times` (flattened). One time (a controller's
        period) takes floats through circle_axis_kernel, a grid takes its arrays."""
        times = np.ravel(np.asarray(times, float))
        a = self.omega * times
        c, s = np.cos(a), np.sin(a)
        one = times.size == 1
        if one:
            c, s = float(c[0]), float(s[0])
        r, w = self.radius, self.omega
        axes = [circle_axis_kernel(self.centre[i], *self._uv[i], r, w, c, s) for i in range(3)]
        columns = [axes[i][d] for d in range(3) for i in range(3)]  # x_d, then dx_d, then ddx_d
        return np.array([columns]) if one else np.stack(columns, axis=-1)

    def sample(self, t: ArrayLike) -> Sample:
        t = np.asarray(t, float)
        rows = self.rows(t).reshape(t.shape + (9,))
        return rows[..., :3], rows[..., 3:6], rows[..., 6:]


def circle_3d(
    centre: ArrayLike | None = None,
    normal: ArrayLike = (0.0, 0.0, 1.0),
    radius: float = 0.15,
    period: float = 10.0,
    start: ArrayLike | None = None,
) -> Circle3D:
    """A circle in space by its centre, or by `start`, the point it passes at t = 0 (then the
    centre is start - radius u)."""
    if (centre is None) == (start is None):
        raise ValueError("give the circle's centre or its start point, not both")
    period = require_positive("period", period)
    probe = Circle3D((0.0, 0.0, 0.0), tuple(np.asarray(normal, float)), radius, 2.0 * math.pi / period)
    if start is not None:
        centre = require_vector("start", start, 3) - radius * probe.basis[0]
    return dataclasses.replace(probe, centre=tuple(np.asarray(centre, float)))


@dataclasses.dataclass(frozen=True)
class FigureEight3D(_Rows, _PathInPlane):
    """The lemniscate of Gerono in space: x_d = centre + radius (sin a u + sin a cos a v), a =
    omega t, in the plane through `centre` normal to `normal`, (u, v) Circle3D's basis of it."""

    def sample(self, t: ArrayLike) -> Sample:
        """(x_d, dx_d, ddx_d) at t: (3,) each for a scalar t, t.shape + (3,) for an array."""
        r, w = self.radius, self.omega
        a = w * np.asarray(t, float)[..., None]
        s, c = np.sin(a), np.cos(a)
        u, v = self._basis
        return (
            self._centre + r * (s * u + s * c * v),
            r * w * (c * u + (c * c - s * s) * v),
            -r * w * w * (s * u + 4.0 * s * c * v),
        )


def figure_eight_3d(
    centre: ArrayLike, radius: float = 0.15, omega: float = math.pi / 5.0, normal: ArrayLike = (0.0, 0.0, 1.0)
) -> FigureEight3D:
    """A figure eight of half-width `radius` (m) about `centre`, in the plane normal to `normal`,
    period 2 pi / omega (10 s by default); at t = 0 at the centre, moving along u."""
    return FigureEight3D(centre, normal, radius, omega)


REFERENCES = ("circle", "figure_eight", "line", "hold", "topic")  # the controller's `reference`


def reference_of(kind: str, centre: ArrayLike, radius: float, omega: float) -> Trajectory | None:
    """The reference `kind` through the circle's parameters (centre, radius, rate): the circle of
    eq 45, a figure eight about the centre, a line through it along x from centre + (radius, 0),
    where the circle starts; None for hold and topic (the pose at activation, held)."""
    if require_choice("reference", kind, REFERENCES) in ("hold", "topic"):
        return None
    path = circle(centre, radius, omega)  # validates the three
    if kind == "figure_eight":
        return figure_eight(path.centre, path.radius, path.omega)
    if kind == "line":
        cx, cy = path.centre
        return line((cx + path.radius, cy), (cx - path.radius, cy), path.omega)
    return path
