"""A process whose work is done does not hang in its DDS teardown (node_runner._teardown_guard)."""

import subprocess
import sys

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
