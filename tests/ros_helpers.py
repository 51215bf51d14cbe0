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
