"""A process whose work is done does not hang in its DDS teardown (node_runner._teardown_guard) nor
in the interpreter's finalization (node_runner.end_process), and a second signal while it stops
neither kills it by that signal (SIGINT) nor waits on a stuck teardown (SIGTERM)."""

import subprocess
import sys

import pytest

PROGRAM = """
import time
from tde_msgs_bridge import node_runner
node_runner.TEARDOWN_LIMIT_S = 0.2
guard = node_runner._teardown_guard(3)
time.sleep(30)  # a teardown that hangs
"""

FINISHED = """
from tde_msgs_bridge import node_runner
node_runner.TEARDOWN_LIMIT_S = 0.2
node_runner._teardown_guard(3).cancel()
"""


def test_a_hung_teardown_ends_the_process_with_its_exit_code():
    r = subprocess.run([sys.executable, "-c", PROGRAM], capture_output=True, text=True, timeout=20)
    assert r.returncode == 3, r.stderr
    assert "teardown still running after 0.2 s: exiting with 3" in r.stderr


def test_a_teardown_that_ends_cancels_the_guard():
    r = subprocess.run([sys.executable, "-c", FINISHED], capture_output=True, text=True, timeout=20)
    assert r.returncode == 0 and "teardown" not in r.stderr, r.stderr


def test_sigint_again_while_stopping_leaves_the_exit_code(ros_env, tmp_path):
    """Ctrl-C twice, or a launcher's stop after its own SIGINT (tde-graph interrupts the
    controller when the run ends, and stopped it again after the recorder closed): the second
    signal comes while the node tears down or the interpreter exits. It must not kill the
    process by the signal (exit code -2, lost, and nothing in the log, as in a CI run of two
    graphs at once): the stop is under way. Here SIGINT comes again every 50 ms for 3 s."""
    import signal
    import time

    from ros_helpers import exe

    log = tmp_path / "controller.log"
    with open(log, "w") as out:
        p = subprocess.Popen([exe("tde_controller_node", "controller")], env=ros_env(), stdout=out, stderr=out)
    try:
        deadline = time.monotonic() + 30
        while "claimed /effort_controller/commands" not in log.read_text():
            assert p.poll() is None and time.monotonic() < deadline, log.read_text()
            time.sleep(0.05)
        p.send_signal(signal.SIGINT)
        again, end = 0, time.monotonic() + 3.0
        while p.poll() is None and time.monotonic() < end:
            time.sleep(0.05)
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
                again += 1
        assert p.wait(timeout=20) == 0, log.read_text()[-2000:]
    finally:
        p.kill()
    assert again > 0 and "stopping (SIGINT)" in log.read_text()
    print(f"SIGINT {again} more times while it stopped")


# A node whose work is done at once; C++ code deadlocked with the GIL held, in its teardown or in
# the interpreter's finalization (where Fast DDS's and rclpy's destructors run), is modelled by a
# mutex locked twice by its own thread: no signal handler, no Python thread runs, nothing ends it.
PRELUDE = """
import ctypes, sys
from tde_msgs_bridge.ros_env import apply_ros_defaults
apply_ros_defaults()
from rclpy.node import Node
from tde_msgs_bridge import node_runner


def deadlock():
    libc = ctypes.PyDLL(None)  # a PyDLL call keeps the GIL
    mutex = ctypes.create_string_buffer(64)  # a pthread_mutex_t, all zero: a default mutex
    libc.pthread_mutex_lock(mutex)
    libc.pthread_mutex_lock(mutex)
"""
STUCK_NODE = (
    PRELUDE
    + """
WHERE, node_runner.TEARDOWN_LIMIT_S = sys.argv[1], float(sys.argv[2])


class Done(Node):
    exit_code = 3

    def __init__(self):
        super().__init__("done")

    def after_spin(self, executor, stop):
        stop.set("work done")

    def destroy_node(self):
        if WHERE == "teardown":
            print("teardown deadlocked", flush=True)
            deadlock()
        return super().destroy_node()


class LeftForFinalization:
    def __del__(self):
        deadlock()


if WHERE == "finalization":
    LEFT = LeftForFinalization()  # destroyed as the interpreter clears its modules
sys.exit(node_runner.run_nodes([("done", Done)]))
"""
)


def _run_stuck(ros_env, where, limit_s=10.0, signal_on=None, wait_s=20.0):
    """Run STUCK_NODE; send `signal_on` once it says its teardown is stuck. (exit code or None if it
    still ran after `wait_s`, output)."""
    import time

    p = subprocess.Popen(
        [sys.executable, "-c", STUCK_NODE, where, str(limit_s)],
        env=ros_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        if signal_on is not None:
            assert p.stdout.readline() == "teardown deadlocked\n"
            time.sleep(0.2)
            p.send_signal(signal_on)
        try:
            out, _ = p.communicate(timeout=wait_s)
            return p.returncode, out
        except subprocess.TimeoutExpired:
            return None, ""
    finally:
        p.kill()
        p.wait()


def test_a_destructor_stuck_in_finalization_does_not_keep_a_node_from_exiting(ros_env):
    code, out = _run_stuck(ros_env, "finalization")
    assert code == 3, (code, out)  # the nodes' exit code, as soon as the teardown is done


def test_sigterm_ends_a_teardown_stuck_with_the_gil(ros_env):
    import signal

    code, out = _run_stuck(ros_env, "teardown", signal_on=signal.SIGTERM, wait_s=5.0)
    assert code == -signal.SIGTERM, (code, out)


def test_a_teardown_stuck_with_the_gil_is_ended_by_the_backstop_with_its_exit_code_and_stacks(ros_env):
    """As Fast DDS once deadlocked in a controller's destroy_publisher, after its run was done: the
    guard thread cannot run, the native backstop ends the process, with the nodes' exit code (not
    a failure of the run), after faulthandler printed the stacks."""
    from tde_msgs_bridge.node_runner import BACKSTOP_S

    assert BACKSTOP_S == 2.0  # the header below
    code, out = _run_stuck(ros_env, "teardown", limit_s=2.0, wait_s=2.0 + BACKSTOP_S + 10.0)
    assert code == 3, (code, out)
    assert "Timeout (0:00:03)!" in out and "in deadlock" in out and "in destroy_node" in out, out
    assert "teardown still running" not in out  # the guard thread never ran


def test_tde_graph_names_the_processes_whose_teardown_hung(tmp_path):
    from tde_bringup.graph import hung_teardown_notes, hung_teardowns

    (tmp_path / "recorder.log").write_text(
        "[INFO] [1.0] [recorder]: stopped\nteardown still running after 10 s: exiting with 0\n"
    )
    (tmp_path / "controller.log").write_text(
        "[INFO] [1.0] [controller]: stopping\nTimeout (0:00:11)!\nThread 0x1 (most recent call first):\n"
    )
    (tmp_path / "simulator.log").write_text("[INFO] [1.0] [simulator]: finished; Timeout (0:00:11)! in a message\n")
    assert hung_teardowns(tmp_path, ["recorder", "controller", "simulator", "live"]) == ["recorder", "controller"]
    (note,) = hung_teardown_notes({"hung_teardowns": ["controller"], "returncodes": {"controller": 0}, "logs": "L"})
    assert note == (
        "the controller's teardown hung after its run (in DDS); its guard ended it, exit code 0; "
        "where it hung: L/controller.log"
    )
    # a process the guard did not end, killed by run_graph's last signal
    (note,) = hung_teardown_notes({"hung_teardowns": ["recorder"], "returncodes": {"recorder": -9}, "logs": "L"})
    assert note == (
        "the recorder's teardown hung after its run (in DDS); its guard did not end it, SIGKILL did; "
        "where it hung: L/recorder.log"
    )


# A process of two nodes whose teardown deadlocks in the first node's destroy_node, as Fast DDS's
# did: what the other node writes and the exit code must be settled before the teardown starts,
# since the backstop ends the process with the code it was armed with, from wherever it hangs.
BESIDE_A_STUCK_NODE = (
    PRELUDE
    + """
MODE, OUT = sys.argv[1], sys.argv[2]
node_runner.TEARDOWN_LIMIT_S = 1.0


class Stuck(Node):
    exit_code = 0

    def __init__(self):
        super().__init__("stuck")

    def after_spin(self, executor, stop):
        if MODE == "crash":
            raise RuntimeError("a bug in a hook")
        if MODE == "interrupt":
            raise KeyboardInterrupt("not by our signal handler")
        stop.set("run ended")

    def destroy_node(self):
        print("teardown deadlocked", flush=True)
        deadlock()


class ClosesWithAFailure(Node):
    def __init__(self):
        super().__init__("writer")
        self.failed = False

    def before_teardown(self):
        self.failed = True  # its output could not be closed

    @property
    def exit_code(self):
        return 1 if self.failed else 0


if MODE == "recorder":
    from tde_msgs_bridge.recorder import make_node as second
else:
    second = ClosesWithAFailure
args = ["x", "--ros-args", "-p", f"out:={OUT}"] if MODE == "recorder" else None
sys.exit(node_runner.run_nodes([("stuck", Stuck), ("second", second)], args))
"""
)


def _run_beside_stuck(ros_env, mode, out):
    r = subprocess.run(
        [sys.executable, "-c", BESIDE_A_STUCK_NODE, mode, str(out)],
        env=ros_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )
    return r.returncode, r.stdout + r.stderr


def test_a_composed_recorder_closes_its_bag_before_a_neighbour_teardown_hangs(ros_env, tmp_path):
    """The recorder stopped by a neighbour (a composed simulator whose run ended) closed its bag
    in its own destroy_node, after that neighbour's: a deadlock there left the bag without its
    summary and metadata while the backstop said exit 0."""
    from tde_analysis.bag import open_bag

    bag = tmp_path / "bag"
    code, out = _run_beside_stuck(ros_env, "recorder", bag)
    assert code == 0 and "teardown deadlocked" in out, (code, out)
    assert (bag / "metadata.yaml").is_file(), out
    assert not open_bag(bag).partial, out


def test_an_exit_code_set_while_closing_results_is_the_one_the_backstop_exits_with(ros_env, tmp_path):
    code, out = _run_beside_stuck(ros_env, "close_fails", tmp_path / "unused")
    assert code == 1 and "teardown deadlocked" in out, (code, out)


@pytest.mark.parametrize(
    "mode, raised", [("crash", "RuntimeError: a bug in a hook"), ("interrupt", "KeyboardInterrupt")]
)
def test_an_exception_in_a_node_fails_the_process_and_is_printed_even_if_the_teardown_hangs(
    ros_env, tmp_path, mode, raised
):
    """A bug that raises out of the spin skipped the nodes' stop hooks and armed the backstop with
    exit code 0; the traceback, printed only after the teardown, never came out. One that is no
    Exception (KeyboardInterrupt, SystemExit) skipped the teardown itself."""
    code, out = _run_beside_stuck(ros_env, mode, tmp_path / "unused")
    assert code == 1, (code, out)
    assert raised in out and "teardown deadlocked" in out, out
