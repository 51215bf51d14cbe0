"""Bounded input: a JointState with more names than max_joints is rejected before any work, and
nothing the controller keeps grows with what a publisher sends."""

import select
import subprocess
import time

import pytest

from ros_helpers import program, start_controller, stop
from tde_msgs_bridge import contract as c


def _rss_mb(pid) -> float:
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    raise AssertionError("no VmRSS")


def _wait_for_line(proc, line, timeout, log):
    ready, _, _ = select.select([proc.stdout], [], [], timeout)
    got = proc.stdout.readline().strip() if ready else None
    assert got == line, (got, log.read_text()[-2000:])


def test_too_many_joint_names_are_rejected_and_memory_stays_bounded(ros_env, controller_counts, tmp_path):
    env = ros_env()
    log = tmp_path / "controller.log"
    ctl = start_controller(
        env, log, "joint_ntsm", "state_timeout_s:=0.0", "input_queue_depth:=100", "hold_max_periods:=1000"
    )
    # 25 messages first: rclpy's deserialisation and the allocator reach their high-water mark (with
    # the controller's 1 Hz /diagnostics timer between messages it takes up to 20; after it the
    # resident size stays flat, within 0.1 MB over 60 more); then 40, the resident size measured
    # before and after them
    flood_log, flood = tmp_path / "flood.log", None
    try:
        flood = subprocess.Popen(
            program("flood_joint_names", 300000, 25, 40),
            env=env,
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=open(flood_log, "w"),
            text=True,
            start_new_session=True,
        )
        _wait_for_line(flood, "sent 25", 120, flood_log)
        before = _rss_mb(ctl.pid)
        flood.stdin.write("go\n")
        flood.stdin.flush()
        _wait_for_line(flood, "sent 40", 300, flood_log)
        assert flood.wait(30) == 0, flood_log.read_text()
        time.sleep(0.5)
        after = _rss_mb(ctl.pid)
    finally:
        if flood is not None:
            stop(flood)
        assert stop(ctl) == 0
    # one message held as Python objects (300 000 names and 600 000 floats) is about 25 MB: the
    # bound is three of them (one being decoded as the size is read, and the allocator's
    # high-water mark moving with the load on the machine, which took the growth to 32 MB in a
    # full test run), where keeping the 40 messages would take it past 1 GB
    assert after - before < 80.0, (before, after)
    counts = controller_counts()
    assert counts["bad_input"] == 25 + 40 and counts["updates"] == 0, counts
    assert "joint state has 300000 names, more than max_joints = 64" in log.read_text()


def test_joint_state_arrays_checks_the_name_count_first():
    class Msg:
        name = ["a"] * 100  # duplicates too, but the count is what is said
        position = velocity = effort = []

    with pytest.raises(ValueError, match="joint state has 100 names, more than max_joints = 64"):
        c.joint_state_arrays(Msg(), ("a", "b"))
    assert c.joint_state_arrays(
        type("M", (), {"name": ["j2", "j1"], "position": [2.0, 1.0], "velocity": [0.0, 0.0], "effort": []})(),
        ("j1", "j2"),
    )[0].tolist() == [1.0, 2.0]
