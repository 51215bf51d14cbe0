"""The controller's watchdog (issue 7): no fresh state -> the safe command; fresh data -> a clean
restart without a torque spike."""
import json
import subprocess
import sys

import numpy as np

from ros_helpers import controller_counts, start_controller, stop

DRIVER = r"""
import json, sys, time
import numpy as np
import rclpy
from tde_core.kinematics import forward_kinematics, inverse_kinematics
from tde_msgs_bridge import contract as c
from sensor_msgs.msg import JointState
from geometry_msgs.msg import PoseStamped
from std_msgs.msg import Float64MultiArray
rclpy.init()
node = rclpy.create_node("driver")
q = c.data_qos()
pjs = node.create_publisher(JointState, c.JOINT_STATES, q)
pps = node.create_publisher(PoseStamped, c.EE_POSE, q)
got = []
node.create_subscription(Float64MultiArray, c.COMMANDS, lambda m: got.append((time.monotonic(), list(m.data))), q)
while pjs.get_subscription_count() < 1:
    rclpy.spin_once(node, timeout_sec=0.05)
time.sleep(1.0)
theta = inverse_kinematics([1.0, 1.2], [1.6, 1.0])
marks = {}
k = 0
def send(seconds):
    global k
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        effort = got[-1][1] if got else [0.0, 0.0]
        pps.publish(c.pose_msg(k, 5_000_000, forward_kinematics([1.0, 1.2], theta)))
        pjs.publish(c.joint_state_msg(k, 5_000_000, theta, [0.0, 0.0], effort))
        k += 1
        t_next = time.monotonic() + 0.005
        while time.monotonic() < t_next:
            rclpy.spin_once(node, timeout_sec=0.001)
send(1.0)
marks["pause"] = time.monotonic()
end = time.monotonic() + 1.0
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.01)
marks["resume"] = time.monotonic()
send(0.5)
end = time.monotonic() + 0.3
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.01)
print(json.dumps({"got": got, "marks": marks}), flush=True)
rclpy.shutdown()
"""


def test_watchdog_sends_safe_command_and_restarts_cleanly(ros_env, tmp_path):
    env = ros_env(195)
    log = tmp_path / "controller.log"
    ctl = start_controller(env, log, "task_ntsm", "state_timeout_s:=0.2", "on_bad_input:=hold")
    try:
        r = subprocess.run([sys.executable, "-c", DRIVER], env=env, capture_output=True, text=True, timeout=60)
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
    during = tau[(t > marks["pause"] + 0.25) & (t < marks["resume"])]
    after = tau[t > marks["resume"] + 0.01]
    assert len(before) > 100 and len(during) > 5 and len(after) > 50
    np.testing.assert_array_equal(during, np.tile(before[-1], (len(during), 1)))   # hold: the last command
    # no spike: the first commands after the restart stay near the held torque
    assert np.max(np.abs(after[:5] - before[-1])) < 0.5 * np.max(np.abs(before[-1])) + 1.0
    counts = controller_counts(log)
    assert counts["watchdog"] >= 5 and counts["restarts"] == 1
    assert "no fresh state for 0.2 s" in log.read_text()
