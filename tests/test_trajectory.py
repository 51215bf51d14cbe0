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


@pytest.mark.parametrize("kwargs, field", [({"radius": -1.0}, "radius"), ({"omega": 0.0}, "omega"),
                                          ({"centre": (1.0, float("nan"))}, "centre")])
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
    np.testing.assert_array_equal(reference_samples(c, [t[123]])[0], rows[123])   # one time, same numbers


def test_reference_samples_of_a_trajectory_without_rows():
    """Any object with sample(t) is a trajectory: reference_samples falls back to it."""
    from tde_core.trajectory import reference_samples

    class Line:
        period = None

        def sample(self, t):
            return np.array([t, 2.0 * t]), np.array([1.0, 2.0]), np.zeros(2)

    rows = reference_samples(Line(), [0.0, 0.5])
    np.testing.assert_array_equal(rows, [[0.0, 0.0, 1.0, 2.0, 0.0, 0.0], [0.5, 1.0, 1.0, 2.0, 0.0, 0.0]])
