"""Send references to a controller (reference:=topic) at given times of its own reference, and
print, as JSON, the time of /tde/reference at which each went out.

    python send_references.py NODE T:target:[X,Y] T:trajectory:{"stamp": S, "points": [[DT, X, Y], ...]} ...

Each item goes out once /tde/reference is stamped at T [s] or later: a target as a PoseStamped on
NODE/target, a trajectory as a MultiDOFJointTrajectory on NODE/trajectory (its header stamped S
[s]; each point DT [s] from it, at (X, Y)). It exits once every item went out, or when no
reference came for 10 s.
"""

import json
import sys
import time

from tde_msgs_bridge.ros_env import apply_ros_defaults

apply_ros_defaults()

import rclpy  # noqa: E402
from geometry_msgs.msg import PoseStamped, Transform  # noqa: E402
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint  # noqa: E402

from tde_msgs_bridge import contract as c  # noqa: E402


def _stamp(msg, seconds: float) -> None:
    ns = int(round(seconds * 1e9))
    msg.header.stamp.sec, msg.header.stamp.nanosec = ns // 1_000_000_000, ns % 1_000_000_000


def message(kind: str, spec):
    if kind == "target":
        msg = PoseStamped()
        msg.header.frame_id = c.FRAME_ID
        msg.pose.position.x, msg.pose.position.y = float(spec[0]), float(spec[1])
        msg.pose.orientation.w = 1.0
        return msg
    msg = MultiDOFJointTrajectory()
    msg.header.frame_id = c.FRAME_ID
    _stamp(msg, spec.get("stamp", 0.0))
    msg.joint_names = ["end_effector"]
    for dt, x, y in spec["points"]:
        point = MultiDOFJointTrajectoryPoint()
        tf = Transform()
        tf.translation.x, tf.translation.y = float(x), float(y)
        tf.rotation.w = 1.0
        point.transforms = [tf]
        ns = int(round(dt * 1e9))
        point.time_from_start.sec, point.time_from_start.nanosec = ns // 1_000_000_000, ns % 1_000_000_000
        msg.points.append(point)
    return msg


def main() -> int:
    node_name, items = sys.argv[1], []
    for arg in sys.argv[2:]:
        t, kind, spec = arg.split(":", 2)
        items.append((float(t), kind, json.loads(spec)))
    rclpy.init()
    probe = rclpy.create_node("send_references")
    pubs = {
        "target": probe.create_publisher(PoseStamped, f"{node_name}/target", c.status_qos()),
        "trajectory": probe.create_publisher(MultiDOFJointTrajectory, f"{node_name}/trajectory", c.status_qos()),
    }
    now = {"t": None, "wall": time.monotonic()}

    def on_reference(msg):
        now["t"], now["wall"] = c.stamp_to_ns(msg.header.stamp) / 1e9, time.monotonic()

    probe.create_subscription(PoseStamped, c.REFERENCE, on_reference, c.latest_qos())
    sent = []
    while items and time.monotonic() - now["wall"] < 10.0:
        rclpy.spin_once(probe, timeout_sec=0.001)
        if now["t"] is not None and now["t"] >= items[0][0]:
            t, kind, spec = items.pop(0)
            pubs[kind].publish(message(kind, spec))
            sent.append([kind, now["t"]])
    time.sleep(0.5)  # the reliable messages out before the node goes
    print(json.dumps({"sent": sent, "unsent": len(items)}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
