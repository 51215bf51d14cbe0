"""Print, as JSON, every parameter's descriptor of each node named on the command line, read
through the node's own list_parameters and describe_parameters services (what `ros2 param
describe` shows).

    python describe_parameters.py NODE...
"""

import json
import sys
import time

from tde_msgs_bridge.ros_env import apply_ros_defaults

apply_ros_defaults()

import rclpy  # noqa: E402
from rcl_interfaces.srv import DescribeParameters, ListParameters  # noqa: E402


def call(node, client, request):
    deadline = time.monotonic() + 30.0
    while not client.service_is_ready():
        if time.monotonic() > deadline:
            raise SystemExit(f"no service {client.srv_name}")
        rclpy.spin_once(node, timeout_sec=0.1)
    future = client.call_async(request)
    rclpy.spin_until_future_complete(node, future, timeout_sec=30.0)
    return future.result()


rclpy.init()
probe = rclpy.create_node("describe_probe")
out = {}
for name in sys.argv[1:]:
    names = call(probe, probe.create_client(ListParameters, f"/{name}/list_parameters"), ListParameters.Request())
    request = DescribeParameters.Request(names=list(names.result.names))
    found = call(probe, probe.create_client(DescribeParameters, f"/{name}/describe_parameters"), request)
    out[name] = {
        d.name: {
            "type": d.type,
            "description": d.description,
            "read_only": d.read_only,
            "floating_point_range": [(r.from_value, r.to_value) for r in d.floating_point_range],
            "integer_range": [(r.from_value, r.to_value) for r in d.integer_range],
        }
        for d in found.descriptors
    }
print(json.dumps(out))
