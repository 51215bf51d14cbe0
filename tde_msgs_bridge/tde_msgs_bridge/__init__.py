"""Message conversion, ROS environment defaults and the bag recorder node."""
