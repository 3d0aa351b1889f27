"""Recording on the fast path: one telemetry record per tick, whole blocks into the bag.

Serialising ~12 messages per tick one by one would cost more than the simulation itself, so
each tick's values are one record of :data:`crazyflie_sil.streams.TELEMETRY` (a structured
dtype declared by the stream table), packed into a preallocated block (one ``struct`` call
per tick, the cheapest way measured); every ``FLUSH_TICKS`` ticks (1 s of simulated time)
the block is encoded to CDR vectorised, stream by stream as the table declares, and written
as one batch per topic (``bag.writer.BagWriter.write_many``). At most one block is lost if
the process is killed; every normal end closes the bag.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from crazyflie_sil import __version__, yamlio
from crazyflie_sil.bag import cdr
from crazyflie_sil.bag.writer import BagWriter
from crazyflie_sil.config import RunConfig
from crazyflie_sil.flight.plan import FlightPlan
from crazyflie_sil.flight.sequence import SequencePlan
from crazyflie_sil.model.frames import euler_to_quat
from crazyflie_sil.sensing.estimator import imu_specific_force_many
from crazyflie_sil.sim.timing import timing
from crazyflie_sil.streams import (
    CONVERSIONS,
    POSITION_TICK,
    STREAMS,
    TELEMETRY,
    Stream,
    cdr_layout,
    telemetry_fields,
)
from crazyflie_sil.topics import Topics

FLUSH_TICKS = 500  # 1 s of sim time: at most that is lost on SIGKILL (design.md §6)
_RAD = math.pi / 180.0


def run_record_fields(cfg: RunConfig, plan: FlightPlan, phase: str,
                      result: dict[str, Any] | None = None) -> dict[str, Any]:
    """The RunRecord message fields (msg_defs/RunRecord.msg) for the start or end of a run."""
    config = {"run": cfg.to_dict(), "plan": plan.to_dict()}
    return {
        "phase": phase,
        "package_version": __version__,
        "firmware_variant": cfg.firmware_variant,
        "profile": cfg.profile,
        "plan": plan.name,
        "seed": cfg.seed,
        "config_yaml": yamlio.dump_record(config),
        "result_yaml": yamlio.dump_record(result) if result else "",
    }


def bag_custom_data(cfg: RunConfig, plan: FlightPlan) -> dict[str, str]:
    """The run's identity in ``metadata.yaml`` (custom_data), readable without decoding."""
    return {
        "crazyflie_sil.version": __version__,
        "crazyflie_sil.seed": str(cfg.seed),
        "crazyflie_sil.firmware_variant": cfg.firmware_variant,
        "crazyflie_sil.profile": cfg.profile,
        "crazyflie_sil.plan": plan.name,
    }


def _struct_format(dtype: np.dtype) -> str:
    """The ``struct`` format that packs one record of ``dtype`` (its padding included)."""
    fmt, pos = ["<"], 0
    codes = {"<i8": "q", "|b1": "?", "<f8": "d"}
    for name in sorted(dtype.names, key=lambda n: dtype.fields[n][1]):
        sub, off = dtype.fields[name][:2]
        if off > pos:
            fmt.append(f"{off - pos}x")
        base, shape = (sub.base, sub.shape) if sub.shape else (sub, ())
        count = shape[0] if shape else 1
        fmt.append(f"{count if count > 1 else ''}{codes[base.str]}")
        pos = off + sub.itemsize
    if dtype.itemsize > pos:
        fmt.append(f"{dtype.itemsize - pos}x")
    return "".join(fmt)


_PACK = struct.Struct(_struct_format(TELEMETRY))
assert _PACK.size == TELEMETRY.itemsize
_FIELDS = telemetry_fields()


def _make_packer(log: TickLog) -> Callable[..., None]:
    """``tick(k, position_tick, *, <every TELEMETRY field>)`` bound to ``log``'s block.

    Why generated: one ``struct`` call with every value spread in dtype order is the
    cheapest way to pack a record, and only code that spells the fields out does that (a
    loop over the fields costs about 40 % more per tick of the pure-Python loop). The
    source is built from :data:`TELEMETRY`'s field names, so a new field needs no edit here.
    """
    args, spread = [], []
    for name, width in _FIELDS:
        args.append(name)
        nan = "_NAN" if width == 1 else f"_NAN{width}"
        spread.append(f"({name} if {name} is not None else {nan})" if width == 1
                      else f"*({name} if {name} is not None else {nan})")
    src = (f"def tick(k, position_tick, *, {', '.join(args)}):\n"
           f"    _pack(_buf, log._n * _size, k, position_tick, {', '.join(spread)})\n"
           f"    log._n += 1\n"
           f"    if log._n >= _flush_ticks:\n"
           f"        log.flush()\n")
    env: dict[str, Any] = {"_pack": _PACK.pack_into, "_buf": log._buf, "log": log,
                           "_size": TELEMETRY.itemsize, "_flush_ticks": FLUSH_TICKS,
                           "_NAN": math.nan}
    env.update({f"_NAN{w}": (math.nan,) * w for _, w in _FIELDS if w > 1})
    exec(src, env)  # noqa: S102 - source built from the dtype's field names only
    return env["tick"]


class BlockEncoder:
    """Telemetry records → every per-tick stream's CDR messages, block by block.

    The conversions (``streams.CONVERSIONS``) use the same operations a node uses per
    message, so the values are bit-identical; the IMU's Δv needs the world velocity of the
    tick before each block, which this keeps.
    """

    def __init__(self, namespace: str, dt: float, gravity: float) -> None:
        self.topics = Topics(namespace)
        self.dt, self.gravity = dt, gravity
        self.dt_ns = timing(dt).dt_ns
        base = self.topics.base_frame
        self.streams = [(s, cdr_layout(s, base)) for s in STREAMS.recorded(graph=False)
                        if s.per_tick]
        self._vw_prev: np.ndarray | None = None  # world velocity of the tick before the block
        self._convert: dict[str, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
            "": lambda v, rows: v,
            "xyzw": lambda v, rows: v[:, [1, 2, 3, 0]],
            "firmware_angles": _firmware_angles,
            "setpoint_xyz": lambda v, rows: v[:, 0:3],
            "setpoint_yaw": _setpoint_yaw,
            "specific_force": self._specific_force,
        }
        assert set(self._convert) == set(CONVERSIONS)

    def _specific_force(self, vw: np.ndarray, rows: np.ndarray) -> np.ndarray:
        return imu_specific_force_many(rows["quaternion"], vw, self._vw_prev, self.dt,
                                       self.gravity)

    def encode(self, rows: np.ndarray) -> list[tuple[Stream, np.ndarray, np.ndarray]]:
        """``(stream, t_ns, (N, size) uint8)`` per stream, in recording order."""
        out = []
        if not len(rows):
            return out
        pos_rows: np.ndarray | None = None
        for stream, layout in self.streams:
            block = rows
            if stream.rate == POSITION_TICK:
                if pos_rows is None:
                    pos_rows = rows[rows["position_tick"]]
                block = pos_rows
                if not len(block):
                    continue
            t = block["k"].astype(np.int64) * self.dt_ns
            sec, nsec = cdr.split_stamp(t)
            records, data = layout.new_batch(len(block))
            if "sec" in layout.offsets:
                records["sec"] = sec
                records["nanosec"] = nsec
            for f in stream.fields:
                values = block[f.name]
                if values.ndim == 1:
                    values = values[:, None]
                records[f.slot] = self._convert[f.convert](values, block)
            out.append((stream, t, data))
        self._vw_prev = rows["velocity_world"][-1].copy()  # Δv of the next block's first tick
        return out


def _firmware_angles(v: np.ndarray, rows: np.ndarray) -> np.ndarray:
    out = v * _RAD
    out[:, 1] *= -1.0  # legacy (nose-up) pitch → standard ZYX pitch
    return out


def _setpoint_yaw(v: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """The setpoint's yaw as an x, y, z, w quaternion, ``euler_to_quat`` once per distinct
    yaw of the block (a plan holds one or a few)."""
    yaws, inverse = np.unique(v[:, 3], return_inverse=True)
    quats = np.array([euler_to_quat(0.0, 0.0, y * _RAD) for y in yaws.tolist()])
    return quats[inverse.reshape(-1)][:, [1, 2, 3, 0]]


class TickLog:
    """Collects one telemetry record per tick and writes them to a bag in blocks.

    Two ways in, the same bag out: :meth:`tick` (one record from the values of a Python
    loop) and :meth:`write_rows` (a block of records a compiled kernel produced). A
    ``flight_status`` change is :meth:`status`, called after its tick's record is in.
    """

    def __init__(self, out: Path, cfg: RunConfig, plan: FlightPlan, namespace: str = "cf1"):
        self.topics = Topics(namespace)
        self.cfg, self.plan = cfg, plan
        self.dt_ns = timing(cfg.vehicle.dt).dt_ns
        self.writer = BagWriter(out, custom_data=bag_custom_data(cfg, plan))
        self.path = Path(out)
        self.ids = {name: self.writer.add_topic(name, msgtype) for name, msgtype
                    in self.topics.all(isinstance(plan, SequencePlan)).items()}
        self.encoder = BlockEncoder(namespace, cfg.vehicle.dt, cfg.vehicle.gravity)
        self._buf = bytearray(FLUSH_TICKS * TELEMETRY.itemsize)
        self.rows = np.frombuffer(self._buf, TELEMETRY)  # the block being filled
        self._n = 0  # records in self.rows
        self._status: list[tuple[int, bytes]] = []  # flight_status messages of the block
        self._events: list[tuple[int, bytes]] = []  # events messages of the block
        self._sp_t: list[int] = []  # controller/setpoint of the block: stamps, values
        self._sp_v: list[tuple[float, ...] | np.ndarray] = []
        self._sp_layout = cdr_layout(STREAMS.setpoint, self.topics.base_frame)
        self._closed = False
        self.tick: Callable[..., None] = _make_packer(self)
        """``tick(k, position_tick, **fields)``: append tick ``k``'s record, one keyword per
        :data:`TELEMETRY` field — a sequence for a field of width > 1, a float otherwise;
        ``None`` (recorded as NaN) where a value does not exist yet (the setpoint before the
        first position tick). ``setpoint``/``velocity_setpoint`` may hold anything off
        position ticks. ``linear`` is ground_truth/odom's body twist, ``velocity_world`` the
        world velocity the sensors recovered from it (``Sensors.velocity_world``)."""
        self.writer.write(self.ids[self.topics.run_record], 0,
                          cdr.encode_run_record(**run_record_fields(cfg, plan, "start")))

    def write_rows(self, rows: np.ndarray) -> None:
        """Append a block of :data:`TELEMETRY` records (consecutive ticks, any length).

        Blocks are cut at the same ``FLUSH_TICKS`` boundaries as :meth:`tick`'s, so both
        ways give the same file. Split a block at a status change: the rows up to its tick,
        :meth:`status`, then the rest.
        """
        if rows.dtype != TELEMETRY:
            raise TypeError(f"TickLog.write_rows: rows must have the TELEMETRY dtype, got "
                            f"{rows.dtype}")
        i = 0
        while i < len(rows):
            n = min(len(rows) - i, FLUSH_TICKS - self._n)
            self.rows[self._n:self._n + n] = rows[i:i + n]
            self._n += n
            i += n
            if self._n >= FLUSH_TICKS:
                self.flush()

    def status(self, k: int, text: str) -> None:
        """flight_status of tick ``k`` (rare), called after that tick's record is in: written
        with the block, after its data, so it sits after tick k's messages in the file."""
        self._status.append((k * self.dt_ns, cdr.encode_string(text)))

    def setpoint(self, k: int, values: tuple[float, ...]) -> None:
        """A sequence plan's ``controller/setpoint`` of position tick ``k``
        (``sim.onboard.setpoint_record``), encoded with the block."""
        self._sp_t.append(k * self.dt_ns)
        self._sp_v.append(values)

    def setpoints(self, ks: np.ndarray, values: np.ndarray) -> None:
        """:meth:`setpoint` for position ticks ``ks`` at once (``values``: one row each)."""
        self._sp_t.extend((np.asarray(ks, np.int64) * self.dt_ns).tolist())
        self._sp_v.extend(np.asarray(values, np.float64))

    @property
    def free_rows(self) -> int:
        """Records the block takes before it is written (the next :meth:`tick` or row of
        :meth:`write_rows` that fills it writes it, before anything said of that tick)."""
        return FLUSH_TICKS - self._n

    def event(self, k: int, text: str) -> None:
        """An ``events`` line of tick ``k`` (a sequence plan's: a command the drone handled),
        called after that tick's record is in; written with the block like a status."""
        self._events.append((k * self.dt_ns, cdr.encode_string(text)))

    def flush(self) -> None:
        if not self._n and not self._status and not self._events and not self._sp_t:
            return
        w = self.writer
        for stream, t, data in self.encoder.encode(self.rows[:self._n]):
            w.write_many(self.ids[stream.absolute(self.topics.namespace)], t, data)
        if self._sp_t:
            t = np.asarray(self._sp_t, np.int64)
            records, data = self._sp_layout.new_batch(len(t))
            records["sec"], records["nanosec"] = cdr.split_stamp(t)
            records["position"] = np.asarray(self._sp_v, np.float64)
            w.write_many(self.ids[self.topics.setpoint], t, data)
            self._sp_t, self._sp_v = [], []
        for topic, rare in ((self.topics.events, self._events),
                            (self.topics.flight_status, self._status)):
            for t_ns, data in rare:
                w.write(self.ids[topic], t_ns, data)
        w.flush()
        self._n = 0
        self._status = []
        self._events = []

    @property
    def closed(self) -> bool:
        return self._closed

    def close(self, k: int, result: dict[str, Any]) -> Path:
        """Write the remaining block, the end-of-run record and close the bag (idempotent)."""
        if not self._closed:
            try:
                self.flush()
                self.writer.write(self.ids[self.topics.run_record], k * self.dt_ns,
                                  cdr.encode_run_record(**run_record_fields(
                                      self.cfg, self.plan, "end", result)))
            finally:
                self._closed = True
                self.writer.close({"crazyflie_sil.status": str(result.get("status"))})
        return self.path
