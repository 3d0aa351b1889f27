"""Low-level MCAP file writer: records, chunks with message indexes, summary and footer.

Why our own and not ``mcap.writer.Writer``: that writer takes one message per Python call
(≈ 3–5 µs each), and the fast path has to write hundreds of thousands of messages per wall
second. Here a chunk's record bytes are assembled elsewhere with numpy (see ``writer.py``) and
handed over whole, with its per-channel (log_time, offset) index already computed; this module
only frames them. It follows the MCAP spec (https://mcap.dev/spec) and what rosbag2's MCAP
storage writes: profile ``ros2``, ``ros2msg`` schemas, ``cdr`` channels with
``offered_qos_profiles``/``topic_type_hash`` metadata, a ``rosbag2`` Metadata record with the
serialized bag metadata, and a summary (Schema, Channel, Statistics, ChunkIndex,
MetadataIndex) with SummaryOffset records so readers can seek.

Schema and Channel records go to the data section (outside chunks) as soon as a topic is
added, so that a file cut short by SIGKILL still declares every channel before its messages
and a streaming reader can decode every complete chunk.
"""

from __future__ import annotations

import os
import struct
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

import numpy as np
from numpy.typing import NDArray

__all__ = ["MAGIC", "McapFile", "Op"]

MAGIC = b"\x89MCAP0\r\n"

#: bytes of a Message record before its data: opcode, length, channel, sequence, 2 times.
MESSAGE_HEADER_SIZE = 1 + 8 + 2 + 4 + 8 + 8


class Op:
    """MCAP record opcodes."""

    HEADER = 0x01
    FOOTER = 0x02
    SCHEMA = 0x03
    CHANNEL = 0x04
    MESSAGE = 0x05
    CHUNK = 0x06
    MESSAGE_INDEX = 0x07
    CHUNK_INDEX = 0x08
    ATTACHMENT = 0x09
    ATTACHMENT_INDEX = 0x0A
    STATISTICS = 0x0B
    METADATA = 0x0C
    METADATA_INDEX = 0x0D
    SUMMARY_OFFSET = 0x0E
    DATA_END = 0x0F


def record(op: int, body: bytes) -> bytes:
    """Frame one record: opcode, uint64 length, body."""
    return struct.pack("<BQ", op, len(body)) + body


def mcap_string(text: str) -> bytes:
    """MCAP String: uint32 byte length then UTF-8 bytes (no NUL)."""
    raw = text.encode("utf-8")
    return struct.pack("<I", len(raw)) + raw


def mcap_map(items: Mapping[str, str]) -> bytes:
    """MCAP Map<string, string>: uint32 byte length then key/value strings."""
    body = b"".join(mcap_string(k) + mcap_string(v) for k, v in items.items())
    return struct.pack("<I", len(body)) + body


def _compress(data: memoryview, compression: str) -> bytes | memoryview:
    if compression == "":
        return data
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.compress(data)
    msg = f"unsupported chunk compression {compression!r} (use '' or 'lz4')"
    raise ValueError(msg)


@dataclass
class _Stats:
    message_count: int = 0
    start: int = 2**64 - 1
    end: int = 0
    channel_counts: dict[int, int] = field(default_factory=dict)


class McapFile:
    """An MCAP file being written; not thread-safe (``BagWriter`` serialises access)."""

    def __init__(
        self,
        path: Path,
        *,
        library: str,
        compression: str = "",
        chunk_crc: bool = False,
    ) -> None:
        _compress(memoryview(b""), compression)  # validate early
        self.path = path
        self.compression = compression
        self.chunk_crc = chunk_crc
        self._f: BinaryIO = path.open("xb")
        self._pos = 0
        self._schemas: list[bytes] = []
        self._channels: list[bytes] = []
        self._chunk_indexes: list[bytes] = []
        self._metadata_indexes: list[bytes] = []
        self._stats = _Stats()
        self._closed = False
        self._write(MAGIC, record(Op.HEADER, mcap_string("ros2") + mcap_string(library)))

    @property
    def position(self) -> int:
        """Bytes written so far."""
        return self._pos

    def _write(self, *parts: bytes | memoryview) -> None:
        for part in parts:
            self._f.write(part)
            self._pos += len(part)

    # -- data-section records -------------------------------------------------------------
    def schema(self, schema_id: int, name: str, encoding: str, data: str) -> None:
        """Write a Schema record (and keep it for the summary)."""
        rec = record(
            Op.SCHEMA,
            struct.pack("<H", schema_id)
            + mcap_string(name)
            + mcap_string(encoding)
            + mcap_string(data),  # bytes field: uint32 length + bytes, same framing
        )
        self._schemas.append(rec)
        self._write(rec)

    def channel(
        self,
        channel_id: int,
        schema_id: int,
        topic: str,
        message_encoding: str,
        metadata: Mapping[str, str],
    ) -> None:
        """Write a Channel record (and keep it for the summary)."""
        rec = record(
            Op.CHANNEL,
            struct.pack("<HH", channel_id, schema_id)
            + mcap_string(topic)
            + mcap_string(message_encoding)
            + mcap_map(metadata),
        )
        self._channels.append(rec)
        self._stats.channel_counts.setdefault(channel_id, 0)
        self._write(rec)

    def metadata(self, name: str, items: Mapping[str, str]) -> None:
        """Write a Metadata record and index it."""
        rec = record(Op.METADATA, mcap_string(name) + mcap_map(items))
        start = self._pos
        self._write(rec)
        self._metadata_indexes.append(
            record(Op.METADATA_INDEX, struct.pack("<QQ", start, len(rec)) + mcap_string(name))
        )

    def chunk(
        self,
        records: memoryview,
        start_time: int,
        end_time: int,
        index: Mapping[int, NDArray[np.uint64]],
    ) -> None:
        """Write one Chunk of ready-made Message records and its MessageIndex records.

        ``index[channel_id]`` is a (k, 2) array of (log_time, offset of the record inside
        ``records``) in log-time order; its lengths give the per-channel counts.
        """
        crc = zlib.crc32(records) if self.chunk_crc else 0
        payload = _compress(records, self.compression)
        head = (
            struct.pack("<QQQI", start_time, end_time, len(records), crc)
            + mcap_string(self.compression)
            + struct.pack("<Q", len(payload))
        )
        chunk_start = self._pos
        self._write(struct.pack("<BQ", Op.CHUNK, len(head) + len(payload)), head, payload)
        chunk_end = self._pos

        offsets: list[bytes] = []
        stats = self._stats
        for cid in sorted(index):
            entries = np.ascontiguousarray(index[cid], dtype="<u8")
            offsets.append(struct.pack("<HQ", cid, self._pos))
            body = entries.tobytes()
            self._write(struct.pack("<BQHI", Op.MESSAGE_INDEX, 6 + len(body), cid, len(body)), body)
            k = len(entries)
            stats.channel_counts[cid] = stats.channel_counts.get(cid, 0) + k
            stats.message_count += k
        index_length = self._pos - chunk_end
        stats.start = min(stats.start, start_time)
        stats.end = max(stats.end, end_time)

        offsets_blob = b"".join(offsets)
        self._chunk_indexes.append(
            record(
                Op.CHUNK_INDEX,
                struct.pack("<QQQQ", start_time, end_time, chunk_start, chunk_end - chunk_start)
                + struct.pack("<I", len(offsets_blob))
                + offsets_blob
                + struct.pack("<Q", index_length)
                + mcap_string(self.compression)
                + struct.pack("<QQ", len(payload), len(records)),
            )
        )

    def flush(self, fsync: bool = False) -> None:
        """Push buffered bytes to the OS (and to the disk with ``fsync``)."""
        self._f.flush()
        if fsync:
            os.fsync(self._f.fileno())

    # -- closing -------------------------------------------------------------------------
    def close(self) -> None:
        """Write DataEnd, the summary section, SummaryOffsets, Footer and the closing magic."""
        if self._closed:
            return
        self._write(record(Op.DATA_END, struct.pack("<I", 0)))  # 0: no data-section CRC
        summary_start = self._pos
        stats = self._stats
        counts = sorted(stats.channel_counts.items())
        stat_rec = record(
            Op.STATISTICS,
            struct.pack(
                "<QHIIIIQQ",
                stats.message_count,
                len(self._schemas),
                len(self._channels),
                0,
                len(self._metadata_indexes),
                len(self._chunk_indexes),
                stats.start if stats.message_count else 0,
                stats.end if stats.message_count else 0,
            )
            + struct.pack("<I", 10 * len(counts))
            + b"".join(struct.pack("<HQ", cid, n) for cid, n in counts),
        )
        groups = [
            (Op.SCHEMA, self._schemas),
            (Op.CHANNEL, self._channels),
            (Op.STATISTICS, [stat_rec]),
            (Op.CHUNK_INDEX, self._chunk_indexes),
            (Op.METADATA_INDEX, self._metadata_indexes),
        ]
        summary = bytearray()
        offsets = bytearray()
        for op, recs in groups:
            if not recs:
                continue
            blob = b"".join(recs)
            offsets += record(
                Op.SUMMARY_OFFSET, struct.pack("<BQQ", op, summary_start + len(summary), len(blob))
            )
            summary += blob
        summary_offset_start = summary_start + len(summary)
        footer_head = struct.pack("<BQQQ", Op.FOOTER, 20, summary_start, summary_offset_start)
        crc = zlib.crc32(footer_head, zlib.crc32(offsets, zlib.crc32(summary)))
        self._write(bytes(summary), bytes(offsets), footer_head, struct.pack("<I", crc), MAGIC)
        self._f.flush()
        os.fsync(self._f.fileno())
        self._f.close()
        self._closed = True

    def abandon(self) -> None:
        """Close the file handle without a summary (used only when setup failed)."""
        if not self._closed:
            self._f.close()
            self._closed = True

    @property
    def statistics(self) -> tuple[int, int, int, dict[int, int]]:
        """(message_count, start, end, per-channel counts) of the chunks written so far."""
        s = self._stats
        return s.message_count, s.start, s.end, dict(s.channel_counts)
