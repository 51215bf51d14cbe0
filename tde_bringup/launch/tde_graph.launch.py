"""ros2 launch tde_bringup tde_graph.launch.py variant:=afntsm case:=1 duration_s:=20.0

The nodes that `tde-graph` starts, from the same wiring (tde_bringup.wiring): recorder,
controller, simulator, with the arguments of `wiring.ARGUMENTS` and their defaults.
Localhost-only discovery unless ROS_AUTOMATIC_DISCOVERY_RANGE says otherwise. The launch ends when
the recorder exits: it closes its bag by itself once the simulator reported the end of the run and
every message has arrived.
"""

import os

from launch import LaunchDescription
from launch.actions import (
    DeclareLaunchArgument,
    EmitEvent,
    OpaqueFunction,
    RegisterEventHandler,
    SetEnvironmentVariable,
)
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from tde_bringup.wiring import ARGUMENTS, default_bag_dir, graph_nodes, namespace_of, parse_arguments


def _text(value) -> str:
    """A default as launch arguments hold it: text, booleans as ROS writes them."""
    return str(value).lower() if isinstance(value, bool) else str(value)


def _nodes(context):
    """The graph's nodes for the arguments as given (their text, typed by parse_arguments)."""
    given = parse_arguments({name: LaunchConfiguration(name).perform(context) for name in ARGUMENTS})
    out = given["out"] or str(default_bag_dir("bags", given["variant"], given["case"], given["robot"]))
    ns = namespace_of(given["namespace"])
    actions = {
        node.name: Node(
            package=node.package,
            executable=node.executable,
            name=node.name,
            namespace=ns,
            remappings=[("/clock", f"{ns}/clock")] if ns else [],
            parameters=[node.parameters] + ([given["params_file"]] if given["params_file"] else []),  # the file wins
            output="screen",
        )
        for node in graph_nodes(given, out)
    }
    shutdown = OnProcessExit(target_action=actions["recorder"], on_exit=[EmitEvent(event=Shutdown())])
    return [*actions.values(), RegisterEventHandler(shutdown)]


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument(name, default_value=_text(arg.default), description=arg.description)
            for name, arg in ARGUMENTS.items()
        ]
        + [
            SetEnvironmentVariable(
                "ROS_AUTOMATIC_DISCOVERY_RANGE", os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            ),
            OpaqueFunction(function=_nodes),
        ]
    )
