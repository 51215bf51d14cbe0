"""Set parameters of the node named NODE one at a time through its parameter services, printing
"NAME: SUCCESSFUL REASON" for each, then "NAME now VALUE" for each name after --get
(tests/test_graph.py: runtime changes are validated, start-up parameters are read-only;
tests/test_container.py: each composed node has its own values). A value is YAML: 4, false,
[0.5, 0.5], joint_ntsm.

    python parameters.py NODE [NAME:=VALUE...] [--get NAME...]
"""

import sys


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import rclpy
    import yaml
    from rclpy.parameter import Parameter, parameter_value_to_python
    from rclpy.parameter_client import AsyncParameterClient

    target, *args = sys.argv[1:]
    cut = args.index("--get") if "--get" in args else len(args)
    settings, get = args[:cut], args[cut + 1 :]
    rclpy.init()
    node = rclpy.create_node("param_client")
    client = AsyncParameterClient(node, target)
    if not client.wait_for_services(timeout_sec=20.0):
        raise SystemExit(f"no parameter services of {target}")
    for setting in settings:
        name, _, value = setting.partition(":=")
        fut = client.set_parameters([Parameter(name, value=yaml.safe_load(value))])
        rclpy.spin_until_future_complete(node, fut, timeout_sec=10.0)
        r = fut.result().results[0]
        print(f"{name}: {r.successful} {r.reason}", flush=True)
    if get:
        fut = client.get_parameters(get)
        rclpy.spin_until_future_complete(node, fut, timeout_sec=10.0)
        for name, value in zip(get, fut.result().values):
            print(name, "now", parameter_value_to_python(value), flush=True)
    rclpy.shutdown()


if __name__ == "__main__":
    main()
