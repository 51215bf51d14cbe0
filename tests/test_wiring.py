"""One wiring for both ways of starting the graph: `tde-graph` and the launch file start the nodes
of tde_bringup.wiring, with the same settings, in the same order.

The launch file is run against stand-ins of `launch` and `launch_ros` (not published as wheels,
so not on this machine) that keep what the file hands them; on a full install the same file is
what `ros2 launch tde_bringup tde_graph.launch.py` loads."""

from __future__ import annotations

import importlib.util
import sys
import types
from pathlib import Path

import pytest

from tde_bringup import graph
from tde_bringup.wiring import ARGUMENTS, START_ORDER, graph_nodes, parse_arguments

LAUNCH_FILE = Path(__file__).resolve().parent.parent / "tde_bringup" / "launch" / "tde_graph.launch.py"


class _Kept:
    """A stand-in for a launch class: keeps its arguments."""

    def __init__(self, *args, **kwargs):
        self.args, self.kwargs = args, kwargs


def _launch_standins(monkeypatch):
    names = {
        "launch": ["LaunchDescription"],
        "launch.actions": [
            "DeclareLaunchArgument",
            "EmitEvent",
            "OpaqueFunction",
            "RegisterEventHandler",
            "SetEnvironmentVariable",
        ],
        "launch.event_handlers": ["OnProcessExit"],
        "launch.events": ["Shutdown"],
        "launch_ros.actions": ["Node"],
    }
    for module, classes in names.items():
        mod = types.ModuleType(module)
        for cls in classes:
            setattr(mod, cls, type(cls, (_Kept,), {}))
        monkeypatch.setitem(sys.modules, module, mod)
    monkeypatch.setitem(sys.modules, "launch_ros", types.ModuleType("launch_ros"))
    subs = types.ModuleType("launch.substitutions")

    class LaunchConfiguration:
        def __init__(self, name):
            self.name = name

        def perform(self, context):
            return context[self.name]

    subs.LaunchConfiguration = LaunchConfiguration
    monkeypatch.setitem(sys.modules, "launch.substitutions", subs)


def _launch(monkeypatch, **given) -> tuple[dict, list]:
    """The launch file's declared defaults and the Node actions it makes for the arguments `given`
    (text, as on `ros2 launch`'s command line)."""
    _launch_standins(monkeypatch)
    spec = importlib.util.spec_from_file_location("tde_graph_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    entities = module.generate_launch_description().args[0]
    declared = {e.args[0]: e.kwargs["default_value"] for e in entities if type(e).__name__ == "DeclareLaunchArgument"}
    opaque = next(e for e in entities if type(e).__name__ == "OpaqueFunction")
    made = opaque.kwargs["function"]({**declared, **given})
    nodes = [a for a in made if type(a).__name__ == "Node"]
    handlers = [a for a in made if type(a).__name__ == "RegisterEventHandler"]
    assert len(handlers) == 1 and handlers[0].args[0].kwargs["target_action"] is nodes[0], "the recorder ends it"
    return declared, nodes


class _Exited:
    """A stand-in for a child process that ran and exited 0."""

    returncode = 0

    def poll(self):
        return 0

    def wait(self, timeout=None):
        return 0


def _tde_graph_starts(monkeypatch, tmp_path, **kwargs) -> list:
    """What run_graph starts, [(name, package, executable, params, ros_args)], with stand-in children."""
    started = []

    def start(self, name, pkg, exe, params, log_dir, args=(), params_file=None, ros_args=()):
        started.append((name, pkg, exe, dict(params), tuple(ros_args)))
        self.procs[name] = _Exited()

    monkeypatch.setattr(graph.Graph, "start", start)
    graph.run_graph(out=tmp_path / "bag", env={"ROS_DOMAIN_ID": "0"}, **kwargs)
    return started


def _as_text(params: dict) -> dict:
    return {k: graph._yaml_value(v) for k, v in params.items()}


def test_every_argument_has_a_default_and_a_meaning():
    for name, arg in ARGUMENTS.items():
        assert arg.description and arg.default is not None, name
    assert parse_arguments({}) == {name: arg.default for name, arg in ARGUMENTS.items()}
    assert parse_arguments({"lockstep": "false", "seed": "4", "duration_s": "2"})["lockstep"] is False
    with pytest.raises(ValueError, match="graph argument seed: expected int, got 'four'"):
        parse_arguments({"seed": "four"})
    with pytest.raises(ValueError, match="unknown graph argument.*'duration'.*valid: variant"):
        parse_arguments({"duration": "2"})


@pytest.mark.parametrize(
    "values, message",
    [
        ({"robot": "ur10"}, "graph argument robot must be one of planar2, planar3, ur5e, panda; got 'ur10'"),
        (
            {"robot": "panda", "engine": "native"},
            "engine native is the paper's planar2 model; panda runs on engine mujoco",
        ),
        ({"engine": "MuJoCo"}, "graph argument engine must be one of auto, native, mujoco; got 'MuJoCo'"),
        ({"variant": "AFNTSM"}, "graph argument variant must be one of joint_ntsm, task_ntsm, afntsm; got 'AFNTSM'"),
        ({"case": "4"}, "graph argument case must be one of nominal, 1, 2, 3; got '4'"),
        ({"reading": "both"}, "graph argument reading must be one of plant, estimate; got 'both'"),
        ({"duration_s": "0"}, "graph argument duration_s must be > 0"),
    ],
)
def test_values_the_nodes_would_refuse_are_refused_before_any_process_starts(values, message):
    """Found by review: tde-graph started all three processes on --robot ur10 and failed after the
    recorder's 30 s wait, with exit 1 and an empty bag."""
    with pytest.raises(ValueError) as exc:
        parse_arguments(values)
    assert message in str(exc.value), exc.value


def test_lockstep_and_real_time_differ_where_the_wiring_says():
    lockstep = {n.name: n.parameters for n in graph_nodes({}, "bag")}
    realtime = {n.name: n.parameters for n in graph_nodes({"lockstep": False}, "bag")}
    assert [n.name for n in graph_nodes({}, "bag")] == [n for n in START_ORDER if n != "live"]
    assert [n.name for n in graph_nodes({"live": True}, "bag")] == list(START_ORDER)
    assert lockstep["recorder"]["draw_markers"] is True
    assert {n.name: n.parameters for n in graph_nodes({"markers": False}, "bag")}["recorder"]["draw_markers"] is False
    assert lockstep["controller"]["state_timeout_s"] == 0.0 and realtime["controller"]["state_timeout_s"] == 0.25
    assert lockstep["simulator"]["lockstep"] is True and realtime["simulator"]["lockstep"] is False
    changed = {
        (node, k) for node in lockstep for k in lockstep[node] if lockstep[node][k] != realtime[node].get(k, object())
    }
    assert changed == {
        ("controller", "state_timeout_s"),
        ("controller", "diagnostics_decimation"),
        ("simulator", "lockstep"),
    }


@pytest.mark.parametrize(
    "given",
    [
        {},
        {"variant": "task_ntsm", "case": "3", "seed": "7", "duration_s": "2.5", "lockstep": "false"},
        {"reading": "estimate", "cumulative": "true", "cpu_latency_us": "-1", "namespace": "/arm1"},
        {"markers": "false", "live": "true"},
    ],
)
def test_the_launch_file_starts_what_tde_graph_starts(monkeypatch, tmp_path, given):
    declared, nodes = _launch(monkeypatch, out=str(tmp_path / "bag"), **given)
    assert declared == {
        name: str(arg.default).lower() if isinstance(arg.default, bool) else str(arg.default)
        for name, arg in ARGUMENTS.items()
    }
    a = parse_arguments({**declared, **given})
    started = _tde_graph_starts(
        monkeypatch,
        tmp_path,
        variant=a["variant"],
        case=a["case"],
        duration=a["duration_s"],
        reading=a["reading"],
        seed=a["seed"],
        realtime=not a["lockstep"],
        cumulative=a["cumulative"],
        cpu_latency_us=a["cpu_latency_us"],
        namespace=a["namespace"] or None,
        markers=a["markers"],
        live=a["live"],
    )
    assert [(n.kwargs["name"], n.kwargs["package"], n.kwargs["executable"]) for n in nodes] == [s[:3] for s in started]
    for node, (name, _, _, params, ros_args) in zip(nodes, started, strict=True):
        (launch_params,) = node.kwargs["parameters"]
        assert _as_text(launch_params) == _as_text(params), name
        ns = node.kwargs["namespace"]
        assert ros_args == tuple(graph.namespace_args(ns)), (name, ns)
        assert node.kwargs["remappings"] == ([("/clock", f"{ns}/clock")] if ns else [])


def test_a_params_file_comes_last_in_the_launch_file_so_it_wins(monkeypatch, tmp_path):
    _, nodes = _launch(monkeypatch, params_file=str(tmp_path / "mine.yaml"))
    for node in nodes:
        assert node.kwargs["parameters"][-1] == str(tmp_path / "mine.yaml"), node.kwargs["name"]


def test_importing_the_bring_up_leaves_the_environment_alone():
    """The wiring reads the nodes' parameter tables; importing the node modules would set the ROS
    environment of the importing process (apply_ros_defaults), and a test process that then
    started a node with a plain rmw setting got the project's profile instead."""
    import json
    import subprocess

    code = (
        "import json, os; before = dict(os.environ); import tde_bringup.graph, tde_bringup.wiring; "
        "print(json.dumps(sorted(k for k in os.environ if os.environ[k] != before.get(k))))"
    )
    import os

    plain = {k: v for k, v in os.environ.items() if not k.startswith(("ROS_", "FASTRTPS_", "RMW_", "AMENT_"))}
    r = subprocess.run([sys.executable, "-c", code], env=plain, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.strip().splitlines()[-1]) == [], r.stdout
