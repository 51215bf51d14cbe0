"""The arm drawn for Foxglove and RViz, from what the graph already publishes.

`MarkerMaker` takes /robot_description (the URDF), /joint_states, /tde/reference and
/sim/ee_pose_true as they come, as CDR bytes, and once per 1 / `rate_hz` of the states' stamps
(30 Hz by default; in lock-step that is sim time, so a bag holds the same number at any speed)
makes, stamped like that state:

/tde/markers (visualization_msgs/MarkerArray), in `frame_id` (default world, the URDF's root):
    ns "arm"           LINE_STRIP  the root, each joint's origin and the end effector, from the
                                   URDF's forward kinematics of the measured joint positions
                                   (tde_core.robot.RobotKinematics.chain_points)
    ns "joints"        SPHERE_LIST the joints' origins
    ns "desired_path"  LINE_STRIP  x_d at each array of the last `path_s`
    ns "trail"         LINE_STRIP  the end effector x at each array of the last `trail_s`
    ns "error"         ARROW       from x to x_d: the tracking error e = x_d - x (the paper's)
/tde/tracking_error (sensor_msgs/JointState, named fields as /tde/diagnostics): e_x, e_y, e_z
    and e_norm = |e| [m], for plots.

x is /sim/ee_pose_true when the simulator publishes it, else the URDF's end effector (a real
arm). Where the plant's links vary (the paper's case 1 read by the plant, which the simulator's
"running" /sim/status names), the arm is drawn with the plant's lengths of the state's time, so
its tip is the true x. x_d and x are those stamped like the state: the array waits for them
while their topics flow (at most MAX_WAITING arrays wait). The end effector is `ee_frame`, or
the URDF's tip link when that is empty. A state stamped earlier than the last one (a new run)
clears the path and the trail. Only the messages of an array are deserialized: the others cost a
look at their stamp.

The recorder runs a MarkerMaker on what it records (its `draw_markers`, on by default), so every
bag holds the markers at no cost to the graph: no other reader, no other process. The `markers`
node runs one on its own (for bags made by another recorder, `ros2 bag record`, and for a live
view without a recorder): its inputs are reliable, keep-last 1000, so a fast lock-step run loses
none to a short stall of the node, and the writers, keep-last themselves, are never held back.
"""

from __future__ import annotations

import math
import struct
import sys
from collections import deque

from tde_msgs_bridge.ros_env import apply_ros_defaults

apply_ros_defaults()  # before rclpy is imported: the ROS environment defaults
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import Point, PoseStamped  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import ColorRGBA, String  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from tde_msgs_bridge import contract as c  # noqa: E402
from tde_msgs_bridge.node_runner import run_nodes, steady_timer  # noqa: E402
from tde_msgs_bridge.parameters import Spec, declare, describe  # noqa: E402

PARAMETERS = {
    "rate_hz": Spec(30.0, "marker arrays per second of the states' stamps [Hz]", (0.1, 1000.0)),
    "frame_id": Spec("world", "the frame of the markers: the URDF's root"),
    "ee_frame": Spec("", "the URDF link drawn as the end effector; empty: the URDF's tip link"),
    "trail_s": Spec(3.0, "how far back the end effector's trail goes [s of stamps]", (0.0, 600.0)),
    "path_s": Spec(20.0, "how far back the desired path goes [s of stamps]", (0.0, 600.0)),
}

# colours (r, g, b, a) and sizes [m]: lines and arrows thin beside a link, readable at 2 m
ARM, JOINTS, PATH, TRAIL, ERROR = (
    (0.55, 0.6, 0.7, 1.0),
    (0.15, 0.2, 0.3, 1.0),
    (0.1, 0.7, 0.2, 0.9),
    (1.0, 0.55, 0.0, 0.9),
    (0.9, 0.1, 0.1, 1.0),
)
LINK_WIDTH, JOINT_SIZE, LINE_WIDTH, ARROW_SHAFT, ARROW_HEAD = 0.03, 0.06, 0.008, 0.006, 0.015
ERROR_FIELDS = ("e_x", "e_y", "e_z", "e_norm")  # /tde/tracking_error's names [m]
# An array waits for the x_d and x of its state's stamp while their topics flow (a message of
# theirs stamped within FLOWING_NS), and at most MAX_WAITING arrays wait: the recorder reads its
# topics in turn, and under load one topic's backlog can run some periods behind another's.
FLOWING_NS = 10_000_000_000
MAX_WAITING = 10


def stamp_ns(data: bytes) -> int | None:
    """The header stamp [ns] of a serialized message that starts with a std_msgs/Header
    (JointState, PoseStamped), read from its CDR bytes; None unless little-endian CDR."""
    if len(data) < 12 or data[:2] != b"\x00\x01":
        return None
    sec, nanosec = struct.unpack_from("<iI", data, 4)
    return sec * 1_000_000_000 + nanosec


def _position(data):
    """(x, y, z) of a serialized PoseStamped; None for none, or a position that is not finite."""
    if data is None:
        return None
    p = deserialize_message(data, PoseStamped).pose.position
    xyz = (p.x, p.y, p.z)
    return xyz if all(math.isfinite(v) for v in xyz) else None


def _marker(ns, kind, frame_id, stamp, colour, scale, points):
    m = Marker(ns=ns, id=0, type=kind, action=Marker.ADD)
    m.header.frame_id, m.header.stamp = frame_id, stamp
    m.pose.orientation.w = 1.0
    m.scale.x, m.scale.y, m.scale.z = scale
    m.color = ColorRGBA(r=colour[0], g=colour[1], b=colour[2], a=colour[3])
    m.points = [Point(x=float(p[0]), y=float(p[1]), z=float(p[2])) for p in points]
    return m


class ArmDrawing:
    """What the markers draw, apart from ROS: the kinematics of the URDF, the trail and the path.

    `add(t_ns, q, x_d, x)` takes the joint positions of a state (in `joint_names` order), its
    x_d and its true end-effector position x (3 values each, or None: x is then the URDF's end
    effector) and returns the arm's polyline and x; the deques keep (t_ns, point) of the last
    trail_s and path_s."""

    def __init__(self, urdf_text: str, ee_frame: str, trail_s: float, path_s: float):
        from tde_core.robot import RobotKinematics, tip_link, urdf_links

        links = urdf_links(urdf_text)
        ee = ee_frame or tip_link(urdf_text)
        if ee not in links:
            raise ValueError(f"unknown ee_frame {ee!r}: the URDF's links are {', '.join(links)}")
        self.kin = RobotKinematics(urdf_text, ee, (0, 1, 2))
        self.joint_names = self.kin.joint_names
        self.trail_ns, self.path_ns = int(trail_s * 1e9), int(path_s * 1e9)
        self.trail: deque = deque()
        self.path: deque = deque()
        self.last_ns = None

    def add(self, t_ns, q, x_d, x=None):
        if self.last_ns is not None and t_ns < self.last_ns:  # a new run
            self.trail.clear(), self.path.clear()
        self.last_ns = t_ns
        chain = self.kin.chain_points(q)
        x = tuple(chain[-1]) if x is None else x
        self.trail.append((t_ns, x))
        if x_d is not None:
            self.path.append((t_ns, x_d))
        for points, span in ((self.trail, self.trail_ns), (self.path, self.path_ns)):
            while points and t_ns - points[0][0] > span:
                points.popleft()
        return chain, x

    def markers(self, chain, x, x_d, frame_id, stamp) -> MarkerArray:
        arr = MarkerArray()
        arr.markers = [
            _marker("arm", Marker.LINE_STRIP, frame_id, stamp, ARM, (LINK_WIDTH, 0.0, 0.0), chain),
            _marker("joints", Marker.SPHERE_LIST, frame_id, stamp, JOINTS, (JOINT_SIZE,) * 3, chain[1:-1]),
            _marker("trail", Marker.LINE_STRIP, frame_id, stamp, TRAIL, (LINE_WIDTH, 0, 0), [p for _, p in self.trail]),
            _marker(
                "desired_path", Marker.LINE_STRIP, frame_id, stamp, PATH, (LINE_WIDTH, 0, 0), [p for _, p in self.path]
            ),
        ]
        if x_d is not None:
            arrow = (ARROW_SHAFT, ARROW_HEAD, 0.0)
            arr.markers.append(_marker("error", Marker.ARROW, frame_id, stamp, ERROR, arrow, [x, x_d]))
        return arr


class _Recent:
    """The last messages of a topic by stamp (serialized), and the stamp of the newest."""

    def __init__(self, size=2048):  # 2 s at 1 kHz: more than MAX_WAITING arrays span
        self.by_stamp: dict = {}
        self.order: deque = deque()
        self.size, self.newest = size, None

    def add(self, t_ns, data):
        if t_ns not in self.by_stamp:
            self.order.append(t_ns)
            if len(self.order) > self.size:
                self.by_stamp.pop(self.order.popleft(), None)
        self.by_stamp[t_ns] = data
        self.newest = t_ns

    def flowing(self, t_ns, within_ns=FLOWING_NS):
        """A message came stamped within `within_ns` of `t_ns`: one stamped `t_ns` is expected."""
        return self.newest is not None and abs(t_ns - self.newest) <= within_ns


def plant_length_scale(scenario: dict):
    """t [s of stamps] -> the plant's link lengths over the URDF's (RobotKinematics'
    set_length_scale) for a run of the paper's arm whose plant's links vary (case 1, reading
    plant), from the scenario a simulator's "running" /sim/status names; None otherwise: the
    plant is the URDF's arm."""
    import numpy as np

    from tde_core.model import ArmModel
    from tde_core.scenarios import make_scenario

    if scenario.get("robot", "planar2") != "planar2" or scenario.get("engine", "native") != "native":
        return None
    try:
        s = make_scenario(
            scenario.get("case", "nominal"), scenario.get("reading", "plant"), 0, bool(scenario.get("cumulative"))
        )
    except (TypeError, ValueError):
        return None
    if not (s.kinematic_uncertainty and s.reading == "plant"):
        return None
    nominal = np.asarray(ArmModel().link_lengths, float)
    return lambda t: s.plant_lengths(t, nominal) / nominal


def validate(p: dict) -> None:
    """ValueError naming the first of the PARAMETERS' values `p` that is out of its range."""
    for name in ("rate_hz", "trail_s", "path_s"):
        lo, hi = PARAMETERS[name].range
        if not lo <= p[name] <= hi:
            raise ValueError(f"{name} must be in [{lo:g}, {hi:g}], got {p[name]}")
    if not p["frame_id"]:
        raise ValueError("frame_id must name a frame, got an empty string")


class MarkerMaker:
    """The drawing of a run from its messages, as they come: `description(msg)` with the URDF and
    `status(msg)` with /sim/status (std_msgs/String), `state_message(data)`, `reference(data)`
    and `true_pose(data)` with the CDR bytes of /joint_states, /tde/reference and
    /sim/ee_pose_true. Each returns what is due to go out, [(topic, message)]: a MarkerArray on
    /tde/markers and, with an x_d, the error on /tde/tracking_error. `take(method, msg)` calls one
    and never raises: what it cannot read is counted and said in `problem`. `p`: the
    PARAMETERS' values. `counts`, `state` and `problem` (None, or what was last wrong) are for a
    health report."""

    def __init__(self, p: dict):
        validate(p)
        self.p = p
        self.period_ns = round(1e9 / p["rate_hz"])
        self.next_ns = None
        self.drawing = None
        self.order = None  # JointState names -> indexes of the URDF's joints, for the last names seen
        self.refs, self.trues = _Recent(), _Recent()  # /tde/reference, /sim/ee_pose_true by stamp
        self.due: deque = deque()  # (stamp, serialized state) of each array waiting for its x_d and x
        self.counts = {"arrays": 0, "bad_states": 0, "unreadable": 0}
        self.state, self.problem = "waiting for /robot_description", None
        self.msg_error = JointState(name=list(ERROR_FIELDS))
        self.length_scale = None  # t -> the plant's link scale (plant_length_scale), or None
        # What plant_length_scale imports (numba among it), now: imported at a run's "running"
        # status, it stalled the recorder for 0.4 s or more while the run's first messages came.
        import tde_core.model  # noqa: F401
        import tde_core.scenarios  # noqa: F401

    def take(self, method, msg) -> list:
        """`method(msg)`, or [] when it raised (a message it cannot read: counted, and said)."""
        try:
            return method(msg)
        except Exception as exc:  # a malformed message must not stop a recorder
            self.counts["unreadable"] += 1
            self.problem = f"cannot draw from a message ({type(exc).__name__}: {exc})"
            return []

    def description(self, msg) -> list:
        try:
            self.drawing = ArmDrawing(msg.data, self.p["ee_frame"], self.p["trail_s"], self.p["path_s"])
        except Exception as exc:  # Pinocchio's parser raises its own errors
            self.drawing, self.problem = None, f"cannot draw the robot_description: {exc}"
            return []
        self.order, self.next_ns, self.problem = None, None, None
        self.due.clear()
        self.state = f"drawing {len(self.drawing.joint_names)} joints to {self.drawing.kin.ee_frame}"
        return []

    def status(self, msg) -> list:
        """A /sim/status (std_msgs/String): a "running" one names the run's scenario, whose plant
        links (case 1) the arm is drawn with."""
        try:
            doc = c.json_doc(msg.data)
        except ValueError:
            return []
        if doc.get("state") == "running" and isinstance(doc.get("scenario"), dict):
            self.length_scale = plant_length_scale(doc["scenario"])
        return []

    def reference(self, data) -> list:
        return self._pose(self.refs, data)

    def true_pose(self, data) -> list:
        return self._pose(self.trues, data)

    def _pose(self, recent, data):
        t_ns = stamp_ns(data)
        if t_ns is None:
            return []
        recent.add(t_ns, data)
        return self._drain()

    def state_message(self, data) -> list:
        t_ns = stamp_ns(data)
        if self.drawing is None or t_ns is None:
            return []
        if self.next_ns is not None and self.next_ns - self.period_ns <= t_ns < self.next_ns:
            return []  # within the period of the last array
        self.next_ns = (t_ns // self.period_ns + 1) * self.period_ns
        self.due.append((t_ns, data))
        return self._drain()

    def _drain(self):
        """Draw the waiting arrays, oldest first, each once its x_d and x came (or their topics do
        not flow), or with what there is once more than MAX_WAITING wait."""
        out = []
        while self.due:
            t_ns = self.due[0][0]
            complete = all(t_ns in r.by_stamp or not r.flowing(t_ns) for r in (self.refs, self.trues))
            if not complete and len(self.due) <= MAX_WAITING:
                break
            out += self._draw(*self.due.popleft())
        return out

    def _draw(self, t_ns, data):
        msg = deserialize_message(data, JointState)
        q = self._positions(msg)
        if q is None:
            return []
        x_d, x = (_position(r.by_stamp.get(t_ns)) for r in (self.refs, self.trues))
        if self.length_scale is not None:
            self.drawing.kin.set_length_scale(self.length_scale(t_ns / 1e9))
        chain, x = self.drawing.add(t_ns, q, x_d, x)
        stamp = msg.header.stamp
        out = [(c.MARKERS, self.drawing.markers(chain, x, x_d, self.p["frame_id"], stamp))]
        self.counts["arrays"] += 1
        if x_d is not None:
            e = [a - b for a, b in zip(x_d, x)]
            self.msg_error.header.stamp = stamp
            self.msg_error.position = [*e, math.sqrt(sum(v * v for v in e))]
            out.append((c.TRACKING_ERROR, self.msg_error))
        return out

    def _positions(self, msg):
        """The state's joint positions in the URDF's order; None (counted, and said in `problem`)
        when a joint is missing or a position is not finite."""
        names = self.drawing.joint_names
        if len(msg.position) != len(msg.name):
            self.counts["bad_states"] += 1
            self.problem = f"a state with {len(msg.name)} joint names and {len(msg.position)} positions"
            return None
        if self.order is None or self.order[0] != list(msg.name):
            index = {n: i for i, n in enumerate(msg.name)}
            missing = [n for n in names if n not in index]
            if missing:
                self.counts["bad_states"] += 1
                self.problem = f"/joint_states lacks the URDF's joints {missing} (has {list(msg.name)})"
                return None
            self.order = (list(msg.name), [index[n] for n in names])
        q = [msg.position[i] for i in self.order[1]]
        if not all(math.isfinite(v) for v in q):
            self.counts["bad_states"] += 1
            self.problem = "a state with a position that is not finite"
            return None
        self.problem = None
        return q


class Markers(Node):
    """The markers node on its own, for a graph whose bags another recorder writes (`ros2 bag
    record`); the project's recorder draws the same itself (its `draw_markers`)."""

    def __init__(self):
        super().__init__("markers")
        p = declare(self, PARAMETERS)
        self.maker = MarkerMaker(p)  # a ValueError for a value out of range
        describe(self, PARAMETERS)
        inputs = c.latest_qos(1000)
        self.pubs = {
            c.MARKERS: self.create_publisher(MarkerArray, c.node_topic(c.MARKERS), 10),
            c.TRACKING_ERROR: self.create_publisher(JointState, c.node_topic(c.TRACKING_ERROR), 10),
        }
        self.pub_health = self.create_publisher(DiagnosticArray, c.node_topic(c.HEALTH), c.status_qos())
        self.health = c.HealthReport(
            self.get_fully_qualified_name(), c.MARKERS_HARDWARE_ID, warn_on=("bad_states", "unreadable")
        )
        m = self.maker
        self.create_subscription(String, c.node_topic(c.ROBOT_DESCRIPTION), self._take(m.description), c.status_qos())
        self.create_subscription(String, c.node_topic(c.SIM_STATUS), self._take(m.status), c.status_qos())
        for topic, msgtype, take in (
            (c.JOINT_STATES, JointState, m.state_message),
            (c.REFERENCE, PoseStamped, m.reference),
            (c.EE_POSE_TRUE, PoseStamped, m.true_pose),
        ):
            self.create_subscription(msgtype, c.node_topic(topic), self._take(take), inputs, raw=True)
        steady_timer(self, c.HEALTH_PERIOD_S, self.publish_health)

    def _take(self, method):
        def callback(msg):
            for topic, out in self.maker.take(method, msg):
                self.pubs[topic].publish(out)

        return callback

    def publish_health(self):
        m = self.maker
        stamp = self.get_clock().now().to_msg()
        self.pub_health.publish(self.health.msg(stamp, dict(m.counts), state=m.state, warning=m.problem))


def make_node():
    """The markers node, with the parameters given to rclpy.init: for `main`, and for
    tde_bringup.container."""
    return Markers()


def main(args=None):
    return run_nodes([("markers", make_node)], args)


if __name__ == "__main__":
    sys.exit(main())
