"""The estimator stand-in: ground truth + seeded noise → the controller's state estimate.

Messages carry what a ROS user expects (nav_msgs/Odometry: pose in ``world``, twist in the
body frame ``child_frame_id``), and the conversions to and from those fields live here and in
``model/frames.py`` so the fast path and the nodes compute bit-identical values.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from crazyflie_sil.model.frames import Quat, Vec3, euler_to_quat, quat_to_euler, rotate_inverse
from crazyflie_sil.sensing.noise import NoiseParams, SensorNoise


class OdomFields(NamedTuple):
    """The fields of a nav_msgs/Odometry (quaternion as w, x, y, z; twist in the body frame)."""

    position: Vec3
    orientation: Quat
    linear: Vec3   # body frame (FLU), m/s
    angular: Vec3  # body frame, rad/s


class ImuFields(NamedTuple):
    orientation: Quat
    angular_velocity: Vec3     # rad/s body (the raw, noisy gyro)
    linear_acceleration: Vec3  # m/s² body: specific force, gravity included (reads +g at rest)


def truth_fields(position: Vec3, velocity_world: Vec3, quaternion: Quat, omega: Vec3) -> OdomFields:
    """Ground-truth odometry fields from the plant's state."""
    return OdomFields(position, quaternion, rotate_inverse(quaternion, velocity_world), omega)


class Sensors:
    """Adds Table 3 noise to all 12 states; one :meth:`measure` per tick."""

    __slots__ = ("noise", "gravity")

    def __init__(self, params: NoiseParams, seed: int, dt: float, gravity: float = 9.81) -> None:
        self.noise = SensorNoise(params, seed, dt)
        self.gravity = gravity

    def reset(self) -> None:
        self.noise.reset()

    def measure(self, position: Vec3, velocity_world: Vec3, quaternion: Quat, omega: Vec3,
                acceleration_world: Vec3) -> tuple[OdomFields, ImuFields]:
        """The noisy estimate (and IMU reading) of one tick."""
        n = self.noise.sample()
        roll, pitch, yaw = quat_to_euler(*quaternion)
        roll += n[6]
        pitch += n[7]
        yaw = _wrap(yaw + n[8])
        q = euler_to_quat(roll, pitch, yaw)
        pos = (position[0] + n[0], position[1] + n[1], position[2] + n[2])
        vel = (velocity_world[0] + n[3], velocity_world[1] + n[4], velocity_world[2] + n[5])
        rates = (omega[0] + n[9], omega[1] + n[10], omega[2] + n[11])
        est = OdomFields(pos, q, rotate_inverse(q, vel), rates)
        ax, ay, az = acceleration_world
        specific = rotate_inverse(quaternion, (ax, ay, az + self.gravity))
        return est, ImuFields(q, rates, specific)


def _wrap(angle: float) -> float:
    """Wrap to (−π, π]."""
    if -math.pi < angle <= math.pi:
        return angle
    return math.atan2(math.sin(angle), math.cos(angle))
