"""Commands of 10 000 values (~80 kB) on the command topic at 100 Hz until killed, a recorder's
chunk (1 MiB) every ~0.13 s (tests/test_recorder.py: a full disk ends the recording).

    python bulk_commands.py
"""

import time


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import rclpy

    from tde_msgs_bridge import contract as c

    rclpy.init()
    node = rclpy.create_node("bulk")
    cmd = node.create_publisher(c.msg_class(c.TOPIC_TYPES[c.COMMANDS]), c.COMMANDS, c.data_qos())
    while True:
        cmd.publish(c.command_msg([0.5] * 10_000))
        time.sleep(0.01)


if __name__ == "__main__":
    main()
