"""A node named "rogue" that publishes on TOPIC at ~1 kHz until killed (tests/test_ownership.py):
[400, -400] N m on the command topic, or, on any other topic of the contract, joint states
stamped from step 10**6 on. Prints "publishing" first.

    python rogue_publisher.py TOPIC
"""

import sys
import time


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import rclpy

    from tde_msgs_bridge import contract as c

    topic = sys.argv[1]
    rclpy.init()
    node = rclpy.create_node("rogue")
    pub = node.create_publisher(c.msg_class(c.TOPIC_TYPES[topic]), topic, c.data_qos())
    print("publishing", flush=True)
    k = 0
    while True:
        k += 1
        if topic == c.COMMANDS:
            pub.publish(c.command_msg([400.0, -400.0]))
        else:
            pub.publish(c.joint_state_msg(10**6 + k, 1_000_000, [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]))
        time.sleep(0.001)


if __name__ == "__main__":
    main()
