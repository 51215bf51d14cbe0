"""Shared pytest fixtures."""
import os
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent
WS_PACKAGES = ('tde_core', 'tde_sim_node', 'tde_controller_node', 'tde_msgs_bridge')


@pytest.fixture(scope='session')
def repo_root():
    """Absolute path of the repository root."""
    return REPO_ROOT


def _prepend(paths, current):
    """Join ``paths`` (existing ones only) before the entries of ``current``, without duplicates."""
    entries = [str(p) for p in paths if Path(p).exists()]
    entries += [c for c in (current or '').split(os.pathsep) if c]
    return os.pathsep.join(dict.fromkeys(entries))


@pytest.fixture(scope='session')
def ros_env():
    """Return ``make(domain_id) -> dict``: an environment for running ROS executables.

    Localhost-only discovery on ``domain_id``; AMENT_PREFIX_PATH lists the colcon workspace's
    package prefixes, then the venv (whose share/ament_index holds the ROS wheels' packages);
    PYTHONPATH has what ``install/setup.sh`` would add: ros2_ws/build/<pkg> (where
    --symlink-install puts the egg-info the installed entry-point scripts look up) and
    install/<pkg>/lib/pythonX.Y/site-packages.
    """
    install = REPO_ROOT / 'ros2_ws' / 'install'
    build = REPO_ROOT / 'ros2_ws' / 'build'
    site = Path('lib') / f'python{sys.version_info[0]}.{sys.version_info[1]}' / 'site-packages'
    prefixes = [install / p for p in WS_PACKAGES] + [Path(sys.prefix)]
    pythonpath = [build / p for p in WS_PACKAGES] + [install / p / site for p in WS_PACKAGES]

    def make(domain_id):
        if not 0 <= int(domain_id) <= 232:
            raise ValueError(f'ROS_DOMAIN_ID must be in 0..232, got {domain_id}')
        env = dict(os.environ)
        env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
        env['ROS_DOMAIN_ID'] = str(int(domain_id))
        env['AMENT_PREFIX_PATH'] = _prepend(prefixes, env.get('AMENT_PREFIX_PATH'))
        env['PYTHONPATH'] = _prepend(pythonpath, env.get('PYTHONPATH'))
        return env

    return make
