"""One owner per command and state topic, as ros2_control gives a command interface one owner.

Any process on the domain can publish /effort_controller/commands or /joint_states: a rogue
publisher, a second controller started by mistake, a bag played into a live graph. DDS does not
stop it, so the simulator (in a driver's place) and the controller watch the publishers of the
topics they depend on, from the ROS graph, and take more than one as a fault. A controller claims
the command topic: it creates its publisher only once no other node has published there for
CLAIM_SETTLE_S, so a second controller started by mistake waits instead of commanding (or, when
discovery was slower than that, both controllers see two publishers and stop). A killed node's
publishers stay in the graph until its participant's lease ends (the project's Fast DDS profiles
set 5 s). The graph is read at `OWNERSHIP_CHECK_S`; a publisher that comes and goes between two
reads can be missed, which is why this is a guard against mistakes, not a security boundary
(docs/reliability.md).
"""

from __future__ import annotations

OWNERSHIP_CHECK_S = 0.1  # how often the graph is read [s]
CLAIM_SETTLE_S = 0.5  # a controller claims the command topic once nobody published it this long [s]


UNKNOWN_NAME = "_NODE_NAME_UNKNOWN_"  # rmw's name for an endpoint whose node is not yet known
UNNAMED = "an unnamed node"


def publisher_nodes(node, topic: str) -> list:
    """The fully qualified node name of each publisher of `topic` (a node with two publishers
    appears twice), sorted. An endpoint is discovered a moment before its node's name: such a
    publisher is "an unnamed node (gid ...)"."""
    from .contract import node_topic

    names = []
    for info in node.get_publishers_info_by_topic(node.resolve_topic_name(node_topic(topic))):
        if info.node_name == UNKNOWN_NAME:
            gid = bytes(info.endpoint_gid[:16]).hex()
            names.append(f"{UNNAMED} (endpoint {gid})")
        else:
            names.append(f"{info.node_namespace.rstrip('/')}/{info.node_name}")
    return sorted(names)


def ownership_problem(node, topics) -> str | None:
    """Why one of `topics` has more than one publisher, naming them, or None."""
    for topic in topics:
        names = publisher_nodes(node, topic)
        if len(names) > 1:
            return (
                f"{len(names)} publishers on {topic} (nodes {', '.join(names)}); one owner per command and state topic"
            )
    return None
