"""The recorder's bag writer: rosbags' rosbag2 (MCAP) Writer, with each chunk's CRC.

rosbags writes 0 ("no CRC") in every MCAP chunk, so a flipped bit inside a chunk would go unseen
by any reader. The chunk's CRC (crc32 of its uncompressed records, as MCAP defines it) goes in as
rosbags writes the chunk, so a recorder killed mid-run leaves chunks that are checked too.
"""

from __future__ import annotations

import struct
from pathlib import Path


def bag_writer(path):
    """A rosbags Writer (rosbag2 v9, MCAP) for `path` whose chunks carry their CRC."""
    import zlib

    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.storage_mcap import McapWriter

    class CheckedMcapWriter(McapWriter):
        def close_chunk(self) -> None:
            records = self.chunk.bio.getvalue()
            start = self.bio.tell()
            super().close_chunk()
            end = self.bio.tell()
            # chunk record: opcode u8, length u64, message start u64, end u64, uncompressed size
            # u64, then the uncompressed CRC u32
            self.bio.seek(start + 1 + 8 + 8 + 8 + 8)
            self.bio.write(struct.pack("<I", zlib.crc32(records)))
            self.bio.seek(end)

    class CheckedWriter(Writer):
        STORAGE_PLUGINS = {**Writer.STORAGE_PLUGINS, StoragePlugin.MCAP: CheckedMcapWriter}

    return CheckedWriter(Path(path), version=9, storage_plugin=StoragePlugin.MCAP)
