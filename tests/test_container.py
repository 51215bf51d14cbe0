"""The container: the simulator and the controller composed in one process (one executor), with a
params file of a section per node; the recorder in its own process. Same results as three
processes and as the in-process loop."""

import json
import signal
import subprocess
import time

import numpy as np
import pytest

from ros_helpers import exe, program, start, wait_for_text
from tde_analysis.bag import read_bag
from tde_analysis.bag_run import load_run
from tde_analysis.score import score_bag
from tde_bringup.graph import run_graph, write_params_file
from tde_core.closed_loop import simulate
from tde_core.scenarios import Scenario
from tde_msgs_bridge import contract as c

CONTAINER = exe("tde_bringup", "container")


@pytest.mark.parametrize(
    "names, message",
    [
        (["simulator", "planner"], "unknown component 'planner'; valid components: simulator, controller"),
        (["controller", "controller"], "component(s) given twice: controller (a node name must be unique)"),
        ([], "no component given; valid components: simulator, controller"),
    ],
)
def test_container_rejects_bad_component_lists(ros_env, names, message):
    r = subprocess.run(
        [CONTAINER, *names, "--ros-args", "-p", "case:=1"], env=ros_env(), capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 2 and f"container: {message}" in r.stderr, r.stderr


def test_a_bad_parameter_of_one_node_stops_the_container_with_its_reason(ros_env, tmp_path):
    params = write_params_file(
        tmp_path / "p.yaml", {"controller": {"variant": "pid"}, "simulator": {"duration_s": 1.0}}
    )
    r = subprocess.run(
        [CONTAINER, "simulator", "controller", "--ros-args", "--params-file", str(params)],
        env=ros_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2, r.stderr
    assert (
        "controller: invalid parameter: unknown variant 'pid'; valid variants: joint_ntsm, task_ntsm, afntsm"
        in r.stderr
    ), r.stderr


def test_each_node_takes_its_own_section_of_the_params_file(ros_env, tmp_path):
    """Both nodes declare `startup_timeout_s` and `cpu_latency_us`; each gets the value of its section."""
    params = write_params_file(
        tmp_path / "p.yaml",
        {
            "controller": {"variant": "task_ntsm", "startup_timeout_s": 45.0, "state_timeout_s": 0.0},
            "simulator": {
                "duration_s": 1.0,
                "expected_subscribers": 5,
                "startup_timeout_s": 60.0,
            },
        },
    )
    log = tmp_path / "container.log"
    env = ros_env()
    proc = start([CONTAINER, "controller", "simulator", "--ros-args", "--params-file", str(params)], env, log)
    try:
        assert wait_for_text(log, "subscribed to the inputs", 30.0), log.read_text()
        for node, value in (("controller", 45.0), ("simulator", 60.0)):
            r = subprocess.run(
                program("parameters", node, "--get", "startup_timeout_s"),
                env=env,
                capture_output=True,
                text=True,
                timeout=90,
            )
            assert r.returncode == 0, r.stderr
            assert f"startup_timeout_s now {value}" in r.stdout, (node, r.stdout)
    finally:
        proc.send_signal(signal.SIGINT)
        rc = proc.wait(20)
    text = log.read_text()
    # SIGINT ends both nodes: the controller logs its counters, the simulator its unfinished run (exit 1)
    assert "[controller]: stopping (SIGINT)" in text and "error: 0 states published" in text, text
    assert rc == 1


def test_composed_lockstep_run_matches_in_process_loop(ros_env, tmp_path):
    res = run_graph("afntsm", "1", 2.0, tmp_path / "bag", seed=3, env=ros_env(), timeout=120, composed=True)
    assert res["returncodes"] == {"recorder": 0, "container": 0}, res
    counts = {t: len(v) for t, v in read_bag(tmp_path / "bag").items()}
    assert counts[c.JOINT_STATES] == counts[c.COMMANDS] == counts[c.REFERENCE] == 2001, counts
    run, log = load_run(tmp_path / "bag"), simulate("afntsm", Scenario("1", seed=3), 2.0)
    np.testing.assert_array_equal(run.tau, log.tau)
    np.testing.assert_array_equal(run.theta, log.theta)
    np.testing.assert_array_equal(run.x, log.x_true)
    np.testing.assert_array_equal(run.x_d, log.x_d)


def test_composed_realtime_run_closes_the_loop(ros_env, tmp_path):
    t0 = time.monotonic()
    res = run_graph(
        "task_ntsm", "nominal", 3.0, tmp_path / "bag", realtime=True, env=ros_env(), timeout=120, composed=True
    )
    assert res["returncodes"] == {"recorder": 0, "container": 0}, res
    assert time.monotonic() - t0 < 60
    msgs = read_bag(tmp_path / "bag")
    final = json.loads(msgs[c.SIM_STATUS][-1][1].data)
    assert final["state"] == "finished" and final["steps"] == 3001
    for topic in (c.JOINT_STATES, c.EE_POSE, c.EE_POSE_TRUE, c.CLOCK):
        assert len(msgs[topic]) == final["published"][topic], topic
    assert len(msgs[c.COMMANDS]) >= final["published"][c.COMMANDS] > 0.5 * 3001
    commands = np.array([m.data for _, m in msgs[c.COMMANDS]])
    assert np.all(np.isfinite(commands)) and np.all(np.abs(commands) < 1e4)


def test_the_recorder_composes_with_the_other_two(ros_env, tmp_path):
    """All three nodes in one process: the recorder is a Node like the others (issue 18, item 2)."""
    params = write_params_file(
        tmp_path / "p.yaml",
        {
            "controller": {"variant": "afntsm", "expected_subscribers": 2, "state_timeout_s": 0.0},
            "simulator": {"duration_s": 1.0, "expected_subscribers": 2},
            "recorder": {"out": str(tmp_path / "bag")},
        },
    )
    r = subprocess.run(
        [CONTAINER, "recorder", "controller", "simulator", "--ros-args", "--params-file", str(params)],
        env=ros_env(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    counts = {t: len(v) for t, v in read_bag(tmp_path / "bag").items()}
    assert counts[c.JOINT_STATES] == counts[c.COMMANDS] == 1001, counts
    assert not score_bag(tmp_path / "bag", window=(0.0, 1.0))["partial"]


def test_a_recorder_whose_neighbour_fails_to_start_closes_its_bag(ros_env, tmp_path):
    params = write_params_file(
        tmp_path / "p.yaml", {"controller": {"variant": "pid"}, "recorder": {"out": str(tmp_path / "bag")}}
    )
    r = subprocess.run(
        [CONTAINER, "recorder", "controller", "--ros-args", "--params-file", str(params)],
        env=ros_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "unknown variant 'pid'" in r.stderr, r.stderr
    assert (tmp_path / "bag" / "metadata.yaml").is_file()  # closed, not left cut
    assert not list(tmp_path.glob(".bag.close-reserve"))
