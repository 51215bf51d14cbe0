"""Batched closed loops (a leading batch axis) give the numbers of single runs."""

import numpy as np
import pytest

from tde_core.closed_loop import simulate, simulate_batch
from tde_core.laws import make_batch_law
from tde_core.scenarios import Scenario

GAINS = {
    "afntsm": [{}, {"K": [0.8, 0.9]}, {"mbar": [0.12, 0.15], "p": 7, "q": 5}, {"velocity_source": "jacobian"}],
    "task_ntsm": [{}, {"k_sw": [8.0, 12.0]}, {"p": 9, "q": 7}, {"phi": [0.02, 0.05]}],
    "joint_ntsm": [{}, {"K": [0.8, 0.9]}, {"elbow": "up", "tau_init": [1.0, -1.0]}, {"mbar": [0.2, 0.1]}],
}


@pytest.mark.parametrize("variant, case", [("afntsm", "3"), ("task_ntsm", "1"), ("joint_ntsm", "2")])
def test_batch_equals_single_runs(variant, case):
    """Different seeds and gains (p/q too) in one batch: the same numbers as one run each, to the bit."""
    gains = GAINS[variant]
    scenarios = [Scenario(case, seed=s) for s in range(len(gains))]
    batch = simulate_batch(variant, scenarios, 1.0, gains, internals=True)
    assert batch.tau.shape == (1001, len(gains), 2)
    for i, (sc, g) in enumerate(zip(scenarios, gains)):
        single = simulate(variant, sc, 1.0, law_params=g)
        np.testing.assert_array_equal(batch.tau[:, i], single.tau)
        np.testing.assert_array_equal(batch.theta[:, i], single.theta)
        np.testing.assert_array_equal(batch.x_measured[:, i], single.x_measured)
        np.testing.assert_array_equal(batch.internals["s"][:, i], single.internals["s"])
    assert not np.array_equal(batch.tau[:, 0], batch.tau[:, 1])  # the gains did change something


def test_batch_law_steps_like_single_laws():
    from tde_core.laws import Measurement, make_law

    params = [{}, {"p": 7, "q": 5, "K": [0.5, 0.7]}]
    batch = make_batch_law("afntsm", params)
    singles = [make_law("afntsm", **p) for p in params]
    rng = np.random.default_rng(1)
    for k in range(50):
        th, dth, x = rng.normal(0, 0.5, (2, 2)), rng.normal(0, 0.5, (2, 2)), 1.0 + rng.normal(0, 0.1, (2, 2))
        tau = batch.update(k * 1e-3, Measurement(th, dth, x))
        for i, law in enumerate(singles):
            np.testing.assert_array_equal(tau[i], law.update(k * 1e-3, Measurement(th[i], dth[i], x[i])))
    with pytest.raises(ValueError, match="not after the previous one"):
        batch.update(0.0, Measurement(th, dth, x))


def test_batch_rejects_mixed_scenarios_and_mixed_periods():
    with pytest.raises(ValueError, match="may differ only in their seed"):
        simulate_batch("task_ntsm", [Scenario("1"), Scenario("2")], 0.01)
    with pytest.raises(ValueError, match="period must be the same for every law of a batch"):
        make_batch_law("task_ntsm", [{"period": 1e-3}, {"period": 2e-3}])
    with pytest.raises(ValueError, match="law_params has 1 entries for 2 scenarios"):
        simulate_batch("task_ntsm", [Scenario("1"), Scenario("1", seed=1)], 0.01, [{}])


def test_batch_law_applied_and_nearly_equal_gains_stay_distinct():
    from tde_core.laws import layout as ly

    batch = make_batch_law("task_ntsm", [{"K": [0.9, 0.9]}, {"K": [0.9000000001, 0.9]}])
    assert batch.P[0, ly.GAIN_K] != batch.P[1, ly.GAIN_K]  # one validation per distinct set, compared exactly
    batch.record_applied_torque(np.array([[1.0, 2.0], [3.0, 4.0]]))
    np.testing.assert_array_equal(batch.D[:, ly.TAU_1 : ly.TAU_1 + 2], [[1.0, 2.0], [3.0, 4.0]])


def test_batch_rejects_per_loop_initial_states():
    with pytest.raises(ValueError, match="initial_theta and initial_dtheta must have shape"):
        simulate_batch("task_ntsm", [Scenario("1"), Scenario("1", seed=1)], 0.01, initial_theta=np.zeros((2, 2)))
