"""How tde_msgs_bridge.ownership names the publishers of a topic from the ROS graph, on a stand-in
for a node's graph queries: an endpoint is discovered before its node's name, and a publisher can
leave the graph before the other's name is known."""

from types import SimpleNamespace

from tde_msgs_bridge.ownership import UNKNOWN_NAME, conflict, named, ownership_problem, problem_text


class Graph:
    """A node's graph queries over {topic: [(gid byte, node name or UNKNOWN_NAME)]}."""

    def __init__(self, publishers):
        self.publishers = publishers

    def resolve_topic_name(self, name):
        return "/" + name.lstrip("/")

    def get_publishers_info_by_topic(self, topic):
        return [
            SimpleNamespace(node_name=name, node_namespace="/", endpoint_gid=[gid] + [0] * 23)
            for gid, name in self.publishers.get(topic, [])
        ]


def test_two_publishers_are_a_conflict_that_names_both_sorted():
    graph = Graph({"/joint_states": [(2, "simulator"), (1, "rogue")], "/effort_controller/commands": [(3, "c")]})
    assert conflict(graph, ("/effort_controller/commands", "/joint_states")) == (
        "/joint_states",
        ["/rogue", "/simulator"],
    )
    assert ownership_problem(graph, ("/joint_states",)) == problem_text("/joint_states", ["/rogue", "/simulator"])
    assert conflict(graph, ("/effort_controller/commands",)) is None


def test_an_unnamed_endpoint_is_named_once_known_even_after_the_other_has_left():
    graph = Graph({"/joint_states": [(2, "simulator"), (1, UNKNOWN_NAME)]})
    topic, names = conflict(graph, ("/joint_states",))
    unnamed = "an unnamed node (endpoint 01" + "00" * 15 + ")"
    assert names == ["/simulator", unnamed]
    assert named(graph, topic, names) == names  # nothing known yet
    graph.publishers["/joint_states"] = [(1, "rogue")]  # the simulator left; the rogue's name came
    assert named(graph, topic, names) == ["/rogue", "/simulator"]
    assert "nodes /rogue, /simulator" in problem_text(topic, named(graph, topic, names))
