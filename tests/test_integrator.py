"""ZOH + RK4 integrator: sub-step convergence with the Coulomb discontinuity."""

import numpy as np
import pytest

from tde_core.integrator import DEFAULT_SUBSTEPS, ArmState, rk4_step
from tde_core.model import ArmModel


def _run(substeps, torque_fn, steps=1000, model=ArmModel()):
    s = ArmState(0.0, np.array([0.2, 0.9]), np.array([0.0, 0.0]))
    for k in range(steps):
        s = rk4_step(model, s, torque_fn(k * 1e-3), 1e-3, substeps)
    return s


def torque_fn(t):
    # Strong alternating torques: many velocity reversals (Coulomb sign flips).
    return np.array([40.0 * np.sin(7.0 * t) + 30.0, 25.0 * np.cos(11.0 * t)])


def test_converges_in_substep_count_with_coulomb_friction():
    """Default (regularised Coulomb sign): the default sub-step count is converged."""
    ref = _run(40, torque_fn)
    errs = [np.linalg.norm(_run(n, torque_fn).theta - ref.theta) for n in (1, 2, 5, 10)]
    assert errs[0] > errs[1] > errs[2] > errs[3], errs
    assert np.linalg.norm(_run(DEFAULT_SUBSTEPS, torque_fn).theta - ref.theta) < 1e-8, errs


def test_exact_coulomb_sign_converges_at_first_order():
    """stiction_tolerance=0 (exact sgn): still converges, but only ~linearly."""
    m = ArmModel(stiction_tolerance=0.0)
    ref = _run(40, torque_fn, model=m)
    e10 = np.linalg.norm(_run(10, torque_fn, model=m).theta - ref.theta)
    e20 = np.linalg.norm(_run(20, torque_fn, model=m).theta - ref.theta)
    assert 1.5 < e10 / e20 < 3.0, (e10, e20)


def test_fourth_order_without_friction():
    m = ArmModel(Fv1=0, Fc1=0, Fv2=0, Fc2=0)
    ref = _run(64, torque_fn, 500, m)
    e1 = np.linalg.norm(_run(1, torque_fn, 500, m).theta - ref.theta)
    e2 = np.linalg.norm(_run(2, torque_fn, 500, m).theta - ref.theta)
    assert 10.0 < e1 / e2 < 22.0, (e1, e2)  # ~16 for a 4th-order method


def test_time_dependent_disturbance_is_evaluated_at_stage_times():
    m = ArmModel()
    s0 = ArmState(0.0, np.array([0.2, 0.9]), np.zeros(2))
    const = rk4_step(m, s0, np.zeros(2), 1e-3, disturbance=np.array([1.0, -1.0]))
    fn = rk4_step(m, s0, np.zeros(2), 1e-3, disturbance=lambda t: np.array([1.0, -1.0]))
    np.testing.assert_array_equal(const.theta, fn.theta)
    assert const.t == pytest.approx(1e-3)


def test_bad_substeps_rejected():
    with pytest.raises(ValueError, match="substeps must be an integer >= 1"):
        rk4_step(ArmModel(), ArmState(0.0, np.zeros(2), np.zeros(2)), np.zeros(2), 1e-3, 0)


def test_torque_shapes_of_one_arm_and_of_a_batch():
    """A (2,) torque drives one arm, and every arm of a batch; (B, 2) one torque per arm. Other
    shapes are an error, not a silent reshuffle."""
    m = ArmModel()
    one = ArmState(0.0, np.array([0.2, 0.9]), np.zeros(2))
    batch = ArmState(0.0, np.array([[0.2, 0.9], [0.2, 0.9], [0.2, 0.9]]), np.zeros((3, 2)))
    single = rk4_step(m, one, np.array([1.0, -2.0]), 1e-3)
    np.testing.assert_array_equal(rk4_step(m, batch, np.array([1.0, -2.0]), 1e-3).theta, np.tile(single.theta, (3, 1)))
    per_arm = rk4_step(m, batch, np.array([[1.0, -2.0], [0.0, 0.0], [1.0, -2.0]]), 1e-3).theta
    np.testing.assert_array_equal(per_arm[[0, 2]], np.tile(single.theta, (2, 1)))
    assert not np.array_equal(per_arm[1], single.theta)
    for bad in (np.zeros(6), np.zeros((2, 3))):
        with pytest.raises(ValueError):
            rk4_step(m, batch, bad, 1e-3)
