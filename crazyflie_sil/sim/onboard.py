"""What runs on the drone: the state estimate → firmware → four PWM counts.

This is the firmware boundary of design.md §2: the estimate arrives in SI units and ROS
conventions (position world ENU, quaternion, twist in the body frame), and is converted here
to the firmware's own units (degrees, legacy pitch sign, deg/s gyro; firmware.md §9, §11;
:func:`firmware_inputs`) before the firmware runs its 1 kHz ticks of the plant tick (two per
2 ms plant tick, one per 1 ms; :mod:`crazyflie_sil.sim.timing`). Two firmwares sit behind it:

* :class:`OnboardController` — :class:`~crazyflie_sil.firmware.FirmwareController` alone, fed
  the waypoint commander's position setpoint (the report's experiment). The controller node
  and the fast path both call :meth:`OnboardController.step`;
* :class:`OnboardStabilizer` — the whole :class:`~crazyflie_sil.firmware.stabilizer.Stabilizer`
  (commander, high-level commander, supervisor, controller), fed the same inputs, with the
  ground station's commands handed in between its firmware ticks (sequence plans).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from crazyflie_sil.firmware import FirmwareController
from crazyflie_sil.firmware.stabilizer import Stabilizer, setpoint_fields
from crazyflie_sil.model.frames import quat_to_euler, rotate
from crazyflie_sil.sensing.estimator import OdomFields
from crazyflie_sil.sim.timing import PLANT_DT, Timing

_DEG = 180.0 / math.pi

Vec3 = tuple[float, float, float]


def firmware_inputs(estimate: OdomFields) -> tuple[Vec3, Vec3, Vec3, Vec3]:
    """The estimate in the firmware's units: position (m, world), velocity (m/s, world),
    attitude (deg: roll, legacy pitch + = nose up, yaw) and gyro (deg/s, body) — what
    ``stabilizer.c`` hands the controller as ``state_t`` and ``sensorData.gyro``."""
    pos, q, linear, angular = estimate
    w, x, y, z = q
    roll, pitch, yaw = quat_to_euler(w, x, y, z)
    attitude = (roll * _DEG, -pitch * _DEG, yaw * _DEG)  # legacy pitch: + = nose up
    velocity = rotate(q, linear)  # body → world
    rate_x, rate_y, rate_z = angular
    gyro = (rate_x * _DEG, rate_y * _DEG, rate_z * _DEG)
    return pos, velocity, attitude, gyro


class OnboardController:
    """The firmware controller fed at its boundary, one plant tick at a time."""

    __slots__ = ("fc", "_fc_step", "_firmware_ticks")

    def __init__(self, variant: str, params: dict[str, float] | None = None,
                 gyro_lpf_hz: float = 80.0, dt: float = PLANT_DT) -> None:
        self.fc = FirmwareController(variant=variant, params=params or {},
                                     gyro_lpf_hz=gyro_lpf_hz)
        self._fc_step = self.fc.step
        self._firmware_ticks = Timing(dt).firmware_ticks

    def reset(self) -> None:
        self.fc.reset()

    def step(self, k: int, estimate: OdomFields,
             setpoint: tuple[float, float, float, float] | None) -> tuple[int, int, int, int]:
        """Run the firmware ticks of plant tick ``k`` on ``estimate``; return the motor PWM
        counts of the last one."""
        pos, velocity, attitude, gyro = firmware_inputs(estimate)
        step = self._fc_step
        for tick in self._firmware_ticks(k):
            motors = step(tick, setpoint, pos, velocity, attitude, gyro)
        return motors


class OnboardStabilizer:
    """The firmware's stabilizer loop fed at the same boundary, one plant tick at a time.

    :meth:`step` runs the firmware ticks of plant tick ``k`` (``Timing(dt).firmware_ticks``)
    on the estimate of ``t_k``, converted once per plant tick as for
    :class:`OnboardController` (the estimate is sampled once per plant tick). Before each
    firmware tick ``N`` it calls ``ground(N - 1)``: the ground station's chance to send what
    is due, arriving "between ``step(N - 1)`` and ``step(N)``" with ``now_ms = N - 1``
    (:mod:`crazyflie_sil.firmware.stabilizer`, "Time"). ``params`` are the stabilizer's
    (controller gains, ``hlCommander.*``, …).
    """

    __slots__ = ("stabilizer", "_step", "_firmware_ticks")

    def __init__(self, variant: str, params: dict[str, float] | None = None,
                 gyro_lpf_hz: float = 80.0, dt: float = PLANT_DT) -> None:
        self.stabilizer = Stabilizer(variant, params or {}, gyro_lpf_hz)
        self._step = self.stabilizer.step
        self._firmware_ticks = Timing(dt).firmware_ticks

    @property
    def fc(self) -> FirmwareController:
        """The stabilizer's controller (its read-outs, as :attr:`OnboardController.fc`)."""
        return self.stabilizer.controller

    def step(self, k: int, estimate: OdomFields,
             ground: Callable[[int], None] | None = None) -> tuple[int, int, int, int]:
        """Run the firmware ticks of plant tick ``k`` on ``estimate``, ``ground(now_ms)``
        before each; return the motor PWM counts of the last tick."""
        pos, velocity, attitude, gyro = firmware_inputs(estimate)
        step = self._step
        for tick in self._firmware_ticks(k):
            if ground is not None:
                ground(tick - 1)
            motors = step(tick, pos, velocity, attitude, gyro)
        return motors


def setpoint_of(stabilizer: Stabilizer) -> tuple[float, float, float, float]:
    """The position and yaw (deg) of the setpoint the stabilizer handed its controller on
    the last tick, whatever its modes: what a sequence plan's run records as
    ``cmd_position`` (the fast loop and the controller node alike)."""
    sp = stabilizer.setpoint
    p = sp.position
    return (float(p[0]), float(p[1]), float(p[2]), float(sp.attitude[2]))


def setpoint_record(stabilizer: Stabilizer) -> tuple[float, ...]:
    """``controller/setpoint``'s values (``streams.SETPOINT_JOINTS``): every field of the
    setpoint the stabilizer handed its controller on the last tick, the planner's state and
    the commander's active priority — the fast loop's and the controller node's alike."""
    values = [float(v) for v in setpoint_fields(stabilizer.setpoint).values()]
    values.append(float(stabilizer.planner.state.value))
    values.append(float(stabilizer.priority))
    return tuple(values)
