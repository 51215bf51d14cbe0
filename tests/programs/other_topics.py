"""A driver's and a tracker's topics outside the contract for 3 s at ~200 Hz (tests/test_recorder.py):
a joint state under another name, /arm/joint_states (reliable), and a temperature,
/arm/motor_temperature (best effort, as sensor drivers publish), from a node "arm_driver".

    python other_topics.py
"""

import time


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState, Temperature

    rclpy.init()
    node = rclpy.create_node("arm_driver")
    js = node.create_publisher(JointState, "/arm/joint_states", 10)
    temp = node.create_publisher(Temperature, "/arm/motor_temperature", qos_profile_sensor_data)
    end = time.monotonic() + 3.0
    while time.monotonic() < end:
        js.publish(JointState(name=["shoulder", "elbow"], position=[0.1, 0.2]))
        temp.publish(Temperature(temperature=41.5))
        time.sleep(0.005)


if __name__ == "__main__":
    main()
