"""The node graph on the arms in space: the simulator on MuJoCo (`robot`, `engine`), the controller
on the arm's URDF (Pinocchio), lock-step over DDS. Each bag holds exactly one state, pose,
reference, diagnostics row and command per step, and its numbers are the in-process loop's
(tde_core.arms.simulate_arm, same seed) bit for bit."""

import json
import subprocess

import numpy as np
import pytest

import tde_description
from ros_helpers import exe
from tde_analysis.bag import read_bag
from tde_analysis.bag_run import load_run
from tde_analysis.replay import counterfactual
from tde_analysis.score import score_bag
from tde_bringup.graph import run_graph
from tde_core.arms import arm_scenario, simulate_arm
from tde_core.laws.layout import flat_internals
from tde_core.metrics import tracking_metrics
from tde_msgs_bridge import contract as c

GRAPH = exe("tde_bringup", "tde-graph")
SIMULATOR = exe("tde_sim_node", "simulator")
CONTROLLER = exe("tde_controller_node", "controller")
PER_STEP = (c.JOINT_STATES, c.EE_POSE, c.EE_POSE_TRUE, c.REFERENCE, c.DIAGNOSTICS, c.COMMAND_STAMPED, c.COMMANDS)


def _position(msg, m):
    p = msg.pose.position
    return (p.x, p.y, p.z)[:m]


def _stamp(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _xyz(point):
    return (point.x, point.y, point.z)


def _check_bag(bag, robot, variant, case, seed, duration):
    d = tde_description.DESCRIPTIONS[robot]
    msgs = read_bag(bag)
    steps = int(round(duration / 1e-3)) + 1
    counts = {t: len(msgs.get(t, ())) for t in PER_STEP}
    assert counts == dict.fromkeys(PER_STEP, steps), counts
    # the arm's description, with the names /joint_states uses
    (_, description), *more = msgs[c.ROBOT_DESCRIPTION]
    assert not more and all(f'<joint name="{name}"' in description.data for name in d.joint_names)
    config = json.loads(msgs[c.CONTROLLER_CONFIG][-1][1].data)
    assert (config["robot"], config["joints"]) == (robot, list(d.joint_names))
    status = [json.loads(m.data) for _, m in msgs[c.SIM_STATUS]]
    assert status[-1]["state"] == "finished", status[-1]
    running = [doc for doc in status if doc["state"] == "running"]
    assert running[-1]["scenario"] == {
        "case": case,
        "reading": "estimate",
        "cumulative": False,
        "seed": seed,
        "robot": robot,
        "engine": "mujoco",
    }

    # the arm drawn (tde_viz's markers, 30 Hz of stamps): root, n joints, end effector; its tip on
    # the true pose of the same stamp (the plant is the URDF's arm here), the trail ending there
    true_by_stamp = {_stamp(m): _position(m, 3) for _, m in msgs[c.EE_POSE_TRUE]}
    arrays = [m for _, m in msgs[c.MARKERS]]
    assert len(arrays) >= int(duration * 30) - 1, len(arrays)
    for arr in arrays[1:]:
        by_ns = {m.ns: m for m in arr.markers}
        x = true_by_stamp[_stamp(arr.markers[0])]
        assert len(by_ns["arm"].points) == d.n + 2
        np.testing.assert_allclose(_xyz(by_ns["arm"].points[-1]), x, atol=1e-6)
        assert _xyz(by_ns["trail"].points[-1]) == tuple(x)

    log = simulate_arm(robot, variant, arm_scenario(robot, case, seed), duration)
    states = [m for _, m in msgs[c.JOINT_STATES]]
    assert all(tuple(s.name) == d.joint_names for s in states)
    np.testing.assert_array_equal(np.array([s.position for s in states]), log.theta)
    np.testing.assert_array_equal(np.array([s.velocity for s in states]), log.dtheta)
    np.testing.assert_array_equal(np.array([m.data for _, m in msgs[c.COMMANDS]]), log.tau)
    np.testing.assert_array_equal(np.array([_position(m, d.m) for _, m in msgs[c.EE_POSE_TRUE]]), log.x_true)
    np.testing.assert_array_equal(np.array([_position(m, d.m) for _, m in msgs[c.EE_POSE]]), log.x_measured)
    np.testing.assert_array_equal(np.array([_position(m, d.m) for _, m in msgs[c.REFERENCE]]), log.x_d)
    # the bag as tde-score and replay read it (tde_analysis.bag_run): the arm's axes and joints
    run = load_run(bag)
    np.testing.assert_array_equal(run.theta, log.theta)
    np.testing.assert_array_equal(run.tau, log.tau)
    np.testing.assert_array_equal(run.x, log.x_true)
    np.testing.assert_array_equal(run.x_d, log.x_d)
    score = score_bag(bag)
    assert not score["partial"] and score["tau_paired"] == steps, score["partial_reasons"]
    window = (0.0, duration)
    assert score["metrics"]["max"] == tracking_metrics(log.t, log.error_norm, window)["max"]
    assert f"tau_rms_{d.n}" in score["metrics"] and "max_abs_z" in score["metrics"]
    # counterfactual replay with the recorded variant and gains: the recorded commands, exactly
    replay = counterfactual(bag, variant, {})
    assert replay["compared"] == steps and replay["max_abs_diff"] == [0.0] * d.n, replay["max_abs_diff"]
    # /tde/diagnostics: every internal under its name, equal to the in-process log's
    n, axes = d.n, (d.n if variant == "joint_ntsm" else d.m)
    names, _ = flat_internals(variant, n, axes, exclude=("gamma", "x_d", "theta_d"))
    diag = [m for _, m in msgs[c.DIAGNOSTICS]]
    assert list(diag[0].name) == list(names) + ["compute_time_us"]
    values = np.array([m.position for m in diag])
    for j, name in enumerate(names):
        key, _, axis = name.rpartition("_")
        np.testing.assert_array_equal(values[:, j], log.internals[key][:, int(axis)], err_msg=name)


def test_a_lockstep_panda_run_has_exact_counts_and_the_in_process_numbers(ros_env, tmp_path):
    """7 joints, 3 task axes, afntsm in case 1 (the estimate's lengths off by 8 % and varying)."""
    res = run_graph("afntsm", "1", 1.0, tmp_path / "bag", seed=3, env=ros_env(), timeout=180, robot="panda")
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}, res
    _check_bag(tmp_path / "bag", "panda", "afntsm", "1", 3, 1.0)


def test_tde_graph_robot_ur5e_from_the_command_line(ros_env, tmp_path):
    """`tde-graph --robot ur5e`: task_ntsm in case 3 (the pose's noise, seeded)."""
    r = subprocess.run(
        [GRAPH, "--robot", "ur5e", "--variant", "task_ntsm", "--case", "3", "--seed", "5", "--duration", "0.5"]
        + ["--out", str(tmp_path / "bag")],
        env=ros_env(),
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.strip().splitlines()[-1] == str(tmp_path / "bag")
    _check_bag(tmp_path / "bag", "ur5e", "task_ntsm", "3", 5, 0.5)


@pytest.mark.parametrize(
    "node, args, message",
    [
        (SIMULATOR, ["robot:=kuka"], "robot must be one of planar2, planar3, ur5e, panda"),
        (SIMULATOR, ["robot:=panda", "engine:=native"], "engine native is the paper's planar2 model"),
        (SIMULATOR, ["robot:=panda", "engine:=bullet"], "engine must be one of auto, native, mujoco"),
        (SIMULATOR, ["robot:=ur5e", "joints:=[a, b]"], "joints must name the arm's 6 joints"),
        (SIMULATOR, ["robot:=ur5e", "actuator_effort_limit:=[1.0, 1.0]"], "actuator_effort_limit must have shape (6,)"),
        (SIMULATOR, ["robot:=panda", "cumulative:=true"], "cumulative is the native planar2 scenarios' option"),
        (CONTROLLER, ["robot:=kuka"], "robot must be one of planar2, planar3, ur5e, panda"),
        (CONTROLLER, ["robot:=panda", "reference:=figure_eight"], "reference figure_eight is for the paper's planar2"),
        (CONTROLLER, ["robot:=panda", "mbar:=[0.1, 0.1]"], "mbar must have shape (7,)"),
        (CONTROLLER, ["robot:=panda", "l1_hat:=1.0"], "l1_hat"),
        # found by review: accepted, and ignored (the arm tracks its own circle)
        (CONTROLLER, ["robot:=ur5e", "trajectory_radius:=0.1"], "unknown parameter 'trajectory_radius'"),
        (CONTROLLER, ["robot:=planar3", "effort_limit:=[1.0, 1.0]"], "effort_limit must have shape (3,)"),
        # found by review: each started before
        (
            CONTROLLER,
            ["robot:=planar3", "joints:=[joint2, joint1, joint3]"],
            "are planar3's URDF joints in another order",
        ),
        (CONTROLLER, ["robot:=panda", "max_joints:=6"], "max_joints must be an integer in [7, "),
        (CONTROLLER, ["robot:=panda", "reading:=sideways"], "reading must be one of plant, estimate"),
        (SIMULATOR, ["robot:=panda", "reading:=sideways"], "reading must be one of plant, estimate"),
        (SIMULATOR, ["engine:=mujoco", "case:=1"], "case 1 with reading plant varies the arm's link lengths"),
        (SIMULATOR, ["engine:=mujoco", "cumulative:=true", "case:=2"], "on MuJoCo (planar2) each case stands alone"),
    ],
)
def test_an_arm_parameter_that_does_not_fit_is_refused_by_name(ros_env, tmp_path, node, args, message):
    cmd = [node, "--ros-args"] + [a for arg in args for a in ("-p", arg)]
    r = subprocess.run(cmd, env=ros_env(), capture_output=True, text=True, timeout=60)
    assert r.returncode != 0 and message in r.stderr, r.stderr[-2000:]
    assert "Traceback" not in r.stderr, r.stderr[-2000:]


def test_the_arm_nodes_take_their_per_joint_defaults_from_the_description():
    from tde_controller_node.parameters import law_parameters
    from tde_controller_node.parameters import parameters_for as controller_parameters
    from tde_core.arms import ArmEstimate, start_posture
    from tde_sim_node.parameters import parameters_for as simulator_parameters

    d = tde_description.DESCRIPTIONS["panda"]
    ctl, sim = controller_parameters("panda"), simulator_parameters("panda")
    assert ctl["joints"].default == sim["joints"].default == list(d.joint_names)
    assert ctl["effort_limit"].default == sim["actuator_effort_limit"].default == [87.0] * 4 + [12.0] * 3
    assert ctl["position_min"].default[3] == pytest.approx(-3.0718 - 0.1)  # the URDF limit less 0.1 rad
    assert ctl["position_max"].default[3] == pytest.approx(-0.0698 + 0.1)
    assert (
        sim["initial_theta"].default == start_posture("panda").tolist() and sim["initial_offset"].default == [0.0] * 3
    )
    gains = law_parameters("afntsm", "panda")
    assert gains["mbar"].default == ArmEstimate("panda").mbar.tolist() and gains["K"].default == [0.9] * 3
    assert gains["home"].default == start_posture("panda").tolist() and "l1_hat" not in gains
    # planar2 keeps the paper's tables
    assert controller_parameters("planar2")["effort_limit"].default == [500.0, 500.0]
    assert "l1_hat" in law_parameters("afntsm") and "home" not in law_parameters("afntsm")


def test_a_swapped_pair_of_joint_names_stays_two_joints_in_the_robot_description():
    """Found by review: the names were replaced one after the other, so joint1 -> joint2, then
    joint2 -> joint1 made both joint1."""
    import re

    from tde_sim_node.simulator import robot_description

    names = re.findall(r'<joint name="([^"]*)"', robot_description(["joint2", "joint1"]))
    assert names[:2] == ["joint2", "joint1"], names


def test_the_report_draws_every_axis_and_joint_of_an_arm_and_compares_with_the_paper_on_planar2_only():
    """Found by review: the figures drew 2 axes and 2 joints, and the paper's ratios were shown
    for bags of other arms."""
    from tde_analysis.score import paper_comparison
    from tde_core.figures import make_figures

    t = np.linspace(0.0, 1.0, 101)
    x_d = np.stack([0.3 + 0 * t, 0.15 * np.cos(t), 0.5 + 0.15 * np.sin(t)], axis=1)
    run = {"t": t, "x_d": x_d, "x": x_d + 1e-3, "tau": np.ones((101, 7)), "switching": np.ones((101, 3))}
    run["variant"] = "afntsm"
    metrics = {"afntsm": {"max": 1e-3, "rms": 1e-3, "window": (0.0, 1.0)}}
    figures = make_figures({"afntsm": run}, metrics)
    assert len(figures["axis_errors"].axes) == 3 and len(figures["torques"].axes) == 7
    assert len(figures["switching_task"].axes) == 3
    assert (figures["path"].axes[0].get_xlabel(), figures["path"].axes[0].get_ylabel()) == ("y [m]", "z [m]")
    scores = [
        {"case": "1", "robot": robot, "variant": v, "metrics": {"max": m, "rms": m}}
        for robot, v, m in (("panda", "afntsm", 1.0), ("planar2", "joint_ntsm", 10.0), ("planar2", "task_ntsm", 2.0))
    ]
    assert paper_comparison(scores) is None
    from tde_analysis.score import report_scenario

    assert report_scenario([{**s, "seed": "0", "reading": "estimate"} for s in scores]).endswith("robot panda, planar2")
    assert paper_comparison([{**s, "robot": "planar2"} for s in scores]) is not None


def test_robot_and_variant_cannot_change_before_configure(ros_env, tmp_path):
    """Found by review: with autostart false, a set of `robot` before configure was accepted,
    while the node's parameters had been declared for the robot it started with."""
    from ros_helpers import program, start, stop, wait_for_text

    env = ros_env()
    log = tmp_path / "controller.log"
    ctl = start([CONTROLLER, "--ros-args", "-p", "autostart:=false"], env, log)
    try:
        assert wait_for_text(log, "unconfigured (autostart false)", timeout=60), log.read_text()
        changes = ["controller", "robot:=panda", "controller", "variant:=task_ntsm"]
        r = subprocess.run(program("set_parameters", *changes), env=env, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        results = json.loads(r.stdout.strip().splitlines()[-1])
    finally:
        stop(ctl)
    for name in ("robot", "variant"):
        ok, reason = results[f"controller.{name}"]
        assert not ok and "fixed when the node starts" in reason, results
