"""Whether the controller takes inputs before its commands have a reader (tests/test_graph.py):
prints "controller up: B" (a command publisher within 30 s), "inputs before a command reader: B"
(a /joint_states subscriber within 2 s, none reading the commands yet) and, once this node reads
the commands, "inputs after a command reader: B" (within 10 s); B is True or False.

    python gate_probe.py
"""

import time


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import rclpy
    from std_msgs.msg import Float64MultiArray

    rclpy.init()
    node = rclpy.create_node("gate_probe")

    def wait(condition, timeout):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
            if condition():
                return True
        return False

    def inputs():
        return node.count_subscribers("/joint_states") >= 1

    up = wait(lambda: node.count_publishers("/effort_controller/commands") >= 1, 30.0)
    print("controller up:", up, flush=True)
    print("inputs before a command reader:", wait(inputs, 2.0), flush=True)
    node.create_subscription(Float64MultiArray, "/effort_controller/commands", lambda m: None, 10)
    print("inputs after a command reader:", wait(inputs, 10.0), flush=True)
    rclpy.shutdown()


if __name__ == "__main__":
    main()
