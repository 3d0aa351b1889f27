"""Reading bags back: every message via rosbags, or one topic's fields as numpy arrays.

Why two entry points: :func:`read_bag` is the general, typed view (rosbags ``AnyReader``, which
rebuilds every type — RunRecord included — from the schemas stored in the bag, so old bags stay
readable after the definitions change). Analysis, though, wants e.g. 30,000 odometry samples
as arrays, and decoding them one object at a time costs ~10 µs each; :func:`read_topic_arrays`
instead recognises the fixed byte layout (the same :class:`~crazyflie_sil.bag.cdr.CdrLayout`
the encoders use), checks that every message really has it, and takes each field as one
strided view. Messages that do not fit (other writers, changing strings) are decoded one by
one, so the result is the same either way.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from rosbags.highlevel import AnyReader

from . import cdr
from .types import typestore

__all__ = ["read_bag", "read_raw", "read_run_records", "read_topic_arrays"]


def _reader(path: str | Path) -> AnyReader:
    # default_typestore only matters for bags without stored definitions.
    return AnyReader([Path(path)], default_typestore=typestore())


def read_bag(
    path: str | Path, topics: Iterable[str] | None = None
) -> Iterator[tuple[str, int, object]]:
    """Yield ``(topic, log_time_ns, message)`` in log-time order (optionally some topics)."""
    wanted = None if topics is None else set(topics)
    with _reader(path) as reader:
        conns = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for conn, t, raw in reader.messages(connections=conns):
            yield conn.topic, t, reader.deserialize(raw, conn.msgtype)


def read_raw(path: str | Path, topic: str) -> tuple[str, NDArray[np.int64], list[bytes]]:
    """``(msgtype, log times, raw CDR messages)`` of one topic, in log-time order."""
    with _reader(path) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        if not conns:
            known = sorted({c.topic for c in reader.connections})
            msg = f"topic {topic!r} not in bag {path}; topics: {', '.join(known)}"
            raise KeyError(msg)
        times: list[int] = []
        raws: list[bytes] = []
        for _, t, raw in reader.messages(connections=conns):
            times.append(t)
            raws.append(bytes(raw))
    return conns[0].msgtype, np.array(times, dtype=np.int64), raws


def read_run_records(path: str | Path) -> list[object]:
    """All ``crazyflie_sil/msg/RunRecord`` messages in the bag (start, and end if closed)."""
    with _reader(path) as reader:
        conns = [c for c in reader.connections if c.msgtype == "crazyflie_sil/msg/RunRecord"]
        return [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(conns)]


# --------------------------------------------------------------------------------------
# arrays


def _stamp(sec: NDArray, nsec: NDArray) -> NDArray[np.int64]:
    return sec.astype(np.int64) * 1_000_000_000 + nsec.astype(np.int64)


def _layout_of(msgtype: str, first: Any) -> cdr.CdrLayout | None:
    """The layout the first message implies (its strings and sequence lengths)."""
    make = cdr.LAYOUTS.get(msgtype)
    if make is None:
        return None
    if msgtype == "rosgraph_msgs/msg/Clock":
        return make()
    frame = first.header.frame_id
    if msgtype == "nav_msgs/msg/Odometry":
        return make(frame, first.child_frame_id)
    if msgtype == "sensor_msgs/msg/JointState":
        counts = (len(first.position), len(first.velocity), len(first.effort))
        return make(frame, tuple(first.name), counts)
    return make(frame)


def _fields_fast(raws: list[bytes], layout: cdr.CdrLayout) -> np.ndarray | None:
    """Structured view of all messages if each has exactly ``layout``; else None."""
    if any(len(r) < layout.size for r in raws):
        return None
    # rmw may add up to 3 padding bytes at the end; identical lengths let us stack them.
    lengths = {len(r) for r in raws}
    if len(lengths) != 1:
        return None
    width = lengths.pop()
    rows = np.frombuffer(b"".join(raws), np.uint8).reshape(len(raws), width)[:, : layout.size]
    mask = layout.const_mask
    if not (rows[:, mask] == layout.template[mask]).all():
        return None
    return np.ascontiguousarray(rows).reshape(-1).view(layout.dtype)


def _from_records(msgtype: str, rec: np.ndarray) -> dict[str, np.ndarray]:
    if msgtype == "rosgraph_msgs/msg/Clock":
        return {"clock": _stamp(rec["sec"], rec["nanosec"])}
    out: dict[str, np.ndarray] = {"stamp": _stamp(rec["sec"], rec["nanosec"])}
    names = [n for n in rec.dtype.names if n not in ("sec", "nanosec")]
    for name in names:
        out[name] = np.array(rec[name], dtype=np.float64)
    if msgtype == "nav_msgs/msg/Odometry":
        out["velocity"] = out.pop("linear")
        out["angular_velocity"] = out.pop("angular")
    if msgtype == "sensor_msgs/msg/JointState":
        for name in ("position", "velocity", "effort"):
            if name not in out:
                out[name] = np.zeros((len(rec), 0))
            elif out[name].ndim == 1:
                out[name] = out[name][:, None]
    return out


def _xyz(v: Any) -> list[float]:
    return [v.x, v.y, v.z]


def _xyzw(q: Any) -> list[float]:
    return [q.x, q.y, q.z, q.w]


def _from_objects(msgtype: str, msgs: list[Any]) -> dict[str, np.ndarray]:
    """Slow path: the same dictionary built from decoded message objects."""

    def stamp(m: Any) -> int:
        s = m.header.stamp
        return s.sec * 1_000_000_000 + s.nanosec

    def arr(values: list, width: int) -> np.ndarray:
        return np.array(values, dtype=np.float64).reshape(len(values), width)

    if msgtype == "rosgraph_msgs/msg/Clock":
        ns = [m.clock.sec * 1_000_000_000 + m.clock.nanosec for m in msgs]
        return {"clock": np.array(ns, dtype=np.int64)}
    out: dict[str, np.ndarray] = {"stamp": np.array([stamp(m) for m in msgs], dtype=np.int64)}
    if msgtype == "nav_msgs/msg/Odometry":
        out["position"] = arr([_xyz(m.pose.pose.position) for m in msgs], 3)
        out["orientation"] = arr([_xyzw(m.pose.pose.orientation) for m in msgs], 4)
        out["pose_covariance"] = arr([m.pose.covariance for m in msgs], 36)
        out["velocity"] = arr([_xyz(m.twist.twist.linear) for m in msgs], 3)
        out["angular_velocity"] = arr([_xyz(m.twist.twist.angular) for m in msgs], 3)
        out["twist_covariance"] = arr([m.twist.covariance for m in msgs], 36)
    elif msgtype == "sensor_msgs/msg/JointState":
        for name in ("position", "velocity", "effort"):
            rows = [list(getattr(m, name)) for m in msgs]
            width = len(rows[0]) if rows else 0
            if any(len(r) != width for r in rows):
                msg = f"JointState.{name} changes length within the topic"
                raise ValueError(msg)
            out[name] = arr(rows, width)
    elif msgtype == "sensor_msgs/msg/Imu":
        out["orientation"] = arr([_xyzw(m.orientation) for m in msgs], 4)
        out["angular_velocity"] = arr([_xyz(m.angular_velocity) for m in msgs], 3)
        out["linear_acceleration"] = arr([_xyz(m.linear_acceleration) for m in msgs], 3)
        for name in ("orientation", "angular_velocity", "linear_acceleration"):
            out[f"{name}_covariance"] = arr([getattr(m, f"{name}_covariance") for m in msgs], 9)
    elif msgtype == "geometry_msgs/msg/PoseStamped":
        out["position"] = arr([_xyz(m.pose.position) for m in msgs], 3)
        out["orientation"] = arr([_xyzw(m.pose.orientation) for m in msgs], 4)
    elif msgtype == "geometry_msgs/msg/Vector3Stamped":
        out["vector"] = arr([_xyz(m.vector) for m in msgs], 3)
    return out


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
    msgtype, times, raws = read_raw(path, topic)
    result: dict[str, object] = {"t": times, "msgtype": msgtype}
    if not raws:
        return result
    store = typestore()
    if msgtype not in cdr.LAYOUTS:
        with _reader(path) as reader:  # the bag's own definitions, e.g. for RunRecord
            result["messages"] = [reader.deserialize(r, msgtype) for r in raws]
        return result
    first: Any = store.deserialize_cdr(raws[0], msgtype)
    layout = _layout_of(msgtype, first)
    rec = _fields_fast(raws, layout) if layout is not None else None
    if rec is not None:
        result.update(_from_records(msgtype, rec))
    else:
        result.update(_from_objects(msgtype, [store.deserialize_cdr(r, msgtype) for r in raws]))
    if msgtype == "sensor_msgs/msg/JointState":
        result["names"] = list(first.name)
    return result
