"""Helpers for tests that start the installed ROS executables."""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
INSTALL = REPO / "ros2_ws" / "install"
PROGRAMS = Path(__file__).resolve().parent / "programs"


def exe(pkg, name):
    return str(INSTALL / pkg / "lib" / pkg / name)


def program(name, *args) -> list:
    """The command line that runs tests/programs/<name>.py with this interpreter, `args` as strings."""
    return [sys.executable, str(PROGRAMS / f"{name}.py"), *map(str, args)]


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


class ControllerCounts:
    """A listener (programs/controller_counts.py) of the controller's /diagnostics reports on
    `env`'s domain, subscribed when made: make it before the controller starts. Called once the
    controller has stopped, it stops the listener and returns the counters of the last report,
    the one the controller sends as it stops (state "stopped (SIGINT)", or its fault), which
    carries every counter its log line "stopping (SIGINT): {...}" shows."""

    def __init__(self, env, log_path):
        self.log_path = Path(log_path)
        self.proc = start(program("controller_counts"), env, self.log_path)
        self.doc = None
        assert wait_for_text(self.log_path, "listening", timeout=30), self.log_path.read_text()

    def __call__(self) -> dict:
        if self.doc is None:
            assert stop(self.proc) == 0, self.log_path.read_text()[-2000:]
            self.doc = json.loads(self.log_path.read_text().strip().splitlines()[-1])
        doc = self.doc
        assert doc["reports"] > 0, f"no /diagnostics report of the controller: {doc}"
        # a stopped controller says so, unless its fault is what its reports say
        final = doc["message"].startswith("stopped (") or doc["protective_stop"] == "true"
        assert final, f"the controller's last report is not the one it sends as it stops: {doc}"
        return doc["counts"]

    def close(self):
        stop(self.proc)


def udp_sockets(pid) -> list:
    """(local address, port) of every UDP socket process `pid` holds, IPv4 and IPv6: the socket
    inodes of /proc/<pid>/fd looked up in /proc/<pid>/net/udp{,6} (what `ss -uap` shows)."""
    import ipaddress
    import os

    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            link = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:  # closed meanwhile
            continue
        if link.startswith("socket:["):
            inodes.add(link[len("socket:[") : -1])
    found = []
    for table, width in (("udp", 4), ("udp6", 16)):
        for line in Path(f"/proc/{pid}/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            if fields[9] not in inodes:
                continue
            hex_addr, hex_port = fields[1].split(":")
            raw = bytes.fromhex(hex_addr)
            # the kernel prints each 32-bit word in host (little-endian) order
            raw = b"".join(raw[i : i + 4][::-1] for i in range(0, width, 4))
            found.append((ipaddress.ip_address(raw), int(hex_port, 16)))
    return found
