"""Parameters from one declarative table per node (issue 18, item 3): every declared parameter
of each node has a description, numeric ones a range, start-up ones read_only, as read back
through the node's own describe_parameters service; the launch files' gains are the law's."""

import json
import subprocess
from pathlib import Path

import pytest
import yaml

from ros_helpers import exe, program, start, stop, wait_for_text
from tde_core.laws import VARIANTS, default_params
from tde_core.laws.factory import DEFAULTS, DESCRIPTIONS, USED_BY

REPO = Path(__file__).resolve().parent.parent
NUMERIC = {2, 3, 7, 8}  # ParameterType: INTEGER, DOUBLE, INTEGER_ARRAY, DOUBLE_ARRAY


def test_every_law_parameter_has_a_description():
    assert set(DESCRIPTIONS) == set(DEFAULTS) == set().union(*USED_BY.values())


@pytest.mark.parametrize("variant", VARIANTS)
def test_the_config_files_hold_the_laws_defaults(variant):
    doc = yaml.safe_load((REPO / "tde_controller_node" / "config" / f"{variant}.yaml").read_text())
    params = doc["/**"]["ros__parameters"]
    assert params.pop("variant") == variant
    assert params == default_params(variant)


def test_every_parameter_is_described_ranged_and_fixed_unless_a_gain(ros_env, tmp_path):
    env = ros_env()
    procs = [
        start(
            [exe("tde_controller_node", "controller"), "--ros-args", "-p", "variant:=afntsm"],
            env,
            tmp_path / "controller.log",
        ),
        start(
            [exe("tde_sim_node", "simulator"), "--ros-args", "-p", "expected_subscribers:=5"],
            env,
            tmp_path / "simulator.log",
        ),
        start(
            [exe("tde_msgs_bridge", "recorder"), "--ros-args", "-p", f"out:={tmp_path / 'bag'}"],
            env,
            tmp_path / "recorder.log",
        ),
        start([exe("tde_msgs_bridge", "markers")], env, tmp_path / "markers.log"),
    ]
    try:
        assert wait_for_text(tmp_path / "controller.log", "claimed", timeout=60)
        r = subprocess.run(
            program("describe_parameters", "controller", "simulator", "recorder", "markers"),
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert r.returncode == 0, r.stderr
        found = json.loads(r.stdout.strip().splitlines()[-1])
        changes = ["controller", "use_sim_time:=true", "simulator", "use_sim_time:=true", "recorder"]
        changes += ["use_sim_time:=true", "simulator", "seed:=4", "recorder", "min_free_mb:=1.0"]
        r = subprocess.run(program("set_parameters", *changes), env=env, capture_output=True, text=True, timeout=120)
        assert r.returncode == 0, r.stderr
        set_results = json.loads(r.stdout.strip().splitlines()[-1])
    finally:
        for p in procs:
            stop(p)
    gains = set(default_params("afntsm"))
    problems = []
    for node, params in found.items():
        ours = {n: d for n, d in params.items() if not n.startswith("qos_overrides.")}
        assert len(ours) >= (6 if node == "markers" else 7), (node, sorted(ours))
        for name, d in ours.items():
            if not d["description"]:
                problems.append(f"{node}.{name}: no description")
            if d["type"] in NUMERIC and not (d["floating_point_range"] or d["integer_range"]):
                problems.append(f"{node}.{name}: numeric, no range")
            changeable = (node == "controller" and name in gains) or name == "use_sim_time"  # rclpy's own
            if d["read_only"] == changeable:
                problems.append(f"{node}.{name}: read_only {d['read_only']}")
    assert not problems, "\n".join(problems)
    # use_sim_time is rclpy's own and changeable in every node; a fixed one is refused, naming it
    for node in ("controller", "simulator", "recorder"):
        assert set_results[f"{node}.use_sim_time"] == [True, ""], set_results
    assert set_results["simulator.seed"] == [False, "Trying to set a read-only parameter: seed."], set_results
    assert set_results["recorder.min_free_mb"] == [False, "Trying to set a read-only parameter: min_free_mb."]
    # the ranges are the nodes' own: the controller's period is a law gain up to 0.1 s
    assert found["controller"]["period"]["floating_point_range"] == [[0.0, 0.1]]
    assert found["simulator"]["substeps"]["integer_range"] == [[0, 1000]]


def test_the_parameter_tables_of_the_docs_are_the_nodes_own(repo_root, monkeypatch):
    """docs/nodes.md shows each node's parameters as its spec table declares them (`make docs`)."""
    import dataclasses
    import importlib.util

    spec = importlib.util.spec_from_file_location("parameter_tables", repo_root / "docs" / "parameter_tables.py")
    tables = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tables)
    text = tables.NODES_MD.read_text()
    made = tables.tables()
    assert set(made) == {m.group(2) for m in tables.MARKED.finditer(text)}, "every table has its marker"
    assert tables.render(text, made) == text, "docs/nodes.md is out of date: run `make docs`"
    # a description changed in a node's table shows up as a stale document
    from tde_sim_node import parameters as simulator

    changed = dataclasses.replace(simulator.PARAMETERS["seed"], description="another meaning")
    monkeypatch.setitem(simulator.PARAMETERS, "seed", changed)
    assert tables.render(text, tables.tables()) != text
