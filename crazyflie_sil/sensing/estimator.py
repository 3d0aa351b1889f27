"""The estimator stand-in: ground truth + seeded noise → the controller's state estimate.

Messages carry what a ROS user expects (nav_msgs/Odometry: pose in ``world``, twist in the
body frame ``child_frame_id``), and the conversions to and from those fields live here and in
``model/frames.py`` so the fast path and the nodes compute bit-identical values.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from crazyflie_sil.model.frames import (
    Quat,
    Vec3,
    euler_to_quat,
    rotate_inverse,
    rotate_inverse_many,
)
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

    def measure(self, position: Vec3, velocity_world: Vec3, quaternion: Quat,
                omega: Vec3) -> OdomFields:
        """The noisy estimate of one tick: ground truth + noise on all 12 states.

        Noise goes on the ZYX Euler angles, as in the report; the estimate's quaternion is
        built from the noisy angles and its twist is expressed in the (noisy) body frame.
        Written out inline (this is :func:`quat_to_euler`, :func:`euler_to_quat` and
        :func:`rotate_inverse`, same operations) because it runs every tick.
        """
        n = self.noise.sample()
        w, x, y, z = quaternion
        sinp = 2.0 * (w * y - z * x)
        if sinp > 1.0:
            sinp = 1.0
        elif sinp < -1.0:
            sinp = -1.0
        roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)) + n[6]
        pitch = math.asin(sinp) + n[7]
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)) + n[8]
        if not -math.pi < yaw <= math.pi:
            yaw = math.atan2(math.sin(yaw), math.cos(yaw))
        q = euler_to_quat(roll, pitch, yaw)
        vel = (velocity_world[0] + n[3], velocity_world[1] + n[4], velocity_world[2] + n[5])
        return OdomFields(
            (position[0] + n[0], position[1] + n[1], position[2] + n[2]),
            q,
            rotate_inverse(q, vel),
            (omega[0] + n[9], omega[1] + n[10], omega[2] + n[11]),
        )

    def imu(self, estimate: OdomFields, quaternion: Quat, acceleration_world: Vec3) -> ImuFields:
        """The IMU message of a tick: estimate's attitude and raw gyro, true specific force.

        ``imu_specific_force_many`` computes the same values vectorised (bit-identical).
        """
        ax, ay, az = acceleration_world
        specific = rotate_inverse(quaternion, (ax, ay, az + self.gravity))
        return ImuFields(estimate.orientation, estimate.angular, specific)


def imu_specific_force_many(quaternion: np.ndarray, acceleration_world: np.ndarray,
                            gravity: float) -> np.ndarray:
    """Vectorised specific force of :meth:`Sensors.imu` over rows (N, 4) and (N, 3)."""
    acc = acceleration_world.copy()
    acc[:, 2] = acc[:, 2] + gravity
    return rotate_inverse_many(quaternion, acc)


def truth_linear_many(quaternion: np.ndarray, velocity_world: np.ndarray) -> np.ndarray:
    """Vectorised body-frame velocity of :func:`truth_fields` (bit-identical)."""
    return rotate_inverse_many(quaternion, velocity_world)
