"""The recorder executable against a publisher in another process; bag.py on good and bad paths."""

import signal
import subprocess
import time

import pytest
import yaml

from ros_helpers import program
from tde_analysis.bag import bag_info, read_bag
from tde_msgs_bridge import contract

RECORDER = ("ros2_ws", "install", "tde_msgs_bridge", "lib", "tde_msgs_bridge", "recorder")
N = 2000


def _start(repo_root, env, tmp_path, *params):
    cmd = [str(repo_root.joinpath(*RECORDER)), "--ros-args"]
    for p in params:
        cmd += ["-p", p]
    return subprocess.Popen(cmd, env=env, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _beside(rec, env, name, *args) -> str:
    """Run tests/programs/<name>.py beside the recorder `rec` until both end: the recorder's stderr."""
    pub = subprocess.Popen(program(name, *args), env=env)
    try:
        _, rec_err = rec.communicate(timeout=30)
        pub.wait(30)
    finally:
        rec.kill(), pub.kill()
    return rec_err


def _publisher(env, n, *flags):
    return subprocess.Popen(
        program("contract_publisher", n, *flags),
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _bag_line(stdout):
    lines = [ln for ln in stdout.splitlines() if ln.startswith("bag: ")]
    assert len(lines) == 1, stdout
    return lines[0][len("bag: ") :]


def _check_content(msgs, n_expected=None):
    js, cmd = msgs[contract.JOINT_STATES], msgs[contract.COMMANDS]
    if n_expected is not None:
        assert len(js) == len(cmd) == n_expected
    for k, (_, m) in enumerate(js):
        assert list(m.position) == [k, -k] and list(m.name) == list(contract.JOINT_NAMES)
        assert (m.header.stamp.sec, m.header.stamp.nanosec) == contract.stamp_of_step(k, 1_000_000)
    for k, (_, m) in enumerate(cmd):
        assert list(m.data) == [k, k + 0.25]
    for series in (js, cmd):
        times = [t for t, _ in series]
        assert times == sorted(times)


def test_records_everything_and_stops_on_sim_finished(repo_root, ros_env, tmp_path):
    env = ros_env()
    out = tmp_path / "run1"
    t0 = time.monotonic()
    rec = _start(repo_root, env, tmp_path, f"out:={out}")
    pub = _publisher(env, N, "status")
    try:
        rec_out, rec_err = rec.communicate(timeout=30)
        pub_out, pub_err = pub.communicate(timeout=10)
    finally:
        rec.kill(), pub.kill()
    elapsed = time.monotonic() - t0
    assert rec.returncode == 0, rec_err
    assert pub.returncode == 0, pub_err
    assert _bag_line(rec_out) == str(out)
    print(f"recorder run {elapsed:.1f} s; publisher {pub_out.split()[-2:]}")

    meta = yaml.safe_load((out / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert len(list(out.glob("*.mcap"))) == 1
    for entry in meta["topics_with_message_count"]:
        qos = entry["topic_metadata"]["offered_qos_profiles"]
        assert qos, entry
        name = entry["topic_metadata"]["name"]
        assert qos[0]["reliability"] == "reliable"
        # as the publishers offer (contract.data_qos); a topic never published is listed, volatile
        published = name in contract.LATCHED_TOPICS or name in (contract.JOINT_STATES, contract.COMMANDS)
        assert qos[0]["durability"] == ("transient_local" if published else "volatile"), name
        assert published or entry["message_count"] == 0, entry

    from mcap.reader import make_reader
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader, breakup_chunk

    with open(next(out.glob("*.mcap")), "rb") as f:  # chunks zstd-compressed (compression, default)
        assert {ci.compression for ci in make_reader(f).get_summary().chunk_indexes} == {"zstd"}
    with open(next(out.glob("*.mcap")), "rb") as f:  # each with its CRC, which holds
        chunks = [r for r in StreamReader(f, emit_chunks=True).records if isinstance(r, Chunk)]
    assert chunks and all(ch.uncompressed_crc != 0 for ch in chunks)
    assert all(breakup_chunk(ch, validate_crc=True) for ch in chunks)
    assert meta["compression_mode"] == "" and meta["compression_format"] == ""  # storage-level, as rosbag2 says
    msgs = read_bag(out)
    _check_content(msgs, N)
    assert len(msgs[contract.SIM_STATUS]) == 1
    assert '"finished"' in msgs[contract.SIM_STATUS][0][1].data
    info = bag_info(out)
    assert info["topics"][contract.JOINT_STATES] == {"type": "sensor_msgs/msg/JointState", "count": N}
    assert info["topics"][contract.COMMANDS]["count"] == N
    assert info["topics"][contract.CLOCK]["count"] == 0


def test_a_recorder_that_matches_after_the_first_messages_still_records_them(repo_root, ros_env, tmp_path):
    """DDS discovery is not symmetric: a writer may send to a reader that has not matched it yet,
    which drops what comes (a lock-step bag of two graphs at once missed 108 references).
    The data topics are transient local, so a reader that matches late gets them from the first;
    here the recorder starts after the first messages were published (before: none of them)."""
    env = ros_env()
    out = tmp_path / "late"
    pub = _publisher(env, 1000, "status", "early")
    try:
        assert pub.stdout.readline().strip() == "early"
        rec = _start(repo_root, env, tmp_path, f"out:={out}", "drain_timeout_s:=3.0")
        try:
            rec_out, rec_err = rec.communicate(timeout=30)
            pub.communicate(timeout=10)
        finally:
            rec.kill()
    finally:
        pub.kill()
    assert rec.returncode == 0, rec_err
    assert "drain timeout" not in rec_err, rec_err
    _check_content(read_bag(out), 1000)  # every message, from index 0, in order


def test_a_recorder_stalled_for_2_s_loses_nothing(repo_root, ros_env, tmp_path):
    """A recorder starved of CPU stops reading; what its writers keep for it is what it gets
    once it reads again. With a writer history of 1000 a stall of over 1 s at 1 kHz lost a
    contiguous run of messages (two lock-step graphs at once on 2 cores lost 17 steps from every
    topic); the writers keep contract.DATA_HISTORY (10 s at 1 kHz). The recorder is stopped
    (SIGSTOP) for 2 s while 4000 messages a topic go out at 1 kHz."""
    env = ros_env()
    out = tmp_path / "stalled"
    rec = _start(repo_root, env, tmp_path, f"out:={out}", "drain_timeout_s:=5.0")
    pub = _publisher(env, 4000, "status")
    try:
        assert pub.stdout.readline().strip() == "publishing"
        time.sleep(0.5)
        rec.send_signal(signal.SIGSTOP)
        time.sleep(2.0)
        rec.send_signal(signal.SIGCONT)
        rec_out, rec_err = rec.communicate(timeout=60)
        pub.communicate(timeout=30)
    finally:
        rec.send_signal(signal.SIGCONT)
        rec.kill()
        pub.kill()
    assert rec.returncode == 0, rec_err
    assert "drain timeout" not in rec_err, rec_err
    _check_content(read_bag(out), 4000)  # every message, in order


def test_a_drain_that_times_out_closes_the_bag_and_exits_1(repo_root, ros_env, tmp_path):
    """A final status that counts messages the bag never got (lost on the way, or sent before the
    recorder listened): after drain_timeout_s the recorder closes the bag with what it has, names
    the short topics, reports the fault and exits 1, so that whoever ran it (tde-graph, a test,
    CI) learns the bag is incomplete. Here the status counts 5 commands more than were sent."""
    env = ros_env()
    out = tmp_path / "short"
    rec = _start(repo_root, env, tmp_path, f"out:={out}", "drain_timeout_s:=1.0")
    pub = _publisher(env, 500, "status", "overcount")
    try:
        rec_out, rec_err = rec.communicate(timeout=30)
        pub.communicate(timeout=10)
    finally:
        rec.kill(), pub.kill()
    assert rec.returncode == 1, rec_err
    (error,) = [ln for ln in rec_err.splitlines() if "[ERROR]" in ln]
    assert "drain timeout (1 s): the bag lacks messages the run published" in error, error
    assert error.endswith(
        f"short topics (received, published): {contract.COMMANDS} (500, 505); closing the bag with what it has"
    ), error
    assert _bag_line(rec_out) == str(out)
    _check_content(read_bag(out), 500)  # what came is all there, the bag closed


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_while_recording_still_closes_the_bag(repo_root, ros_env, tmp_path, sig):
    env = ros_env()
    out = tmp_path / "interrupted"
    rec = _start(repo_root, env, tmp_path, f"out:={out}", f'topics:=["{contract.JOINT_STATES}", "{contract.COMMANDS}"]')
    pub = _publisher(env, 3000)
    try:
        assert pub.stdout.readline().strip() == "publishing"
        time.sleep(0.8)
        rec.send_signal(sig)
        rec_out, rec_err = rec.communicate(timeout=15)
    finally:
        rec.kill(), pub.kill()
    assert rec.returncode == 0, rec_err
    assert _bag_line(rec_out) == str(out)
    assert (out / "metadata.yaml").is_file(), rec_err
    msgs = read_bag(out)
    assert set(msgs) == {contract.JOINT_STATES, contract.COMMANDS}
    assert 0 < len(msgs[contract.JOINT_STATES]) < 3000
    _check_content(msgs)  # no gaps from index 0 up to the interruption
    assert bag_info(out)["topics"][contract.JOINT_STATES]["count"] == len(msgs[contract.JOINT_STATES])


def test_existing_out_is_refused(repo_root, ros_env, tmp_path):
    out = tmp_path / "taken"
    out.mkdir()
    rec = _start(repo_root, ros_env(), tmp_path, f"out:={out}")
    rec_out, rec_err = rec.communicate(timeout=20)
    assert rec.returncode != 0
    assert f"{out} exists already" in rec_err
    assert "bag:" not in rec_out
    assert list(out.iterdir()) == []


def test_any_topic_is_recorded_with_its_type_from_the_graph_and_duration_s_stops(repo_root, ros_env, tmp_path):
    """A real arm: topics outside the contract, typed from the graph (a best-effort one too), no
    simulator status: duration_s ends the recording (before: 'unknown topic(s)', exit 1)."""
    env = ros_env()
    out = tmp_path / "arm"
    rec = _start(
        repo_root,
        env,
        tmp_path,
        f"out:={out}",
        "duration_s:=2.5",
        'topics:=["/arm/joint_states", "/arm/motor_temperature", "/joint_states"]',
    )
    rec_err = _beside(rec, env, "other_topics")
    assert rec.returncode == 0, rec_err
    assert "duration_s = 2.5 s reached" in rec_err
    info = bag_info(out)["topics"]
    assert info["/arm/joint_states"]["type"] == "sensor_msgs/msg/JointState"
    assert info["/arm/motor_temperature"]["type"] == "sensor_msgs/msg/Temperature"
    assert info["/arm/joint_states"]["count"] > 100 and info["/arm/motor_temperature"]["count"] > 100, info
    msgs = read_bag(out)
    assert list(msgs["/arm/joint_states"][0][1].name) == ["shoulder", "elbow"]
    assert msgs["/arm/motor_temperature"][0][1].temperature == 41.5


def test_markers_that_cannot_be_drawn_are_said_in_the_log(repo_root, ros_env, tmp_path):
    """Found by review: an ee_frame the URDF lacks left the markers out with exit 0 and nothing
    in the log but /tde/markers=0 (the reason went only to /diagnostics)."""
    env = ros_env()
    rec = _start(
        repo_root, env, tmp_path, f"out:={tmp_path / 'bag'}", "duration_s:=3.0", "markers.ee_frame:=no_such_link"
    )
    rec_err = _beside(rec, env, "robot_description", "planar3")
    assert rec.returncode == 0, rec_err
    assert "markers: cannot draw the robot_description" in rec_err and "no_such_link" in rec_err, rec_err


@pytest.mark.parametrize(
    "param, message",
    [
        ('topics:=["/joint_states", "/joint_states"]', "topic(s) ['/joint_states'] given more than once"),
        ("drain_timeout_s:=-1.0", "drain_timeout_s must be >= 0 s, got -1.0"),
        ("drain_timeout_s:=.nan", "drain_timeout_s must be >= 0 s, got nan"),
        ('topics:=["joint states"]', "topic(s) ['joint states'] are not valid topic names"),
        (
            'topics:=["/joint_states", "joint_states"]',
            "topic(s) ['/joint_states', 'joint_states'] given more than once",
        ),
        ("duration_s:=-1.0", "duration_s must be in [0, 1e6] s (0: no limit), got -1.0"),
    ],
)
def test_bad_recorder_parameters_are_refused_before_a_bag_exists(repo_root, ros_env, tmp_path, param, message):
    rec = _start(repo_root, ros_env(), tmp_path, f"out:={tmp_path / 'x'}", param)
    _, rec_err = rec.communicate(timeout=20)
    assert rec.returncode != 0 and message in rec_err, rec_err
    assert not (tmp_path / "x").exists()


def test_read_bag_on_non_bag_folder(tmp_path):
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(ValueError, match="no metadata.yaml and no .mcap") as err:
        read_bag(tmp_path)
    assert str(tmp_path) in str(err.value)
    with pytest.raises(ValueError, match="does not exist"):
        bag_info(tmp_path / "missing")


def test_a_final_status_not_from_the_runs_simulator_is_ignored(repo_root, ros_env, tmp_path):
    """A spoofed final status (no counts; another run id) half-way neither ends the recording nor
    makes the bag score as complete; the simulator's own final status still ends it."""
    env = ros_env()
    out = tmp_path / "spoofed"
    rec = _start(repo_root, env, tmp_path, f"out:={out}")
    pub = _publisher(env, N, "status", "spoof")
    try:
        rec_out, rec_err = rec.communicate(timeout=30)
        pub.communicate(timeout=10)
    finally:
        rec.kill(), pub.kill()
    assert rec.returncode == 0, rec_err
    assert rec_err.count("ignored a final /sim/status") == 2, rec_err
    msgs = read_bag(out)
    _check_content(msgs, N)  # nothing lost after the spoof
    assert len(msgs[contract.SIM_STATUS]) == 4


@pytest.fixture
def small_disk(tmpfs_disk):
    """A 64 MB tmpfs (root only), unmounted after the test."""
    return tmpfs_disk("64m")


def _fill(disk, leave_bytes):
    """Fill the disk up to `leave_bytes` free (the recorder writes meanwhile: a full disk ends it)."""
    import shutil

    left = shutil.disk_usage(disk).free - leave_bytes
    with open(disk / "filler", "wb") as f:
        while left > 0:
            try:
                f.write(bytes(min(left, 1 << 20)))
                f.flush()
            except OSError:  # full (the recorder wrote meanwhile)
                return
            left -= 1 << 20


@pytest.mark.parametrize(
    "min_free_mb, leave_bytes, reason",
    [
        (20.0, 10_000_000, "MB free on the disk of"),  # the 1 Hz check sees the disk filling
        (0.0, 0, "cannot write to"),  # no check: the write itself fails (ENOSPC)
    ],
)
def test_a_full_disk_ends_the_recording_with_a_closed_bag_and_exit_1(
    repo_root, ros_env, tmp_path, small_disk, min_free_mb, leave_bytes, reason
):
    """Before: a chained ENOSPC traceback and no metadata.yaml."""
    env = ros_env()
    out = small_disk / "bag"
    rec = _start(
        repo_root,
        env,
        tmp_path,
        f"out:={out}",
        f"min_free_mb:={min_free_mb}",
        'topics:=["/effort_controller/commands"]',
    )
    bulk = subprocess.Popen(program("bulk_commands"), env=env)
    try:
        time.sleep(3.0)  # recording: some chunks written
        _fill(small_disk, leave_bytes)
        _, rec_err = rec.communicate(timeout=30)
    finally:
        rec.kill(), bulk.kill()
    assert rec.returncode == 1, rec_err
    assert reason in rec_err and "closing the bag with what it has" in rec_err and "Traceback" not in rec_err, rec_err
    (small_disk / "filler").unlink()  # room for reading
    assert (out / "metadata.yaml").is_file(), rec_err
    info = bag_info(out)
    assert info["topics"][contract.COMMANDS]["count"] > 10, info
