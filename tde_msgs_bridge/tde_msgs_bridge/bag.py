"""Read bags written by the recorder (rosbag2 directory, MCAP storage). rosbags only, no rclpy.

Messages come back as rosbags dataclasses (``msg.header.stamp.sec``, ``msg.name``, ``msg.position``,
``msg.data``), not rclpy message objects.
"""
from __future__ import annotations

from pathlib import Path


def _source(path) -> Path:
    """The path rosbags should open: the bag directory (with metadata.yaml) or its single .mcap.

    Raises ValueError when ``path`` holds no bag."""
    path = Path(path)
    if path.is_file() and path.suffix == '.mcap':
        return path
    if not path.is_dir():
        raise ValueError(f'{path} is no bag: it is neither a bag directory nor an .mcap file'
                         + ('' if path.exists() else ' (it does not exist)'))
    if (path / 'metadata.yaml').is_file():
        return path
    mcaps = sorted(path.glob('*.mcap'))
    if len(mcaps) == 1:  # metadata.yaml lost (e.g. recorder killed): read the storage file itself
        return mcaps[0]
    if not mcaps:
        raise ValueError(f'{path} is no bag: it has no metadata.yaml and no .mcap file')
    raise ValueError(f'{path} has no metadata.yaml and {len(mcaps)} .mcap files; open one of them')


def _reader(path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    return AnyReader([_source(path)], default_typestore=get_typestore(Stores.ROS2_JAZZY))


def read_bag(path, topics=None) -> dict[str, list[tuple[int, object]]]:
    """topic -> [(log_time_ns, message), ...] in log-time order; only ``topics`` if given."""
    out: dict[str, list[tuple[int, object]]] = {}
    with _reader(path) as reader:
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        for c in conns:
            out.setdefault(c.topic, [])
        for conn, t_ns, raw in reader.messages(connections=conns):
            out[conn.topic].append((t_ns, reader.deserialize(raw, conn.msgtype)))
    return out


def bag_info(path) -> dict:
    """{'path', 'duration_ns', 'start_ns', 'message_count', 'topics': {topic: {'type', 'count'}}}."""
    with _reader(path) as reader:
        topics: dict[str, dict] = {}
        for c in reader.connections:
            entry = topics.setdefault(c.topic, {'type': c.msgtype, 'count': 0})
            entry['count'] += c.msgcount
        return {
            'path': str(Path(path).absolute()),
            'duration_ns': reader.duration,
            'start_ns': reader.start_time,
            'message_count': reader.message_count,
            'topics': topics,
        }
