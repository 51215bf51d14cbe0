"""A driver stand-in (tests/test_real_arm.py): sends the states of an in-process run one by one,
state k stamped OFFSET_NS + k ms, each once the command answering the one before it came (or 10 s
passed), and prints the commands it got as one JSON line. It starts once READERS subscribers
listen to its states and poses and a command publisher is up. The run comes as JSON on stdin:
{"theta", "dtheta", "x": the measured positions, "tau": the torques}, a list per step each.

    python replay_driver.py OFFSET_NS READERS < run.json
"""

import json
import sys
import time


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from tde_msgs_bridge import contract as c

    run, offset_ns, readers = json.loads(sys.stdin.read()), int(sys.argv[1]), int(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("driver")
    pjs = node.create_publisher(JointState, c.JOINT_STATES, c.data_qos())
    pps = node.create_publisher(PoseStamped, c.EE_POSE, c.data_qos())
    commands = []
    node.create_subscription(
        Float64MultiArray, c.COMMANDS, lambda m: commands.append(list(m.data)), c.data_reader_qos()
    )
    while (
        pjs.get_subscription_count() < readers
        or pps.get_subscription_count() < readers
        or node.count_publishers(c.COMMANDS) < 1
    ):
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(1.0)
    for k, (theta, dtheta, x) in enumerate(zip(run["theta"], run["dtheta"], run["x"])):
        ns = offset_ns + k * 1_000_000
        js, pose = JointState(), PoseStamped()
        for m in (js, pose):
            m.header.stamp.sec, m.header.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
        js.name, js.position, js.velocity = ["joint1", "joint2"], theta, dtheta
        js.effort = run["tau"][k - 1] if k else [0.0, 0.0]  # the torque applied over the last period
        pose.pose.position.x, pose.pose.position.y = x
        pps.publish(pose)
        pjs.publish(js)
        deadline = time.monotonic() + 10.0
        while len(commands) <= k and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
    print(json.dumps(commands), flush=True)
    rclpy.shutdown()


if __name__ == "__main__":
    main()
