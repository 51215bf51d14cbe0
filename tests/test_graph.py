"""The ROS 2 node graph over real rclpy and Fast DDS (localhost discovery only):
installed executables, lock-step determinism against the in-process loop,
real-time mode, parameters."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import tde_description
from ros_helpers import exe, program, start, stop, wait_for_text
from tde_analysis.bag import read_bag
from tde_analysis.bag_run import load_run
from tde_analysis.score import score_bag
from tde_bringup.graph import run_graph
from tde_core.closed_loop import simulate
from tde_core.laws.layout import flat_internals
from tde_core.metrics import tracking_metrics
from tde_core.scenarios import Scenario
from tde_msgs_bridge import contract as c
from tde_msgs_bridge.cpu_latency import DEVICE

CONTROLLER = exe("tde_controller_node", "controller")


def _env(ros_env):
    env = ros_env()
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    return env


def test_installed_controller_reports_its_variant(ros_env, tmp_path):
    log = tmp_path / "c.log"
    p = start([CONTROLLER, "--ros-args", "-p", "variant:=task_ntsm"], _env(ros_env), log)
    try:
        assert wait_for_text(log, "variant task_ntsm"), log.read_text()
    finally:
        assert stop(p) == 0
    assert "stopping (SIGINT)" in log.read_text()


def test_unknown_variant_exits_non_zero_listing_valid_ones(ros_env):
    r = subprocess.run(
        [CONTROLLER, "--ros-args", "-p", "variant:=pid"],
        env=_env(ros_env),
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert r.returncode != 0
    assert "unknown variant 'pid'; valid variants: joint_ntsm, task_ntsm, afntsm" in r.stderr


@pytest.mark.parametrize(
    "arg, message",
    [
        ("p:=4", "p must be a positive odd integer"),
        ("phi:=[0.04, -1.0]", "phi must be > 0"),
        ("sync:=sometimes", "sync must be one of exact, latest"),
        ("on_bad_input:=explode", "on_bad_input must be one of hold, zero"),
        ("effort_limit:=[100.0, 0.0]", "effort_limit must be > 0"),
        ("state_timeout_s:=-1.0", "state_timeout_s must be >= 0"),
        ("state_timeout_s:=0.0005", "state_timeout_s must be 0 (no watchdog) or at least 2 periods (0.002 s)"),
        ("joints:=[joint1]", "joints must name the arm's 2 joints, distinct and non-empty, got ['joint1']"),
        ("trajectory_time:=wall", "trajectory_time must be one of auto, stamp, since_first_state; got 'wall'"),
        ("joints:=[joint1, joint1]", "joints must name the arm's 2 joints"),
        ("joints:=[a, b, c]", "joints must name the arm's 2 joints"),
        ("input_queue_depth:=0", "input_queue_depth must be an integer in [1, 1000], got 0"),
        ("diagnostics_decimation:=0", "diagnostics_decimation must be an integer in [1, 1000000]"),
        ("expected_subscribers:=-1", "expected_subscribers must be an integer in [0, 100], got -1"),
        ("cpu_latency_us:=-5", "cpu_latency_us must be -1"),
        ("K:=0.9", "K"),  # a double where a double array is declared: rclpy's type error, passed on
        # misspelt or foreign names were ignored silently
        (
            "efort_limit:=[1.0, 1.0]",
            "unknown parameter 'efort_limit'; did you mean effort_limit or effort_rate_limit or effort_reading_limit?",
        ),
        ("a:=[1.0, 1.0]", "unknown parameter 'a'"),  # afntsm's gain given to task_ntsm
        ("max_time_step_s:=0.0", "max_time_step_s must be in [1e-06, 10.0], got 0.0"),
        ("hold_max_periods:=-1", "hold_max_periods must be in [0, 100000]"),
        ("max_joints:=1", "max_joints must be an integer in [2, 10000]"),
        # upper bounds: accepted before, now refused with the valid range
        ("effort_limit:=[1e308, 1e308]", "effort_limit must be in (0, 10000] element-wise, got [1e+308, 1e+308]"),
        ("mbar:=[1e300, 0.15]", "mbar must be in (0, 1000] element-wise, got [1e+300, 0.15]"),
        ("k_sw:=[1e300, 10.0]", "k_sw must be in [0, 10000] element-wise"),
        ("trajectory_radius:=1e9", "trajectory_radius must be > 0 and <= 100"),
        ("trajectory_omega:=1e9", "trajectory_omega must be in [-100.0, 100.0]"),
        ("pose_max_age_s:=1e9", "pose_max_age_s must be > 0 and <= 10"),
        ("startup_timeout_s:=1e12", "startup_timeout_s must be >= 0 and <= 3600"),
        ("input_queue_depth:=1000000000", "input_queue_depth must be an integer in [1, 1000]"),
    ],
)
def test_invalid_startup_parameter_exits_with_reason(ros_env, arg, message):
    r = subprocess.run(
        [CONTROLLER, "--ros-args", "-p", "variant:=task_ntsm", "-p", arg],
        env=_env(ros_env),
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert r.returncode == 2 and message in r.stderr, r.stderr


def test_malformed_parameters_file_exits_2_with_the_reason(ros_env, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller:\n  ros__parameters:\n    variant: [afntsm\n")
    r = subprocess.run(
        [CONTROLLER, "--ros-args", "--params-file", str(bad)],
        env=_env(ros_env),
        capture_output=True,
        text=True,
        timeout=30,
    )
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "invalid ROS arguments or parameters file" in r.stderr and "Traceback" not in r.stderr, r.stderr


def test_parameter_file_loads_and_command_line_wins(ros_env, tmp_path, repo_root):
    cfg = repo_root / "ros2_ws/install/tde_controller_node/share/tde_controller_node/config/afntsm.yaml"
    log = tmp_path / "c.log"
    p = start([CONTROLLER, "--ros-args", "--params-file", str(cfg), "-p", "a:=[150.0, 150.0]"], _env(ros_env), log)
    try:
        assert wait_for_text(log, "variant afntsm"), log.read_text()
    finally:
        stop(p)
    text = log.read_text()
    assert "a=[150.0, 150.0]" in text and "eta_sigma=[200.0, 200.0]" in text


def test_estimate_reading_says_the_constant_estimate_is_not_used(ros_env, tmp_path):
    log = tmp_path / "c.log"
    p = start(
        [
            CONTROLLER,
            "--ros-args",
            "-p",
            "variant:=task_ntsm",
            "-p",
            "case:=1",
            "-p",
            "reading:=estimate",
            "-p",
            "l1_hat:=1.0",
        ],
        _env(ros_env),
        log,
    )
    try:
        assert wait_for_text(log, "variant task_ntsm"), log.read_text()
    finally:
        stop(p)
    assert (
        "the estimated lengths vary as (1.2, 1.3) + 0.1 sin(2 pi t); l1_hat, l2_hat (1.0, 1.3) are not used"
        in log.read_text()
    )


def test_controller_subscribes_once_its_outputs_are_matched(ros_env, tmp_path):
    """With expected_subscribers n, the controller takes no state before its commands reach n
    readers, so a simulator waiting for its own readers cannot start before a recorder hears the
    controller (a fresh-clone run lost the first 1079 commands to that race)."""
    env = _env(ros_env)
    log = tmp_path / "c.log"
    p = start([CONTROLLER, "--ros-args", "-p", "variant:=task_ntsm", "-p", "expected_subscribers:=1"], env, log)
    try:
        r = subprocess.run(program("gate_probe"), env=env, capture_output=True, text=True, timeout=90)
    finally:
        stop(p)
    assert r.returncode == 0, r.stderr
    assert "controller up: True" in r.stdout, (r.stdout, log.read_text())
    assert "inputs before a command reader: False" in r.stdout, r.stdout
    assert "inputs after a command reader: True" in r.stdout, r.stdout
    assert "subscribed to the inputs" in log.read_text()


def test_controller_subscribes_anyway_after_the_startup_timeout(ros_env, tmp_path):
    log = tmp_path / "c.log"
    p = start(
        [
            CONTROLLER,
            "--ros-args",
            "-p",
            "variant:=task_ntsm",
            "-p",
            "expected_subscribers:=3",
            "-p",
            "startup_timeout_s:=1.0",
        ],
        _env(ros_env),
        log,
    )
    try:
        assert wait_for_text(log, "subscribed to the inputs", timeout=30), log.read_text()
    finally:
        stop(p)
    assert "outputs not matched to 3 reader(s) within 1.0 s" in log.read_text()


# one at a time, in this order: a bad gain, use_sim_time, mbar at its value, K twice, two start-up parameters
SETTINGS = (
    "p:=4",
    "use_sim_time:=false",
    "mbar:=[0.15, 0.15]",
    "K:=[0.5, 0.5]",
    "K:=[0.5, 0.5]",
    "variant:=joint_ntsm",
    "cpu_latency_us:=0",
)


def test_runtime_gain_change_is_validated(ros_env, tmp_path):
    env = _env(ros_env)
    log = tmp_path / "c.log"
    p = start([CONTROLLER, "--ros-args", "-p", "variant:=task_ntsm"], env, log)
    try:
        assert wait_for_text(log, "variant task_ntsm")
        r = subprocess.run(
            program("parameters", "controller", *SETTINGS, "--get", "K"),
            env=env,
            capture_output=True,
            text=True,
            timeout=60,
        )
    finally:
        stop(p)
    assert r.returncode == 0, r.stderr
    assert "p: False p must be a positive odd integer" in r.stdout
    assert "K: True" in r.stdout
    # start-up parameters are read-only: rclpy refuses them, naming the parameter
    assert "variant: False Trying to set a read-only parameter: variant." in r.stdout
    assert "cpu_latency_us: False Trying to set a read-only parameter: cpu_latency_us." in r.stdout
    assert "K now [0.5, 0.5]" in r.stdout
    # only a law parameter that changes value rebuilds the law (and restarts its adaptive states):
    # use_sim_time, mbar at its value and K set twice to the same value rebuild it once
    assert "use_sim_time: True" in r.stdout and log.read_text().count("gains changed: law rebuilt") == 1


@pytest.mark.parametrize(
    "variant, case, reading, cumulative",
    [
        ("afntsm", "1", "plant", False),
        ("task_ntsm", "3", "plant", False),
        # both nodes take the cumulative reading: the simulator's disturbance and noise, the controller's
        # varying estimate (with its rates) of case 1 under them
        ("joint_ntsm", "3", "estimate", True),
    ],
)
def test_lockstep_run_matches_in_process_loop(ros_env, tmp_path, variant, case, reading, cumulative):
    """Three processes over DDS; the bag has exactly one state and one command per step, and its
    torques, angles, positions, references and metrics equal the in-process run's with the same
    seed, bit for bit."""
    env = _env(ros_env)
    res = run_graph(
        variant, case, 2.0, tmp_path / "bag", reading=reading, seed=3, cumulative=cumulative, env=env, timeout=120
    )
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}, res
    counts = {t: len(v) for t, v in read_bag(tmp_path / "bag").items()}
    steps = 2001  # states k = 0..2000 at 1 ms, one command each
    assert counts[c.JOINT_STATES] == steps and counts[c.COMMANDS] == steps, counts
    assert counts[c.EE_POSE] == counts[c.EE_POSE_TRUE] == counts[c.REFERENCE] == counts[c.DIAGNOSTICS] == steps
    score = score_bag(tmp_path / "bag")  # the simulator's own final status, its counts matched
    assert not score["partial"] and score["notes"] == [], (score["partial_reasons"], score["notes"])
    assert (score["case"], score["reading"], score["seed"]) == (case, reading, "3")  # a report's title
    # every torque paired with its state by stamp; the controller's counters in the report
    assert counts[c.COMMAND_STAMPED] == steps and score["tau_source"] == c.COMMAND_STAMPED
    assert score["tau_paired"] == steps and "updates" in score["controller_counts"], score["controller_counts"]
    run = load_run(tmp_path / "bag")
    log = simulate(variant, Scenario(case, reading, seed=3, cumulative=cumulative), 2.0)
    window = (0.0, 2.0)
    mb, mi = tracking_metrics(run.t, run.error_norm, window), tracking_metrics(log.t, log.error_norm, window)
    for key in ("max", "rms", "mean"):
        assert mb[key] == mi[key], key
    np.testing.assert_array_equal(run.tau, log.tau)
    np.testing.assert_array_equal(run.theta, log.theta)
    np.testing.assert_array_equal(run.x, log.x_true)
    np.testing.assert_array_equal(run.x_d, log.x_d)
    # /tde/diagnostics: every internal of every step, under its name, equal to the in-process log's
    names, _ = flat_internals(variant, exclude=("gamma", "x_d", "theta_d"))
    diag = [m for _, m in read_bag(tmp_path / "bag", [c.DIAGNOSTICS])[c.DIAGNOSTICS]]
    assert all(list(m.name) == list(names) + ["compute_time_us"] for m in diag)
    values = np.array([m.position for m in diag])
    for j, name in enumerate(names):
        key, _, axis = name.rpartition("_")
        np.testing.assert_array_equal(values[:, j], log.internals[key][:, int(axis)], err_msg=name)


def test_realtime_mode_closes_the_loop_and_the_bag_is_complete(realtime_task_ntsm_run):
    bag, res = realtime_task_ntsm_run  # task_ntsm, case nominal, 3 s
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}, res
    msgs = read_bag(bag)
    final = json.loads(msgs[c.SIM_STATUS][-1][1].data)
    assert final["state"] == "finished" and final["steps"] == 3001
    for topic, n in final["published"].items():
        # the simulator's own topics exactly; the controller's at least as many as the simulator received
        exact = topic in (c.JOINT_STATES, c.EE_POSE, c.EE_POSE_TRUE, c.CLOCK)
        assert (len(msgs[topic]) == n) if exact else (len(msgs[topic]) >= n), (topic, len(msgs[topic]), n)
    assert not score_bag(bag)["partial"]
    # the loop was closed: commands kept coming (the controller answers the newest state, so when
    # it falls behind on this 2-core VM it skips states; about 80 % are answered here)
    assert final["commands"] > 0.5 * 3001
    assert {"late", "timeouts", "overruns", "rejected"} <= set(final)
    # run_graph asks for CPU wake-up latency 0; the simulator holds it where it may open the device
    assert final["cpu_latency_us"] == (0 if os.access(DEVICE, os.W_OK) else None)
    run = load_run(bag)
    # No tracking bound: this VM stalls processes for 5-100 ms now and then (docs/performance.md), which a
    # 1 kHz loop feels. The loop stays closed: finite, bounded motion and torques.
    assert np.all(np.isfinite(run.error_norm)) and np.all(np.abs(run.theta) < 10.0)
    commands = np.array([m.data for _, m in msgs[c.COMMANDS]])
    assert np.all(np.isfinite(commands)) and np.all(np.abs(commands) < 1e4)


def test_realtime_simulator_keeps_up_with_the_wall_clock_after_a_stall(ros_env, tmp_path):
    """Stopped for 40 ms (SIGSTOP), the simulator steps the missed periods at once (caught_up);
    stopped for 400 ms, beyond max_lag_s (0.1), it resyncs and counts an overrun."""
    env = _env(ros_env)
    log_dir, done = tmp_path / "logs", []

    def stall(procs):
        text = (log_dir / "simulator.log").read_text() if (log_dir / "simulator.log").exists() else ""
        for mark, seconds in (("progress 2000/", 0.04), ("progress 4000/", 0.4)):
            if mark in text and mark not in done and procs["simulator"].poll() is None:
                done.append(mark)
                procs["simulator"].send_signal(signal.SIGSTOP)
                time.sleep(seconds)
                procs["simulator"].send_signal(signal.SIGCONT)

    res = run_graph(
        "task_ntsm",
        "nominal",
        5.0,  # a second of run after the second stall, which run_graph's monitor sees within 0.25 s
        tmp_path / "bag",
        realtime=True,
        env=env,
        timeout=120,
        log_dir=log_dir,
        monitor=stall,
    )
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}, res
    assert done == ["progress 2000/", "progress 4000/"]
    final = json.loads(read_bag(tmp_path / "bag", [c.SIM_STATUS])[c.SIM_STATUS][-1][1].data)
    assert final["state"] == "finished" and final["steps"] == 5001
    assert final["caught_up"] >= 30, final
    assert final["overruns"] >= 1, final


def test_graph_cli_rejects_a_latency_bound_below_minus_one(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "tde_bringup.graph", "--cpu-latency-us", "-3", "--out", str(tmp_path / "bag")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert (
        r.returncode == 2
        and "--cpu-latency-us must be -1 (leave the CPUs' idle states to the system) or an integer >= 0 "
        "(microseconds; 0 keeps idle CPUs polling), got -3"
        in r.stderr
    ), r.stderr
    assert not (tmp_path / "bag").exists()


@pytest.mark.parametrize(
    "args, message",
    [
        (["--robot", "ur10"], "robot must be one of planar2, planar3, ur5e, panda; got 'ur10'"),
        (["--duration", "0"], "duration_s must be > 0"),
        # found by review: a protective stop after 21 rejected states (7 torques for 6 joints)
        (["--robot", "ur5e", "--param", "robot:=panda"], "--param robot:=panda differs from --robot ur5e"),
    ],
)
def test_graph_cli_refuses_what_a_node_would_refuse_before_starting_any(tmp_path, args, message):
    r = subprocess.run(
        [sys.executable, "-m", "tde_bringup.graph", *args, "--out", str(tmp_path / "bag")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr, r.stderr
    assert list(tmp_path.iterdir()) == [] and not r.stdout, (list(tmp_path.iterdir()), r.stdout)


def test_graph_cli_names_an_out_it_cannot_create(tmp_path):
    """Found by review: an --out under a file ended in a NotADirectoryError traceback."""
    (tmp_path / "a_file").write_text("")
    r = subprocess.run(
        [sys.executable, "-m", "tde_bringup.graph", "--duration", "0.1", "--out", str(tmp_path / "a_file" / "bag")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr and str(tmp_path / "a_file") in r.stderr, r.stderr
    assert "Not a directory" in r.stderr, r.stderr


def test_graph_takes_a_parameters_file_and_ros_args_for_every_process(ros_env, tmp_path):
    """tde-graph --params-file FILE (a section per node) replaces its own settings (the variant, the
    duration); --param wins over the file; what follows --ros-args reaches every process."""
    params = tmp_path / "mine.yaml"
    params.write_text(
        "controller:\n  ros__parameters:\n    variant: task_ntsm\n    K: [0.8, 0.8]\n"
        "    k_sw: [7.0, 7.0]\n"
        "simulator:\n  ros__parameters:\n    duration_s: 0.3\n"
    )
    env = _env(ros_env)
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "tde_bringup.graph",
            "--out",
            str(tmp_path / "bag"),
            "--params-file",
            str(params),
            "--param",
            "k_sw:=[6.0, 6.0]",
            "--ros-args",
            "--log-level",
            "warn",
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert r.returncode == 0, r.stderr
    config = json.loads(read_bag(tmp_path / "bag", [c.CONTROLLER_CONFIG])[c.CONTROLLER_CONFIG][-1][1].data)
    assert config["variant"] == "task_ntsm" and config["params"]["K"] == [0.8, 0.8]
    assert config["params"]["k_sw"] == [6.0, 6.0]  # --param over the file
    assert len(read_bag(tmp_path / "bag", [c.JOINT_STATES])[c.JOINT_STATES]) == 301
    # the simulator's arm, as a ROS driver publishes it: latched, once, in the bag
    (description,) = read_bag(tmp_path / "bag", [c.ROBOT_DESCRIPTION])[c.ROBOT_DESCRIPTION]
    assert description[1].data == tde_description.urdf_text("planar2")
    logs = sorted((tmp_path / ".bag.logs").glob("*.log"))
    assert len(logs) == 3 and not any("[INFO]" in p.read_text() for p in logs)  # --log-level warn everywhere


def test_graph_refuses_a_malformed_parameters_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller: [1, 2\n")
    r = subprocess.run(
        [sys.executable, "-m", "tde_bringup.graph", "--out", str(tmp_path / "bag"), "--params-file", str(bad)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "cannot read the parameters file" in r.stderr and not (tmp_path / "bag").exists()
