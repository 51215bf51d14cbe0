"""Publish joint states of N joint names each on /joint_states, one every 0.15 s, once the
controller subscribes (tests/test_bounded_input.py: too many names are rejected and the
controller's memory stays bounded). Every message has new names, so no cache may keep them.
The messages go in phases of COUNT each; a phase ends 1 s after its last message with the line
"sent COUNT", and the next begins once a line comes on stdin (the caller has measured what it
needs in between).

    python flood_joint_names.py N COUNT [COUNT ...]
"""

import sys
import time


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import rclpy
    from sensor_msgs.msg import JointState

    from tde_msgs_bridge import contract as c

    n, counts = int(sys.argv[1]), [int(a) for a in sys.argv[2:]]
    rclpy.init()
    node = rclpy.create_node("flood")
    pjs = node.create_publisher(JointState, c.JOINT_STATES, c.data_qos())
    while pjs.get_subscription_count() < 1:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(0.5)
    suffixes = [f"_{i}" for i in range(n)]  # message k's names are f"j{k}" + each, built at C speed
    k = 0
    for phase, count in enumerate(counts):
        if phase:
            sys.stdin.readline()
        for _ in range(count):
            m = JointState()
            m.header.stamp.sec, m.header.stamp.nanosec = c.stamp_of_step(k, 1_000_000)
            m.name = list(map(f"j{k}".__add__, suffixes))
            m.position = m.velocity = [0.0] * n
            pjs.publish(m)
            k += 1
            time.sleep(0.15)
        time.sleep(1.0)
        print("sent", count, flush=True)
    rclpy.shutdown()


if __name__ == "__main__":
    main()
