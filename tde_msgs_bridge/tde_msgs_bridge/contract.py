"""The topic contract shared by every node: names, types, QoS and
message <-> numpy conversions. Standard messages only.

/joint_states                sensor_msgs/JointState        joints by name; position, velocity, effort (applied
                                                            torque); stamp = sim time
/ee_pose                     geometry_msgs/PoseStamped     measured end-effector position (scenario noise)
/sim/ee_pose_true            geometry_msgs/PoseStamped     noise-free position, for scoring (a real arm has none)
/effort_controller/commands  std_msgs/Float64MultiArray    torques in the controller's `joints` order (ros2_control
                                                            effort_controllers/JointGroupEffortController)
/clock                       rosgraph_msgs/Clock           from the simulator
/tde/reference               geometry_msgs/PoseStamped     x_d
/tde/command_stamped         sensor_msgs/JointState        the torque the controller sent (effort, by joint
                                                            name), stamped with the state it answers: the
                                                            command topic has no stamp (ros2_control's
                                                            contract), so analysis pairs by this one
/tde/diagnostics             sensor_msgs/JointState        named fields (name[i] = field, position[i] = value), so
                                                            PlotJuggler/Foxglove plot them by name
/sim/status                  std_msgs/String               JSON: {"state": "running"|"finished"|"error", ...}; the
                                                            "running" one names the run (run_id) and its scenario
                                                            (case, reading, cumulative, seed)
/tde/controller_config       std_msgs/String               JSON: {"variant": ..., "params": {...}} (transient local),
                                                            so a bag says which law and gains produced it
/diagnostics                 diagnostic_msgs/DiagnosticArray the controller's health: OK, or ERROR with the reason of
                                                            a protective stop (transient local; on each change)
/robot_description           std_msgs/String               the simulated arm's URDF (tde_description), once, transient
                                                            local, as a ROS driver publishes its robot's
/tde/markers                  visualization_msgs/MarkerArray the arm, the desired path, the end effector's trail and
                                                            the error, at 30 Hz of the states' stamps (tde_viz)
/tde/tracking_error          sensor_msgs/JointState        e = x_d - x (named e_x, e_y, e_z, e_norm) with each array
                                                            of /tde/markers
"""

from __future__ import annotations

import array
import json

import numpy as np

from tde_core.limits import all_finite, saturate  # noqa: F401  (the nodes' checks, from the library)

JOINT_NAMES = ("joint1", "joint2")

JOINT_STATES = "/joint_states"
EE_POSE = "/ee_pose"
EE_POSE_TRUE = "/sim/ee_pose_true"
COMMANDS = "/effort_controller/commands"
CLOCK = "/clock"
REFERENCE = "/tde/reference"
COMMAND_STAMPED = "/tde/command_stamped"
DIAGNOSTICS = "/tde/diagnostics"
SIM_STATUS = "/sim/status"
CONTROLLER_CONFIG = "/tde/controller_config"
HEALTH = "/diagnostics"
ROBOT_DESCRIPTION = "/robot_description"
MARKERS = "/tde/markers"
TRACKING_ERROR = "/tde/tracking_error"
LATCHED_TOPICS = (SIM_STATUS, CONTROLLER_CONFIG, HEALTH, ROBOT_DESCRIPTION)


def node_topic(name: str) -> str:
    """The name a node gives a contract topic: relative, so that the node's namespace moves it
    (`--ros-args -r __ns:=/arm1`: /arm1/joint_states), except /clock, the one clock ROS nodes take
    (a namespaced graph remaps it: tde-graph --namespace). Names above are the topics of a graph
    in the root namespace, as bags and tools key them."""
    return name if name == CLOCK else name.lstrip("/")


def bag_namespace(topics) -> str:
    """The namespace a bag's graph ran in: "" when the bag holds a contract topic at the root (or
    none at all), else the one prefix under which it holds them, e.g. "/arm1" for
    /arm1/joint_states. ValueError when they sit under several prefixes and none at the root."""
    prefixes = set()
    for topic in topics:
        # the longest contract name the topic ends with: /a/tde/diagnostics is /tde/diagnostics under /a
        names = [n for n in TOPIC_TYPES if n != CLOCK and topic.endswith(n)]
        if names:
            prefix = topic[: -len(max(names, key=len))]
            if prefix == "" or prefix.startswith("/"):
                prefixes.add(prefix)
    if not prefixes or "" in prefixes:
        return ""
    if len(prefixes) > 1:
        raise ValueError(f"the bag holds the topics of graphs in several namespaces: {sorted(prefixes)}")
    return prefixes.pop()


def without_namespace(topic: str, namespace: str) -> str:
    """A bag's topic as the contract names it: the graph's namespace taken off (/arm1/joint_states
    -> /joint_states; /arm1/clock, its remapped clock, -> /clock); others as they are."""
    if namespace and topic.startswith(namespace + "/"):
        return topic[len(namespace) :]
    return topic


FRAME_ID = "base_link"

TOPIC_TYPES = {
    JOINT_STATES: "sensor_msgs/msg/JointState",
    EE_POSE: "geometry_msgs/msg/PoseStamped",
    EE_POSE_TRUE: "geometry_msgs/msg/PoseStamped",
    COMMANDS: "std_msgs/msg/Float64MultiArray",
    CLOCK: "rosgraph_msgs/msg/Clock",
    REFERENCE: "geometry_msgs/msg/PoseStamped",
    COMMAND_STAMPED: "sensor_msgs/msg/JointState",
    DIAGNOSTICS: "sensor_msgs/msg/JointState",
    SIM_STATUS: "std_msgs/msg/String",
    CONTROLLER_CONFIG: "std_msgs/msg/String",
    HEALTH: "diagnostic_msgs/msg/DiagnosticArray",
    ROBOT_DESCRIPTION: "std_msgs/msg/String",
    MARKERS: "visualization_msgs/msg/MarkerArray",
    TRACKING_ERROR: "sensor_msgs/msg/JointState",
}


def msg_class(type_name: str):
    """'sensor_msgs/msg/JointState' -> the Python class (no rosidl_runtime_py here)."""
    import importlib

    pkg, _, name = type_name.split("/")
    return getattr(importlib.import_module(f"{pkg}.msg"), name)


# A data writer's history: what a reader that stalls (a recorder starved of CPU) can still get
# once it reads again. 1000 (1 s at 1 kHz, under 1 s in lock-step) lost a contiguous run of
# steps from every topic when a recorder stalled longer (CI: two lock-step graphs at once, 17
# steps; tests/test_recorder.py stops a recorder for 1.5 s).
DATA_HISTORY = 10_000


def data_qos():
    """Reliable, keep-last DATA_HISTORY (10 s at 1 kHz), transient local. Not keep-all: a
    keep-all writer blocks, then fails to publish, when a reader dies without saying so (a killed
    controller), and the simulator must survive that. A reader more than DATA_HISTORY messages
    behind loses the oldest.

    Transient local so that a transient-local reader (the recorder) that matches a writer after
    its first messages still gets them: DDS discovery is not symmetric, and a writer may count a
    reader as matched, and send to it, while that reader has not matched the writer yet and drops
    what comes. A volatile reader (the controller's inputs, latest_qos) gets only what is
    published after it matched."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
        depth=DATA_HISTORY,
    )


def clock_qos():
    """/clock's writer: data_qos but volatile. Transient local, /clock lost its last 230 ms of a
    run to the recorder in two of four fresh-clone runs, the cause not found (the recorder's
    reader of it shares its participant with rclpy's own /clock reader, use_sim_time). Volatile,
    as before, no run on record lost any."""
    from rclpy.qos import DurabilityPolicy

    qos = data_qos()
    qos.durability = DurabilityPolicy.VOLATILE
    return qos


def data_reader_qos():
    """What a reader of a data topic asks for: data_qos but volatile. A transient-local request
    would match no volatile publisher (another vendor's controller or driver): DDS refuses the
    pair. The recorder asks for transient local only where every publisher offers it."""
    from rclpy.qos import DurabilityPolicy

    qos = data_qos()
    qos.durability = DurabilityPolicy.VOLATILE
    return qos


def lossless_qos():
    """Reliable, keep-all: for the recorder's subscriptions (it then never drops what reaches it)
    and for tde-replay's publishers (a burst waits for the readers instead of overwriting). Not for
    the simulator or the controller, which must not block on a reader that died."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE, depth=1000)


def latest_qos(depth: int = 1):
    """Reliable, keep-last `depth` (1: what a real-time consumer wants, the newest state and never
    a backlog). Compatible with the data_qos publishers; in lock-step one state is outstanding."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, reliability=ReliabilityPolicy.RELIABLE, depth=depth)


def status_qos():
    """Transient-local so a late joiner still sees the last status."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=10,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )


# ---- time ---------------------------------------------------------------


def stamp_of_step(k: int, period_ns: int):
    """(sec, nanosec) of step k: integer nanoseconds, no float rounding."""
    ns = k * period_ns
    return ns // 1_000_000_000, ns % 1_000_000_000


def stamp_to_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _set_stamp(header, k, period_ns):
    header.stamp.sec, header.stamp.nanosec = stamp_of_step(k, period_ns)
    header.frame_id = FRAME_ID


def _set_names(m, names):
    """m.name = names, unless it holds them already (a reused message keeps its names)."""
    names = list(names)
    if m.name != names:
        m.name = names


# ---- builders -------------------------------------------------------------


def joint_state_msg(k, period_ns, theta, dtheta, effort, names=JOINT_NAMES, out=None):
    """The JointState of step k. `out`: a message to fill instead of a new one (a node reuses one
    per publisher: publish() serializes at once, and building a message costs more than filling)."""
    m = out
    if m is None:
        from sensor_msgs.msg import JointState

        m = JointState()
    _set_stamp(m.header, k, period_ns)
    _set_names(m, names)
    m.position = array.array("d", theta)
    m.velocity = array.array("d", dtheta)
    m.effort = array.array("d", effort)
    return m


def pose_msg(k, period_ns, xy, out=None):
    """A PoseStamped of step k at position (x, y), or (x, y, z) for an arm in space (`out` as in
    joint_state_msg)."""
    m = out
    if m is None:
        from geometry_msgs.msg import PoseStamped

        m = PoseStamped()
    _set_stamp(m.header, k, period_ns)
    m.pose.position.x, m.pose.position.y = float(xy[0]), float(xy[1])
    if len(xy) > 2:
        m.pose.position.z = float(xy[2])
    m.pose.orientation.w = 1.0
    return m


def command_stamped_msg(stamp, names, tau, out=None):
    """The torque `tau` sent for the state stamped `stamp`, as a JointState (effort by name)."""
    if out is None:
        from sensor_msgs.msg import JointState

        out = JointState()
    _set_names(out, names)
    out.header.stamp.sec, out.header.stamp.nanosec = stamp.sec, stamp.nanosec
    out.effort = array.array("d", tau)
    return out


def command_msg(tau, out=None):
    m = out
    if m is None:
        from std_msgs.msg import Float64MultiArray

        m = Float64MultiArray()
    m.data = array.array("d", tau)
    return m


def diagnostics_msg(stamp, names, values, out=None):
    """Named values (tde_core.laws.layout.flat_internals' names) as a JointState: name[i] is a
    field, position[i] its value. `out` as in joint_state_msg: its names are set once."""
    if out is None:
        from sensor_msgs.msg import JointState

        out = JointState()
    if len(values) != len(names):
        raise ValueError(f"{len(values)} diagnostic values for {len(names)} names")
    _set_names(out, names)
    out.header.stamp.sec, out.header.stamp.nanosec = stamp.sec, stamp.nanosec
    out.position = array.array("d", values)
    return out


def json_msg(doc: dict):
    from std_msgs.msg import String

    m = String()
    m.data = json.dumps(doc)
    return m


def status_msg(state: str, **info):
    return json_msg({"state": state, **info})


def json_doc(text: str) -> dict:
    """The JSON object of a String message (/sim/status); ValueError for anything else (also for
    JSON nested beyond Python's stack, which json.loads meets as RecursionError)."""
    try:
        doc = json.loads(text)
    except RecursionError:
        raise ValueError("JSON nested too deep") from None
    if not isinstance(doc, dict):
        raise ValueError(f"expected a JSON object, got {type(doc).__name__}")
    return doc


FINAL_STATES = ("finished", "error")  # a /sim/status that ends the run


def final_status_problem(doc: dict, run_id) -> str | None:
    """Why the final /sim/status `doc` is not the run's end, or None when it is: it must carry the
    run id of the run's first status (`run_id`; None for a simulator that sends none) and the
    simulator's message counts (`published`, with /joint_states). The recorder and the scorer
    take the end of a run only from the simulator that started it."""
    if doc.get("run_id") != run_id:
        return f"its run id {doc.get('run_id')!r} is not the run's ({run_id!r}, from its first status)"
    published = doc.get("published")
    if not (
        isinstance(published, dict)
        and JOINT_STATES in published
        and all(isinstance(n, int) and not isinstance(n, bool) and n >= 0 for n in published.values())
    ):
        return f"it carries no message counts ('published' with {JOINT_STATES}), got {published!r}"
    return None


# Each node's status on /diagnostics, its DiagnosticStatus.hardware_id: which node of the graph it is
CONTROLLER_HARDWARE_ID = "tde_controller"
SIMULATOR_HARDWARE_ID = "tde_simulator"
RECORDER_HARDWARE_ID = "tde_recorder"
MARKERS_HARDWARE_ID = "tde_markers"
LIVE_HARDWARE_ID = "tde_live"
HEALTH_PERIOD_S = 1.0  # every node reports once a second (and the controller on each change too)


class HealthReport:
    """One node's status on /diagnostics (diagnostic_msgs/DiagnosticArray, as ROS tools expect):
    ERROR with the node's fault; WARN when a counter of `warn_on` grew since the last report (the
    value `since_last_report` says which, by how much); OK otherwise. The message is the node's
    state ("running", "protective stop: ...", ...). Values: `first` (e.g. protective_stop), the
    counters, `rate_of`'s rate per second of the steady clock since the last report, and `extra`."""

    def __init__(self, name: str, hardware_id: str, warn_on=(), rate_of=None):
        self.name, self.hardware_id = name, hardware_id
        self.warn_on, self.rate_of = tuple(warn_on), rate_of
        self.last_counts: dict = {}
        self.last_time = None

    def msg(self, stamp, counts: dict, fault=None, state: str = "running", first=None, extra=None, warning=None):
        """The DiagnosticArray of this report; `warning` (a text) makes it WARN whatever the counters."""
        import time

        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        now = time.monotonic()
        grew = {
            k: counts[k] - self.last_counts.get(k, 0)
            for k in self.warn_on
            if counts.get(k, 0) > self.last_counts.get(k, 0)
        }
        st = DiagnosticStatus(name=self.name, hardware_id=self.hardware_id)
        if fault is not None:
            st.level, st.message = DiagnosticStatus.ERROR, str(fault)
        else:
            st.level = DiagnosticStatus.WARN if grew or warning else DiagnosticStatus.OK
            st.message = f"{state}: {warning}" if warning else state
        values = list((first or {}).items()) + list(counts.items())
        if self.rate_of is not None and self.last_time is not None and now > self.last_time:
            rate = (counts.get(self.rate_of, 0) - self.last_counts.get(self.rate_of, 0)) / (now - self.last_time)
            values.append((f"{self.rate_of}_per_s", f"{rate:.1f}"))
        values.append(("since_last_report", ", ".join(f"{k} +{n}" for k, n in grew.items()) or "nothing to report"))
        values += list((extra or {}).items())
        st.values = [KeyValue(key=str(k), value=str(v)) for k, v in values]
        self.last_counts, self.last_time = dict(counts), now
        m = DiagnosticArray(status=[st])
        m.header.stamp = stamp
        return m


def health_counts(msg) -> dict:
    """The controller's counters in a /diagnostics message (its HealthReport; rclpy's or rosbags')."""
    for st in msg.status:
        if st.hardware_id == CONTROLLER_HARDWARE_ID:
            return {kv.key: int(kv.value) for kv in st.values if kv.value.lstrip("-").isdigit()}
    return {}


# ---- readers (validate; raise ValueError with what was wrong) --------------


def validate_joints(names, n: int = 2) -> tuple:
    """The `joints` parameter of the simulator and the controller: the arm's n joints, by distinct,
    non-empty names (ValueError saying what was given)."""
    shown = list(names) if isinstance(names, (list, tuple)) else names
    if not (
        isinstance(names, (list, tuple))
        and len(names) == n
        and all(isinstance(name, str) and name for name in names)
        and len(set(names)) == n
    ):
        raise ValueError(f"joints must name the arm's {n} joints, distinct and non-empty, got {shown!r}")
    return tuple(names)


MAX_JOINTS = 64  # the controller's `max_joints` default: names beyond it are no arm's


def name_index(got: tuple, names: tuple) -> tuple:
    """Where each of `names` is in `got` (a message's joint names); ValueError when one is missing
    or a name repeats. The last answer is kept (a stream of joint states carries the same names
    every time); one entry only, so no cache grows with what a publisher sends."""
    last = _last_index[0]
    if last is not None and last[0] == got and last[1] == names:
        return last[2]
    if len(set(got)) != len(got):
        raise ValueError(f"duplicate joint names {_shown(got)}")
    missing = [n for n in names if n not in got]
    if missing:
        raise ValueError(f"joint state lacks joint(s) {missing}; got names {_shown(got)}, expected {list(names)}")
    idx = tuple(got.index(n) for n in names)
    _last_index[0] = (got, names, idx)
    return idx


_last_index = [None]


def _shown(names, most: int = 8) -> str:
    """A list of names for a message, cut after `most` (a flood must not become a flood of log)."""
    names = list(names)
    return str(names) if len(names) <= most else f"{names[:most]} ... ({len(names)} names)"


def joint_state_arrays(msg, names=JOINT_NAMES, max_joints: int = MAX_JOINTS):
    """(theta, dtheta, effort or None) in `names` order, matched by name.

    Raises ValueError for more than `max_joints` names (before any other work), missing or
    duplicate names, length mismatches or non-finite position/velocity."""
    if len(msg.name) > max_joints:
        raise ValueError(f"joint state has {len(msg.name)} names, more than max_joints = {max_joints}")
    got = tuple(msg.name)
    idx = name_index(got, tuple(names))
    pos, vel, eff = msg.position, msg.velocity, msg.effort
    if len(pos) != len(got) or len(vel) != len(got):
        raise ValueError(f"joint state has {len(got)} names but {len(pos)} positions and {len(vel)} velocities")
    theta = np.array([pos[i] for i in idx], float)
    dtheta = np.array([vel[i] for i in idx], float)
    if not (all_finite(theta) and all_finite(dtheta)):
        raise ValueError(f"non-finite joint state: position {theta.tolist()}, velocity {dtheta.tolist()}")
    effort = None
    if len(eff) == len(got):
        effort = np.array([eff[i] for i in idx], float)
    return theta, dtheta, effort


def pose_xy(msg, axes: tuple = (0, 1)) -> np.ndarray:
    """The end-effector position on the task `axes` (0, 1, 2 = x, y, z: the planar arms' (0, 1),
    the arms in space (0, 1, 2)); ValueError when it is not finite."""
    p = msg.pose.position
    xyz = (p.x, p.y, p.z)
    xy = np.array([xyz[a] for a in axes], float)
    if not all_finite(xy):
        raise ValueError(f"non-finite end-effector position {xy.tolist()}")
    return xy


def command_array(msg, n: int = 2) -> np.ndarray:
    data = np.array(msg.data, float)
    if data.shape != (n,):
        raise ValueError(f"command has {data.size} values, expected {n} (one torque per joint)")
    if not all_finite(data):
        raise ValueError(f"non-finite command {data.tolist()}")
    return data
