"""tde_core.references: derivatives against finite differences, boundary conditions, limits,
continuity, and the ValueErrors of bad inputs."""

import math

import numpy as np
import pytest

from tde_core import references as ref
from tde_core.trajectory import circle, reference_samples

H = 1e-5  # central-difference step (s)
PERIODIC = {
    "figure_eight": ref.figure_eight(centre=(1.0, 1.1), radius=0.5, omega=1.3),
    "line": ref.line((0.8, 0.6), (1.5, 1.4), omega=0.9),
    "hold": ref.hold((1.2, 0.7)),
}
LIMITS = (0.5, 2.0)  # max_speed m/s, max_accel m/s^2


def assert_derivatives_match(trajectory, times, rtol=1e-6, atol=1e-8):
    """dx_d and ddx_d against central differences of x_d and dx_d."""
    for t in times:
        _, dx, ddx = trajectory.sample(t)
        xp, dxp, _ = trajectory.sample(t + H)
        xm, dxm, _ = trajectory.sample(t - H)
        np.testing.assert_allclose(dx, (xp - xm) / (2 * H), rtol=rtol, atol=atol)
        np.testing.assert_allclose(ddx, (dxp - dxm) / (2 * H), rtol=rtol, atol=atol)


def dense_peaks(trajectory, t0, t1, n=200_001):
    """Peak |dx_d| and |ddx_d| over n samples of [t0, t1], any number of task axes."""
    _, dx, ddx = trajectory.sample(np.linspace(t0, t1, n))
    return np.max(np.linalg.norm(dx, axis=-1)), np.max(np.linalg.norm(ddx, axis=-1))


def assert_states_equal(a, b, atol):
    for u, v in zip(a, b):
        np.testing.assert_allclose(u, v, rtol=0, atol=atol)


# ---- periodic references ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", sorted(PERIODIC))
def test_periodic_derivatives_match_finite_differences(name):
    assert_derivatives_match(PERIODIC[name], np.linspace(0.0, 12.0, 37))


@pytest.mark.parametrize("name", ["figure_eight", "line"])
def test_periodic_repeats_after_its_period(name):
    trajectory = PERIODIC[name]
    assert trajectory.period == pytest.approx(2 * math.pi / trajectory.omega)
    t = np.linspace(0.0, 5.0, 11)
    assert_states_equal(trajectory.sample(t + trajectory.period), trajectory.sample(t), atol=1e-12)


def test_figure_eight_and_line_shapes():
    f = PERIODIC["figure_eight"]
    np.testing.assert_allclose(f.sample(0.0)[0], [1.0, 1.1])
    np.testing.assert_allclose(f.sample(f.period / 4)[0], [1.5, 1.1], atol=1e-15)
    np.testing.assert_allclose(f.sample(f.period / 2)[0], [1.0, 1.1], atol=1e-15)
    g = PERIODIC["line"]
    for t, x in ((0.0, (0.8, 0.6)), (g.period / 2, (1.5, 1.4))):
        np.testing.assert_allclose(g.sample(t)[0], x, atol=1e-15)
        np.testing.assert_allclose(g.sample(t)[1], [0.0, 0.0], atol=1e-15)


def test_hold_is_still_and_has_no_period():
    h = PERIODIC["hold"]
    assert h.period is None
    x, dx, ddx = h.sample(3.0)
    np.testing.assert_array_equal(x, [1.2, 0.7])
    assert not dx.any() and not ddx.any()


@pytest.mark.parametrize("name", sorted(PERIODIC))
def test_scalar_and_array_times(name):
    trajectory = PERIODIC[name]
    assert all(part.shape == (2,) for part in trajectory.sample(1.5))
    t = np.linspace(0.0, 3.0, 7)
    parts = trajectory.sample(t)
    assert all(part.shape == (7, 2) for part in parts)
    rows = reference_samples(trajectory, [1.5])
    np.testing.assert_array_equal(rows[0], np.concatenate(trajectory.sample(1.5)))


@pytest.mark.parametrize(
    "make, field",
    [
        (lambda: ref.figure_eight(radius=0.0), "radius"),
        (lambda: ref.figure_eight(omega=-1.0), "omega"),
        (lambda: ref.figure_eight(centre=(1.0, math.nan)), "centre"),
        (lambda: ref.line((1.0, 1.0), (1.0, 1.0)), "start and end must differ"),
        (lambda: ref.line((1.0, 1.0), (2.0,)), "end"),
        (lambda: ref.hold((1.0, math.inf)), "x must be finite"),
    ],
)
def test_invalid_periodic_rejected(make, field):
    with pytest.raises(ValueError, match=field):
        make()


# ---- minimum jerk ----------------------------------------------------------------------------------


def test_minimum_jerk_meets_its_boundary_conditions():
    x0, v0, a0 = np.array([1.0, 0.5]), np.array([0.3, -0.2]), np.array([-1.0, 0.4])
    x1, v1, a1 = np.array([1.4, 1.1]), np.array([-0.1, 0.2]), np.array([0.5, 0.0])
    m = ref.minimum_jerk(x0, v0, a0, x1, t0=2.0, duration=1.5, v1=v1, a1=a1)
    assert_states_equal(m.sample(2.0), (x0, v0, a0), atol=1e-12)
    assert_states_equal(m.sample(3.5), (x1, v1, a1), atol=1e-12)
    assert_states_equal(m.sample(3.5 - 1e-12), (x1, v1, a1), atol=1e-9)  # the polynomial reaches it
    assert_states_equal(m.sample(1.0), (x0, v0, a0), atol=0)  # before t0: the start state
    assert_states_equal(m.sample(9.0), (x1, v1, a1), atol=0)  # after the end: the end state
    assert_derivatives_match(m, np.linspace(2.01, 3.49, 15))


def test_rest_to_rest_peaks():
    d, T = 0.8, 2.0
    m = ref.minimum_jerk((1.0, 1.0), 0.0, 0.0, (1.0 + 0.6 * d, 1.0 + 0.8 * d), t0=0.5, duration=T)
    speed, accel = dense_peaks(m, 0.5, 2.5)
    assert speed == pytest.approx(1.875 * d / T, rel=1e-6)
    assert accel == pytest.approx(5.7735 * d / T**2, rel=1e-5)
    assert m.peaks() == pytest.approx((speed, accel), rel=1e-6)
    assert m.period is None


@pytest.mark.parametrize("d, max_speed, max_accel", [(0.5, 0.5, 2.0), (0.5, 2.0, 0.5), (0.01, 0.3, 10.0), (0.0, 1, 1)])
def test_minimum_jerk_duration_within_limits_and_tight(d, max_speed, max_accel):
    T = ref.minimum_jerk_duration(d, max_speed, max_accel)
    if d == 0.0:
        assert T == 0.0
        return
    speed, accel = ref.minimum_jerk((0.0, 0.0), 0.0, 0.0, (d, 0.0), 0.0, T).peaks()
    assert speed <= max_speed * (1 + 1e-9) and accel <= max_accel * (1 + 1e-9)
    assert max(speed / max_speed, accel / max_accel) == pytest.approx(1.0, rel=1e-9)


@pytest.mark.parametrize(
    "v0, a0",
    [((0.3, 0.2), (0.0, 0.0)), ((-0.4, 0.1), (1.0, -1.5)), ((0.0, 0.0), (1.9, 0.0)), ((0.45, 0.0), (0.0, 1.0))],
)
def test_plan_to_target_from_a_moving_start(v0, a0):
    x0, x1, t0 = np.array([1.0, 0.8]), np.array([1.3, 1.2]), 4.0
    m = ref.plan_to_target(x0, v0, a0, x1, t0, *LIMITS)
    speed, accel = dense_peaks(m, t0, m.end)
    assert speed <= LIMITS[0] * (1 + 1e-9) and accel <= LIMITS[1] * (1 + 1e-9)
    assert_states_equal(m.sample(t0), (x0, v0, a0), atol=1e-12)
    assert_states_equal(m.sample(m.end), (x1, (0.0, 0.0), (0.0, 0.0)), atol=0)
    assert_states_equal(m.sample(m.end - 1e-12), (x1, (0.0, 0.0), (0.0, 0.0)), atol=1e-9)


def test_plan_to_target_from_rest_is_the_rest_to_rest_segment():
    m = ref.plan_to_target((1.0, 1.0), 0.0, 0.0, (1.3, 1.4), 0.0, *LIMITS)
    assert m.duration == pytest.approx(ref.minimum_jerk_duration(0.5, *LIMITS), rel=1e-15)
    hold = ref.plan_to_target((1.0, 1.0), 0.0, 0.0, (1.0, 1.0), 2.0, *LIMITS)
    assert hold.duration == 0.0
    assert_states_equal(hold.sample(np.array([0.0, 2.0, 5.0])), (np.full((3, 2), 1.0), 0.0, 0.0), atol=0)


@pytest.mark.parametrize(
    "v0, a0, match",
    [((0.6, 0.0), (0.0, 0.0), "start speed"), ((0.0, 0.0), (0.0, 2.5), "start acceleration"),
     ((0.5, 0.0), (2.0, 0.0), "no minimum-jerk stop")],
)  # fmt: skip
def test_plan_to_target_rejects_what_the_limits_cannot_meet(v0, a0, match):
    with pytest.raises(ValueError, match=match):
        ref.plan_to_target((1.0, 1.0), v0, a0, (1.2, 1.0), 0.0, *LIMITS)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: ref.minimum_jerk((0, 0), 0, 0, (1, 0), 0.0, -1.0), "duration"),
        (lambda: ref.minimum_jerk((0, 0), 0, 0, (1, 0), 0.0, 0.0), "duration 0 needs"),
        (lambda: ref.minimum_jerk((0, 0), (1, 2, 3), 0, (1, 0), 0.0, 1.0), "v0 must have shape"),
        (lambda: ref.minimum_jerk_duration(-0.1, 1.0, 1.0), "distance"),
        (lambda: ref.minimum_jerk_duration(0.1, 0.0, 1.0), "max_speed"),
        (lambda: ref.plan_to_target((0, 0), 0, 0, (1, 0), 0.0, 1.0, math.nan), "max_accel"),
    ],
)
def test_invalid_minimum_jerk_rejected(make, match):
    with pytest.raises(ValueError, match=match):
        make()


# ---- quintic spline --------------------------------------------------------------------------------

TIMES = [0.0, 0.7, 1.5, 2.0, 3.2]
POINTS = [(1.0, 1.0), (1.3, 1.1), (1.2, 1.5), (0.9, 1.4), (0.8, 1.0)]


def knot_limits(spline, i, eps=1e-13):
    return spline.sample(spline.times[i] - eps), spline.sample(spline.times[i])


def test_spline_passes_through_its_knots_with_the_given_derivatives():
    rng = np.random.default_rng(3)
    v, a = rng.normal(size=(5, 2)), rng.normal(size=(5, 2))
    s = ref.quintic_spline(TIMES, POINTS, v, a)
    for i, t in enumerate(TIMES):
        assert_states_equal(s.sample(t), (POINTS[i], v[i], a[i]), atol=1e-12)
    for i in range(1, 4):  # C2: the left limit equals the knot's state
        assert_states_equal(*knot_limits(s, i), atol=1e-9)
    assert_derivatives_match(s, np.linspace(0.05, 3.15, 25), rtol=1e-6, atol=1e-7)


def test_spline_estimated_velocities_and_holds():
    s = ref.quintic_spline(TIMES, POINTS)
    t, p = np.array(TIMES), np.array(POINTS)
    np.testing.assert_allclose(s.velocities[0], 0.0)
    np.testing.assert_allclose(s.velocities[-1], 0.0)
    np.testing.assert_allclose(s.velocities[2], (p[3] - p[1]) / (t[3] - t[1]))
    np.testing.assert_array_equal(s.accelerations, 0.0)
    for i in range(1, 4):
        assert_states_equal(*knot_limits(s, i), atol=1e-9)
    assert_states_equal(s.sample(-1.0), (p[0], 0.0, 0.0), atol=0)
    assert_states_equal(s.sample(10.0), (p[-1], 0.0, 0.0), atol=0)
    assert s.period is None and s.end == 3.2


def test_spline_straight_line_at_constant_speed_is_exact_inside():
    s = ref.quintic_spline([0.0, 1.0, 2.0, 3.0], [(0.0, 1.0), (0.5, 1.0), (1.0, 1.0), (1.5, 1.0)])
    np.testing.assert_allclose(s.velocities[1:3], [(0.5, 0.0), (0.5, 0.0)])


def test_spline_single_point_holds_it():
    s = ref.quintic_spline([1.0], [(1.1, 0.9)])
    assert_states_equal(s.sample(np.array([0.0, 1.0, 4.0])), (np.tile([1.1, 0.9], (3, 1)), 0.0, 0.0), atol=0)


def test_spline_blends_from_the_current_reference():
    current = circle()
    t0 = 3.0
    state = current.sample(t0)
    s = ref.quintic_spline([4.0, 5.5], [(1.2, 1.3), (1.0, 1.5)], start=(t0, *state))
    assert_states_equal(s.sample(t0), state, atol=1e-12)
    assert_states_equal(s.sample(t0 + 1e-11), state, atol=1e-9)
    assert_states_equal(*knot_limits(s, 1), atol=1e-9)
    np.testing.assert_allclose(s.velocities[1], (np.array([1.0, 1.5]) - state[0]) / 2.5)
    switched = ref.quintic_spline([4.0], [(1.2, 1.3)], velocities=[(0.1, 0.0)], start=(t0, *state))
    np.testing.assert_allclose(switched.velocities, [state[1], (0.1, 0.0)])


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"times": [0.0, 1.0, 1.0], "points": POINTS[:3]}, r"strictly increasing: times\[2\]"),
        ({"times": [0.0, math.nan], "points": POINTS[:2]}, r"times must be finite: times\[1\]"),
        ({"times": [0.0, 1.0], "points": [(1.0, 1.0), (math.inf, 1.0)]}, r"points must be finite: points\[1\]"),
        ({"times": [0.0, 1.0], "points": POINTS[:3]}, "points has 3 rows but times has 2"),
        ({"times": [0.0, 1.0], "points": POINTS[:2], "velocities": [(0.0, 0.0)]}, "velocities has 1 rows"),
        ({"times": [0.0, 1.0], "points": POINTS[:2], "accelerations": [(0, 0, 0)] * 2}, "accelerations must be"),
        ({"times": [], "points": []}, "at least one point"),
        ({"times": [[0.0]], "points": POINTS[:1]}, "1-D"),
        ({"times": [1.0], "points": POINTS[:1], "start": (1.0, (0, 0), (0, 0), (0, 0))}, "must be before times"),
        ({"times": [1.0], "points": POINTS[:1], "start": (0.0, (0, 0))}, r"start must be \(t0, x0, v0, a0\)"),
        ({"times": [1.0], "points": POINTS[:1], "start": (0.0, (0, 0), (0, math.nan), 0)}, "start v0"),
    ],
)
def test_invalid_spline_rejected(kwargs, match):
    with pytest.raises(ValueError, match=match):
        ref.quintic_spline(**kwargs)


# ---- shifting and approaching ----------------------------------------------------------------------


def test_shifted_is_the_reference_started_later():
    c = circle()
    s = ref.Shifted(c, 2.5)
    assert s.period == c.period
    t = np.linspace(0.0, 10.0, 21)
    assert_states_equal(s.sample(t), c.sample(t - 2.5), atol=0)
    assert_states_equal(s.sample(4.0), c.sample(1.5), atol=0)


@pytest.mark.parametrize("reference", [circle(), PERIODIC["figure_eight"], ref.quintic_spline(TIMES, POINTS)])
def test_approach_is_continuous_and_then_the_shifted_reference(reference):
    x_start, duration = (1.4, 0.6), 1.7
    a = ref.approach(reference, x_start, duration)
    assert a.period is None
    assert_states_equal(a.sample(0.0), (x_start, 0.0, 0.0), atol=1e-12)
    assert_states_equal(a.sample(-1.0), (x_start, 0.0, 0.0), atol=0)
    assert_states_equal(a.sample(duration - 1e-11), reference.sample(0.0), atol=1e-9)
    assert_states_equal(a.sample(duration), reference.sample(0.0), atol=1e-12)
    t = np.linspace(duration, duration + 8.0, 17)
    assert_states_equal(a.sample(t), reference.sample(t - duration), atol=1e-12)
    mixed = np.linspace(-0.5, duration + 3.0, 13)  # both sides of the switch in one array
    for k, tk in enumerate(mixed):
        assert_states_equal([part[k] for part in a.sample(mixed)], a.sample(tk), atol=0)
    assert_derivatives_match(a, np.linspace(0.05, duration - 0.05, 9))


def test_approach_of_duration_zero_is_the_reference_itself():
    c = circle()
    assert ref.approach(c, (1.6, 1.0), 0.0) is c


def test_approach_duration():
    d, vmax, amax = 0.5, 0.4, 1.0
    assert ref.approach_duration(d, vmax, amax, 10.0) == 10.0
    assert ref.approach_duration(d, vmax, amax, 0.1) == ref.minimum_jerk_duration(d, vmax, amax)
    assert ref.approach_duration(0.0, vmax, amax, 0.0) == 0.0
    with pytest.raises(ValueError, match="approach_time_s"):
        ref.approach_duration(d, vmax, amax, -1.0)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: ref.approach(circle(), (1.0, 1.0), -1.0), "duration"),
        (lambda: ref.approach(object(), (1.0, 1.0), 1.0), "sample"),
        (lambda: ref.approach(circle(), (1.0, math.nan), 1.0), "x_start"),
        (lambda: ref.Shifted(circle(), math.inf), "t0"),
    ],
)
def test_invalid_approach_rejected(make, match):
    with pytest.raises(ValueError, match=match):
        make()


# ---- workspace -------------------------------------------------------------------------------------

LENGTHS = (1.2, 1.3)  # reachable radii [0.1, 2.5] m


@pytest.mark.parametrize("x", [(1.6, 1.0), (0.0, 0.21), (2.39, 0.0)])
def test_workspace_accepts_inside(x):
    assert ref.workspace_problem(x, LENGTHS, 0.1) is None


@pytest.mark.parametrize(
    "x, reachable", [((2.45, 0.0), True), ((0.0, 0.15), True), ((0.0, 0.0), False), ((3.0, 3.0), False)]
)
def test_workspace_rejects_outside_and_inside_the_inner_radius(x, reachable):
    """Within the margin of either bound, or beyond it."""
    problem = ref.workspace_problem(x, LENGTHS, 0.1)
    assert problem is not None
    assert f"{x[0]:.6g}, {x[1]:.6g}" in problem and "[0.2, 2.4] m" in problem and "margin = 0.1 m" in problem
    assert (ref.workspace_problem(x, LENGTHS, 0.0) is None) == reachable


@pytest.mark.parametrize(
    "args, match",
    [(((1, 1), (1.2, 0.0), 0.1), "lengths"), (((1, 1), LENGTHS, -0.1), "margin"),
     (((1, 1), LENGTHS, 1.3), "no reachable radius"), (((1, math.nan), LENGTHS, 0.1), "x must be finite")],
)  # fmt: skip
def test_workspace_invalid_inputs(args, match):
    with pytest.raises(ValueError, match=match):
        ref.workspace_problem(*args)


def test_trajectory_problem_checks_knots_and_between_them():
    assert ref.trajectory_problem(TIMES, POINTS, LENGTHS, 0.1) is None
    far = ref.trajectory_problem([0.0, 1.0], [(1.0, 1.0), (2.0, 2.0)], LENGTHS, 0.1)
    assert far.startswith("points[1]:")
    through_hole = ref.trajectory_problem([0.0, 1.0], [(1.0, 0.05), (-1.0, 0.05)], LENGTHS, 0.1)
    assert through_hole.startswith("the spline at t = 0.4") and "between times[0] and times[1]" in through_hole
