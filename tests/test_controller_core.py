"""tde_core.controller.TDEController: the law with its time base, restarts, torque source and limit,
ROS-free (the controller node and counterfactual replay run it)."""

import re

import numpy as np
import pytest

from tde_core.closed_loop import simulate
from tde_core.controller import TDEController
from tde_core.laws import default_params
from tde_core.scenarios import Scenario
from tde_core.trajectory import circle

WALL_NS = 1_765_000_000 * 10**9


def _feed(core, log, offset_ns=0, steps=None):
    """The torques `core` gives for the states of an in-process run `log`, stamped offset + k ms,
    each with the torque applied over the period before it as the measured effort."""
    out = []
    for k in range(len(log.t) if steps is None else steps):
        effort = log.tau[k - 1] if k else np.zeros(2)
        out.append(core.update(offset_ns + k * 1_000_000, log.theta[k], log.dtheta[k], effort, log.x_measured[k]).tau)
    return np.array(out)


def _core(**kw):
    return TDEController("afntsm", default_params("afntsm"), trajectory=circle(), **kw)


@pytest.fixture(scope="module")
def run():
    return simulate("afntsm", Scenario("2"), 0.3)


@pytest.mark.parametrize("offset_ns", [0, WALL_NS])
def test_it_gives_the_in_process_loops_torques_whatever_the_stamps_origin(run, offset_ns):
    core = _core()
    np.testing.assert_array_equal(_feed(core, run, offset_ns), run.tau)
    assert core.time_origin_ns == offset_ns


def test_a_stamp_before_the_last_starts_a_new_run_when_one_was_announced(run):
    core = _core()
    _feed(core, run, WALL_NS)
    core.announce_new_run()  # the simulator's status named a new run
    step = core.update(WALL_NS - 10**9, run.theta[0], run.dtheta[0], np.zeros(2), run.x_measured[0])
    assert step.went_back and step.origin_changed and step.t == 0.0 and step.fault is None
    assert step.restarted.startswith("time went back from 1765000000.300 s to 1764999999.000 s")
    np.testing.assert_array_equal(step.tau, run.tau[0])  # as a fresh controller's first command
    assert not core.new_run_announced  # one announcement, one new run


@pytest.mark.parametrize(
    "jump_ns, text",
    [
        (-3600 * 10**9, "time went back by 3600 s"),  # -1 h: was a restart at x_d(0), a 0.97 m step
        (-(10**6), "time went back by 0.001 s"),  # any step back without a new run
        (86400 * 10**9, "time stepped forward by 86400 s (max_time_step_s = 0.25 s)"),  # +1 day, dt = 86 400 s
        (2 * 10**9, "time stepped forward by 2 s"),  # a 2 s stall: a 0.71 m reference jump
    ],
)
def test_a_jump_in_time_is_a_protective_stop_not_a_jump_of_the_reference(run, jump_ns, text):
    core = _core()
    _feed(core, run, WALL_NS)
    last = core.last_tau.copy()
    step = core.update(core.last_stamp_ns + jump_ns, run.theta[0], run.dtheta[0], np.zeros(2), run.x_measured[0])
    assert step.tau is None and step.fault and text in step.fault, step
    assert core.fault == step.fault
    # no state is answered until reset, and the stop ramps from the torque being applied
    later = core.update(WALL_NS + 400 * 10**6, run.theta[1], run.dtheta[1], np.zeros(2), run.x_measured[1])
    assert later.tau is None and "call reset" in later.rejected
    np.testing.assert_array_equal(core.stop_command(10.0), last)


def test_the_stop_ramps_the_torque_to_zero_then_commands_nothing_and_reset_rearms(run):
    core = _core(safe_ramp_s=0.2)
    _feed(core, run, steps=100)
    tau0 = core.last_tau.copy()
    assert core.stop_command(5.0) is None  # no stop: nothing to ramp
    core.protective_stop("no fresh state for 0.25 s")
    ramp = [core.stop_command(5.0 + 0.001 * i) for i in range(201)]
    np.testing.assert_allclose(ramp[0], tau0)
    np.testing.assert_allclose(ramp[100], 0.5 * tau0, rtol=1e-9)
    norms = [np.abs(r).max() for r in ramp]
    assert all(a >= b for a, b in zip(norms, norms[1:]))  # monotone to zero
    np.testing.assert_array_equal(ramp[200], np.zeros(2))
    assert core.stop_command(5.3) is None and core.stop_command(9.0) is None  # then nothing at all
    assert core.update(150 * 10**6, run.theta[150], run.dtheta[150], run.tau[149], run.x_measured[150]).tau is None
    assert core.reset() and not core.reset()
    k = 200  # re-armed: the law restarts from the applied torque, whatever the gap in stamps
    step = core.update(k * 1_000_000, run.theta[k], run.dtheta[k], run.tau[k - 1], run.x_measured[k])
    fresh = TDEController(
        "afntsm", {**default_params("afntsm"), "tau_init": list(run.tau[k - 1])}, trajectory=circle()
    ).update(k * 1_000_000, run.theta[k], run.dtheta[k], run.tau[k - 1], run.x_measured[k])
    assert step.restarted == "fresh state again" and step.fault is None
    np.testing.assert_array_equal(step.tau, fresh.tau)


def test_a_following_error_beyond_the_limit_stops(run):
    core = _core(max_tracking_error_m=0.05, pose_step_margin_m=1.0)  # a 6 cm step is plausible here
    _feed(core, run, steps=10)
    far = run.x_measured[10] + np.array([0.06, 0.0])  # the pose 6 cm off
    step = core.update(10 * 1_000_000, run.theta[10], run.dtheta[10], run.tau[9], far)
    assert step.tau is None and "following error 0.06" in step.fault and "max_tracking_error_m = 0.05" in step.fault


def test_the_effort_limit_held_too_long_stops(run):
    core = _core(effort_limit=(1.0, 1.0), max_saturation_s=0.05)
    steps = [core.update(k * 1_000_000, run.theta[k], run.dtheta[k], None, run.x_measured[k]) for k in range(60)]
    assert all(s.clamped for s in steps[:51]) and all(s.fault is None for s in steps[:51])
    assert steps[51].fault and "effort limit [1.0, 1.0] N m for over max_saturation_s = 0.05 s" in steps[51].fault


def test_rejected_inputs_are_held_at_most_hold_max_periods(run):
    core = _core(hold_max_periods=3)
    _feed(core, run, steps=5)
    assert [core.reject("non-finite joint state") for _ in range(3)] == [None] * 3
    fault = core.reject("non-finite joint state")
    assert fault.startswith("4 inputs in a row rejected (hold_max_periods = 3)") and core.fault == fault
    ok = _core(hold_max_periods=3)
    _feed(ok, run, steps=5)
    for k in range(5, 15):  # a good state in between starts the count again
        assert ok.reject("glitch") is None and ok.reject("glitch") is None
        ok.update(k * 1_000_000, run.theta[k], run.dtheta[k], run.tau[k - 1], run.x_measured[k])
    assert ok.fault is None


@pytest.mark.parametrize(
    "variant, case, reading, cumulative",
    [
        ("joint_ntsm", "1", "estimate", False),
        ("afntsm", "3", "plant", False),
        ("task_ntsm", "1", "plant", False),
        ("afntsm", "1", "plant", False),
        ("joint_ntsm", "2", "plant", False),
        ("task_ntsm", "3", "plant", True),
    ],
)
def test_the_default_limits_leave_every_run_of_the_paper_untouched(variant, case, reading, cumulative):
    """joint_ntsm's error reaches 0.38 m by design, case 3's noise is no glitch, case 1's lengths
    move the measured pose: 20 s runs give the in-process loop's torques, bit for bit, with no
    fault and no state rejected as implausible."""
    sc = Scenario(case, reading, cumulative=cumulative)
    log = simulate(variant, sc, 20.0)
    core = TDEController(
        variant, default_params(variant), trajectory=circle(), estimated_lengths=sc.estimated_lengths()
    )
    x = None if variant == "joint_ntsm" else log.x_measured
    steps = [
        core.update(
            k * 1_000_000,
            log.theta[k],
            log.dtheta[k],
            log.tau[k - 1] if k else np.zeros(2),
            None if x is None else x[k],
        )
        for k in range(len(log.t))
    ]
    taus = [s.tau for s in steps]
    assert core.fault is None and not [s.rejected for s in steps if s.rejected]
    np.testing.assert_array_equal(np.array(taus), log.tau)


def test_the_effort_limit_clamps_and_the_safe_command_follows_on_bad_input(run):
    core = _core(effort_limit=(1.0, 1.0))
    step = core.update(0, run.theta[0], run.dtheta[0], np.zeros(2), run.x_measured[0])
    assert step.clamped and np.all(np.abs(step.tau) <= 1.0)
    np.testing.assert_array_equal(core.safe_command(), step.tau)  # hold
    zero = _core(on_bad_input="zero")
    zero.update(0, run.theta[0], run.dtheta[0], np.zeros(2), run.x_measured[0])
    np.testing.assert_array_equal(zero.safe_command(), np.zeros(2))


def test_an_equal_stamp_is_rejected_and_changes_nothing(run):
    core = _core()
    first = core.update(0, run.theta[0], run.dtheta[0], np.zeros(2), run.x_measured[0]).tau
    D, O = core.law.D.copy(), core.law._O.copy()
    step = core.update(0, run.theta[1], run.dtheta[1], np.full(2, 7.0), run.x_measured[1])
    assert step.tau is None and "is not after the previous one" in step.rejected
    np.testing.assert_array_equal(core.law.D, D)  # not even tau(t-L) from the rejected effort
    np.testing.assert_array_equal(core.law._O, O)
    np.testing.assert_array_equal(core.safe_command(), first)


def test_a_rejected_first_state_of_a_new_run_still_starts_it(run):
    """x_d out of reach of joint_ntsm's inverse kinematics: rejected, but the new run's restart,
    origin and stamp are taken, and said."""
    from tde_core.trajectory import circle as make_circle

    core = TDEController("joint_ntsm", default_params("joint_ntsm"), trajectory=make_circle((9.0, 9.0), 0.1))
    core.last_stamp_ns, core.time_origin_ns = WALL_NS, 0  # as after a run on wall-clock stamps
    core.announce_new_run()
    step = core.update(5_000_000, run.theta[0], run.dtheta[0], np.zeros(2), None)
    assert step.rejected and "out of reach" in step.rejected
    assert step.went_back and step.origin_changed and step.restarted.startswith("time went back")
    assert core.last_stamp_ns == 5_000_000 and core.time_origin_ns == 0
    assert not core.update(6_000_000, run.theta[0], run.dtheta[0], np.zeros(2), None).went_back


@pytest.mark.parametrize(
    "kw, message",
    [
        ({"trajectory_time": "wall"}, "trajectory_time must be one of auto, stamp, since_first_state; got 'wall'"),
        ({"tde_torque_source": "guess"}, "tde_torque_source must be one of measured, commanded; got 'guess'"),
        ({"on_bad_input": "explode"}, "on_bad_input must be one of hold, zero; got 'explode'"),
        ({"effort_limit": (1.0,)}, "effort_limit must have shape (2,)"),
        ({"max_time_step_s": 0.0}, "max_time_step_s must be in [1e-06, 10.0], got 0.0"),
        ({"hold_max_periods": 2.5}, "hold_max_periods must be a whole number of states, got 2.5"),
        ({"max_tracking_error_m": float("inf")}, "max_tracking_error_m must be finite"),
        ({"safe_ramp_s": 1e9}, "safe_ramp_s must be in [0.0, 10.0]"),
    ],
)
def test_bad_settings_say_what_is_valid(kw, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        _core(**kw)


# -- the start of tracking, and paths from topics (tde_core.references) ------------------------
def _state_at(x, lengths=(1.0, 1.2)):
    """theta at rest with the end effector at x under the arm's lengths (the simulator's arm)."""
    from tde_core.kinematics import inverse_kinematics

    return inverse_kinematics(np.array(lengths), np.asarray(x, float), "up")


def test_a_first_start_late_in_the_reference_is_approached_from_where_the_arm_is():
    """trajectory_time stamp, first state at t0 = 1 s on x_d(0): x_d(1) is 0.37 m away; the
    reference starts at the arm instead of jumping there (review finding: no approach)."""
    core = _core(trajectory_time="stamp")
    x0 = circle().sample(0.0)[0]
    step = core.update(10**9, _state_at(x0), np.zeros(2), np.zeros(2), x0)
    assert step.approach_s > 0 and np.linalg.norm(core.reference[:2] - x0) < 1e-12, (step.approach_s, core.reference)


def test_after_a_ramp_the_next_command_is_rate_limited_from_the_ramp_not_from_before(run):
    core = _core(effort_rate_limit=5000.0)
    _feed(core, run, steps=200)
    core.protective_stop("test")
    core.stop_command(0.0)
    ramped = core.stop_command(0.1)  # half of safe_ramp_s: half the torque
    core.reset()
    k = 200
    step = core.update(k * 10**6, run.theta[k], run.dtheta[k], None, run.x_measured[k])
    assert np.abs(step.tau - ramped).max() <= 5000.0 * 1e-3 * (1 + 1e-12), (ramped, step.tau)


def test_a_zero_safe_command_is_the_last_command(run):
    core = _core(effort_rate_limit=5000.0, on_bad_input="zero")
    _feed(core, run, steps=100)
    np.testing.assert_array_equal(core.safe_command(), np.zeros(2))
    step = core.update(100 * 10**6, run.theta[100], run.dtheta[100], None, run.x_measured[100])
    assert np.abs(step.tau).max() <= 5000.0 * 1e-3 * (1 + 1e-12), step.tau


def test_a_fault_during_a_deactivation_ramp_does_not_raise_the_torque(run):
    core = _core()
    _feed(core, run, steps=200)
    core.ramp_down()
    core.stop_command(0.0)
    half = core.stop_command(0.1)
    core.protective_stop("a second publisher")
    assert np.abs(core.stop_command(0.11)).max() <= np.abs(half).max()


def test_paths_start_only_from_a_tracked_reference_and_stay_in_the_workspace(run):
    core = _core(hold_at_start=True)  # reference:=topic: the pose where tracking starts, held
    with pytest.raises(ValueError, match="no state tracked yet"):
        core.follow_target([1.4, 1.2])
    _feed(core, run, steps=50)
    here = core.reference[:2].copy()  # held at rest where the arm started
    with pytest.raises(ValueError, match="the path at t = .* is outside the reachable radii"):
        core.follow_target(-here, margin=0.05)  # from rest, a straight line through the base
    t = core.last_t
    with pytest.raises(ValueError, match="the path at t = .* is outside the reachable radii"):
        core.follow_trajectory([t + 4.0], [-here], None, None, margin=0.05)
    with pytest.raises(ValueError, match="beyond max_speed"):
        core.follow_trajectory([t + 0.002], [[here[0] - 0.4, here[1]]], None, None)
    np.testing.assert_array_equal(core.reference[:2], here)  # nothing changed
    assert core.follow_target([1.4, 1.2], margin=0.05) > 0
    core.activate()  # a target before the next state would be replaced by the start: refused
    with pytest.raises(ValueError, match="no state tracked yet"):
        core.follow_target([1.4, 1.2])


def test_an_approach_from_a_moving_arm_keeps_to_the_limits():
    from tde_core.controller import START_DEFAULTS
    from tde_core.kinematics import jacobian

    core = _core(approach_time_s=0.2)  # the length from the limits alone
    x0 = np.array([1.3, 0.8])
    theta = _state_at(x0, (1.2, 1.3))  # the law's estimated lengths: its own x is x0
    v = np.array([-0.45, 0.1])  # [m/s] below max_speed, away from the reference's start
    dtheta = np.linalg.solve(jacobian(np.array([1.2, 1.3]), theta), v)
    step = core.update(0, theta, dtheta, np.zeros(2), x0)
    speed, accel = core.trajectory.segment.peaks()
    assert step.approach_s > 0 and speed <= START_DEFAULTS["max_speed"] and accel <= START_DEFAULTS["max_accel"]


def test_the_default_rate_limit_stays_out_of_the_papers_runs():
    """The default effort_rate_limit must never act on a run of the paper (their lock-step runs
    stay bit-identical to the in-process loop, which has no rate limit): afntsm, the fastest, in
    case 3 (its pose noise) over 48 seeds stays under half of it."""
    from tde_core.closed_loop import simulate_batch
    from tde_core.controller import SAFETY_DEFAULTS
    from tde_core.scenarios import make_scenario

    log = simulate_batch("afntsm", [make_scenario("3", "plant", seed) for seed in range(48)], 20.0)
    peak = np.abs(np.diff(np.asarray(log.tau), axis=0)).max() / default_params("afntsm")["period"]
    assert peak < 0.5 * SAFETY_DEFAULTS["effort_rate_limit"], peak
