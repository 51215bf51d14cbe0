"""A real arm's driver, as a graph test meets one (tests/test_real_arm.py): the plant stepped here
on the commands it gets back, STEPS states stamped OFFSET_NS + k ms (wall-clock time) under its
own joint names in its own order (elbow, shoulder), the pose from a 200 Hz tracker (every 5th
state). It starts once two subscribers (the controller and the recorder) listen and a command
publisher is up; it exits 1 when a state gets no command within 5 s, and prints "done" at the end.

    python arm_driver.py STEPS OFFSET_NS
"""

import sys
import time


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import numpy as np
    import rclpy
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray

    from tde_core.model import ArmModel
    from tde_core.plant import Plant
    from tde_core.scenarios import Scenario
    from tde_msgs_bridge import contract as c

    steps, offset = int(sys.argv[1]), int(sys.argv[2])
    plant = Plant(ArmModel(), Scenario())
    plant.warm_up()
    rclpy.init()
    node = rclpy.create_node("arm_driver")
    pjs = node.create_publisher(JointState, c.JOINT_STATES, c.data_qos())
    pps = node.create_publisher(PoseStamped, c.EE_POSE, c.data_qos())
    commands = []
    node.create_subscription(
        Float64MultiArray, c.COMMANDS, lambda m: commands.append(np.array(m.data)), c.data_reader_qos()
    )
    while pjs.get_subscription_count() < 2 or pps.get_subscription_count() < 2 or node.count_publishers(c.COMMANDS) < 1:
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(1.0)
    tau = np.zeros(2)
    for k in range(steps):
        out = plant.output()
        ns = offset + k * 1_000_000
        if k % 5 == 0:
            pose = PoseStamped()
            pose.header.stamp.sec, pose.header.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
            pose.pose.position.x, pose.pose.position.y = out.x_measured
            pps.publish(pose)
        js = JointState()
        js.header.stamp.sec, js.header.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
        js.name = ["elbow", "shoulder"]
        js.position, js.velocity = [out.theta[1], out.theta[0]], [out.dtheta[1], out.dtheta[0]]
        js.effort = [tau[1], tau[0]]  # the torque applied over the last period
        pjs.publish(js)
        deadline = time.monotonic() + 5.0
        while len(commands) <= k and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.01)
        if len(commands) <= k:
            sys.exit(f"no command for state {k}")
        tau = commands[k]  # in the controller's joints order: shoulder, elbow
        plant.advance(tau)
    print("done", flush=True)
    rclpy.shutdown()


if __name__ == "__main__":
    main()
