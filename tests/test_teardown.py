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
