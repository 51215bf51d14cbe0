"""container: several of the project's nodes in one process, on one executor (composition).

    ros2 run tde_bringup container controller simulator --ros-args --params-file graph.yaml

rclcpp_components' component_container does this for C++ nodes; this is the same for the
project's Python nodes. Each node keeps its name, topics and parameters, so a params file with a `simulator:` and a
`controller:` section sets each its own (`-p name:=value` sets it for all). Messages between
nodes of one process still go through the RMW (Fast DDS delivers them within the process),
but no thread of another process has to wake for them, which is most of what a message costs
(docs/performance.md).

The process ends when a node ends the run (the simulator, once its run is over) or on
SIGINT/SIGTERM; its exit code is the highest of its nodes'. The components are those of
COMPONENTS: each a module with a `make_node()` returning an rclpy Node (its hooks:
tde_msgs_bridge.node_runner).
"""

from __future__ import annotations

import importlib
import sys

from tde_msgs_bridge.ros_env import apply_ros_defaults

COMPONENTS = {
    "simulator": "tde_sim_node.simulator",
    "controller": "tde_controller_node.controller",
    "recorder": "tde_msgs_bridge.recorder",
    "markers": "tde_msgs_bridge.markers",
}


def resolve(names) -> list:
    """[(name, make_node)] for the component names (ValueError: none, a repeat, or an unknown one)."""
    if not names:
        raise ValueError(f"no component given; valid components: {', '.join(COMPONENTS)}")
    repeated = sorted({n for n in names if list(names).count(n) > 1})
    if repeated:
        raise ValueError(f"component(s) given twice: {', '.join(repeated)} (a node name must be unique)")
    out = []
    for name in names:
        if name not in COMPONENTS:
            raise ValueError(f"unknown component {name!r}; valid components: {', '.join(COMPONENTS)}")
        out.append((name, importlib.import_module(COMPONENTS[name]).make_node))
    return out


def main(args=None) -> int:
    argv = list(sys.argv if args is None else args)
    ros_at = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    names = argv[1:ros_at]
    if any(n in ("-h", "--help") for n in names):
        print(__doc__.strip())
        return 0
    apply_ros_defaults()
    try:
        components = resolve(names)
    except ValueError as exc:
        print(f"container: {exc}", file=sys.stderr)
        return 2
    from tde_msgs_bridge.node_runner import run_nodes

    return run_nodes([(f"{name}: invalid parameter", make) for name, make in components], argv)


if __name__ == "__main__":
    sys.exit(main())
