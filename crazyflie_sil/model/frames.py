"""Frame conversions in scalar maths (REP-103: world ENU, body FLU; quaternions w, x, y, z).

Scalar on purpose: these run several times per 2 ms tick, and numpy's per-call overhead on
3- and 4-vectors costs more than the arithmetic. The same functions serve the fast path and
the ROS nodes, so both produce bit-identical message fields.
"""

from __future__ import annotations

from math import asin, atan2, cos, sin

import numpy as np

Quat = tuple[float, float, float, float]
Vec3 = tuple[float, float, float]


def euler_to_quat(roll: float, pitch: float, yaw: float) -> Quat:
    """ZYX (yaw, then pitch, then roll) Euler angles in rad → unit quaternion body→world."""
    cr, sr = cos(0.5 * roll), sin(0.5 * roll)
    cp, sp = cos(0.5 * pitch), sin(0.5 * pitch)
    cy, sy = cos(0.5 * yaw), sin(0.5 * yaw)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def quat_to_euler(w: float, x: float, y: float, z: float) -> Vec3:
    """Unit quaternion body→world → ZYX Euler angles (roll, pitch, yaw) in rad."""
    sinp = 2.0 * (w * y - z * x)
    if sinp > 1.0:
        sinp = 1.0
    elif sinp < -1.0:
        sinp = -1.0
    return (
        atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
        asin(sinp),
        atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)),
    )


def rotate(q: Quat, v: Vec3) -> Vec3:
    """Rotate body-frame vector ``v`` into the world frame with body→world quaternion ``q``."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = 2 * (q_vec × v); v' = v + w t + q_vec × t
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


def rotate_inverse(q: Quat, v: Vec3) -> Vec3:
    """Rotate world-frame vector ``v`` into the body frame (inverse of :func:`rotate`):
    :func:`rotate` with the conjugate quaternion."""
    w, x, y, z = q
    return rotate((w, -x, -y, -z), v)


def rotate_many(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectorised :func:`rotate` over rows: ``q`` (N, 4) w, x, y, z and ``v`` (N, 3).

    The expression is the scalar one, operation for operation (only +, −, ×, which IEEE
    754 rounds identically in numpy and in Python floats), so a value computed here on the
    fast path equals, bit for bit, the same value computed per message in a node.
    """
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    vx, vy, vz = v[:, 0], v[:, 1], v[:, 2]
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return np.stack((
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    ), axis=1)


def rotate_inverse_many(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Vectorised :func:`rotate_inverse` (bit-identical to it, see :func:`rotate_many`)."""
    conj = q * np.array([1.0, -1.0, -1.0, -1.0])
    return rotate_many(conj, v)
