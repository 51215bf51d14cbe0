"""The real-time stepping policy of a simulated arm, ROS-free: when to step and on which command.

A real arm does not pause, so simulated time keeps to the wall clock. At each tick of the period:
- behind the tick by more than `max_lag` (the process was stalled for long): resync the clock to
  now and count an overrun; the arm loses that time, as MuJoCo's `simulate` does;
- behind by more than a period: step at once (a catch-up step), so that simulated time gets back
  onto the wall clock;
- a step with no new command since the last one is late, and runs on the command held;
- with no valid command for `command_timeout` the torque is zero (a driver's command timeout).

The simulator node drives it with the wall clock; the tests drive it with a made-up one.
"""

from __future__ import annotations

import numpy as np

ON_TIME, CATCH_UP, RESYNC = "on time", "catch up", "resync"


class RealTimeStepping:
    """The policy's state: the next tick, and the counts of late, timed-out, caught-up and resynced
    steps (in `counts`, a dict it adds to: the simulator's own, so its reports carry them)."""

    def __init__(self, period: float, max_lag: float, command_timeout: float, counts: dict | None = None) -> None:
        self.period, self.max_lag, self.command_timeout = float(period), float(max_lag), float(command_timeout)
        self.counts = counts if counts is not None else {}
        for key in ("late", "timeouts", "overruns", "caught_up"):
            self.counts.setdefault(key, 0)
        self.next_tick: float | None = None

    def start(self, now: float) -> None:
        """The clock starts at `now` (the first state was answered)."""
        self.next_tick = now

    def advance(self) -> float:
        """The wall time of the next tick."""
        self.next_tick += self.period
        return self.next_tick

    def at_tick(self, now: float) -> str:
        """Where the loop stands at the tick it waited for, at wall time `now` (>= the tick):
        ON_TIME, CATCH_UP (step at once), or RESYNC (the clock restarts at `now`)."""
        lag = now - self.next_tick
        if lag > self.max_lag:
            self.counts["overruns"] += 1
            self.next_tick = now
            return RESYNC
        if lag > self.period:
            self.counts["caught_up"] += 1
            return CATCH_UP
        return ON_TIME

    def command(self, now: float, got_new: bool, last_command_time: float | None, held: np.ndarray) -> np.ndarray:
        """The torque of this step: `held` (the last valid command), counted late when no new command
        came since the last step; zero when none came for `command_timeout` (or none ever)."""
        if not got_new:
            self.counts["late"] += 1
        if last_command_time is None or now - last_command_time > self.command_timeout:
            self.counts["timeouts"] += 1
            return np.zeros_like(held)
        return held
