"""The recorder node: write topics, serialized bytes untouched, to a rosbag2 (MCAP) bag.

`topics` (default: the contract's, relative, so they follow the recorder's namespace) may name any topic.
Each is subscribed once a publisher of it is in the graph, as `ros2 bag record` does, with a QoS
that matches its publishers (best effort if one is, transient local if all are): a contract
topic with its contract type, another with the type the graph shows. The contract's latched
topics (/sim/status and the like) are subscribed at once. The data topics of the simulator and
the controller are transient local (contract.data_qos), so a subscription that matches late
still gets their first messages. It stops on SIGINT/SIGTERM,
after `duration_s` (0: no limit), or (stop_on_sim_finished) once /sim/status says
"finished"/"error" and every topic it records has received the "published" count that status
reports, or drain_timeout_s passed. Then, if a topic whose publisher it saw is short, the bag
lacks messages the run published: it is closed with what it has, the short topics are logged
and the exit code is 1 (a topic no publisher of which came into the graph, as the commands of a
replay without them, is only logged). Only the simulator that started the run ends it: a final
status must carry the run id of the first status heard and the message counts
(contract.final_status_problem); any other is logged and ignored, and recording goes on.

A disk that fills ends the recording with exit code 1 and the reason logged: below `min_free_mb`
free (checked every second), or at a failed write. A reserve of RESERVE_BYTES, taken at start and
freed then, leaves room to close the bag. Always closes the writer, so the bag has its MCAP summary
and metadata.yaml (unless closing itself fails: then tde-bag-repair recovers what was written).
"""

import os
import shutil
import sys
import time
from datetime import UTC, datetime
from pathlib import Path

from tde_msgs_bridge.ros_env import apply_ros_defaults

apply_ros_defaults()  # before rclpy is imported: the ROS environment defaults
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from tde_msgs_bridge import contract  # noqa: E402
from tde_msgs_bridge.bag_writer import bag_writer  # noqa: E402
from tde_msgs_bridge.discovery import matching_qos, published  # noqa: E402
from tde_msgs_bridge.log_space import console  # noqa: E402
from tde_msgs_bridge.markers import PARAMETERS as MARKER_PARAMETERS  # noqa: E402
from tde_msgs_bridge.markers import MarkerMaker  # noqa: E402
from tde_msgs_bridge.node_runner import StopFlag, run_nodes  # noqa: E402
from tde_msgs_bridge.parameters import Spec, declare, describe  # noqa: E402

MIN_FREE_BYTES = 50 * 1024 * 1024
DRAIN_LINGER_S = 0.2  # after the run's counted messages, for the uncounted last words
NEIGHBOUR_DRAIN_S = 1.0  # composed: recording on after another node of the process ended the run


def check_out(out: Path):
    """Return a reason why ``out`` cannot become a new bag directory, or None."""
    if out.exists():
        return f"output path {out} exists already; pass a new directory as -p out:=..."
    parent = out.parent
    while not parent.exists():
        parent = parent.parent
    if not os.access(parent, os.W_OK | os.X_OK):
        return f"cannot create {out}: directory {parent} is not writable"
    free = shutil.disk_usage(parent).free
    if free < MIN_FREE_BYTES:
        return f"cannot record to {out}: only {free / 1e6:.1f} MB free on {parent} (need 50 MB)"
    return None


def rosbags_qos(profile):
    """rclpy QoSProfile -> rosbags Qos, so metadata.yaml's offered_qos_profiles match the QoS used."""
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    def t(d):
        return QosTime(d.nanoseconds // 1_000_000_000, d.nanoseconds % 1_000_000_000)

    return Qos(
        QosHistory[profile.history.name],
        profile.depth,
        QosReliability[profile.reliability.name],
        QosDurability[profile.durability.name],
        t(profile.deadline),
        t(profile.lifespan),
        QosLiveliness[profile.liveliness.name],
        t(profile.liveliness_lease_duration),
        profile.avoid_ros_namespace_conventions,
    )


# Kept free for closing the bag on a full disk: the chunk being filled (rosbags closes a chunk at
# 1 MiB), perhaps the one whose write failed, the summary and metadata.yaml.
RESERVE_BYTES = 4 * 1024 * 1024


def _writable_qos(node, topic, name):
    """The QoS to record `topic` (full name `name`) with: a latched topic's, subscribed before its
    publisher is known; another reliable keep-all, matched to its publishers (discovery)."""
    if topic in contract.LATCHED_TOPICS:
        return contract.status_qos()
    return matching_qos(node, name, contract.lossless_qos())


def parameters(stamp: str) -> dict:
    """The recorder's parameters (tde_msgs_bridge.parameters), all fixed once it records."""
    return {
        "out": Spec(f"bags/{stamp}", "the bag directory to create; it must not exist"),
        "topics": Spec(
            [contract.node_topic(t) for t in contract.TOPIC_TYPES],
            "topics to record, each once (relative ones in the recorder's namespace), each from when a publisher "
            "of it is in the graph",
        ),
        "stop_on_sim_finished": Spec(True, "stop once the run's simulator finished and its messages arrived"),
        "drain_timeout_s": Spec(
            5.0,
            "the longest wait for those messages [s]; then, short on a topic seen published, close the bag and exit 1",
            (0.0, 3600.0),
        ),
        "duration_s": Spec(0.0, "stop after this long [s]; 0: no limit", (0.0, 1e6)),
        "min_free_mb": Spec(20.0, "below this much room on the bag's disk, close the bag and exit 1 [MB]", (0.0, 1e6)),
        "compression": Spec("zstd", "MCAP chunk compression: zstd or none"),
        "draw_markers": Spec(
            True, "draw the arm into the bag and onto /tde/markers and /tde/tracking_error (tde_msgs_bridge.markers)"
        ),
        **{f"markers.{name}": spec for name, spec in MARKER_PARAMETERS.items()},
    }


class Recorder(Node):
    """The recorder as an rclpy Node (composable in tde_bringup's container): the bag opens when
    it is built, a node_runner hook checks it every 20 ms (duration, disk, drain), and it closes
    when the run stops (SIGINT/SIGTERM, duration_s, the simulator's final status, a full disk)."""

    drain_s = 0.0  # closed at the stop: nothing arrives for it after that

    def __init__(self):
        super().__init__("recorder")
        node, log = self, self.get_logger()
        stop = StopFlag()  # set by the recorder's own reasons; after_spin passes it on
        self.stop_request = stop
        stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
        specs = parameters(stamp)
        p = declare(node, specs)
        out = Path(p["out"]).expanduser().absolute()
        topics = list(p["topics"])
        stop_on_finished, drain_timeout_s = p["stop_on_sim_finished"], p["drain_timeout_s"]
        duration_s, min_free_mb, compression = p["duration_s"], p["min_free_mb"], p["compression"]

        resolved = {}  # each topic as given -> its full name in the graph (namespace and remaps applied)
        for t in topics:
            try:
                resolved[t] = node.resolve_topic_name(t)
            except Exception:  # rclpy's InvalidTopicNameException and the like
                resolved[t] = None
        invalid = [t for t in topics if resolved[t] is None]
        # Counts are kept by the contract's spelling of a topic (its name in the root namespace, as
        # the simulator's final status counts it); the bag holds its full name. Two entries for one
        # topic, or for one count, are refused.
        key = {t: t if t.startswith("/") else "/" + t for t in topics}
        full = [resolved[t] for t in topics if resolved[t] is not None]
        keys = [key[t] for t in topics]
        repeated = sorted(
            {t for t in topics if resolved[t] is not None and (full.count(resolved[t]) > 1 or keys.count(key[t]) > 1)}
        )
        problem = (
            check_out(out)
            or (invalid and f"topic(s) {invalid} are not valid topic names")
            or (repeated and f"topic(s) {repeated} given more than once in topics")
            or (not drain_timeout_s >= 0.0 and f"drain_timeout_s must be >= 0 s, got {drain_timeout_s}")
            or (drain_timeout_s > 3600.0 and f"drain_timeout_s must be at most 3600 s, got {drain_timeout_s}")
            or (not 0.0 <= duration_s <= 1e6 and f"duration_s must be in [0, 1e6] s (0: no limit), got {duration_s}")
            or (not 0.0 <= min_free_mb <= 1e6 and f"min_free_mb must be in [0, 1e6], got {min_free_mb}")
            or (compression not in ("zstd", "none") and f"compression must be one of zstd, none; got {compression!r}")
        )
        if problem:
            raise ValueError(problem)
        drawn = (contract.MARKERS, contract.TRACKING_ERROR)  # what the maker writes, not recorded from the graph
        maker = None
        if p["draw_markers"] and {contract.JOINT_STATES, contract.MARKERS} <= set(keys):
            try:
                maker = MarkerMaker({name: p[f"markers.{name}"] for name in MARKER_PARAMETERS})
            except ValueError as exc:  # a value out of its range, named
                raise ValueError(f"markers.{exc}") from None
        describe(node, specs)  # every check passed: the ranges and read-only flags go on

        out.parent.mkdir(parents=True, exist_ok=True)
        typestore = get_typestore(Stores.ROS2_JAZZY)
        writer = bag_writer(out)  # each chunk with its CRC
        if compression == "zstd":  # each MCAP chunk zstd-compressed: rosbag2's "storage" mode
            writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        writer.open()
        # Room to close the bag when the disk fills: freed before the writer is closed.
        reserve = out.parent / f".{out.name}.close-reserve"
        reserve.write_bytes(bytes(RESERVE_BYTES))
        full_name = {key[t]: resolved[t] for t in topics}
        counts = {key[t]: 0 for t in topics}
        drain = {"expected": None, "deadline": None}
        run = {}  # 'id': the run id of the first status heard
        failure = []  # why recording stopped short (a full disk, a drain timeout): the exit code is 1
        closed = []  # the bag is closed: what still arrives is not written
        said = {"markers": None}  # the markers' problem last logged

        def on_status(data):
            if not stop_on_finished or drain["expected"] is not None:
                return
            try:
                status = contract.json_doc(deserialize_message(data, String).data)
            except ValueError as exc:
                log.warning(f"unreadable /sim/status ({exc})")
                return
            if "id" not in run:
                run["id"] = status.get("run_id")
                log.info(f"simulator run {run['id']}")
            if status.get("state") in contract.FINAL_STATES:
                problem = contract.final_status_problem(status, run["id"])
                if problem:
                    log.warning(f"ignored a final /sim/status ({status.get('state')}): {problem}")
                    return
                published = status["published"]
                drain["expected"] = {t: int(n) for t, n in published.items() if t in counts}
                drain["deadline"] = time.monotonic() + drain_timeout_s
                log.info(f"sim {status['state']}; draining until counts reach {drain['expected']}")

        def fail(reason):
            if not failure:
                failure.append(reason)
                log.error(f"{reason}; closing the bag with what it has")
            stop.set(reason)  # the node_runner's flag, through after_spin

        def write(topic, conn, data):
            try:
                writer.write(conn, time.time_ns(), data)
            except OSError as exc:  # ENOSPC and the like: what was written stays readable
                fail(f"cannot write to {out}: {exc.strerror or exc}")
                return False
            counts[topic] += 1
            return True

        drawing = {}  # the maker's input topics -> its method; its outputs -> (connection, publisher)
        if maker is not None:
            drawing = {
                contract.JOINT_STATES: maker.state_message,
                contract.REFERENCE: maker.reference,
                contract.EE_POSE_TRUE: maker.true_pose,
                contract.ROBOT_DESCRIPTION: lambda data: maker.description(deserialize_message(data, String)),
                contract.SIM_STATUS: lambda data: maker.status(deserialize_message(data, String)),
            }

        def make_callback(topic, conn):
            draw = drawing.get(topic)

            def on_message(data):
                if failure or closed:
                    return
                if not write(topic, conn, data):
                    return
                if topic == contract.SIM_STATUS:
                    on_status(data)
                if draw is not None:
                    for drawn_topic, msg in maker.take(draw, data):
                        conn_out, pub = outputs[drawn_topic]
                        if write(drawn_topic, conn_out, serialize_message(msg)):
                            pub.publish(msg)

            return on_message

        pending = {}  # topic -> when it was last looked for; subscribed once a publisher is in the graph

        def connect(topic, msgtype, qos):
            """The bag's connection for `topic`: None when rosbags' Jazzy store or this Python does
            not know the type (logged, and the topic no longer counted)."""
            try:
                contract.msg_class(msgtype)
                return writer.add_connection(
                    full_name[topic],
                    msgtype,
                    typestore=typestore,
                    serialization_format="cdr",
                    offered_qos_profiles=[rosbags_qos(qos)],
                )
            except Exception as exc:
                log.error(f"cannot record {topic} ({msgtype}): {exc}")
                counts.pop(topic, None)
                return None

        def subscribe(topic, msgtype):
            name = full_name[topic]
            qos = _writable_qos(node, topic, name)
            conn = connect(topic, msgtype, qos)
            if conn is None:
                return
            node.create_subscription(contract.msg_class(msgtype), name, make_callback(topic, conn), qos, raw=True)
            log.info(f"recording {name} ({msgtype})")

        outputs = {}  # the maker's topics: written and published by the recorder itself
        if maker is not None:
            qos = contract.latest_qos(10)
            for topic in drawn:
                msgtype = contract.TOPIC_TYPES[topic]
                full_name.setdefault(topic, node.resolve_topic_name(contract.node_topic(topic)))
                counts.setdefault(topic, 0)
                conn = connect(topic, msgtype, qos)  # a known type: never None
                outputs[topic] = (conn, node.create_publisher(contract.msg_class(msgtype), full_name[topic], qos))
        for topic in counts:
            if topic in outputs:
                continue
            if topic in contract.LATCHED_TOPICS:
                subscribe(topic, contract.TOPIC_TYPES[topic])
            else:
                pending[topic] = time.monotonic()
        if stop_on_finished and contract.SIM_STATUS not in counts:  # watch the status without recording it
            node.create_subscription(
                String, contract.node_topic(contract.SIM_STATUS), on_status, contract.status_qos(), raw=True
            )

        pub_health = node.create_publisher(DiagnosticArray, contract.node_topic(contract.HEALTH), contract.status_qos())
        health = contract.HealthReport(
            node.get_fully_qualified_name(), contract.RECORDER_HARDWARE_ID, rate_of="messages"
        )

        def publish_health(free_mb):
            """/diagnostics once a second: messages written (and their rate), the disk's room, and
            the topics still waited for; ERROR once a full disk stopped the recording."""
            state = "draining" if drain["expected"] is not None else "recording"
            warning = None
            if min_free_mb and free_mb < 2 * min_free_mb:
                warning = f"{free_mb:.0f} MB free on the bag's disk (it stops below {min_free_mb:g} MB)"
            elif any(t not in contract.TOPIC_TYPES for t in pending):
                warning = f"no publisher yet for {sorted(t for t in pending if t not in contract.TOPIC_TYPES)}"
            extra = {"free_mb": f"{free_mb:.0f}", "bag": str(out)}
            if maker is not None:  # what the markers drew, and the last thing wrong with a state
                extra.update(markers=maker.problem or maker.state, marker_arrays=maker.counts["arrays"])
                if maker.problem and maker.problem != said["markers"]:  # in the log too, once each
                    log.warning(f"markers: {maker.problem}")
                said["markers"] = maker.problem
            pub_health.publish(
                health.msg(
                    node.get_clock().now().to_msg(),
                    {"messages": sum(counts.values())},
                    fault=failure[0] if failure else None,
                    state=state,
                    extra=extra,
                    warning=warning,
                )
            )

        log.info(
            f"recording {len(topics)} topic(s) to {out}"
            + (f", {len(pending)} once they appear in the graph" if pending else "")
        )
        t_start = time.monotonic()
        checked = {"free": 0.0, "health": 0.0}

        def find_pending():
            """Subscribe to each topic once a publisher of it is in the graph, with the type and
            QoS its publishers give (discovery). A topic outside the contract without a publisher
            is warned about every 5 s; the contract's (/clock, /sim/ee_pose_true on a real arm) not."""
            if not pending:
                return
            for topic, (msgtype, problem) in published(node, {t: full_name[t] for t in pending}).items():
                del pending[topic]
                if msgtype is None:
                    log.error(f"{problem}: not recorded")
                    counts.pop(topic, None)
                    continue
                if problem:
                    log.error(f"{problem}: recorded as {msgtype} only")
                subscribe(topic, msgtype)
            for topic in pending:
                if topic not in contract.TOPIC_TYPES and time.monotonic() - pending[topic] > 5.0:
                    pending[topic] = time.monotonic()
                    log.warning(f"{full_name[topic]}: no publisher in the graph yet; recording it once one appears")

        def check():
            find_pending()
            now = time.monotonic()
            if duration_s and now - t_start >= duration_s:
                stop.set(f"duration_s = {duration_s} s reached")
            if min_free_mb and now - checked["free"] >= 1.0:
                checked["free"] = now
                free = shutil.disk_usage(out).free
                if free < min_free_mb * 1e6:
                    fail(f"only {free / 1e6:.1f} MB free on the disk of {out} (min_free_mb = {min_free_mb})")
            if now - checked["health"] >= contract.HEALTH_PERIOD_S:
                checked["health"] = now
                publish_health(shutil.disk_usage(out).free / 1e6)
            if drain["expected"] is None:
                return
            short = {t: (counts[t], n) for t, n in drain["expected"].items() if counts[t] < n}
            if not short:
                # the counted messages are in; what the nodes said last on other topics (their final
                # /diagnostics reports) gets DRAIN_LINGER_S to arrive
                drain.setdefault("complete", now)
                if now - drain["complete"] >= DRAIN_LINGER_S:
                    stop.set("sim finished, all published messages received")
            elif now > drain["deadline"]:
                # short where the recorder saw a publisher: messages lost to the bag; short where it
                # never did: published to a graph it was not in (a replay without its commands)
                lost = {t: v for t, v in short.items() if t not in pending}
                absent = sorted(t for t in short if t in pending)
                listed = ", ".join(f"{t} ({got}, {n})" for t, (got, n) in lost.items())
                unseen = f"; no publisher of {', '.join(absent)} in this graph" if absent else ""
                if lost:
                    fail(
                        f"drain timeout ({drain_timeout_s:g} s): the bag lacks messages the run published; "
                        f"short topics (received, published): {listed}{unseen}"
                    )
                else:
                    log.warning(f"drain timeout ({drain_timeout_s:g} s){unseen}: not recorded")
                    stop.set("sim finished, drain timeout")

        def close(reason):
            """The end: the bag closed with its metadata, the counts logged, the last health said."""
            closed.append(reason)
            reserve.unlink(missing_ok=True)
            try:
                for topic in [t for t in pending if t in contract.TOPIC_TYPES]:  # never published: listed, 0 messages
                    connect(topic, contract.TOPIC_TYPES[topic], contract.lossless_qos())
                writer.close()
            except OSError as exc:
                failure.append(f"cannot close {out}")
                log.error(f"cannot close {out}: {exc.strerror or exc}; tde-bag-repair {out} recovers what was written")
            log.info(f"stopped ({reason}); counts " + ", ".join(f"{t}={n}" for t, n in counts.items()))
            console(f"bag: {out}", sys.stdout)  # a console on a full disk must not turn exit 0 into 1
            publish_health(shutil.disk_usage(out.parent).free / 1e6)  # the last word: ERROR if it failed

        self.check, self.close, self.failure, self.closed = check, close, failure, closed

    def after_spin(self, executor, stop):
        self.check()
        if self.stop_request:
            stop.set(self.stop_request.reason)

    def before_shutdown(self, reason):
        """Close at once for its own reasons or a signal. Stopped by another node of its process
        (a composed simulator whose run ended), it records NEIGHBOUR_DRAIN_S longer, the node
        runner's drain, so that the run's last messages reach the bag, and closes after it
        (before_teardown)."""
        if self.stop_request or reason in ("SIGINT", "SIGTERM"):
            self.close(self.stop_request.reason or reason)
        else:
            self.drain_s, self.stopped_by = NEIGHBOUR_DRAIN_S, reason

    def before_teardown(self):
        """Closed before any node of the process is destroyed: a teardown that hangs in DDS (in
        a neighbour's destroy_node) is ended with the exit code read after this, bag closed."""
        if hasattr(self, "closed") and not self.closed:
            self.close(getattr(self, "stopped_by", None) or "shutdown")

    def destroy_node(self):
        """A recorder not closed yet (one that failed to start) closes its bag here."""
        if hasattr(self, "closed") and not self.closed:
            self.close(getattr(self, "stopped_by", "destroyed before the run"))
        super().destroy_node()

    @property
    def exit_code(self):
        return 1 if self.failure else 0


def make_node():
    """The recorder node, with the parameters given to rclpy.init: for `main`, and for
    tde_bringup.container."""
    return Recorder()


def main(args=None):
    return run_nodes([("recorder", make_node)], args)


if __name__ == "__main__":
    sys.exit(main())
