"""ros2 launch tde_bringup tde_graph.launch.py variant:=afntsm case:=1 duration_s:=20.0

The same three nodes that `tde-graph` starts: recorder, controller (with its
variant's parameter file), simulator. Localhost-only discovery by default.
The launch ends when the recorder exits: it closes its bag by itself once
the simulator reported the end of the run and every message has arrived.
"""

import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, RegisterEventHandler, SetEnvironmentVariable
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration, PathJoinSubstitution, PythonExpression
from launch_ros.actions import Node
from launch_ros.substitutions import FindPackageShare


def generate_launch_description():
    args = {
        "variant": "afntsm",
        "case": "1",
        "reading": "plant",
        "cumulative": "false",
        "seed": "0",
        "duration_s": "20.0",
        "lockstep": "true",
        "out": os.path.join("bags", "launch_run"),
        "cpu_latency_us": "0",  # as tde-graph: keep idle CPUs polling while it runs (root); -1 leaves them
        "namespace": "",  # e.g. /arm1: every topic under it, /clock remapped to /arm1/clock (tde-graph --namespace)
    }
    cfg = {k: LaunchConfiguration(k) for k in args}

    def lockstep_or(value_lockstep, value_realtime):
        """One of two values by the `lockstep` argument (as tde-graph chooses them)."""
        return PythonExpression(
            [f"{value_lockstep!r} if '", cfg["lockstep"], f"'.lower() in ('true', '1') else {value_realtime!r}"]
        )

    placed = {"namespace": cfg["namespace"], "remappings": [("/clock", [cfg["namespace"], "/clock"])]}
    params_file = PathJoinSubstitution([FindPackageShare("tde_controller_node"), "config", [cfg["variant"], ".yaml"]])
    simulator = Node(
        package="tde_sim_node",
        executable="simulator",
        name="simulator",
        output="screen",
        **placed,
        parameters=[
            {
                "case": cfg["case"],
                "reading": cfg["reading"],
                "cumulative": cfg["cumulative"],
                "seed": cfg["seed"],
                "duration_s": cfg["duration_s"],
                "lockstep": cfg["lockstep"],
                "expected_subscribers": 2,
                "clock_decimation": 10,
                "cpu_latency_us": cfg["cpu_latency_us"],
            }
        ],
    )
    recorder = Node(
        package="tde_msgs_bridge",
        executable="recorder",
        name="recorder",
        output="screen",
        **placed,
        parameters=[{"out": cfg["out"], "use_sim_time": True}],
    )
    return LaunchDescription(
        [DeclareLaunchArgument(k, default_value=v) for k, v in args.items()]
        + [
            SetEnvironmentVariable(
                "ROS_AUTOMATIC_DISCOVERY_RANGE", os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            ),
            recorder,
            Node(
                package="tde_controller_node",
                executable="controller",
                name="controller",
                output="screen",
                **placed,
                # lock-step: the simulator is the clock, a pause is no fault, and a watchdog command must
                # not answer a state; real time: the watchdog guards the stream, diagnostics at 100 Hz
                parameters=[
                    params_file,
                    {
                        "case": cfg["case"],
                        "reading": cfg["reading"],
                        "cumulative": cfg["cumulative"],
                        "use_sim_time": True,
                        "expected_subscribers": 2,
                        "state_timeout_s": lockstep_or(0.0, 0.25),
                        "diagnostics_decimation": lockstep_or(1, 10),
                    },
                ],
            ),
            simulator,
            RegisterEventHandler(OnProcessExit(target_action=recorder, on_exit=[EmitEvent(event=Shutdown())])),
        ]
    )
