"""Set parameters of running nodes through their own set_parameters services (what `ros2 param
set` does) and print, as JSON, each result: {"node.name": [successful, reason]}.

    python set_parameters.py NODE NAME:=VALUE [NODE NAME:=VALUE ...]

VALUE is YAML (true, 3, 0.5, [1.0, 2.0], text).
"""

import json
import sys
import time

import yaml

from tde_msgs_bridge.ros_env import apply_ros_defaults

apply_ros_defaults()

import rclpy  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402


def main() -> int:
    args = sys.argv[1:]
    if len(args) % 2:
        raise SystemExit(__doc__)
    rclpy.init()
    probe = rclpy.create_node("set_parameters_probe")
    out = {}
    for node, assignment in zip(args[::2], args[1::2]):
        name, _, text = assignment.partition(":=")
        client = probe.create_client(SetParameters, f"/{node}/set_parameters")
        deadline = time.monotonic() + 30.0
        while not client.service_is_ready():
            if time.monotonic() > deadline:
                raise SystemExit(f"no service {client.srv_name}")
            rclpy.spin_once(probe, timeout_sec=0.1)
        request = SetParameters.Request(parameters=[Parameter(name, value=yaml.safe_load(text)).to_parameter_msg()])
        future = client.call_async(request)
        rclpy.spin_until_future_complete(probe, future, timeout_sec=30.0)
        (result,) = future.result().results
        out[f"{node}.{name}"] = [result.successful, result.reason]
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
