"""The run made visible (issue 21, items 1 and 2): tde_viz's markers in a lock-step bag, the bag read
by Foxglove's own MCAP libraries (mcap, mcap_ros2) without a decode error, and the Foxglove and
PlotJuggler layouts checked path by path against such a bag."""

import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from tde_bringup.graph import run_graph
from tde_msgs_bridge import contract as c

LAYOUTS = Path(__file__).resolve().parent.parent / "tde_viz" / "layouts"
DURATION = 2.0
NAMESPACES = {"arm", "joints", "trail", "desired_path", "error"}


def _stamp(msg):
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


@pytest.fixture(scope="module")
def bag(module_ros_env, tmp_path_factory):
    """A lock-step afntsm run of the paper's arm, case 1, with the graph's markers."""
    out = tmp_path_factory.mktemp("viz") / "bag"
    res = run_graph("afntsm", "1", DURATION, out, env=module_ros_env(), timeout=180)
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}, res
    return out


@pytest.fixture(scope="module")
def messages(bag):
    """{topic: [(log time ns, message)]} of the whole bag in its order, as mcap_ros2 decodes it
    from the bag's own schemas (read once for the module)."""
    from mcap_ros2.reader import read_ros2_messages

    (mcap,) = bag.glob("*.mcap")
    out = {}
    for m in read_ros2_messages(str(mcap)):
        out.setdefault(m.channel.topic, []).append((m.log_time_ns, m.ros_msg))
    return out


@pytest.fixture(scope="module")
def decoded(messages):
    """{topic: [message]}."""
    return {topic: [msg for _, msg in rows] for topic, rows in messages.items()}


def test_the_bag_holds_the_markers_and_decodes_with_foxglove_libraries(bag, decoded):
    from mcap.reader import make_reader

    with open(next(bag.glob("*.mcap")), "rb") as f:
        summary = make_reader(f).get_summary()
    counts = {ch.topic: summary.statistics.channel_message_counts.get(cid, 0) for cid, ch in summary.channels.items()}
    assert {t: len(v) for t, v in decoded.items()} == {t: n for t, n in counts.items() if n}  # every one decoded
    assert len(decoded[c.ROBOT_DESCRIPTION]) == 1 and "<robot" in decoded[c.ROBOT_DESCRIPTION][0].data
    arrays = decoded[c.MARKERS]
    # one array per 1/30 s of stamps from stamp 0: 61 in 2 s (the last ones can miss the bag's close)
    assert 58 <= len(arrays) <= 61, len(arrays)
    grid = [_stamp(a.markers[0]) // 33_333_333 for a in arrays]
    assert grid == list(range(len(arrays))), grid
    assert all({m.ns for m in a.markers} <= NAMESPACES for a in arrays)
    assert {m.ns for m in arrays[-1].markers} == NAMESPACES
    states = {_stamp(m): m for m in decoded[c.JOINT_STATES]}
    true = {_stamp(m): m.pose.position for m in decoded[c.EE_POSE_TRUE]}
    ref = {_stamp(m): m.pose.position for m in decoded[c.REFERENCE]}
    on_tip = set()  # the stamps of arrays drawn on the URDF's tip
    for arr in arrays[1:]:  # the first is drawn before any true pose came: on the URDF's tip
        by_ns = {m.ns: m for m in arr.markers}
        t = _stamp(arr.markers[0])
        assert t in states and all(m.header.frame_id == "world" for m in arr.markers)
        arm = [(p.x, p.y, p.z) for p in by_ns["arm"].points]
        assert len(arm) == 4 and arm[0] == (0.0, 0.0, 0.0)  # root, joint 1, joint 2, end effector
        x = true[t]
        # case 1, read by the plant: drawn with the plant's link lengths, so the tip is the true x
        np.testing.assert_allclose(arm[-1], (x.x, x.y, 0.0), atol=1e-12)
        q = states[t].position
        assert 0.9 < math.hypot(*arm[2][:2]) < 1.5 and math.atan2(arm[2][1], arm[2][0]) == pytest.approx(q[0])
        trail = by_ns["trail"].points
        drawn = (trail[-1].x, trail[-1].y, trail[-1].z)  # the x the array was drawn with
        if drawn != (x.x, x.y, x.z):
            # The true pose was not in yet: under load one topic's backlog can run more than
            # MAX_WAITING arrays behind another's, and the array is drawn with the URDF's tip.
            assert drawn == arm[-1], (t, drawn, arm[-1], x)
            on_tip.add(t)
        assert len(trail) <= 3 * 30 + 1  # trail_s = 3 s at 30 arrays a second
        if "error" in by_ns:
            tail, head = by_ns["error"].points
            assert (tail.x, tail.y) == drawn[:2] and (head.x, head.y) == (ref[t].x, ref[t].y)
    print(f"{len(on_tip)} of {len(arrays) - 1} arrays drawn before their true pose came")
    # e = x_d - x of the same stamp, exactly (with the tip's x where the array was drawn on it), and its norm
    errors = decoded[c.TRACKING_ERROR]
    assert len(errors) >= len(arrays) - 3
    for e in errors:
        t = _stamp(e)
        want = [ref[t].x - true[t].x, ref[t].y - true[t].y, ref[t].z - true[t].z]
        assert list(e.name) == ["e_x", "e_y", "e_z", "e_norm"]
        if t in on_tip:
            np.testing.assert_allclose(e.position[:3], want, atol=1e-12)
        else:
            assert list(e.position[:3]) == want
            assert e.position[3] == math.sqrt(sum(v * v for v in want))


def _resolve(msg, path):
    """The value at a Foxglove-style message path (`.pose.position.x`, `.effort[1]`) of `msg`."""
    value = msg
    for name, index in re.findall(r"\.(\w+)(?:\[(\d+)\])?", path):
        value = getattr(value, name)
        if index:
            value = value[int(index)]
    return value


@pytest.fixture(scope="module")
def log_times(messages):
    """{topic: [log time, ns]} in the bag's order, and the bag's first and last log time."""
    out = {topic: [t for t, _ in rows] for topic, rows in messages.items()}
    every = [t for times in out.values() for t in times]
    return out, min(every), max(every)


def test_the_foxglove_layout_shows_only_what_the_bag_holds(decoded, log_times):
    layout = json.loads((LAYOUTS / "tde.foxglove.json").read_text())
    panels = layout["configById"]
    times, first, last = log_times

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node["first"]) + leaves(node["second"])

    assert sorted(leaves(layout["layout"])) == sorted(panels)  # every panel placed, none missing
    checked = 0
    for pid, config in panels.items():
        if pid.startswith("3D!"):
            assert set(config["topics"]) <= set(decoded), config["topics"]
            assert config["followTf"] == "world"
        for series in config.get("paths", []):
            topic, path = re.match(r"(/[\w/]+?)(\..*)", series["value"]).groups()
            assert topic in decoded, series
            # A plot's x is its time base minus the bag's first log time; the log times are the
            # recorder's wall clock, a lock-step bag's header stamps sim time from 0, so only the
            # receive time puts the points inside the bag's time range (with header stamps
            # Foxglove plots them decades before it, and shows empty axes).
            method = series.get("timestampMethod", "receiveTime")
            for msg, log_ns in list(zip(decoded[topic], times[topic], strict=True))[-5:]:
                x_ns = (_stamp(msg) if method == "headerStamp" else log_ns) - first
                assert 0 <= x_ns <= last - first, (series, method, x_ns / 1e9)
                value = _resolve(msg, path)
                assert isinstance(value, float) and math.isfinite(value), series
                field, index = re.fullmatch(r"\.(position|effort)\[(\d+)\]", path).groups()
                assert msg.name[int(index)] == series["label"], (series, list(msg.name))  # labelled by name
            checked += 1
    assert checked == 14, checked


def test_the_plotjuggler_layout_shows_only_what_the_bag_holds(decoded):
    root = ET.parse(LAYOUTS / "tde.plotjuggler.xml").getroot()
    names = []
    for curve in root.iter("curve"):
        names += [curve.get("curve_x"), curve.get("curve_y")] if curve.get("curve_x") else [curve.get("name")]
    assert len(names) >= 15
    for name in names:
        # PlotJuggler's ROS 2 series: <topic>/<field>/... ; a JointState's as <topic>/<joint name>/<array>
        topic = max((t for t in decoded if name.startswith(t + "/")), key=len, default=None)
        assert topic is not None, name
        rest = name[len(topic) + 1 :].split("/")
        for msg in decoded[topic][-5:]:
            if hasattr(msg, "name") and hasattr(msg, "effort"):
                joint, array = rest
                values = getattr(msg, array)
                assert joint in msg.name and len(values) == len(msg.name), (name, list(msg.name))
                value = values[list(msg.name).index(joint)]
            else:
                value = _resolve(msg, "".join("." + part for part in rest))
            assert isinstance(value, float) and math.isfinite(value), name


def test_the_drawing_keeps_the_last_seconds_and_restarts_with_a_new_run():
    from tde_description import urdf_text
    from tde_msgs_bridge.markers import ArmDrawing, stamp_ns

    drawing = ArmDrawing(urdf_text("planar2"), "", trail_s=0.1, path_s=0.2)
    assert drawing.kin.ee_frame == "ee" and drawing.joint_names == ("joint1", "joint2")
    for k in range(10):
        chain, x = drawing.add(k * 50_000_000, [0.1 * k, 0.0], (1.0, float(k), 0.0))
    assert len(drawing.trail) == 3 and len(drawing.path) == 5  # 0.1 s and 0.2 s back from 0.45 s
    np.testing.assert_allclose(x, (2.2 * math.cos(0.9), 2.2 * math.sin(0.9), 0.0), atol=1e-12)  # l1 + l2
    drawing.add(0, [0.0, 0.0], None)  # stamped before the last: a new run
    assert len(drawing.trail) == 1 and len(drawing.path) == 0
    with pytest.raises(ValueError, match="unknown ee_frame 'tool'"):
        ArmDrawing(urdf_text("planar2"), "tool", 1.0, 1.0)
    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState

    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = 3, 250
    assert stamp_ns(serialize_message(msg)) == 3_000_000_250
    assert stamp_ns(b"\x00\x00" + bytes(20)) is None  # big-endian CDR: not read


def test_the_animation_draws_the_arm_whose_tip_is_the_recorded_x(bag, tmp_path):
    import subprocess
    import sys

    from PIL import Image

    from tde_analysis.animate import arm_kinematics, plant_length_scale
    from tde_analysis.bag_run import load_run

    out = tmp_path / "run.gif"
    r = subprocess.run(
        [sys.executable, "-m", "tde_analysis.animate", str(bag), str(out), "--window", "0.5", "2.0"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    with Image.open(out) as gif:
        assert gif.n_frames == 15 and gif.size == (360, 360)
    assert out.stat().st_size < 5e6
    run, kin, scale = load_run(bag), arm_kinematics(bag), plant_length_scale(bag)
    assert scale is not None and kin.n == 2  # case 1 read by the plant: its links vary
    for i in (0, len(run.t) // 2, len(run.t) - 1):
        kin.set_length_scale(scale(run.t[i] + run.t0_ns / 1e9))
        np.testing.assert_allclose(kin.chain_points(run.theta[i])[-1][:2], run.x[i], atol=1e-12)
    r = subprocess.run(
        [sys.executable, "-m", "tde_analysis.animate", str(bag), str(tmp_path / "x.gif"), "--window", "5", "6"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 2 and "no sample in the window 5..6 s (the run spans 0..2 s)" in r.stderr, r.stderr


def _cdr(msg):
    from rclpy.serialization import serialize_message

    return serialize_message(msg)


def _state(k, q, names=("joint1", "joint2")):
    from sensor_msgs.msg import JointState

    m = JointState(name=list(names), position=[float(v) for v in q])
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
    return _cdr(m)


def _pose(k, xyz):
    from geometry_msgs.msg import PoseStamped

    m = PoseStamped()
    m.header.stamp.sec, m.header.stamp.nanosec = divmod(k * 1_000_000, 1_000_000_000)
    m.pose.position.x, m.pose.position.y, m.pose.position.z = xyz
    return _cdr(m)


def test_the_maker_pairs_by_stamp_and_never_raises_on_what_it_cannot_read():
    from std_msgs.msg import String

    from tde_description import urdf_text
    from tde_msgs_bridge.markers import PARAMETERS, MarkerMaker

    maker = MarkerMaker({name: spec.default for name, spec in PARAMETERS.items()})
    assert maker.state_message(_state(0, (0, 0))) == []  # no URDF yet: nothing drawn
    maker.description(String(data=urdf_text("planar2")))
    # state 0 with no reference flowing yet: drawn at once, on the URDF's tip, without an error
    ((topic, arr),) = maker.state_message(_state(0, (0.0, 0.0)))
    assert topic == c.MARKERS and {m.ns for m in arr.markers} == NAMESPACES - {"error"}
    maker.reference(_pose(0, (1.0, 1.0, 0.0)))
    # the next array (34 ms) waits for its own x_d and x, then takes them, not the newest
    assert maker.state_message(_state(34, (0.1, 0.2))) == []
    maker.reference(_pose(35, (9.0, 9.0, 0.0)))  # a later one: not this state's
    assert maker.true_pose(_pose(34, (1.5, 0.5, 0.0))) == []  # the reference of 34 still missing
    out = dict(maker.reference(_pose(34, (1.6, 0.7, 0.0))))
    assert list(out[c.TRACKING_ERROR].position) == pytest.approx([0.1, 0.2, 0.0, math.hypot(0.1, 0.2)])
    arrow = next(m for m in out[c.MARKERS].markers if m.ns == "error").points
    assert [(p.x, p.y) for p in arrow] == [(1.5, 0.5), (1.6, 0.7)]
    # a state without the URDF's joints, one with a NaN, and bytes that are no JointState
    for k, data in ((67, _state(67, (0.0,), names=("joint1",))), (100, _state(100, (math.nan, 0.0)))):
        assert maker.take(maker.state_message, data) == []  # waits for its x_d and x
        assert maker.reference(_pose(k, (1.0, 1.0, 0.0))) == maker.true_pose(_pose(k, (1.0, 1.0, 0.0))) == []
    assert maker.counts["bad_states"] == 2 and "not finite" in maker.problem
    broken = bytearray(_state(134, (0.0, 0.0)))
    broken[20:] = b"\xff" * (len(broken) - 20)  # the name array's length runs past the message
    maker.refs.newest = maker.trues.newest = None  # no pose flowing: drawn at once
    assert maker.take(maker.state_message, bytes(broken)) == []
    assert maker.counts["unreadable"] == 1 and maker.problem.startswith("cannot draw from a message")


def test_the_report_holds_the_animation_of_the_afntsm_run(bag, tmp_path):
    """tde-score scores without the joints; the report's animation reads them (make demo's
    report had none before)."""
    from PIL import Image

    from tde_analysis.score import score_bag, write_report

    score = score_bag(bag)
    assert score["_run"].theta is None  # scored without /joint_states
    figures = write_report([score], tmp_path / "report")
    gif = tmp_path / "report" / "animation.gif"
    assert figures["animation"] == str(gif) and gif.stat().st_size < 5e6
    with Image.open(gif) as im:
        assert im.n_frames >= 2
    assert "](animation.gif)" in (tmp_path / "report" / "report.md").read_text()
