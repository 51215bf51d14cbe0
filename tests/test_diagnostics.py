"""/diagnostics (diagnostic_msgs/DiagnosticArray), as ROS tools expect it: each node's status once
a second, with OK/WARN/ERROR levels and its counters (issue 18, item 5)."""

import numpy as np

from tde_analysis.bag import read_bag
from tde_bringup.graph import run_graph
from tde_msgs_bridge import contract as c

NODES = {
    c.SIMULATOR_HARDWARE_ID: "/simulator",
    c.CONTROLLER_HARDWARE_ID: "/controller",
    c.RECORDER_HARDWARE_ID: "/recorder",
}


def test_a_report_is_ok_warn_or_error_by_what_happened_since_the_last():
    from builtin_interfaces.msg import Time
    from diagnostic_msgs.msg import DiagnosticStatus

    report = c.HealthReport("/x", "tde_x", warn_on=("late",), rate_of="steps")

    def status(counts, **kw):
        st = report.msg(Time(), counts, **kw).status[0]
        return st.level, st.message, {kv.key: kv.value for kv in st.values}

    level, message, values = status({"steps": 0, "late": 0})
    assert (level, message, values["since_last_report"]) == (DiagnosticStatus.OK, "running", "nothing to report")
    level, message, values = status({"steps": 1000, "late": 3})
    assert level == DiagnosticStatus.WARN and message == "running" and values["since_last_report"] == "late +3"
    assert float(values["steps_per_s"]) > 0 and values["late"] == "3"
    level, _, _ = status({"steps": 2000, "late": 3})
    assert level == DiagnosticStatus.OK  # late did not grow again
    level, message, _ = status({"steps": 2000, "late": 3}, warning="low disk")
    assert (level, message) == (DiagnosticStatus.WARN, "running: low disk")
    level, message, _ = status({"steps": 2000, "late": 9}, fault="protective stop: x")
    assert (level, message) == (DiagnosticStatus.ERROR, "protective stop: x")


def test_every_node_reports_once_a_second_in_a_lockstep_bag(ros_env, tmp_path):
    env = dict(ros_env())
    res = run_graph("afntsm", "1", 6.0, tmp_path / "bag", env=env, timeout=120)
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}, res
    by_node = {}
    for t, msg in read_bag(tmp_path / "bag", [c.HEALTH])[c.HEALTH]:
        for st in msg.status:
            by_node.setdefault(st.hardware_id, []).append((t / 1e9, st))
    assert set(by_node) == set(NODES), by_node.keys()
    for hardware_id, reports in by_node.items():
        times = np.array([t for t, _ in reports])
        gaps = np.diff(times)
        names = {st.name for _, st in reports}
        assert names == {NODES[hardware_id]}, names
        assert len(reports) >= 3, (hardware_id, len(reports))
        # A report can come late on a slow machine (a gap of 1.54 s seen for the recorder), but
        # none is missed twice in a row.
        assert gaps.max() <= 2.5 * c.HEALTH_PERIOD_S, (hardware_id, gaps)
        # Once a second, and also on each change of its state (the simulator as its run starts and
        # ends, the controller as it activates, claims, ...): those fall anywhere between two of
        # the timer's, so only the gaps between two reports of one state away from a change are
        # the timer's period.
        messages = [st.message for _, st in reports]
        changes = {i for i in range(1, len(messages)) if messages[i] != messages[i - 1]}
        timer_gaps = [g for i, g in enumerate(gaps, 1) if not {i - 1, i} & changes]
        if hardware_id != c.CONTROLLER_HARDWARE_ID:
            assert len(timer_gaps) >= 2 and 0.8 <= np.median(timer_gaps) <= 1.25, (hardware_id, gaps, messages)
        assert all(st.level == 0 for _, st in reports), [(st.level, st.message) for _, st in reports]
        keys = {kv.key for kv in reports[-1][1].values}
        assert "since_last_report" in keys, keys
    sim = [st for _, st in by_node[c.SIMULATOR_HARDWARE_ID]]
    assert sim[-1].message == "finished" and {kv.key: kv.value for kv in sim[-1].values}["steps"] == "6001"
    assert any(kv.key == "updates_per_s" for _, st in by_node[c.CONTROLLER_HARDWARE_ID] for kv in st.values)
    assert any(kv.key == "messages_per_s" for _, st in by_node[c.RECORDER_HARDWARE_ID] for kv in st.values)
