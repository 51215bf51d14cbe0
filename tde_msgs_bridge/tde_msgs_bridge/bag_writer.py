"""The recorder's bag writer: rosbags' rosbag2 (MCAP) Writer, with each chunk's CRC.

rosbags writes 0 ("no CRC") in every MCAP chunk, so a flipped bit inside a chunk would go unseen
by any reader. The chunk's CRC (crc32 of its uncompressed records, as MCAP defines it) goes into
the chunk record before rosbags writes it, so every complete chunk on disk carries it, also when
the recorder is killed while it closes a chunk (after the chunk, before its message indexes).
"""

from __future__ import annotations

import struct
from pathlib import Path

CHUNK_OPCODE = 0x06
# where a chunk record's uncompressed CRC (u32) is: after message start, message end and the
# uncompressed size (u64 each)
CRC_OFFSET = 8 + 8 + 8


def bag_writer(path):
    """A rosbags Writer (rosbag2 v9, MCAP) for `path` whose chunks carry their CRC."""
    import zlib

    from rosbags.rosbag2 import StoragePlugin, Writer, storage_mcap
    from rosbags.rosbag2.storage_mcap import McapWriter

    class CheckedMcapWriter(McapWriter):
        def close_chunk(self) -> None:
            crc = struct.pack("<I", zlib.crc32(self.chunk.bio.getvalue()))
            plain = storage_mcap.write_record

            def write_record(bio, op_, record):
                if op_ == CHUNK_OPCODE:  # rosbags built it with CRC 0: set it before it is written
                    with record.getbuffer() as view:
                        view[CRC_OFFSET : CRC_OFFSET + 4] = crc
                plain(bio, op_, record)

            storage_mcap.write_record = write_record  # close_chunk's own call; one writer per process
            try:
                super().close_chunk()
            finally:
                storage_mcap.write_record = plain

    class CheckedWriter(Writer):
        STORAGE_PLUGINS = {**Writer.STORAGE_PLUGINS, StoragePlugin.MCAP: CheckedMcapWriter}

    return CheckedWriter(Path(path), version=9, storage_plugin=StoragePlugin.MCAP)
