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
CLAIM_SETTLE_S = 1.0  # a controller claims the command topic once nobody published it this long [s]


UNKNOWN_NAME = "_NODE_NAME_UNKNOWN_"  # rmw's name for an endpoint whose node is not yet known
UNNAMED = "an unnamed node"


def _endpoints(node, topic: str) -> list:
    """(endpoint gid as hex, fully qualified node name or None while unknown) of each publisher."""
    from .contract import node_topic

    out = []
    for info in node.get_publishers_info_by_topic(node.resolve_topic_name(node_topic(topic))):
        gid = bytes(info.endpoint_gid[:16]).hex()
        known = info.node_name != UNKNOWN_NAME
        out.append((gid, f"{info.node_namespace.rstrip('/')}/{info.node_name}" if known else None))
    return out


def publisher_nodes(node, topic: str) -> list:
    """The fully qualified node name of each publisher of `topic` (a node with two publishers
    appears twice), sorted. An endpoint is discovered a moment before its node's name: such a
    publisher is "an unnamed node (endpoint gid)"."""
    return sorted(name or f"{UNNAMED} (endpoint {gid})" for gid, name in _endpoints(node, topic))


def named(node, topic: str, names: list) -> list:
    """`names` (of publisher_nodes) with each unnamed endpoint named where the graph knows its node
    now, sorted: also once the other publisher has left the graph."""
    known = {gid: name for gid, name in _endpoints(node, topic) if name}
    out = []
    for name in names:
        gid = name[len(f"{UNNAMED} (endpoint ") : -1] if name.startswith(UNNAMED) else None
        out.append(known.get(gid, name))
    return sorted(out)


def problem_text(topic: str, names: list) -> str:
    """What a second publisher of `topic` is, naming the publishers."""
    return f"{len(names)} publishers on {topic} (nodes {', '.join(names)}); one owner per command and state topic"


def conflict(node, topics) -> tuple | None:
    """(topic, publisher_nodes) of the first of `topics` with more than one publisher, or None."""
    for topic in topics:
        names = publisher_nodes(node, topic)
        if len(names) > 1:
            return topic, names
    return None


def ownership_problem(node, topics) -> str | None:
    """Why one of `topics` has more than one publisher, naming them, or None."""
    found = conflict(node, topics)
    return problem_text(*found) if found else None
