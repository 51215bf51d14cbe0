"""Shared pytest fixtures."""

import os
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
WS_PACKAGES = ("tde_core", "tde_msgs_bridge", "tde_sim_node", "tde_controller_node", "tde_analysis", "tde_bringup")


@pytest.fixture(scope="session")
def repo_root():
    """Absolute path of the repository root."""
    return REPO_ROOT


def _prepend(paths, current):
    """Join ``paths`` (existing ones only) before the entries of ``current``, without duplicates."""
    entries = [str(p) for p in paths if Path(p).exists()]
    entries += [c for c in (current or "").split(os.pathsep) if c]
    return os.pathsep.join(dict.fromkeys(entries))


DEFAULT_BASE_DOMAIN = 37  # the Makefile's ROS_DOMAIN_ID


def base_domain() -> int:
    """The domain the tests' own domains are counted from: ROS_DOMAIN_ID of the environment
    (`make test ROS_DOMAIN_ID=42`), 37 when unset."""
    return int(os.environ.get("ROS_DOMAIN_ID", DEFAULT_BASE_DOMAIN))


def domain_of(number: int) -> int:
    """The domain of a test's own `number`: (base + number) mod 233, distinct for distinct numbers."""
    return (base_domain() + int(number)) % 233


def pytest_configure(config):
    from tde_msgs_bridge.ros_env import domain_id_problem

    problem = domain_id_problem(os.environ)
    if problem:
        raise pytest.UsageError(problem)
    config.addinivalue_line("markers", "graph: starts ROS processes (DDS, a domain of its own) or mounts a disk")
    config.addinivalue_line("markers", "unit: in this process, no ROS graph")


GRAPH_FIXTURES = {"ros_env", "tmpfs_disk"}  # a test that takes one of these starts processes or mounts


def pytest_collection_modifyitems(config, items):
    """Mark each test `graph` or `unit` by what it uses, so `-m unit` is the quick loop and
    `make test` runs both."""
    for item in items:
        uses_graph = GRAPH_FIXTURES & set(getattr(item, "fixturenames", ()))
        item.add_marker(pytest.mark.graph if uses_graph else pytest.mark.unit)


@pytest.fixture(scope="session")
def ros_env():
    """Return ``make(number) -> dict``: an environment for running ROS executables.

    Localhost-only discovery on the test's own domain, domain_of(number); AMENT_PREFIX_PATH lists
    the colcon workspace's package prefixes, then the venv (whose share/ament_index holds the ROS wheels' packages);
    PYTHONPATH has what ``install/setup.sh`` would add: ros2_ws/build/<pkg> (where
    --symlink-install puts the egg-info the installed entry-point scripts look up) and
    install/<pkg>/lib/pythonX.Y/site-packages.
    """
    install = REPO_ROOT / "ros2_ws" / "install"
    build = REPO_ROOT / "ros2_ws" / "build"
    site = Path("lib") / f"python{sys.version_info[0]}.{sys.version_info[1]}" / "site-packages"
    prefixes = [install / p for p in WS_PACKAGES] + [Path(sys.prefix)]
    pythonpath = [build / p for p in WS_PACKAGES] + [install / p / site for p in WS_PACKAGES]

    def make(number):
        if not 0 <= int(number) <= 232:
            raise ValueError(f"a test domain number must be in 0..232, got {number}")
        env = dict(os.environ)
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        env["ROS_DOMAIN_ID"] = str(domain_of(number))
        env["AMENT_PREFIX_PATH"] = _prepend(prefixes, env.get("AMENT_PREFIX_PATH"))
        env["PYTHONPATH"] = _prepend(pythonpath, env.get("PYTHONPATH"))
        return env

    return make


SHM = Path("/dev/shm")


def _orphaned_fastdds_segments(since: float):
    """Fast DDS shared-memory segments made since `since` whose owner is gone. An owner holds an
    exclusive flock on the segment's `_el` file while it lives; tests that SIGKILL a node leave the
    segment behind, and Fast DDS does not remove it (`fastdds shm clean` does, but the PyPI wheels
    lack that tool). Port files (`fastrtps_port*`) are shared and left alone."""
    import fcntl

    for el in SHM.glob("fastrtps_*_el"):
        segment = el.with_name(el.name[:-3])
        if segment.name.startswith("fastrtps_port"):
            continue
        try:
            if el.stat().st_mtime < since:
                continue
            fd = os.open(el, os.O_RDONLY)
        except OSError:
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            continue  # its owner is alive
        else:
            yield segment, el
        finally:
            os.close(fd)


def _remove(segments) -> None:
    for segment, el in list(segments):
        for path in (segment, el):
            try:
                path.unlink()
            except OSError:
                pass


@pytest.fixture(scope="session", autouse=True)
def remove_orphaned_fastdds_segments():
    """Before the session, remove every segment whose owner is gone (a session that was itself
    killed leaves them; a new participant on the same port could then read a dead one's last
    announcement from it and see a ghost publisher until its lease ends, which the ownership
    checks take for a second publisher); after it, what the session's killed nodes left."""
    import time

    _remove(_orphaned_fastdds_segments(0.0))
    start = time.time() - 1.0
    yield
    _remove(_orphaned_fastdds_segments(start))


@pytest.fixture
def tmpfs_disk(tmp_path):
    """Return ``make(size, fill=False) -> Path``: a tmpfs of `size` (mount's syntax: 64m) under
    tmp_path, filled to the last byte when `fill`; unmounted after the test. Needs root: the test
    is skipped where a tmpfs cannot be mounted."""
    import subprocess

    mounted = []

    def make(size, fill=False):
        disk = tmp_path / f"disk{len(mounted)}"
        disk.mkdir()
        r = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(disk)], capture_output=True, text=True
        )
        if r.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here: {r.stderr.strip()}")
        mounted.append(disk)
        if fill:
            with open(disk / "filler", "wb") as f:
                try:
                    while True:
                        f.write(bytes(1 << 16))
                        f.flush()
                except OSError:
                    pass
        return disk

    yield make
    for disk in mounted:
        subprocess.run(["umount", "-l", str(disk)], check=False)
