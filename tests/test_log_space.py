"""A full disk does not silence the node logs unnoticed (issue 17, item 9): the nodes and
tde-graph say so on stderr; tde-graph does not start a run whose log folder is full."""

import time

import pytest

from ros_helpers import exe, start, stop, wait_for_text
from tde_bringup.graph import main as graph_main
from tde_bringup.graph import run_graph
from tde_msgs_bridge.log_space import LogSpaceWatch, log_space_problem, ros_log_dir


def test_the_ros_log_folder_follows_rcls_rule(tmp_path):
    assert ros_log_dir({"ROS_LOG_DIR": str(tmp_path / "x"), "ROS_HOME": "/elsewhere"}) == tmp_path / "x"
    assert ros_log_dir({"ROS_HOME": str(tmp_path)}) == tmp_path / "log"
    assert ros_log_dir({"HOME": str(tmp_path)}).name == "log"


def test_the_watch_says_once_when_short_and_once_when_there_is_room_again(tmp_path):
    said, free = [], {"mb": 100.0}

    def problem(path, min_free_mb):
        return None if free["mb"] >= min_free_mb else f"{path} has {free['mb']} MB free"

    watch = LogSpaceWatch([tmp_path], say=said.append, problem=problem)
    assert watch.check() == [] and said == []
    free["mb"] = 3.0
    watch.check(), watch.check()
    assert said == [f"WARNING: {tmp_path} has 3.0 MB free"]
    free["mb"] = 50.0
    watch.check(), watch.check()
    assert said[1:] == [f"the log folder {tmp_path} has room again"]


def test_a_node_whose_log_folder_is_full_says_so_and_runs_on(ros_env, tmp_path, tmpfs_disk):
    full = tmpfs_disk("1m", fill=True)
    assert "MB free" in log_space_problem(full / "log")
    env = dict(ros_env(), ROS_LOG_DIR=str(full / "log"))
    ctl = start(
        [exe("tde_controller_node", "controller"), "--ros-args", "-p", "variant:=afntsm"],
        env,
        tmp_path / "controller.log",
    )
    try:
        assert wait_for_text(tmp_path / "controller.log", "subscribed to the inputs", timeout=60)
        text = (tmp_path / "controller.log").read_text()
        assert f"WARNING: the log folder {full / 'log'} has 0.0 MB free" in text, text
        assert "log lines written there from now on may be lost" in text
    finally:
        assert stop(ctl) == 0  # a full log disk is no fault of the controller
    # its console on the full disk too: the warning cannot be written, and the node runs on
    ctl = start(
        [exe("tde_controller_node", "controller"), "--ros-args", "-p", "variant:=afntsm"], env, full / "controller.log"
    )
    try:
        time.sleep(8.0)
        assert ctl.poll() is None
    finally:
        assert stop(ctl) == 0


def test_tde_graph_refuses_a_run_whose_log_folder_is_full(ros_env, tmp_path, tmpfs_disk, capsys, monkeypatch):
    full = tmpfs_disk("1m", fill=True)
    with pytest.raises(ValueError, match=r"has 0\.0 MB free .*log lines written there from now on may be lost"):
        run_graph("afntsm", "1", 1.0, tmp_path / "bag", env=ros_env(), log_dir=full / "logs")
    for key, value in ros_env().items():
        monkeypatch.setenv(key, value)
    assert graph_main(["--duration", "1", "--out", str(tmp_path / "bag2"), "--log-dir", str(full / "logs")]) == 2
    err = capsys.readouterr().err
    assert f"tde-graph: the log folder {full / 'logs'} has 0.0 MB free" in err and "100%" not in err
    assert not (tmp_path / "bag").exists() and not (tmp_path / "bag2").exists()  # nothing started


def test_tde_graph_warns_when_the_log_disk_fills_during_the_run(ros_env, tmp_path, tmpfs_disk):
    disk = tmpfs_disk("48m")
    filled = []

    def monitor(procs):  # once the run is going, the disk fills up
        if not filled and time.monotonic() - started > 3.0:
            filled.append(True)
            # unbuffered: a write cut short by the full disk leaves nothing for close() to flush
            with open(disk / "filler", "wb", buffering=0) as f:
                try:
                    while True:
                        f.write(bytes(1 << 20))
                except OSError:
                    pass

    started = time.monotonic()
    # 6 s of run after the start-up: it goes on for seconds after the disk fills at 3 s, and
    # tde-graph checks the log folders once a second
    res = run_graph("afntsm", "1", 6.0, tmp_path / "bag", env=ros_env(), log_dir=disk / "logs", monitor=monitor)
    assert res["returncodes"] == {"recorder": 0, "controller": 0, "simulator": 0}, res
    assert any(f"the log folder {disk / 'logs'} has" in w for w in res["log_warnings"]), res["log_warnings"]
