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
def decoded(bag):
    """{topic: [message]} of the whole bag as mcap_ros2 decodes it from the bag's own schemas."""
    from mcap_ros2.reader import read_ros2_messages

    (mcap,) = bag.glob("*.mcap")
    out = {}
    for m in read_ros2_messages(str(mcap)):
        out.setdefault(m.channel.topic, []).append(m.ros_msg)
    return out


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
    for arr in arrays[1:]:  # the first is drawn before any true pose came: on the URDF's tip
        by_ns = {m.ns: m for m in arr.markers}
        t = _stamp(arr.markers[0])
        assert t in states and all(m.header.frame_id == "world" for m in arr.markers)
        arm = [(p.x, p.y, p.z) for p in by_ns["arm"].points]
        assert len(arm) == 4 and arm[0] == (0.0, 0.0, 0.0)  # root, joint 1, joint 2, end effector
        q = states[t].position
        np.testing.assert_allclose(arm[2][:2], (math.cos(q[0]), math.sin(q[0])), atol=1e-12)  # l1 = 1 m
        x = true[t]
        trail = by_ns["trail"].points
        assert (trail[-1].x, trail[-1].y, trail[-1].z) == (x.x, x.y, x.z)
        assert len(trail) <= 3 * 30 + 1  # trail_s = 3 s at 30 arrays a second
        if "error" in by_ns:
            tail, head = by_ns["error"].points
            assert (tail.x, tail.y) == (x.x, x.y) and (head.x, head.y) == (ref[t].x, ref[t].y)
    # e = x_d - x of the same stamp, exactly, and its norm
    errors = decoded[c.TRACKING_ERROR]
    assert len(errors) >= len(arrays) - 3
    for e in errors:
        t = _stamp(e)
        want = [ref[t].x - true[t].x, ref[t].y - true[t].y, ref[t].z - true[t].z]
        assert list(e.name) == ["e_x", "e_y", "e_z", "e_norm"] and list(e.position[:3]) == want
        assert e.position[3] == math.sqrt(sum(v * v for v in want))


def _resolve(msg, path):
    """The value at a Foxglove-style message path (`.pose.position.x`, `.effort[1]`) of `msg`."""
    value = msg
    for name, index in re.findall(r"\.(\w+)(?:\[(\d+)\])?", path):
        value = getattr(value, name)
        if index:
            value = value[int(index)]
    return value


def test_the_foxglove_layout_shows_only_what_the_bag_holds(decoded):
    layout = json.loads((LAYOUTS / "tde.foxglove.json").read_text())
    panels = layout["configById"]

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
            for msg in decoded[topic][-5:]:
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
