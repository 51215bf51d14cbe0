"""More reference trajectories, how to start one safely, and workspace checks.

Each reference has the `trajectory.Trajectory` interface: `sample(t) -> (x_d, dx_d, ddx_d)` (each of
shape (2,) for a scalar t, t.shape + (2,) for an array of times) and a `period` (s, or None).

Periodic paths, like the paper's circle (eq 45), with phase a = omega t and period 2 pi / omega:
- figure eight (lemniscate of Gerono): x_d = c + r [sin a, sin a cos a];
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
  speed 15/8 |d| / T and acceleration 10/sqrt(3) |d| / T^2, so `minimum_jerk_duration` is the shorter
  T meeting both limits. From a moving start `plan_to_target` lengthens T from that value (or from
  |v0| / max_accel, the least time any stop needs) by 1 % a step until the segment's exact peaks
  (at the real roots of d|v|^2/ds and d|a|^2/ds, and on a grid) are within both limits.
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


def _stack(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """(x, y) of one shape -> x.shape + (2,)."""
    return np.stack([x, y], axis=-1)


def _point(name: str, value: ArrayLike) -> tuple[float, float]:
    a = require_vector(name, value, 2)
    return float(a[0]), float(a[1])


@dataclasses.dataclass(frozen=True)
class FigureEight:
    """Lemniscate of Gerono: x_d = centre + radius [sin(omega t), sin(omega t) cos(omega t)]."""

    centre: tuple[float, float] = (1.0, 1.0)
    radius: float = 0.6
    omega: float = math.pi / 5.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", _point("centre", self.centre))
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
class Line:
    """Back and forth along a segment: x_d = start + (end - start) (1 - cos(omega t)) / 2."""

    start: tuple[float, float]
    end: tuple[float, float]
    omega: float = math.pi / 5.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _point("start", self.start))
        object.__setattr__(self, "end", _point("end", self.end))
        object.__setattr__(self, "omega", require_positive("omega", self.omega))
        if self.start == self.end:
            raise ValueError(f"line start and end must differ, got {list(self.start)} for both (hold(x) stays put)")

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    def sample(self, t: ArrayLike) -> Sample:
        """(x_d, dx_d, ddx_d) at t: (2,) each for a scalar t, t.shape + (2,) for an array."""
        w = self.omega
        a = w * np.asarray(t, float)[..., None]
        start, span = np.array(self.start), np.subtract(self.end, self.start)
        return start + span * (1.0 - np.cos(a)) / 2.0, span * w * np.sin(a) / 2.0, span * w * w * np.cos(a) / 2.0


@dataclasses.dataclass(frozen=True)
class Hold:
    """x_d = x constant, dx_d = ddx_d = 0."""

    x: tuple[float, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", _point("x", self.x))

    @property
    def period(self) -> None:
        return None

    def sample(self, t: ArrayLike) -> Sample:
        """(x, 0, 0) at t: (2,) each for a scalar t, t.shape + (2,) for an array."""
        shape = np.shape(t) + (2,)
        return np.broadcast_to(np.array(self.x), shape).copy(), np.zeros(shape), np.zeros(shape)


def figure_eight(centre: ArrayLike = (1.0, 1.0), radius: float = 0.6, omega: float = math.pi / 5.0) -> FigureEight:
    """A figure eight of half-width `radius` (m) about `centre`, period 2 pi / omega (10 s by default)."""
    return FigureEight(centre, radius, omega)


def line(start: ArrayLike, end: ArrayLike, omega: float = math.pi / 5.0) -> Line:
    """From `start` to `end` and back, period 2 pi / omega, at rest at both ends."""
    return Line(start, end, omega)


def hold(x: ArrayLike) -> Hold:
    """Stay at x."""
    return Hold(x)


# ---- quintic segments ----------------------------------------------------------------------------

_K = np.arange(6.0)


def _quintic_coefficients(x0, v0, a0, x1, v1, a1, T) -> np.ndarray:
    """(..., 6, 2) coefficients c_k of p(s) = sum c_k s^k, s in [0, 1] over a time T, with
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
    """(3, n, 2): position, velocity and acceleration of the quintics c (n, 6, 2) at s (n,)."""
    powers = (s[:, None] ** _K)[:, None, :]  # (n, 1, 6)
    x = powers @ c
    dx = (_K[1:] * powers[..., :5]) @ c[:, 1:] / T[:, None, None]
    ddx = (_K[2:] * _K[1:5] * powers[..., :4]) @ c[:, 2:] / (T * T)[:, None, None]
    return np.concatenate([x, dx, ddx], axis=1).transpose(1, 0, 2)


def _piecewise_sample(knots: np.ndarray, coeffs: np.ndarray, states: np.ndarray, t: ArrayLike) -> Sample:
    """Sample of quintics `coeffs` (n - 1, 6, 2) between `knots` (n,), holding the knot `states`
    (3, n, 2) before the first knot and from the last one on."""
    t = np.asarray(t, float)
    flat = t.ravel()
    i = np.searchsorted(knots, flat, side="right") - 1  # -1 before the first knot, at most n - 1
    out = states[:, np.maximum(i, 0)]
    inside = (i >= 0) & (i < len(knots) - 1)
    if inside.any():
        j = i[inside]
        T = knots[j + 1] - knots[j]
        out[:, inside] = _quintic_state(coeffs[j], (flat[inside] - knots[j]) / T, T)
    return tuple(part.reshape(t.shape + (2,)) for part in out)


def _peak_norm(fx: np.polynomial.Polynomial, fy: np.polynomial.Polynomial) -> float:
    """max over s in [0, 1] of |(fx(s), fy(s))|: at the real parts of the roots of d|f|^2/ds
    (clipped to [0, 1]) and on a grid, which also covers the ends."""
    f2 = (fx * fx + fy * fy).trim()
    s = np.linspace(0.0, 1.0, PEAK_GRID)
    if f2.degree() > 0:
        s = np.concatenate([s, np.clip(f2.deriv().roots().real, 0.0, 1.0)])
    return math.sqrt(max(float(np.max(f2(s))), 0.0))


def _segment_peaks(c: np.ndarray, T: float) -> tuple[float, float]:
    """(peak speed, peak acceleration) of the quintic c (6, 2) over a time T."""
    px, py = (np.polynomial.Polynomial(c[:, k]) for k in (0, 1))
    vx, vy = px.deriv(), py.deriv()
    return _peak_norm(vx, vy) / T, _peak_norm(vx.deriv(), vy.deriv()) / (T * T)


def _freeze(a: np.ndarray) -> np.ndarray:
    a = np.array(a, float)
    a.setflags(write=False)
    return a


@dataclasses.dataclass(frozen=True, eq=False)
class MinimumJerk:
    """The quintic from (x0, v0, a0) at t0 to (x1, v1, a1) at t0 + duration. Before t0 it reports
    (x0, v0, a0), from t0 + duration on (x1, v1, a1). duration 0 (a hold) needs equal states."""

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
        for name in ("x0", "v0", "a0", "x1", "v1", "a1"):
            object.__setattr__(self, name, _freeze(require_vector(name, getattr(self, name), 2)))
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
        object.__setattr__(self, "_coeffs", coeffs[None] if T > 0.0 else np.zeros((0, 6, 2)))
        object.__setattr__(self, "_states", np.stack([start, end], axis=1))

    @property
    def period(self) -> None:
        return None

    @property
    def end(self) -> float:
        """t0 + duration (s)."""
        return self.t0 + self.duration

    def sample(self, t: ArrayLike) -> Sample:
        """(x_d, dx_d, ddx_d) at t: (2,) each for a scalar t, t.shape + (2,) for an array."""
        return _piecewise_sample(self._knots, self._coeffs, self._states, t)

    def peaks(self) -> tuple[float, float]:
        """(peak speed m/s, peak acceleration m/s^2) over [t0, t0 + duration], exact to rounding."""
        if self.duration == 0.0:
            return float(np.hypot(*self.v0)), float(np.hypot(*self.a0))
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
    """The quintic from (x0, v0, a0) at t0 to (x1, v1, a1) at t0 + duration (a scalar v1 or a1
    applies to both axes; by default the segment ends at rest)."""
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
    """A minimum-jerk segment from (x0, v0, a0) at t0 to rest at x1 whose peak speed and
    acceleration are within the limits. From rest its duration is `minimum_jerk_duration` (0, a
    hold, when x0 = x1); from a moving start it is the first of D, D g, D g^2, ... whose exact peaks
    are within the limits (D = max(that, |v0| / max_accel, PLAN_MIN_DURATION_S), g = PLAN_GROWTH).
    ValueError when |v0| or |a0| already exceeds its limit, or when no duration up to
    PLAN_MAX_STRETCH times the first will do (a start acceleration that carries the speed past
    max_speed before it can be turned)."""
    x0, v0, a0, x1 = (require_vector(n, v, 2) for n, v in (("x0", x0), ("v0", v0), ("a0", a0), ("x1", x1)))
    t0 = require_finite("t0", t0)
    max_speed = require_positive("max_speed", max_speed)
    max_accel = require_positive("max_accel", max_accel)
    speed, accel = float(np.hypot(*v0)), float(np.hypot(*a0))
    if speed > max_speed:
        raise ValueError(f"the start speed |v0| = {speed:g} m/s exceeds max_speed = {max_speed:g} m/s")
    if accel > max_accel:
        raise ValueError(f"the start acceleration |a0| = {accel:g} m/s^2 exceeds max_accel = {max_accel:g} m/s^2")
    rest = minimum_jerk_duration(float(np.hypot(*(x1 - x0))), max_speed, max_accel)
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


def _require_rows(name: str, value: ArrayLike, n: int | None = None) -> np.ndarray:
    """An (n, 2) finite float array (n >= 1; n rows when n is given, to match the times)."""
    try:
        a = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a list of (x, y) pairs, got {value!r}") from None
    if a.size == 0:
        raise ValueError(f"{name} must hold at least one point, got none")
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"{name} must be a list of (x, y) pairs (shape (n, 2)), got shape {a.shape}")
    if n is not None and a.shape[0] != n:
        raise ValueError(f"{name} has {a.shape[0]} rows but times has {n} entries")
    bad = np.flatnonzero(~np.all(np.isfinite(a), axis=1))
    if bad.size:
        raise ValueError(f"{name} must be finite: {name}[{bad[0]}] = {a[bad[0]].tolist()}")
    return a


@dataclasses.dataclass(frozen=True, eq=False)
class QuinticSpline:
    """Quintic Hermite pieces through (times[i], points[i]) with velocities[i] and accelerations[i]
    there ((n, 2) each): C2. Before times[0] it reports the first knot's state, from times[-1] on the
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
        p, v, a = (_require_rows(name, getattr(self, name), n) for name in ("points", "velocities", "accelerations"))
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
        """(x_d, dx_d, ddx_d) at t: (2,) each for a scalar t, t.shape + (2,) for an array."""
        return _piecewise_sample(self.times, self._coeffs, self._states, t)


def estimated_velocities(times: ArrayLike, points: ArrayLike) -> np.ndarray:
    """(n, 2) knot velocities: zero at the first and the last knot, and the central difference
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
    """A C2 quintic spline through (times[i], points[i]); velocities default to
    `estimated_velocities`, accelerations to zero. `start = (t0, x0, v0, a0)`, t0 before times[0],
    prepends that state (the current reference's) as the first knot: the spline then leaves it
    continuous in position, velocity and acceleration (for estimated velocities the first given
    point's is then the central difference with x0)."""
    t = _require_times(times)
    p = _require_rows("points", points, len(t))
    v = None if velocities is None else _require_rows("velocities", velocities, len(t))
    a = np.zeros_like(p) if accelerations is None else _require_rows("accelerations", accelerations, len(t))
    if start is not None:
        try:
            t0, x0, v0, a0 = start
        except (TypeError, ValueError):
            raise ValueError(f"start must be (t0, x0, v0, a0), got {start!r}") from None
        t0 = require_finite("start time t0", t0)
        if not t0 < t[0]:
            raise ValueError(f"start time t0 = {t0:g} must be before times[0] = {t[0]:g}")
        x0, v0, a0 = (require_vector(f"start {n}", s, 2) for n, s in (("x0", x0), ("v0", v0), ("a0", a0)))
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


def _sample_at(reference: Trajectory, t: np.ndarray) -> Sample:
    """`reference` at t (any shape), through trajectory.reference_samples for an array."""
    if t.ndim == 0:
        return tuple(np.asarray(part, float) for part in reference.sample(float(t)))
    rows = reference_samples(reference, t)
    return tuple(rows[:, k : k + 2].reshape(t.shape + (2,)) for k in (0, 2, 4))


@dataclasses.dataclass(frozen=True, eq=False)
class Shifted:
    """`reference` started at t0: sample(t) = reference.sample(t - t0), same period."""

    reference: Trajectory
    t0: float

    def __post_init__(self) -> None:
        _require_reference(self.reference)
        object.__setattr__(self, "t0", require_finite("t0", self.t0))

    @property
    def period(self) -> float | None:
        return self.reference.period

    def sample(self, t: ArrayLike) -> Sample:
        """reference.sample(t - t0)."""
        return _sample_at(self.reference, np.asarray(t, float) - self.t0)


@dataclasses.dataclass(frozen=True, eq=False)
class Approach:
    """From x_start at t = 0 (moving at v_start; at rest by default), a minimum-jerk segment to the
    reference's state at its own t = 0, reached at t = duration (> 0); from then on the reference
    delayed by `duration`. period is None (the whole is not periodic; `reference.period` holds
    after `duration`)."""

    reference: Trajectory
    x_start: tuple[float, float]
    duration: float
    v_start: tuple[float, float] = (0.0, 0.0)
    _segment: MinimumJerk = dataclasses.field(init=False, repr=False)
    _shifted: Shifted = dataclasses.field(init=False, repr=False)

    def __post_init__(self) -> None:
        reference = _require_reference(self.reference)
        object.__setattr__(self, "x_start", _point("x_start", self.x_start))
        object.__setattr__(self, "v_start", _point("v_start", self.v_start))
        duration = require_positive("duration", self.duration)
        object.__setattr__(self, "duration", duration)
        x, dx, ddx = (
            require_vector(f"reference {n}(0)", v, 2) for n, v in zip(("x_d", "dx_d", "ddx_d"), reference.sample(0.0))
        )
        segment = MinimumJerk(np.array(self.x_start), np.array(self.v_start), np.zeros(2), x, dx, ddx, 0.0, duration)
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
        """(x_d, dx_d, ddx_d) at t: (2,) each for a scalar t, t.shape + (2,) for an array."""
        t = np.asarray(t, float)
        before = t < self.duration
        if np.all(before):
            return self._segment.sample(t)
        if not np.any(before):
            return self._shifted.sample(t)
        before = before[..., None]
        return tuple(np.where(before, a, b) for a, b in zip(self._segment.sample(t), self._shifted.sample(t)))


def approach(reference: Trajectory, x_start: ArrayLike, duration: float, v_start: ArrayLike = (0.0, 0.0)) -> Trajectory:
    """`reference` reached from x_start (moving at v_start, at rest by default, at t = 0) over
    `duration` s (see Approach); duration 0 returns `reference` itself, the same object (a run that
    starts on x_d(0))."""
    duration = require_nonnegative("duration", duration)
    if duration == 0.0:
        return _require_reference(reference)
    return Approach(reference, _point("x_start", x_start), duration, _point("v_start", v_start))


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


def _outside(x: np.ndarray, phrase: str) -> str:
    return f"x = [{x[0]:.6g}, {x[1]:.6g}] m, |x| = {math.hypot(x[0], x[1]):.6g} m, is outside the {phrase}"


def workspace_problem(x: ArrayLike, lengths: ArrayLike, margin: float) -> str | None:
    """None when |l1 - l2| + margin <= |x| <= l1 + l2 - margin, else what is wrong. ValueError for
    bad inputs, or a margin that leaves no radius."""
    found = first_outside(require_vector("x", x, 2), lengths, margin)
    return None if found is None else found[1]


def first_outside(points: ArrayLike, lengths: ArrayLike, margin: float) -> tuple[int, str] | None:
    """The first of `points` (rows (x, y)) not within |l1 - l2| + margin <= |x| <= l1 + l2 - margin,
    as (its index, what is wrong), or None; one numpy pass, for a path sampled densely."""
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
    the annulus between knots); None when there is none."""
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


@dataclasses.dataclass(frozen=True)
class Circle3D:
    """x_d = centre + radius (cos(omega t) u + sin(omega t) v), in the plane normal to `normal`."""

    centre: tuple[float, float, float]
    normal: tuple[float, float, float]
    radius: float
    omega: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "centre", tuple(require_vector("centre", self.centre, 3).tolist()))
        n = require_vector("normal", self.normal, 3)
        if not np.linalg.norm(n) > 1e-9:
            raise ValueError(f"normal must be a non-zero vector, got {n.tolist()}")
        object.__setattr__(self, "normal", tuple((n / np.linalg.norm(n)).tolist()))
        require_positive("radius", self.radius)
        require_positive("omega", self.omega)

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    @property
    def basis(self) -> tuple[np.ndarray, np.ndarray]:
        """(u, v): orthonormal, in the circle's plane, u x v = normal."""
        n = np.array(self.normal)
        axis = np.eye(3)[int(np.argmin(np.abs(n)))]
        u = axis - (axis @ n) * n
        u /= np.linalg.norm(u)
        return u, np.cross(n, u)

    def rows(self, times: ArrayLike) -> np.ndarray:
        """(times.size, 9) rows (x_d, dx_d, ddx_d) at `times` (flattened)."""
        a = self.omega * np.ravel(np.asarray(times, float))[:, None]
        u, v = self.basis
        r, w = self.radius, self.omega
        c, s = np.cos(a), np.sin(a)
        x = np.asarray(self.centre) + r * (c * u + s * v)
        dx = r * w * (-s * u + c * v)
        return np.concatenate([x, dx, -(w * w) * (x - np.asarray(self.centre))], axis=-1)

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
