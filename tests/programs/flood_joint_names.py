"""Publish COUNT joint states of N joint names each on /joint_states, one every 0.15 s, once the
controller subscribes (tests/test_bounded_input.py: too many names are rejected and the
controller's memory stays bounded). Every message has new names, so no cache may keep them.
Prints "sent" at the end.

    python flood_joint_names.py N COUNT
"""

import sys
import time


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import rclpy
    from sensor_msgs.msg import JointState

    from tde_msgs_bridge import contract as c

    n, count = int(sys.argv[1]), int(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("flood")
    pjs = node.create_publisher(JointState, c.JOINT_STATES, c.data_qos())
    while pjs.get_subscription_count() < 1:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.5)
    for k in range(count):
        m = JointState()
        m.header.stamp.sec, m.header.stamp.nanosec = c.stamp_of_step(k, 1_000_000)
        m.name = [f"j{k}_{i}" for i in range(n)]
        m.position = m.velocity = [0.0] * n
        pjs.publish(m)
        time.sleep(0.15)
    time.sleep(1.0)
    print("sent", flush=True)
    rclpy.shutdown()


if __name__ == "__main__":
    main()
