"""Read bags written by the recorder (rosbag2 directory, MCAP storage). rosbags only, no rclpy.

Messages come back as rosbags dataclasses (``msg.header.stamp.sec``, ``msg.name``, ``msg.position``,
``msg.data``), not rclpy message objects.
"""

from __future__ import annotations

import contextlib
import functools
import gc
import os
import pickle
import struct
from pathlib import Path


def _source(path) -> Path:
    """The path rosbags should open: the bag directory (with metadata.yaml) or its single .mcap.

    Raises ValueError when ``path`` holds no bag."""
    path = Path(path)
    if path.is_file() and path.suffix == ".mcap":
        return path
    if not path.is_dir():
        raise ValueError(
            f"{path} is no bag: it is neither a bag directory nor an .mcap file"
            + ("" if path.exists() else " (it does not exist)")
        )
    if (path / "metadata.yaml").is_file():
        return path
    mcaps = sorted(path.glob("*.mcap"))
    if len(mcaps) == 1:  # metadata.yaml lost (e.g. recorder killed): read the storage file itself
        return mcaps[0]
    if not mcaps:
        raise ValueError(f"{path} is no bag: it has no metadata.yaml and no .mcap file")
    raise ValueError(f"{path} has no metadata.yaml and {len(mcaps)} .mcap files; open one of them")


@contextlib.contextmanager
def _reader(path):
    """(open rosbags reader, typestore to decode with): for a bag directory the rosbag2 Reader and a
    store of the bag's own message definitions (`bag_typestore`); for a lone .mcap, AnyReader."""
    src = _source(path)
    if src.is_dir():
        from rosbags.rosbag2 import Reader

        with Reader(src) as reader:
            yield reader, bag_typestore(reader.connections)
    else:
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore

        with AnyReader([src], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
            yield reader, reader.typestore


def bag_typestore(connections):
    """A rosbags typestore of the message definitions a rosbag2 bag holds (MCAP stores one per
    topic), parsed by rosbags; rosbags' Jazzy store when one is missing or not in .msg form. Parsing
    the few of our bags takes ~0.03 s, importing the Jazzy store (and the chain of older stores it
    builds on) ~0.1 s."""
    from rosbags.interfaces import MessageDefinitionFormat

    if connections and all(c.msgdef.format == MessageDefinitionFormat.MSG for c in connections):
        return _store_of(tuple(sorted({(c.msgtype, c.msgdef.data) for c in connections})))
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


@functools.lru_cache(maxsize=8)
def _store_of(definitions):
    """The typestore of ((msgtype, .msg text), ...); cached, so the decoding processes forked for one
    bag inherit it."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    types = {}
    for msgtype, text in definitions:
        types.update(get_types_from_msg(text, msgtype))
    store = get_typestore(Stores.EMPTY)
    store.register(types)
    return store


def read_bag(path, topics=None) -> dict[str, list[tuple[int, object]]]:
    """topic -> [(log_time_ns, message), ...] in log-time order; only ``topics`` if given.

    A bag cut short (recorder killed: no metadata.yaml, no MCAP summary) is read as far as its
    last complete chunk; `open_bag` says whether that happened."""
    return open_bag(path, topics).messages


class BagContents:
    def __init__(self, messages, partial: bool, reason: str = "", raw=None, types=None, counts=None):
        self.messages = messages  # topic -> [(log_time_ns, message)]
        self.counts = counts if counts is not None else {t: len(v) for t, v in messages.items()}
        # ^ topic -> messages in the bag, read or not (a cut-short bag: what was recovered)
        self.partial = partial  # True: the file was cut short, read up to its last whole chunk
        self.reason = reason
        self.raw = raw  # topic -> [(log_time_ns, cdr bytes)] when asked for
        self.types = types or {}  # topic -> msgtype


def open_bag(path, topics=None, raw: bool = False, convert=None, workers: int = 1) -> BagContents:
    """The messages of ``topics`` (an iterable of names, a callable from the set of the bag's topics
    to the wanted ones, or None for all), decoded with the Jazzy typestore.

    ``convert``, {topic: function(message) -> value}, keeps that value instead of the message (a
    few numbers, say; a topic not in it keeps its messages). With it, ``workers`` > 1 processes
    (forked, so they start at once) decode equal slices of the bag's time span at the same time:
    values cross back cheaply where decoded messages, slow to pickle, would not. The result is the
    same as with one; a cut-short bag is read by one."""
    src = _source(path)
    try:
        with gc_paused():
            return _read_indexed(src, topics, raw, convert or {}, workers)
    except BagTypeError as exc:
        raise ValueError(f"{path}: {exc}") from None
    except Exception as exc:  # rosbags: "File end magic is invalid" and kin for a cut-short file
        mcap = src if src.is_file() else next(iter(sorted(Path(src).glob("*.mcap"))), None)
        if mcap is None:
            raise ValueError(f"{path}: cannot read the bag ({exc})") from exc
        with gc_paused():
            return _read_stream(mcap, topics, raw, f"{exc}", convert or {})


@contextlib.contextmanager
def gc_paused():
    """Decoding builds ~10^5 small objects and no cycles; with the cyclic GC on, its repeated scans
    of the growing heap take most of the read time (docs/performance.md). Hold it over the use of
    the messages too, and drop them before it ends: a full collection with them alive costs as
    much again. Refcounting still frees everything."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def bag_namespace_of(topics) -> str:
    """The namespace of the graph a bag recorded (contract.bag_namespace); BagTypeError for a bag
    of graphs in several namespaces."""
    from tde_msgs_bridge import contract

    try:
        return contract.bag_namespace(topics)
    except ValueError as exc:
        raise BagTypeError(str(exc)) from None


def _named(topic: str, namespace: str) -> str:
    """A bag's topic by its contract name: a graph recorded in a namespace reads as one in the root."""
    from tde_msgs_bridge.contract import without_namespace

    return without_namespace(topic, namespace)


def _read_indexed(src, topics, raw, convert, workers) -> BagContents:
    with _reader(src) as (reader, store):
        ns = bag_namespace_of([c.topic for c in reader.connections])
        counts: dict = {}
        for c in reader.connections:
            counts[_named(c.topic, ns)] = counts.get(_named(c.topic, ns), 0) + c.msgcount
        wanted = _wanted(topics, {t for t, n in counts.items() if n})  # by what the bag holds
        conns = [c for c in reader.connections if wanted is None or _named(c.topic, ns) in wanted]
        types = {_named(c.topic, ns): c.msgtype for c in conns}
        _check_types(types, convert)
        if workers > 1 and not raw and Path(src).is_dir() and reader.message_count:
            span = (reader.start_time, reader.end_time + 1)
        else:
            out, raws = _decode(reader, store, conns, convert, raw, ns)
            span = None
    if span is not None:
        out, raws = _decode_in_parallel(src, set(types), convert, span, workers, ns), {}
    partial = Path(src).is_file()  # a lone .mcap: metadata.yaml is missing
    return BagContents(out, partial, "metadata.yaml missing" if partial else "", raws if raw else None, types, counts)


def _decode(reader, store, conns, convert, raw, ns="", start=None, stop=None):
    """({topic: [(log_time_ns, message or converted value)]}, {topic: [(log_time_ns, cdr bytes)]}),
    topics by their contract names (the graph's namespace `ns` taken off)."""
    name = {c.id: _named(c.topic, ns) for c in conns}
    out: dict = {n: [] for n in name.values()}
    raws: dict = {}
    deserialize = store.deserialize_cdr
    for conn, t_ns, data in reader.messages(connections=conns, start=start, stop=stop):
        msg = deserialize(data, conn.msgtype)
        topic = name[conn.id]
        fn = convert.get(topic)
        out[topic].append((t_ns, msg if fn is None else fn(msg)))
        if raw:
            raws.setdefault(topic, []).append((t_ns, bytes(data)))
    return out, raws


def _decode_slice(src, topics, convert, start, stop, ns="") -> dict:
    """One time slice [start, stop) of a bag directory, with a reader of its own."""
    with _reader(src) as (reader, store):
        conns = [c for c in reader.connections if _named(c.topic, ns) in topics]
        return _decode(reader, store, conns, convert, False, ns, start, stop)[0]


def _decode_in_parallel(src, topics, convert, span, workers, ns="") -> dict:
    """Slice 0 here, the others in forked children that send back their pickled values; the slices
    joined in time order. A child that fails (or cannot be forked) has its slice decoded here."""
    start, stop = span
    cuts = [start + (stop - start) * i // workers for i in range(workers + 1)]
    pending = {}  # slice -> (pid, read end of its pipe), until read and reaped
    try:
        for i in range(1, workers):
            rfd, wfd = os.pipe()
            try:
                pid = os.fork()
            except OSError:  # no process to spare: this slice is decoded here
                os.close(rfd)
                os.close(wfd)
                continue
            if pid == 0:  # the child: decode, send, and leave without returning into the caller
                code = 1
                try:
                    os.close(rfd)
                    with os.fdopen(wfd, "wb") as pipe:
                        pickle.dump(_decode_slice(src, topics, convert, cuts[i], cuts[i + 1], ns), pipe, protocol=5)
                    code = 0
                finally:
                    os._exit(code)
            os.close(wfd)
            pending[i] = (pid, rfd)
        parts = {0: _decode_slice(src, topics, convert, cuts[0], cuts[1], ns)}
        for i in range(1, workers):
            data = b""
            if i in pending:
                pid, rfd = pending[i]
                with os.fdopen(rfd, "rb") as pipe:
                    data = pipe.read()
                status = os.waitpid(pid, 0)[1]
                del pending[i]
                data = data if status == 0 else b""
            parts[i] = pickle.loads(data) if data else _decode_slice(src, topics, convert, cuts[i], cuts[i + 1], ns)
    finally:  # after an error here: no child left blocked on its pipe, none left unreaped
        for pid, rfd in pending.values():
            os.close(rfd)
            os.waitpid(pid, 0)
    return {t: [e for i in range(workers) for e in parts[i].get(t, [])] for t in topics}


def _check_types(types: dict, convert: dict) -> None:
    """A topic read as a contract topic (`convert` has it) must have the contract's type: a bag with
    /tde/reference as a String, say, is refused with what it holds instead of failing mid-decode."""
    from tde_msgs_bridge import contract

    for topic, msgtype in types.items():
        expected = contract.TOPIC_TYPES.get(topic)
        if topic in convert and expected is not None and msgtype != expected:
            raise BagTypeError(
                f"{topic} has type {msgtype} in the bag, but {expected} is what it carries (contract.TOPIC_TYPES)"
            )


class BagTypeError(ValueError):
    """A topic of the bag does not have the contract's type."""


def _wanted(topics, available):
    """The topics to decode: `topics` itself, or its answer for the topics that hold messages."""
    if topics is None:
        return None
    return set(topics(set(available))) if callable(topics) else set(topics)


def _read_stream(mcap_path: Path, topics, raw, why: str, convert) -> BagContents:
    """Read an MCAP file front to back without its index (mcap's StreamReader), decoding with the
    Jazzy typestore, until the data ends or breaks. Each chunk is checked against its CRC (when it
    has one): a damaged chunk is skipped and reported, the chunks after it are read; the schemas and
    channels are taken from every readable chunk and the summary, so a message whose channel was
    defined in a damaged chunk is still decoded."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Chunk, Message, Schema, Statistics
    from mcap.stream_reader import StreamReader, breakup_chunk
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    schemas, channels, messages = {}, {}, []
    lost, lost_span, records, written = 0, [], 0, {}  # written: channel id -> count (the summary's)
    chunks, unchecked = 0, 0  # chunks read; of them, with no CRC to check (0: "none")
    with open(mcap_path, "rb") as f:
        try:
            for rec in StreamReader(f, emit_chunks=True).records:
                records += 1
                if isinstance(rec, Chunk):
                    chunks += 1
                    unchecked += rec.uncompressed_crc == 0
                    try:
                        inner = breakup_chunk(rec, validate_crc=True)
                    except Exception:  # a CRC mismatch, or data that does not decompress
                        lost += 1
                        lost_span.append((rec.message_start_time, rec.message_end_time))
                        continue
                else:
                    inner = [rec]
                    if isinstance(rec, Statistics):
                        written = dict(rec.channel_message_counts)
                for r in inner:
                    if isinstance(r, Schema):
                        schemas[r.id] = r.name
                    elif isinstance(r, Channel):
                        channels[r.id] = r
                    elif isinstance(r, Message):
                        messages.append(r)
        except (McapError, EOFError, ValueError, OSError, struct.error) as exc:
            if records == 0:  # not even the magic: no MCAP file
                raise ValueError(
                    f"{mcap_path} is no MCAP file: it does not begin with an MCAP header ({exc})"
                ) from None
            # the cut: everything before the last complete chunk is in `messages`
    ns = bag_namespace_of([ch.topic for ch in channels.values()])
    for ch in channels.values():
        _check_types({_named(ch.topic, ns): schemas.get(ch.schema_id)}, convert)
    out: dict = {}
    raws: dict = {}
    types: dict = {}
    undecodable, first_bad = 0, None
    for rec in messages:
        ch = channels.get(rec.channel_id)
        if ch is None:
            undecodable += 1
            first_bad = first_bad or f"channel {rec.channel_id} logged at {rec.log_time} ns: no channel record"
            continue
        topic, msgtype = _named(ch.topic, ns), schemas.get(ch.schema_id)
        if topics is not None and not callable(topics) and topic not in topics:
            continue
        types[topic] = msgtype
        fn = convert.get(topic)
        try:  # a damaged message: skipped and counted, the rest is read
            msg = store.deserialize_cdr(rec.data, msgtype)
            value = msg if fn is None else fn(msg)
        except Exception as exc:  # rosbags' SerdeError, and what a converter meets
            undecodable += 1
            first_bad = first_bad or f"{topic} logged at {rec.log_time} ns: {exc}"
            continue
        out.setdefault(topic, []).append((rec.log_time, value))
        if raw:
            raws.setdefault(topic, []).append((rec.log_time, bytes(rec.data)))
    if lost:
        t0, t1 = min(a for a, _ in lost_span), max(b for _, b in lost_span)
        read_of = {}
        for rec in messages:
            read_of[rec.channel_id] = read_of.get(rec.channel_id, 0) + 1
        missing = {
            _named(channels[i].topic, ns): n - read_of.get(i, 0)
            for i, n in written.items()
            if i in channels and n > read_of.get(i, 0)
        }
        how_many = (
            (f"{sum(missing.values())} messages (" + ", ".join(f"{t} {n}" for t, n in sorted(missing.items())) + ")")
            if missing
            else "messages"
        )
        reason = (
            f"damaged: {lost} chunk(s) failed their CRC and were skipped ({how_many} logged "
            f"{t0 / 1e9:.3f} to {t1 / 1e9:.3f} s lost); the rest was read"
        )
    else:
        reason = f"cut short ({why}); read up to the last complete chunk"
    if undecodable:
        reason += f"; {undecodable} damaged message(s) skipped (the first: {first_bad})"
    if unchecked:
        reason += (
            f"; {unchecked} of {chunks} chunk(s) carry no CRC (written by a tool that leaves it 0), "
            f"so damage inside them cannot be detected"
        )
    counts = {t: len(v) for t, v in out.items()}
    if callable(topics):  # the wanted topics are known once every channel has been seen
        wanted = _wanted(topics, out)
        out = {t: v for t, v in out.items() if t in wanted}
        raws = {t: v for t, v in raws.items() if t in wanted}
        types = {t: v for t, v in types.items() if t in wanted}
    for v in out.values():
        v.sort(key=lambda e: e[0])
    return BagContents(out, True, reason, raws if raw else None, types, counts)


def bag_info(path) -> dict:
    """{'path', 'duration_ns', 'start_ns', 'message_count', 'topics': {topic: {'type', 'count'}}}."""
    with _reader(path) as (reader, _):
        topics: dict[str, dict] = {}
        for c in reader.connections:
            entry = topics.setdefault(c.topic, {"type": c.msgtype, "count": 0})
            entry["count"] += c.msgcount
        return {
            "path": str(Path(path).absolute()),
            "duration_ns": reader.duration,
            "start_ns": reader.start_time,
            "message_count": reader.message_count,
            "topics": topics,
        }


def write_bag(path, records, registered=()) -> Path:
    """Write a rosbag2 (v9, MCAP) bag from (topic, msgtype, log_time_ns, message) records, where
    message is a rosbags message object or CDR bytes, and a connection with no message for each
    (topic, msgtype) of `registered` (as the recorder registers every topic it was given). For
    tests, tools and repairs."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    conns = {}
    path = Path(path)
    from tde_msgs_bridge.bag_writer import bag_writer

    writer = bag_writer(path)
    writer.open()
    try:
        for topic, msgtype in registered:
            conns[topic] = writer.add_connection(topic, msgtype, typestore=store)
        for topic, msgtype, t_ns, msg in records:
            if topic not in conns:
                conns[topic] = writer.add_connection(topic, msgtype, typestore=store)
            data = msg if isinstance(msg, (bytes, bytearray, memoryview)) else store.serialize_cdr(msg, msgtype)
            writer.write(conns[topic], int(t_ns), bytes(data))
    finally:
        writer.close()
    return path
