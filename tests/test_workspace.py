"""The colcon workspace is built and its installed executables run."""

import os
import subprocess

import pytest

EXECUTABLES = {
    "tde_core": ("tde-experiment", "tde-demo-swing"),
    "tde_sim_node": ("simulator",),
    "tde_controller_node": ("controller",),
    "tde_msgs_bridge": ("recorder", "markers"),
    "tde_viz": ("tde-live",),
}


@pytest.mark.parametrize("pkg", sorted(EXECUTABLES))
def test_package_installed(repo_root, pkg):
    prefix = repo_root / "ros2_ws" / "install" / pkg
    assert prefix.is_dir()
    assert (prefix / "share" / "ament_index" / "resource_index" / "packages" / pkg).exists()
    assert (prefix / "share" / pkg / "package.xml").exists()


@pytest.mark.parametrize("pkg,exe", [(p, e) for p, exes in sorted(EXECUTABLES.items()) for e in exes])
def test_executable_installed(repo_root, pkg, exe):
    path = repo_root / "ros2_ws" / "install" / pkg / "lib" / pkg / exe
    assert path.is_file()
    assert os.access(path, os.X_OK)


@pytest.mark.parametrize("sim_time", ["false", "true"])  # true: its start-up wait must not wait on /clock
def test_simulator_without_controller_gives_up_with_a_reason(repo_root, ros_env, sim_time):
    exe = repo_root / "ros2_ws" / "install" / "tde_sim_node" / "lib" / "tde_sim_node" / "simulator"
    env = ros_env()
    proc = subprocess.run(
        [
            str(exe),
            "--ros-args",
            "-r",
            "__node:=sim_test",
            "-p",
            "startup_timeout_s:=1.0",
            "-p",
            f"use_sim_time:={sim_time}",
        ],
        env=env,
        cwd=repo_root,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 1, proc.stdout + proc.stderr
    assert "sim_test" in proc.stderr and "no controller/recorder connected within 1.0 s" in proc.stderr


@pytest.mark.parametrize(
    "arg, message",
    [
        ("case:=7", "case must be one of nominal, 1, 2, 3"),
        ("duration_s:=-1.0", "duration_s must be > 0"),
        ("period_s:=0.0", "period_s must be > 0"),
        ("substeps:=-1", "substeps must be an integer in [0, 1000], got -1"),
        ("seed:=-3", "seed must be an integer in [0, 4294967295], got -3"),
        ("reading:=sideways", "reading must be one of plant, estimate"),
        ("actuator_effort_limit:=[10.0]", r"actuator_effort_limit must have shape (2,)"),
        ("use_default_initial_state:=false", "initial_theta"),
        ("joints:=[a, a]", "joints must name the arm's 2 joints, distinct and non-empty"),
        ("command_timeout_s:=0.0", "command_timeout_s must be > 0"),
        ("command_timeout_s:=0.0015", "command_timeout_s must be at least 2 periods (0.002 s)"),
        (
            "cpu_latency_us:=-2",
            "cpu_latency_us must be -1 (leave the CPUs' idle states to the system) or an integer >= 0",
        ),
        # upper bounds: accepted before, now refused with the valid range
        (
            "actuator_effort_limit:=[1e308, 1e308]",
            "actuator_effort_limit must be in (0, 100000] element-wise, got [1e+308, 1e+308]",
        ),
        ("duration_s:=1e300", "duration_s must be > 0 and <= 1e+06"),
        ("substeps:=100000000", "substeps must be an integer in [0, 1000]"),
        ("max_lag_s:=1e9", "max_lag_s must be > 0 and <= 10"),
    ],
)
def test_simulator_rejects_each_invalid_parameter(repo_root, ros_env, arg, message):
    exe = repo_root / "ros2_ws" / "install" / "tde_sim_node" / "lib" / "tde_sim_node" / "simulator"
    extra = ["-p", "initial_theta:=[0.1]"] if "initial_state" in arg else []
    proc = subprocess.run(
        [str(exe), "--ros-args", "-p", arg] + extra,
        env=ros_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2, proc.stderr
    assert message in proc.stderr, proc.stderr
