"""Damaged bags give a clear error or a PARTIAL score, never a traceback, and never a score
changed unseen (issue 17, item 7)."""

import random
import subprocess
import sys

import pytest

from synthetic_bags import _string, known_error_records, write_known_bag
from tde_analysis.bag import write_bag
from tde_analysis.score import score_bag
from tde_msgs_bridge import contract as c

TOOLS = [["tde_analysis.score"], ["tde_analysis.replay", "--counterfactual", "afntsm"], ["tde_analysis.bag_repair"]]


@pytest.mark.parametrize("tool", TOOLS, ids=lambda t: t[0].split(".")[-1])
def test_a_seven_byte_file_is_a_clear_error(tmp_path, tool):
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "x.mcap").write_bytes(b"\x89MCAP0\r")
    r = subprocess.run(
        [sys.executable, "-m", tool[0], str(tmp_path / "bag"), *tool[1:]], capture_output=True, text=True, timeout=60
    )
    assert r.returncode == 2 and "is no MCAP file" in r.stderr and "Traceback" not in r.stderr, r.stderr


@pytest.mark.parametrize("text", ["[1, 2]", "5", "null", '"finished"', "[" * 100_000 + "]" * 100_000, "{"])
def test_odd_json_on_the_status_and_config_topics_is_skipped(tmp_path, text):
    from synthetic_bags import T

    recs, _ = known_error_records(duration=1.0, sim_status=None)
    String = T["std_msgs/msg/String"]
    recs += [
        (c.SIM_STATUS, "std_msgs/msg/String", 5, String(data=text)),
        (c.CONTROLLER_CONFIG, "std_msgs/msg/String", 6, String(data=text)),
    ]
    write_bag(tmp_path / "odd", recs)
    s = score_bag(tmp_path / "odd", window=(0.0, 1.0))
    assert s["samples_total"] == 1001
    assert s["partial"] and s["partial_reasons"] == [
        "no final simulator status (run not finished when recording stopped)"
    ]


@pytest.mark.parametrize(
    "config, message",
    [
        ({"variant": ["x"], "case": {"a": 1}, "params": 5}, None),  # odd values: no names
        ({"joints": 5}, "has joints 5: not the planar2 arm's 2 joint names"),
        ({"time_origin_ns": 1e999}, "has time_origin_ns inf: not a stamp"),  # JSON's 1e999 is inf
        ({"time_origin_ns": "noon"}, "has time_origin_ns 'noon': not a stamp"),
    ],
)
def test_odd_values_in_the_recorded_config_give_a_clear_error(tmp_path, config, message):
    recs, _ = known_error_records(duration=0.5, sim_status=None, config_extra=config, stamped_commands=True)
    write_bag(tmp_path / "odd", recs)
    if message is None:
        s = score_bag(tmp_path / "odd", window=(0.0, 0.5))
        assert s["variant"] is None and s["case"] is None and s["params"] is None and s["label"] == "odd"
    else:
        with pytest.raises(ValueError, match=message.replace("(", r"\(")):
            score_bag(tmp_path / "odd", window=(0.0, 0.5))


@pytest.mark.parametrize(
    "config", [{"joints": 5}, {"joints": ["a"]}, {"sync": 3}, {"effort_limit": "high"}, {"trajectory_radius": [1]}]
)
def test_counterfactual_replay_of_an_odd_config_is_a_clear_error(tmp_path, config, capsys):
    from tde_analysis.replay import main

    recs, _ = known_error_records(duration=0.2, sim_status=None, config_extra=config, stamped_commands=True)
    write_bag(tmp_path / "odd", recs)
    assert main([str(tmp_path / "odd"), "--counterfactual", "task_ntsm"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tde-replay: ") and "Traceback" not in err, err


def test_a_contract_topic_of_another_type_is_a_clear_error(tmp_path, capsys):
    from tde_analysis.score import main

    recs, _ = known_error_records(duration=0.2, sim_status=None)
    recs = [r for r in recs if r[0] != c.REFERENCE] + [(c.REFERENCE, "std_msgs/msg/String", 1, _string({"x": 1}))]
    write_bag(tmp_path / "typed", recs)
    assert main([str(tmp_path / "typed")]) == 2
    err = capsys.readouterr().err
    assert "/tde/reference has type std_msgs/msg/String in the bag, but geometry_msgs/msg/PoseStamped" in err, err


def test_a_damaged_chunk_is_skipped_and_reported_the_rest_scored(tmp_path):
    """A flip inside one chunk's records: that chunk fails its CRC and is skipped, with how many
    messages it held and when; the other chunks are scored, PARTIAL."""
    from mcap.reader import make_reader

    write_known_bag(tmp_path / "good", duration=6.0)
    mcap = next((tmp_path / "good").glob("*.mcap"))
    with open(mcap, "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert len(chunks) >= 3
    middle = chunks[1]
    data = bytearray(mcap.read_bytes())
    data[middle.chunk_start_offset + middle.chunk_length // 2] ^= 0x10
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / mcap.name).write_bytes(bytes(data))
    s = score_bag(tmp_path / "bad", window=(0.0, 6.0))
    reason = s["partial_reasons"][0]
    assert s["partial"] and reason.startswith("damaged: 1 chunk(s) failed their CRC and were skipped ("), reason
    assert "messages (/ee_pose " in reason and f"logged {middle.message_start_time / 1e9:.3f} to" in reason, reason
    assert 0 < s["samples_total"] < 6001


def test_every_bit_flip_is_detected_or_provably_harmless(tmp_path):
    """120 random single-bit flips in a complete bag, one at a time: each gives a clear error, or a
    PARTIAL score that says what was lost, or exactly the score of the bag before the flip (the
    flip was somewhere no decoded value comes from: an index, padding). Never a crash, never a
    changed score unseen. The chunks carry their CRCs (tde_msgs_bridge.bag_writer). A 2 s bag has
    every kind of record a longer one has: two chunks (a full 1 MB one and a short one), their
    message indexes and the summary; each flip costs a score of the whole file."""
    import numpy as np
    from mcap.reader import make_reader

    write_known_bag(tmp_path / "good", duration=2.0)
    good = score_bag(tmp_path / "good")
    mcap = next((tmp_path / "good").glob("*.mcap"))
    with open(mcap, "rb") as f:
        assert len(make_reader(f).get_summary().chunk_indexes) == 2
    data = mcap.read_bytes()
    rng = random.Random(7)
    outcomes = {"harmless": 0, "partial": 0, "error": 0}
    for i in range(120):
        bad = bytearray(data)
        k = rng.randrange(len(bad))
        bad[k] ^= 1 << rng.randrange(8)
        folder = tmp_path / f"flip{i}"
        folder.mkdir()
        (folder / mcap.name).write_bytes(bytes(bad))
        (folder / "metadata.yaml").write_bytes((tmp_path / "good" / "metadata.yaml").read_bytes())
        try:
            s = score_bag(folder)
        except ValueError as exc:
            assert str(exc), k
            outcomes["error"] += 1
            continue
        if s["partial"]:
            assert s["partial_reasons"], k
            outcomes["partial"] += 1
            continue
        run, ref = s["_run"], good["_run"]
        same = (
            s["metrics"] == good["metrics"]
            and np.array_equal(run.t, ref.t)
            and np.array_equal(run.x, ref.x)
            and np.array_equal(run.x_d, ref.x_d)
            and np.array_equal(run.tau, ref.tau, equal_nan=True)
        )
        assert same, f"a flip of byte {k} changed the score unseen"
        outcomes["harmless"] += 1
    print(outcomes)
    assert sum(outcomes.values()) == 120


def test_byte_flips_do_not_crash_replay_or_repair(tmp_path):
    """tde-replay --counterfactual and tde-bag-repair on 30 flipped copies of a bag: each works
    (on what could be read) or says what is wrong; before, SerdeError tracebacks in most."""
    from tde_analysis.bag_repair import RepairError, repair
    from tde_analysis.replay import counterfactual

    write_known_bag(tmp_path / "good", duration=1.0, stamped_commands=True)
    mcap = next((tmp_path / "good").glob("*.mcap"))
    data = mcap.read_bytes()
    rng = random.Random(11)
    for i in range(30):
        bad = bytearray(data)
        bad[rng.randrange(len(bad))] ^= 1 << rng.randrange(8)
        folder = tmp_path / f"flip{i}"
        folder.mkdir()
        (folder / mcap.name).write_bytes(bytes(bad))
        for tool in (lambda f=folder: counterfactual(f, "task_ntsm", {}), lambda f=folder: repair(f)):
            try:
                tool()
            except (ValueError, RepairError) as exc:
                assert str(exc)


def _killed_mid_run(path, writer):
    """The bag a recorder leaves when killed (SIGKILL) after 10 s of a 20 s run: its chunks so far,
    flushed, then nothing (no summary, no metadata.yaml)."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    recs, _ = known_error_records(duration=20.0, stamped_commands=True)
    writer.open()
    conns = {}
    for topic, msgtype, t_ns, msg in recs:
        if t_ns > 10_000_000_000:
            break
        if topic not in conns:
            conns[topic] = writer.add_connection(topic, msgtype, typestore=store)
        writer.write(conns[topic], int(t_ns), bytes(store.serialize_cdr(msg, msgtype)))
    writer.storage.bio.flush()
    mcap = next(path.glob("*.mcap"))
    cut = path.parent / f"{path.name}_killed"
    cut.mkdir()
    (cut / mcap.name).write_bytes(mcap.read_bytes())
    writer.close()
    return cut, cut / mcap.name


def _chunks(mcap) -> list:
    """The complete chunk records of an MCAP file, up to where it is cut."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    chunks = []
    with open(mcap, "rb") as f:
        try:
            for r in StreamReader(f, emit_chunks=True).records:
                if isinstance(r, Chunk):
                    chunks.append(r)
        except Exception:  # the cut end
            pass
    return chunks


def test_a_killed_recorders_chunks_carry_their_crcs_and_a_flip_in_them_is_seen(tmp_path):
    """bag_writer writes each chunk's CRC as the chunk is written (before: once the bag was
    closed, so a killed recorder's chunks kept 0 and a flipped bit in them went unseen)."""

    from tde_msgs_bridge.bag_writer import bag_writer

    cut, mcap = _killed_mid_run(tmp_path / "bag", bag_writer(tmp_path / "bag"))
    chunks = _chunks(mcap)
    assert len(chunks) >= 3 and all(ch.uncompressed_crc != 0 for ch in chunks)
    clean = score_bag(cut, window=(0.0, 9.0))
    assert clean["partial"] and not any("no CRC" in r for r in clean["partial_reasons"]), clean["partial_reasons"]
    data = bytearray(mcap.read_bytes())
    data[len(data) // 3] ^= 0x10  # inside a chunk's records
    mcap.write_bytes(bytes(data))
    s = score_bag(cut, window=(0.0, 9.0))
    assert any(r.startswith("damaged: 1 chunk(s) failed their CRC") for r in s["partial_reasons"]), s["partial_reasons"]


class _Killed(Exception):
    """The recorder's death, at a chosen write."""


class _DiesAfterChunkRecord:
    """A file that takes writes until the first chunk record is complete (opcode, length, its
    data: rosbags writes a record in three writes), then dies at the next write: a recorder
    killed in the middle of closing a chunk, after the chunk and before its message indexes."""

    def __init__(self, f):
        self.f, self.writes_left = f, None

    def write(self, data):
        if self.writes_left == 0:
            self.f.flush()
            raise _Killed
        if self.writes_left is not None:
            self.writes_left -= 1
        elif bytes(data[:1]) == b"\x06" and len(data) == 1:
            self.writes_left = 2
        return self.f.write(data)

    def __getattr__(self, name):
        return getattr(self.f, name)


def test_a_recorder_killed_while_closing_a_chunk_leaves_it_checked(tmp_path):
    """The chunk record goes out with its CRC. Before, the CRC was patched in after rosbags had
    written the chunk and its message indexes, so a kill in between left a complete chunk with
    no CRC (seen once in test_faults' SIGKILL of the recorder)."""
    from rosbags.typesys import Stores, get_typestore

    from tde_msgs_bridge.bag_writer import bag_writer

    store = get_typestore(Stores.ROS2_JAZZY)
    recs, _ = known_error_records(duration=5.0, stamped_commands=True)
    writer = bag_writer(tmp_path / "bag")
    writer.open()
    writer.storage.bio = _DiesAfterChunkRecord(writer.storage.bio)
    conns = {}
    with pytest.raises(_Killed):
        for topic, msgtype, t_ns, msg in recs:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=store)
            writer.write(conns[topic], int(t_ns), bytes(store.serialize_cdr(msg, msgtype)))
    chunks = _chunks(next((tmp_path / "bag").glob("*.mcap")))
    assert len(chunks) == 1 and chunks[0].uncompressed_crc != 0, chunks


def test_a_cut_bag_without_crcs_says_it_cannot_be_checked(tmp_path):
    from rosbags.rosbag2 import StoragePlugin, Writer

    cut, _ = _killed_mid_run(tmp_path / "bag", Writer(tmp_path / "bag", version=9, storage_plugin=StoragePlugin.MCAP))
    s = score_bag(cut, window=(0.0, 9.0))
    assert any("chunk(s) carry no CRC" in r and "cannot be detected" in r for r in s["partial_reasons"]), s
