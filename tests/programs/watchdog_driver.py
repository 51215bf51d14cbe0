"""A driver for the controller's watchdog (tests/test_watchdog.py): states of an arm held still
at 200 Hz for 1 s, a pause of 1.5 s, states again for 0.5 s (a stopped controller answers none),
a call of /controller/reset, 0.5 s more of states. Then one JSON line: {"got": [[monotonic time,
command], ...], "marks": the monotonic times "pause", "resume", "reset" and "reset_answer"
[success, message], "health": the messages of every /diagnostics report}.

    python watchdog_driver.py
"""

import json
import time


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray
    from std_srvs.srv import Trigger

    from tde_core.kinematics import forward_kinematics, inverse_kinematics
    from tde_msgs_bridge import contract as c

    rclpy.init()
    node = rclpy.create_node("driver")
    q = c.data_qos()
    pjs = node.create_publisher(JointState, c.JOINT_STATES, q)
    pps = node.create_publisher(PoseStamped, c.EE_POSE, q)
    reset = node.create_client(Trigger, "/controller/reset")
    got, health = [], []
    node.create_subscription(Float64MultiArray, c.COMMANDS, lambda m: got.append((time.monotonic(), list(m.data))), q)
    node.create_subscription(DiagnosticArray, c.HEALTH, lambda m: health.append(m.status[0].message), c.status_qos())
    while pjs.get_subscription_count() < 1 or not reset.service_is_ready():
        rclpy.spin_once(node, timeout_sec=0.05)
    time.sleep(1.0)
    theta = inverse_kinematics([1.0, 1.2], [1.6, 1.0])
    marks = {}
    step = [0]

    def send(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            k = step[0]
            effort = got[-1][1] if got else [0.0, 0.0]
            pps.publish(c.pose_msg(k, 5_000_000, forward_kinematics([1.0, 1.2], theta)))
            pjs.publish(c.joint_state_msg(k, 5_000_000, theta, [0.0, 0.0], effort))
            step[0] += 1
            t_next = time.monotonic() + 0.005
            while time.monotonic() < t_next:
                rclpy.spin_once(node, timeout_sec=0.001)

    def idle(seconds):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.01)

    send(1.0)
    marks["pause"] = time.monotonic()
    idle(1.5)
    marks["resume"] = time.monotonic()
    send(0.5)  # states again, but stopped: nothing is answered
    marks["reset"] = time.monotonic()
    future = reset.call_async(Trigger.Request())
    rclpy.spin_until_future_complete(node, future, timeout_sec=5.0)
    marks["reset_answer"] = [future.result().success, future.result().message]
    send(0.5)
    idle(0.3)
    print(json.dumps({"got": got, "marks": marks, "health": health}), flush=True)
    rclpy.shutdown()


if __name__ == "__main__":
    main()
