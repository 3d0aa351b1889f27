"""Bag or real-flight CSV → :class:`FlightData`, typed arrays the metrics and figures use.

Why arrays and not messages: a 60 s run holds ≈300,000 messages, and deserialising them one by
one (≈10–50 µs each) would take longer than the whole report budget (5 s). The bytes and the
arrays come from the bag layer: :func:`crazyflie_sil.bag.reader.read_raw` reads the wanted
topics in one pass (a file cut short by SIGKILL, with no footer and no ``metadata.yaml``, is
read up to the cut), and :meth:`~crazyflie_sil.bag.reader.RawTopic.arrays` decodes a topic
with the same CDR layouts the encoders write. This module only maps topics to fields.

Conventions of the result: times in s of simulated time (bag log time), quaternions ``w, x, y,
z`` (the project's order, ``model/frames.py``), Odometry twist in the body frame as recorded.
"""

from __future__ import annotations

import csv
import dataclasses
import functools
import math
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from crazyflie_sil import yamlio
from crazyflie_sil.bag.cdr import decode_string
from crazyflie_sil.bag.reader import RawTopic, read_raw
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.streams import SETPOINT_JOINTS, STREAMS
from crazyflie_sil.topics import (
    ODOMETRY,
    POSE_STAMPED,
    RUN_RECORD,
    STRING,
    Topics,
)

__all__ = [
    "FlightData",
    "OdomSeries",
    "Series",
    "StatusEvent",
    "load_bag",
    "load_csv",
    "load_flight",
]


# ------------------------------------------------------------------------------------------
# typed containers


@dataclass
class Series:
    """Samples ``v`` (N, k) at times ``t`` (N,) in s."""

    t: np.ndarray
    v: np.ndarray

    def __len__(self) -> int:
        return len(self.t)

    @staticmethod
    def empty(k: int) -> Series:
        return Series(np.zeros(0), np.zeros((0, k)))


@dataclass
class OdomSeries:
    """nav_msgs/Odometry as arrays: pose in ``world``, twist in the body frame."""

    t: np.ndarray            # (N,) s
    position: np.ndarray     # (N, 3) m, world
    orientation: np.ndarray  # (N, 4) w, x, y, z, body → world
    linear: np.ndarray       # (N, 3) m/s, body frame (NaN where unknown, e.g. a CSV)
    angular: np.ndarray      # (N, 3) rad/s, body frame

    def __len__(self) -> int:
        return len(self.t)


@dataclass(frozen=True)
class StatusEvent:
    """One flight_status message (JSON ``{"status","waypoint","of","t"}``)."""

    t: float
    status: str
    waypoint: int | None
    of: int | None


@dataclass
class FlightData:
    """One flight, from a bag or a CSV; a stream that was not recorded is ``None``."""

    source: Path
    kind: str                                 # "bag" or "csv"
    truth: OdomSeries | None = None           # ground_truth/odom
    estimate: OdomSeries | None = None        # odom (a CSV's stateEstimate goes here)
    setpoint: Series | None = None            # cmd_position: x, y, z, yaw (rad)
    motors: Series | None = None              # PWM counts m1..m4
    rotor_speed: Series | None = None         # rad/s m1..m4
    rotor_thrust: Series | None = None        # N m1..m4
    velocity_sp: Series | None = None         # world m/s
    attitude_sp: Series | None = None         # rad roll, pitch, yaw (ZYX)
    rate_sp: Series | None = None             # rad/s body
    #: every vector column the stream table loads (``streams.Stream.load``) by name — the
    #: typed ones above too, and e.g. ``thrust`` (control.thrust, PWM counts)
    series: dict[str, Series] = field(default_factory=dict)
    status: list[StatusEvent] = field(default_factory=list)
    #: a sequence plan's ``events``: one dict per command the drone handled (``t`` in s,
    #: ``command``, ``args``, ``accepted``, ``reason``, ``planner``, ``plan_t``)
    events: list[dict[str, Any]] = field(default_factory=list)
    run_start: dict[str, Any] | None = None   # RunRecord fields + "config" (parsed YAML)
    run_end: dict[str, Any] | None = None     # RunRecord fields + "result" (parsed YAML)
    file_complete: bool = True                # False: MCAP without footer (read up to the cut)
    notes: list[str] = field(default_factory=list)

    @property
    def complete_bag(self) -> bool:
        """A bag is complete when its end-of-run record survived (i.e. it was closed)."""
        return self.kind == "bag" and self.run_end is not None

    @property
    def position(self) -> OdomSeries | None:
        """What physically happened: ground truth if recorded, else the estimate."""
        return self.truth if self.truth is not None and len(self.truth) else self.estimate

    @property
    def config(self) -> dict[str, Any]:
        """The run's full configuration (``{"run": ..., "plan": ...}``), ``{}`` if unknown."""
        for rec in (self.run_start, self.run_end):
            if rec and isinstance(rec.get("config"), dict):
                return rec["config"]
        return {}

    @property
    def plan(self) -> dict[str, Any] | None:
        plan = self.config.get("plan")
        return plan if isinstance(plan, dict) and plan.get("waypoints") else None

    @property
    def is_sequence(self) -> bool:
        """True for a sequence plan's run (its run record's plan has ``sequence``)."""
        plan = self.config.get("plan")
        return isinstance(plan, dict) and "sequence" in plan


# ------------------------------------------------------------------------------------------
# topics → fields


def _quat_wxyz(xyzw: np.ndarray) -> np.ndarray:
    return xyzw[:, [3, 0, 1, 2]]


def _odom(raw: RawTopic) -> OdomSeries:
    cols = raw.arrays()
    t = raw.t_ns * 1e-9
    return OdomSeries(t, cols["position"], _quat_wxyz(cols["orientation"]), cols["linear"],
                      cols["angular"])


def _yaw_of(q_wxyz: np.ndarray) -> np.ndarray:
    w, x, y, z = q_wxyz.T
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def _run_record(data: bytes) -> dict[str, Any]:
    from crazyflie_sil.bag.runrecord import decode_run_record

    rec = decode_run_record(data)
    out: dict[str, Any] = dict(rec.__dict__)
    for key, src in (("config", rec.config_yaml), ("result", rec.result_yaml)):
        try:
            out[key] = _machine_yaml(src) if src else None
        except yaml.YAMLError:
            out[key] = None
    return out


@functools.lru_cache(maxsize=4)
def _machine_yaml(src: str) -> Any:
    """A run record's YAML, which this package wrote (JSON, or YAML in older bags: see
    ``yamlio.dump_record``); the start and end records' identical config parsed once."""
    return yamlio.load_record(src)


_MODE_COLUMNS = tuple(SETPOINT_JOINTS.index(f"mode.{a}") for a in ("x", "y", "z", "yaw"))


def _mask_non_absolute(data: FlightData) -> None:
    """A sequence plan's ``cmd_position`` carries the setpoint's position and yaw whatever
    its modes: where ``controller/setpoint`` says an axis was not absolute (a velocity or
    attitude stream, motors off), that axis of ``data.setpoint`` becomes NaN, so that the
    figures and the tracking error show only what was commanded."""
    full = data.series.get("setpoint_full")
    sp = data.setpoint
    if full is None or sp is None or full.v.shape[0] != sp.v.shape[0] \
            or not np.array_equal(full.t, sp.t) or full.v.shape[1] != len(SETPOINT_JOINTS):
        return
    v = sp.v.copy()
    for j, col in enumerate(_MODE_COLUMNS):
        v[full.v[:, col] != 1.0, j] = np.nan  # stab_mode_t: 1 = absolute
    data.setpoint = Series(sp.t, v)


def _find_namespace(names: set[str]) -> str:
    for name in names:
        if name.endswith("/ground_truth/odom"):
            return name[: -len("/ground_truth/odom")].strip("/")
    for name in names:
        if name.endswith("/run_record"):
            return name[: -len("/run_record")].strip("/")
    return "cf1"


#: the topics the report reads (``/clock`` and ``imu`` are the bulk it does not need), from
#: the stream table: a stream's ``load`` names the FlightData series each message slot fills
_LOADED = tuple(s for s in STREAMS if s.load)
_SUFFIXES = tuple("/" + s.topic.lstrip("/") for s in _LOADED)


_TYPED_SERIES = {f.name for f in dataclasses.fields(FlightData)}


def _wanted(topic: str) -> bool:
    return topic.endswith(_SUFFIXES)


def load_bag(path: Path | str, arg: str = "BAG") -> FlightData:
    """Read a recorded run (rosbag2 directory, or its ``.mcap`` file) into arrays.

    ``arg`` names the command-line argument in errors (``BAG`` or ``--compare``).
    """
    path = Path(path)
    if not path.exists():
        raise ConfigError(arg, f"no such bag: {path}")
    raw_all, complete, notes = read_raw(path, _wanted, arg=arg)
    ns = _find_namespace(set(raw_all))
    tp = Topics(ns)
    data = FlightData(source=path, kind="bag", file_complete=complete, notes=list(notes))

    def get(name: str, msgtype: str) -> RawTopic | None:
        raw = raw_all.get(name)
        if raw is None or not len(raw):
            return None
        if raw.msgtype and raw.msgtype != msgtype:
            data.notes.append(f"{name} has type {raw.msgtype}, expected {msgtype}: ignored")
            return None
        raw.msgtype = msgtype
        return raw

    if (raw := get(tp.ground_truth_odom, ODOMETRY)) is not None:
        data.truth = _odom(raw)
    if (raw := get(tp.odom, ODOMETRY)) is not None:
        data.estimate = _odom(raw)
    if (raw := get(tp.cmd_position, POSE_STAMPED)) is not None:
        cols = raw.arrays()
        yaw = _yaw_of(_quat_wxyz(cols["orientation"]))
        data.setpoint = Series(raw.t_ns * 1e-9,
                               np.column_stack([cols["position"], yaw]))
    for stream in _LOADED:  # the vector columns (the whole-message ones: above and below)
        slots = [(slot, name) for slot, name in stream.load if slot != "*"]
        if not slots or (raw := get(stream.absolute(ns), stream.msgtype)) is None:
            continue
        cols = raw.arrays()
        t = raw.t_ns * 1e-9
        for slot, name in slots:
            if slot in cols:
                data.series[name] = Series(t, cols[slot])
                if name in _TYPED_SERIES:
                    setattr(data, name, data.series[name])
    if (raw := get(tp.flight_status, STRING)) is not None:
        import json

        for t_ns, msg in zip(raw.t_ns.tolist(), raw.messages(), strict=True):
            text = decode_string(msg)
            try:
                obj = json.loads(text)
            except ValueError:
                obj = {"status": text}
            data.status.append(StatusEvent(t_ns * 1e-9, str(obj.get("status", "")),
                                           obj.get("waypoint"), obj.get("of")))
    if (raw := get(tp.events, STRING)) is not None:
        import json

        for t_ns, msg in zip(raw.t_ns.tolist(), raw.messages(), strict=True):
            try:
                obj = json.loads(decode_string(msg))
            except ValueError:
                continue
            if isinstance(obj, dict):
                data.events.append({**obj, "t": obj.get("t", t_ns * 1e-9)})
    _mask_non_absolute(data)
    if (raw := get(tp.run_record, RUN_RECORD)) is not None:
        for msg in raw.messages():
            try:
                rec = _run_record(msg)
            except (ValueError, struct.error, UnicodeDecodeError) as exc:
                data.notes.append(f"unreadable run record: {exc}")
                continue
            if rec["phase"] == "start":
                data.run_start = rec
            elif rec["phase"] == "end":
                data.run_end = rec
    if data.position is None:
        raise ConfigError(arg, f"{path} has neither {tp.ground_truth_odom} nor {tp.odom}: "
                          "nothing to report")
    if data.run_end is None:
        data.notes.append("no end-of-run record: the bag is incomplete (truncated or "
                          "salvaged); times are recomputed from the recorded streams")
    return data


# ------------------------------------------------------------------------------------------
# real-flight CSV

CSV_COLUMNS = ("t", "x", "y", "z")


def load_csv(path: Path | str) -> FlightData:
    """A real flight logged with cflib: columns ``t, x, y, z`` (s, m), optional ``yaw`` (deg).

    ``stateEstimate.x`` etc. are accepted as column names too (cflib's log variable names).
    Errors name the problem: a missing column, a non-numeric cell, a time that does not
    strictly increase.
    """
    path = Path(path)
    src = str(path)
    if not path.is_file():
        raise ConfigError("--compare", f"no such file: {path}")
    try:
        with path.open(newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except UnicodeError as exc:
        raise ConfigError("--compare", f"not a UTF-8 text CSV ({exc.reason})", src) from exc
    except (csv.Error, OSError) as exc:
        raise ConfigError("--compare", f"cannot read the CSV: {exc}", src) from exc
    rows = [r for r in rows if r and any(c.strip() for c in r) and not r[0].startswith("#")]
    if not rows:
        raise ConfigError("columns", "empty file: expected a header t, x, y, z", src)
    # cflib's log variable names are accepted; its ``timestamp`` (ms) is not, on purpose:
    # the time column must be ``t`` in seconds, so a unit is never guessed
    header = [c.strip().removeprefix("stateEstimate.").lower() for c in rows[0]]
    missing = [c for c in CSV_COLUMNS if c not in header]
    if missing:
        raise ConfigError(missing[0], f"missing column {missing[0]!r} (the file has "
                          f"{', '.join(header) or 'no columns'}; need t, x, y, z, optional yaw)",
                          src)
    names = [*CSV_COLUMNS] + (["yaw"] if "yaw" in header else [])
    cols = {c: header.index(c) for c in names}
    values = np.empty((len(rows) - 1, len(names)))
    for i, row in enumerate(rows[1:]):
        for j, name in enumerate(names):
            k = cols[name]
            try:
                values[i, j] = float(row[k])
            except (IndexError, ValueError):
                cell = row[k] if k < len(row) else "<missing>"
                raise ConfigError(name, f"row {i + 2}: not a number: {cell!r}", src) from None
            if not math.isfinite(values[i, j]):
                raise ConfigError(name, f"row {i + 2}: not finite: {row[k]!r}", src)
    if len(values) < 2:
        raise ConfigError("t", f"need at least 2 samples, got {len(values)}", src)
    t = values[:, 0]
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if bad.size:
        i = int(bad[0])
        raise ConfigError("t", f"time is not strictly increasing: row {i + 3} has t = "
                          f"{t[i + 1]:g} s after t = {t[i]:g} s", src)
    pos = values[:, 1:4]
    yaw = np.deg2rad(values[:, 4]) if "yaw" in names else np.zeros(len(t))
    quat = np.column_stack([np.cos(yaw / 2), np.zeros_like(yaw), np.zeros_like(yaw),
                            np.sin(yaw / 2)])
    nan3 = np.full((len(t), 3), np.nan)
    est = OdomSeries(t.copy(), pos, quat, nan3, nan3.copy())
    return FlightData(source=path, kind="csv", estimate=est,
                      notes=[] if "yaw" in names else ["CSV has no yaw column"])


def load_flight(path: Path | str, arg: str = "BAG") -> FlightData:
    """A bag (directory or ``.mcap``) or a real-flight ``.csv``, chosen by what ``path`` is."""
    path = Path(path)
    if path.suffix.lower() == ".csv":
        return load_csv(path)
    return load_bag(path, arg)
