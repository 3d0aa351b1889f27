"""Raw CDR bytes of a bag's topics, read in one pass: the one place that knows bag files.

Why a reader of its own: the report's budget is 5 s for a 60 s flight (≈300,000 messages).
``bag.reader.read_raw`` re-opens the bag once per topic (≈0.6 s each with rosbags), and the
bag layer's record scanner (``bag.salvage.scan_mcap``) copies every message into its own
``bytes`` object (≈0.4 s). Here an MCAP file written by ``BagWriter`` is read as one numpy
buffer, and each chunk's MessageIndex records — ``(log_time, offset)`` pairs, already arrays
— give every message's position without a Python loop per message; the messages are then
gathered per topic as byte matrices. Anything this fast path does not cover falls back:

* compressed chunks, chunks without MessageIndex, Channel records inside chunks, or a file
  cut short inside a chunk's indexes → ``bag.salvage.scan_mcap`` (per-record scan, stops
  cleanly at the first torn record, as after SIGKILL);
* Channel records this scan cannot see → ``mcap``'s ``NonSeekingReader``;
* a non-MCAP rosbag2 (sqlite3) → rosbags' ``AnyReader``.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from crazyflie_sil.errors import ConfigError

__all__ = ["RawTopic", "read_raw"]

_MAGIC = b"\x89MCAP0\r\n"
_OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE, _OP_CHUNK = 0x03, 0x04, 0x05, 0x06
_OP_MESSAGE_INDEX, _OP_DATA_END, _OP_FOOTER = 0x07, 0x0F, 0x02
_MSG_HEAD = 1 + 8 + 2 + 4 + 8 + 8  # opcode, length, channel, sequence, log/publish time


@dataclass
class RawTopic:
    """One topic's messages in log-time order: message ``i`` is
    ``buf[offsets[i] : offsets[i] + sizes[i]]``."""

    msgtype: str
    t_ns: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    buf: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint8))
    offsets: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    sizes: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    def __len__(self) -> int:
        return len(self.t_ns)

    def message(self, i: int) -> bytes:
        o = int(self.offsets[i])
        return self.buf[o:o + int(self.sizes[i])].tobytes()

    def messages(self) -> list[bytes]:
        return [self.message(i) for i in range(len(self))]

    @staticmethod
    def from_list(msgtype: str, t_ns: list[int], data: list[bytes]) -> RawTopic:
        """Pack a list of messages (the slow readers' output) into the array form."""
        sizes = np.fromiter((len(d) for d in data), dtype=np.int64, count=len(data))
        offsets = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int64)
        buf = np.frombuffer(b"".join(data), np.uint8) if data else np.zeros(0, np.uint8)
        t = np.asarray(t_ns, dtype=np.int64)
        order = np.argsort(t, kind="stable")  # file order → log-time order
        return RawTopic(msgtype, t[order], buf, offsets[order], sizes[order])


class _Fallback(Exception):
    """The indexed fast path cannot read this file; use the scanner."""


def _string(b: bytes | memoryview, p: int) -> tuple[str, int]:
    (n,) = struct.unpack_from("<I", b, p)
    return bytes(b[p + 4:p + 4 + n]).decode("utf-8"), p + 4 + n


def _read_indexed(file: Path, keep: Callable[[str], bool] | None,
                  ) -> tuple[dict[str, RawTopic], bool, str]:
    """Fast path for uncompressed, indexed MCAP (what ``BagWriter`` writes)."""
    data = np.fromfile(file, dtype=np.uint8)
    mv = memoryview(data)
    size = len(data)
    if bytes(mv[:8]) != _MAGIC:
        raise _Fallback("no MCAP magic")
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, int]] = {}
    index: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}
    chunk_indexed: list[bool] = []
    chunk_start = 0
    pos, complete, problem = 8, False, ""
    while pos < size:
        if size - pos < 9:
            problem = "file ends inside a record header"
            break
        op, length = struct.unpack_from("<BQ", mv, pos)
        body, nxt = pos + 9, pos + 9 + length
        if nxt > size:
            problem = f"record 0x{op:02x} at byte {pos} is cut off"
            break
        if op == _OP_SCHEMA:
            (sid,) = struct.unpack_from("<H", mv, body)
            schemas[sid] = _string(mv, body + 2)[0]
        elif op == _OP_CHANNEL:
            cid, sid = struct.unpack_from("<HH", mv, body)
            channels[cid] = (_string(mv, body + 4)[0], sid)
        elif op == _OP_CHUNK:
            compression, p = _string(mv, body + 28)
            if compression:
                raise _Fallback(f"{compression} chunks")
            if chunk_indexed and not chunk_indexed[-1]:
                raise _Fallback("a chunk without MessageIndex records")
            chunk_start = p + 8
            chunk_indexed.append(False)
        elif op == _OP_MESSAGE_INDEX:
            (cid,) = struct.unpack_from("<H", mv, body)
            if cid not in channels:
                raise _Fallback("MessageIndex for an undeclared channel")
            ent = data[body + 6:nxt].view("<u8").reshape(-1, 2)
            index.setdefault(cid, []).append((ent[:, 0], ent[:, 1] + chunk_start))
            chunk_indexed[-1] = True
        elif op == _OP_MESSAGE:
            raise _Fallback("messages outside chunks")
        elif op in (_OP_DATA_END, _OP_FOOTER):
            complete = True
            break
        pos = nxt
    else:
        problem = "no DataEnd record: the writer never closed the file"
    if not complete:
        # the last chunk's indexes may be cut short: only whole, indexed chunks are safe here
        raise _Fallback(problem)
    if chunk_indexed and not chunk_indexed[-1]:
        raise _Fallback("a chunk without MessageIndex records")
    out: dict[str, RawTopic] = {}
    for cid, parts in index.items():
        topic, sid = channels[cid]
        if keep is not None and not keep(topic):
            continue
        t = np.concatenate([a for a, _ in parts]).astype(np.int64)
        off = np.concatenate([b for _, b in parts]).astype(np.int64)
        order = np.lexsort((off, t))  # log-time order, file order for equal stamps
        t, off = t[order], off[order]
        lens = data[(off + 1)[:, None] + np.arange(8)].view("<u8")[:, 0].astype(np.int64)
        out[topic] = RawTopic(schemas.get(sid, ""), t, data, off + _MSG_HEAD, lens - 22)
    return out, True, ""


def _read_scanned(file: Path, keep: Callable[[str], bool] | None, arg: str,
                  ) -> tuple[dict[str, RawTopic], bool, str] | None:
    """The bag layer's record scanner; None if channels are declared where it cannot see."""
    from crazyflie_sil.bag.salvage import SalvageError, scan_mcap

    try:
        res = scan_mcap(file)
    except SalvageError as exc:
        raise ConfigError(arg, f"{file} is not a readable MCAP file: {exc}") from exc
    if any(cid not in res.channels for cid, _, _ in res.messages[:1000]):
        return None
    lists: dict[int, tuple[list[int], list[bytes]]] = {}
    for cid, ch in res.channels.items():
        if keep is None or keep(ch.topic):
            lists[cid] = ([], [])
    for cid, t_ns, msg in res.messages:
        entry = lists.get(cid)
        if entry is not None:
            entry[0].append(t_ns)
            entry[1].append(msg)
    out = {}
    for cid, (ts, msgs) in lists.items():
        ch = res.channels[cid]
        schema = res.schemas.get(ch.schema_id)
        out[ch.topic] = RawTopic.from_list(schema[0] if schema else "", ts, msgs)
    problem = "" if res.complete else (f"{res.problem}: read the {res.chunks} complete chunks "
                                       "before the cut")
    return out, res.complete, problem


def _read_streamed(file: Path, keep: Callable[[str], bool] | None,
                   ) -> tuple[dict[str, RawTopic], bool, str]:
    """``mcap``'s streaming reader (any writer's layout), up to a cut if truncated."""
    from mcap.exceptions import McapError
    from mcap.reader import NonSeekingReader

    lists: dict[str, tuple[str, list[int], list[bytes]]] = {}
    complete, problem = True, ""
    with file.open("rb") as fh:
        try:
            for schema, channel, message in NonSeekingReader(fh).iter_messages(
                    log_time_order=False):
                if keep is not None and not keep(channel.topic):
                    continue
                entry = lists.setdefault(channel.topic, (schema.name if schema else "", [], []))
                entry[1].append(message.log_time)
                entry[2].append(message.data)
        except (McapError, EOFError, struct.error) as exc:
            complete, problem = False, f"{type(exc).__name__}: read every complete chunk"
    return ({topic: RawTopic.from_list(*entry) for topic, entry in lists.items()}, complete,
            problem)


def _read_anyreader(path: Path, keep: Callable[[str], bool] | None, arg: str,
                    ) -> dict[str, RawTopic]:
    from rosbags.highlevel import AnyReader

    lists: dict[str, tuple[str, list[int], list[bytes]]] = {}
    try:
        with AnyReader([path]) as reader:
            conns = [c for c in reader.connections if keep is None or keep(c.topic)]
            for conn, t_ns, raw in reader.messages(connections=conns):
                entry = lists.setdefault(conn.topic, (conn.msgtype, [], []))
                entry[1].append(t_ns)
                entry[2].append(bytes(raw))
    except Exception as exc:  # noqa: BLE001 - any reader failure is a bad input here
        raise ConfigError(arg, f"cannot read bag {path}: {exc}") from exc
    return {topic: RawTopic.from_list(*entry) for topic, entry in lists.items()}


def read_raw(path: Path, keep: Callable[[str], bool] | None = None,
             arg: str = "BAG") -> tuple[dict[str, RawTopic], bool, list[str]]:
    """Every message of the topics ``keep`` accepts (all if None), as :class:`RawTopic`.

    ``path`` is a rosbag2 directory or an ``.mcap`` file. Returns ``(topics, file_complete,
    notes)``; ``file_complete`` is False for a file cut short (read up to the cut). ``arg``
    names the command-line argument in errors.
    """
    path = Path(path)
    files = [path] if path.is_file() else sorted(p for p in path.glob("*.mcap") if p.is_file())
    notes: list[str] = []
    if not files:
        if path.is_dir() and (path / "metadata.yaml").is_file():
            return _read_anyreader(path, keep, arg), True, notes
        raise ConfigError(arg, f"{path} is not a bag: no .mcap file and no metadata.yaml")
    out: dict[str, RawTopic] = {}
    complete = True
    for file in files:
        try:
            topics, ok, problem = _read_indexed(file, keep)
        except (_Fallback, struct.error, ValueError, IndexError):
            scanned = _read_scanned(file, keep, arg)
            topics, ok, problem = scanned if scanned is not None else _read_streamed(file, keep)
        if not ok:
            complete = False
            notes.append(f"{file.name} ends early ({problem})")
        for topic, raw in topics.items():
            if topic in out:  # a split bag: concatenate in log-time order
                a = out[topic]
                raw = RawTopic.from_list(a.msgtype, [*a.t_ns.tolist(), *raw.t_ns.tolist()],
                                         [*a.messages(), *raw.messages()])
            out[topic] = raw
    if not out and path.is_dir() and (path / "metadata.yaml").is_file():
        # e.g. a writer that declares its channels only in the summary section
        return _read_anyreader(path, keep, arg), True, notes
    return out, complete, notes
