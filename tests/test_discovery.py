"""What the recorder and tde-live take from the graph (tde_msgs_bridge.discovery): one rule for
the type a topic is taken with, and a QoS matched to its publishers."""

import json
import subprocess

from ros_helpers import program


def test_types_and_qos_are_taken_from_the_publishers_by_one_rule(ros_env):
    out = subprocess.run(program("discovery_probe"), env=ros_env(), capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr[-2000:]
    got = json.loads(out.stdout.strip().splitlines()[-1])
    found = got["published"]
    # a contract topic: its contract type, the other publisher named
    assert found["/joint_states"] == [
        "sensor_msgs/msg/JointState",
        "/joint_states is published as std_msgs/msg/String, not only as its contract type sensor_msgs/msg/JointState",
    ]
    # another topic: the one type the graph shows, or refused, naming the types
    assert found["/extra/one"] == ["std_msgs/msg/Int32", None]
    assert found["/extra/two"][0] is None
    assert "/extra/two is published with 2 types" in found["/extra/two"][1]
    assert "std_msgs/msg/Int32" in found["/extra/two"][1] and "std_msgs/msg/String" in found["/extra/two"][1]
    assert "/extra/none" not in found
    # QoS: best effort if a publisher is; transient local only where every publisher is
    assert got["qos"] == {
        "/joint_states": ["RELIABLE", "VOLATILE"],
        "/extra/two": ["RELIABLE", "VOLATILE"],
        "/extra/one": ["BEST_EFFORT", "VOLATILE"],
        "/extra/latched": ["RELIABLE", "TRANSIENT_LOCAL"],
        "/extra/none": ["RELIABLE", "VOLATILE"],
    }
