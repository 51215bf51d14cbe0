"""Helpers for tests that start the installed ROS executables."""
import signal
import subprocess
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
INSTALL = REPO / "ros2_ws" / "install"


def exe(pkg, name):
    return str(INSTALL / pkg / "lib" / pkg / name)


def start(cmd, env, log_path):
    log = open(log_path, "w")
    return subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)


def wait_for_text(path, text, timeout=20.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if text in Path(path).read_text():
            return True
        time.sleep(0.1)
    return False


def stop(proc, timeout=10.0):
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            return proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def start_controller(env, log_path, variant, *params):
    """The installed controller with `variant` and extra `name:=value` parameters, once it is up."""
    args = [exe("tde_controller_node", "controller"), "--ros-args", "-p", f"variant:={variant}"]
    for p in params:
        args += ["-p", p]
    proc = start(args, env, log_path)
    assert wait_for_text(log_path, f"variant {variant}"), Path(log_path).read_text()
    return proc


def controller_counts(log_path) -> dict:
    """The counters the controller logs when it stops."""
    import json
    import re

    text = Path(log_path).read_text()
    return json.loads(re.search(r"stopping \(SIGINT\): (\{.*\})", text).group(1).replace("'", '"'))
