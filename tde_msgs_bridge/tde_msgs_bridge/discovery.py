"""What the ROS graph shows of a topic's publishers, for a node that subscribes to a topic once it
is published (the recorder, tde-live): which topics have a publisher now, the type to take each
with, and a QoS that matches the publishers.

One rule for both: a contract topic is taken with its contract type, and publishers of another
type on it are named, not taken; another topic is taken with the one type the graph shows, and
refused when it shows several (a subscription has one type).
"""

from __future__ import annotations

from . import contract


def published(node, names: dict) -> dict:
    """Of `names` (topic -> its full name), those with a publisher in the graph now, as topic ->
    (type, problem). type is what to subscribe with, None when the topic cannot be taken; problem
    says what the graph shows beside that type, or why it cannot be taken, else None."""
    types = dict(node.get_topic_names_and_types())
    out = {}
    for topic, name in names.items():
        found = types.get(name)
        if not found or not node.count_publishers(name):
            continue
        want = contract.TOPIC_TYPES.get(topic if topic.startswith("/") else "/" + topic)
        if want is not None:
            others = [t for t in found if t != want]
            problem = None
            if others:
                problem = f"{name} is published as {', '.join(others)}, not only as its contract type {want}"
            out[topic] = (want, problem)
        elif len(found) > 1:
            out[topic] = (None, f"{name} is published with {len(found)} types {found}")
        else:
            out[topic] = (found[0], None)
    return out


def matching_qos(node, name: str, qos):
    """`qos` with its reliability and durability matched to the publishers of `name`, as `ros2 bag
    record` does: best effort when a publisher is (a reliable reader would match none of those);
    transient local when every publisher is (a late reader then gets their history), else
    volatile (a transient-local reader would match no volatile publisher)."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    infos = node.get_publishers_info_by_topic(name)
    if any(i.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT for i in infos):
        qos.reliability = ReliabilityPolicy.BEST_EFFORT
    transient = infos and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    qos.durability = DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE
    return qos
