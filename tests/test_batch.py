"""Batched closed loops (a leading batch axis) give the numbers of single runs."""
import numpy as np
import pytest

from tde_core.closed_loop import simulate, simulate_batch
from tde_core.laws import make_batch_law
from tde_core.scenarios import Scenario


@pytest.mark.parametrize("variant, case", [("afntsm", "3"), ("task_ntsm", "1"), ("joint_ntsm", "2")])
def test_batch_equals_single_runs(variant, case):
    seeds = [0, 1, 2]
    gains = [{}, {"K": [0.8, 0.9]}, {"mbar": [0.12, 0.15]}]
    scenarios = [Scenario(case, seed=s) for s in seeds]
    batch = simulate_batch(variant, scenarios, 1.0, gains)
    assert batch.tau.shape == (1001, 3, 2)
    for i, (sc, g) in enumerate(zip(scenarios, gains)):
        single = simulate(variant, sc, 1.0, law_params=g)
        np.testing.assert_allclose(batch.tau[:, i], single.tau, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(batch.theta[:, i], single.theta, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(batch.x_measured[:, i], single.x_measured, rtol=1e-12, atol=1e-12)


def test_batch_rejects_mixed_scenarios_and_mixed_p_q():
    with pytest.raises(ValueError, match="may differ only in their seed"):
        simulate_batch("task_ntsm", [Scenario("1"), Scenario("2")], 0.01)
    with pytest.raises(ValueError, match="p must be the same for every law of a batch"):
        make_batch_law("task_ntsm", [{"p": 5, "q": 3}, {"p": 7, "q": 5}])
