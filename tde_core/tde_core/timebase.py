"""The controller's time from the states' stamps: a simulator stamps its run's time from 0, a real
arm's driver the wall clock."""

from __future__ import annotations

from .validation import require_choice

# A stamp over 1e6 s (11.6 days) is wall-clock time, seconds since 1970 (a real arm's driver): no
# simulated run starts there, and wall-clock time has been past it since January 1970.
WALL_CLOCK_STAMP_NS = 1_000_000 * 1_000_000_000
TRAJECTORY_TIMES = ("auto", "stamp", "since_first_state")


def is_wall_clock_stamp(ns: int) -> bool:
    return ns > WALL_CLOCK_STAMP_NS


def time_origin_ns(trajectory_time: str, first_ns: int) -> int:
    """Where the controller's time (the reference x_d(t), the law's t) starts, in stamp ns:
    `stamp`: 0, the stamps are the run's time (a simulator, sim time); `since_first_state`: the
    first state's stamp; `auto`: the first state's stamp when it is wall-clock time, else 0."""
    require_choice("trajectory_time", trajectory_time, TRAJECTORY_TIMES)
    if trajectory_time == "since_first_state" or (trajectory_time == "auto" and is_wall_clock_stamp(first_ns)):
        return int(first_ns)
    return 0
