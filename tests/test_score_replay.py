"""Offline scoring of bags, replay and counterfactual replay (issue 5)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from ros_helpers import exe, start, stop
from synthetic_bags import write_known_bag
from tde_analysis import bag as bag_module
from tde_analysis.bag import open_bag, write_bag
from tde_analysis.bag_run import load_run, read_run_rows
from tde_analysis.replay import counterfactual
from tde_analysis.score import main as score_main
from tde_analysis.score import score_bag, simulator_status_check
from tde_bringup.graph import run_graph
from tde_msgs_bridge import contract as c

# Bags the tests below only read (score, load, copy from), each written once for the module: the
# default known-error bag (20 s, with /sim/ee_pose_true) takes about 3 s to write.


@pytest.fixture(scope="module")
def known_bag(tmp_path_factory):
    """(path, truth) of write_known_bag with its defaults."""
    path = tmp_path_factory.mktemp("known") / "known"
    return path, write_known_bag(path)


@pytest.fixture(scope="module")
def measured_pose_bag(tmp_path_factory):
    """write_known_bag(with_true=False): the poses on /ee_pose only."""
    path = tmp_path_factory.mktemp("measured") / "arm"
    write_known_bag(path, with_true=False)
    return path


@pytest.fixture(scope="module")
def lagging_pose_bag(tmp_path_factory):
    """12 s, /ee_pose only, every pose stamped 0.3 ms before the state the reference answers."""
    path = tmp_path_factory.mktemp("lagging") / "lagging"
    write_known_bag(path, duration=12.0, with_true=False, pose_lag_ns=300_000)
    return path


@pytest.fixture(scope="module")
def afntsm_case1_run(module_ros_env, tmp_path_factory):
    """(bag, run_graph's result) of one lock-step run, afntsm, case 1, 1 s, for the tests that
    replay it; they only read the bag."""
    bag = tmp_path_factory.mktemp("afntsm_case1") / "bag"
    return bag, run_graph("afntsm", "1", 1.0, bag, env=module_ros_env(), timeout=120)


def test_score_of_known_errors_is_exact(known_bag):
    path, truth = known_bag
    s = score_bag(path)
    m = (truth["t"] >= 10.0 - 1e-9) & (truth["t"] <= 20.0 + 1e-9)
    err = np.linalg.norm(truth["x_d"] - truth["x"], axis=1)[m]
    assert s["x_source"] == c.EE_POSE_TRUE and not s["partial"]
    assert s["metrics"]["window"] == [10.0, 20.0] and s["metrics"]["samples"] == 10001
    assert s["metrics"]["max"] == pytest.approx(err.max(), rel=1e-12)
    assert s["metrics"]["rms"] == pytest.approx(np.sqrt(np.mean(err**2)), rel=1e-12)
    assert s["metrics"]["min"] == pytest.approx(err.min(), rel=1e-12)
    e = truth["e"][m]
    assert s["metrics"]["max_abs_x"] == pytest.approx(np.abs(e[:, 0]).max(), rel=1e-9)
    assert s["metrics"]["rms_y"] == pytest.approx(np.sqrt(np.mean(e[:, 1] ** 2)), rel=1e-9)
    tau = truth["tau"][m]
    assert s["metrics"]["tau_peak_1"] == pytest.approx(np.abs(tau[:, 0]).max(), rel=1e-12)
    assert s["metrics"]["chattering_2"] == pytest.approx(np.sum(np.abs(np.diff(tau[:, 1]))), rel=1e-9)
    assert s["label"] == "task_ntsm"


def _runs_equal(a, b):
    for name in ("t", "x_d", "x", "theta", "tau", "switching"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.counts == b.counts and a.x_source == b.x_source


@pytest.mark.parametrize("workers", [2, 3])
def test_a_bag_read_by_several_processes_equals_one_read_by_one(tmp_path, workers):
    truth = write_known_bag(tmp_path / "known", duration=5.0, with_switching=True)
    one = load_run(tmp_path / "known", read_run_rows(tmp_path / "known", workers=1))
    many = load_run(tmp_path / "known", read_run_rows(tmp_path / "known", workers=workers))
    _runs_equal(one, many)
    np.testing.assert_array_equal(many.x_d, truth["x_d"])  # all 5001 samples, none lost at a cut
    np.testing.assert_array_equal(many.switching, truth["switching"])
    np.testing.assert_array_equal(many.theta, np.tile([0.1, 0.2], (5001, 1)))


@pytest.mark.parametrize(
    "joint_names, config_joints",
    [
        (("joint2", "joint1"), None),  # a driver that orders the joints its own way
        (("wrist", "shoulder", "elbow"), ("shoulder", "elbow")),  # a real arm's names, recorded by the controller
    ],
)
def test_joint_angles_are_read_by_name(tmp_path, joint_names, config_joints):
    write_known_bag(tmp_path / "arm", duration=0.5, joint_names=joint_names, config_joints=config_joints)
    run = load_run(tmp_path / "arm")
    np.testing.assert_array_equal(run.theta, np.tile([0.1, 0.2], (501, 1)))


def test_a_bag_without_the_controllers_joints_says_which_are_missing(tmp_path):
    write_known_bag(tmp_path / "arm", duration=0.2, joint_names=("shoulder", "elbow"))
    with pytest.raises(ValueError, match=r"lacks joint\(s\) \['joint1', 'joint2'\]; got names \['shoulder', 'elbow'\]"):
        load_run(tmp_path / "arm")
    assert score_bag(tmp_path / "arm")["samples_total"] == 201  # scoring does not need the joints


def test_a_failed_worker_has_its_slice_read_by_the_caller(tmp_path, monkeypatch):
    """A worker that raises exits non-zero; its slice is decoded again in the calling process."""
    import os

    write_known_bag(tmp_path / "known", duration=3.0, with_switching=True)
    one = load_run(tmp_path / "known", read_run_rows(tmp_path / "known", workers=1))
    caller, decode = os.getpid(), bag_module._decode_slice
    read_here = []

    def decode_slice(*args):
        if os.getpid() != caller:
            raise RuntimeError("a worker failing")
        read_here.append(args[3])
        return decode(*args)

    monkeypatch.setattr(bag_module, "_decode_slice", decode_slice)
    _runs_equal(one, load_run(tmp_path / "known", read_run_rows(tmp_path / "known", workers=2)))
    assert len(read_here) == 2  # the caller's own slice and the failed worker's


def test_score_falls_back_to_measured_pose_and_says_so(measured_pose_bag):
    s = score_bag(measured_pose_bag)
    assert s["x_source"] == c.EE_POSE
    assert s["metrics"]["max"] > 0.01  # /ee_pose carries a 1 cm offset per axis in this bag


def test_truncated_bag_is_scored_as_partial(tmp_path, known_bag):
    mcap = next(known_bag[0].glob("*.mcap"))
    data = mcap.read_bytes()
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "cut.mcap").write_bytes(data[: int(len(data) * 0.6)])  # the recorder was killed: no summary, no yaml
    s = score_bag(cut)
    assert s["partial"] and any("cut short" in r for r in s["partial_reasons"])
    assert 0 < s["samples_total"] < 20001
    out = subprocess.run([sys.executable, "-m", "tde_analysis.score", str(cut)], capture_output=True, text=True)
    assert out.returncode == 0 and "PARTIAL" in out.stdout


def test_non_bag_folder_is_a_clear_error(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("hello")
    assert score_main([str(tmp_path)]) == 2
    assert f"{tmp_path} is no bag: it has no metadata.yaml and no .mcap file" in capsys.readouterr().err


def test_bag_without_needed_topics_names_them(tmp_path, capsys):
    recs = [r for r in __import__("synthetic_bags").known_error_records(1.0)[0] if r[0] != c.REFERENCE]
    write_bag(tmp_path / "noref", recs)
    assert score_main([str(tmp_path / "noref")]) == 2
    assert "lacks the topic(s) needed for scoring: /tde/reference" in capsys.readouterr().err


def test_several_bags_side_by_side_with_report(tmp_path, capsys, known_bag):
    a = known_bag[0]  # variant task_ntsm
    write_known_bag(tmp_path / "b", variant="afntsm")
    assert (
        score_main(
            [
                str(a),
                str(tmp_path / "b"),
                "--report",
                str(tmp_path / "rep"),
                "--json",
                str(tmp_path / "m.json"),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "MAX ratio row/column" in out and "100.0%" in out
    doc = json.loads((tmp_path / "rep" / "metrics.json").read_text())
    assert [r["label"] for r in doc["runs"]] == ["task_ntsm", "afntsm"]
    assert (tmp_path / "rep" / "report.md").read_text().startswith("# Tracking report")
    assert (tmp_path / "rep" / "error_norm.png").stat().st_size > 1000


@pytest.mark.parametrize("with_commands", [True, False])  # without: no torque command goes out
def test_replay_republishes_exactly_the_recorded_messages(ros_env, tmp_path, with_commands):
    write_known_bag(tmp_path / "orig", duration=1.0)
    env = ros_env()
    rec = start(
        [exe("tde_msgs_bridge", "recorder"), "--ros-args", "-p", f"out:={tmp_path / 'again'}"],
        env,
        tmp_path / "rec.log",
    )
    try:
        r = subprocess.run(
            [
                sys.executable,
                "-m",
                "tde_analysis.replay",
                str(tmp_path / "orig"),
                "--rate",
                "4",
                "--wait-subscribers",
                "1",
            ]
            + (["--with-commands"] if with_commands else []),
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert r.returncode == 0, r.stderr
        assert rec.wait(60) == 0, (tmp_path / "rec.log").read_text()
    finally:
        stop(rec)
    a = open_bag(tmp_path / "orig").messages
    if not with_commands:
        del a[c.COMMANDS]
    b = open_bag(tmp_path / "again").messages
    # the second recorder's own reports on /diagnostics are its, not the replay's
    own = [(t, m) for t, m in b.get(c.HEALTH, []) if m.status[0].hardware_id == c.RECORDER_HARDWARE_ID]
    assert own, "the recorder reports its health on /diagnostics"
    b[c.HEALTH] = [(t, m) for t, m in b[c.HEALTH] if m.status[0].hardware_id != c.RECORDER_HARDWARE_ID]
    b = {t: v for t, v in b.items() if v}
    log = (tmp_path / "rec.log").read_text()[-2000:]
    # without commands the replayed final status counts commands that no publisher sent here
    unseen = f"drain timeout (5 s); no publisher of {c.COMMANDS} in this graph: not recorded"
    assert (unseen in log) != with_commands, log
    assert set(a) == set(b), (sorted(a), sorted(b), log)
    for topic in a:
        assert len(a[topic]) == len(b[topic]), (topic, len(a[topic]), len(b[topic]), log)
        for (_, ma), (_, mb) in zip(a[topic], b[topic]):
            assert _fields(ma) == _fields(mb), topic


def _fields(msg):
    """A message as plain Python values, field by field (CDR padding aside, the bytes are equal too)."""
    if hasattr(msg, "__dataclass_fields__"):
        return {k: _fields(getattr(msg, k)) for k in msg.__dataclass_fields__ if k != "__msgtype__"}
    if isinstance(msg, np.ndarray):
        return msg.tolist()
    if isinstance(msg, list):
        return [_fields(v) for v in msg]
    return msg


def test_counterfactual_with_its_own_variant_reproduces_the_commands(afntsm_case1_run):
    bag, res = afntsm_case1_run
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}
    same = counterfactual(bag, "afntsm", {})
    assert same["compared"] == same["steps"] == 1001
    assert same["max_rel_diff"] <= 1e-9
    other = counterfactual(bag, "task_ntsm", {})
    assert other["max_rel_diff"] > 1e-3
    tweaked = counterfactual(bag, "afntsm", {"a": [100.0, 100.0]})
    assert tweaked["max_rel_diff"] > 1e-6


def test_a_run_on_other_joint_names_is_loaded_and_replayed_by_name(ros_env, tmp_path):
    """A real arm's driver names its joints its own way: the simulator and the controller run on
    `joints:=[shoulder, elbow]`, the controller records them in its config, and the bag's angles
    and counterfactual replay follow them (the angles equal the in-process loop's)."""
    from tde_core.closed_loop import simulate
    from tde_core.scenarios import Scenario

    joints = {"joints": ["shoulder", "elbow"]}
    res = run_graph(
        "afntsm",
        "1",
        0.5,
        tmp_path / "bag",
        seed=2,
        env=ros_env(),
        timeout=120,
        controller_params=joints,
        sim_params=joints,
    )
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}, res
    names = {tuple(m.name) for _, m in open_bag(tmp_path / "bag", [c.JOINT_STATES]).messages[c.JOINT_STATES]}
    assert names == {("shoulder", "elbow")}
    (description,) = open_bag(tmp_path / "bag", [c.ROBOT_DESCRIPTION]).messages[c.ROBOT_DESCRIPTION]
    assert '<joint name="shoulder"' in description[1].data and '<joint name="joint1"' not in description[1].data
    run = load_run(tmp_path / "bag")
    np.testing.assert_array_equal(run.theta, simulate("afntsm", Scenario("1", seed=2), 0.5).theta)
    same = counterfactual(tmp_path / "bag", "afntsm", {})
    assert same["compared"] == same["steps"] == 501 and same["max_rel_diff"] <= 1e-9


def test_bags_are_decoded_with_their_own_message_definitions(tmp_path):
    """The typestore comes from the definitions in the bag; without .msg definitions, from
    rosbags' Jazzy store; decoded messages are the same either way."""
    from types import SimpleNamespace

    from rosbags.interfaces import MessageDefinitionFormat
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    write_known_bag(tmp_path / "known", duration=0.1)
    with Reader(tmp_path / "known") as reader:
        store = bag_module.bag_typestore(reader.connections)
        assert set(store.fielddefs) < set(get_typestore(Stores.ROS2_JAZZY).fielddefs)  # only the bag's types
        assert {cn.msgtype for cn in reader.connections} <= set(store.fielddefs)
        jazzy = get_typestore(Stores.ROS2_JAZZY)
        for cn, _, data in reader.messages():
            assert _fields(store.deserialize_cdr(data, cn.msgtype)) == _fields(jazzy.deserialize_cdr(data, cn.msgtype))
    none = SimpleNamespace(
        msgtype="std_msgs/msg/String", msgdef=SimpleNamespace(format=MessageDefinitionFormat.NONE, data="")
    )
    assert bag_module.bag_typestore([none]).fielddefs == get_typestore(Stores.ROS2_JAZZY).fielddefs


# -- bags of a real arm: a tracker on its own clock, wall-clock stamps, safe commands, no simulator --


def test_poses_stamped_before_the_reference_are_joined_to_it(tmp_path, lagging_pose_bag):
    """A tracker stamps /ee_pose on its own clock, 0.3 ms before the state the reference answers:
    each reference takes the latest pose at or before it, and scores as the aligned bag."""
    write_known_bag(tmp_path / "aligned", duration=12.0, with_true=False)
    lagging = score_bag(lagging_pose_bag)
    assert lagging["samples_total"] == 12001
    assert lagging["metrics"] == score_bag(tmp_path / "aligned")["metrics"]
    _runs_equal(load_run(tmp_path / "aligned"), load_run(lagging_pose_bag))


def test_joint_states_stamped_before_the_reference_are_joined_to_it(tmp_path):
    write_known_bag(tmp_path / "arm", duration=0.5, joint_lag_ns=300_000)
    np.testing.assert_array_equal(load_run(tmp_path / "arm").theta, np.tile([0.1, 0.2], (501, 1)))
    assert load_run(tmp_path / "arm", max_age_s=0.0002).t.size == 0


def test_poses_older_than_the_max_age_are_not_joined(lagging_pose_bag):
    assert score_bag(lagging_pose_bag, max_age_s=0.0003)["samples_total"] == 12001
    with pytest.raises(
        ValueError,
        match=r"no complete sample: no reference has a position on /ee_pose stamped "
        r"at it or up to max_age_s = 0.0002 s before it \(references stamped "
        r"0.000000 to 12.000000 s, positions -0.000300 to 11.999700 s\)",
    ):
        score_bag(lagging_pose_bag, max_age_s=0.0002)


@pytest.mark.parametrize("max_age_s", [-0.001, float("nan"), float("inf"), "5 ms", None, True])
def test_an_invalid_max_age_is_a_clear_error(tmp_path, max_age_s):
    write_known_bag(tmp_path / "known", duration=0.1)
    for score in (load_run, score_bag):
        with pytest.raises(
            ValueError,
            match=r"max_age_s must be a finite number of seconds >= 0 \(0: exact "
            r"stamps only, default 0.005\), got ",
        ):
            score(tmp_path / "known", max_age_s=max_age_s)


def test_wall_clock_stamps_are_scored_from_the_first_reference(tmp_path, capsys, known_bag):
    epoch_ns = 1_700_000_000 * 10**9 + 123_456_789
    write_known_bag(tmp_path / "wall", duration=20.0, stamp_base_ns=epoch_ns)  # as long as known_bag
    sim, wall = score_bag(known_bag[0]), score_bag(tmp_path / "wall")
    assert (sim["t0_ns"], wall["t0_ns"]) == (0, epoch_ns)
    assert wall["metrics"]["window"] == [10.0, 20.0] and wall["window_note"] == "the second period"
    assert wall["metrics"] == sim["metrics"] and wall["t_end"] == 20.0
    assert not wall["partial"] and not sim["notes"]
    assert score_main([str(tmp_path / "wall")]) == 0
    assert "task_ntsm: t is measured from the stamp 1700000000.123457 s" in capsys.readouterr().out


def test_the_controllers_recorded_time_origin_is_the_runs(tmp_path):
    """A controller that started a second before the bag's first reference recorded its time origin:
    t is measured from it, as the controller's x_d(t) was."""
    epoch_ns = 1_700_000_000 * 10**9
    write_known_bag(
        tmp_path / "wall",
        duration=1.0,
        stamp_base_ns=epoch_ns,
        config_extra={"trajectory_time": "auto", "time_origin_ns": epoch_ns - 10**9},
    )
    run = load_run(tmp_path / "wall")
    assert run.t0_ns == epoch_ns - 10**9
    np.testing.assert_allclose(run.t, 1.0 + np.arange(1001) / 1000.0, rtol=0, atol=1e-12)


def test_safe_commands_without_a_reference_do_not_shift_the_torques(tmp_path):
    """The controller's watchdog and rejected inputs send a command with no reference: each torque
    is the command logged after its reference and before the next."""
    truth = write_known_bag(tmp_path / "safe", duration=1.0, safe_command_steps=(0, 3, 500, 999))
    run = load_run(tmp_path / "safe")
    np.testing.assert_array_equal(run.tau, truth["tau"])


def test_a_reference_whose_command_was_not_recorded_has_no_torque(tmp_path):
    truth = write_known_bag(tmp_path / "lost", duration=1.0, lost_command_steps=(3, 1000))
    tau = load_run(tmp_path / "lost").tau
    assert np.isnan(tau[[3, 1000]]).all()
    answered = np.setdiff1d(np.arange(1001), [3, 1000])
    np.testing.assert_array_equal(tau[answered], truth["tau"][answered])


def test_a_bag_without_simulator_status_is_not_partial(tmp_path, capsys):
    write_known_bag(tmp_path / "arm", with_true=False, sim_status=None)
    s = score_bag(tmp_path / "arm")
    assert not s["partial"] and s["partial_reasons"] == []
    assert s["notes"] == [
        "no simulator status: the bag has no /sim/status message (no simulator), so the message counts are not checked"
    ]
    assert score_main([str(tmp_path / "arm")]) == 0
    out = capsys.readouterr().out
    assert "PARTIAL" not in out and "task_ntsm: no simulator status" in out


def test_a_status_topic_without_messages_is_no_simulator():
    """Our recorder registers every contract topic: its bag of a real arm has /sim/status, empty."""
    assert simulator_status_check([], {c.SIM_STATUS: 0}) == simulator_status_check([], {})
    assert simulator_status_check([], {})[0] == []


def test_a_bag_with_simulator_status_but_no_final_one_is_partial(tmp_path):
    write_known_bag(tmp_path / "sim", sim_status="running")
    s = score_bag(tmp_path / "sim")
    assert (
        s["partial"]
        and s["partial_reasons"] == ["no final simulator status (run not finished when recording stopped)"]
        and s["notes"] == []
    )


def test_a_real_arms_bag_scores_as_the_simulated_one(tmp_path, measured_pose_bag):
    """All of it at once: wall-clock stamps, a lagging tracker, safe commands, no simulator."""
    write_known_bag(
        tmp_path / "arm",
        with_true=False,
        stamp_base_ns=1_700_000_000 * 10**9,
        pose_lag_ns=300_000,
        safe_command_steps=tuple(range(0, 20001, 7)),
        sim_status=None,
    )
    arm = score_bag(tmp_path / "arm")
    assert arm["metrics"] == score_bag(measured_pose_bag)["metrics"] and not arm["partial"]


def _statuses(*docs):
    """/sim/status records, logged after the run of known_error_records(duration=5.0)."""
    from synthetic_bags import _string

    return [(c.SIM_STATUS, "std_msgs/msg/String", 6_000_000_000 + i, _string(d)) for i, d in enumerate(docs)]


def _score_with(tmp_path, name, *docs):
    from synthetic_bags import known_error_records

    recs, _ = known_error_records(duration=5.0, sim_status=None)
    write_bag(tmp_path / name, recs + _statuses(*docs))
    return score_bag(tmp_path / name, window=(0.0, 5.0))


def test_only_the_runs_simulator_ends_the_run(tmp_path):
    """A spoofed final status (no counts, or another run id) does not make a bag complete; the
    run's own, with counts that match the bag, does; counts that differ make it PARTIAL."""
    n = 5001
    counts = {c.JOINT_STATES: n, c.EE_POSE: n, c.EE_POSE_TRUE: n, c.COMMANDS: n, c.REFERENCE: n}
    running = {"state": "running", "run_id": "r1", "steps": n}
    spoofed = _score_with(tmp_path, "spoofed", running, {"state": "finished", "published": {}})
    assert spoofed["partial"] and spoofed["partial_reasons"][0].startswith("no final simulator status")
    assert any("run id None is not the run's" in note for note in spoofed["notes"]), spoofed["notes"]
    no_counts = _score_with(tmp_path, "no_counts", running, {"state": "finished", "run_id": "r1", "published": {}})
    assert no_counts["partial"] and any("no message counts" in note for note in no_counts["notes"])
    other_run = _score_with(tmp_path, "other", running, {"state": "finished", "run_id": "r2", "published": counts})
    assert other_run["partial"] and any("'r2' is not the run's ('r1'" in note for note in other_run["notes"])
    genuine = _score_with(tmp_path, "genuine", running, {"state": "finished", "run_id": "r1", "published": counts})
    assert not genuine["partial"] and genuine["notes"] == [], genuine
    short = _score_with(
        tmp_path,
        "short",
        running,
        {"state": "finished", "run_id": "r1", "published": {**counts, c.JOINT_STATES: n - 10}},
    )
    assert short["partial"] and "/joint_states 5001/4991" in short["partial_reasons"][0]


def test_the_pose_topic_is_picked_by_what_the_bag_holds(tmp_path, capsys):
    """The recorder registers /sim/ee_pose_true also for a real arm, with no message: the scorer
    takes /ee_pose, which holds the poses (before: 'bag lacks /ee_pose'). A bag lacking what
    scoring needs lists every topic with its count."""
    from tde_analysis.bag import bag_info

    registered = [(c.EE_POSE_TRUE, "geometry_msgs/msg/PoseStamped")]
    write_known_bag(tmp_path / "arm", with_true=False, sim_status=None, duration=2.0, registered=registered)
    assert bag_info(tmp_path / "arm")["topics"][c.EE_POSE_TRUE]["count"] == 0
    s = score_bag(tmp_path / "arm", window=(0.0, 2.0))
    assert s["x_source"] == c.EE_POSE and s["samples_total"] == 2001
    write_bag(
        tmp_path / "poses_only",
        [r for r in __import__("synthetic_bags").known_error_records(duration=0.1)[0] if r[0] == c.EE_POSE],
        registered,
    )
    assert score_main([str(tmp_path / "poses_only")]) == 2
    err = capsys.readouterr().err
    assert (
        "lacks the topic(s) needed for scoring: /tde/reference; its topics (messages): /ee_pose (101), "
        "/sim/ee_pose_true (0)" in err
    ), err


def test_torques_are_paired_by_the_states_stamp(tmp_path, capsys):
    """The recorder logged commands up to 0.28 s late, and pairing by log time gave the wrong
    torque to most samples. With /tde/command_stamped every sample gets the torque sent for its
    state, and the report says how many were paired, and how."""
    truth = write_known_bag(
        tmp_path / "late",
        duration=3.0,
        stamped_commands=True,
        command_log_lag_ns=280_000_000,
        lost_command_steps=(5, 6),
    )
    s = score_bag(tmp_path / "late", window=(0.0, 3.0))
    run = s["_run"]
    assert run.tau_source == c.COMMAND_STAMPED and run.tau_paired == 3001 - 2
    answered = np.setdiff1d(np.arange(3001), [5, 6])
    np.testing.assert_array_equal(run.tau[answered], truth["tau"][answered])
    assert np.isnan(run.tau[[5, 6]]).all()
    assert score_main([str(tmp_path / "late"), "--window", "0", "3"]) == 0
    assert "torque for 2999 of 3001 samples, paired by stamp (/tde/command_stamped)" in capsys.readouterr().out


def test_counterfactual_replay_is_exact_whatever_the_recorder_logged_late(tmp_path, afntsm_case1_run):
    """Replay feeds the states as the controller saw them, each with the pose of its stamp: a bag
    whose poses the recorder logged 216 ms late (as once under load) replays to 0.0, not 2-7 N m."""
    from tde_analysis.bag import open_bag as read

    bag, res = afntsm_case1_run
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}
    contents = read(bag, raw=True)
    late = [
        (topic, contents.types[topic], t + (216_000_000 if topic == c.EE_POSE else 0), data)
        for topic, entries in contents.raw.items()
        for t, data in entries
    ]
    write_bag(tmp_path / "late", sorted(late, key=lambda r: r[2]))
    for replayed in (bag, tmp_path / "late"):
        same = counterfactual(replayed, "afntsm", {})
        assert same["compared"] == same["steps"] == 1001 and same["skipped"] == 0, (replayed, same["compared"])
        assert same["max_abs_diff"] == [0.0, 0.0] and same["paired_by"] == c.COMMAND_STAMPED, (
            replayed,
            same["max_abs_diff"],
        )


def test_counterfactual_replay_of_a_real_time_run_replays_the_states_answered(realtime_task_ntsm_run):
    """In real time the controller skips states it was too late for: replay feeds the ones it
    answered (from /tde/command_stamped), says how many it left out, and gives its torques again."""
    bag, res = realtime_task_ntsm_run  # task_ntsm, case nominal, 3 s (test_graph reads it too)
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}
    msgs = open_bag(bag, [c.JOINT_STATES, c.COMMAND_STAMPED]).messages
    states, answered = len(msgs[c.JOINT_STATES]), len(msgs[c.COMMAND_STAMPED])
    same = counterfactual(bag, "task_ntsm", {})
    print(f"{states} states, {answered} answered, {same['skipped']} left out")
    assert same["skipped"] == states - answered and same["compared"] == answered
    assert same["max_abs_diff"] == [0.0, 0.0], same["max_abs_diff"]
