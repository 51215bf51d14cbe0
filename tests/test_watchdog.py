"""The controller's watchdog: no fresh state -> a protective stop (the torque being applied ramps to
zero over safe_ramp_s, then no command at all, so the driver's own command timeout fires), never an
open-loop hold; states that come back are not answered until ~/reset; after the reset the law
restarts with no torque spike."""

import json
import subprocess

import numpy as np

from ros_helpers import program, start_controller, stop


def test_watchdog_ramps_to_zero_stops_and_needs_a_reset(ros_env, controller_counts, tmp_path):
    env = ros_env()
    log = tmp_path / "controller.log"
    ctl = start_controller(
        env,
        log,
        "task_ntsm",
        "state_timeout_s:=0.2",
        "on_bad_input:=hold",
        "safe_ramp_s:=0.3",
        # the driver holds the arm still while x_d goes round: 0.5 m off after ~2.8 s
        "max_tracking_error_m:=5.0",
    )
    try:
        r = subprocess.run(program("watchdog_driver"), env=env, capture_output=True, text=True, timeout=60)
        assert r.returncode == 0, r.stderr
    finally:
        assert stop(ctl) == 0
    doc = json.loads(r.stdout.strip().splitlines()[-1])
    got, marks = doc["got"], doc["marks"]
    t = np.array([g[0] for g in got])
    tau = np.array([g[1] for g in got])
    # The answer to the last state may arrive just after the pause began (a slow step); the watchdog
    # speaks only 0.2 s after that state, so everything before pause + 0.15 s is the law's.
    before = tau[t < marks["pause"] + 0.15]
    ramp = tau[(t > marks["pause"] + 0.15) & (t < marks["resume"])]
    stopped = tau[(t > marks["pause"] + 0.15 + 0.3 + 0.2) & (t < marks["reset"])]
    after = tau[t > marks["reset"] + 0.01]
    assert len(before) > 100 and len(after) > 50
    assert len(stopped) == 0, stopped  # after the ramp: no command, whatever states came in
    # the ramp: from the last command down to zero, at about the control rate (1 kHz) for 0.3 s
    assert len(ramp) > 100, len(ramp)
    norms = np.abs(ramp).max(axis=1)
    assert norms[0] <= np.abs(before[-1]).max() + 1e-9 and np.all(np.diff(norms) <= 1e-12)
    np.testing.assert_array_equal(ramp[-1], [0.0, 0.0])
    assert np.abs(before[-1]).max() > 1.0  # there was a torque to take down
    assert marks["reset_answer"] == [True, "re-armed"]
    # no spike: the first commands after the reset stay near the measured (last applied, zero) torque
    assert np.max(np.abs(after[:5])) < 0.5 * np.max(np.abs(before[-1])) + 1.0
    counts = controller_counts()
    # the pause (and, when the controller is stopped over 0.2 s after the driver, its end): each a
    # fault of the watchdog
    assert counts["watchdog"] == counts["faults"] >= 1 and counts["restarts"] == 1, counts
    assert counts["ignored_stopped"] > 50, counts
    text = log.read_text()
    assert "protective stop: no fresh state for 0.2 s (state_timeout_s)" in text and "[ERROR]" in text
    health = [h for i, h in enumerate(doc["health"]) if i == 0 or h != doc["health"][i - 1]]  # the changes
    first = next(i for i, h in enumerate(health) if h.startswith("protective stop: no fresh state"))
    assert health[first + 1] == "running", health  # the reset


def test_the_end_of_a_real_time_run_is_no_fault(ros_env, controller_counts, tmp_path):
    """The simulator's final status ends its run: the states stop, and the watchdog takes that for
    no fault (before, every real-time run ended in a stale-state stop)."""
    from ros_helpers import exe, start, wait_for_text

    env = ros_env()
    ctl = start_controller(env, tmp_path / "ctl.log", "task_ntsm")
    sim = start(
        [
            exe("tde_sim_node", "simulator"),
            "--ros-args",
            "-p",
            "duration_s:=1.0",
            "-p",
            "lockstep:=false",
            "-p",
            "startup_settle_s:=0.2",
        ],
        env,
        tmp_path / "sim.log",
    )
    try:
        assert sim.wait(60) == 0, (tmp_path / "sim.log").read_text()[-2000:]
        assert wait_for_text(tmp_path / "ctl.log", "finished: no more states expected", timeout=10)
        import time

        time.sleep(1.0)  # four times state_timeout_s
    finally:
        stop(ctl)
    log = (tmp_path / "ctl.log").read_text()
    assert "protective stop" not in log, log[-2000:]
    assert controller_counts()["watchdog"] == 0


def test_a_controller_fault_ends_a_lock_step_run(ros_env, tmp_path):
    """In lock-step the next step waits for a command, which a stopped controller does not send:
    the simulator ends the run with an error naming the controller's fault instead of waiting."""
    from ros_helpers import exe, start

    env = ros_env()
    ctl = start_controller(
        env,
        tmp_path / "ctl.log",
        "task_ntsm",
        "state_timeout_s:=0.0",
        "effort_limit:=[1.0, 1.0]",
        "max_saturation_s:=0.0",
    )
    sim = start(
        [exe("tde_sim_node", "simulator"), "--ros-args", "-p", "duration_s:=5.0", "-p", "startup_settle_s:=0.2"],
        env,
        tmp_path / "sim.log",
    )
    try:
        assert sim.wait(60) == 1
    finally:
        stop(sim)
        stop(ctl)
    text = (tmp_path / "sim.log").read_text()
    assert "/controller: protective stop: torque at the effort limit [1.0, 1.0] N m" in text, text[-2000:]
    assert "the lock-step run ends" in text
