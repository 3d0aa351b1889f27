"""Synthetic flights and bags with known answers, for the report's tests and benchmark.

Why this exists: the report must be testable without the simulator (which other parts of
the tree provide and change), and its metrics need trajectories whose answers are known. A
flight here is a per-axis second-order system ``x'' = wn²(sp − x) − 2ζ·wn·x'`` driven by the
real :class:`~crazyflie_sil.flight.commander.Commander` on the same 2 ms / 100 Hz tick grid
as the simulator, so the run record's summary is exactly what the commander would say, and
the bag is encoded from the simulator's own per-tick telemetry records
(``streams.TELEMETRY``) by ``sim/recording.py``'s block encoder: every stream of the table,
with its types, frames and conversions (what the synthetic flight does not model is NaN).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from crazyflie_sil.flight.commander import CRASHED, Commander
from crazyflie_sil.flight.plan import FlightPlan, Waypoint
from crazyflie_sil.sim.timing import Timing

G = 9.81
HOVER_PWM = 41600.0
DT = 0.002
_TIMING = Timing(DT)


def plan_a(repeat: int = 1, hold: float = 1.0) -> FlightPlan:
    """The report's plan A (Table 4) with its waypoint list repeated ``repeat`` times."""
    wps = [(0.0, 0.0, 0.5), (1.0, 0.0, 1.0), (1.0, 1.0, 0.5), (0.0, 1.0, 1.0), (0.0, 0.0, 0.5)]
    seq = wps + wps[1:] * (repeat - 1)
    return FlightPlan("A", tuple(Waypoint(p, hold) for p in seq), timeout=600.0,
                      gains={"posCtlPid.xKp": 2.2, "posCtlPid.zKp": 2.6})


@dataclass
class SyntheticFlight:
    """Every recorded stream of a synthetic run, as arrays on the 2 ms tick grid."""

    t: np.ndarray            # (N,) s
    pos: np.ndarray          # (N, 3) ground truth, world
    vel: np.ndarray          # (N, 3) world
    quat: np.ndarray         # (N, 4) w, x, y, z
    omega: np.ndarray        # (N, 3) body rad/s
    est_pos: np.ndarray      # (N, 3) estimate
    pwm: np.ndarray          # (N, 4)
    t_sp: np.ndarray         # (M,) position ticks
    sp: np.ndarray           # (M, 3)
    vel_sp: np.ndarray       # (M, 3)
    att_sp: np.ndarray       # (N, 3) rad, standard ZYX
    status: list[tuple[float, str]]
    summary: dict[str, Any]
    plan: FlightPlan


def _euler_to_quat(roll: np.ndarray, pitch: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    cp, sp = np.cos(pitch / 2), np.sin(pitch / 2)
    cy, sy = np.cos(yaw / 2), np.sin(yaw / 2)
    return np.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], axis=1)


def _world_to_body(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    w, x, y, z = q[:, 0:1], -q[:, 1:2], -q[:, 2:3], -q[:, 3:4]
    qv = np.concatenate([x, y, z], axis=1)
    t = 2.0 * np.cross(qv, v)
    return v + w * t + np.cross(qv, t)


def fly_synthetic(plan: FlightPlan | None = None, *, wn: float = 3.0, zeta: float = 0.6,
                  noise_std: float = 0.0, seed: int = 0, duration: float | None = None,
                  ) -> SyntheticFlight:
    """Fly ``plan`` with a second-order per-axis response; the commander decides the setpoint.

    The flight ends when the commander completes, or after ``duration`` s (then the status is
    whatever the commander says at that moment; a crash status is never produced).
    """
    plan = plan or plan_a()
    rng = np.random.default_rng(seed)
    cmd = Commander(plan, DT)
    max_k = round((duration if duration is not None else plan.timeout) / DT)
    x = np.zeros(3)
    v = np.zeros(3)
    sp = np.array(plan.waypoints[0].position, dtype=float)
    rows_pos, rows_vel, rows_acc, rows_est = [], [], [], []
    t_sp, sps, status = [], [], []
    k = 0
    while True:
        est = x + (rng.normal(0.0, noise_std, 3) if noise_std > 0 else 0.0)
        if _TIMING.is_position_tick(k):
            if cmd.update(k, (float(est[0]), float(est[1]), float(est[2]))):
                status.append((k * DT, cmd.status_text(k * DT)))
            sp = np.array(cmd.setpoint()[:3])
            t_sp.append(k * DT)
            sps.append(sp.copy())
        a = wn * wn * (sp - x) - 2.0 * zeta * wn * v
        rows_pos.append(x.copy())
        rows_vel.append(v.copy())
        rows_acc.append(a.copy())
        rows_est.append(np.asarray(est, dtype=float).copy())
        if cmd.done or k >= max_k:
            break
        v = v + a * DT
        x = x + v * DT
        if x[2] < 0.0:  # the ground is a surface
            x[2], v[2] = 0.0, max(v[2], 0.0)
        k += 1
    t = np.arange(k + 1) * DT
    pos, vel, acc = np.array(rows_pos), np.array(rows_vel), np.array(rows_acc)
    az = G + acc[:, 2]
    pitch = np.arctan2(acc[:, 0], az)
    roll = np.arctan2(-acc[:, 1] * np.cos(pitch), az)
    yaw = np.zeros_like(roll)
    quat = _euler_to_quat(roll, pitch, yaw)
    omega = np.gradient(np.stack([roll, pitch, yaw], axis=1), DT, axis=0)
    thrust = az / np.cos(roll) / np.cos(pitch)
    pwm = np.clip(HOVER_PWM * thrust[:, None] / G + rng.normal(0.0, 500.0, (len(t), 4))
                  + np.array([1.0, -1.0, 1.0, -1.0]) * 2000 * omega[:, 2:3], 0, 65535)
    pwm[pos[:, 2] <= 0.0] = 0.0
    t_sp_a, sp_a = np.array(t_sp), np.array(sps).reshape(-1, 3)
    vel_sp = np.clip(2.0 * (sp_a - np.array(rows_est)[(np.round(t_sp_a / DT)).astype(int)]),
                     -1.1, 1.1)
    if not cmd.done:
        status.append((k * DT, cmd.status_text(k * DT)))
    return SyntheticFlight(t, pos, vel, quat, omega, np.array(rows_est), pwm, t_sp_a, sp_a,
                           vel_sp, np.stack([roll, pitch, yaw], axis=1), status,
                           cmd.summary(), plan)


def write_synthetic_bag(path: Path, flight: SyntheticFlight | None = None, *,
                        namespace: str = "cf1", end_record: bool = True,
                        config: dict[str, Any] | None = None) -> Path:
    """Write ``flight`` as a rosbag2/MCAP bag with the simulator's topics and run records.

    ``end_record=False`` leaves out the end-of-run record, as in a salvaged bag.
    """
    from crazyflie_sil.bag import cdr
    from crazyflie_sil.bag.runrecord import encode_run_record
    from crazyflie_sil.sim.recording import BlockEncoder
    from crazyflie_sil.streams import TELEMETRY
    from crazyflie_sil.topics import Topics

    f = flight or fly_synthetic()
    topics = Topics(namespace)
    n = len(f.t)
    # the simulator's per-tick telemetry record, filled with what this flight knows (NaN
    # elsewhere), so the bag holds every stream of the table encoded as the simulator does
    rows = np.zeros(n, TELEMETRY)
    for name in TELEMETRY.names[2:]:
        rows[name] = np.nan
    rows["k"] = np.arange(n)
    rows["position_tick"] = [_TIMING.is_position_tick(k) for k in rows["k"].tolist()]
    rows["position"], rows["quaternion"], rows["omega"] = f.pos, f.quat, f.omega
    rows["linear"] = rows["est_linear"] = _world_to_body(f.quat, f.vel)
    rows["velocity_world"] = f.vel
    rows["rotor_speed"] = np.sqrt(np.maximum(f.pwm, 0.0)) * 10.0
    rows["rotor_thrust"] = f.pwm / HOVER_PWM * 0.07
    rows["est_position"], rows["est_angular"], rows["pwm"] = f.est_pos, f.omega, f.pwm
    rng = np.random.default_rng(1)
    est_att = f.att_sp + rng.normal(0.0, 0.0035, f.att_sp.shape)
    rows["est_orientation"] = _euler_to_quat(est_att[:, 0], est_att[:, 1], est_att[:, 2])
    sp_rows = np.nonzero(rows["position_tick"])[0][:len(f.t_sp)]
    rows["setpoint"][sp_rows] = np.column_stack([f.sp, np.zeros(len(f.sp))])
    rows["velocity_setpoint"][sp_rows] = f.vel_sp
    legacy = np.array([1.0, -1.0, 1.0])  # standard rad → the firmware's deg, legacy pitch
    rows["attitude_setpoint"] = np.degrees(f.att_sp) * legacy
    rows["rate_setpoint"] = np.degrees(f.omega) * legacy
    encoder = BlockEncoder(namespace, DT, G)
    run = {"profile": "synthetic", "firmware_variant": "2021.06", "seed": 0,
           "firmware_params": dict(f.plan.gains)}
    cfg = config or {"run": run, "plan": f.plan.to_dict()}
    start = dict(phase="start", package_version="synthetic",
                 firmware_variant=str(cfg["run"].get("firmware_variant", "")),
                 profile=str(cfg["run"].get("profile", "")), plan=f.plan.name,
                 seed=int(cfg["run"].get("seed", 0)),
                 config_yaml=yaml.safe_dump(cfg, sort_keys=False))
    path = Path(path)
    sink = _Sink(path, topics.all())
    try:
        sink.write(topics.run_record, 0, encode_run_record(**start))
        # blocks of 0.5 s like the simulator's TickLog, so every chunk holds every topic and
        # a cut-short file still has a consistent prefix
        block = round(0.5 / DT)
        status = list(f.status)
        for lo in range(0, n, block):
            for stream, times, data in encoder.encode(rows[lo:lo + block]):
                sink.write_many(stream.absolute(namespace), times, data)
            hi_ns = _TIMING.stamp_ns(lo + block)
            while status and round(status[0][0] * 1e9) < hi_ns:
                ts, text = status.pop(0)
                sink.write(topics.flight_status, round(ts * 1e9), cdr.encode_string(text))
            sink.flush()
        if end_record:
            end = dict(start, phase="end", result_yaml=yaml.safe_dump(
                f.summary | {"reason": "" if f.summary["status"] != CRASHED else "synthetic"},
                sort_keys=False))
            sink.write(topics.run_record, _TIMING.stamp_ns(n - 1), encode_run_record(**end))
    finally:
        sink.close()
    return path


class _Sink:
    """The project's ``BagWriter`` when it imports, else rosbags' ``Writer`` (same layout)."""

    def __init__(self, path: Path, topic_types: dict[str, str]) -> None:
        try:
            from crazyflie_sil.bag.writer import BagWriter
        except ImportError:
            BagWriter = None  # noqa: N806
        if BagWriter is not None:
            self._bag = BagWriter(path)
            self._ids = {n: self._bag.add_topic(n, t) for n, t in topic_types.items()}
            self._rosbags = None
            return
        from rosbags.rosbag2 import StoragePlugin, Writer

        from crazyflie_sil.bag.types import type_info

        self._rosbags = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._rosbags.open()
        self._ids = {}
        for n, t in topic_types.items():
            info = type_info(t)
            self._ids[n] = self._rosbags.add_connection(n, t, msgdef=info.msgdef,
                                                        rihs01=info.type_hash)

    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        if self._rosbags is not None:
            self._rosbags.write(self._ids[topic], int(t_ns), data)
        else:
            self._bag.write(self._ids[topic], int(t_ns), data)

    def write_many(self, topic: str, t_ns: np.ndarray, rows: np.ndarray) -> None:
        if self._rosbags is not None:
            for t, row in zip(t_ns, rows, strict=True):
                self._rosbags.write(self._ids[topic], int(t), row.tobytes())
        else:
            self._bag.write_many(self._ids[topic], t_ns, rows)

    def flush(self) -> None:
        if self._rosbags is None:
            self._bag.flush()

    def close(self) -> None:
        if self._rosbags is not None:
            self._rosbags.close()
        else:
            self._bag.close()
