"""What tde_msgs_bridge.discovery reads from the graph (tests/test_discovery.py): two nodes,
"publishers" and "other_publishers" (each its own participant), offer

- /joint_states as sensor_msgs/JointState (transient local) and as std_msgs/String (volatile);
- /extra/two as std_msgs/String and std_msgs/Int32;
- /extra/one as std_msgs/Int32, best effort, volatile;
- /extra/latched as std_msgs/String, transient local;

and a node "reader" prints, as one JSON line, what `published` gives for these and for
/extra/none (no publisher), and what `matching_qos` makes of reliable keep-all transient-local
requests on each.

    python discovery_probe.py
"""

import json
import time


def main():
    from tde_msgs_bridge.ros_env import apply_ros_defaults

    apply_ros_defaults()  # before rclpy
    import rclpy
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Int32, String

    from tde_msgs_bridge.discovery import matching_qos, published

    def qos(reliable=True, transient=False):
        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=10,
            reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
            durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE,
        )

    rclpy.init()
    other = rclpy.Context()  # a participant of its own: one participant takes one type per topic
    rclpy.init(context=other)
    pubs = rclpy.create_node("publishers")
    pubs2 = rclpy.create_node("other_publishers", context=other)
    keep = [
        pubs.create_publisher(JointState, "/joint_states", qos(transient=True)),
        pubs2.create_publisher(String, "/joint_states", qos()),
        pubs.create_publisher(String, "/extra/two", qos()),
        pubs2.create_publisher(Int32, "/extra/two", qos()),
        pubs.create_publisher(Int32, "/extra/one", qos(reliable=False)),
        pubs.create_publisher(String, "/extra/latched", qos(transient=True)),
    ]
    reader = rclpy.create_node("reader")
    names = {t: t for t in ("/joint_states", "/extra/two", "/extra/one", "/extra/latched", "/extra/none")}
    deadline = time.monotonic() + 20.0
    while time.monotonic() < deadline:  # until the graph shows every publisher
        if sum(reader.count_publishers(n) for n in names.values()) == len(keep):
            break
        time.sleep(0.05)
    found = published(reader, names)
    out = {"published": {t: list(v) for t, v in found.items()}, "qos": {}}
    for topic in names:
        request = QoSProfile(
            history=HistoryPolicy.KEEP_ALL,
            reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL,
        )
        got = matching_qos(reader, topic, request)
        out["qos"][topic] = [got.reliability.name, got.durability.name]
    print(json.dumps(out), flush=True)
    del keep
    rclpy.shutdown(context=other)
    rclpy.shutdown()


if __name__ == "__main__":
    main()
