"""One owner per command and state topic (issue 16, item 4): a rogue command or state publisher
is a fault in the controller and the simulator, naming the nodes; a second controller started
by mistake never commands."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

from ros_helpers import exe, program, start, stop, wait_for_text


def _graph(env, tmp_path, duration=30.0, *controller_params):
    sim = start(
        [
            exe("tde_sim_node", "simulator"),
            "--ros-args",
            "-p",
            f"duration_s:={duration}",
            "-p",
            "lockstep:=false",
            "-p",
            "startup_settle_s:=0.2",
        ],
        env,
        tmp_path / "sim.log",
    )
    ctl = start(
        [
            exe("tde_controller_node", "controller"),
            "--ros-args",
            "-p",
            "variant:=task_ntsm",
            *[a for p in controller_params for a in ("-p", p)],
        ],
        env,
        tmp_path / "ctl.log",
    )
    assert wait_for_text(tmp_path / "sim.log", "progress 1000/", timeout=60), (tmp_path / "sim.log").read_text()
    return sim, ctl


def _rogue(env, topic, log):
    proc = subprocess.Popen(
        program("rogue_publisher", topic),
        env=env,
        stdout=open(log, "w"),
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    assert wait_for_text(log, "publishing"), Path(log).read_text()
    return proc


def _named_fault(tmp_path, fault, names):
    """The simulator's log has the fault (its nodes' names, or an endpoint not yet named: the
    fault is taken at once); the controller's has its protective stop and, by then or soon after,
    the names."""
    sim_log = (tmp_path / "sim.log").read_text()
    assert f"fault: {fault}" in sim_log, sim_log[-2000:]
    # The stop's cause is the second publisher, or, when the rogue's commands reached the arm
    # before discovery showed the rogue, the following error they caused; either way the
    # controller names the rogue.
    assert wait_for_text(tmp_path / "ctl.log", "protective stop: ", timeout=10), (tmp_path / "ctl.log").read_text()[
        -2000:
    ]
    assert wait_for_text(tmp_path / "ctl.log", f"{fault}{names}", timeout=10), (tmp_path / "ctl.log").read_text()[
        -2000:
    ]


def test_a_rogue_command_publisher_is_a_fault_in_both_nodes(ros_env, tmp_path):
    env = ros_env()
    sim, ctl = _graph(env, tmp_path)
    rogue = _rogue(env, "/effort_controller/commands", tmp_path / "rogue.log")
    try:
        t0 = time.monotonic()
        assert sim.wait(30) == 1  # the simulated arm stops: the run ends with an error
        _named_fault(tmp_path, "2 publishers on /effort_controller/commands (nodes /controller, ", "/rogue")
        print(f"run ended {time.monotonic() - t0:.2f} s after the rogue's first command")
    finally:
        for p in (rogue, ctl, sim):
            stop(p)


def test_a_rogue_state_publisher_is_a_fault_in_both_nodes(ros_env, tmp_path):
    env = ros_env()
    sim, ctl = _graph(env, tmp_path)
    rogue = _rogue(env, "/joint_states", tmp_path / "rogue.log")
    try:
        assert sim.wait(30) == 1
        _named_fault(tmp_path, "2 publishers on /joint_states (nodes ", "/rogue, /simulator)")
    finally:
        for p in (rogue, ctl, sim):
            stop(p)


# A controller node in a process of its own, fed /sim/status documents through its handler: the
# run's start, then its end as the simulator reports it. Prints the fault it took (or null).
REPORTED = """
import json, sys
from tde_msgs_bridge.ros_env import apply_ros_defaults
apply_ros_defaults()
import rclpy
from std_msgs.msg import String
rclpy.init(args=["--ros-args", "-p", "variant:=task_ntsm"])
from tde_controller_node.controller import make_node
node = make_node()
for doc in json.loads(sys.argv[1]):
    node.on_sim_status(String(data=json.dumps(doc)))
print(json.dumps(node.core.fault))
"""


def _fault_after(ros_env, final: dict):
    run = {"state": "running", "run_id": "r1"}
    end = {"run_id": "r1", "published": {"/joint_states": 234}, **final}
    res = subprocess.run(
        [sys.executable, "-c", REPORTED, json.dumps([run, end])], env=ros_env(), capture_output=True, text=True,
        timeout=120,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    return json.loads(res.stdout.strip().splitlines()[-1]), res.stderr


def test_a_second_publisher_the_simulator_reports_is_a_fault_of_the_controller(ros_env):
    """Seen in CI: the simulator saw a rogue /joint_states publisher, ended its run and left the
    graph before the controller's discovery showed the rogue; the controller then never saw two
    publishers and took no fault. The simulator's final status names them, and the controller
    stops on that report."""
    owned = {"topic": "/joint_states", "nodes": ["/rogue", "/simulator"]}
    fault, log = _fault_after(ros_env, {"state": "error", "reason": "2 publishers", "ownership": owned})
    assert fault and "2 publishers on /joint_states (nodes /rogue, /simulator)" in fault, (fault, log[-1500:])
    assert "(the simulator's report)" in fault
    fault, _ = _fault_after(ros_env, {"state": "error", "reason": "stopped by SIGINT"})
    assert fault is None  # a run that ended otherwise: no state is expected, and no fault
    other = {"topic": "/some/other_topic", "nodes": ["/a", "/b"]}
    fault, _ = _fault_after(ros_env, {"state": "error", "reason": "2 publishers", "ownership": other})
    assert fault is None  # not a topic the controller depends on


def test_a_rogue_command_publisher_during_a_protective_stop_is_named(ros_env, tmp_path):
    """A controller stopped for another cause (here its watchdog, the simulator killed) still
    names a second command publisher when it appears: the operator learns of both causes."""
    env = ros_env()
    sim, ctl = _graph(env, tmp_path)
    rogue = None
    try:
        sim.send_signal(signal.SIGKILL)
        sim.wait(10)
        assert wait_for_text(tmp_path / "ctl.log", "protective stop: no fresh state", timeout=10), (
            tmp_path / "ctl.log"
        ).read_text()[-2000:]
        rogue = _rogue(env, "/effort_controller/commands", tmp_path / "rogue.log")
        # the rogue's endpoint may be discovered before its node's name, which then follows
        during = "during the protective stop (no fresh state for 0.25 s (state_timeout_s)): 2 publishers on "
        named = "2 publishers on /effort_controller/commands (nodes /controller, /rogue)"
        for text in (during, named):
            assert wait_for_text(tmp_path / "ctl.log", text, timeout=15), (tmp_path / "ctl.log").read_text()[-2000:]
    finally:
        for p in (rogue, ctl, sim):
            if p is not None:
                stop(p)


def test_a_controller_does_not_claim_a_command_topic_another_node_publishes(ros_env, tmp_path):
    """It waits, never creates its command publisher, and gives up after startup_timeout_s, exit 1."""
    env = ros_env()
    rogue = _rogue(env, "/effort_controller/commands", tmp_path / "rogue.log")
    ctl = None
    try:
        time.sleep(1.0)
        ctl = start(
            [
                exe("tde_controller_node", "controller"),
                "--ros-args",
                "-p",
                "variant:=afntsm",
                "-p",
                "startup_timeout_s:=3.0",
            ],
            env,
            tmp_path / "ctl.log",
        )
        assert ctl.wait(30) == 1
        log = (tmp_path / "ctl.log").read_text()
        assert "waiting to claim /effort_controller/commands: published by /rogue" in log, log
        assert "/effort_controller/commands still published by /rogue after startup_timeout_s = 3.0 s" in log
        assert "claimed /effort_controller/commands" not in log and "subscribed to the inputs" not in log
    finally:
        for p in (ctl, rogue):
            if p is not None:
                stop(p)


def test_a_second_controller_started_by_mistake_is_noticed(ros_env, tmp_path):
    """Beside a running one: it waits to claim the command topic and gives up (exit 1) while the run
    goes on undisturbed, or, when it discovered the first too late to wait, both see two command
    publishers and the run ends in a protective stop. Never a second source of commands unnoticed."""
    env = ros_env()
    sim, ctl = _graph(env, tmp_path, 8.0)
    second = None
    try:
        second = start(
            [
                exe("tde_controller_node", "controller"),
                "--ros-args",
                "-p",
                "variant:=afntsm",
                "-p",
                "startup_timeout_s:=3.0",
            ],
            env,
            tmp_path / "ctl2.log",
        )
        second.wait(30)
        log2 = (tmp_path / "ctl2.log").read_text()
        sim_code = sim.wait(30)
        if "claimed /effort_controller/commands" in log2:
            print("the second controller claimed the topic before it had discovered the first")
            assert (
                sim_code == 1
                and "fault: 2 publishers on /effort_controller/commands" in (tmp_path / "sim.log").read_text()
            )
            assert "protective stop: 2 publishers on /effort_controller/commands" in (tmp_path / "ctl.log").read_text()
        else:
            assert second.returncode == 1
            assert "waiting to claim /effort_controller/commands: published by /controller" in log2, log2
            assert sim_code == 0, (tmp_path / "sim.log").read_text()[-2000:]
            assert "publishers on" not in (tmp_path / "ctl.log").read_text()
    finally:
        for p in (second, ctl, sim):
            if p is not None:
                stop(p)
