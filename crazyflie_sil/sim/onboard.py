"""What runs on the drone: the state estimate → firmware controller → four PWM counts.

This is the firmware boundary of design.md §2: the estimate arrives in SI units and ROS
conventions (position world ENU, quaternion, twist in the body frame), and is converted here
to the firmware's own units (degrees, legacy pitch sign, deg/s gyro; firmware.md §9, §11)
before :class:`~crazyflie_sil.firmware.FirmwareController` runs its two 1 kHz ticks per
2 ms plant tick. The controller node and the fast path both call :meth:`OnboardController.step`.
"""

from __future__ import annotations

import math

from crazyflie_sil.firmware import FirmwareController
from crazyflie_sil.model.frames import quat_to_euler, rotate
from crazyflie_sil.sensing.estimator import OdomFields

_DEG = 180.0 / math.pi


class OnboardController:
    """The firmware controller fed at its boundary, one plant tick at a time."""

    __slots__ = ("fc",)

    def __init__(self, variant: str, params: dict[str, float] | None = None,
                 gyro_lpf_hz: float = 80.0) -> None:
        self.fc = FirmwareController(variant=variant, params=params or {},
                                     gyro_lpf_hz=gyro_lpf_hz)

    def reset(self) -> None:
        self.fc.reset()

    def step(self, k: int, estimate: OdomFields,
             setpoint: tuple[float, float, float, float] | None) -> tuple[int, int, int, int]:
        """Run firmware ticks 2k+1 and 2k+2 on ``estimate``; return the motor PWM counts."""
        q = estimate.orientation
        roll, pitch, yaw = quat_to_euler(q[0], q[1], q[2], q[3])
        velocity = rotate(q, estimate.linear)
        attitude = (roll * _DEG, -pitch * _DEG, yaw * _DEG)  # legacy pitch: + = nose up
        w = estimate.angular
        gyro = (w[0] * _DEG, w[1] * _DEG, w[2] * _DEG)
        fc = self.fc
        pos = estimate.position
        fc.step(2 * k + 1, setpoint=setpoint, position=pos, velocity=velocity,
                attitude_deg=attitude, gyro_deg_s=gyro)
        return fc.step(2 * k + 2, setpoint=setpoint, position=pos, velocity=velocity,
                       attitude_deg=attitude, gyro_deg_s=gyro)
