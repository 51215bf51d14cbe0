"""Garbage on the controller's and the simulator's inputs (issue 7): neither crashes, every bad
message is counted, no non-finite torque is ever published."""

import json
import re
import subprocess
import sys

from ros_helpers import controller_counts, exe, start, start_controller, stop

FUZZER = r"""
import json, math, sys, time
import numpy as np
import rclpy
from rclpy.qos import QoSProfile, HistoryPolicy, ReliabilityPolicy
from sensor_msgs.msg import JointState
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import Float64MultiArray
target, seconds, clamped_every = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
rclpy.init()
node = rclpy.create_node("fuzzer")
q = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE, depth=1000)
rng = np.random.default_rng(7)
bad = {"joint_states": 0, "ee_pose": 0, "commands": 0}
nonfinite_seen = [0]
commands_seen = [0]
def on_cmd(m):
    commands_seen[0] += 1
    if not all(math.isfinite(v) for v in m.data):
        nonfinite_seen[0] += 1
if target == "controller":
    pjs = node.create_publisher(JointState, "/joint_states", q)
    pps = node.create_publisher(PoseStamped, "/ee_pose", q)
    node.create_subscription(Float64MultiArray, "/effort_controller/commands", on_cmd, q)
    while pjs.get_subscription_count() < 1:
        rclpy.spin_once(node, timeout_sec=0.05)
else:
    pcmd = node.create_publisher(Float64MultiArray, "/effort_controller/commands", q)
    node.create_subscription(JointState, "/joint_states", lambda m: None, q)
    node.create_subscription(PoseStamped, "/ee_pose", lambda m: None, q)
    node.create_subscription(PoseStamped, "/sim/ee_pose_true", lambda m: None, q)
    while pcmd.get_subscription_count() < 1:
        rclpy.spin_once(node, timeout_sec=0.05)
time.sleep(1.5)
GARBAGE = [float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 0.0, 1.0]
t_end = time.monotonic() + seconds
k = 0
while time.monotonic() < t_end:
    k += 1
    n = int(rng.integers(0, 5))
    vals = [float(rng.choice(GARBAGE)) if rng.random() < 0.5 else float(rng.normal()) for _ in range(n)]
    if target == "controller":
        m = JointState()
        m.header.stamp.sec, m.header.stamp.nanosec = k // 1000, (k % 1000) * 1_000_000
        kind = k % 4
        if kind == 0:
            m.name, m.position, m.velocity = ["joint1", "wrist"], [0.1, 0.2], [0.0, 0.0]          # wrong name
        elif kind == 1:
            m.name, m.position, m.velocity = ["joint1", "joint2"], vals[:1], [0.0, 0.0]            # wrong length
        else:
            m.name, m.position, m.velocity = ["joint2", "joint1"], [float("nan"), 1.0], [0.0, float("inf")]
        pjs.publish(m)
        bad["joint_states"] += 1
        p = PoseStamped()
        p.pose.position.x, p.pose.position.y = float("nan"), 1e308
        pps.publish(p)
        bad["ee_pose"] += 1
    else:
        c = Float64MultiArray()
        c.data = vals if n != 2 else [vals[0], float("nan")]
        pcmd.publish(c)
        bad["commands"] += 1
        if clamped_every and k % clamped_every == 0:
            c2 = Float64MultiArray(); c2.data = [1e9, -1e9]   # finite but beyond the limit: clamped
            pcmd.publish(c2)
    rclpy.spin_once(node, timeout_sec=0.0)
    time.sleep(0.004)
t_drain = time.monotonic() + 1.0
while time.monotonic() < t_drain:
    rclpy.spin_once(node, timeout_sec=0.05)
print(json.dumps({"bad": bad, "commands_seen": commands_seen[0], "nonfinite_seen": nonfinite_seen[0]}), flush=True)
rclpy.shutdown()
"""


def _fuzz(env, target, seconds=10.0, clamped_every=10):
    """Garbage for `seconds`; to the simulator, every `clamped_every`-th step also a valid command
    beyond the effort limit (0: none)."""
    r = subprocess.run(
        [sys.executable, "-c", FUZZER, target, str(seconds), str(clamped_every)],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_fuzzing_the_controller(ros_env, tmp_path):
    env = ros_env(191)
    log = tmp_path / "controller.log"
    # input_queue_depth 1000: with the default 1 DDS may drop a message before the controller sees
    # it (newest-state semantics), and a dropped message cannot be counted.
    ctl = start_controller(env, log, "afntsm", "state_timeout_s:=0.0", "input_queue_depth:=1000")
    try:
        res = _fuzz(env, "controller")
        assert ctl.poll() is None, "the controller crashed"
    finally:
        rc = stop(ctl)
    assert rc == 0
    counts = controller_counts(log)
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
    env = ros_env(192)
    log = tmp_path / "simulator.log"
    sim = start(
        [
            exe("tde_sim_node", "simulator"),
            "--ros-args",
            "-p",
            "lockstep:=false",
            "-p",
            "duration_s:=14.0",
            "-p",
            "startup_settle_s:=0.2",
        ],
        env,
        log,
    )
    try:
        res = _fuzz(env, "simulator")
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
    env = ros_env(157)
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
        _fuzz(env, "simulator", seconds=6.0, clamped_every=0)  # outlasts the run
        assert sim.wait(60) == 0, log.read_text()[-2000:]
    finally:
        stop(sim)
    final = _final_counts(log)
    assert final["rejected"] > 100 and final["commands"] == final["rejected"], final
    assert final["timeouts"] >= 1900, final  # of 2000 steps: all but none
