"""The paper's circle (eq 45): analytic derivatives against finite differences."""

import numpy as np
import pytest

from tde_core.kinematics import forward_kinematics, jacobian
from tde_core.trajectory import circle, joint_reference


def test_eq45_values():
    c = circle()
    np.testing.assert_allclose(c.sample(0.0)[0], [1.6, 1.0])
    np.testing.assert_allclose(c.sample(2.5)[0], [1.0, 1.6], atol=1e-15)
    assert c.period == pytest.approx(10.0)


def test_circle_derivatives_match_finite_differences():
    c = circle()
    h = 1e-5
    for t in np.linspace(0.0, 20.0, 41):
        x, dx, ddx = c.sample(t)
        xp, dxp, _ = c.sample(t + h)
        xm, dxm, _ = c.sample(t - h)
        np.testing.assert_allclose(dx, (xp - xm) / (2 * h), atol=1e-9)
        np.testing.assert_allclose(ddx, (dxp - dxm) / (2 * h), atol=1e-9)


def test_joint_reference_is_consistent_with_kinematics():
    lengths = np.array([1.2, 1.3])
    c = circle()
    h = 1e-5
    for t in np.linspace(0.0, 10.0, 11):
        th, dth, ddth = joint_reference(lengths, c.sample(t))
        np.testing.assert_allclose(forward_kinematics(lengths, th), c.sample(t)[0], atol=1e-12)
        np.testing.assert_allclose(jacobian(lengths, th) @ dth, c.sample(t)[1], atol=1e-12)
        thp, dthp, _ = joint_reference(lengths, c.sample(t + h))
        thm, dthm, _ = joint_reference(lengths, c.sample(t - h))
        np.testing.assert_allclose(dth, (thp - thm) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(ddth, (dthp - dthm) / (2 * h), atol=1e-7)


@pytest.mark.parametrize(
    "kwargs, field",
    [({"radius": -1.0}, "radius"), ({"omega": 0.0}, "omega"), ({"centre": (1.0, float("nan"))}, "centre")],
)
def test_invalid_circle_rejected(kwargs, field):
    with pytest.raises(ValueError, match=field):
        circle(**kwargs)


def test_compiled_rows_match_the_numpy_sample():
    """reference_samples goes through Circle.rows (compiled; what the controller and the
    in-process loop use); Circle.sample is the numpy form of the same formula."""
    from tde_core.trajectory import reference_samples

    c = circle(centre=(0.9, 1.1), radius=0.5, omega=1.3, phase=0.2)
    t = np.linspace(0.0, 20.0, 2001)
    rows = reference_samples(c, t)
    x, dx, ddx = c.sample(t)
    np.testing.assert_allclose(rows, np.concatenate([x, dx, ddx], axis=1), rtol=0, atol=1e-14)
    np.testing.assert_array_equal(reference_samples(c, [t[123]])[0], rows[123])  # one time, same numbers


def test_reference_samples_of_a_trajectory_without_rows():
    """Any object with sample(t) is a trajectory: reference_samples falls back to it."""
    from tde_core.trajectory import reference_samples

    class Line:
        period = None

        def sample(self, t):
            return np.array([t, 2.0 * t]), np.array([1.0, 2.0]), np.zeros(2)

    rows = reference_samples(Line(), [0.0, 0.5])
    np.testing.assert_array_equal(rows, [[0.0, 0.0, 1.0, 2.0, 0.0, 0.0], [0.5, 1.0, 1.0, 2.0, 0.0, 0.0]])


def test_joint_reference_derivatives_include_a_varying_estimate_along_the_run():
    """Case 1, reading estimate: controller 1's theta_d = IK(x_d(t), lhat(t)) with lhat varying,
    so dtheta_d and ddtheta_d carry the lhat rate terms; they equal central finite differences of
    theta_d along the run to 1e-6, and the law's theta_d and dtheta_d are those numbers."""
    from tde_core.closed_loop import simulate
    from tde_core.scenarios import Scenario

    sc = Scenario("1", reading="estimate")
    lengths, c, h = sc.estimated_lengths(), circle(), 1e-5

    def theta_d(t):
        return joint_reference(lengths(t), c.sample(t))

    t = np.arange(0.0, 20.0, 0.007)
    th, dth, ddth = theta_d(t)
    thp, dthp, _ = theta_d(t + h)
    thm, dthm, _ = theta_d(t - h)
    np.testing.assert_allclose(dth, (thp - thm) / (2 * h), rtol=0, atol=1e-6)
    np.testing.assert_allclose(ddth, (dthp - dthm) / (2 * h), rtol=0, atol=1e-6)
    assert np.abs(lengths(t)[:, 2:4]).max() > 0.6  # the estimate moves at up to 0.63 m/s

    log = simulate("joint_ntsm", sc, 2.0)
    th, dth, _ = theta_d(log.t)
    np.testing.assert_allclose(log.internals["theta_d"], th, rtol=0, atol=1e-12)
    np.testing.assert_allclose(log.internals["de"] + log.dtheta, dth, rtol=0, atol=1e-9)


def test_length_rows_take_constant_lengths_or_rows_with_rates():
    from tde_core.trajectory import length_rows

    np.testing.assert_array_equal(length_rows([1.2, 1.3]), [1.2, 1.3, 0, 0, 0, 0])
    rows = np.arange(12.0).reshape(2, 6)
    assert length_rows(rows) is not None and np.array_equal(length_rows(rows), rows)
    with pytest.raises(ValueError, match=r"link lengths must be \(l1, l2\) or rows"):
        length_rows([1.0, 2.0, 3.0])


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"radius": 1e9}, r"trajectory_radius must be > 0 and <= 100"),
        ({"radius": 0.0}, r"trajectory_radius must be > 0"),
        ({"centre": (1e300, 1.0)}, r"trajectory_centre must be in \[-100, 100\] element-wise"),
        ({"omega": float("nan")}, r"trajectory_omega must be finite"),
        ({"omega": -1e9}, r"trajectory_omega must be in \[-100.0, 100.0\]"),
    ],
)
def test_a_circle_out_of_its_bounds_is_refused(kw, message):
    with pytest.raises(ValueError, match=message):
        circle(**kw)
