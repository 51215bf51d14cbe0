"""tde_core.references on m = 3 task axes (x, y, z): end states, exact peaks, limits, continuity,
the approach's join; the size errors; and the 2-D references' numbers, bit for bit those of the
2-D-only code."""

import functools
import hashlib

import numpy as np
import pytest
from test_references import assert_derivatives_match, dense_peaks

from tde_core import references as ref
from tde_core.trajectory import circle, reference_samples

DENSE = 400_001  # samples for the exact peaks' check of a 3-D segment

# ---- 2-D: bit-identical to the 2-D-only code -------------------------------------------------------

T_GRID = np.linspace(-0.7, 9.3, 101)  # before, inside and after every segment below
V2 = [(0.2502, 0.7944), (0.5514, -0.5496), (-0.3997, 0.7471), (-0.9895, 0.6425), (0.5941, -0.0641)]
SPLINE_TIMES = [0.0, 0.9, 1.7, 2.6, 4.1]
SPLINE_POINTS = [(1.0, 1.0), (1.31, 1.07), (1.22, 1.53), (0.93, 1.41), (0.78, 1.02)]


def _minimum_jerk_2d():
    return ref.minimum_jerk(V2[0], V2[1], V2[2], V2[3], t0=0.4, duration=2.3, v1=V2[4], a1=(0.3, -0.7))


def _spline_2d():
    return ref.quintic_spline(SPLINE_TIMES, SPLINE_POINTS, np.multiply(V2, 0.3), np.multiply(V2[::-1], 0.2))


def _parts(trajectory, t=T_GRID):
    """Everything a 2-D reference reports: sample at an array and at a scalar time, and its rows."""
    return [*trajectory.sample(t), *trajectory.sample(float(t[37])), reference_samples(trajectory, t)]


@functools.cache
def two_d_outputs():
    """name -> the arrays of one 2-D case (sampled states, peaks, durations, knot velocities)."""
    mj = _minimum_jerk_2d()
    still = ref.minimum_jerk(V2[0], V2[1], V2[2], V2[0], t0=1.0, duration=0.0, v1=V2[1], a1=V2[2])
    plans = [
        ref.plan_to_target((1.0, 0.8), v0, a0, (1.3, 1.2), 4.0, 0.5, 2.0)
        for v0, a0 in (((0.3, 0.2), (0.0, 0.0)), ((-0.4, 0.1), (1.0, -1.5)), ((0.0, 0.0), (1.9, 0.0)))
    ]
    rest = ref.plan_to_target((1.0, 1.0), 0.0, 0.0, (1.3, 1.4), 0.0, 0.5, 2.0)
    spline, estimated = _spline_2d(), ref.quintic_spline(SPLINE_TIMES, SPLINE_POINTS)
    state = circle().sample(3.0)
    blended = ref.quintic_spline([4.0, 5.5, 6.1], [(1.2, 1.3), (1.0, 1.5), (0.9, 1.2)], start=(3.0, *state))
    figure = ref.figure_eight((1.0, 1.1), 0.5, 1.3)
    out = {
        "hold": _parts(ref.hold(V2[0])),
        "line": _parts(ref.line(V2[0], V2[3], 0.9)),
        "figure_eight": _parts(figure),
        "minimum_jerk": [*_parts(mj), np.array(mj.peaks())],
        "minimum_jerk_still": [*_parts(still), np.array(still.peaks())],
        "plan_to_target": [np.array([p.duration, *p.peaks()]) for p in plans + [rest]]
        + [part for p in plans for part in _parts(p, T_GRID + 4.0)],
        "spline": [*_parts(spline), spline.velocities],
        "spline_estimated": [
            *_parts(estimated),
            estimated.velocities,
            ref.estimated_velocities(SPLINE_TIMES, SPLINE_POINTS),
        ],
        "spline_blended": [*_parts(blended, T_GRID + 3.0), blended.velocities],
        "shifted": [*_parts(ref.Shifted(circle(), 2.5)), *_parts(ref.Shifted(ref.Shifted(spline, 0.3), -1.1))],
    }
    for name, reference in (("circle", circle()), ("figure_eight", figure), ("spline", spline)):
        resting = ref.approach(reference, (1.4, 0.6), 1.7)
        moving = ref.approach(reference, (1.4, 0.6), 2.1, v_start=(0.2, -0.3))
        out[f"approach_{name}"] = [*_parts(resting), *_parts(moving), np.array(resting.segment.peaks())]
        out[f"approach_{name}"] += [np.array(moving.segment.peaks())]
    return out


def digest(arrays):
    return hashlib.sha256(b"".join(np.ascontiguousarray(a, "<f8").tobytes() for a in arrays)).hexdigest()[:16]


# sha256 (first 16 hex digits) of each case of two_d_outputs, made by the 2-D-only references
# (x86-64 Linux, the pinned numpy): the references of 2 or 3 axes give the 2-D ones the same
# numbers, bit for bit.
DIGESTS_BEFORE = {
    "approach_circle": "d5b5837d936703d0",
    "approach_figure_eight": "fa4fe2073ea19106",
    "approach_spline": "ad11b07b84857a2d",
    "figure_eight": "a35fc8428d0d54e2",
    "hold": "b51947dd85caa564",
    "line": "a154be2029ad2f9c",
    "minimum_jerk": "7ae744f43dae6199",
    "minimum_jerk_still": "88b28c073e450f0b",
    "plan_to_target": "d847081fc36b329f",
    "shifted": "2ca305bf9812fca0",
    "spline": "4c4a0d1fbeb9b169",
    "spline_blended": "502bc8d8f23a1585",
    "spline_estimated": "c40b907bb577b8c1",
}


def test_the_2d_cases_are_the_recorded_ones():
    assert sorted(two_d_outputs()) == sorted(DIGESTS_BEFORE)


@pytest.mark.parametrize("name", sorted(DIGESTS_BEFORE))
def test_2d_references_are_bit_identical_to_the_2d_only_code(name):
    assert digest(two_d_outputs()[name]) == DIGESTS_BEFORE[name]


def test_2d_values_recorded_from_the_2d_only_code():
    """A few of those numbers written out (repr of the 2-D-only code's results)."""
    assert _minimum_jerk_2d().peaks() == (1.4622247593153375, 2.698335460457987)
    plan = ref.plan_to_target((1.0, 0.8), (-0.4, 0.1), (1.0, -1.5), (1.3, 1.2), 4.0, 0.5, 2.0)
    assert plan.duration == 2.603793909968265
    moving = ref.approach(circle(), (1.4, 0.6), 2.1, v_start=(0.2, -0.3))
    assert moving.segment.peaks() == (0.4361633265103798, 0.7907409217042641)
    assert ref.Approach(circle(), (1.4, 0.6), 1.7).v_start == (0.0, 0.0)
    assert ref.trajectory_problem([0.0, 1.0], [(1.0, 0.05), (-1.0, 0.05)], (1.2, 1.3), 0.1) == (
        "the spline at t = 0.461538 s (between times[0] and times[1]): x = [0.143663, 0.05] m, |x| = 0.152115 m, "
        "is outside the reachable radii [|l1 - l2| + margin, l1 + l2 - margin] = [0.2, 2.4] m "
        "(l1 = 1.2 m, l2 = 1.3 m, margin = 0.1 m)"
    )


# ---- 3-D ---------------------------------------------------------------------------------------------

LIMITS = (0.5, 2.0)  # max_speed m/s, max_accel m/s^2
X0, X1 = np.array([0.4, -0.1, 0.6]), np.array([0.55, 0.12, 0.48])


def assert_states_equal(a, b, atol):
    for u, v in zip(a, b):
        np.testing.assert_allclose(u, v, rtol=0, atol=atol)


def random_states(seed):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1.0, 1.0, 3) * scale for scale in (1.0, 0.4, 1.5, 1.0, 0.4, 1.5)]


def spline_3d():
    times = [0.0, 0.8, 1.9, 2.5, 3.6]
    points = [(0.4, -0.1, 0.6), (0.5, 0.05, 0.62), (0.45, 0.2, 0.5), (0.3, 0.1, 0.45), (0.35, -0.05, 0.55)]
    return ref.quintic_spline(times, points)


REFERENCES_3D = {
    "hold": ref.hold(X0),
    "line": ref.line(X0, X1, 0.9),
    "minimum_jerk": ref.minimum_jerk(*random_states(1)[:4], t0=0.5, duration=1.8, v1=random_states(1)[4]),
    "spline": spline_3d(),
    "circle_3d": ref.circle_3d(centre=X0, normal=(0.2, -0.3, 1.0), radius=0.12, period=6.0),
    "figure_eight_3d": ref.figure_eight_3d(X0, 0.12, 1.1, normal=(1.0, 0.5, 0.2)),
    "shifted": ref.Shifted(spline_3d(), 0.7),
    "approach": ref.approach(ref.figure_eight_3d(X1, 0.1, 1.0), X0, 1.5, v_start=(0.1, 0.0, -0.2)),
}


@pytest.mark.parametrize("name", sorted(REFERENCES_3D))
def test_3d_sample_shapes_rows_and_derivatives(name):
    trajectory = REFERENCES_3D[name]
    assert all(part.shape == (3,) for part in trajectory.sample(1.3))
    t = np.linspace(-0.5, 7.0, 20).reshape(4, 5)
    parts = trajectory.sample(t)
    assert all(part.shape == (4, 5, 3) for part in parts)
    for k in (0, 7, 19):
        assert_states_equal([part.reshape(20, 3)[k] for part in parts], trajectory.sample(t.ravel()[k]), atol=1e-15)
    rows = reference_samples(trajectory, t)
    assert rows.shape == (20, 9)
    np.testing.assert_array_equal(rows, np.concatenate([part.reshape(20, 3) for part in parts], axis=-1))
    inside = np.linspace(0.03, 6.93, 24) + 0.0123
    if name == "minimum_jerk":  # outside [t0, t0 + duration] it holds its (moving) boundary states
        inside = np.linspace(0.55, 2.25, 9)
    assert_derivatives_match(trajectory, inside)


def test_3d_line_and_hold():
    g = REFERENCES_3D["line"]
    for t, x in ((0.0, X0), (g.period / 2, X1)):
        assert_states_equal(g.sample(t), (x, 0.0, g.sample(t)[2]), atol=1e-15)
    h = REFERENCES_3D["hold"]
    assert_states_equal(h.sample(np.array([0.0, 9.0])), (np.tile(X0, (2, 1)), 0.0, 0.0), atol=0)


def test_figure_eight_3d_lies_in_its_plane_and_repeats():
    f = REFERENCES_3D["figure_eight_3d"]
    n, (u, v) = np.array(f.normal), f.basis
    assert u @ n == pytest.approx(0.0, abs=1e-15) and np.cross(u, v) @ n == pytest.approx(1.0, abs=1e-15)
    t = np.linspace(0.0, 6.0, 31)
    x, dx, ddx = f.sample(t)
    np.testing.assert_allclose((x - X0) @ n, 0.0, atol=1e-15)
    np.testing.assert_allclose(dx @ n, 0.0, atol=1e-15)
    np.testing.assert_allclose((x - X0) @ u, 0.12 * np.sin(1.1 * t), atol=1e-15)
    np.testing.assert_allclose((x - X0) @ v, 0.12 * np.sin(1.1 * t) * np.cos(1.1 * t), atol=1e-15)
    assert_states_equal(f.sample(t + f.period), (x, dx, ddx), atol=1e-12)
    flat = ref.figure_eight_3d((1.0, 1.1, 0.3), 0.5, 1.3)  # normal z: u = x, v = y, the plane's figure
    plane = ref.figure_eight((1.0, 1.1), 0.5, 1.3)
    for a, b in zip(flat.sample(t), plane.sample(t)):
        np.testing.assert_allclose(a[:, :2], b, rtol=0, atol=1e-15)


@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_minimum_jerk_3d_meets_its_end_states(seed):
    x0, v0, a0, x1, v1, a1 = random_states(seed)
    m = ref.minimum_jerk(x0, v0, a0, x1, t0=2.0, duration=1.5, v1=v1, a1=a1)
    assert_states_equal(m.sample(2.0), (x0, v0, a0), atol=1e-12)
    assert_states_equal(m.sample(3.5), (x1, v1, a1), atol=1e-12)
    assert_states_equal(m.sample(3.5 - 1e-12), (x1, v1, a1), atol=1e-9)
    assert_states_equal(m.sample(1.0), (x0, v0, a0), atol=0)
    assert_states_equal(m.sample(9.0), (x1, v1, a1), atol=0)
    assert_derivatives_match(m, np.linspace(2.01, 3.49, 15))


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_minimum_jerk_3d_peaks_match_dense_sampling(seed):
    x0, v0, a0, x1, v1, a1 = random_states(seed)
    m = ref.minimum_jerk(x0, v0, a0, x1, t0=0.3, duration=1.2, v1=v1, a1=a1)
    speed, accel = dense_peaks(m, 0.3, 1.5, DENSE)
    peak_speed, peak_accel = m.peaks()
    assert peak_speed >= speed * (1 - 1e-12) and peak_accel >= accel * (1 - 1e-12)  # a maximum, not a sample
    assert (peak_speed, peak_accel) == pytest.approx((speed, accel), rel=1e-9)


def test_minimum_jerk_3d_rest_to_rest_peaks_and_hold():
    d, T = X1 - X0, 2.0
    m = ref.minimum_jerk(X0, 0.0, 0.0, X1, t0=0.0, duration=T)
    distance = np.linalg.norm(d)
    assert m.peaks() == pytest.approx((15 / 8 * distance / T, 10 / np.sqrt(3) * distance / T**2), rel=1e-12)
    v, a = np.array([0.1, -0.2, 0.3]), np.array([0.0, 0.4, 0.0])
    still = ref.minimum_jerk(X0, v, a, X0, t0=1.0, duration=0.0, v1=v, a1=a)
    assert still.peaks() == pytest.approx((np.linalg.norm(v), np.linalg.norm(a)), rel=1e-15)


@pytest.mark.parametrize(
    "v0, a0",
    [((0.3, 0.2, -0.1), 0.0), ((-0.2, 0.1, 0.3), (1.0, -1.0, 0.5)), (0.0, (1.2, 0.0, -1.1)), ((0.0, 0.45, 0.0), 0.0)],
)
def test_plan_to_target_3d_within_the_limits(v0, a0):
    t0 = 4.0
    m = ref.plan_to_target(X0, v0, a0, X1, t0, *LIMITS)
    speed, accel = dense_peaks(m, t0, m.end, DENSE)
    assert speed <= LIMITS[0] * (1 + 1e-9) and accel <= LIMITS[1] * (1 + 1e-9)
    assert m.peaks() == pytest.approx((speed, accel), rel=1e-9)
    assert_states_equal(m.sample(t0), (X0, np.broadcast_to(v0, 3), np.broadcast_to(a0, 3)), atol=1e-12)
    assert_states_equal(m.sample(m.end), (X1, 0.0, 0.0), atol=0)


def test_plan_to_target_3d_from_rest_is_the_rest_to_rest_segment():
    m = ref.plan_to_target(X0, 0.0, 0.0, X1, 0.0, *LIMITS)
    assert m.duration == pytest.approx(ref.minimum_jerk_duration(np.linalg.norm(X1 - X0), *LIMITS), rel=1e-15)
    assert max(m.peaks()[0] / LIMITS[0], m.peaks()[1] / LIMITS[1]) == pytest.approx(1.0, rel=1e-9)


def test_quintic_spline_3d_passes_through_its_points_c2():
    rng = np.random.default_rng(5)
    times = [0.0, 0.7, 1.5, 2.0, 3.2]
    points, v, a = rng.uniform(0.2, 0.8, (5, 3)), rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    for s, knot_v, knot_a in (
        (ref.quintic_spline(times, points, v, a), v, a),
        (ref.quintic_spline(times, points), ref.estimated_velocities(times, points), np.zeros((5, 3))),
    ):
        for i, t in enumerate(times):
            assert_states_equal(s.sample(t), (points[i], knot_v[i], knot_a[i]), atol=1e-12)
        for i in range(1, 4):  # C2: the left limit equals the knot's state
            assert_states_equal(s.sample(times[i] - 1e-13), s.sample(times[i]), atol=1e-9)
        assert_derivatives_match(s, np.linspace(0.05, 3.15, 25), rtol=1e-6, atol=1e-7)
    np.testing.assert_allclose(s.velocities[2], (points[3] - points[1]) / (times[3] - times[1]))
    assert_states_equal(s.sample(10.0), (points[-1], 0.0, 0.0), atol=0)


def test_quintic_spline_3d_blends_from_the_current_reference():
    current = REFERENCES_3D["circle_3d"]
    t0, state = 3.0, current.sample(3.0)
    s = ref.quintic_spline([4.0, 5.5], [X0, X1], start=(t0, *state))
    assert_states_equal(s.sample(t0), state, atol=1e-12)
    assert_states_equal(s.sample(t0 + 1e-11), state, atol=1e-9)
    assert_states_equal(s.sample(4.0 - 1e-13), s.sample(4.0), atol=1e-9)


@pytest.mark.parametrize("name", ["circle_3d", "figure_eight_3d", "spline", "line", "minimum_jerk"])
@pytest.mark.parametrize("v_start", [None, (0.15, -0.1, 0.05)])
def test_approach_3d_starts_at_x_start_and_joins_the_reference(name, v_start):
    reference, x_start, duration = REFERENCES_3D[name], np.array([0.3, 0.3, 0.3]), 1.7
    a = ref.approach(reference, x_start, duration, v_start)
    v0 = np.zeros(3) if v_start is None else np.array(v_start)
    assert a.period is None and a.v_start == tuple(v0)
    assert_states_equal(a.sample(0.0), (x_start, v0, 0.0), atol=1e-12)
    assert_states_equal(a.sample(-1.0), (x_start, v0, 0.0), atol=0)
    assert_states_equal(a.sample(duration - 1e-11), reference.sample(0.0), atol=1e-9)
    assert_states_equal(a.sample(duration), reference.sample(0.0), atol=1e-12)
    t = np.linspace(duration, duration + 6.0, 13)
    assert_states_equal(a.sample(t), reference.sample(t - duration), atol=1e-12)
    mixed = np.linspace(-0.5, duration + 3.0, 13)  # both sides of the switch in one array
    for k, tk in enumerate(mixed):
        assert_states_equal([part[k] for part in a.sample(mixed)], a.sample(tk), atol=0)
    assert_derivatives_match(a, np.linspace(0.05, duration - 0.05, 9))


class ScalarOnly:
    """A reference of 3 axes with no `rows`, sampled one time at a time."""

    period = None

    def sample(self, t):
        t = float(t)
        return np.array([t, 2.0 * t, -t]), np.array([1.0, 2.0, -1.0]), np.zeros(3)


def test_shifted_3d_of_a_reference_without_rows():
    s = ref.Shifted(ScalarOnly(), 1.5)
    t = np.array([[0.0, 1.5], [2.0, 4.0]])
    x, dx, ddx = s.sample(t)
    assert x.shape == dx.shape == ddx.shape == (2, 2, 3)
    np.testing.assert_array_equal(x[1, 1], [2.5, 5.0, -2.5])
    np.testing.assert_array_equal(dx, np.broadcast_to([1.0, 2.0, -1.0], (2, 2, 3)))
    np.testing.assert_array_equal(reference_samples(s, [1.5])[0], [0, 0, 0, 1, 2, -1, 0, 0, 0])
    a = ref.approach(ScalarOnly(), X0, 1.0)
    assert_states_equal(a.sample(1.0), ScalarOnly().sample(0.0), atol=1e-12)


# ---- sizes -------------------------------------------------------------------------------------------

SIZES = r"valid sizes are 2 or 3"
P3 = [(0.1, 0.2, 0.3), (0.2, 0.3, 0.4)]


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: ref.minimum_jerk((0, 0), 0, 0, (1, 0, 0), 0.0, 1.0), r"x1 must have shape \(2,\) like x0 \(" + SIZES),
        (lambda: ref.minimum_jerk((0, 0, 0), (1, 2), 0, (1, 0, 0), 0.0, 1.0), r"v0 must have shape \(3,\) like x0"),
        (
            lambda: ref.minimum_jerk((0, 0, 0, 0), 0, 0, (1, 0, 0, 0), 0.0, 1.0),
            r"x0 must be a vector of 2 or 3 .*" + SIZES,
        ),
        (lambda: ref.minimum_jerk((0,), 0, 0, (1,), 0.0, 1.0), r"x0 must be a vector of 2 or 3 .*" + SIZES),
        (lambda: ref.minimum_jerk((0, 0, 0), 0, 0, (1, 0, 0), 0.0, 1.0, a1=(0, 0)), r"a1 must have shape \(3,\)"),
        (lambda: ref.plan_to_target((0, 0), (0.1, 0, 0), 0, (1, 0), 0.0, 1.0, 1.0), r"v0 must have shape \(2,\)"),
        (lambda: ref.plan_to_target((0, 0, 0, 0), 0, 0, (1, 0, 0, 0), 0.0, 1.0, 1.0), "x0 .*" + SIZES),
        (lambda: ref.hold((1.0, 2.0, 3.0, 4.0)), "x must be a vector of 2 or 3 .*" + SIZES),
        (lambda: ref.hold((1.0,)), "x must be a vector of 2 or 3 .*" + SIZES),
        (lambda: ref.line((0, 0), (1, 1, 1)), r"end must have shape \(2,\) like start \(" + SIZES),
        (lambda: ref.quintic_spline([0, 1], [(0, 0, 0, 0)] * 2), r"points must be .*\(n, 2\) or \(n, 3\).*" + SIZES),
        (lambda: ref.quintic_spline([0, 1], [(0,)] * 2), "points must be .*" + SIZES),
        (lambda: ref.quintic_spline([0, 1], P3, velocities=[(0, 0)] * 2), "velocities must be rows of 3 .*" + SIZES),
        (lambda: ref.quintic_spline([0, 1], P3, accelerations=[(0, 0)] * 2), "accelerations must be rows of 3"),
        (lambda: ref.quintic_spline([1, 2], P3, start=(0.0, (0, 0), 0, 0)), r"start x0 must have shape \(3,\) like"),
        (lambda: ref.estimated_velocities([0, 1], [(0, 0, 0, 0)] * 2), "points must be .*" + SIZES),
        (lambda: ref.approach(REFERENCES_3D["circle_3d"], (0.1, 0.2), 1.0), r"x_start must have shape \(3,\) like"),
        (lambda: ref.approach(REFERENCES_3D["line"], X0, 1.0, (0.0, 0.0)), r"v_start must have shape \(3,\).*" + SIZES),
        (lambda: ref.approach(circle(), X0, 1.0), r"x_start must have shape \(2,\) like the reference's x_d\(0\)"),
        (lambda: ref.Approach(circle(), (1.0, 1.0), 1.0, (0.0, 0.0, 0.0)), r"v_start must have shape \(2,\)"),
    ],
)
def test_sizes_other_than_2_or_3_and_mixed_sizes_are_refused(make, match):
    with pytest.raises(ValueError, match=match):
        make()


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: ref.workspace_problem((1.0, 0.5, 0.2), (1.2, 1.3), 0.1), r"x has shape \(3,\)"),
        (lambda: ref.first_outside(np.zeros((4, 3)), (1.2, 1.3), 0.1), r"points has shape \(4, 3\)"),
        (lambda: ref.trajectory_problem([0, 1], P3, (1.2, 1.3), 0.1), r"points has shape \(2, 3\)"),
    ],
)
def test_the_2_link_workspace_refuses_3d_points(make, match):
    with pytest.raises(ValueError, match="the 2-link workspace check takes 2-D points .*" + match):
        make()


@pytest.mark.parametrize("name", sorted(REFERENCES_3D))
def test_one_time_gives_the_grids_rows_bit_for_bit(name):
    """A controller samples its reference at one time each period, simulate_arm on the whole
    time grid at once; a lock-step graph equals the in-process loop only if both give the same
    numbers."""
    trajectory = REFERENCES_3D[name]
    t = np.arange(7001) * 1e-3
    grid = reference_samples(trajectory, t)
    for k in range(0, t.size, 7):
        np.testing.assert_array_equal(reference_samples(trajectory, [t[k]])[0], grid[k])
