"""The PM QoS request that keeps idle CPUs polling during a 1 kHz run, and the project's Fast DDS
profile that apply_ros_defaults loads."""

import os
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET

import pytest

from tde_msgs_bridge.cpu_latency import DEVICE, current_cpu_latency, latency_setting, request_cpu_latency
from tde_msgs_bridge.ros_env import FASTDDS_PROFILE, apply_ros_defaults


def test_request_writes_the_bound_and_release_withdraws_it(tmp_path):
    dev = tmp_path / "cpu_dma_latency"
    dev.write_bytes(b"")
    req, message = request_cpu_latency(25, device=str(dev))
    assert req is not None and req.held and "25 us" in message
    assert struct.unpack("=i", dev.read_bytes()) == (25,)
    assert current_cpu_latency(str(dev)) == 25
    fd = req.fd
    req.release()
    assert not req.held
    with pytest.raises(OSError):  # the descriptor is closed: the kernel drops the request with it
        os.fstat(fd)
    req.release()  # twice is harmless


@pytest.mark.parametrize("bad", [-1, 1.5, True, "0", 2**31])
def test_request_rejects_what_is_not_a_microsecond_count(bad):
    with pytest.raises(ValueError, match="integer number of microseconds >= 0"):
        request_cpu_latency(bad)


def test_a_setting_is_minus_one_for_none_or_a_bound():
    assert latency_setting(-1) is None and latency_setting(0) == 0 and latency_setting(50) == 50
    with pytest.raises(
        ValueError,
        match=r"--opt must be -1 \(leave the CPUs' idle states to the system\) or an "
        r"integer >= 0 \(microseconds; 0 keeps idle CPUs polling\), got -2",
    ):
        latency_setting(-2, "--opt")


def test_a_device_that_cannot_be_opened_gives_no_request_and_says_why(tmp_path):
    req, message = request_cpu_latency(0, device=str(tmp_path / "missing"))
    assert req is None
    assert "could not open" in message and "root" in message
    assert current_cpu_latency(str(tmp_path / "missing")) is None


@pytest.mark.skipif(not os.access(DEVICE, os.W_OK), reason=f"{DEVICE} is not writable here (needs root)")
def test_the_real_device_holds_zero_while_the_request_is_open():
    req, message = request_cpu_latency(0)
    try:
        assert req is not None, message
        assert current_cpu_latency() == 0
    finally:
        req.release()


def test_ros_defaults_load_the_project_fastdds_profile_unless_one_is_set():
    env = apply_ros_defaults({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})  # LOCALHOST: tests/test_network.py
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(FASTDDS_PROFILE)
    mine = apply_ros_defaults({"FASTRTPS_DEFAULT_PROFILES_FILE": "/etc/my_profiles.xml"})
    assert mine["FASTRTPS_DEFAULT_PROFILES_FILE"] == "/etc/my_profiles.xml"


def test_the_profile_sets_only_the_default_writer_timings_and_the_lease():
    ns = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    root = ET.parse(FASTDDS_PROFILE).getroot()
    assert [child.tag.split("}")[1] for child in root] == ["participant", "data_writer"]
    builtin = root.find("f:participant/f:rtps/f:builtin", ns)  # the lease only: no locator, no transport
    assert [e.tag.split("}")[1] for e in root.find("f:participant/f:rtps", ns)] == ["builtin"]
    assert [e.tag.split("}")[1] for e in builtin] == ["discovery_config"]
    assert int(builtin.find("f:discovery_config/f:leaseDuration/f:sec", ns).text) == 5
    writer = root.find("f:data_writer", ns)
    assert writer.get("is_default_profile") == "true"
    assert [e.tag.split("}")[1] for e in writer.find("f:times", ns)] == ["heartbeatPeriod", "nackSupressionDuration"]
    nack = writer.find("f:times/f:nackSupressionDuration", ns)
    assert int(nack.find("f:sec", ns).text) == 0 and int(nack.find("f:nanosec", ns).text) == 10_000_000
    beat = writer.find("f:times/f:heartbeatPeriod", ns)
    assert int(beat.find("f:sec", ns).text) == 0 and int(beat.find("f:nanosec", ns).text) == 100_000_000


@pytest.mark.parametrize("name", ["FASTDDS_PROFILE", "FASTDDS_LOOPBACK_PROFILE"])
def test_the_built_workspace_ships_the_profile(ros_env, name):
    code = f"from tde_msgs_bridge.ros_env import {name} as p; print(p.is_file(), p)"
    r = subprocess.run([sys.executable, "-c", code], env=ros_env(), capture_output=True, text=True, timeout=60, cwd="/")
    assert r.returncode == 0 and r.stdout.startswith("True "), r.stdout + r.stderr
    assert "ros2_ws" in r.stdout  # the workspace's copy, not the source tree's through the venv
