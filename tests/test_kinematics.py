"""Kinematics (eqs 3, 42): Jacobian and its derivative by finite differences, IK round trip."""

import itertools
import math

import numpy as np
import pytest

from tde_core.kinematics import forward_kinematics, inverse_kinematics, jacobian, jacobian_dot

LENGTHS = [np.array([1.0, 1.2]), np.array([1.2, 1.3])]
ANGLES = [np.array(p) for p in itertools.product(np.linspace(-3.0, 3.0, 9), repeat=2)]


@pytest.mark.parametrize("lengths", LENGTHS)
def test_jacobian_matches_finite_differences(lengths):
    eps = 1e-6
    for th in ANGLES:
        fd = np.column_stack(
            [
                (forward_kinematics(lengths, th + eps * e) - forward_kinematics(lengths, th - eps * e)) / (2 * eps)
                for e in np.eye(2)
            ]
        )
        np.testing.assert_allclose(jacobian(lengths, th), fd, atol=1e-9)


@pytest.mark.parametrize("lengths", LENGTHS)
def test_jacobian_dot_matches_finite_differences(lengths):
    rng = np.random.default_rng(0)
    eps = 1e-6
    for th in ANGLES:
        dth = rng.uniform(-3, 3, 2)
        fd = (jacobian(lengths, th + eps * dth) - jacobian(lengths, th - eps * dth)) / (2 * eps)
        np.testing.assert_allclose(jacobian_dot(lengths, th, dth), fd, atol=1e-8)


@pytest.mark.parametrize("lengths", LENGTHS)
@pytest.mark.parametrize("elbow", ["up", "down"])
def test_inverse_kinematics_round_trip(lengths, elbow):
    rng = np.random.default_rng(1)
    l1, l2 = lengths
    for _ in range(200):
        r = rng.uniform(abs(l1 - l2) + 1e-3, l1 + l2 - 1e-3)
        a = rng.uniform(-math.pi, math.pi)
        x = np.array([r * math.cos(a), r * math.sin(a)])
        th = inverse_kinematics(lengths, x, elbow)
        assert (th[1] <= 0) if elbow == "up" else (th[1] >= 0)
        np.testing.assert_allclose(forward_kinematics(lengths, th), x, rtol=0, atol=1e-12)


@pytest.mark.parametrize("elbow", ["up", "down"])
def test_forward_then_inverse_is_identity_on_the_branch(elbow):
    lengths = LENGTHS[0]
    for th in ANGLES:
        if abs(math.sin(th[1])) < 0.05 or (th[1] > 0) != (elbow == "down"):
            continue
        np.testing.assert_allclose(
            inverse_kinematics(lengths, forward_kinematics(lengths, th), elbow), th, rtol=0, atol=1e-12
        )


def test_batched_ik_matches_single():
    xs = np.array([[1.6, 1.0], [1.0, 1.6], [0.5, 1.2]])
    batch = inverse_kinematics(LENGTHS[0], xs)
    for i, x in enumerate(xs):
        np.testing.assert_array_equal(batch[i], inverse_kinematics(LENGTHS[0], x))


@pytest.mark.parametrize("x", [[3.0, 0.0], [0.1, 0.0], [0.0, 0.0]])
def test_out_of_reach_target_is_a_clear_error(x):
    with pytest.raises(
        ValueError, match=r"target out of reach: \|x\| = .* reachable range is \[\|l1 - l2\|, l1 \+ l2\]"
    ):
        inverse_kinematics(LENGTHS[0], x)


def test_unknown_elbow_is_rejected():
    with pytest.raises(ValueError, match="elbow must be one of up, down"):
        inverse_kinematics(LENGTHS[0], [1.5, 0.5], elbow="sideways")
