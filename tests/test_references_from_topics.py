"""References from topics (reference:=topic), in a lock-step graph scored from its bag: the arm
holds where it starts; a PoseStamped on ~/target is reached to 1 mm; a target out of the arm's
reach is refused, counted, and the arm holds; a MultiDOFJointTrajectory on ~/trajectory is
followed through its points at their times (its MAX error printed)."""

import json
import subprocess

import numpy as np

from ros_helpers import program
from tde_analysis.bag_run import load_run
from tde_analysis.score import score_bag
from tde_bringup.graph import run_graph

TARGET = (1.4, 1.2)  # [m], 0.28 m from the start (1.6, 1.0)
UNREACHABLE = (3.0, 0.0)  # |x| = 3 m > l1 + l2 = 2.2 m
SPLINE_START = 4.0  # [s] the trajectory's header stamp
POINTS = [(1.0, 1.3, 1.1), (2.0, 1.4, 0.9), (3.0, 1.6, 1.0)]  # (s after it, x, y)


def test_targets_and_trajectories_from_topics(ros_env, tmp_path):
    env = dict(ros_env())
    items = [
        f"0.5:target:{json.dumps(list(TARGET))}",
        f"3.0:target:{json.dumps(list(UNREACHABLE))}",
        f"3.5:trajectory:{json.dumps({'stamp': SPLINE_START, 'points': POINTS})}",
    ]
    sender = subprocess.Popen(
        program("send_references", "/controller", *items), env=env, stdout=subprocess.PIPE, text=True
    )
    try:
        res = run_graph(
            "afntsm",
            "nominal",
            9.0,
            tmp_path / "bag",
            env=env,
            timeout=180,
            controller_params={"reference": "topic"},
        )
        out, _ = sender.communicate(timeout=30)
    finally:
        sender.kill()
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}, res
    sent = json.loads(out.strip().splitlines()[-1])
    assert sent["unsent"] == 0 and [k for k, _ in sent["sent"]] == ["target", "target", "trajectory"], sent
    counts = score_bag(tmp_path / "bag")["controller_counts"]
    assert (int(counts["targets"]), int(counts["trajectories"]), int(counts["rejected_references"])) == (1, 1, 1)
    run = load_run(tmp_path / "bag")
    start = run.x[0]
    # hold: the reference is where the arm started, until the target came
    before = run.t < sent["sent"][0][1]
    assert np.abs(run.x_d[before] - start).max() < 1e-12
    # the target, reached (the path takes ~1.1 s at max_speed 0.5 m/s) and held to 1 mm
    reached = (run.t >= 2.5) & (run.t < sent["sent"][1][1])
    miss = np.linalg.norm(run.x[reached] - TARGET, axis=1).max()
    assert miss < 1e-3, miss
    # the unreachable one refused: the reference stays on the target until the trajectory came
    # (a trajectory is blended from the current reference as it comes)
    holding = (run.t >= sent["sent"][1][1]) & (run.t <= sent["sent"][2][1])
    assert np.abs(run.x_d[holding] - TARGET).max() < 1e-12
    # the trajectory: through each point at its time, and followed
    for dt, x, y in POINTS:
        k = int(np.argmin(np.abs(run.t - (SPLINE_START + dt))))
        assert abs(run.t[k] - (SPLINE_START + dt)) < 1e-9 and np.linalg.norm(run.x_d[k] - (x, y)) < 1e-9
    following = run.t >= SPLINE_START
    worst = run.error_norm[following].max()
    print(f"target missed by {miss * 1e3:.3f} mm; trajectory MAX error {worst * 1e3:.3f} mm")
    assert worst < 5e-3, worst
