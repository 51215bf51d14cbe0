"""tde-live: the graph's topics served to Foxglove as the run goes, over a WebSocket.

    ros2 run tde_viz tde-live                      # ws://127.0.0.1:8765
    ros2 run tde_viz tde-live --ros-args -p port:=8766 -p live_rate_hz:=20
    tde-graph --live ...                            # the same node beside the graph

A Foxglove WebSocket server (foxglove-sdk; its protocol is `foxglove.sdk.v1`) on `host`:`port`,
127.0.0.1:8765 by default: only this machine reaches it unless another host is given. Each topic of
`topics` is subscribed, raw and best effort (it never holds a writer back, and its own process
keeps it off the control loop), once a publisher of it is in the graph, and forwarded as its CDR
bytes with its `ros2msg` schema (the message definition with its dependencies, as a bag holds it):
no decode and re-encode. A topic is forwarded at most `live_rate_hz` times a wall-clock second:
its reader keeps the newest message, and a timer takes it at that rate, so the 1 kHz topics wake
no Python code between two forwards (their readers sit on a second node, `live_taps`, that no
executor spins). The latched topics (/robot_description,
/sim/status, /tde/controller_config, /diagnostics) whole, and their last message again to each
client that subscribes later, as a transient-local reader would get it.

Foxglove desktop: Open connection -> Foxglove WebSocket -> ws://127.0.0.1:8765.
"""

from __future__ import annotations

import sys
import time

from tde_msgs_bridge.ros_env import apply_ros_defaults

apply_ros_defaults()  # before rclpy is imported: the ROS environment defaults
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

from tde_msgs_bridge import contract as c  # noqa: E402
from tde_msgs_bridge.discovery import matching_qos, published  # noqa: E402
from tde_msgs_bridge.node_runner import run_nodes, steady_timer  # noqa: E402
from tde_msgs_bridge.parameters import Spec, declare, describe  # noqa: E402

PARAMETERS = {
    "host": Spec("127.0.0.1", "the address the WebSocket server binds (127.0.0.1: this machine only)"),
    "port": Spec(8765, "its TCP port (0: one the system picks, logged)", (0, 65535)),
    "live_rate_hz": Spec(50.0, "the most messages a topic forwards per wall-clock second [Hz]", (0.1, 1000.0)),
    "topics": Spec(
        [c.node_topic(t) for t in c.TOPIC_TYPES],
        "topics to forward (relative ones in the node's namespace), each from when a publisher of it is in the graph",
    ),
}


def ros2msg_schema(msgtype: str) -> bytes:
    """The `ros2msg` schema of a message type: its definition and those of the types it holds, as
    MCAP bags and Foxglove take it (rosbags' Jazzy type store writes the same into our bags).
    ValueError for a type the store does not know."""
    from rosbags.typesys import Stores, get_typestore

    try:
        text, _ = get_typestore(Stores.ROS2_JAZZY).generate_msgdef(msgtype, ros_version=2)
    except Exception as exc:  # rosbags' TypesysError for an unknown type
        raise ValueError(f"no message definition for {msgtype}: {exc}") from None
    return text.encode()


class Live(Node):
    """The live view's node: the subscriptions, the server and its channels."""

    def __init__(self):
        super().__init__("live")
        import foxglove

        p = declare(self, PARAMETERS)
        problem = (
            (not 0 <= p["port"] <= 65535 and f"port must be in [0, 65535], got {p['port']}")
            or (
                not 0.1 <= p["live_rate_hz"] <= 1000.0
                and f"live_rate_hz must be in [0.1, 1000], got {p['live_rate_hz']}"
            )
            or (not p["host"] and "host must be an address to bind, e.g. 127.0.0.1; got an empty string")
        )
        if problem:
            raise ValueError(problem)
        names = {}
        for t in p["topics"]:
            try:
                names[t] = self.resolve_topic_name(t)
            except Exception:
                raise ValueError(f"topics: {t!r} is not a valid topic name") from None
        describe(self, PARAMETERS)
        self.min_gap_s = 1.0 / p["live_rate_hz"]
        self.pending = dict(names)  # topic as given -> its full name, until a publisher shows up
        self.channels: dict = {}  # full name -> (channel, latched, [last message], type)
        # The contract's topics are advertised from the start: a channel made while a client is
        # connected can be advertised to it before the server takes a subscription to it
        # (foxglove-sdk 0.30.3 answers "unknown channel"), and the client would not ask again.
        for topic, name in names.items():
            key = topic if topic.startswith("/") else "/" + topic
            if key in c.TOPIC_TYPES:
                self.channel(key, name, c.TOPIC_TYPES[key])
        self.counts = {"forwarded": 0}
        # The non-latched topics' readers belong to a node no executor spins: their messages wake
        # no Python callback (1 kHz each, most of them not forwarded), and a timer takes the
        # newest of each at live_rate_hz (keep-last 1).
        # (The names it reads are resolved, remapped, by this node: no arguments of its own.)
        self.taps = rclpy.create_node(
            "live_taps",
            namespace=self.get_namespace(),
            context=self.context,
            use_global_arguments=False,
            enable_rosout=False,
            start_parameter_services=False,
        )
        self.polled: list = []  # (subscription, entry)
        listener = _listener(self)
        try:
            self.server = foxglove.start_server(
                name="tde-live", host=p["host"], port=p["port"], server_listener=listener
            )
        except Exception as exc:  # an address in use, or one this machine does not have
            raise ValueError(f"cannot serve on {p['host']}:{p['port']}: {exc}") from None
        self.url = f"ws://{p['host']}:{self.server.port}"
        self.get_logger().info(f"serving {self.url} (Foxglove WebSocket, foxglove.sdk.v1)")
        self.pub_health = self.create_publisher(DiagnosticArray, c.node_topic(c.HEALTH), c.status_qos())
        self.health = c.HealthReport(self.get_fully_qualified_name(), c.LIVE_HARDWARE_ID, rate_of="forwarded")
        steady_timer(self, 0.2, self.find_publishers)
        steady_timer(self, self.min_gap_s, self.poll)
        steady_timer(self, c.HEALTH_PERIOD_S, self.publish_health)
        self.find_publishers()

    def find_publishers(self):
        """Subscribe to each topic once a publisher shows its type in the graph (discovery)."""
        if not self.pending:
            return
        for topic, (msgtype, problem) in published(self, self.pending).items():
            name = self.pending.pop(topic)
            if msgtype is None:
                self.get_logger().error(f"{problem}: not forwarded")
                continue
            if problem:
                self.get_logger().error(f"{problem}: forwarded as {msgtype} only")
            self.forward(topic, name, msgtype)

    def channel(self, key, name, msgtype):
        """The Foxglove channel of topic `name` (contract spelling `key`), made once; None (logged)
        for a type this Python or rosbags' store does not know."""
        import foxglove

        if name not in self.channels:
            try:
                c.msg_class(msgtype)
                schema = foxglove.Schema(name=msgtype, encoding="ros2msg", data=ros2msg_schema(msgtype))
            except Exception as exc:
                self.get_logger().error(f"cannot forward {name} ({msgtype}): {exc}")
                return None
            channel = foxglove.Channel(name, message_encoding="cdr", schema=schema)
            self.channels[name] = (channel, key in c.LATCHED_TOPICS, [None], msgtype)
        return self.channels[name]

    def forward(self, topic, name, msgtype):
        key = topic if topic.startswith("/") else "/" + topic
        entry = self.channel(key, name, msgtype)
        if entry is None:
            return
        cls, latched = c.msg_class(msgtype), entry[1]
        if latched:  # reliable; transient local when every publisher offers it, so the last one comes
            qos = matching_qos(self, name, c.status_qos())
            self.create_subscription(cls, name, lambda data, e=entry: self.on_message(e, data), qos, raw=True)
        else:  # best effort, the newest only: it never holds a writer back
            qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.BEST_EFFORT)
            self.polled.append((self.taps.create_subscription(cls, name, lambda _: None, qos, raw=True), entry))
        self.get_logger().info(f"forwarding {name} ({msgtype})")

    def poll(self):
        """Forward the newest message of each polled topic, where one came since the last poll.
        It takes it as rclpy's executor does before a callback (Executor._take_subscription)."""
        for sub, entry in self.polled:
            with sub.handle:
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is not None:
                self.on_message(entry, taken[0])

    def on_message(self, entry, data):
        channel, latched, held, _ = entry
        if latched:
            held[0] = data
        if channel.has_sinks():
            channel.log(data, log_time=time.time_ns())
            self.counts["forwarded"] += 1

    def resend_latched(self, topic):
        """A client subscribed to `topic`: a latched one's last message goes out again."""
        entry = self.channels.get(topic)
        if entry is not None and entry[1] and entry[2][0] is not None:
            entry[0].log(entry[2][0], log_time=time.time_ns())

    def publish_health(self):
        extra = {"url": self.url, "channels": len(self.channels)}
        state = f"serving {len(self.channels)} topic(s)"
        self.pub_health.publish(
            self.health.msg(self.get_clock().now().to_msg(), dict(self.counts), state=state, extra=extra)
        )

    def destroy_node(self):
        server = getattr(self, "server", None)
        if server is not None:
            server.stop()
        taps = getattr(self, "taps", None)
        if taps is not None:
            taps.destroy_node()
        super().destroy_node()


def _listener(node):
    """The server's callbacks (foxglove.ServerListener; the others keep its defaults): a latched
    topic's last message goes to a client that subscribes after it was published."""
    import foxglove

    class Listener(foxglove.ServerListener):
        def on_subscribe(self, client, channel):
            node.resend_latched(channel.topic)

    return Listener()


def make_node():
    """The live node, with the parameters given to rclpy.init: for `main`, and for
    tde_bringup.container."""
    return Live()


def main(args=None):
    return run_nodes([("live", make_node)], args)


if __name__ == "__main__":
    sys.exit(main())
