"""The references beyond the circle in lock-step graphs, scored from their bags: each is reached
from the paper's start (by an approach where it starts elsewhere) and tracked; a simulator that
stamps on the wall clock, as a driver does, is tracked as one that stamps its own time."""

import re
from pathlib import Path

import numpy as np
import pytest

from tde_analysis.bag import read_bag
from tde_analysis.bag_run import load_run
from tde_analysis.score import score_bag
from tde_bringup.graph import run_graph
from tde_core.controller import START_DEFAULTS
from tde_core.references import approach_duration, reference_of
from tde_msgs_bridge import contract as c

START = np.array([1.6, 1.0])  # x_d(0) of the paper's circle, where the simulator starts the arm


def _approach_s(res) -> float:
    """The approach's duration the controller logged (0: none)."""
    found = re.search(r"a ([0-9.]+) s approach first", (Path(res["logs"]) / "controller.log").read_text())
    return float(found.group(1)) if found else 0.0


def _run(ros_env, path, controller_params=None, sim_params=None, duration=6.0):
    res = run_graph(
        "afntsm",
        "nominal",
        duration,
        path,
        env=dict(ros_env()),
        timeout=180,
        controller_params=controller_params,
        sim_params=sim_params,
    )
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}, res
    return load_run(path), res


@pytest.mark.parametrize("reference", ["figure_eight", "line", "hold"])
def test_each_reference_is_reached_and_tracked(ros_env, tmp_path, reference):
    run, res = _run(ros_env, tmp_path / "bag", {"reference": reference})
    path = reference_of(reference, (1.0, 1.0), 0.6, np.pi / 5.0)
    begin = START if path is None else path.sample(0.0)[0]
    duration = _approach_s(res)  # as logged, to the ms
    s = START_DEFAULTS
    distance = float(np.linalg.norm(begin - START))
    if distance > s["approach_min_distance_m"]:  # at least what the limits need from rest
        assert duration >= approach_duration(distance, s["max_speed"], s["max_accel"], s["approach_time_s"]) - 1e-3
    else:
        assert duration == 0.0
    # after the approach the reference is the path itself, started then
    k = int(np.argmin(np.abs(run.t - (duration + 1.0))))
    want = begin if path is None else path.sample(run.t[k] - duration)[0]
    assert np.linalg.norm(run.x_d[k] - want) < 1e-3, (run.t[k], run.x_d[k], want)  # the logged ms
    late = run.t >= duration + 2.0
    worst = run.error_norm[late].max()
    print(f"{reference}: approach {duration:.3f} s, MAX error after it + 2 s {worst * 1e3:.3f} mm")
    assert worst < 5e-3, worst


def test_wall_clock_stamps_are_tracked_as_the_run_time(ros_env, tmp_path):
    sim_time, _ = _run(ros_env, tmp_path / "sim", duration=2.0)
    wall, _ = _run(ros_env, tmp_path / "wall", sim_params={"stamp_clock": "wall"}, duration=2.0)
    stamps = [m.header.stamp.sec for _, m in read_bag(tmp_path / "wall", [c.JOINT_STATES])[c.JOINT_STATES]]
    assert min(stamps) > 1.7e9, "a driver's stamps: seconds since 1970"
    assert not read_bag(tmp_path / "wall", [c.CLOCK]).get(c.CLOCK), "and no /clock"
    # the controller starts its time at the first state: the run, the reference and the torques
    # as with the simulator's own stamps (t of a wall-clock stamp is rounded to ~0.2 us)
    assert len(wall.t) == len(sim_time.t) == 2001
    assert np.abs(wall.x_d - sim_time.x_d).max() < 1e-6
    assert np.abs(wall.x - sim_time.x).max() < 1e-6
    assert not score_bag(tmp_path / "wall")["partial"]
