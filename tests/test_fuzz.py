"""Garbage on the controller's and the simulator's inputs (issue 7): neither crashes, every bad
message is counted, no non-finite torque is ever published."""

import json
import re
import subprocess

from ros_helpers import exe, program, start, start_controller, stop


def _fuzz(env, target, seconds, clamped_every=10):
    """Garbage for `seconds` (a message every ~4 ms); to the simulator, every `clamped_every`-th
    step also a valid command beyond the effort limit (0: none)."""
    r = subprocess.run(
        program("fuzzer", target, seconds, clamped_every),
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_fuzzing_the_controller(ros_env, controller_counts, tmp_path):
    env = ros_env()
    log = tmp_path / "controller.log"
    # input_queue_depth 1000: with the default 1 DDS may drop a message before the controller sees
    # it (newest-state semantics), and a dropped message cannot be counted.
    ctl = start_controller(env, log, "afntsm", "state_timeout_s:=0.0", "input_queue_depth:=1000")
    try:
        # 10 s: some 2000 states, so that answering those after the stop would break the bound on
        # the commands below even when this VM slows the fuzzer down
        res = _fuzz(env, "controller", 10.0)
        assert ctl.poll() is None, "the controller crashed"
    finally:
        rc = stop(ctl)
    assert rc == 0
    counts = controller_counts()
    sent = res["bad"]["joint_states"] + res["bad"]["ee_pose"]
    assert counts["bad_input"] == sent, (counts, res)  # every bad message counted
    assert counts["updates"] == 0
    # the first hold_max_periods (20) answered with the safe command (hold), then a protective
    # stop: the torque ramps to zero and nothing more is sent, however much garbage comes
    assert counts["safe_commands"] == 20 and counts["faults"] == 1, counts
    assert 20 < res["commands_seen"] < 20 + 1000, res
    assert "protective stop: 21 inputs in a row rejected (hold_max_periods = 20)" in log.read_text()
    assert res["nonfinite_seen"] == 0


def _final_counts(log):
    text = log.read_text()
    return json.loads(re.findall(r"(?:finished|error): \d+ states published, (\{.*\})", text)[-1].replace("'", '"'))


def test_fuzzing_the_simulator(ros_env, tmp_path):
    env = ros_env()
    log = tmp_path / "simulator.log"
    sim = start(
        [
            exe("tde_sim_node", "simulator"),
            "--ros-args",
            "-p",
            "lockstep:=false",
            "-p",
            "duration_s:=10.0",  # outlasts the fuzzer's 1.5 s wait and 6 s of garbage
            "-p",
            "startup_settle_s:=0.2",
        ],
        env,
        log,
    )
    try:
        res = _fuzz(env, "simulator", 6.0)  # some 1300 commands, each kind hundreds of times
        assert sim.wait(60) is not None
    finally:
        stop(sim)
    text = log.read_text()
    final = _final_counts(log)
    assert sim.returncode == 0, text[-2000:]  # ran to the end: no crash, no blow-up
    assert final["rejected"] == res["bad"]["commands"]  # every bad command counted
    assert final["clamped"] >= 1


def test_rejected_commands_do_not_hold_off_the_command_timeout(ros_env, tmp_path):
    """Only garbage from the 'controller': the simulator holds no torque from it, and with no valid
    command for command_timeout_s it applies zero torque, step after step, counted as timeouts."""
    env = ros_env()
    log = tmp_path / "simulator.log"
    sim = start(
        [
            exe("tde_sim_node", "simulator"),
            "--ros-args",
            "-p",
            "lockstep:=false",
            "-p",
            "duration_s:=2.0",
            "-p",
            "startup_settle_s:=0.2",
        ],
        env,
        log,
    )
    try:
        # garbage from 1.5 s after the two have matched to 4.5 s: past the run's end (2.2 s)
        _fuzz(env, "simulator", seconds=3.0, clamped_every=0)
        assert sim.wait(60) == 0, log.read_text()[-2000:]
    finally:
        stop(sim)
    final = _final_counts(log)
    assert final["rejected"] > 100 and final["commands"] == final["rejected"], final
    assert final["timeouts"] >= 1900, final  # of 2000 steps: all but none
