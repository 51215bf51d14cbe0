"""Plausibility of inputs (issue 16, item 3): a finite reading can still be impossible. A glitch
is rejected and costs one state; an absurd position or effort is rejected; a pose outlier does
not reach the adaptive law; a torque source that falls back says so."""

import numpy as np
import pytest

from tde_core.closed_loop import simulate
from tde_core.controller import TDEController
from tde_core.laws import default_params
from tde_core.laws import layout as ly
from tde_core.plausibility import InputCheck, validate_plausibility
from tde_core.scenarios import Scenario
from tde_core.trajectory import circle

GLITCH = 150  # the state that carries the glitch


@pytest.fixture(scope="module", params=["joint_ntsm", "afntsm"])
def run(request):
    return request.param, simulate(request.param, Scenario("2"), 0.4)


def _feed(variant, log, change=None, **limits):
    """The steps a fresh controller gives for the run's states (open loop), the state k changed by
    `change(k, theta, dtheta, effort, x)` when given."""
    core = TDEController(variant, default_params(variant), trajectory=circle(), **limits)
    steps = []
    for k in range(len(log.t)):
        state = [
            log.theta[k].copy(),
            log.dtheta[k].copy(),
            log.tau[k - 1] if k else np.zeros(2),
            None if variant == "joint_ntsm" else log.x_measured[k].copy(),
        ]
        if change is not None:
            change(k, state)
        steps.append(core.update(k * 1_000_000, *state))
    return core, steps


def _taus(steps):
    return np.array([s.tau if s.tau is not None else [np.nan, np.nan] for s in steps])


def test_a_one_sample_position_glitch_is_rejected_and_costs_one_state(run):
    variant, log = run

    def glitch(k, state):
        if k == GLITCH:
            state[0] += np.array([0.01, 0.0])

    core, steps = _feed(variant, log, glitch)
    assert "implausible state: joint position stepped by [0.01" in steps[GLITCH].rejected
    assert all(s.rejected is None for i, s in enumerate(steps) if i != GLITCH)
    _, clean = _feed(variant, log)
    after = slice(GLITCH + 1, None)
    gap = np.abs(_taus(steps)[after] - _taus(clean)[after]).max()
    print(f"{variant}: after the glitch, torques within {gap:.3g} N m of the run without it")
    assert gap < 5.0 and core.fault is None


@pytest.mark.parametrize(
    "what, value, message",
    [
        ("theta", [1e6, 0.0], "joint position [1000000.0, 0.0] rad outside the limits"),
        ("effort", [1e6, 0.0], "effort [1000000.0, 0.0] N m beyond effort_reading_limit [1000.0, 1000.0]"),
    ],
)
def test_an_absurd_position_or_effort_is_rejected(run, what, value, message):
    variant, log = run
    index = {"theta": 0, "effort": 2}[what]

    def absurd(k, state):
        if k == GLITCH:
            state[index] = np.array(value)

    core, steps = _feed(variant, log, absurd)
    assert message in steps[GLITCH].rejected
    assert core.fault is None and steps[GLITCH + 1].rejected is None


def test_a_pose_outlier_does_not_reach_the_adaptive_law():
    log = simulate("afntsm", Scenario("2"), 0.4)

    def outlier(k, state):
        if k == GLITCH:
            state[3] = state[3] + np.array([0.1, 0.0])

    core, steps = _feed("afntsm", log, outlier)
    assert "end-effector position" in steps[GLITCH].rejected and "pose_step_margin_m = 0.01 m" in steps[GLITCH].rejected
    clean_core, clean = _feed("afntsm", log)
    gap = np.abs(_taus(steps)[GLITCH + 1 :] - _taus(clean)[GLITCH + 1 :]).max()
    # the adaptive states (sigma, gamma) at the end: as in the run without the outlier
    adaptive = slice(ly.SIGMA, ly.GAMMA + ly.MAX_AXES * ly.N_SETS)
    drift = np.abs(core.law.D[adaptive] - clean_core.law.D[adaptive]).max()
    print(f"after the outlier: torques within {gap:.3g} N m, adaptive states within {drift:.3g}")
    assert gap < 5.0 and drift < 0.05 * np.abs(clean_core.law.D[adaptive]).max(), (gap, drift)


def test_a_torque_source_that_falls_back_says_so(run):
    variant, log = run

    def no_effort(k, state):
        if 100 <= k < 110:
            state[2] = np.array([np.nan, 1.0])

    _, steps = _feed(variant, log, no_effort)
    said = {k: s.torque_source for k, s in enumerate(steps) if s.torque_source}
    assert sorted(said) == [100, 110], said
    assert "no finite effort ([nan, 1.0]); tau(t-L) is the commanded torque" in said[100]
    assert "an effort again" in said[110]


def test_the_settings_are_checked():
    with pytest.raises(ValueError, match=r"position_min must be < position_max"):
        validate_plausibility({"position_min": [0.0, 0.0], "position_max": [1.0, 0.0]})
    with pytest.raises(ValueError, match=r"effort_reading_limit must be in \(0, 100000\]"):
        validate_plausibility({"effort_reading_limit": [1e308, 1.0]})
    with pytest.raises(ValueError, match=r"unknown plausibility setting\(s\) \['pose_margin'\]"):
        validate_plausibility({"pose_margin": 1.0})


def _accelerating_poses(t, accel=2.0):
    """An end effector starting at rest at (1, 1) and accelerating along x at `accel` m/s^2."""
    t = np.asarray(t, float)
    return np.stack([1.0 + 0.5 * accel * t * t, np.ones_like(t)], axis=-1)


def test_a_feedback_stall_shorter_than_the_time_step_limit_is_not_an_implausible_pose():
    """The controller starved for 130 ms (no state reached it) while the arm accelerated at
    2 m/s^2: the first pose after the gap is 17 mm from a constant-velocity prediction. It was
    rejected (pose_step_margin_m 1 cm), and so was every pose after it, each further from the
    stale prediction: a protective stop after hold_max_periods, seen on a loaded machine in
    test_lifecycle. The margin grows with the gap by pose_accel_max dt^2 / 2."""
    check = InputCheck(validate_plausibility({}))
    zero = np.zeros(2)
    times = [k * 1e-3 for k in range(100)] + [0.099 + 0.130 + k * 1e-3 for k in range(20)]
    for i, t in enumerate(times):
        x = _accelerating_poses(t)
        assert check.problem(round(t * 1e9), zero, zero, None, x) is None, (i, t)


def test_a_pose_that_jumps_and_stays_is_still_rejected_at_the_control_rate():
    """A tracker whose pose jumps by 2 cm and stays there: every state of the next 21 periods is
    rejected (the controller stops after hold_max_periods = 20), the margin's growth over 21 ms
    being 4.4 mm."""
    check = InputCheck(validate_plausibility({}))
    zero = np.zeros(2)
    for k in range(100):
        assert check.problem(k * 1_000_000, zero, zero, None, np.array([1.0, 1.0])) is None
    problems = [check.problem((100 + k) * 1_000_000, zero, zero, None, np.array([1.02, 1.0])) for k in range(21)]
    assert all(p and "end-effector position" in p for p in problems), problems


def test_the_pose_check_takes_every_task_axis():
    """An arm in space: a jump along z alone is a jump."""
    check = InputCheck(validate_plausibility({}))
    zero = np.zeros(2)
    for k in range(10):
        assert check.problem(k * 1_000_000, zero, zero, None, np.array([0.3, 0.0, 0.5])) is None
    problem = check.problem(10_000_000, zero, zero, None, np.array([0.3, 0.0, 0.55]))
    assert problem and "0.05 m from where its recent motion puts it" in problem, problem


TRACKER_PERIOD = 30  # [control periods] a motion-capture tracker at ~33 Hz, paired by sync latest


def test_a_tracker_at_its_own_rate_is_checked_on_its_own_stamps():
    """Found by review: the pose check predicted each pose at the state's stamp. With a tracker
    at 33 Hz whose newest pose serves 30 states (sync latest), the arm on the paper's circle
    (0.38 m/s) moves 11 mm between poses: each new pose was 11 mm off a prediction from two
    states that carried one pose (zero velocity), over the 1 cm margin, and so was every state
    after it, a protective stop after hold_max_periods. On the poses' own stamps it is none."""
    log = simulate("afntsm", Scenario("nominal"), 0.5)
    core = TDEController("afntsm", default_params("afntsm"), trajectory=circle())
    rejected = []
    for k in range(len(log.t)):
        j = k - k % TRACKER_PERIOD  # the newest pose: the tracker's sample at step j
        step = core.update(
            k * 1_000_000, log.theta[k], log.dtheta[k], log.tau[k - 1] if k else np.zeros(2),
            log.x_true[j].copy(), j * 1_000_000,
        )  # fmt: skip
        if step.rejected:
            rejected.append((k, step.rejected))
    assert not rejected, rejected[:3]


def test_a_pose_stamped_before_the_last_plausible_one_or_one_stamp_twice_is_rejected():
    check = InputCheck(validate_plausibility({}))
    zero = np.zeros(2)
    for k in range(10):
        assert check.problem(k * 1_000_000, zero, zero, None, np.array([1.0, 1.0]), (k - k % 5) * 1_000_000) is None
    older = check.problem(10_000_000, zero, zero, None, np.array([1.0, 1.0]), 4_000_000)
    assert older and "stamped 0.001 s before the last plausible one" in older, older
    moved = check.problem(10_000_000, zero, zero, None, np.array([1.001, 1.0]), 5_000_000)
    assert moved and "with the stamp of the last plausible pose" in moved, moved


def test_replay_of_a_bag_from_before_pose_accel_max_keeps_its_fixed_margin(tmp_path):
    """Found by review: a bag whose config has no pose_accel_max was made by a controller whose
    pose margin was fixed; replay gave it 20 m/s^2 and so accepted a pose the live controller
    had rejected (10.005 mm off its prediction against a 10 mm margin)."""
    from synthetic_bags import known_error_records
    from tde_analysis.bag import write_bag
    from tde_analysis.replay import counterfactual
    from tde_msgs_bridge import contract as c

    recs, _ = known_error_records(duration=0.3, stamped_commands=True)
    jumped = [r for r in recs if r[0] == c.EE_POSE][200][3]
    jumped.pose.position.x += 0.010005
    write_bag(tmp_path / "old", recs)
    r = counterfactual(tmp_path / "old", "task_ntsm", {})
    assert list(r["stamps_ns"]).count(None) == 1, "the jumped pose was not answered with the safe command"


def _at_rest(check, states=120, pose=(1.0, 1.0)):
    """A tracker at TRACKER_PERIOD of an arm at rest, paired by sync latest: states 0..states-1."""
    zero = np.zeros(2)
    for k in range(states):
        j = k - k % TRACKER_PERIOD
        assert check.problem(k * 1_000_000, zero, zero, None, np.array(pose), j * 1_000_000) is None, k


def test_a_pose_stamped_ahead_of_its_states_gets_no_wider_margin():
    """Found by review: the margin grew with the gap between the poses' own stamps alone, so one
    tracker sample 8 cm off, stamped 95 ms ahead (within sync latest's pose_max_age_s of its
    state), got 0.17 m and was taken, then served the law for a tracker period. The margin's
    time is at most the states' time since the last plausible pose."""
    check = InputCheck(validate_plausibility({}))
    _at_rest(check)
    zero = np.zeros(2)
    ahead = check.problem(120_000_000, zero, zero, None, np.array([1.08, 1.0]), 215_000_000)
    assert ahead and "0.08 m from where its recent motion puts it" in ahead, ahead
    assert check.problem(121_000_000, zero, zero, None, np.array([1.0, 1.0]), 120_000_000) is None


@pytest.mark.parametrize("which", ["theta", "dtheta", "x"])
def test_a_non_finite_state_is_rejected_and_not_remembered(which):
    """Found by review: NaN passed every comparison, so a NaN state was remembered as plausible
    and the next outliers were judged against it (a 5 cm pose jump was taken)."""
    check = InputCheck(validate_plausibility({}))
    _at_rest(check, 30)
    state = {"theta": np.zeros(2), "dtheta": np.zeros(2), "x": np.array([1.0, 1.0])}
    state[which] = state[which].copy()
    state[which][0] = np.nan
    problem = check.problem(30_000_000, state["theta"], state["dtheta"], None, state["x"], 30_000_000)
    assert problem and problem.startswith("non-finite state") and "nan" in problem, problem
    zero = np.zeros(2)
    jump = check.problem(31_000_000, zero, zero, None, np.array([1.05, 1.0]), 31_000_000)
    assert jump and "end-effector position" in jump, jump


@pytest.mark.parametrize("stamp", [float("nan"), float("inf"), "soon"])
def test_a_pose_stamp_that_is_no_number_of_nanoseconds_is_rejected(stamp):
    check = InputCheck(validate_plausibility({}))
    zero = np.zeros(2)
    problem = check.problem(1_000_000, zero, zero, None, np.array([1.0, 1.0]), stamp)
    assert problem and "pose stamp" in problem and "nanoseconds" in problem, problem


def test_the_margin_message_squares_the_time():
    check = InputCheck(validate_plausibility({}))
    _at_rest(check, 31)
    zero = np.zeros(2)
    problem = check.problem(31_000_000, zero, zero, None, np.array([1.05, 1.0]), 31_000_000)
    assert "x (0.001 s)^2 / 2" in problem, problem
