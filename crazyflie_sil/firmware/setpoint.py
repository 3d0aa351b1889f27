"""The firmware's ``setpoint_t`` (``stabilizer_types.h``): what the commander hands the
controller each tick, with a mode per axis (commander.md §2).

Every setpoint source of the firmware fills one of these: the high-level commander (x, y, z,
yaw absolute, with velocity, acceleration and jerk feed-forward), the generic streaming packets
(position, velocity world, z distance, hover, full state, legacy attitude + thrust, manual),
and stop (the null setpoint: every mode disabled, thrust 0). The controller reads the modes:
``x``/``y``/``z`` absolute run the position PID, velocity skips it and uses ``velocity``;
``roll``/``pitch`` absolute take ``attitude`` as the attitude setpoint, velocity takes
``attitude_rate`` as the rate setpoint; ``yaw`` absolute takes ``attitude.yaw``, velocity
integrates ``attitude_rate.yaw``; ``z`` disabled means ``thrust`` is used directly.

Values are the struct's float32 (rounded when the setpoint is made); angles in degrees,
rates in deg/s, position m, velocity m/s, acceleration m/s², jerk m/s³, world frame
(``velocity_body``: x/y velocity in the yaw-aligned body frame), as the firmware's fields.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import IntEnum

import numpy as np

from .cfloat import ZERO, f32

__all__ = ["AXES", "Mode", "Setpoint", "null_setpoint", "position_setpoint"]


class Mode(IntEnum):
    """``stab_mode_t``."""

    DISABLE = 0
    ABS = 1
    VELOCITY = 2


AXES = ("x", "y", "z", "roll", "pitch", "yaw", "quat")
"""The fields of ``setpoint_t.mode``, in the struct's order."""

Vec3f = tuple[np.float32, np.float32, np.float32]
_ZERO4 = (ZERO, ZERO, ZERO, ZERO)


def _vec(v: Sequence[float] | None, n: int = 3) -> tuple[np.float32, ...]:
    if v is None:
        return (ZERO,) * n
    if len(v) != n:
        raise ValueError(f"expected {n} values, got {len(v)}")
    return tuple(f32(x) for x in v)


class Setpoint:
    """One ``setpoint_t``. Construct with keywords; omitted fields are those of the
    zero-filled struct: every mode disabled, every value 0 (the quaternion (x, y, z, w) too,
    which only an absolute ``quat`` mode reads)."""

    __slots__ = ("timestamp", "attitude", "attitude_rate", "attitude_quaternion", "thrust",
                 "position", "velocity", "acceleration", "jerk", "velocity_body", "mode")

    def __init__(self, *, timestamp: int = 0, attitude: Sequence[float] | None = None,
                 attitude_rate: Sequence[float] | None = None,
                 attitude_quaternion: Sequence[float] | None = None, thrust: float = 0.0,
                 position: Sequence[float] | None = None,
                 velocity: Sequence[float] | None = None,
                 acceleration: Sequence[float] | None = None,
                 jerk: Sequence[float] | None = None, velocity_body: bool = False,
                 mode: dict[str, Mode] | None = None) -> None:
        self.timestamp = int(timestamp)
        self.attitude: Vec3f = _vec(attitude)              # type: ignore[assignment]
        self.attitude_rate: Vec3f = _vec(attitude_rate)    # type: ignore[assignment]
        self.attitude_quaternion = _vec(attitude_quaternion, 4)  # x, y, z, w
        self.thrust = f32(thrust)
        self.position: Vec3f = _vec(position)              # type: ignore[assignment]
        self.velocity: Vec3f = _vec(velocity)              # type: ignore[assignment]
        self.acceleration: Vec3f = _vec(acceleration)      # type: ignore[assignment]
        self.jerk: Vec3f = _vec(jerk)                      # type: ignore[assignment]
        self.velocity_body = bool(velocity_body)
        modes = dict.fromkeys(AXES, Mode.DISABLE)
        for axis, m in (mode or {}).items():
            if axis not in modes:
                raise ValueError(f"mode: unknown axis {axis!r} (axes: {', '.join(AXES)})")
            modes[axis] = Mode(m)
        self.mode: tuple[Mode, ...] = tuple(modes[a] for a in AXES)

    @classmethod
    def of_float32(cls, *, position: Vec3f, velocity: Vec3f, acceleration: Vec3f, jerk: Vec3f,
                   attitude: Vec3f, attitude_rate: Vec3f, mode: tuple[Mode, ...]) -> Setpoint:
        """What the constructor makes of these values when they are float32 already (its
        ``f32`` leaves a float32 as it is) and ``mode`` is the whole tuple in :data:`AXES`
        order: the high-level commander's setpoint of every tick, without converting again."""
        sp = cls.__new__(cls)
        sp.timestamp = 0
        sp.attitude, sp.attitude_rate = attitude, attitude_rate
        sp.attitude_quaternion = _ZERO4
        sp.thrust = ZERO
        sp.position, sp.velocity, sp.acceleration, sp.jerk = position, velocity, acceleration, jerk
        sp.velocity_body = False
        sp.mode = mode
        return sp

    def mode_of(self, axis: str) -> Mode:
        return self.mode[AXES.index(axis)]

    def __repr__(self) -> str:
        modes = ", ".join(f"{a}={m.name.lower()}" for a, m in zip(AXES, self.mode, strict=True)
                          if m != Mode.DISABLE)
        return (f"Setpoint({modes or 'all disabled'}; position={tuple(map(float, self.position))}"
                f", velocity={tuple(map(float, self.velocity))}, "
                f"attitude={tuple(map(float, self.attitude))}, thrust={float(self.thrust)})")


def null_setpoint(timestamp: int = 0) -> Setpoint:
    """The zero setpoint (stop, an idle high-level commander): every mode disabled,
    thrust 0 — the controller resets its PIDs and the motors stop."""
    return Setpoint(timestamp=timestamp)


def position_setpoint(x: float, y: float, z: float, yaw_deg: float,
                      timestamp: int = 0) -> Setpoint:
    """The position packet's setpoint (``cmd_position``): x, y, z and yaw absolute."""
    return Setpoint(timestamp=timestamp, position=(x, y, z), attitude=(0.0, 0.0, yaw_deg),
                    mode={"x": Mode.ABS, "y": Mode.ABS, "z": Mode.ABS, "yaw": Mode.ABS})
