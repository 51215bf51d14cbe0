"""A safe start: an arm that sits 0.3 m off the circle's start is taken to it by a minimum-jerk
approach, within the effort and effort-rate limits, and tracks to 5 mm once approach_time_s + 2 s
have passed (afntsm, case nominal, lock-step, scored from the bag); without the approach the
same start spikes the torque into its limits. The paper's runs start on x_d(0) and need none
(tests/test_graph.py keeps them bit-identical to the in-process loop)."""

import numpy as np

from tde_analysis.bag_run import load_run
from tde_analysis.score import score_bag
from tde_bringup.graph import run_graph
from tde_core.controller import SAFETY_DEFAULTS, START_DEFAULTS
from tde_core.references import approach_duration

OFFSET = (0.0, -0.3)  # [m] from x_d(0)
EFFORT_LIMIT = 500.0  # the controller's default [N m]
# [N m/s] an arm's limit, tighter than the default (which leaves every run of the paper alone)
RATE_LIMIT = 5000.0
assert RATE_LIMIT < SAFETY_DEFAULTS["effort_rate_limit"]
PERIOD = 1e-3


def _run(ros_env, tmp_path, name, duration=5.0, **controller_params):
    out = tmp_path / name
    res = run_graph(
        "afntsm",
        "nominal",
        duration,
        out,
        env=dict(ros_env()),
        timeout=180,
        sim_params={"initial_offset": f"[{OFFSET[0]}, {OFFSET[1]}]"},
        controller_params={"effort_rate_limit": RATE_LIMIT, **controller_params},
    )
    return res, score_bag(out), load_run(out)


def test_a_start_off_the_circle_is_approached_within_the_limits(ros_env, tmp_path):
    res, score, run = _run(ros_env, tmp_path, "approach")
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}, res
    counts = score["controller_counts"]
    assert int(counts["clamped"]) == 0 and int(counts["rate_limited"]) == 0, counts
    assert int(counts["faults"]) == 0, counts
    # the reference starts where the arm is, and reaches the circle's start after the approach
    assert np.linalg.norm(run.x_d[0] - run.x[0]) < 1e-9, (run.x_d[0], run.x[0])
    s = START_DEFAULTS
    duration = approach_duration(float(np.hypot(*OFFSET)), s["max_speed"], s["max_accel"], s["approach_time_s"])
    peak, rate = np.abs(run.tau).max(), np.abs(np.diff(run.tau, axis=0)).max() / PERIOD
    late = run.t >= duration + 2.0
    worst = run.error_norm[late].max()
    print(f"approach {duration:.3f} s: peak |tau| {peak:.1f} N m, peak rate {rate:.0f} N m/s")
    print(f"MAX error from approach_time_s + 2 s on: {worst * 1e3:.3f} mm")
    assert peak < EFFORT_LIMIT and rate < RATE_LIMIT, (peak, rate)
    assert worst < 5e-3, worst


def test_without_the_approach_the_same_start_spikes_into_the_limits(ros_env, tmp_path):
    # the spike is at the start: 2 s of run show it as 5 s do
    res, score, run = _run(ros_env, tmp_path, "no_approach", duration=2.0, approach="false")
    counts = score["controller_counts"]
    rate = np.abs(np.diff(run.tau, axis=0)).max() / PERIOD
    print(f"no approach: peak |tau| {np.abs(run.tau).max():.1f} N m, peak rate {rate:.0f} N m/s, counts {counts}")
    # the start's commands jump as far as the rate limit lets them
    assert int(counts["rate_limited"]) > 0, counts
    assert abs(rate / RATE_LIMIT - 1) < 1e-6, rate
