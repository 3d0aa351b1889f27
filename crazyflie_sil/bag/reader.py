"""Reading bags back: the one reader, for the report, the tests and anyone with a bag.

Why one pass over raw bytes: the report's budget is 5 s for a 60 s flight (≈300,000
messages), and opening the bag once per topic or copying every message into its own Python
object costs more than that. :func:`read_raw` reads an MCAP file written by ``BagWriter`` as
one numpy buffer; each chunk's MessageIndex records — ``(log_time, offset)`` pairs, already
arrays — give every message's position without a Python loop per message, so a topic is a
:class:`RawTopic`: times plus offsets into that buffer. Files this indexed path does not
cover go to the bag layer's record scanner, :func:`~crazyflie_sil.bag.salvage.scan_mcap`:

* a file cut short (writer killed: no DataEnd, perhaps a torn last chunk) → read up to the
  last complete chunk, and say so (``complete`` False and a note);
* compressed chunks, chunks without MessageIndex, Channel records inside chunks or only in
  the summary (other writers, e.g. rosbags) → the same messages, one record at a time.

A rosbag2 directory without an ``.mcap`` file (the sqlite3 storage) is read with rosbags.

On top of it: :func:`read_topic_arrays` (one topic's fields as arrays, decoded by
:func:`~crazyflie_sil.bag.cdr.decode_arrays` with the encoders' own layouts), and
:func:`read_bag` / :func:`read_run_records` (typed message objects, rosbags' CDR
deserialiser with the types rebuilt from the schemas stored in the bag, so old bags stay
readable after the definitions change).
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from crazyflie_sil.errors import ConfigError

from . import cdr
from .mcap_file import MAGIC, MESSAGE_HEADER_SIZE, Op
from .runrecord import RUN_RECORD_TYPE
from .types import typestore

__all__ = ["RawTopic", "read_bag", "read_raw", "read_run_records", "read_topic_arrays"]

Keep = Callable[[str], bool] | None


@dataclass
class RawTopic:
    """One topic's messages in log-time order: message ``i`` is
    ``buf[offsets[i] : offsets[i] + sizes[i]]`` (``buf`` is shared by the bag's topics)."""

    msgtype: str
    t_ns: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    buf: NDArray[np.uint8] = field(default_factory=lambda: np.zeros(0, np.uint8))
    offsets: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    sizes: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    msgdef: str = ""  # the schema text stored in the bag (ros2msg), "" if none

    def __len__(self) -> int:
        return len(self.t_ns)

    def message(self, i: int) -> bytes:
        o = int(self.offsets[i])
        return self.buf[o : o + int(self.sizes[i])].tobytes()

    def messages(self) -> list[bytes]:
        return [self.message(i) for i in range(len(self))]

    def arrays(self) -> Mapping[str, np.ndarray]:
        """The numeric fields as arrays (:func:`~crazyflie_sil.bag.cdr.decode_arrays`)."""
        if not len(self):
            return {}
        return cdr.decode_arrays(self.msgtype, self.buf, self.offsets, self.sizes)

    @staticmethod
    def from_list(msgtype: str, t_ns: Iterable[int], data: list[bytes],
                  msgdef: str = "") -> RawTopic:
        """Pack a list of messages (in file order) into the array form."""
        t = np.fromiter(t_ns, dtype=np.int64)
        return _pack({0: ("", msgtype, msgdef)}, np.zeros(len(t), np.int64), t, data)[""]


def _pack(channels: dict[int, tuple[str, str, str]], cids: NDArray[np.int64],
          t_ns: NDArray[np.int64], data: list[bytes]) -> dict[str, RawTopic]:
    """Messages in file order (channel ids, times, bytes) → one :class:`RawTopic` per channel
    of ``channels`` (``{id: (topic, msgtype, msgdef)}``), in log-time order, file order for
    equal times, sharing one buffer."""
    sizes = np.fromiter((len(d) for d in data), dtype=np.int64, count=len(data))
    offsets = np.cumsum(sizes) - sizes
    buf = np.frombuffer(b"".join(data), np.uint8) if data else np.zeros(0, np.uint8)
    out = {}
    for cid, (topic, msgtype, msgdef) in channels.items():
        sel = np.flatnonzero(cids == cid)
        sel = sel[np.argsort(t_ns[sel], kind="stable")]
        out[topic] = RawTopic(msgtype, t_ns[sel], buf, offsets[sel], sizes[sel], msgdef)
    return out


# ------------------------------------------------------------------------------------------
# the indexed path (complete, uncompressed, indexed MCAP: what BagWriter writes)


class _Fallback(Exception):
    """The indexed path cannot read this file; the scanner can."""


def _string(b: memoryview, p: int) -> tuple[str, int]:
    (n,) = struct.unpack_from("<I", b, p)
    return bytes(b[p + 4 : p + 4 + n]).decode("utf-8"), p + 4 + n


def _read_indexed(file: Path, keep: Keep) -> dict[str, RawTopic]:
    data = np.fromfile(file, dtype=np.uint8)
    mv = memoryview(data)
    size = len(data)
    if bytes(mv[:8]) != MAGIC:
        raise _Fallback("no MCAP magic")
    schemas: dict[int, tuple[str, str]] = {}
    channels: dict[int, tuple[str, int]] = {}
    index: dict[int, list[tuple[np.ndarray, np.ndarray]]] = {}
    chunk_indexed: list[bool] = []
    chunk_start = 0
    pos = 8
    while pos < size:
        if size - pos < 9:
            raise _Fallback("file ends inside a record header")
        op, length = struct.unpack_from("<BQ", mv, pos)
        body, nxt = pos + 9, pos + 9 + length
        if nxt > size:
            raise _Fallback(f"record 0x{op:02x} at byte {pos} is cut off")
        if op == Op.SCHEMA:
            (sid,) = struct.unpack_from("<H", mv, body)
            name, p = _string(mv, body + 2)
            _encoding, p = _string(mv, p)
            schemas[sid] = (name, _string(mv, p)[0])
        elif op == Op.CHANNEL:
            cid, sid = struct.unpack_from("<HH", mv, body)
            channels[cid] = (_string(mv, body + 4)[0], sid)
        elif op == Op.CHUNK:
            compression, p = _string(mv, body + 28)
            if compression:
                raise _Fallback(f"{compression} chunks")
            if chunk_indexed and not chunk_indexed[-1]:
                raise _Fallback("a chunk without MessageIndex records")
            chunk_start = p + 8
            chunk_indexed.append(False)
        elif op == Op.MESSAGE_INDEX:
            (cid,) = struct.unpack_from("<H", mv, body)
            if cid not in channels:
                raise _Fallback("MessageIndex for an undeclared channel")
            ent = data[body + 6 : nxt].view("<u8").reshape(-1, 2)
            index.setdefault(cid, []).append((ent[:, 0], ent[:, 1] + chunk_start))
            chunk_indexed[-1] = True
        elif op == Op.MESSAGE:
            raise _Fallback("messages outside chunks")
        elif op in (Op.DATA_END, Op.FOOTER):
            break
        pos = nxt
    else:
        # the last chunk's indexes may be cut short: only a closed file is safe here
        raise _Fallback("no DataEnd record")
    if chunk_indexed and not chunk_indexed[-1]:
        raise _Fallback("a chunk without MessageIndex records")
    out: dict[str, RawTopic] = {}
    for cid, (topic, sid) in channels.items():
        if keep is not None and not keep(topic):
            continue
        msgtype, msgdef = schemas.get(sid, ("", ""))
        parts = index.get(cid)
        if not parts:
            out[topic] = RawTopic(msgtype, msgdef=msgdef)
            continue
        t = np.concatenate([a for a, _ in parts]).astype(np.int64)
        off = np.concatenate([b for _, b in parts]).astype(np.int64)
        order = np.lexsort((off, t))  # log-time order, file order for equal stamps
        t, off = t[order], off[order]
        lens = data[(off + 1)[:, None] + np.arange(8)].view("<u8")[:, 0].astype(np.int64)
        head = MESSAGE_HEADER_SIZE - 9  # the record's body before the message data
        out[topic] = RawTopic(msgtype, t, data, off + MESSAGE_HEADER_SIZE, lens - head, msgdef)
    return out


# ------------------------------------------------------------------------------------------
# the fallbacks: the record scanner (MCAP), rosbags (sqlite3)


def _read_scanned(file: Path, keep: Keep, arg: str) -> tuple[dict[str, RawTopic], bool, str]:
    from .salvage import SalvageError, scan_mcap

    try:
        res = scan_mcap(file)
    except (SalvageError, OSError) as exc:
        raise ConfigError(arg, f"{file} is not a readable MCAP file: {exc}") from exc
    channels = {}
    for cid, ch in res.channels.items():
        if keep is None or keep(ch.topic):
            name, _enc, msgdef = res.schemas.get(ch.schema_id, ("", "", ""))
            channels[cid] = (ch.topic, name, msgdef)
    msgs = [m for m in res.messages if m[0] in channels]
    cids = np.fromiter((m[0] for m in msgs), dtype=np.int64, count=len(msgs))
    t = np.fromiter((m[1] for m in msgs), dtype=np.int64, count=len(msgs))
    out = _pack(channels, cids, t, [m[2] for m in msgs])
    problem = "" if res.complete else (f"{res.problem}: read the {res.chunks} complete chunks "
                                       "before the cut")
    return out, res.complete, problem


def _read_rosbag2(path: Path, keep: Keep, arg: str) -> dict[str, RawTopic]:
    from rosbags.highlevel import AnyReader

    cids: list[int] = []
    times: list[int] = []
    data: list[bytes] = []
    try:
        with AnyReader([path]) as reader:
            conns = [c for c in reader.connections if keep is None or keep(c.topic)]
            channels = {c.id: (c.topic, c.msgtype, c.msgdef.data) for c in conns}
            for conn, t_ns, raw in reader.messages(connections=conns):
                cids.append(conn.id)
                times.append(t_ns)
                data.append(bytes(raw))
    except Exception as exc:  # noqa: BLE001 - any reader failure is a bad input here
        raise ConfigError(arg, f"cannot read bag {path}: {exc}") from exc
    return _pack(channels, np.array(cids, np.int64), np.array(times, np.int64), data)


def _concat(a: RawTopic, b: RawTopic) -> RawTopic:
    """A topic split over two files of one bag, in log-time order."""
    t = [*a.t_ns.tolist(), *b.t_ns.tolist()]
    return RawTopic.from_list(a.msgtype or b.msgtype, t, [*a.messages(), *b.messages()],
                              a.msgdef or b.msgdef)


def read_raw(path: str | Path, keep: Keep = None,
             arg: str = "BAG") -> tuple[dict[str, RawTopic], bool, list[str]]:
    """Every message of the topics ``keep`` accepts (all if None), as :class:`RawTopic`.

    ``path`` is a rosbag2 directory or an ``.mcap`` file. Returns ``(topics, file_complete,
    notes)``; ``file_complete`` is False for a file cut short (read up to the cut, the notes
    say where). Errors are :class:`~crazyflie_sil.errors.ConfigError` naming ``arg`` (the
    command-line argument).
    """
    path = Path(path)
    files = [path] if path.is_file() else sorted(p for p in path.glob("*.mcap") if p.is_file())
    notes: list[str] = []
    if not files:
        if path.is_dir() and (path / "metadata.yaml").is_file():
            return _read_rosbag2(path, keep, arg), True, notes
        raise ConfigError(arg, f"{path} is not a bag: no .mcap file and no metadata.yaml")
    out: dict[str, RawTopic] = {}
    complete = True
    for file in files:
        try:
            topics, ok, problem = _read_indexed(file, keep), True, ""
        except (_Fallback, struct.error, ValueError, IndexError):
            topics, ok, problem = _read_scanned(file, keep, arg)
        if not ok:
            complete = False
            notes.append(f"{file.name} ends early ({problem})")
        for topic, raw in topics.items():
            out[topic] = _concat(out[topic], raw) if topic in out else raw
    return out, complete, notes


# ------------------------------------------------------------------------------------------
# typed messages and arrays


def _typestore_of(topics: Iterable[RawTopic]) -> Any:
    """A rosbags typestore with the bag's own definitions (the project's where it has none)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    own = typestore()
    typs: dict[str, Any] = {}
    for raw in topics:
        if raw.msgdef:
            typs.update(get_types_from_msg(raw.msgdef, raw.msgtype))
    for raw in topics:
        if raw.msgtype not in typs and raw.msgtype in own.fielddefs:
            typs.update(get_types_from_msg(own.generate_msgdef(raw.msgtype)[0], raw.msgtype))
    store = get_typestore(Stores.EMPTY)
    store.register(typs)
    return store


def _messages(raws: dict[str, RawTopic]) -> Iterator[tuple[str, int, object]]:
    """Every message of ``raws`` as a typed object, in log-time order across topics."""
    raws = {k: v for k, v in raws.items() if len(v)}
    if not raws:
        return
    store = _typestore_of(raws.values())
    names = list(raws)
    t = np.concatenate([r.t_ns for r in raws.values()])
    off = np.concatenate([r.offsets for r in raws.values()])  # file order for equal stamps
    which = np.concatenate([np.full(len(r), i) for i, r in enumerate(raws.values())])
    row = np.concatenate([np.arange(len(r)) for r in raws.values()])
    for k in np.lexsort((off, t)).tolist():
        raw = raws[names[which[k]]]
        msg = store.deserialize_cdr(raw.message(int(row[k])), raw.msgtype)
        yield names[which[k]], int(t[k]), msg


def read_bag(
    path: str | Path, topics: Iterable[str] | None = None
) -> Iterator[tuple[str, int, object]]:
    """Yield ``(topic, log_time_ns, message)`` in log-time order (optionally some topics)."""
    wanted = None if topics is None else set(topics)
    raws, _, _ = read_raw(path, None if wanted is None else wanted.__contains__)
    yield from _messages(raws)


def read_run_records(path: str | Path) -> list[object]:
    """All ``crazyflie_sil/msg/RunRecord`` messages in the bag (start, and end if closed)."""
    raws, _, _ = read_raw(path)
    records = {k: v for k, v in raws.items() if v.msgtype == RUN_RECORD_TYPE}
    return [m for _, _, m in _messages(records)]


def read_topic_arrays(path: str | Path, topic: str) -> dict[str, object]:
    """One topic's common fields as arrays, one row per message in log-time order.

    Always: ``t`` (log time, int64 ns), ``msgtype``. Per type (``stamp`` = header stamp ns):

    - Odometry: stamp, position (N,3), orientation xyzw (N,4), velocity (twist linear, N,3),
      angular_velocity (N,3), pose_covariance / twist_covariance (N,36)
    - JointState: stamp, names (list), position / velocity / effort (N,k; k may be 0)
    - Imu: stamp, orientation, angular_velocity, linear_acceleration and their covariances
    - PoseStamped: stamp, position, orientation; Vector3Stamped: stamp, vector (N,3)
    - Clock: clock (int64 ns)
    - anything else: ``messages``, the decoded objects
    """
    raw = read_raw(path, topic.__eq__)[0].get(topic)
    if raw is None:
        known = sorted(read_raw(path)[0])
        msg = f"topic {topic!r} not in bag {path}; topics: {', '.join(known)}"
        raise KeyError(msg)
    result: dict[str, object] = {"t": raw.t_ns, "msgtype": raw.msgtype}
    if not len(raw):
        return result
    if raw.msgtype not in cdr.LAYOUTS:
        store = _typestore_of([raw])
        result["messages"] = [store.deserialize_cdr(m, raw.msgtype) for m in raw.messages()]
        return result
    cols = dict(raw.arrays())
    if raw.msgtype == "rosgraph_msgs/msg/Clock":
        cols["clock"] = cols.pop("stamp")
    elif raw.msgtype == "nav_msgs/msg/Odometry":
        cols["velocity"] = cols.pop("linear")
        cols["angular_velocity"] = cols.pop("angular")
    elif raw.msgtype == "sensor_msgs/msg/JointState":
        for name in ("position", "velocity", "effort"):
            cols.setdefault(name, np.zeros((len(raw), 0)))
        result["names"] = list(cdr.layout_args(raw.msgtype, raw.message(0))[1])
    result.update(cols)
    return result
