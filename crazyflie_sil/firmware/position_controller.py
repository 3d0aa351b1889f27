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

Per axis (``mode_abs``): x, y, z in modeAbs run the position PID, whose output replaces the
setpoint velocity; any other mode (velocity, and disabled alike: the C tests only for modeAbs)
takes the setpoint velocity as it is. Its frame: world unless ``velocity_body``, whose x, y are
in the yaw-aligned body frame. 2021.06 rotates a body-frame command into the world frame
(vx_w = vx_b·cosψ − vy_b·sinψ, vy_w = vy_b·cosψ + vx_b·sinψ) and leaves a world one as is;
2026.08 rotates a world-frame command into the yaw-aligned frame and leaves a body one as is.
z is always world. Both stages run on every position tick whatever the modes; which of their
outputs are used is :mod:`.controller`'s business (manual overrides, firmware.md §6).

Arithmetic is float32 in the C's order (:mod:`.cfloat`): the yaw in radians is
``(yaw · (float)M_PI) / 180.0f``, its sine and cosine ``sinf``/``cosf``; limits, gains and the
thrust base/minimum are the float32 (or uint16) values of the firmware's variables.
"""

from __future__ import annotations

import numpy as np

from .cfloat import M_PI_F, ZERO, constrain, cosf, f32, sinf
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

_180 = f32(180.0)
_UINT16_MAX_F = f32(UINT16_MAX)
_OVERHEAD = f32(VEL_MAX_OVERHEAD)  # velMaxOverhead = rpLimitOverhead = 1.10f
_Z_VEL_FLOOR = f32(Z_VEL_MAX_FLOOR)
Vec3f = tuple[np.float32, np.float32, np.float32]


def yaw_cos_sin(yaw_deg: np.float32) -> tuple[np.float32, np.float32]:
    """``cosf(yaw * (float)M_PI / 180.0f)`` and the ``sinf`` of the same (both variants)."""
    yaw = yaw_deg * M_PI_F / _180
    return cosf(yaw), sinf(yaw)


class PositionController:
    """Gains, limits and the six PIDs shared by both variants; ``params`` is a full tree."""

    __slots__ = ("variant", "pid_x", "pid_y", "pid_z", "pid_vx", "pid_vy", "pid_vz",
                 "thrust_base", "thrust_min", "thrust_scale", "roll_limit", "pitch_limit",
                 "x_vel_max", "y_vel_max", "z_vel_max", "velocity_setpoint",
                 "velocity_desired")

    def __init__(self, variant: str, params: dict[str, float]) -> None:
        self.variant = variant
        new = variant == "2026.08"
        if new:
            self.roll_limit = f32(params["posCtlPid.rLimit"])
            self.pitch_limit = f32(params["posCtlPid.pLimit"])
            self.x_vel_max = f32(params["posCtlPid.xVelMax"])
            self.y_vel_max = f32(params["posCtlPid.yVelMax"])
        else:
            self.roll_limit = self.pitch_limit = f32(params["posCtlPid.rpLimit"])
            self.x_vel_max = self.y_vel_max = f32(params["posCtlPid.xyVelMax"])
        self.z_vel_max = f32(params["posCtlPid.zVelMax"])
        # uint16_t in the firmware's struct; the parameter tree holds integers
        self.thrust_base = f32(int(params["posCtlPid.thrustBase"]))
        self.thrust_min = f32(int(params["posCtlPid.thrustMin"]))
        self.thrust_scale = f32(THRUST_SCALE)

        def pid(group: str, ax: str, limit: float) -> Pid:
            kff = params.get(f"{group}.{ax}Kff", 0.0)
            return make_pid(variant, params[f"{group}.{ax}Kp"], params[f"{group}.{ax}Ki"],
                            params[f"{group}.{ax}Kd"], POSITION_DT, kff=kff,
                            sampling_rate=POSITION_RATE, cutoff_freq=POS_VEL_FILTER_CUTOFF,
                            enable_d_filter=True, output_limit=limit)

        # Output limits as positionController / velocityController set them (firmware.md §5),
        # in float32: xVelMax * velMaxOverhead, fmaxf(zVelMax, 0.5f) * velMaxOverhead, …
        self.pid_x = pid("posCtlPid", "x", self.x_vel_max * _OVERHEAD)
        self.pid_y = pid("posCtlPid", "y", self.y_vel_max * _OVERHEAD)
        z_vel_max = self.z_vel_max
        if not z_vel_max >= _Z_VEL_FLOOR:  # fmaxf: NaN gives the other operand
            z_vel_max = _Z_VEL_FLOOR
        self.pid_z = pid("posCtlPid", "z", z_vel_max * _OVERHEAD)
        # VX feeds pitch, VY feeds roll (firmware.md §5).
        self.pid_vx = pid("velCtlPid", "vx", self.pitch_limit * _OVERHEAD)
        self.pid_vy = pid("velCtlPid", "vy", self.roll_limit * _OVERHEAD)
        self.pid_vz = pid("velCtlPid", "vz", f32(UINT16_MAX // 2) / self.thrust_scale)
        self.velocity_setpoint: Vec3f = (ZERO, ZERO, ZERO)
        self.velocity_desired: Vec3f = (ZERO, ZERO, ZERO)

    def update(self, setpoint_position: Vec3f, setpoint_velocity: Vec3f,
               mode_abs: tuple[bool, bool, bool], velocity_body: bool, position: Vec3f,
               velocity: Vec3f, yaw_deg: np.float32
               ) -> tuple[np.float32, np.float32, np.float32]:
        """``positionController`` + ``velocityController``: return (roll_sp, pitch_sp, thrust).

        ``mode_abs`` is per axis (x, y, z): True = modeAbs (run the position PID), False = use
        ``setpoint_velocity`` (world frame, or x, y in the yaw-aligned frame with
        ``velocity_body``; see the module docstring for each variant's rotation).
        Afterwards :attr:`velocity_desired` holds the velocity PIDs' desired values in the
        variant's frame (the firmware's ``posCtl.targetVX`` …) and :attr:`velocity_setpoint`
        the same in the **world** frame (m/s), for telemetry.
        """
        raise NotImplementedError  # pragma: no cover

    def _thrust(self, vz_sp: np.float32, vz: np.float32) -> np.float32:
        thrust = self.pid_vz.update(vz_sp, vz) * self.thrust_scale + self.thrust_base
        if thrust < self.thrust_min:
            thrust = self.thrust_min
        return thrust

    def reset_all(self, x: np.float32, y: np.float32, z: np.float32) -> None:
        """``positionControllerResetAllPID``: 2021 ignores the position; 2026 resets the
        position PIDs to it and the velocity PIDs to 0 (firmware.md §2, §6)."""
        self.pid_x.reset(x)
        self.pid_y.reset(y)
        self.pid_z.reset(z)
        self.pid_vx.reset(ZERO)
        self.pid_vy.reset(ZERO)
        self.pid_vz.reset(ZERO)

    def reset_filters(self) -> None:
        """Re-initialise the six D filters (2026.08 ``controllerPidReinitialize``, §6)."""
        for p in (self.pid_x, self.pid_y, self.pid_z, self.pid_vx, self.pid_vy, self.pid_vz):
            p.filter_reset()


class PositionController2021(PositionController):
    """World-frame PIDs, output rotated by the measured yaw (firmware.md §5 "2021.06")."""

    __slots__ = ()

    def update(self, setpoint_position: Vec3f, setpoint_velocity: Vec3f,
               mode_abs: tuple[bool, bool, bool], velocity_body: bool, position: Vec3f,
               velocity: Vec3f, yaw_deg: np.float32
               ) -> tuple[np.float32, np.float32, np.float32]:
        cosyaw, sinyaw = yaw_cos_sin(yaw_deg)
        sx, sy, sz = setpoint_position
        vx_sp, vy_sp, vz_sp = setpoint_velocity
        x, y, z = position
        # Position stage: the result replaces setpoint.velocity (the struct is modified).
        if mode_abs[0]:
            vx_sp_new = self.pid_x.update(sx, x)
        elif velocity_body:
            vx_sp_new = vx_sp * cosyaw - vy_sp * sinyaw
        else:
            vx_sp_new = vx_sp
        if mode_abs[1]:
            vy_sp = self.pid_y.update(sy, y)
        elif velocity_body:
            vy_sp = vy_sp * cosyaw + vx_sp * sinyaw
        vx_sp = vx_sp_new
        if mode_abs[2]:
            vz_sp = self.pid_z.update(sz, z)
        self.velocity_setpoint = self.velocity_desired = (vx_sp, vy_sp, vz_sp)
        # Velocity stage, world frame.
        vx, vy, vz = velocity
        roll_raw = self.pid_vx.update(vx_sp, vx)
        pitch_raw = self.pid_vy.update(vy_sp, vy)
        pitch = -(roll_raw * cosyaw) - (pitch_raw * sinyaw)
        roll = -(pitch_raw * cosyaw) + (roll_raw * sinyaw)
        lim = self.roll_limit
        roll = constrain(roll, -lim, lim)
        pitch = constrain(pitch, -lim, lim)
        return roll, pitch, self._thrust(vz_sp, vz)


class PositionController2026(PositionController):
    """Yaw-aligned PIDs, inputs rotated by the measured yaw (firmware.md §5, "2022.01 and on")."""

    __slots__ = ()

    def update(self, setpoint_position: Vec3f, setpoint_velocity: Vec3f,
               mode_abs: tuple[bool, bool, bool], velocity_body: bool, position: Vec3f,
               velocity: Vec3f, yaw_deg: np.float32
               ) -> tuple[np.float32, np.float32, np.float32]:
        cosyaw, sinyaw = yaw_cos_sin(yaw_deg)
        sx, sy, sz = setpoint_position
        gvx, gvy, vz_sp = setpoint_velocity
        x, y, z = position
        # Into the yaw-aligned frame: x_b = x·cosψ + y·sinψ, y_b = −x·sinψ + y·cosψ.
        if mode_abs[0]:
            vx_sp = self.pid_x.update(sx * cosyaw + sy * sinyaw, x * cosyaw + y * sinyaw)
        elif not velocity_body:
            vx_sp = gvx * cosyaw + gvy * sinyaw
        else:
            vx_sp = gvx
        if mode_abs[1]:
            vy_sp = self.pid_y.update(-sx * sinyaw + sy * cosyaw, -x * sinyaw + y * cosyaw)
        elif not velocity_body:
            vy_sp = gvy * cosyaw - gvx * sinyaw
        else:
            vy_sp = gvy
        if mode_abs[2]:
            vz_sp = self.pid_z.update(sz, z)
        # The setpoint is const in this version: the velocity setpoint is a local; report it
        # in the world frame too, for telemetry.
        self.velocity_desired = (vx_sp, vy_sp, vz_sp)
        self.velocity_setpoint = (vx_sp * cosyaw - vy_sp * sinyaw,
                                  vx_sp * sinyaw + vy_sp * cosyaw, vz_sp)
        vx, vy, vz = velocity
        pitch = -self.pid_vx.update(vx_sp, vx * cosyaw + vy * sinyaw)
        roll = -self.pid_vy.update(vy_sp, -vx * sinyaw + vy * cosyaw)
        lim = self.roll_limit
        roll = constrain(roll, -lim, lim)
        lim = self.pitch_limit
        pitch = constrain(pitch, -lim, lim)
        thrust = constrain(self._thrust(vz_sp, vz), ZERO, _UINT16_MAX_F)
        return roll, pitch, thrust


def make_position_controller(variant: str, params: dict[str, float]) -> PositionController:
    """The position controller of ``variant`` built from a full parameter tree."""
    if variant == "2021.06":
        return PositionController2021(variant, params)
    if variant == "2026.08":
        return PositionController2026(variant, params)
    raise ValueError(f"variant: unknown firmware variant {variant!r}")
