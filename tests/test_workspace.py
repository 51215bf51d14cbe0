"""The colcon workspace is built and its installed executables run."""
import os
import subprocess

import pytest

EXECUTABLES = {
    'tde_core': ('tde-experiment', 'tde-demo-swing'),
    'tde_sim_node': ('simulator',),
    'tde_controller_node': ('controller',),
    'tde_msgs_bridge': ('recorder',),
}


@pytest.mark.parametrize('pkg', sorted(EXECUTABLES))
def test_package_installed(repo_root, pkg):
    prefix = repo_root / 'ros2_ws' / 'install' / pkg
    assert prefix.is_dir()
    assert (prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / pkg).exists()
    assert (prefix / 'share' / pkg / 'package.xml').exists()


@pytest.mark.parametrize('pkg,exe', [(p, e) for p, exes in sorted(EXECUTABLES.items()) for e in exes])
def test_executable_installed(repo_root, pkg, exe):
    path = repo_root / 'ros2_ws' / 'install' / pkg / 'lib' / pkg / exe
    assert path.is_file()
    assert os.access(path, os.X_OK)


def test_simulator_without_controller_gives_up_with_a_reason(repo_root, ros_env):
    exe = repo_root / 'ros2_ws' / 'install' / 'tde_sim_node' / 'lib' / 'tde_sim_node' / 'simulator'
    env = ros_env(100 + os.getpid() % 50)
    proc = subprocess.run(
        [str(exe), '--ros-args', '-r', '__node:=sim_test', '-p', 'startup_timeout_s:=1.0'],
        env=env, cwd=repo_root, capture_output=True, text=True, timeout=60,
    )
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert 'sim_test' in proc.stderr and 'no controller/recorder connected within 1.0 s' in proc.stderr


def test_simulator_rejects_unknown_case(repo_root, ros_env):
    exe = repo_root / 'ros2_ws' / 'install' / 'tde_sim_node' / 'lib' / 'tde_sim_node' / 'simulator'
    proc = subprocess.run([str(exe), '--ros-args', '-p', 'case:=7'], env=ros_env(100 + os.getpid() % 50 + 50),
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert 'case must be one of nominal, 1, 2, 3' in proc.stderr
