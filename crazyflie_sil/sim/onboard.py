"""What runs on the drone: the state estimate → firmware controller → four PWM counts.

This is the firmware boundary of design.md §2: the estimate arrives in SI units and ROS
conventions (position world ENU, quaternion, twist in the body frame), and is converted here
to the firmware's own units (degrees, legacy pitch sign, deg/s gyro; firmware.md §9, §11)
before :class:`~crazyflie_sil.firmware.FirmwareController` runs its 1 kHz ticks of the plant
tick (two per 2 ms plant tick, one per 1 ms; ``sim/timing.py``). The controller node and
the fast path both call :meth:`OnboardController.step`.
"""

from __future__ import annotations

import math

from crazyflie_sil.firmware import FirmwareController
from crazyflie_sil.sensing.estimator import OdomFields
from crazyflie_sil.sim.timing import PLANT_DT, timing

_DEG = 180.0 / math.pi


class OnboardController:
    """The firmware controller fed at its boundary, one plant tick at a time."""

    __slots__ = ("fc", "firmware_ticks")

    def __init__(self, variant: str, params: dict[str, float] | None = None,
                 gyro_lpf_hz: float = 80.0, dt: float = PLANT_DT) -> None:
        self.fc = FirmwareController(variant=variant, params=params or {},
                                     gyro_lpf_hz=gyro_lpf_hz)
        self.firmware_ticks = timing(dt).firmware_ticks  # the 1 kHz ticks of a plant tick

    def reset(self) -> None:
        self.fc.reset()

    def step(self, k: int, estimate: OdomFields,
             setpoint: tuple[float, float, float, float] | None) -> tuple[int, int, int, int]:
        """Run the firmware ticks of plant tick ``k`` (2k+1 and 2k+2 at 2 ms, k+1 at 1 ms) on
        ``estimate``; return the motor PWM counts of the last.

        :func:`quat_to_euler` and :func:`rotate` are written out here (same operations, so the
        same bits) because this runs every tick of every flight.
        """
        w, x, y, z = estimate.orientation
        sinp = 2.0 * (w * y - z * x)
        if sinp > 1.0:
            sinp = 1.0
        elif sinp < -1.0:
            sinp = -1.0
        attitude = (  # legacy pitch: + = nose up
            math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)) * _DEG,
            -math.asin(sinp) * _DEG,
            math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)) * _DEG,
        )
        vx, vy, vz = estimate.linear  # body → world, as frames.rotate
        tx = 2.0 * (y * vz - z * vy)
        ty = 2.0 * (z * vx - x * vz)
        tz = 2.0 * (x * vy - y * vx)
        velocity = (vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz),
                    vz + w * tz + (x * ty - y * tx))
        r = estimate.angular
        gyro = (r[0] * _DEG, r[1] * _DEG, r[2] * _DEG)
        pos = estimate.position
        step = self.fc.step
        for tick in self.firmware_ticks(k):
            pwm = step(tick, setpoint, pos, velocity, attitude, gyro)
        return pwm
