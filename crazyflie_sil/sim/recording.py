"""Recording on the fast path: per-tick values into lists, whole blocks into the bag.

Serialising ~12 messages per tick one by one would cost more than the simulation itself, so
values are appended to flat Python lists (a few hundred nanoseconds per tick) and every
``FLUSH_TICKS`` ticks (0.5 s of simulated time) they become numpy arrays, are encoded to CDR
vectorised and written as one batch per topic (``bag.writer.BagWriter.write_many``). At most
one block is lost if the process is killed; every normal end closes the bag.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from crazyflie_sil import __version__
from crazyflie_sil.bag import cdr
from crazyflie_sil.bag.writer import BagWriter
from crazyflie_sil.config import RunConfig
from crazyflie_sil.flight.plan import FlightPlan
from crazyflie_sil.model.frames import euler_to_quat
from crazyflie_sil.sensing.estimator import ImuFields, OdomFields
from crazyflie_sil.sim.timing import stamp_ns
from crazyflie_sil.topics import MOTOR_NAMES, WORLD_FRAME, Topics

FLUSH_TICKS = 250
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
        "config_yaml": yaml.safe_dump(config, sort_keys=False),
        "result_yaml": yaml.safe_dump(result, sort_keys=False) if result else "",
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
        self.dt_ns = stamp_ns(1, cfg.vehicle.dt)
        self.writer = BagWriter(out, custom_data=bag_custom_data(cfg, plan))
        self.path = Path(out)
        self.ids = {name: self.writer.add_topic(name, msgtype)
                    for name, msgtype in self.topics.all().items()}
        self._clear()
        self._closed = False
        self.writer.write(self.ids[self.topics.run_record], 0,
                          cdr.encode_run_record(**run_record_fields(cfg, plan, "start")))

    def _clear(self) -> None:
        self.k: list[int] = []
        self.gt: list[float] = []
        self.rot: list[float] = []
        self.est: list[float] = []
        self.imu: list[float] = []
        self.mot: list[int] = []
        self.att: list[float] = []
        self.rate: list[float] = []
        self.kp: list[int] = []
        self.sp: list[float] = []
        self.vel: list[float] = []

    def tick(self, k: int, truth: OdomFields, rotor_speed: Any, rotor_thrust: Any,
             est: OdomFields, imu: ImuFields, pwm: tuple[int, int, int, int],
             setpoint: tuple[float, float, float, float] | None,
             velocity_sp: Any, attitude_sp: Any, rate_sp: Any) -> None:
        """Append one tick's messages (``setpoint``/``velocity_sp`` on position ticks only)."""
        self.k.append(k)
        self.gt += (*truth.position, *truth.orientation, *truth.linear, *truth.angular)
        self.rot += (*rotor_speed, *rotor_thrust)
        self.est += (*est.position, *est.orientation, *est.linear, *est.angular)
        self.imu += (*imu.orientation, *imu.angular_velocity, *imu.linear_acceleration)
        self.mot += pwm
        self.att += attitude_sp
        self.rate += rate_sp
        if setpoint is not None:
            self.kp.append(k)
            self.sp += setpoint
            self.vel += velocity_sp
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
        gt = np.asarray(self.gt).reshape(-1, 13)
        est = np.asarray(self.est).reshape(-1, 13)
        imu = np.asarray(self.imu).reshape(-1, 10)
        rot = np.asarray(self.rot).reshape(-1, 8)
        mot = np.asarray(self.mot, dtype=np.float64).reshape(-1, 4)
        att = np.asarray(self.att).reshape(-1, 3) * _RAD
        att[:, 1] *= -1.0  # legacy (nose-up) pitch → standard ZYX pitch
        rate = np.asarray(self.rate).reshape(-1, 3) * _RAD
        rate[:, 1] *= -1.0
        w = self.writer
        w.write_many(self.ids[T.clock], t, cdr.encode_clock(t))
        w.write_many(self.ids[T.ground_truth_odom], t, _odom(t, gt, frame))
        w.write_many(self.ids[T.ground_truth_rotors], t, cdr.encode_joint_state(
            t, frame, MOTOR_NAMES, position=None, velocity=rot[:, :4], effort=rot[:, 4:]))
        w.write_many(self.ids[T.odom], t, _odom(t, est, frame))
        w.write_many(self.ids[T.imu], t, cdr.encode_imu(
            t, frame, orientation=_xyzw(imu[:, 0:4]), orientation_covariance=np.zeros(9),
            angular_velocity=imu[:, 4:7], angular_velocity_covariance=np.zeros(9),
            linear_acceleration=imu[:, 7:10], linear_acceleration_covariance=np.zeros(9)))
        if self.kp:
            tp = np.asarray(self.kp, dtype=np.int64) * self.dt_ns
            sp = np.asarray(self.sp).reshape(-1, 4)
            quats = np.array([euler_to_quat(0.0, 0.0, y * _RAD) for y in sp[:, 3]])
            w.write_many(self.ids[T.cmd_position], tp, cdr.encode_pose_stamped(
                tp, WORLD_FRAME, sp[:, :3], _xyzw(quats)))
            w.write_many(self.ids[T.velocity_setpoint], tp, cdr.encode_vector3_stamped(
                tp, WORLD_FRAME, np.asarray(self.vel).reshape(-1, 3)))
        w.write_many(self.ids[T.motors], t, cdr.encode_joint_state(
            t, frame, MOTOR_NAMES, position=None, velocity=None, effort=mot))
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


def _odom(t: np.ndarray, s: np.ndarray, frame: str) -> np.ndarray:
    return cdr.encode_odometry(
        t, WORLD_FRAME, frame, position=s[:, 0:3], orientation=_xyzw(s[:, 3:7]),
        pose_covariance=np.zeros(36), linear=s[:, 7:10], angular=s[:, 10:13],
        twist_covariance=np.zeros(36))
