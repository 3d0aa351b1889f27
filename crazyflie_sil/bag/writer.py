"""``BagWriter``: a rosbag2 directory (metadata v9, one MCAP file) written in vectorised bulk.

Why not ``rosbags.rosbag2.Writer``: it costs several µs per message in Python, and the fast path
records ~450,000 messages per wall second. Here the fast path hands over whole batches — one
``(N, size)`` uint8 array per topic from :mod:`crazyflie_sil.bag.cdr` — and :meth:`flush`
merges all pending topics into log-time order and lays out the MCAP Message records with a
handful of numpy operations (one stable sort by time, a cumulative sum of record sizes, and
one row scatter per topic into a single buffer); there is no Python loop per message. The
recorder node, which receives raw CDR one message at a time from ``raw=True`` subscriptions,
uses :meth:`write`, which only appends to a per-(topic, size) buffer, so both paths share the
same merge.

Ordering: within the file, messages are in (log time, write order) order — equal stamps keep
the order in which the caller wrote them, across topics. The order is global over one flush;
the caller flushes at sim-time boundaries (the fast path every 1 s) so everything before a flush is
older than everything after it. Log time = publish time = the caller's stamp (sim time, ns).
Message sequence numbers count from 1 per channel, like a DDS publisher's sequence number,
which rosbag2 (Kilted) stores.

Crash safety: each :meth:`flush` writes complete Chunk records with their MessageIndex records
(and optionally fsyncs). A SIGKILL loses at most what was written since the last flush;
:func:`crazyflie_sil.bag.salvage.salvage` rebuilds the summary and ``metadata.yaml``.
"""

from __future__ import annotations

import copy
import struct
import threading
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from types import TracebackType

import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from .. import __version__
from .mcap_file import MESSAGE_HEADER_SIZE, McapFile, Op
from .types import ROS_DISTRO, type_info

__all__ = ["BagWriter", "BagWriterError", "qos_profile", "DEFAULT_QOS", "OWN_METADATA"]

#: name of the MCAP Metadata record holding the caller's custom_data from the start, so that
#: salvage can restore it when ``metadata.yaml`` was never written.
OWN_METADATA = "crazyflie_sil.custom_data"

#: rclpy's "infinite" Duration as rosbag2 v9 writes it in QoS profiles.
_INFINITE = {"sec": 9223372036, "nsec": 854775807}


@lru_cache(maxsize=1024)
def _record_dtype(size: int) -> np.dtype:
    """A whole MCAP Message record for ``size`` data bytes, as one structured row.

    ``head`` is opcode, record length and channel id (constant per channel), ``times`` is
    log time and publish time (equal here), so a batch fills a record in four assignments.
    """
    return np.dtype(
        {
            "names": ["head", "sequence", "times", "data"],
            "formats": ["V11", "<u4", ("<u8", (2,)), ("u1", (size,))],
            "offsets": [0, 11, 15, MESSAGE_HEADER_SIZE],
            "itemsize": MESSAGE_HEADER_SIZE + size,
        }
    )


def _records(
    channel: int, t: NDArray[np.int64], seq: ArrayLike, rows: NDArray[np.uint8]
) -> np.ndarray:
    """Complete Message records for one channel: the batch's single copy of its data."""
    size = rows.shape[1]
    rec = np.empty(len(t), _record_dtype(size))
    # opcode, length of the rest (channel, sequence, two times, data), channel id
    rec["head"] = np.void(struct.pack("<BQH", Op.MESSAGE, 22 + size, channel))
    rec["sequence"] = seq
    rec["times"] = t[:, None]
    if size:
        rec["data"] = rows
    return rec


class BagWriterError(RuntimeError):
    """Misuse of a BagWriter (closed, unknown topic id, bad batch)."""


def _qos_dict(reliability: str, durability: str, history: str, depth: int) -> dict[str, object]:
    return {
        "history": history,
        "depth": depth,
        "reliability": reliability,
        "durability": durability,
        "deadline": dict(_INFINITE),
        "lifespan": dict(_INFINITE),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(_INFINITE),
        "avoid_ros_namespace_conventions": False,
    }


def qos_profile(
    reliability: str = "reliable",
    durability: str = "volatile",
    history: str = "keep_last",
    depth: int = 10,
) -> str:
    """The ``offered_qos_profiles`` text for one publisher, in rosbag2 v9 form (a YAML list).

    E.g. ``qos_profile(durability="transient_local")`` for ``flight_status``,
    ``qos_profile("best_effort", depth=1)`` for ``/clock``.
    """
    choices = {
        "reliability": ("reliable", "best_effort", "system_default"),
        "durability": ("volatile", "transient_local", "system_default"),
        "history": ("keep_last", "keep_all", "system_default"),
    }
    given = {"reliability": reliability, "durability": durability, "history": history}
    for key, value in given.items():
        if value not in choices[key]:
            msg = f"QoS {key} must be one of {choices[key]}, got {value!r}"
            raise ValueError(msg)
    return _dump([_qos_dict(reliability, durability, history, depth)]).strip()


class _IndentDumper(yaml.SafeDumper):
    """Indent block sequences under their key, as yaml-cpp (rosbag2) does."""

    def increase_indent(self, flow: bool = False, indentless: bool = False) -> None:  # noqa: ARG002
        super().increase_indent(flow, False)


def _dump(data: object) -> str:
    # libyaml's emitter is ~20x faster than PyYAML's; a run's metadata is dumped at every
    # close, which matters for short fast-path flights. Its sequences are not indented
    # under their key (yaml-cpp style) — equally valid YAML for rosbag2 and every reader.
    dumper = getattr(yaml, "CSafeDumper", None) or _IndentDumper
    return yaml.dump(data, Dumper=dumper, sort_keys=False, default_flow_style=False, width=4096)


@lru_cache(maxsize=64)
def _parse_qos(text: str) -> object:
    return yaml.load(text, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


DEFAULT_QOS = qos_profile()


@dataclass
class _Topic:
    id: int
    name: str
    msgtype: str
    qos_text: str
    qos: list[dict[str, object]]
    type_hash: str
    count: int = 0  # messages accepted; also the last sequence number used


@dataclass
class _Batch:
    """Pending messages of one channel: times, write-order numbers, full MCAP records."""

    channel: int
    t: NDArray[np.int64]
    order: int | NDArray[np.int64]  # first write-order number of a batch, or one per message
    records: np.ndarray  # structured, _record_dtype(size)


class _Singles:
    """Messages from :meth:`BagWriter.write` of one (channel, size), appended cheaply."""

    __slots__ = ("meta", "data")

    def __init__(self) -> None:
        self.meta: list[int] = []  # flat (log time, write order, sequence) per message
        self.data: list[bytes] = []  # joined once at flush: cheaper than growing a buffer


def _scatter(out: NDArray[np.uint8], dst: NDArray[np.int64], rows: NDArray[np.uint8]) -> None:
    """``out[dst[i] : dst[i] + w] = rows[i]`` for all i, as one numpy call.

    A window view of ``out`` with one w-byte void item starting at every byte (stride 1)
    turns "write row i at byte offset dst[i]" into fancy assignment of whole items, which
    numpy does with one memcpy per row. The written ranges never overlap.
    """
    w = rows.shape[1]
    if w == 0 or len(dst) == 0:
        return
    item = np.dtype((np.void, w))
    win = np.ndarray(shape=(out.size - w + 1,), dtype=item, buffer=out, strides=(1,))
    win[dst] = rows.view(item).reshape(-1)


class BagWriter:
    """Write a rosbag2 bag: ``<path>/metadata.yaml`` and ``<path>/<name>_0.mcap``.

    ``custom_data`` (str → str: seed, firmware variant, profile, plan, package version …) goes
    into ``metadata.yaml`` and, from the first byte on, into an MCAP Metadata record.
    ``chunk_bytes`` is the target uncompressed chunk size. ``compression`` is ``""`` (the
    rosbag2 default, and the fastest) or ``"lz4"``; ``chunk_crc`` adds CRC32s to chunks (rosbag2
    turns them off by default; they cost ≈0.5 ns per byte). ``mcap_name`` overrides the
    file name (salvage keeps the original one).
    """

    def __init__(
        self,
        path: str | Path,
        custom_data: Mapping[str, str] | None = None,
        chunk_bytes: int = 1 << 20,
        *,
        compression: str = "",
        chunk_crc: bool = False,
        mcap_name: str | None = None,
    ) -> None:
        self.path = Path(path)
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            msg = f"{self.path} exists and is not an empty directory; not overwriting a bag"
            raise FileExistsError(msg)
        if chunk_bytes <= 0:
            msg = f"chunk_bytes must be positive, got {chunk_bytes}"
            raise ValueError(msg)
        self.custom_data: dict[str, str] = _check_custom(custom_data or {})
        self.chunk_bytes = int(chunk_bytes)
        self.max_pending_bytes = max(16 * self.chunk_bytes, 16 << 20)
        self.path.mkdir(parents=True, exist_ok=True)
        # rosbag2 names the first (only) file <bag>_0.mcap; salvage keeps an existing name.
        self.mcap_path = self.path / (mcap_name or f"{self.path.name}_0.mcap")
        self._file = McapFile(
            self.mcap_path,
            library=f"crazyflie_sil {__version__} (rosbag2 mcap layout)",
            compression=compression,
            chunk_crc=chunk_crc,
        )
        self._file.metadata(OWN_METADATA, self.custom_data)
        self._lock = threading.Lock()
        self._topics: list[_Topic] = []
        self._by_name: dict[str, _Topic] = {}
        self._schemas: dict[str, int] = {}
        self._batches: list[_Batch] = []
        self._singles: dict[tuple[int, int], _Singles] = {}
        self._pending_bytes = 0
        self._buf = np.empty(0, np.uint8)
        self._order = 0  # next write-order number
        self._flushed_order = 0  # write-order number of the oldest pending message
        self._t_min = 2**63 - 1
        self._t_max = -1
        self._closed = False

    # -- topics --------------------------------------------------------------------------
    def add_topic(
        self,
        name: str,
        msgtype: str,
        qos: str | None = None,
        *,
        msgdef: str | None = None,
        type_hash: str | None = None,
    ) -> int:
        """Declare a topic and return its id (the MCAP channel id) for write/write_many.

        ``qos`` is the ``offered_qos_profiles`` YAML text (see :func:`qos_profile`; None means
        reliable, volatile, keep-last 10). ``msgdef``/``type_hash`` override the typestore
        (salvage uses them to copy a schema it cannot look up). Adding the same name and type
        again returns the existing id.
        """
        with self._lock:
            self._check_open()
            if not name.startswith("/") or name.endswith("/") or " " in name:
                msg = f"topic name must be fully qualified like '/cf1/odom', got {name!r}"
                raise ValueError(msg)
            if name in self._by_name:
                topic = self._by_name[name]
                if topic.msgtype != msgtype:
                    msg = f"topic {name!r} already added with type {topic.msgtype!r}"
                    raise ValueError(msg)
                return topic.id
            if msgdef is None:
                info = type_info(msgtype)  # raises UnknownMessageType with a clear message
                msgdef, hash_ = info.msgdef, info.type_hash
            else:
                hash_ = type_hash or ""
            qos_text = DEFAULT_QOS if qos is None else qos.strip()
            qos_list = copy.deepcopy(_parse_qos(qos_text)) if qos_text else []
            if not isinstance(qos_list, list) or not all(isinstance(q, dict) for q in qos_list):
                msg = f"qos must be a YAML list of QoS profiles (see qos_profile()), got {qos!r}"
                raise ValueError(msg)
            if msgtype not in self._schemas:
                sid = len(self._schemas) + 1
                self._file.schema(sid, msgtype, "ros2msg", msgdef)
                self._schemas[msgtype] = sid
            cid = len(self._topics) + 1
            self._file.channel(
                cid,
                self._schemas[msgtype],
                name,
                "cdr",
                {"offered_qos_profiles": qos_text, "topic_type_hash": hash_},
            )
            topic = _Topic(cid, name, msgtype, qos_text, qos_list, hash_)
            self._topics.append(topic)
            self._by_name[name] = topic
            return cid

    def _topic(self, topic_id: int) -> _Topic:
        if not 1 <= topic_id <= len(self._topics):
            msg = f"unknown topic id {topic_id!r}; use the id returned by add_topic()"
            raise BagWriterError(msg)
        return self._topics[topic_id - 1]

    def _check_open(self) -> None:
        if self._closed:
            msg = f"bag {self.path} is closed"
            raise BagWriterError(msg)

    # -- writing -------------------------------------------------------------------------
    def write(self, topic_id: int, t_ns: int, data: bytes | bytearray | memoryview) -> None:
        """Queue one raw CDR message (the recorder node's path) with log time ``t_ns``.

        Kept to a few appends (≈2 µs here): it runs once per message in the recorder callback.
        """
        size = len(data)
        with self._lock:
            if self._closed:
                self._check_open()
            if topic_id < 1 or topic_id > len(self._topics):
                self._topic(topic_id)  # raises the explanatory error
            topic = self._topics[topic_id - 1]
            if t_ns < 0:
                msg = f"log time must be >= 0 ns, got {t_ns}"
                raise ValueError(msg)
            singles = self._singles.get((topic_id, size))
            if singles is None:
                singles = self._singles[(topic_id, size)] = _Singles()
            topic.count += 1
            singles.meta += (t_ns, self._order, topic.count)
            singles.data.append(data if type(data) is bytes else bytes(data))
            self._order += 1
            self._pending_bytes += size + MESSAGE_HEADER_SIZE
            if self._pending_bytes > self.max_pending_bytes:
                self._flush_locked(False)

    def write_many(self, topic_id: int, t_ns: ArrayLike, rows: NDArray[np.uint8]) -> None:
        """Queue a batch: ``rows[i]`` (one CDR message per row) with log time ``t_ns[i]``.

        Both arrays are copied, so the caller may reuse its buffers right away.
        """
        with self._lock:
            self._check_open()
            topic = self._topic(topic_id)
            t = np.array(t_ns, dtype=np.int64, copy=True).reshape(-1)
            rows = np.asarray(rows)
            if rows.dtype != np.uint8 or rows.ndim != 2:
                msg = f"rows must be a 2-D uint8 array, got {rows.dtype} of shape {rows.shape}"
                raise BagWriterError(msg)
            if len(t) != rows.shape[0]:
                msg = f"{len(t)} times for {rows.shape[0]} rows on {topic.name}"
                raise BagWriterError(msg)
            n = len(t)
            if n == 0:
                return
            if t.min() < 0:
                msg = "log times must be >= 0 ns"
                raise ValueError(msg)
            seq = np.arange(topic.count + 1, topic.count + n + 1, dtype=np.int64)
            records = _records(topic_id, t, seq, rows)
            self._batches.append(_Batch(topic_id, t, self._order, records))
            self._order += n
            topic.count += n
            self._pending_bytes += rows.size + n * MESSAGE_HEADER_SIZE
            if self._pending_bytes > self.max_pending_bytes:
                self._flush_locked(False)

    # -- merging -------------------------------------------------------------------------
    def _take_pending(self) -> tuple[list[_Batch], int]:
        """Detach everything pending; also returns the write-order number of its first message."""
        base, self._flushed_order = self._flushed_order, self._order
        batches = self._batches
        for (cid, size), s in self._singles.items():
            meta = np.array(s.meta, dtype=np.int64).reshape(-1, 3)
            t = np.ascontiguousarray(meta[:, 0])
            rows = np.frombuffer(b"".join(s.data), np.uint8).reshape(len(t), size)
            batches.append(_Batch(cid, t, meta[:, 1], _records(cid, t, meta[:, 2], rows)))
        self._batches = []
        self._singles = {}
        self._pending_bytes = 0
        return batches, base

    def flush(self, fsync: bool = False) -> None:
        """Write everything pending as complete chunks, merged across topics in time order.

        Called by the fast path every 1 s of sim time: a SIGKILL loses at most that.
        """
        with self._lock:
            self._check_open()
            self._flush_locked(fsync)

    def _flush_locked(self, fsync: bool) -> None:
        batches, base = self._take_pending()
        if batches:
            self._emit(batches, base)
        self._file.flush(fsync)

    def _emit(self, batches: list[_Batch], base: int) -> None:
        """Merge ``batches`` (write-order numbers ``base …``) into chunks and write them."""
        counts = [len(b.t) for b in batches]
        n = sum(counts)
        t_all = np.concatenate([b.t for b in batches])
        rec_all = np.repeat(np.array([b.records.dtype.itemsize for b in batches]), counts)
        ch_all = np.repeat(np.array([b.channel for b in batches], np.uint16), counts)

        # Log-time order, ties in write order. The pending write-order numbers are exactly
        # [base, base + n): when only write_many batches are pending they are already in
        # write order; otherwise placing them in write order is a scatter, not a sort. Then
        # one stable sort by time (fast: the data is a few sorted runs).
        if all(isinstance(b.order, int) for b in batches):
            perm = np.argsort(t_all, kind="stable")
        else:
            order_all = np.concatenate(
                [
                    np.arange(b.order, b.order + len(b.t)) if isinstance(b.order, int) else b.order
                    for b in batches
                ]
            )
            in_write_order = np.empty(n, np.int64)
            in_write_order[order_all - base] = np.arange(n)
            perm = in_write_order[np.argsort(t_all[in_write_order], kind="stable")]
        t_sorted = t_all[perm]
        rec_sorted = rec_all[perm]
        ch_sorted = ch_all[perm]
        end_sorted = np.cumsum(rec_sorted)
        start_sorted = end_sorted - rec_sorted

        dst = np.empty(n, np.int64)
        dst[perm] = start_sorted
        total = int(end_sorted[-1])
        if self._buf.size < total:  # reused across flushes: no fresh pages to fault in
            self._buf = np.empty(max(total, 2 * self._buf.size), np.uint8)
        out = self._buf[:total]
        a = 0
        for batch, k in zip(batches, counts, strict=True):
            rec = batch.records
            _scatter(out, dst[a : a + k], rec.view(np.uint8).reshape(k, rec.dtype.itemsize))
            a += k

        # Chunks take the messages that start in each chunk_bytes window of the buffer.
        if int(end_sorted[-1]) <= self.chunk_bytes:
            cuts = [0, n]
            group_key = ch_sorted
        else:
            window = start_sorted // self.chunk_bytes
            cuts = [0, *(np.flatnonzero(np.diff(window)) + 1).tolist(), n]
            chunk_of = np.repeat(np.arange(len(cuts) - 1), np.diff(cuts))
            group_key = chunk_of * (len(self._topics) + 1) + ch_sorted
        nchunks = len(cuts) - 1
        chunk_base = start_sorted[cuts[:-1]]

        # MessageIndex entries (log_time, offset in its chunk) grouped by (chunk, channel),
        # each group in time order; numpy's stable sort is a radix sort for 16-bit keys.
        if group_key.max() < 2**16:
            group_key = group_key.astype(np.uint16)
        grouped = np.argsort(group_key, kind="stable")
        entries = np.empty((n, 2), np.uint64)
        entries[:, 0] = t_sorted[grouped]
        rel = start_sorted if nchunks == 1 else start_sorted - np.repeat(chunk_base, np.diff(cuts))
        entries[:, 1] = rel[grouped]
        g_key = group_key[grouped]
        seg = [0, *(np.flatnonzero(np.diff(g_key)) + 1).tolist(), n]
        index: list[dict[int, NDArray[np.uint64]]] = [{} for _ in range(nchunks)]
        g_chunk = np.searchsorted(cuts, grouped[seg[:-1]], side="right") - 1
        g_chan = ch_sorted[grouped[seg[:-1]]].tolist()
        for i, (u, v) in enumerate(zip(seg[:-1], seg[1:], strict=True)):
            index[g_chunk[i]][g_chan[i]] = entries[u:v]

        view = memoryview(out)
        starts = chunk_base.tolist()
        ends = end_sorted[np.array(cuts[1:]) - 1].tolist()
        t_lo = np.minimum.reduceat(t_sorted, cuts[:-1]).tolist()
        t_hi = np.maximum.reduceat(t_sorted, cuts[:-1]).tolist()
        for j in range(nchunks):
            self._file.chunk(view[starts[j] : ends[j]], t_lo[j], t_hi[j], index[j])
        self._t_min = min(self._t_min, t_lo[0])
        self._t_max = max(self._t_max, max(t_hi))

    # -- closing -------------------------------------------------------------------------
    @property
    def counts(self) -> dict[str, int]:
        """Messages accepted per topic name (all are in the file once flushed/closed)."""
        with self._lock:
            return {t.name: t.count for t in self._topics}

    @property
    def closed(self) -> bool:
        """True once :meth:`close` has completed."""
        return self._closed

    def metadata(self) -> dict[str, object]:
        """The ``rosbag2_bagfile_information`` mapping, in rosbag2's key order."""
        total = sum(t.count for t in self._topics)
        if total and self._t_max >= 0:
            start, duration = self._t_min, self._t_max - self._t_min
        else:
            start, duration = 2**63 - 1, 0  # what rosbag2 writes for an empty bag
        return {
            "version": 9,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": total,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.msgtype,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": t.qos,
                        "type_description_hash": t.type_hash,
                    },
                    "message_count": t.count,
                }
                for t in self._topics
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.mcap_path.name],
            "files": [
                {
                    "path": self.mcap_path.name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": total,
                }
            ],
            "custom_data": dict(self.custom_data),
            "ros_distro": ROS_DISTRO,
        }

    def close(self, custom_data_update: Mapping[str, str] | None = None) -> None:
        """Flush, write the MCAP summary and footer, then ``metadata.yaml``. Idempotent."""
        with self._lock:
            if self._closed:
                return
            if custom_data_update:
                self.custom_data.update(_check_custom(custom_data_update))
            batches, base = self._take_pending()
            if batches:
                self._emit(batches, base)
            info = self.metadata()
            self._file.metadata("rosbag2", {"serialized_metadata": _dump(info)})
            self._file.close()
            tmp = self.path / "metadata.yaml.tmp"
            tmp.write_text(_dump({"rosbag2_bagfile_information": info}), encoding="utf-8")
            tmp.replace(self.path / "metadata.yaml")
            self._closed = True

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        # Close on errors and Ctrl-C too: a bag of a failed run is the most useful one.
        self.close()


def _check_custom(data: Mapping[str, str]) -> dict[str, str]:
    out = {}
    for key, value in data.items():
        if not isinstance(key, str) or not isinstance(value, str):
            msg = f"custom_data must map str to str, got {key!r}: {value!r}"
            raise TypeError(msg)
        out[key] = value
    return out
