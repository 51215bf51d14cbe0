"""ROS 2 controller node for the TDE arm."""
