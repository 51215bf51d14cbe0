"""The graph's wiring, written once: its arguments, its nodes in start order, and their settings.

`tde-graph` (tde_bringup.graph) and the launch file (launch/tde_graph.launch.py) both start what
`graph_nodes` returns, from the arguments of `ARGUMENTS`, so the two cannot drift apart. An
argument that is also a node's parameter takes that parameter's description and, unless the graph
needs another value, its default (the nodes' own specs); the graph's own choices are here:

- case 1, the paper's first scenario (the nodes default to the nominal one);
- every node on simulated time, the simulator's /clock at 100 Hz of simulated time (its readers
  only log with it: every data message carries its own stamp);
- the simulator and the controller each wait for their two readers (each other and the recorder);
- lock-step: the simulator is the clock, so a pause is no fault and the controller's watchdog is
  off (a watchdog command must not answer a state); /tde/diagnostics with every state;
- real time: the watchdog guards the stream (0.25 s), /tde/diagnostics at 100 Hz, to leave CPU for
  the 1 kHz loop (docs/performance.md);
- while it runs the simulator keeps the CPUs' wake-up latency at 0 us (idle CPUs poll; needs root,
  else it says so and runs on); -1 leaves the system's idle states alone;
- the recorder draws the arm into the bag and onto /tde/markers (30 Hz of simulated time;
  tde_msgs_bridge.markers), so every bag holds them; `markers` false leaves them out;
- `live` adds tde_viz's tde-live, a Foxglove WebSocket server on ws://127.0.0.1:8765.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Argument:
    """One argument of the graph: `tde-graph --<name>` and `ros2 launch ... <name>:=`."""

    default: Any
    description: str


@dataclass(frozen=True)
class NodeLaunch:
    """One node of the graph: `ros2 run <package> <executable>` as node `name`, with `parameters`."""

    name: str
    package: str
    executable: str
    parameters: dict = field(default_factory=dict)


def _specs():
    """The nodes' parameter specs (imported here: they bring rclpy, which the launch file loads anyway)."""
    from tde_controller_node.parameters import PARAMETERS as CONTROLLER
    from tde_sim_node.parameters import PARAMETERS as SIMULATOR

    return CONTROLLER, SIMULATOR


def _arguments() -> dict[str, Argument]:
    controller, simulator = _specs()

    def sim(name, default=None):
        spec = simulator[name]
        return Argument(spec.default if default is None else default, spec.description)

    return {
        "variant": Argument(controller["variant"].default, controller["variant"].description),
        "robot": sim("robot"),
        "engine": sim("engine"),
        "case": sim("case", "1"),
        "reading": sim("reading"),
        "cumulative": sim("cumulative"),
        "seed": sim("seed"),
        "duration_s": sim("duration_s"),
        "lockstep": sim("lockstep"),
        "cpu_latency_us": Argument(
            0, "while the run lasts, CPU wake-up latency <= this many us (needs root; 0: idle CPUs poll); -1: leave it"
        ),
        "markers": Argument(True, "draw the arm, the desired path and the error into the bag and on /tde/markers"),
        "live": Argument(False, "serve the graph to Foxglove on ws://127.0.0.1:8765 (tde_viz's tde-live)"),
        "namespace": Argument("", "run the graph in this namespace (e.g. /arm1), with its own /clock; '' the root"),
        "out": Argument("", "the bag directory to create (default: bags/[<robot>_]<variant>_case<case>_<UTC time>)"),
        "params_file": Argument(
            "", "a ROS 2 parameters file for every node (sections controller, simulator, recorder, /**); it wins"
        ),
    }


ARGUMENTS = _arguments()

START_ORDER = ("recorder", "live", "controller", "simulator")  # the readers first: nothing published is missed
CLOCK_DECIMATION = 10  # /clock every 10 simulated ms
REALTIME_STATE_TIMEOUT_S = 0.25
REALTIME_DIAGNOSTICS_DECIMATION = 10


def parse_arguments(values: dict) -> dict:
    """Typed values of the graph's arguments from text (as a launch file holds them) or Python values;
    a missing one takes its default. ValueError naming the argument and what is valid."""
    unknown = set(values) - set(ARGUMENTS)
    if unknown:
        raise ValueError(f"unknown graph argument(s) {sorted(unknown)}; valid: {', '.join(ARGUMENTS)}")
    out = {}
    for name, arg in ARGUMENTS.items():
        value = values.get(name, arg.default)
        kind = type(arg.default)
        if isinstance(value, str) and kind is not str:
            text = value.strip().lower()
            try:
                if kind is bool:
                    if text not in ("true", "false", "1", "0"):
                        raise ValueError
                    value = text in ("true", "1")
                else:
                    value = kind(text)
            except ValueError:
                raise ValueError(f"graph argument {name}: expected {kind.__name__}, got {value!r}") from None
        out[name] = value
    _check_values(out)
    return out


def _check_values(a: dict) -> None:
    """What the nodes would refuse at start-up, refused before any process starts (ValueError
    naming the argument and what is valid, as the node words it): the run's variant, robot,
    engine, case, reading and duration."""
    import tde_description
    from tde_core.scenarios import CASES, READINGS
    from tde_core.validation import require_choice, require_positive
    from tde_core.variants import VARIANTS
    from tde_sim_node.parameters import PARAMETERS, engine_of

    try:
        require_choice("variant", a["variant"], VARIANTS)
        require_choice("robot", a["robot"], tde_description.ROBOTS)
        engine_of(a["robot"], a["engine"])
        require_choice("case", str(a["case"]), CASES)
        require_choice("reading", a["reading"], READINGS)
        require_positive("duration_s", a["duration_s"], PARAMETERS["duration_s"].high)
    except ValueError as exc:
        raise ValueError(f"graph argument {exc}") from None


def graph_nodes(arguments: dict, out: str) -> tuple[NodeLaunch, ...]:
    """The graph's nodes in start order (`START_ORDER`; live only when `live` is true) with their
    settings for `arguments` (parse_arguments' values) and the bag directory `out`."""
    a = parse_arguments(arguments)
    scenario = {"robot": a["robot"], "case": str(a["case"]), "reading": a["reading"], "cumulative": a["cumulative"]}
    lockstep = a["lockstep"]
    nodes = {
        "recorder": NodeLaunch(
            "recorder",
            "tde_msgs_bridge",
            "recorder",
            {"out": str(out), "use_sim_time": True, "draw_markers": a["markers"]},
        ),
        "live": NodeLaunch("live", "tde_viz", "tde-live", {"use_sim_time": True}),
        "controller": NodeLaunch(
            "controller",
            "tde_controller_node",
            "controller",
            {
                "variant": a["variant"],
                **scenario,
                "use_sim_time": True,
                "diagnostics_decimation": 1 if lockstep else REALTIME_DIAGNOSTICS_DECIMATION,
                "expected_subscribers": 2,  # the simulator and the recorder
                "state_timeout_s": 0.0 if lockstep else REALTIME_STATE_TIMEOUT_S,
            },
        ),
        "simulator": NodeLaunch(
            "simulator",
            "tde_sim_node",
            "simulator",
            {
                **scenario,
                "engine": a["engine"],
                "seed": a["seed"],
                "duration_s": float(a["duration_s"]),
                "lockstep": lockstep,
                "expected_subscribers": 2,  # the controller and the recorder
                "clock_decimation": CLOCK_DECIMATION,
                "cpu_latency_us": a["cpu_latency_us"],
            },
        ),
    }
    return tuple(nodes[name] for name in START_ORDER if a["live"] or name != "live")


def default_bag_dir(parent, variant: str, case, robot: str = "planar2") -> Path:
    """<parent>/[<robot>_]<variant>_case<case>_<UTC time>: the bag of a run given no `out` (the
    robot named when it is not the paper's planar2)."""
    arm = "" if robot == "planar2" else f"{robot}_"
    return Path(parent) / f"{arm}{variant}_case{case}_{datetime.now(UTC).strftime('%Y%m%dT%H%M%SZ')}"


def namespace_of(namespace) -> str:
    """`namespace` as ROS writes it ("/arm1"; "" for None or the root). ValueError for a name ROS
    would refuse."""
    if not namespace:
        return ""
    parts = namespace.strip("/").split("/")
    if not namespace.startswith("/") or not all(p and p[0].isalpha() and p.replace("_", "").isalnum() for p in parts):
        raise ValueError(
            f"namespace must be an absolute ROS name such as /arm1 (letters, digits, _), got {namespace!r}"
        )
    return "/" + "/".join(parts)
