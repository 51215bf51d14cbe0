"""The simulator's real-time stepping policy, without DDS: catch-up after a stall, one resync
beyond max_lag_s, late and timed-out commands (tde_core.stepping)."""

import numpy as np

from tde_core.stepping import CATCH_UP, ON_TIME, RESYNC, RealTimeStepping

PERIOD = 0.001


def run(ticks, stall_at=None, stall_s=0.0, max_lag=0.1):
    """Drive the policy over `ticks` ticks with a made-up wall clock: the loop waits for each tick,
    steps take no time, and the process is stalled for `stall_s` before tick `stall_at`."""
    policy = RealTimeStepping(PERIOD, max_lag, command_timeout=0.1)
    now = 0.0
    policy.start(now)
    seen = []
    for k in range(ticks):
        tick = policy.advance()
        now = max(now, tick)  # the loop waits for the tick
        if k == stall_at:
            now += stall_s
        seen.append(policy.at_tick(now))
    return policy, seen, now


def test_a_40_ms_stall_is_caught_up_in_40_steps_at_once():
    policy, seen, now = run(300, stall_at=100, stall_s=0.0405)
    assert policy.counts["caught_up"] == 40 and policy.counts["overruns"] == 0
    assert seen[100:140] == [CATCH_UP] * 40 and set(seen[140:]) == {ON_TIME}
    assert abs(policy.next_tick - now) < PERIOD  # simulated time is back on the wall clock


def test_a_stall_beyond_max_lag_is_one_resync():
    policy, seen, now = run(300, stall_at=100, stall_s=0.150)
    assert policy.counts["overruns"] == 1 and policy.counts["caught_up"] == 0
    assert seen.count(RESYNC) == 1 and seen[100] == RESYNC and set(seen[101:]) == {ON_TIME}
    # the arm lost those 150 ms: the clock restarted at the stall's end
    assert policy.next_tick == now


def test_no_stall_no_count():
    policy, seen, _ = run(1000)
    assert set(seen) == {ON_TIME} and policy.counts == {"late": 0, "timeouts": 0, "overruns": 0, "caught_up": 0}


def test_late_and_timed_out_commands():
    counts = {"commands": 7}
    policy = RealTimeStepping(PERIOD, 0.1, command_timeout=0.1, counts=counts)
    held = np.array([1.5, -2.0])
    assert policy.command(10.0, True, 9.999, held) is held and counts["late"] == 0
    np.testing.assert_array_equal(policy.command(10.0, False, 9.95, held), held)  # late: the held command
    assert counts["late"] == 1 and counts["timeouts"] == 0
    np.testing.assert_array_equal(policy.command(10.0, False, 9.85, held), [0.0, 0.0])  # none for 0.15 s
    np.testing.assert_array_equal(policy.command(10.0, False, None, held), [0.0, 0.0])  # none ever
    assert counts == {"commands": 7, "late": 3, "timeouts": 2, "overruns": 0, "caught_up": 0}
