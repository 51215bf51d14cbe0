"""Faults (issue 7): a recorder killed with SIGKILL, a controller killed and restarted."""

import signal
import time

import numpy as np
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

from ros_helpers import exe, start, stop, wait_for_text
from tde_analysis.bag import open_bag
from tde_analysis.bag_repair import main as repair_main
from tde_analysis.bag_run import load_run
from tde_analysis.score import score_bag
from tde_msgs_bridge import contract as c


def _nodes(env, tmp_path, realtime, duration, variant="task_ntsm"):
    rec = start(
        [exe("tde_msgs_bridge", "recorder"), "--ros-args", "-p", f"out:={tmp_path / 'bag'}"],
        env,
        tmp_path / "recorder.log",
    )
    ctl = start(
        [
            exe("tde_controller_node", "controller"),
            "--ros-args",
            "-p",
            f"variant:={variant}",
            "-p",
            "expected_subscribers:=2",
        ],
        env,
        tmp_path / "controller.log",
    )
    sim = start(
        [
            exe("tde_sim_node", "simulator"),
            "--ros-args",
            "-p",
            f"duration_s:={duration}",
            "-p",
            f"lockstep:={'false' if realtime else 'true'}",
            "-p",
            "expected_subscribers:=2",
        ],
        env,
        tmp_path / "simulator.log",
    )
    return rec, ctl, sim


def test_sigkill_recorder_then_score_partial_and_repair(ros_env, tmp_path):
    rec, ctl, sim = _nodes(ros_env(), tmp_path, realtime=False, duration=20.0)
    try:
        assert wait_for_text(tmp_path / "simulator.log", "progress 2000/", timeout=60)
        rec.send_signal(signal.SIGKILL)
        rec.wait(10)
    finally:
        for p in (sim, ctl, rec):
            stop(p)
    s = score_bag(tmp_path / "bag")
    assert s["partial"] and any("cut short" in r for r in s["partial_reasons"])
    assert not any("no CRC" in r for r in s["partial_reasons"]), s["partial_reasons"]  # each chunk checked
    recovered = open_bag(tmp_path / "bag").messages
    n = sum(len(v) for v in recovered.values())
    assert len(recovered[c.JOINT_STATES]) > 500
    assert repair_main([str(tmp_path / "bag")]) == 0
    with AnyReader([tmp_path / "bag"], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        assert reader.message_count == n  # rosbags opens the repaired bag, in full
    assert (tmp_path / "bag.cut").is_dir()  # the original is kept
    assert not open_bag(tmp_path / "bag").partial


def test_controller_killed_and_restarted(ros_env, tmp_path):
    env = ros_env()
    rec, ctl, sim = _nodes(env, tmp_path, realtime=True, duration=14.0)
    ctl2 = None

    def sim_log():  # the end of the simulator's log, for a failed assertion
        return (tmp_path / "simulator.log").read_text()[-2000:]

    try:
        assert wait_for_text(tmp_path / "simulator.log", "progress 3000/", timeout=60), sim_log()
        ctl.send_signal(signal.SIGKILL)
        t_kill = time.monotonic()
        ctl.wait(10)
        # ~1 s of simulated time without a controller, counted in steps: after the kill the
        # simulator's publishes sometimes stall for seconds (Fast DDS, a dead reader's shared-memory
        # port; seen once in a full run: 160 steps in 3 s), and a wall-clock wait then saw no fall
        assert wait_for_text(tmp_path / "simulator.log", "progress 4000/", timeout=60), sim_log()
        # restarted once the killed controller's publisher has left the simulator's graph (its
        # participant's lease, 5 s): before that the simulator sees two command publishers, a fault
        time.sleep(max(0.0, 5.5 - (time.monotonic() - t_kill)))
        # restarted as it was started (and as tde-graph and the launch file start it): it answers only
        # once the recorder hears it, so the bag has the error of the fall from the first answer on
        # max_tracking_error_m:=10: it starts on an arm that fell ~2 m, which by default (0.5 m) is a
        # protective stop; here it is to bring the arm back. approach:=false: the law takes the
        # circle at once, so the error shows the fall (by default the reference would start where
        # the arm lies, by an approach: tests/test_safe_start.py)
        ctl2 = start(
            [
                exe("tde_controller_node", "controller"),
                "--ros-args",
                "-p",
                "variant:=task_ntsm",
                "-p",
                "expected_subscribers:=2",
                "-p",
                "max_tracking_error_m:=10.0",
                "-p",
                "approach:=false",
            ],
            env,
            tmp_path / "controller2.log",
        )
        assert sim.wait(60) == 0, sim_log()  # it survived
        assert rec.wait(30) == 0
        assert "claimed /effort_controller/commands" in (tmp_path / "controller2.log").read_text()
    finally:
        for p in (sim, rec, ctl, ctl2):
            if p is not None:
                stop(p)
    assert time.monotonic() - t_kill > 5.5
    msgs = open_bag(tmp_path / "bag").messages
    cmd_t = np.array([t for t, _ in msgs[c.COMMANDS]]) / 1e9
    final = [m for _, m in msgs[c.SIM_STATUS]][-1]
    assert np.max(np.diff(cmd_t)) > 0.9, final.data  # the bag shows the gap
    assert '"timeouts": 0' not in final.data  # zero torque was applied during the gap
    run = load_run(tmp_path / "bag")
    js = msgs[c.JOINT_STATES]
    efforts = np.array([m.effort for _, m in js])
    assert np.any(np.all(efforts == 0.0, axis=1)[3000:])  # zero torque during the gap
    err = run.error_norm
    i_gap = int(np.argmax(err))  # the arm fell while no controller ran
    peak = err[i_gap]
    assert peak > 0.2, (peak, final.data)
    # Tracking recovers: after the peak the restarted controller brings the error back below a fifth
    # of it. (Real-time tracking on this 2-core VM is coarse even without faults: docs/performance.md.)
    assert err[i_gap:].min() < 0.2 * peak, (err[i_gap:].min(), peak)


def test_simulator_restarted_under_a_running_controller(ros_env, controller_counts, tmp_path):
    """A new simulator under a controller that runs on (to change a simulator parameter, say):
    time goes back, and the controller restarts its law instead of rejecting every state from then
    on; the second run equals the in-process loop bit for bit."""
    from tde_core.closed_loop import simulate
    from tde_core.scenarios import Scenario

    env = ros_env()
    ctl = start(
        [
            exe("tde_controller_node", "controller"),
            "--ros-args",
            "-p",
            "variant:=task_ntsm",
            "-p",
            "expected_subscribers:=2",
            "-p",
            "state_timeout_s:=0.0",
        ],
        env,
        tmp_path / "controller.log",
    )
    procs = [ctl]
    try:
        for run in (1, 2):
            rec = start(
                [exe("tde_msgs_bridge", "recorder"), "--ros-args", "-p", f"out:={tmp_path / f'bag{run}'}"],
                env,
                tmp_path / f"recorder{run}.log",
            )
            # settle 3 s: the simulator sees the new recorder in the graph before the running
            # controller's writers have matched it (once, in a full run, the bag got no reference)
            sim = start(
                [
                    exe("tde_sim_node", "simulator"),
                    "--ros-args",
                    "-p",
                    "duration_s:=0.5",
                    "-p",
                    "expected_subscribers:=2",
                    "-p",
                    "startup_settle_s:=3.0",
                ],
                env,
                tmp_path / f"simulator{run}.log",
            )
            procs += [rec, sim]
            assert sim.wait(90) == 0, (tmp_path / f"simulator{run}.log").read_text()[-2000:]
            assert rec.wait(30) == 0, (tmp_path / f"recorder{run}.log").read_text()[-2000:]
    finally:
        for p in reversed(procs):
            stop(p)
    counts = controller_counts()
    assert counts["restarts"] == 1 and counts["bad_input"] == 0 and counts["updates"] == 2 * 501, counts
    assert "time went back from 0.500 s to 0.000 s: law restarted" in (tmp_path / "controller.log").read_text()
    run, log = load_run(tmp_path / "bag2"), simulate("task_ntsm", Scenario(), 0.5)
    np.testing.assert_array_equal(run.tau, log.tau)
    np.testing.assert_array_equal(run.theta, log.theta)
