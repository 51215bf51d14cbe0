"""Relative topic names (issue 18, item 4): `--ros-args -r __ns:=/arm1` moves a whole graph, so two
graphs run side by side on one domain, each in its namespace, without hearing each other."""

import json
import subprocess

import pytest

from ros_helpers import exe
from tde_analysis.bag import bag_info, read_bag
from tde_analysis.score import score_bag
from tde_bringup.graph import namespace_args
from tde_msgs_bridge import contract as c

STEPS = 2001  # 2 s at 1 ms: states k = 0..2000


def _missing_steps(series):
    """The steps k of 0 .. STEPS - 1 (1 ms apart) that no message of `series` is stamped with."""
    got = {(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec) // 1_000_000 for _, m in series}
    return sorted(set(range(STEPS)) - got)


def test_a_namespace_must_be_a_ros_name():
    assert namespace_args(None) == [] and namespace_args("") == []
    assert namespace_args("/arm1") == ["-r", "__ns:=/arm1", "-r", "/clock:=/arm1/clock"]
    for bad in ("arm1", "/1arm", "/arm 1", "/arm-1"):
        with pytest.raises(ValueError, match="namespace must be an absolute ROS name"):
            namespace_args(bad)


def test_the_namespace_of_a_bag_is_found_and_taken_off():
    assert c.bag_namespace(["/arm1/joint_states", "/arm1/sim/status", "/arm1/clock"]) == "/arm1"
    assert c.bag_namespace(["/arm1/tde/diagnostics", "/arm1/diagnostics"]) == "/arm1"
    assert c.bag_namespace(["/joint_states", "/arm/joint_states"]) == ""  # the root graph's, and another topic
    with pytest.raises(ValueError, match="several namespaces"):
        c.bag_namespace(["/a/joint_states", "/b/joint_states"])
    assert c.without_namespace("/arm1/clock", "/arm1") == c.CLOCK
    assert c.node_topic(c.JOINT_STATES) == "joint_states" and c.node_topic(c.CLOCK) == "/clock"


def test_two_lockstep_graphs_in_two_namespaces_at_once(ros_env, tmp_path):
    env = ros_env()
    variants = {"a": "afntsm", "b": "task_ntsm"}
    procs = {
        ns: subprocess.Popen(
            [
                exe("tde_bringup", "tde-graph"),
                "--namespace",
                f"/{ns}",
                "--variant",
                variant,
                "--duration",
                "2",
                "--out",
                str(tmp_path / ns),
            ],
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for ns, variant in variants.items()
    }
    outputs = {ns: p.communicate(timeout=240) for ns, p in procs.items()}
    for ns, p in procs.items():
        failed = [ln for ln in outputs[ns][1].splitlines() if "failed" in ln or "still running" in ln]
        assert p.returncode == 0, (ns, failed, outputs[ns][1][-1500:])
    run_ids = set()
    for ns, variant in variants.items():
        topics = bag_info(tmp_path / ns)["topics"]
        assert all(t.startswith(f"/{ns}/") for t in topics), sorted(topics)  # its own topics only
        msgs = read_bag(tmp_path / ns)
        stamped = (c.JOINT_STATES, c.EE_POSE, c.EE_POSE_TRUE, c.REFERENCE, c.COMMAND_STAMPED)
        missing = {t: _missing_steps(msgs[t]) for t in stamped}
        assert not any(missing.values()), {t: (len(m), m[:3], m[-3:]) for t, m in missing.items() if m}
        assert len(msgs[c.COMMANDS]) == STEPS and all(len(msgs[t]) == STEPS for t in stamped)
        config = json.loads(msgs[c.CONTROLLER_CONFIG][-1][1].data)
        assert config["variant"] == variant
        status = [json.loads(m.data) for _, m in msgs[c.SIM_STATUS]]
        assert len({s["run_id"] for s in status}) == 1 and status[-1]["state"] == "finished"
        run_ids.add(status[0]["run_id"])
        names = {st.name for _, m in msgs[c.HEALTH] for st in m.status}
        assert names == {f"/{ns}/simulator", f"/{ns}/controller", f"/{ns}/recorder"}, names
        score = score_bag(tmp_path / ns)
        assert not score["partial"] and score["variant"] == variant, score["partial_reasons"]
    assert len(run_ids) == 2


def test_a_composed_graph_in_a_namespace_takes_its_settings(ros_env, tmp_path):
    """The container's parameters file names its nodes fully (/c/simulator): a section keyed
    `simulator` does not reach a node in a namespace, whose run then took the default 20 s."""
    r = subprocess.run(
        [
            exe("tde_bringup", "tde-graph"),
            "--composed",
            "--namespace",
            "/c",
            "--duration",
            "1",
            "--out",
            str(tmp_path / "c"),
        ],
        env=ros_env(),
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    counts = {t: len(v) for t, v in read_bag(tmp_path / "c").items()}
    assert counts[c.JOINT_STATES] == counts[c.COMMANDS] == 1001, counts
