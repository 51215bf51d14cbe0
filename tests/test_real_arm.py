"""A real arm's driver in place of the simulator: states stamped with wall-clock time."""

import json
import subprocess

import numpy as np
import pytest

from ros_helpers import exe, program, start, start_controller, stop, wait_for_text
from tde_core.closed_loop import simulate
from tde_core.scenarios import Scenario
from tde_core.timebase import time_origin_ns

WALL_CLOCK_NS = 1_765_000_000 * 1_000_000_000  # December 2025


def _drive(env, log, offset_ns, readers=1):
    """The commands answering `log`'s states, sent once `readers` subscribers listen to them."""
    r = subprocess.run(
        program("replay_driver", offset_ns, readers),
        input=json.dumps(
            {
                "theta": log.theta.tolist(),
                "dtheta": log.dtheta.tolist(),
                "x": log.x_measured.tolist(),
                "tau": log.tau.tolist(),
            }
        ),
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    return np.array(json.loads(r.stdout.strip().splitlines()[-1]))


@pytest.mark.parametrize(
    "offset_ns, trajectory_time, same",
    [
        (WALL_CLOCK_NS, "auto", True),  # wall-clock stamps: time from the first state
        (0, "auto", True),  # a run's own time from 0: the stamps are the time
        (WALL_CLOCK_NS + 123_456, "since_first_state", True),
        (WALL_CLOCK_NS, "stamp", False),  # x_d(t) at t = 1.765e9 s: another point on the circle
    ],
)
def test_the_controller_on_wall_clock_stamps(ros_env, tmp_path, offset_ns, trajectory_time, same):
    """Fed the states of an in-process run, the controller answers with that run's torques, bit for
    bit, whatever the stamps' origin, when its time starts at the first state."""
    log = simulate("task_ntsm", Scenario(), 0.2)
    env = ros_env()
    ctl = start_controller(
        env, tmp_path / "controller.log", "task_ntsm", "state_timeout_s:=0.0", f"trajectory_time:={trajectory_time}"
    )
    try:
        commands = _drive(env, log, offset_ns)
    finally:
        stop(ctl)
    assert commands.shape == log.tau.shape
    assert np.array_equal(commands, log.tau) == same


def test_counterfactual_replay_of_a_wall_clock_bag(ros_env, tmp_path):
    """The controller records its time origin; replaying its bag offline runs the law on the same
    times and gives its commands again."""
    from tde_analysis.replay import counterfactual

    log = simulate("task_ntsm", Scenario(), 0.2)
    env = ros_env()
    rec = start(
        [exe("tde_msgs_bridge", "recorder"), "--ros-args", "-p", f"out:={tmp_path / 'bag'}"],
        env,
        tmp_path / "recorder.log",
    )
    ctl = None
    try:
        assert wait_for_text(tmp_path / "recorder.log", "recording"), (tmp_path / "recorder.log").read_text()
        ctl = start_controller(env, tmp_path / "controller.log", "task_ntsm", "state_timeout_s:=0.0")
        _drive(env, log, WALL_CLOCK_NS, readers=2)  # the controller and the recorder
    finally:
        for p in (ctl, rec):
            if p is not None:
                stop(p)
    same = counterfactual(tmp_path / "bag", "task_ntsm", {})
    assert same["compared"] == same["steps"] == 201 and same["max_rel_diff"] <= 1e-9, same
    stamped = counterfactual(tmp_path / "bag", "task_ntsm", {"trajectory_time": "stamp"})
    assert stamped["max_rel_diff"] > 1e-3


def test_time_origin_rule():
    assert time_origin_ns("auto", 5 * 10**9) == 0
    assert time_origin_ns("auto", WALL_CLOCK_NS) == WALL_CLOCK_NS
    assert time_origin_ns("since_first_state", 5 * 10**9) == 5 * 10**9
    assert time_origin_ns("stamp", WALL_CLOCK_NS) == 0
    with pytest.raises(ValueError, match="trajectory_time must be one of auto, stamp, since_first_state; got 'wall'"):
        time_origin_ns("wall", 0)


def test_a_real_arm_style_run_is_recorded_with_the_defaults_and_scored(ros_env, tmp_path):
    """Wall-clock stamps, other joint names in another order, a 200 Hz tracker (sync:=latest), the
    recorder with its defaults: the bag scores from /ee_pose (its /sim/ee_pose_true is registered
    and empty), every torque paired by stamp, and tracks as the in-process loop does."""
    from tde_analysis.score import score_bag

    env = ros_env()
    rec = start(
        [exe("tde_msgs_bridge", "recorder"), "--ros-args", "-p", f"out:={tmp_path / 'bag'}"],
        env,
        tmp_path / "recorder.log",
    )
    ctl = start_controller(env, tmp_path / "controller.log", "afntsm", "joints:=[shoulder, elbow]", "sync:=latest")
    try:
        r = subprocess.run(
            program("arm_driver", 3000, WALL_CLOCK_NS),
            env=env,
            capture_output=True,
            text=True,
            timeout=180,
        )
        assert r.returncode == 0 and "done" in r.stdout, (
            r.stdout + r.stderr + (tmp_path / "controller.log").read_text()[-1500:]
        )
    finally:
        stop(ctl)
        stop(rec)
    s = score_bag(tmp_path / "bag", window=(0.0, 3.0))
    assert s["x_source"] == "/ee_pose" and s["tau_source"] == "/tde/command_stamped"
    assert s["samples_total"] == 3000 and s["tau_paired"] == 3000, (s["samples_total"], s["tau_paired"])
    assert not s["partial"] and s["t0_ns"] == WALL_CLOCK_NS
    assert s["seed"] is None and not s["simulator"]  # no simulator: a report says so, names no seed
    inproc = simulate("afntsm", Scenario(), 3.0)
    reference = float(np.max(inproc.error_norm))
    print(
        f"MAX over 3 s: {s['metrics']['max'] * 1e3:.2f} mm on the arm with a 200 Hz pose, "
        f"{reference * 1e3:.2f} mm in-process with a 1 kHz pose"
    )
    assert s["metrics"]["max"] < 3.0 * reference
