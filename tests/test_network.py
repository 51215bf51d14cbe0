"""Network: with LOCALHOST discovery every DDS socket of the project's processes is bound to the
loopback interface (ros_env's translation to the loopback Fast DDS profile)."""

import ipaddress
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from ros_helpers import exe, program, start, stop, udp_sockets, wait_for_text
from tde_msgs_bridge.ros_env import FASTDDS_LOOPBACK_PROFILE, FASTDDS_PROFILE, apply_ros_defaults, loopback_only

LOOPBACK = ipaddress.ip_network("127.0.0.0/8")
NS = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


def outside_loopback(sockets):
    return [(str(a), p) for a, p in sockets if not (a in LOOPBACK or a == ipaddress.ip_address("::1"))]


def test_localhost_becomes_the_loopback_profile():
    env = apply_ros_defaults({})
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(FASTDDS_LOOPBACK_PROFILE)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT" and loopback_only(env)
    assert apply_ros_defaults(dict(env)) == env  # a child process: unchanged
    inherited = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "FASTRTPS_DEFAULT_PROFILES_FILE": str(FASTDDS_PROFILE)}
    assert loopback_only(apply_ros_defaults(inherited))  # one of the project's profiles: translated


@pytest.mark.parametrize(
    "given",
    [
        {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"},  # another range
        {"FASTRTPS_DEFAULT_PROFILES_FILE": "/etc/my_profiles.xml"},  # the user's own profile
        {"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"},  # not Fast DDS
    ],
)
def test_other_settings_keep_their_discovery_range(given):
    env = apply_ros_defaults(dict(given))
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == given.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    assert not loopback_only(env)
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == given.get("FASTRTPS_DEFAULT_PROFILES_FILE", str(FASTDDS_PROFILE))


@pytest.mark.parametrize("element", ["f:data_writer", "f:participant/f:rtps/f:builtin/f:discovery_config"])
def test_both_profiles_set_the_same_writer_timing_and_lease(element):
    found = [ET.parse(p).getroot().find(element, NS) for p in (FASTDDS_PROFILE, FASTDDS_LOOPBACK_PROFILE)]
    assert found[0] is not None and found[1] is not None
    a, b = ([(e.tag, (e.text or "").strip(), sorted(e.attrib.items())) for e in f.iter()] for f in found)
    assert a == b


def _probe(env, seconds=1.5):
    """A node that publishes to itself, then prints its UDP sockets: whether DDS traffic flows."""
    out = subprocess.run(program("udp_probe", seconds), env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    count, sockets = out.stdout.strip().splitlines()[-1].split(" ", 1)
    return int(count), eval(sockets)


def test_plain_rmw_localhost_binds_every_interface_the_profile_only_loopback(ros_env, tmp_path):
    """The check can fail: rmw_fastrtps's own LOCALHOST (a profile of the user's switches the
    translation off) binds on 0.0.0.0; the project's default binds only on 127.0.0.1."""
    plain = ros_env()
    mine = tmp_path / "my_profile.xml"
    mine.write_bytes(FASTDDS_PROFILE.read_bytes())
    plain["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(mine)
    count, sockets = _probe(plain)
    assert count > 0
    assert [a for a, _ in sockets if a == "0.0.0.0"], sockets
    count, sockets = _probe(ros_env())
    assert count > 0, "no message through the loopback profile"
    assert sockets and not outside_loopback([(ipaddress.ip_address(a), p) for a, p in sockets]), sockets


def test_a_running_graph_binds_no_socket_outside_loopback(ros_env, tmp_path):
    env = ros_env()
    sim = start(
        [exe("tde_sim_node", "simulator"), "--ros-args", "-p", "duration_s:=30.0", "-p", "startup_settle_s:=0.2"],
        env,
        tmp_path / "sim.log",
    )
    ctl = start(
        [exe("tde_controller_node", "controller"), "--ros-args", "-p", "variant:=afntsm"], env, tmp_path / "ctl.log"
    )
    try:
        assert wait_for_text(tmp_path / "sim.log", "progress 1000/"), (tmp_path / "sim.log").read_text()
        time.sleep(0.5)
        for name, proc in (("simulator", sim), ("controller", ctl)):
            sockets = udp_sockets(proc.pid)
            assert sockets, f"{name} holds no UDP socket: not the process that runs the node?"
            assert not outside_loopback(sockets), f"{name}: {sockets}"
    finally:
        for proc in (ctl, sim):
            stop(proc)


@pytest.mark.parametrize("tool", ["tde-graph", "tde-demo"])
def test_a_domain_id_fast_dds_cannot_use_is_refused_before_anything_runs(tmp_path, tool):
    """Above 232 the nodes fail only in their logs, after a progress bar showed 100 %: the tools
    check it first and exit 2 with the reason, no process started, no bag."""
    import os

    env = {**os.environ, "ROS_DOMAIN_ID": "300"}
    r = subprocess.run(
        [str(Path(sys.executable).with_name(tool)), "--out", str(tmp_path / "out")],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "ROS_DOMAIN_ID must be an integer in 0..232" in r.stderr and "got '300'" in r.stderr
    assert not (tmp_path / "out").exists() and "%" not in r.stderr


def test_a_node_refuses_a_domain_id_out_of_range(ros_env):
    env = {**ros_env(), "ROS_DOMAIN_ID": "300"}
    r = subprocess.run([exe("tde_controller_node", "controller")], env=env, capture_output=True, text=True, timeout=60)
    assert (
        r.returncode == 2 and "ROS_DOMAIN_ID must be an integer in 0..232" in r.stderr and "Traceback" not in r.stderr
    )


def test_the_domain_pool_counts_from_its_base_and_never_hands_a_domain_out_twice(tmp_path):
    """(base + k) mod 233 for k = 1..232, the base itself never; a domain another session holds
    is passed over and taken at the next request once free; the 233rd request fails, saying how
    many domains the session used."""
    import fcntl

    from conftest import DomainPool

    pool = DomainPool(230, lock_dir=tmp_path)
    assert [pool.take(), pool.take(), pool.take()] == [231, 232, 0]  # mod 233
    with open(tmp_path / "1.lock", "w") as held:  # another session's test on domain 1
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        assert pool.take() == 2 and pool.passed_over == [1]
    assert pool.take() == 1 and pool.passed_over == []  # free again, and never used here
    pool.release(1)
    taken = [pool.take() for _ in range(232 - 5)]
    assert len(set(pool.used)) == len(pool.used) == 232 and 230 not in pool.used and taken[-1] == 229
    with pytest.raises(pytest.fail.Exception, match="the session has used 232 of the 232 domains ROS_DOMAIN_ID 230"):
        pool.take()


@pytest.mark.parametrize("which", ["first", "second"])
def test_each_test_and_each_other_call_has_a_domain_of_its_own(ros_env, which):
    """ros_env() is the test's domain however often it is called; ros_env.other() another one.
    Printed for the session that test_the_tests_count_their_domains_from_the_environments runs."""
    mine = {ros_env()["ROS_DOMAIN_ID"], ros_env()["ROS_DOMAIN_ID"]}
    other = ros_env.other()
    assert mine == {str(ros_env.domain)} and other["ROS_DOMAIN_ID"] != str(ros_env.domain)
    assert other["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    print(f"domains of the {which} test: {ros_env.domain} {other['ROS_DOMAIN_ID']}")


def test_the_tests_count_their_domains_from_the_environments(tmp_path):
    """`make test ROS_DOMAIN_ID=42`: the tests' domains are 43, 44, ...; two tests and a second
    domain of a test all distinct. A ROS_DOMAIN_ID out of range stops the session before any test."""
    import os

    here = Path(__file__)

    def session(test, domain):
        env = {**os.environ, "ROS_DOMAIN_ID": domain, "TDE_TEST_DOMAIN_LOCKS": str(tmp_path)}  # locks of its own
        return subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider", f"{here}::{test}"],
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
            cwd=here.parent.parent,
        )

    r = session("test_each_test_and_each_other_call_has_a_domain_of_its_own", "42")
    assert r.returncode == 0 and "2 passed" in r.stdout, r.stdout + r.stderr
    said = re.findall(r"domains of the (\w+) test: (\d+) (\d+)", r.stdout)
    assert said == [("first", "43", "44"), ("second", "45", "46")], r.stdout
    r = session("test_localhost_becomes_the_loopback_profile", "300")
    assert r.returncode == 4 and "ROS_DOMAIN_ID must be an integer in 0..232" in r.stdout + r.stderr, (
        r.stdout + r.stderr
    )
