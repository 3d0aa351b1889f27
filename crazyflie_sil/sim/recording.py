"""Recording on the fast path: per-tick values into a buffer, whole blocks into the bag.

Serialising ~12 messages per tick one by one would cost more than the simulation itself, so
values are packed into a preallocated buffer (≈1.6 µs per tick) and every
``FLUSH_TICKS`` ticks (1 s of simulated time) they become numpy arrays, are encoded to CDR
vectorised and written as one batch per topic (``bag.writer.BagWriter.write_many``). At most
one block is lost if the process is killed; every normal end closes the bag.
"""

from __future__ import annotations

import math
import struct
from pathlib import Path
from typing import Any

import numpy as np

from crazyflie_sil import __version__, yamlio
from crazyflie_sil.bag import cdr
from crazyflie_sil.bag.writer import BagWriter
from crazyflie_sil.config import RunConfig
from crazyflie_sil.flight.plan import FlightPlan
from crazyflie_sil.model.frames import Quat, Vec3, euler_to_quat
from crazyflie_sil.sensing.estimator import OdomFields, imu_specific_force_many
from crazyflie_sil.sim.timing import timing
from crazyflie_sil.topics import MOTOR_NAMES, WORLD_FRAME, Topics

FLUSH_TICKS = 500  # 1 s of sim time: at most that is lost on SIGKILL (design.md §6)
_ROW = 47  # floats per tick in TickLog._buf
_ROW_BYTES = 8 * _ROW
_PACK = struct.Struct(f"<{_ROW}d").pack_into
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
        "config_yaml": yamlio.dump(config),
        "result_yaml": yamlio.dump(result) if result else "",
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


class TickLog:
    """Collects the messages of every tick and writes them to a bag in blocks."""

    def __init__(self, out: Path, cfg: RunConfig, plan: FlightPlan, namespace: str = "cf1"):
        self.topics = Topics(namespace)
        self.cfg, self.plan = cfg, plan
        self.dt_ns = timing(cfg.vehicle.dt).dt_ns
        self.writer = BagWriter(out, custom_data=bag_custom_data(cfg, plan))
        self.path = Path(out)
        self.ids = {name: self.writer.add_topic(name, msgtype)
                    for name, msgtype in self.topics.all().items()}
        self._buf = bytearray(FLUSH_TICKS * _ROW_BYTES)
        self._vw_prev: np.ndarray | None = None  # world velocity of the tick before the block
        self._clear()
        self._closed = False
        self.writer.write(self.ids[self.topics.run_record], 0,
                          cdr.encode_run_record(**run_record_fields(cfg, plan, "start")))

    def _clear(self) -> None:
        self.k: list[int] = []
        self._off = 0  # bytes used in self._buf
        self.kp: list[int] = []
        self.pos_rows: list[float] = []  # setpoint (4) + velocity setpoint (3) per position tick

    def tick(self, k: int, position: Vec3, linear: Vec3, quaternion: Quat, omega: Vec3,
             velocity_world: Vec3, rotor_speed: Any, rotor_thrust: Any, est: OdomFields,
             pwm: tuple[int, int, int, int], setpoint: tuple[float, float, float, float] | None,
             velocity_sp: Any, attitude_sp: Any, rate_sp: Any) -> None:
        """Append one tick's values (``setpoint``/``velocity_sp`` on position ticks only).

        ``linear`` is ground_truth/odom's body twist, ``velocity_world`` the world velocity
        the sensors recovered from it (``Sensors.velocity_world``). Only what the loop already
        holds is stored; what can be derived from it (IMU specific force, unit conversions) is
        computed vectorised at flush with the same operations a node uses per message, so the
        values are bit-identical.
        """
        self.k.append(k)
        # packed straight into a preallocated buffer: the cheapest way measured (≈1.6 µs for
        # the 47 floats, vs ≈2.7 µs for lists flattened at flush)
        _PACK(self._buf, self._off, *position, *linear, *quaternion, *omega, *velocity_world,
              *rotor_speed, *rotor_thrust, *est.position, *est.orientation, *est.linear,
              *est.angular, *pwm, *attitude_sp, *rate_sp)
        self._off += _ROW_BYTES
        if setpoint is not None:
            self.kp.append(k)
            self.pos_rows += (*setpoint, *velocity_sp)
        if len(self.k) >= FLUSH_TICKS:
            self.flush()

    def status(self, k: int, text: str) -> None:
        """flight_status is written as it happens (rare), after the tick's block data."""
        self.flush()
        self.writer.write(self.ids[self.topics.flight_status], k * self.dt_ns,
                          cdr.encode_string(text))

    def flush(self) -> None:
        if not self.k:
            return
        T = self.topics
        frame = T.base_frame
        t = np.asarray(self.k, dtype=np.int64) * self.dt_ns
        r = np.frombuffer(self._buf, np.float64, count=len(self.k) * _ROW).reshape(-1, _ROW)
        pos, lin, quat, omega, vw = r[:, 0:3], r[:, 3:6], r[:, 6:10], r[:, 10:13], r[:, 13:16]
        rotors = r[:, 16:24]
        est = r[:, 24:37]
        mot = r[:, 37:41]
        att = r[:, 41:44] * _RAD
        att[:, 1] *= -1.0  # legacy (nose-up) pitch → standard ZYX pitch
        rate = r[:, 44:47] * _RAD
        rate[:, 1] *= -1.0
        w = self.writer
        w.write_many(self.ids[T.clock], t, cdr.encode_clock(t))
        w.write_many(self.ids[T.ground_truth_odom], t, cdr.encode_odometry(
            t, WORLD_FRAME, frame, position=pos, orientation=_xyzw(quat),
            linear=lin, angular=omega))
        w.write_many(self.ids[T.ground_truth_rotors], t, cdr.encode_joint_state(
            t, frame, MOTOR_NAMES, velocity=rotors[:, :4], effort=rotors[:, 4:]))
        w.write_many(self.ids[T.odom], t, cdr.encode_odometry(
            t, WORLD_FRAME, frame, position=est[:, 0:3], orientation=_xyzw(est[:, 3:7]),
            linear=est[:, 7:10], angular=est[:, 10:13]))
        w.write_many(self.ids[T.imu], t, cdr.encode_imu(
            t, frame, orientation=_xyzw(est[:, 3:7]), angular_velocity=est[:, 10:13],
            linear_acceleration=imu_specific_force_many(quat, vw, self._vw_prev,
                                                        self.cfg.vehicle.dt,
                                                        self.cfg.vehicle.gravity)))
        self._vw_prev = vw[-1].copy()  # Δv of the next block's first tick
        if self.kp:
            tp = np.asarray(self.kp, dtype=np.int64) * self.dt_ns
            sp = np.asarray(self.pos_rows).reshape(-1, 7)
            quats = np.array([euler_to_quat(0.0, 0.0, y * _RAD) for y in sp[:, 3]])
            w.write_many(self.ids[T.cmd_position], tp, cdr.encode_pose_stamped(
                tp, WORLD_FRAME, sp[:, 0:3], _xyzw(quats)))
            w.write_many(self.ids[T.velocity_setpoint], tp, cdr.encode_vector3_stamped(
                tp, WORLD_FRAME, sp[:, 4:7]))
        w.write_many(self.ids[T.motors], t, cdr.encode_joint_state(
            t, frame, MOTOR_NAMES, effort=mot))
        w.write_many(self.ids[T.attitude_setpoint], t, cdr.encode_vector3_stamped(
            t, WORLD_FRAME, att))
        w.write_many(self.ids[T.rate_setpoint], t, cdr.encode_vector3_stamped(t, frame, rate))
        w.flush()
        self._clear()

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


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    return wxyz[:, [1, 2, 3, 0]]
