"""Room for the node logs: a full disk must not silence them unnoticed.

A ROS node writes its log file under the ROS log directory (rcl's rule: $ROS_LOG_DIR, else
$ROS_HOME/log, else ~/.ros/log); tde-graph also writes each process's console to a folder of its
own. On a full disk those writes fail inside rcl's logger and the C library, and the lines are
gone without a word. So the nodes (node_runner) and tde-graph watch the free space of those
folders and say so, on stderr and once, when it falls below LOG_MIN_FREE_MB, and again once there
is room; tde-graph refuses to start a run whose log folder is already full. A node goes on running
(its log is no part of its control loop); the recorder guards its bag's disk itself (`min_free_mb`).
"""

from __future__ import annotations

import os
import shutil
import sys
from collections.abc import Callable, Iterable
from pathlib import Path

LOG_MIN_FREE_MB = 20.0
LOG_CHECK_S = 5.0  # how often a node looks


def ros_log_dir(env=None) -> Path:
    """The folder rcl writes the node log files to."""
    env = os.environ if env is None else env
    if env.get("ROS_LOG_DIR"):
        return Path(os.path.expanduser(env["ROS_LOG_DIR"]))
    home = env.get("ROS_HOME") or os.path.join(os.path.expanduser("~"), ".ros")
    return Path(os.path.expanduser(home)) / "log"


def free_mb(path) -> float:
    """Free MB on the disk of `path`, or of its nearest existing parent (a log folder is made on
    first use)."""
    p = Path(path).absolute()
    while not p.exists() and p != p.parent:
        p = p.parent
    return shutil.disk_usage(p).free / 1e6


def log_space_problem(path, min_free_mb: float = LOG_MIN_FREE_MB) -> str | None:
    """Why log lines written under `path` may be lost (its disk has under `min_free_mb` MB free), or None."""
    try:
        free = free_mb(path)
    except OSError as exc:
        return f"the log folder {path} cannot be checked ({exc}): its log lines may be lost"
    if free >= min_free_mb:
        return None
    return (
        f"the log folder {path} has {free:.1f} MB free (under {min_free_mb:g} MB): log lines written there "
        f"from now on may be lost; free space, or point ROS_LOG_DIR (tde-graph: --log-dir) elsewhere"
    )


def console(text: str, stream=None) -> None:
    """Print `text` to stderr (or `stream`), and carry on when that fails: a console redirected to
    the full disk itself cannot be told, and a node must not stop over it."""
    try:
        print(text, file=stream or sys.stderr, flush=True)
    except (OSError, ValueError):  # ENOSPC; a closed stream
        pass


class LogSpaceWatch:
    """Says once when a folder's disk runs short of room, and once when there is room again."""

    def __init__(
        self,
        paths: Iterable,
        say: Callable[[str], None] = None,
        min_free_mb: float = LOG_MIN_FREE_MB,
        problem=log_space_problem,
    ):
        self.paths = [Path(p) for p in paths]
        self.say = say or console
        self.min_free_mb, self.problem = float(min_free_mb), problem
        self.short: dict = {}  # path: the problem said

    def check(self) -> list:
        """The problems now (said when new)."""
        now = []
        for path in self.paths:
            problem = self.problem(path, self.min_free_mb)
            if problem and path not in self.short:
                self.say(f"WARNING: {problem}")
            elif not problem and path in self.short:
                self.say(f"the log folder {path} has room again")
            if problem:
                self.short[path] = problem
                now.append(problem)
            else:
                self.short.pop(path, None)
        return now
