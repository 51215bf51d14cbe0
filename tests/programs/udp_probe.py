"""A node that publishes to itself for SECONDS, then prints how many messages it got and its UDP
sockets (tests/test_network.py: whether DDS traffic flows, and on which addresses).

    python udp_probe.py SECONDS
"""

import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # tests/: ros_helpers

from tde_msgs_bridge.ros_env import apply_ros_defaults  # noqa: E402  (before rclpy)

apply_ros_defaults()

import rclpy  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from ros_helpers import udp_sockets  # noqa: E402

seconds = float(sys.argv[1])
rclpy.init()
node = rclpy.create_node("probe")
got = []
pub = node.create_publisher(String, "/probe", 10)
node.create_subscription(String, "/probe", got.append, 10)
t = time.monotonic()
while time.monotonic() - t < seconds:
    pub.publish(String(data="x"))
    rclpy.spin_once(node, timeout_sec=0.01)
print(len(got), [(str(a), port) for a, port in udp_sockets(os.getpid())])
