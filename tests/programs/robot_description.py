"""A driver's /robot_description (std_msgs/String, transient local, as ROS drivers publish it):
the URDF of a tde_description arm, held for 3 s (tests/test_recorder.py).

    python robot_description.py ROBOT
"""

import sys
import time


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import rclpy
    from std_msgs.msg import String

    import tde_description
    from tde_msgs_bridge import contract as c

    rclpy.init()
    node = rclpy.create_node("arm_driver")
    pub = node.create_publisher(String, c.ROBOT_DESCRIPTION, c.status_qos())
    pub.publish(String(data=tde_description.urdf_text(sys.argv[1])))
    time.sleep(3.0)


if __name__ == "__main__":
    main()
