"""Rebuild a readable bag from an MCAP file whose writer died (SIGKILL, power loss, OOM).

Why: such a file has no summary, no footer and no ``metadata.yaml``, so ``ros2 bag`` and
rosbags refuse it, although every chunk flushed before the kill is intact. This module scans
the file record by record with its own parser (it must stop cleanly at a torn record, and it
reports what it dropped), keeps the Schema/Channel records and every *complete* chunk (and
stray un-chunked messages), and writes them through :class:`~crazyflie_sil.bag.writer.BagWriter`
into a fresh file with summary, footer and ``metadata.yaml``. The caller's ``custom_data``
is recovered from the Metadata record the writer puts at the start of every file.

In place (the default) the damaged file is kept next to the new one as ``<name>.damaged``.

The scanner, :func:`scan_mcap`, is also the bag reader's fallback (``reader.read_raw``) for
files its indexed path does not cover: cut short, compressed, or written by another writer
(Schema/Channel records inside chunks or only in the summary).
"""

from __future__ import annotations

import mmap
import shutil
import struct
import zlib
from dataclasses import dataclass, field
from pathlib import Path

from .mcap_file import MAGIC, Op
from .writer import OWN_METADATA, BagWriter

__all__ = ["SalvageError", "SalvageReport", "salvage", "scan_mcap"]


class SalvageError(RuntimeError):
    """The input is not an MCAP file this module can recover anything from."""


@dataclass
class _Channel:
    id: int
    schema_id: int
    topic: str
    encoding: str
    metadata: dict[str, str]


@dataclass
class ScanResult:
    """What a scan of a (possibly truncated) MCAP file found."""

    schemas: dict[int, tuple[str, str, str]] = field(default_factory=dict)  # name, enc, data
    channels: dict[int, _Channel] = field(default_factory=dict)
    #: (channel_id, log_time, data) in file order, complete chunks only
    messages: list[tuple[int, int, bytes]] = field(default_factory=list)
    custom_data: dict[str, str] = field(default_factory=dict)
    chunks: int = 0
    complete: bool = False  # reached DataEnd: the data section is whole
    good_bytes: int = 0  # end of the last record that was complete
    size: int = 0
    problem: str = ""


@dataclass
class SalvageReport:
    """Outcome of :func:`salvage`."""

    source: Path  # the MCAP file that was scanned
    output: Path  # the bag directory that now holds a readable bag
    intact: bool  # the source already had its summary; nothing needed rebuilding
    chunks: int  # complete chunks recovered
    messages: int
    counts: dict[str, int]  # messages per topic in the output
    dropped_bytes: int  # bytes at the end that did not form complete records
    problem: str  # why the scan stopped early ("" if it reached the end of the data)


def _u32(buf: memoryview, pos: int) -> int:
    return struct.unpack_from("<I", buf, pos)[0]


def _string(buf: memoryview, pos: int) -> tuple[str, int]:
    n = _u32(buf, pos)
    return bytes(buf[pos + 4 : pos + 4 + n]).decode("utf-8"), pos + 4 + n


def _map(buf: memoryview, pos: int) -> tuple[dict[str, str], int]:
    end = pos + 4 + _u32(buf, pos)
    pos += 4
    out = {}
    while pos < end:
        key, pos = _string(buf, pos)
        value, pos = _string(buf, pos)
        out[key] = value
    return out, end


def _decompress(data: memoryview, compression: str, size: int) -> bytes | memoryview:
    if compression == "":
        return data
    if compression == "lz4":
        import lz4.frame

        return lz4.frame.decompress(bytes(data))
    if compression == "zstd":
        try:
            from compression import zstd  # type: ignore[import-not-found]
        except ImportError:
            from backports import zstd  # type: ignore[no-redef]
        return zstd.decompress(bytes(data))
    msg = f"unsupported chunk compression {compression!r}"
    raise SalvageError(msg)


def _messages_in(res: ScanResult, records: memoryview) -> list[tuple[int, int, bytes]]:
    """Parse the Message records of one chunk (raises on any inconsistency).

    Schema and Channel records may sit inside chunks too (rosbags' writer puts them there);
    they are taken into ``res``.
    """
    out = []
    pos, end = 0, len(records)
    while pos < end:
        if end - pos < 9:
            msg = "chunk ends inside a record header"
            raise ValueError(msg)
        op, length = struct.unpack_from("<BQ", records, pos)
        body = pos + 9
        if body + length > end:
            msg = "record overruns its chunk"
            raise ValueError(msg)
        if op == Op.MESSAGE:
            cid, _seq, log_time, _pub = struct.unpack_from("<HIQQ", records, body)
            out.append((cid, log_time, bytes(records[body + 22 : body + length])))
        elif op in (Op.SCHEMA, Op.CHANNEL):
            _scan_record(res, op, records, body, body + length)
        pos = body + length
    return out


def scan_mcap(path: str | Path) -> ScanResult:
    """Read every complete record of an MCAP file, stopping at the first torn one.

    Channels are taken from the data section, from inside chunks, and (for a file that
    reached DataEnd) from the summary section.
    """
    path = Path(path)
    res = ScanResult()
    with path.open("rb") as f:
        res.size = size = path.stat().st_size
        if size < len(MAGIC):
            msg = f"{path} is too short to be an MCAP file"
            raise SalvageError(msg)
        mm = mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)
        buf = memoryview(mm)
        try:
            if bytes(buf[:8]) != MAGIC:
                msg = f"{path} does not start with the MCAP magic"
                raise SalvageError(msg)
            pos = res.good_bytes = 8
            while pos < size:
                if size - pos < 9:
                    res.problem = "file ends inside a record header"
                    break
                op, length = struct.unpack_from("<BQ", buf, pos)
                body, nxt = pos + 9, pos + 9 + length
                if nxt > size:
                    res.problem = f"record 0x{op:02x} at byte {pos} is cut off"
                    break
                try:
                    _scan_record(res, op, buf, body, nxt)
                except (ValueError, struct.error, UnicodeDecodeError, RuntimeError) as err:
                    res.problem = f"record 0x{op:02x} at byte {pos} is damaged: {err}"
                    break
                pos = res.good_bytes = nxt
                if op == Op.DATA_END:
                    res.complete = True
                    _scan_summary(res, buf, pos)
                    break
            else:
                res.problem = "no DataEnd record: the writer never closed the file"
        finally:
            buf.release()
            mm.close()
    return res


def _scan_summary(res: ScanResult, buf: memoryview, pos: int) -> None:
    """Schema and Channel records of the summary section, for writers that declare a
    channel only there; the summary is optional, so any problem just ends the look."""
    size = len(buf)
    while size - pos >= 9:
        op, length = struct.unpack_from("<BQ", buf, pos)
        body, nxt = pos + 9, pos + 9 + length
        if nxt > size or op == Op.FOOTER:
            return
        if op in (Op.SCHEMA, Op.CHANNEL):
            known: dict = res.schemas if op == Op.SCHEMA else res.channels
            if struct.unpack_from("<H", buf, body)[0] not in known:
                try:
                    _scan_record(res, op, buf, body, nxt)
                except (ValueError, struct.error, UnicodeDecodeError):
                    return
        pos = nxt


def _scan_record(res: ScanResult, op: int, buf: memoryview, body: int, end: int) -> None:
    if op == Op.SCHEMA:
        (sid,) = struct.unpack_from("<H", buf, body)
        name, p = _string(buf, body + 2)
        enc, p = _string(buf, p)
        data, _ = _string(buf, p)
        res.schemas[sid] = (name, enc, data)
    elif op == Op.CHANNEL:
        cid, sid = struct.unpack_from("<HH", buf, body)
        topic, p = _string(buf, body + 4)
        enc, p = _string(buf, p)
        meta, _ = _map(buf, p)
        res.channels[cid] = _Channel(cid, sid, topic, enc, meta)
    elif op == Op.CHUNK:
        _start, _end, usize, crc = struct.unpack_from("<QQQI", buf, body)
        compression, p = _string(buf, body + 28)
        (csize,) = struct.unpack_from("<Q", buf, p)
        if p + 8 + csize > end:
            msg = "chunk data overruns the record"
            raise ValueError(msg)
        records = memoryview(_decompress(buf[p + 8 : p + 8 + csize], compression, usize))
        if len(records) != usize:
            msg = f"chunk holds {len(records)} bytes, header says {usize}"
            raise ValueError(msg)
        if crc and zlib.crc32(records) != crc:
            msg = "chunk CRC mismatch"
            raise ValueError(msg)
        res.messages.extend(_messages_in(res, records))
        res.chunks += 1
    elif op == Op.MESSAGE:
        cid, _seq, log_time, _pub = struct.unpack_from("<HIQQ", buf, body)
        res.messages.append((cid, log_time, bytes(buf[body + 22 : end])))
    elif op == Op.METADATA:
        name, p = _string(buf, body)
        if name == OWN_METADATA:
            res.custom_data, _ = _map(buf, p)


def _find_mcap(path: Path) -> Path:
    if path.is_file():
        return path
    if not path.is_dir():
        msg = f"{path} is neither a bag directory nor an MCAP file"
        raise SalvageError(msg)
    files = sorted(path.glob("*.mcap"))
    if len(files) != 1:
        msg = f"expected one .mcap file in {path}, found {[f.name for f in files]}"
        raise SalvageError(msg)
    return files[0]


def _has_summary(mcap: Path) -> bool:
    """True if the file ends in a valid footer and closing magic (writer closed it)."""
    size = mcap.stat().st_size
    if size < 8 + 37:
        return False
    with mcap.open("rb") as f:
        f.seek(size - 37)
        tail = f.read(37)
    return tail[-8:] == MAGIC and tail[0] == Op.FOOTER


def salvage(path: str | Path, output: str | Path | None = None) -> SalvageReport:
    """Make a readable bag out of ``path`` (a bag directory or its ``.mcap`` file).

    With ``output`` None the bag is repaired in place (the damaged file is kept as
    ``<file>.damaged``); otherwise a new bag directory ``output`` is written and the source is
    left untouched. A bag that is already complete is left as it is (``intact=True``).
    """
    src = _find_mcap(Path(path))
    bag_dir = src.parent
    if output is None and _has_summary(src) and (bag_dir / "metadata.yaml").exists():
        counts = _counts_from_bag(bag_dir)
        return SalvageReport(src, bag_dir, True, 0, sum(counts.values()), counts, 0, "")

    scan = scan_mcap(src)
    if output is None:
        work = bag_dir / ".salvage"
        if work.exists():
            shutil.rmtree(work)
        out_dir, name = work, src.name
    else:
        out_dir, name = Path(output), None
        if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
            raise SalvageError(f"--out: {out_dir} exists and is not an empty directory "
                               "(salvage writes a new bag there)")

    custom = dict(scan.custom_data)
    custom["salvaged"] = "true"
    dropped = 0 if scan.complete else scan.size - scan.good_bytes
    custom["salvaged_dropped_bytes"] = str(dropped)
    writer = BagWriter(out_dir, custom_data=custom, mcap_name=name)
    try:
        ids: dict[int, int] = {}
        for cid, ch in sorted(scan.channels.items()):
            if ch.schema_id not in scan.schemas:
                continue  # schemaless channel: nothing can decode it
            msgtype, _enc, msgdef = scan.schemas[ch.schema_id]
            ids[cid] = writer.add_topic(
                ch.topic,
                msgtype,
                ch.metadata.get("offered_qos_profiles") or None,
                msgdef=msgdef,
                type_hash=ch.metadata.get("topic_type_hash", ""),
            )
        for i, (cid, log_time, data) in enumerate(scan.messages):
            if cid in ids:
                writer.write(ids[cid], log_time, data)
            if i % 100_000 == 99_999:
                writer.flush()
    finally:
        writer.close()

    if output is None:
        damaged = src.with_name(src.name + ".damaged")
        src.replace(damaged)
        (work / name).replace(src)
        (work / "metadata.yaml").replace(bag_dir / "metadata.yaml")
        shutil.rmtree(work)
        out = bag_dir
    else:
        out = Path(output)
    counts = writer.counts
    return SalvageReport(
        src,
        out,
        False,
        scan.chunks,
        sum(counts.values()),
        counts,
        dropped,
        scan.problem,
    )


def _counts_from_bag(bag_dir: Path) -> dict[str, int]:
    import yaml

    info = yaml.safe_load((bag_dir / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {
        t["topic_metadata"]["name"]: int(t["message_count"])
        for t in info["topics_with_message_count"]
    }
