"""The simulator node (placeholder)."""
import sys

from tde_msgs_bridge.ros_env import apply_ros_defaults


def main(args=None):
    apply_ros_defaults()
    import rclpy

    rclpy.init(args=args)
    node = rclpy.create_node('simulator')
    node.get_logger().info('simulator: not implemented yet')
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
