"""Garbage on the inputs of TARGET (controller or simulator) for SECONDS (tests/test_fuzz.py), then
one JSON line: {"bad": messages sent per topic, "commands_seen": commands heard, "nonfinite_seen":
those with a non-finite value}.

To the controller: joint states with a wrong name, a wrong length or non-finite values, and
non-finite poses; commands are listened to. To the simulator: commands of random length with
NaN, inf and huge values, and, every CLAMPED_EVERY-th step (0: never), a finite command beyond
the effort limit (clamped). Random numbers from seed 7, a message every ~4 ms.

    python fuzzer.py TARGET SECONDS CLAMPED_EVERY
"""

import json
import math
import sys
import time

GARBAGE = [float("nan"), float("inf"), -float("inf"), 1e308, -1e308, 0.0, 1.0]


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import numpy as np
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    target, seconds, clamped_every = sys.argv[1], float(sys.argv[2]), int(sys.argv[3])
    rclpy.init()
    node = rclpy.create_node("fuzzer")
    q = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE, depth=1000)
    rng = np.random.default_rng(7)
    bad = {"joint_states": 0, "ee_pose": 0, "commands": 0}
    seen = {"commands": 0, "nonfinite": 0}

    def on_cmd(m):
        seen["commands"] += 1
        if not all(math.isfinite(v) for v in m.data):
            seen["nonfinite"] += 1

    if target == "controller":
        pjs = node.create_publisher(JointState, "/joint_states", q)
        pps = node.create_publisher(PoseStamped, "/ee_pose", q)
        node.create_subscription(Float64MultiArray, "/effort_controller/commands", on_cmd, q)
        waited = pjs
    else:
        pcmd = node.create_publisher(Float64MultiArray, "/effort_controller/commands", q)
        node.create_subscription(JointState, "/joint_states", lambda m: None, q)
        for topic in ("/ee_pose", "/sim/ee_pose_true"):
            node.create_subscription(PoseStamped, topic, lambda m: None, q)
        waited = pcmd
    while waited.get_subscription_count() < 1:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(1.5)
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
            if kind == 0:  # a wrong name
                m.name, m.position, m.velocity = ["joint1", "wrist"], [0.1, 0.2], [0.0, 0.0]
            elif kind == 1:  # a wrong length
                m.name, m.position, m.velocity = ["joint1", "joint2"], vals[:1], [0.0, 0.0]
            else:
                m.name, m.position, m.velocity = ["joint2", "joint1"], [float("nan"), 1.0], [0.0, float("inf")]
            pjs.publish(m)
            bad["joint_states"] += 1
            p = PoseStamped()
            p.pose.position.x, p.pose.position.y = float("nan"), 1e308
            pps.publish(p)
            bad["ee_pose"] += 1
        else:
            cmd = Float64MultiArray()
            cmd.data = vals if n != 2 else [vals[0], float("nan")]
            pcmd.publish(cmd)
            bad["commands"] += 1
            if clamped_every and k % clamped_every == 0:
                pcmd.publish(Float64MultiArray(data=[1e9, -1e9]))  # finite but beyond the limit: clamped
        rclpy.spin_once(node, timeout_sec=0.0)
        time.sleep(0.004)
    t_drain = time.monotonic() + 1.0
    while time.monotonic() < t_drain:
        rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps({"bad": bad, "commands_seen": seen["commands"], "nonfinite_seen": seen["nonfinite"]}), flush=True)
    rclpy.shutdown()


if __name__ == "__main__":
    main()
