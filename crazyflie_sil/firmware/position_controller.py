"""Position and velocity PIDs (``position_controller_pid.c``), firmware.md §5.

``update`` is ``positionController``: it runs the X/Y/Z position PIDs (per axis, only when that
axis is in absolute mode) and then ``velocityController`` in the same 100 Hz tick, returning the
roll/pitch setpoint (deg, legacy pitch: + = nose up) and the thrust (PWM counts).

* 2021.06 (:class:`PositionController2021`): the six PIDs run in the **world frame**; the
  velocity-PID outputs Ux, Uy are rotated by the measured yaw ψ into
  pitch_sp = −(Ux·cosψ + Uy·sinψ), roll_sp = −Uy·cosψ + Ux·sinψ (§5 "2021.06").
* 2026.08 (:class:`PositionController2026`): setpoint position, measured position and measured
  velocity are rotated into the **yaw-aligned frame** first; pitch_sp = −PID_vx, roll_sp = −PID_vy;
  the thrust is finally clamped to [0, 65535] (§5 "2022.01 and newest").

Both: roll/pitch setpoints clamped to ±rpLimit (2021) / ±rLimit, ±pLimit (2026);
thrust = thrustScale·PID_vz + thrustBase, raised to at least thrustMin; output limits
±velMax·1.1 (position X/Y), ±max(zVelMax, 0.5)·1.1 (position Z, "for the ROS landing
detector"), ±limit·1.1 (VX/VY) and ±(65535 div 2)/thrustScale = ±32.767 (VZ). The firmware sets
these limits at the start of every call; since parameters are fixed at construction here, they
are set once in ``__init__`` (same numbers). All six PIDs have their derivative low-passed at
20 Hz, sampled at 100 Hz (§4) — irrelevant with the default gains (kd = 0), not with plan gains.

Axes not in absolute mode take the commanded velocity instead (world frame unless
``velocity_body``); the emulated setpoint source only uses absolute mode, and "no setpoint"
(all modes disabled, zero velocity) — see :mod:`.controller`.
"""

from __future__ import annotations

import math

from .pid import Pid, make_pid

__all__ = ["POSITION_RATE", "POSITION_DT", "THRUST_SCALE", "VEL_MAX_OVERHEAD",
           "RP_LIMIT_OVERHEAD", "PositionController", "PositionController2021",
           "PositionController2026", "make_position_controller"]

POSITION_RATE = 100
"""Hz, ``POSITION_RATE`` (firmware.md §1)."""
POSITION_DT = 1.0 / POSITION_RATE
"""s, the compile-time dt of the position and velocity PIDs (firmware.md §1)."""
POS_VEL_FILTER_CUTOFF = 20.0
"""Hz, the D-filter cutoff of all six position/velocity PIDs (firmware.md §4)."""
THRUST_SCALE = 1000.0
"""PWM counts per unit of VZ-PID output (firmware.md §4, "thrustScale")."""
VEL_MAX_OVERHEAD = 1.1
RP_LIMIT_OVERHEAD = 1.1
"""The 1.1 overhead factors on the position and velocity output limits (firmware.md §4, §5)."""
Z_VEL_MAX_FLOOR = 0.5
"""m/s, floor of the z position-PID limit "for the ROS landing detector" (firmware.md §5)."""
UINT16_MAX = 65535

_DEG2RAD = math.pi / 180.0


class PositionController:
    """Gains, limits and the six PIDs shared by both variants; ``params`` is a full tree."""

    __slots__ = ("variant", "pid_x", "pid_y", "pid_z", "pid_vx", "pid_vy", "pid_vz",
                 "thrust_base", "thrust_min", "thrust_scale", "roll_limit", "pitch_limit",
                 "x_vel_max", "y_vel_max", "z_vel_max", "velocity_setpoint")

    def __init__(self, variant: str, params: dict[str, float]) -> None:
        self.variant = variant
        new = variant == "2026.08"
        if new:
            self.roll_limit = params["posCtlPid.rLimit"]
            self.pitch_limit = params["posCtlPid.pLimit"]
            self.x_vel_max = params["posCtlPid.xVelMax"]
            self.y_vel_max = params["posCtlPid.yVelMax"]
        else:
            self.roll_limit = self.pitch_limit = params["posCtlPid.rpLimit"]
            self.x_vel_max = self.y_vel_max = params["posCtlPid.xyVelMax"]
        self.z_vel_max = params["posCtlPid.zVelMax"]
        self.thrust_base = params["posCtlPid.thrustBase"]
        self.thrust_min = params["posCtlPid.thrustMin"]
        self.thrust_scale = THRUST_SCALE

        def pid(group: str, ax: str, limit: float) -> Pid:
            kff = params.get(f"{group}.{ax}Kff", 0.0)
            return make_pid(variant, params[f"{group}.{ax}Kp"], params[f"{group}.{ax}Ki"],
                            params[f"{group}.{ax}Kd"], POSITION_DT, kff=kff,
                            sampling_rate=POSITION_RATE, cutoff_freq=POS_VEL_FILTER_CUTOFF,
                            enable_d_filter=True, output_limit=limit)

        # Output limits as positionController / velocityController set them (firmware.md §5).
        self.pid_x = pid("posCtlPid", "x", self.x_vel_max * VEL_MAX_OVERHEAD)
        self.pid_y = pid("posCtlPid", "y", self.y_vel_max * VEL_MAX_OVERHEAD)
        self.pid_z = pid("posCtlPid", "z", max(self.z_vel_max, Z_VEL_MAX_FLOOR)
                         * VEL_MAX_OVERHEAD)
        # VX feeds pitch, VY feeds roll (firmware.md §5).
        self.pid_vx = pid("velCtlPid", "vx", self.pitch_limit * RP_LIMIT_OVERHEAD)
        self.pid_vy = pid("velCtlPid", "vy", self.roll_limit * RP_LIMIT_OVERHEAD)
        self.pid_vz = pid("velCtlPid", "vz", (UINT16_MAX // 2) / self.thrust_scale)
        self.velocity_setpoint = (0.0, 0.0, 0.0)

    def update(self, setpoint_position: tuple[float, float, float],
               setpoint_velocity: tuple[float, float, float],
               mode_abs: tuple[bool, bool, bool], velocity_body: bool,
               position: tuple[float, float, float], velocity: tuple[float, float, float],
               yaw_deg: float) -> tuple[float, float, float]:
        """``positionController`` + ``velocityController``: return (roll_sp, pitch_sp, thrust).

        ``mode_abs`` is per axis (x, y, z): True = modeAbs (run the position PID), False = use
        ``setpoint_velocity``. Afterwards :attr:`velocity_setpoint` holds the velocity
        setpoint in the **world** frame (m/s), for telemetry.
        """
        raise NotImplementedError  # pragma: no cover

    def _thrust(self, vz_sp: float, vz: float) -> float:
        thrust = self.pid_vz.update(vz_sp, vz) * self.thrust_scale + self.thrust_base
        if thrust < self.thrust_min:
            thrust = self.thrust_min
        return thrust

    def reset_all(self, x: float, y: float, z: float) -> None:
        """``positionControllerResetAllPID``: 2021 ignores the position; 2026 resets the
        position PIDs to it and the velocity PIDs to 0 (firmware.md §2, §6)."""
        self.pid_x.reset(x)
        self.pid_y.reset(y)
        self.pid_z.reset(z)
        self.pid_vx.reset(0.0)
        self.pid_vy.reset(0.0)
        self.pid_vz.reset(0.0)

    def reset_filters(self) -> None:
        """Re-initialise the six D filters (2026.08 ``controllerPidReinitialize``, §6)."""
        for p in (self.pid_x, self.pid_y, self.pid_z, self.pid_vx, self.pid_vy, self.pid_vz):
            p.filter_reset()


class PositionController2021(PositionController):
    """World-frame PIDs, output rotated by the measured yaw (firmware.md §5 "2021.06")."""

    __slots__ = ()

    def update(self, setpoint_position: tuple[float, float, float],
               setpoint_velocity: tuple[float, float, float],
               mode_abs: tuple[bool, bool, bool], velocity_body: bool,
               position: tuple[float, float, float], velocity: tuple[float, float, float],
               yaw_deg: float) -> tuple[float, float, float]:
        yaw = yaw_deg * _DEG2RAD
        cosyaw = math.cos(yaw)
        sinyaw = math.sin(yaw)
        sx, sy, sz = setpoint_position
        svx, svy, svz = setpoint_velocity
        x, y, z = position
        # Position stage: the result replaces setpoint.velocity (the struct is modified).
        if velocity_body:
            vx_sp = svx * cosyaw - svy * sinyaw
            vy_sp = svy * cosyaw + svx * sinyaw
        else:
            vx_sp = svx
            vy_sp = svy
        if mode_abs[0]:
            vx_sp = self.pid_x.update(sx, x)
        if mode_abs[1]:
            vy_sp = self.pid_y.update(sy, y)
        vz_sp = self.pid_z.update(sz, z) if mode_abs[2] else svz
        self.velocity_setpoint = (vx_sp, vy_sp, vz_sp)
        # Velocity stage, world frame.
        vx, vy, vz = velocity
        ux = self.pid_vx.update(vx_sp, vx)
        uy = self.pid_vy.update(vy_sp, vy)
        pitch = -(ux * cosyaw) - (uy * sinyaw)
        roll = -(uy * cosyaw) + (ux * sinyaw)
        lim = self.roll_limit
        if roll < -lim:
            roll = -lim
        elif roll > lim:
            roll = lim
        lim = self.pitch_limit
        if pitch < -lim:
            pitch = -lim
        elif pitch > lim:
            pitch = lim
        return roll, pitch, self._thrust(vz_sp, vz)


class PositionController2026(PositionController):
    """Yaw-aligned PIDs, inputs rotated by the measured yaw (firmware.md §5, "2022.01 and on")."""

    __slots__ = ()

    def update(self, setpoint_position: tuple[float, float, float],
               setpoint_velocity: tuple[float, float, float],
               mode_abs: tuple[bool, bool, bool], velocity_body: bool,
               position: tuple[float, float, float], velocity: tuple[float, float, float],
               yaw_deg: float) -> tuple[float, float, float]:
        yaw = yaw_deg * _DEG2RAD
        cosyaw = math.cos(yaw)
        sinyaw = math.sin(yaw)
        sx, sy, sz = setpoint_position
        svx, svy, svz = setpoint_velocity
        x, y, z = position
        # Everything into the yaw-aligned frame: x_b = x·cosψ + y·sinψ, y_b = −x·sinψ + y·cosψ.
        if velocity_body:
            vx_sp = svx
            vy_sp = svy
        else:
            vx_sp = svx * cosyaw + svy * sinyaw
            vy_sp = -svx * sinyaw + svy * cosyaw
        if mode_abs[0]:
            vx_sp = self.pid_x.update(sx * cosyaw + sy * sinyaw, x * cosyaw + y * sinyaw)
        if mode_abs[1]:
            vy_sp = self.pid_y.update(-sx * sinyaw + sy * cosyaw, -x * sinyaw + y * cosyaw)
        vz_sp = self.pid_z.update(sz, z) if mode_abs[2] else svz
        # The setpoint is const in this version: the velocity setpoint is a local; report it
        # in the world frame for telemetry.
        self.velocity_setpoint = (vx_sp * cosyaw - vy_sp * sinyaw,
                                  vx_sp * sinyaw + vy_sp * cosyaw, vz_sp)
        vx, vy, vz = velocity
        pitch = -self.pid_vx.update(vx_sp, vx * cosyaw + vy * sinyaw)
        roll = -self.pid_vy.update(vy_sp, -vx * sinyaw + vy * cosyaw)
        lim = self.roll_limit
        if roll < -lim:
            roll = -lim
        elif roll > lim:
            roll = lim
        lim = self.pitch_limit
        if pitch < -lim:
            pitch = -lim
        elif pitch > lim:
            pitch = lim
        thrust = self._thrust(vz_sp, vz)
        if thrust < 0.0:
            thrust = 0.0
        elif thrust > UINT16_MAX:
            thrust = float(UINT16_MAX)
        return roll, pitch, thrust


def make_position_controller(variant: str, params: dict[str, float]) -> PositionController:
    """The position controller of ``variant`` built from a full parameter tree."""
    if variant == "2021.06":
        return PositionController2021(variant, params)
    if variant == "2026.08":
        return PositionController2026(variant, params)
    raise ValueError(f"variant: unknown firmware variant {variant!r}")
