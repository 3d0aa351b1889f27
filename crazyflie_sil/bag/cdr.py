"""Vectorised CDR encoders, and the one array decoder, for the stock types the simulator records.

Why this exists: the fast path records ~9 messages per 2 ms tick at ≥100× real time, i.e.
hundreds of thousands of messages per wall second. Serialising them one by one with rosbags or
rclpy costs 10–50 µs each, far over budget. But every message of one topic has the same byte
layout (its strings — frame ids, joint names — are constant for the run), so a whole batch of
N messages is an ``(N, size)`` uint8 array built by copying a constant template row and writing
each numeric field as one strided numpy assignment.

Encoding rules (what ROS 2 / Fast DDS emit, checked against rclpy and rosbags in the tests):
classic little-endian CDR with the 4-byte encapsulation header ``00 01 00 00``; every primitive
is aligned to its own size (at most 8) relative to the first byte *after* that header; a string
is a uint32 length that counts the terminating NUL, then the bytes and the NUL; a sequence is a
uint32 element count then the elements (no alignment is applied for an empty sequence); no
trailing padding. Padding bytes are written as zeros (rclpy leaves them uninitialised, so
compare decoded values, never raw bytes).

Every batch encoder takes ``t_ns`` (the header stamp, int64 ns) and the constant strings
(frame ids, joint names) positionally; where several numeric fields share a shape (Odometry's
and Imu's (N, 3) vectors, JointState's arrays) those are keyword-only, because a positional
mix-up would silently record wrong data. Array arguments broadcast, so a constant covariance
can be passed as a flat ``(36,)`` array. ``None`` for a covariance means all zeros.

Decoding is the same layout read backwards (:func:`decode_arrays`): the strings and sequence
lengths of one message name its :class:`CdrLayout` (:func:`layout_of`), every message whose
constant bytes equal that layout's template has it, and each field is then one column of the
stacked rows. A topic whose strings change (another writer) is simply several layouts.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator, Mapping, Sequence
from functools import cache, lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .runrecord import ENCAPSULATION_HEADER, encode_run_record

__all__ = [
    "ENCAPSULATION_HEADER",
    "CdrLayout",
    "Columns",
    "clock",
    "decode_arrays",
    "decode_string",
    "encode_clock",
    "encode_imu",
    "encode_joint_state",
    "encode_odometry",
    "encode_pose_stamped",
    "encode_run_record",
    "encode_string",
    "encode_vector3_stamped",
    "imu",
    "joint_state",
    "layout_args",
    "layout_of",
    "odometry",
    "pose_stamped",
    "split_stamp",
    "string",
    "vector3_stamped",
]

_NS_PER_S = 1_000_000_000


class CdrLayout:
    """Byte layout of one message type with fixed strings and fixed sequence lengths.

    Built once per (type, strings, sequence lengths) and cached. ``template`` holds every
    constant byte of a row (header, string lengths and contents, sequence counts, zero
    padding); ``dtype`` is a structured dtype with ``itemsize == size`` whose named fields sit
    at the byte offsets of the variable numeric fields, so ``out[name] = values`` writes a
    whole column at once. Offsets are absolute (they include the 4-byte encapsulation header).
    """

    def __init__(self) -> None:
        self._pos = 0  # offset relative to the byte after the encapsulation header
        self._template = bytearray(ENCAPSULATION_HEADER)
        self._const = bytearray(b"\x01" * 4)  # 1 where the template byte is meaningful
        self._names: list[str] = []
        self._formats: list[object] = []
        self._offsets: list[int] = []
        self.dtype: np.dtype = np.dtype([])
        self.template: NDArray[np.uint8] = np.zeros(0, np.uint8)
        #: True for template bytes that every message of this layout repeats exactly
        #: (header, string lengths and contents, counts); False for values and padding.
        #: Decoders check rows against it before trusting the fixed offsets.
        self.const_mask: NDArray[np.bool_] = np.zeros(0, bool)
        self.size = 0
        self.offsets: dict[str, int] = {}

    # -- building ------------------------------------------------------------------------
    def _align(self, n: int) -> None:
        pad = (-self._pos) % n
        self._template += b"\x00" * pad
        self._const += b"\x00" * pad
        self._pos += pad

    def _append_const(self, data: bytes) -> None:
        self._template += data
        self._const += b"\x01" * len(data)
        self._pos += len(data)

    def const_u32(self, value: int) -> None:
        """Append a constant uint32 (string length, sequence count)."""
        self._align(4)
        self._append_const(struct.pack("<I", value))

    def string(self, text: str) -> None:
        """Append a constant string (length incl. NUL, bytes, NUL)."""
        data = text.encode("utf-8")
        if b"\x00" in data:
            msg = f"CDR strings cannot contain NUL bytes: {text!r}"
            raise ValueError(msg)
        self.const_u32(len(data) + 1)
        self._append_const(data + b"\x00")

    def field(self, name: str, kind: str, count: int | None = None) -> None:
        """Append a variable numeric field: ``kind`` is a numpy type code ('<f8', '<i4', …).

        ``count`` None is a scalar; an int is an array of that length (even 1, so that an
        (N, 1) input fits), and 0 adds nothing.
        """
        dt = np.dtype(kind)
        if count == 0:
            return
        self._align(min(dt.itemsize, 8))
        self._names.append(name)
        self._formats.append(dt if count is None else (dt, (count,)))
        self._offsets.append(self._pos + 4)
        nbytes = dt.itemsize * (1 if count is None else count)
        self._template += b"\x00" * nbytes
        self._const += b"\x00" * nbytes
        self._pos += nbytes

    def stamp(self, frame_id: str) -> None:
        """Append a std_msgs/Header: stamp (sec, nanosec) and a constant frame_id."""
        self.field("sec", "<i4")
        self.field("nanosec", "<u4")
        self.string(frame_id)

    def f8_sequence(self, name: str, count: int) -> None:
        """Append a float64[] sequence whose length is constant for the batch."""
        self.const_u32(count)
        self.field(name, "<f8", count)

    def finish(self) -> CdrLayout:
        """Freeze the layout into ``dtype``/``template``/``size``."""
        self.size = len(self._template)
        self.dtype = np.dtype(
            {
                "names": self._names,
                "formats": self._formats,
                "offsets": self._offsets,
                "itemsize": max(self.size, 1),
            }
        )
        self.template = np.frombuffer(bytes(self._template), np.uint8)
        self.const_mask = np.frombuffer(bytes(self._const), np.uint8).astype(bool)
        self.offsets = dict(zip(self._names, self._offsets, strict=True))
        return self

    # -- encoding ------------------------------------------------------------------------
    def new_batch(self, n: int) -> tuple[np.ndarray, NDArray[np.uint8]]:
        """Return ``(records, rows)``: the same memory as a structured array and as bytes."""
        rows = np.empty((n, self.size), np.uint8)
        rows[:] = self.template
        records = rows.reshape(-1).view(self.dtype) if n else np.empty(0, self.dtype)
        return records, rows


def split_stamp(t_ns: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Split int64 nanoseconds into builtin_interfaces/Time (sec, nanosec).

    Floor division, so negative times give a negative ``sec`` and ``0 <= nanosec < 1e9``,
    which is how rclpy's Time.to_msg() represents them.
    """
    t = np.asarray(t_ns, dtype=np.int64)
    sec = t // _NS_PER_S
    return sec, t - sec * _NS_PER_S


def _times(t_ns: ArrayLike) -> tuple[int, NDArray[np.int64], NDArray[np.int64]]:
    t = np.atleast_1d(np.asarray(t_ns, dtype=np.int64))
    if t.ndim != 1:
        msg = f"t_ns must be 1-D, got shape {t.shape}"
        raise ValueError(msg)
    sec, nsec = split_stamp(t)
    if sec.size and (sec.max() > 2**31 - 1 or sec.min() < -(2**31)):
        msg = "t_ns out of range for builtin_interfaces/Time (int32 seconds)"
        raise ValueError(msg)
    return len(t), sec, nsec


def _put(records: np.ndarray, name: str, values: ArrayLike | None) -> None:
    """Assign one column; shape errors name the field instead of a bare numpy message."""
    if values is None:
        return  # template is already zero
    try:
        records[name] = values
    except ValueError as err:
        shape = np.shape(values)
        msg = f"field {name!r}: cannot use values of shape {shape} for {records[name].shape}"
        raise ValueError(msg) from err


def _stamp(records: np.ndarray, sec: np.ndarray, nsec: np.ndarray) -> None:
    if len(records):
        records["sec"] = sec
        records["nanosec"] = nsec


# --------------------------------------------------------------------------------------
# layouts (cached per constant strings / sequence lengths)


@cache
def _clock_layout() -> CdrLayout:
    lay = CdrLayout()
    lay.field("sec", "<i4")
    lay.field("nanosec", "<u4")
    return lay.finish()


@lru_cache(maxsize=256)
def _odometry_layout(frame_id: str, child_frame_id: str) -> CdrLayout:
    lay = CdrLayout()
    lay.stamp(frame_id)
    lay.string(child_frame_id)
    lay.field("position", "<f8", 3)
    lay.field("orientation", "<f8", 4)
    lay.field("pose_covariance", "<f8", 36)
    lay.field("linear", "<f8", 3)
    lay.field("angular", "<f8", 3)
    lay.field("twist_covariance", "<f8", 36)
    return lay.finish()


@lru_cache(maxsize=256)
def _joint_state_layout(
    frame_id: str, names: tuple[str, ...], counts: tuple[int, int, int]
) -> CdrLayout:
    lay = CdrLayout()
    lay.stamp(frame_id)
    lay.const_u32(len(names))
    for name in names:
        lay.string(name)
    for field, count in zip(("position", "velocity", "effort"), counts, strict=True):
        lay.f8_sequence(field, count)
    return lay.finish()


@lru_cache(maxsize=256)
def _imu_layout(frame_id: str) -> CdrLayout:
    lay = CdrLayout()
    lay.stamp(frame_id)
    lay.field("orientation", "<f8", 4)
    lay.field("orientation_covariance", "<f8", 9)
    lay.field("angular_velocity", "<f8", 3)
    lay.field("angular_velocity_covariance", "<f8", 9)
    lay.field("linear_acceleration", "<f8", 3)
    lay.field("linear_acceleration_covariance", "<f8", 9)
    return lay.finish()


@lru_cache(maxsize=256)
def _pose_stamped_layout(frame_id: str) -> CdrLayout:
    lay = CdrLayout()
    lay.stamp(frame_id)
    lay.field("position", "<f8", 3)
    lay.field("orientation", "<f8", 4)
    return lay.finish()


@lru_cache(maxsize=256)
def _vector3_stamped_layout(frame_id: str) -> CdrLayout:
    lay = CdrLayout()
    lay.stamp(frame_id)
    lay.field("vector", "<f8", 3)
    return lay.finish()


#: layout constructors by message type, for decoders that recover the same offsets.
LAYOUTS = {
    "rosgraph_msgs/msg/Clock": _clock_layout,
    "nav_msgs/msg/Odometry": _odometry_layout,
    "sensor_msgs/msg/JointState": _joint_state_layout,
    "sensor_msgs/msg/Imu": _imu_layout,
    "geometry_msgs/msg/PoseStamped": _pose_stamped_layout,
    "geometry_msgs/msg/Vector3Stamped": _vector3_stamped_layout,
}


# --------------------------------------------------------------------------------------
# batch encoders: (N, size) uint8, one row per message


def encode_clock(t_ns: ArrayLike) -> NDArray[np.uint8]:
    """rosgraph_msgs/msg/Clock for every time in ``t_ns`` (12 bytes each)."""
    n, sec, nsec = _times(t_ns)
    records, rows = _clock_layout().new_batch(n)
    _stamp(records, sec, nsec)
    return rows


def encode_odometry(
    t_ns: ArrayLike,
    frame_id: str,
    child_frame_id: str,
    *,
    position: ArrayLike,
    orientation: ArrayLike,
    linear: ArrayLike,
    angular: ArrayLike,
    pose_covariance: ArrayLike | None = None,
    twist_covariance: ArrayLike | None = None,
) -> NDArray[np.uint8]:
    """nav_msgs/msg/Odometry: position (N,3), orientation xyzw (N,4), twist linear/angular (N,3).

    ROS puts the twist in the child (body) frame; the caller decides what it passes.
    Covariances are row-major 6×6, either (36,) for all messages or (N, 36).
    """
    n, sec, nsec = _times(t_ns)
    records, rows = _odometry_layout(frame_id, child_frame_id).new_batch(n)
    _stamp(records, sec, nsec)
    _put(records, "position", position)
    _put(records, "orientation", orientation)
    _put(records, "pose_covariance", pose_covariance)
    _put(records, "linear", linear)
    _put(records, "angular", angular)
    _put(records, "twist_covariance", twist_covariance)
    return rows


def _seq_width(values: ArrayLike | None, n: int, name: str) -> tuple[np.ndarray | None, int]:
    if values is None:
        return None, 0
    arr = np.asarray(values, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[0] not in (1, n):
        msg = f"{name}: expected shape (N, k) or (k,), got {np.shape(values)} for N={n}"
        raise ValueError(msg)
    return arr, arr.shape[1]


def encode_joint_state(
    t_ns: ArrayLike,
    frame_id: str = "",
    names: Sequence[str] = (),
    *,
    position: ArrayLike | None = None,
    velocity: ArrayLike | None = None,
    effort: ArrayLike | None = None,
) -> NDArray[np.uint8]:
    """sensor_msgs/msg/JointState with constant joint ``names``; each array (N, k) or None.

    ``None`` records an empty sequence (ROS's "not provided"), which is how the rotor topic
    leaves out ``position`` and the motor-command topic carries only ``effort``.
    """
    n, sec, nsec = _times(t_ns)
    pos, kp = _seq_width(position, n, "position")
    vel, kv = _seq_width(velocity, n, "velocity")
    eff, ke = _seq_width(effort, n, "effort")
    records, rows = _joint_state_layout(frame_id, tuple(names), (kp, kv, ke)).new_batch(n)
    _stamp(records, sec, nsec)
    if n:
        for name, arr in (("position", pos), ("velocity", vel), ("effort", eff)):
            if arr is not None and arr.shape[1]:
                _put(records, name, arr)
    return rows


def encode_imu(
    t_ns: ArrayLike,
    frame_id: str,
    *,
    orientation: ArrayLike,
    angular_velocity: ArrayLike,
    linear_acceleration: ArrayLike,
    orientation_covariance: ArrayLike | None = None,
    angular_velocity_covariance: ArrayLike | None = None,
    linear_acceleration_covariance: ArrayLike | None = None,
) -> NDArray[np.uint8]:
    """sensor_msgs/msg/Imu; covariances are row-major 3×3 as (9,) or (N, 9).

    REP-145: a covariance whose first element is -1 means "not provided" (e.g. orientation
    from an IMU that has no estimator); pass that explicitly when it applies.
    """
    n, sec, nsec = _times(t_ns)
    records, rows = _imu_layout(frame_id).new_batch(n)
    _stamp(records, sec, nsec)
    _put(records, "orientation", orientation)
    _put(records, "orientation_covariance", orientation_covariance)
    _put(records, "angular_velocity", angular_velocity)
    _put(records, "angular_velocity_covariance", angular_velocity_covariance)
    _put(records, "linear_acceleration", linear_acceleration)
    _put(records, "linear_acceleration_covariance", linear_acceleration_covariance)
    return rows


def encode_pose_stamped(
    t_ns: ArrayLike, frame_id: str, position: ArrayLike, orientation: ArrayLike
) -> NDArray[np.uint8]:
    """geometry_msgs/msg/PoseStamped: position (N,3), orientation xyzw (N,4)."""
    n, sec, nsec = _times(t_ns)
    records, rows = _pose_stamped_layout(frame_id).new_batch(n)
    _stamp(records, sec, nsec)
    _put(records, "position", position)
    _put(records, "orientation", orientation)
    return rows


def encode_vector3_stamped(t_ns: ArrayLike, frame_id: str, vector: ArrayLike) -> NDArray[np.uint8]:
    """geometry_msgs/msg/Vector3Stamped: vector (N,3)."""
    n, sec, nsec = _times(t_ns)
    records, rows = _vector3_stamped_layout(frame_id).new_batch(n)
    _stamp(records, sec, nsec)
    _put(records, "vector", vector)
    return rows


# --------------------------------------------------------------------------------------
# scalar encoders for variable-length messages, and single-message wrappers


def encode_string(data: str) -> bytes:
    """std_msgs/msg/String (any length): one message, because lengths differ per message."""
    raw = data.encode("utf-8")
    if b"\x00" in raw:
        msg = "CDR strings cannot contain NUL bytes"
        raise ValueError(msg)
    return ENCAPSULATION_HEADER + struct.pack("<I", len(raw) + 1) + raw + b"\x00"


string = encode_string


def _one(rows: NDArray[np.uint8]) -> bytes:
    return rows[0].tobytes()


def clock(t_ns: int) -> bytes:
    """One rosgraph_msgs/msg/Clock."""
    return _one(encode_clock([t_ns]))


def odometry(
    t_ns: int,
    frame_id: str,
    child_frame_id: str,
    *,
    position: ArrayLike,
    orientation: ArrayLike,
    linear: ArrayLike,
    angular: ArrayLike,
    pose_covariance: ArrayLike | None = None,
    twist_covariance: ArrayLike | None = None,
) -> bytes:
    """One nav_msgs/msg/Odometry (arguments as :func:`encode_odometry`, 1-D arrays)."""
    return _one(
        encode_odometry(
            [t_ns],
            frame_id=frame_id,
            child_frame_id=child_frame_id,
            position=position,
            orientation=orientation,
            linear=linear,
            angular=angular,
            pose_covariance=pose_covariance,
            twist_covariance=twist_covariance,
        )
    )


def joint_state(
    t_ns: int,
    frame_id: str = "",
    names: Sequence[str] = (),
    *,
    position: ArrayLike | None = None,
    velocity: ArrayLike | None = None,
    effort: ArrayLike | None = None,
) -> bytes:
    """One sensor_msgs/msg/JointState (arguments as :func:`encode_joint_state`)."""
    return _one(
        encode_joint_state(
            [t_ns],
            names=names,
            frame_id=frame_id,
            position=position,
            velocity=velocity,
            effort=effort,
        )
    )


def imu(
    t_ns: int,
    frame_id: str,
    *,
    orientation: ArrayLike,
    angular_velocity: ArrayLike,
    linear_acceleration: ArrayLike,
    orientation_covariance: ArrayLike | None = None,
    angular_velocity_covariance: ArrayLike | None = None,
    linear_acceleration_covariance: ArrayLike | None = None,
) -> bytes:
    """One sensor_msgs/msg/Imu (arguments as :func:`encode_imu`)."""
    return _one(
        encode_imu(
            [t_ns],
            frame_id=frame_id,
            orientation=orientation,
            angular_velocity=angular_velocity,
            linear_acceleration=linear_acceleration,
            orientation_covariance=orientation_covariance,
            angular_velocity_covariance=angular_velocity_covariance,
            linear_acceleration_covariance=linear_acceleration_covariance,
        )
    )


def pose_stamped(t_ns: int, frame_id: str, position: ArrayLike, orientation: ArrayLike) -> bytes:
    """One geometry_msgs/msg/PoseStamped."""
    return _one(
        encode_pose_stamped([t_ns], frame_id=frame_id, position=position, orientation=orientation)
    )


def vector3_stamped(t_ns: int, frame_id: str, vector: ArrayLike) -> bytes:
    """One geometry_msgs/msg/Vector3Stamped."""
    return _one(encode_vector3_stamped([t_ns], frame_id=frame_id, vector=vector))


# --------------------------------------------------------------------------------------
# decoding: the layouts above, read back


class _Cursor:
    """Walks one message's strings and counts (nothing else) to find its layout."""

    def __init__(self, data: bytes | memoryview) -> None:
        self.data = data
        self.pos = 4  # after the encapsulation header; alignment is relative to it

    def _align(self, n: int) -> None:
        self.pos += (-(self.pos - 4)) % n

    def skip(self, nbytes: int, align: int) -> None:
        self._align(align)
        self.pos += nbytes

    def u32(self) -> int:
        self._align(4)
        (value,) = struct.unpack_from("<I", self.data, self.pos)
        self.pos += 4
        if value > len(self.data) - self.pos:  # a corrupt length must not drive a loop
            msg = f"a length of {value} at byte {self.pos - 4} runs past the message"
            raise ValueError(msg)
        return value

    def string(self) -> str:
        n = self.u32()
        raw = bytes(self.data[self.pos : self.pos + n])
        self.pos += n
        if not raw or raw[-1] != 0:
            msg = f"a string ending at byte {self.pos} has no terminating NUL"
            raise ValueError(msg)
        return raw[:-1].decode("utf-8")


def _header_args(c: _Cursor) -> tuple[str]:
    c.skip(8, 4)  # stamp: sec, nanosec
    return (c.string(),)


def _odometry_args(c: _Cursor) -> tuple[str, str]:
    return (*_header_args(c), c.string())


def _joint_state_args(c: _Cursor) -> tuple[str, tuple[str, ...], tuple[int, int, int]]:
    (frame,) = _header_args(c)
    names = tuple(c.string() for _ in range(c.u32()))
    counts = []
    for _ in range(3):  # position, velocity, effort
        k = c.u32()
        if k:  # CDR aligns the elements, and an empty sequence has none
            c.skip(8 * k, 8)
        counts.append(k)
    return frame, names, (counts[0], counts[1], counts[2])


_LAYOUT_ARGS = {
    "rosgraph_msgs/msg/Clock": lambda c: (),
    "nav_msgs/msg/Odometry": _odometry_args,
    "sensor_msgs/msg/JointState": _joint_state_args,
    "sensor_msgs/msg/Imu": _header_args,
    "geometry_msgs/msg/PoseStamped": _header_args,
    "geometry_msgs/msg/Vector3Stamped": _header_args,
}


def layout_args(msgtype: str, data: bytes | memoryview) -> tuple:
    """The constant strings and sequence lengths of one message: its layout's arguments
    (``(frame_id, child_frame_id)`` for Odometry, ``(frame_id, names, counts)`` for
    JointState, ``(frame_id,)`` for the other stamped types, ``()`` for Clock).

    Raises ValueError for a type without a fixed layout or bytes that are not its CDR.
    """
    walk = _LAYOUT_ARGS.get(msgtype)
    if walk is None:
        msg = f"no array decoder for {msgtype}"
        raise ValueError(msg)
    if bytes(data[:2]) != ENCAPSULATION_HEADER[:2]:
        msg = f"{msgtype}: not little-endian CDR (encapsulation {bytes(data[:4]).hex()})"
        raise ValueError(msg)
    try:
        return walk(_Cursor(data))
    except (struct.error, ValueError) as err:  # UnicodeDecodeError is a ValueError
        msg = f"{msgtype}: malformed CDR message: {err}"
        raise ValueError(msg) from err


def layout_of(msgtype: str, data: bytes | memoryview) -> CdrLayout:
    """The :class:`CdrLayout` (the encoders' own) that one message of ``msgtype`` has."""
    args = layout_args(msgtype, data)  # (raises for a type without a layout)
    return LAYOUTS[msgtype](*args)


def _gather(buf: NDArray[np.uint8], offsets: NDArray[np.int64], cols: NDArray[np.int64],
            ) -> NDArray[np.uint8]:
    """Bytes ``cols`` of each message (``offsets``) as an ``(n, len(cols))`` matrix."""
    return buf[offsets[:, None] + cols]


class Columns(Mapping[str, np.ndarray]):
    """The fields of one topic's messages, each decoded when first asked for.

    Why lazy: the report reads four of Odometry's six fields, and the two covariances it
    skips are 576 of a message's 724 bytes; gathering the bytes of every message is most of
    the decoding cost, so only the asked-for ones are gathered.
    """

    def __init__(self, n: int, buf: NDArray[np.uint8],
                 groups: list[tuple[NDArray[np.int64], NDArray[np.int64], CdrLayout]]) -> None:
        self._n = n
        self._buf = buf
        self._groups = groups  # (message indices, their offsets, their layout)
        self._keys = ["stamp"] if groups else []
        for _, _, lay in groups:
            self._keys += [k for k in lay.offsets if k not in ("sec", "nanosec", *self._keys)]
        self._done: dict[str, np.ndarray] = {}

    def __len__(self) -> int:
        return len(self._keys)

    def __iter__(self) -> Iterator[str]:
        return iter(self._keys)

    def __contains__(self, name: object) -> bool:
        return name in self._keys

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self._done:
            if name not in self._keys:
                raise KeyError(name)
            self._done[name] = self._stamp() if name == "stamp" else self._field(name)
        return self._done[name]

    def _stamp(self) -> NDArray[np.int64]:
        out = np.zeros(self._n, np.int64)
        for idx, offs, lay in self._groups:
            at = lay.offsets["sec"]  # sec (int32) and nanosec (uint32) are adjacent
            raw = _gather(self._buf, offs, np.arange(at, at + 8))
            sec = raw[:, :4].copy().view("<i4")[:, 0].astype(np.int64)
            out[idx] = sec * _NS_PER_S + raw[:, 4:].copy().view("<u4")[:, 0]
        return out

    def _field(self, name: str) -> NDArray[np.float64]:
        parts = []
        for idx, offs, lay in self._groups:
            if name not in lay.offsets:
                continue
            sub = lay.dtype.fields[name][0]  # e.g. ('<f8', (3,))
            count = sub.shape[0] if sub.shape else 1
            at = lay.offsets[name]
            raw = _gather(self._buf, offs, np.arange(at, at + sub.itemsize))
            parts.append((idx, raw.view(sub.base).reshape(len(idx), count)))
        if len(parts) == 1 and len(parts[0][0]) == self._n:
            return parts[0][1].astype(np.float64, copy=False)  # one layout: rows in order
        width = max(v.shape[1] for _, v in parts)
        out = np.full((self._n, width), np.nan)
        for idx, v in parts:
            out[idx, : v.shape[1]] = v
        return out


def decode_arrays(
    msgtype: str, buf: NDArray[np.uint8], offsets: ArrayLike, sizes: ArrayLike
) -> Columns:
    """The numeric fields of N messages of ``msgtype``: message ``i`` is
    ``buf[offsets[i] : offsets[i] + sizes[i]]``.

    A mapping of ``stamp`` (header stamp, or Clock's clock, int64 ns, (N,)) and each numeric
    field of the type's :class:`CdrLayout` as float64 ``(N, count)`` (Odometry's twist is
    ``linear``/``angular``); a JointState sequence empty in every message is absent. Fields
    are decoded when first read (:class:`Columns`).

    The first message not yet placed names a layout; every message whose constant bytes
    (header, strings, counts) equal that layout's template has exactly it; the rest repeat
    this with their own layout. Where layouts differ in a sequence's length the field is as
    wide as the widest, NaN-padded (NaN too where a message leaves it empty). Up to 3
    trailing padding bytes are accepted; a message that does not fit raises ValueError
    naming the type and the message.
    """
    offsets = np.asarray(offsets, dtype=np.int64)
    sizes = np.asarray(sizes, dtype=np.int64)
    buf = np.ascontiguousarray(buf, dtype=np.uint8)
    view = memoryview(buf)
    n = len(offsets)
    groups: list[tuple[NDArray[np.int64], NDArray[np.int64], CdrLayout]] = []
    left = np.arange(n)
    while len(left):
        first = int(left[0])
        o, s = int(offsets[first]), int(sizes[first])
        lay = layout_of(msgtype, view[o : o + s])
        fits = (sizes[left] >= lay.size) & (sizes[left] <= lay.size + 3)
        if not fits[0]:
            msg = f"{msgtype} message {first}: {s} bytes, its layout has {lay.size}"
            raise ValueError(msg)
        cand = left[fits]
        const = np.flatnonzero(lay.const_mask)
        same = (_gather(buf, offsets[cand], const) == lay.template[const]).all(axis=1)
        if not same[0]:  # its own layout does not reproduce it: not CDR of this type
            msg = f"{msgtype} message {first} is not the CDR its strings describe"
            raise ValueError(msg)
        idx = cand[same]
        groups.append((idx, offsets[idx], lay))
        placed = np.zeros(n, bool)
        placed[idx] = True
        left = left[~placed[left]]
    return Columns(n, buf, groups)


def decode_string(data: bytes | memoryview) -> str:
    """The text of one std_msgs/msg/String (not valid UTF-8 is replaced, not raised)."""
    (n,) = struct.unpack_from("<I", data, 4)
    return bytes(data[8 : 8 + max(n - 1, 0)]).decode("utf-8", errors="replace")
