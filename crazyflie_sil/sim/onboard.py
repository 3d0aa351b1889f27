"""What runs on the drone: the state estimate → firmware controller → four PWM counts.

This is the firmware boundary of design.md §2: the estimate arrives in SI units and ROS
conventions (position world ENU, quaternion, twist in the body frame), and is converted here
to the firmware's own units (degrees, legacy pitch sign, deg/s gyro; firmware.md §9, §11)
before :class:`~crazyflie_sil.firmware.FirmwareController` runs the firmware's 1 kHz ticks of
the plant tick (two per 2 ms plant tick, one per 1 ms; :mod:`crazyflie_sil.sim.timing`). The
controller node and the fast path both call :meth:`OnboardController.step`.
"""

from __future__ import annotations

import math

from crazyflie_sil.firmware import FirmwareController
from crazyflie_sil.model.frames import quat_to_euler, rotate
from crazyflie_sil.sensing.estimator import OdomFields
from crazyflie_sil.sim.timing import PLANT_DT, Timing

_DEG = 180.0 / math.pi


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
        pos, q, linear, angular = estimate
        w, x, y, z = q
        roll, pitch, yaw = quat_to_euler(w, x, y, z)
        attitude = (roll * _DEG, -pitch * _DEG, yaw * _DEG)  # legacy pitch: + = nose up
        velocity = rotate(q, linear)  # body → world
        rate_x, rate_y, rate_z = angular
        gyro = (rate_x * _DEG, rate_y * _DEG, rate_z * _DEG)
        step = self._fc_step
        for tick in self._firmware_ticks(k):
            motors = step(tick, setpoint, pos, velocity, attitude, gyro)
        return motors
