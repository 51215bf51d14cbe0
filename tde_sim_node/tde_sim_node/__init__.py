"""ROS 2 simulator node for the TDE arm."""
