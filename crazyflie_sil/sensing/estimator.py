"""The estimator stand-in: ground truth + seeded noise → the controller's state estimate.

Messages carry what a ROS user expects (nav_msgs/Odometry: pose in ``world``, twist in the
body frame ``child_frame_id``), and the conversions to and from those fields live here and in
``model/frames.py`` so the fast path and the nodes compute bit-identical values.

**Input = the ground-truth Odometry, nothing else.** :meth:`Sensors.measure` takes exactly the
fields of ``ground_truth/odom`` (body twist included), so the ``sensors`` node needs one
message per tick and the plant publishes only the topics of design.md §4. The world velocity
the noise is added to is recovered by rotating the body twist back with the true attitude;
the fast path and the batch do the same, so every path sees the same (round-tripped) values.

**IMU**: the accelerometer reads the mean acceleration over the last tick, Δv/Δt of the
recovered world velocity (what a sampled accelerometer behind its anti-alias filter reports),
minus gravity, in the body frame; it reads +g at rest and on the ground.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from crazyflie_sil.model.frames import (
    Quat,
    Vec3,
    euler_to_quat,
    quat_to_euler,
    rotate,
    rotate_inverse,
    rotate_inverse_many,
)
from crazyflie_sil.sensing.noise import NoiseParams, SensorNoise

_PI = math.pi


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
    """Adds Table 3 noise to all 12 states; one :meth:`measure` (then :meth:`imu`) per tick."""

    __slots__ = ("noise", "gravity", "dt", "velocity_world", "_v_prev")

    def __init__(self, params: NoiseParams, seed: int, dt: float, gravity: float = 9.81) -> None:
        self.noise = SensorNoise(params, seed, dt)
        self.gravity = gravity
        self.dt = dt
        self.velocity_world: Vec3 | None = None
        """The true world velocity of the last :meth:`measure`, recovered from its body twist."""
        self._v_prev: Vec3 | None = None

    def reset(self) -> None:
        self.noise.reset()
        self.velocity_world = self._v_prev = None

    def measure(self, position: Vec3, quaternion: Quat, linear_body: Vec3,
                omega: Vec3) -> OdomFields:
        """The noisy estimate of one tick from the ground-truth Odometry fields.

        Noise goes on the position, the world velocity and the ZYX Euler angles, as in the
        report; the estimate's quaternion is built from the noisy angles and its twist is
        expressed in the (noisy) body frame.
        """
        n = self.noise.sample()
        v = rotate(quaternion, linear_body)
        self._v_prev = self.velocity_world if self.velocity_world is not None else v
        self.velocity_world = v
        w, x, y, z = quaternion
        roll, pitch, yaw = quat_to_euler(w, x, y, z)
        roll += n[6]
        pitch += n[7]
        yaw += n[8]
        if not -_PI < yaw <= _PI:
            yaw = math.atan2(math.sin(yaw), math.cos(yaw))
        q = euler_to_quat(roll, pitch, yaw)
        vel = (v[0] + n[3], v[1] + n[4], v[2] + n[5])
        return OdomFields(
            (position[0] + n[0], position[1] + n[1], position[2] + n[2]),
            q,
            rotate_inverse(q, vel),
            (omega[0] + n[9], omega[1] + n[10], omega[2] + n[11]),
        )

    def imu(self, estimate: OdomFields, quaternion: Quat) -> ImuFields:
        """The IMU message of the tick just measured: the estimate's attitude and raw gyro,
        and the true specific force (module docstring; :func:`imu_specific_force_many` is
        the same computation vectorised, bit-identical)."""
        v, p = self.velocity_world, self._v_prev
        if v is None or p is None:
            raise RuntimeError("Sensors.imu before Sensors.measure")
        dt = self.dt
        acc = ((v[0] - p[0]) / dt, (v[1] - p[1]) / dt, (v[2] - p[2]) / dt + self.gravity)
        return ImuFields(estimate.orientation, estimate.angular, rotate_inverse(quaternion, acc))


def imu_specific_force_many(quaternion: np.ndarray, velocity_world: np.ndarray,
                            previous: np.ndarray | None, dt: float,
                            gravity: float) -> np.ndarray:
    """Vectorised specific force of :meth:`Sensors.imu` over consecutive ticks.

    ``quaternion`` (N, 4) and ``velocity_world`` (N, 3) are ticks k0 … k0+N−1 (the velocity
    recovered by :meth:`Sensors.measure`); ``previous`` is the velocity of tick k0 − 1, or
    ``None`` when k0 is the first tick (then Δv = 0 there, as in :meth:`Sensors.imu`).
    """
    prev = np.empty_like(velocity_world)
    prev[1:] = velocity_world[:-1]
    prev[0] = velocity_world[0] if previous is None else previous
    acc = (velocity_world - prev) / dt
    acc[:, 2] = acc[:, 2] + gravity
    return rotate_inverse_many(quaternion, acc)

