"""``FirmwareController``: the tick-gated cascaded PID of ``controller_pid.c`` (firmware.md §1, §6).

One :meth:`FirmwareController.step` is one pass of the firmware's 1 kHz stabilizer loop after
the estimator: the sensor driver's 80 Hz gyro low-pass, ``controllerPid`` and power
distribution. Scheduling (firmware.md §1): a stage runs when ``tick % (1000 / rate) == 0``;
attitude + rate at 500 Hz (even ticks, dt 0.002 s), position + velocity at 100 Hz (ticks
divisible by 10, dt 0.01 s), power distribution every tick. Order inside ``controllerPid``:

1. (2026.08) the setpoint's mode struct differs from the previous call's (all seven modes, the
   firmware's ``memcmp``) → ``controllerPidReinitialize``;
2. (attitude ticks) yaw setpoint: yaw velocity mode integrates ``attitude_rate.yaw`` ·
   ``ATTITUDE_UPDATE_DT`` (2026.08: then the optional ``pid_attitude.yawMaxDelta`` limit);
   otherwise 2021.06 takes ``attitude.yaw`` whatever the mode, 2026.08 takes it in yaw
   absolute mode, the yaw of ``attitude_quaternion`` in quaternion mode and keeps the previous
   value else; the result is wrapped into [−180, 180] (``capAngle``, :func:`cap_angle`);
3. (position ticks) position PID (per axis in absolute mode) → velocity PID → roll/pitch
   setpoint and thrust; it runs whatever the modes (:mod:`.position_controller`);
4. (attitude ticks) manual overrides: z disabled → thrust = ``setpoint.thrust``; x or y
   disabled → roll/pitch setpoint = ``setpoint.attitude.roll/pitch``; attitude PID; roll or
   pitch in velocity (rate) mode → that rate setpoint = ``setpoint.attitude_rate`` (2021.06
   also resets that axis's attitude PID); rate PID on (gyro.x, −gyro.y, gyro.z); actuator
   outputs with control.yaw negated;
5. (every tick) control thrust = the latest thrust; if it is 0: controls zeroed, all 12 PIDs
   reset (variant-specific reset), yaw setpoint = measured yaw, and on 2026.08 also
   ``controllerPidReinitialize``.

The PID controller ignores the full-state fields ``acceleration`` and ``jerk`` (neither
``controller_pid.c`` nor ``position_controller_pid.c`` reads them). 2021.06's
``positionController`` writes its velocity setpoint back into the setpoint struct; the
commander copies a fresh setpoint every tick, so nothing of it survives the tick, and the
emulation never modifies the :class:`~.setpoint.Setpoint` it is given.

``setpoint`` is a :class:`~.setpoint.Setpoint` (any modes), ``None`` (the null setpoint: every
mode disabled, thrust 0, so motors are 0 and the PIDs are reset every tick; on 2021.06 with the
yaw setpoint held, see :meth:`FirmwareController.step`) or the common 4-tuple (x, y, z,
yaw_deg) with x, y, z and yaw absolute, the position packet's and the high-level commander's
setpoint without feed-forward. The 4-tuple takes an inlined path (the simulator's hot loop);
it computes exactly what the general path computes for :func:`~.setpoint.position_setpoint`
(``test/test_firmware_setpoint_modes.py``).

This module is only the orchestration of ``controllerPid``: every computation is a call into
the stage modules (:mod:`.lpf2p`, :mod:`.position_controller`, :mod:`.attitude_controller`,
:mod:`.power_distribution`), one call per firmware function, plus ``controller_pid.c``'s own
``capAngle`` and the ``quat2rpy``/``degrees`` of ``math3d.h`` it calls. The firmware's structs
hold float32: the inputs are rounded to float32 as they are written into them (``state_t``,
``sensorData_t``, ``setpoint_t``), and everything after is float32 arithmetic
(:mod:`.cfloat`); the read-outs give those float32 values as Python floats.
``test/test_firmware_controller.py`` replays the real firmware's recorded vectors through it
(every PWM equal) and pins its outputs bit for bit to recorded ones.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from .attitude_controller import ATTITUDE_RATE, AttitudeController
from .cfloat import M_PI_F, ZERO, f32
from .lpf2p import Lpf2p
from .params import check_variant, default_params, validate_params
from .position_controller import POSITION_RATE, PositionController, make_position_controller
from .power_distribution import power_distribution_2021, power_distribution_2026
from .setpoint import AXES, Mode, Setpoint

__all__ = ["ATTITUDE_UPDATE_DT", "FirmwareController", "GYRO_LPF_SAMPLE_RATE",
           "GYRO_LPF_CUTOFF_FREQ", "RATE_MAIN_LOOP", "atan2f", "cap_angle", "degrees",
           "quat2rpy_yaw"]

RATE_MAIN_LOOP = 1000
"""Hz, the stabilizer loop (firmware.md §1)."""
GYRO_LPF_SAMPLE_RATE = 1000.0
GYRO_LPF_CUTOFF_FREQ = 80.0
"""Hz: the BMI088 driver's gyro low-pass (firmware.md §1)."""
ATTITUDE_DIVIDER = RATE_MAIN_LOOP // ATTITUDE_RATE  # 2
POSITION_DIVIDER = RATE_MAIN_LOOP // POSITION_RATE  # 10

ATTITUDE_UPDATE_DT = f32(1.0) / f32(ATTITUDE_RATE)
"""``(float)(1.0f/ATTITUDE_RATE)``, s: the yaw-rate integration step (0.002f)."""

Vec3 = tuple[float, float, float]
Vec3f = tuple[np.float32, np.float32, np.float32]
PositionTuple = tuple[float, float, float, float]
"""(x, y, z, yaw_deg) with x, y, z and yaw absolute."""

_ZERO3 = (ZERO, ZERO, ZERO)
_ABS3 = (True, True, True)
_ABS = Mode.ABS
_VELOCITY = Mode.VELOCITY
_DISABLE = Mode.DISABLE
_NULL_MODES: tuple[Mode, ...] = (_DISABLE,) * len(AXES)
"""The null setpoint's modes (and the firmware's zero-initialised previous mode)."""
_POSITION_MODES: tuple[Mode, ...] = tuple(_ABS if a in ("x", "y", "z", "yaw") else _DISABLE
                                          for a in AXES)
"""The 4-tuple's modes: x, y, z, yaw absolute."""

_180 = f32(180.0)
_360 = f32(360.0)
_ONE = f32(1.0)
_TWO = f32(2.0)
_RAD_TO_DEG = _180 / M_PI_F  # math3d.h degrees(): (180.0f / M_PI_F) * radians
_CAP_QUICK = f32(540.0)
_CAP_EXACT_LIMIT = 2.0 ** 27


def cap_angle(angle: np.float32) -> np.float32:
    """``capAngle`` (``controller_pid.c``, both variants): subtract 360 while above 180, add
    360 while below −180, each step a float32 operation; NaN passes through.

    Beyond ±540 the loops' result is computed without running them (:func:`_cap_angle_far`):
    the same number, but a huge angle cannot spin the emulation."""
    result = angle
    if result > _CAP_QUICK or result < -_CAP_QUICK:
        result = _cap_angle_far(result)
    while result > _180:
        result = result - _360
    while result < -_180:
        result = result + _360
    return result


def _cap_angle_far(angle: np.float32) -> np.float32:
    """What ``capAngle``'s loops leave of |angle| > 540.

    Below 2²⁷ every step of the loops is exact in float32 (the angle and 360 are both
    multiples of the angle's ulp, ≤ 8), so the loops compute angle ∓ 360·n exactly, n the
    number of steps down to [−180, 180]; that is computed here in double (exact too). At or
    beyond 2²⁷ the firmware's steps round, and from 2³³ on (or for ±inf) ``x - 360.0f == x``:
    the loop never ends and the stabilizer task hangs. The emulation refuses those values."""
    x = float(angle)
    if not abs(x) < _CAP_EXACT_LIMIT:
        raise ValueError(f"yaw: {x!r} deg cannot be wrapped: the firmware's capAngle loops "
                         "for millions of steps or forever beyond ±2^27 deg")
    if x > 0.0:
        x = x - 360.0 * math.ceil((x - 180.0) / 360.0)
    else:
        x = x + 360.0 * math.ceil((-180.0 - x) / 360.0)
    return f32(x)


def atan2f(y: np.float32, x: np.float32) -> np.float32:
    """``atan2f`` as the double-precision arctangent of the float32 arguments, rounded once
    (the :mod:`.cfloat` convention for libm functions)."""
    return f32(math.atan2(y, x))


def degrees(radians: np.float32) -> np.float32:
    """``degrees`` (``math3d.h``): ``(180.0f / M_PI_F) * radians``."""
    return _RAD_TO_DEG * radians


def quat2rpy_yaw(qx: np.float32, qy: np.float32, qz: np.float32,
                 qw: np.float32) -> np.float32:
    """The yaw (``.z``, radians) of ``quat2rpy`` (``math3d.h``):
    ``atan2f(2.0f * (w·z + x·y), 1 - 2 * (y·y + z·z))``, float32 throughout."""
    return atan2f(_TWO * (qw * qz + qx * qy), _ONE - _TWO * (qy * qy + qz * qz))


_NO_SETPOINT = Setpoint()
"""What ``setpoint=None`` stands for: the null setpoint, but see :meth:`FirmwareController.step`
for its one difference on 2021.06."""


def _f32x3(v: Vec3) -> Vec3f:
    """Three values written into a float32 struct (``state.position``, …)."""
    x, y, z = v
    return f32(x), f32(y), f32(z)


def _check_gyro_lpf(gyro_lpf_hz: float) -> float:
    if isinstance(gyro_lpf_hz, bool) or not isinstance(gyro_lpf_hz, (int, float)):
        raise ValueError(f"gyro_lpf_hz: must be a number, got {gyro_lpf_hz!r}")
    v = float(gyro_lpf_hz)
    if not (math.isfinite(v) and 0.0 <= v < GYRO_LPF_SAMPLE_RATE / 2.0):
        raise ValueError(f"gyro_lpf_hz: must be 0 (off) or in (0, {GYRO_LPF_SAMPLE_RATE / 2:g})"
                         f" Hz (below Nyquist at 1 kHz), got {gyro_lpf_hz!r}")
    return v


class FirmwareController:
    """The firmware's controller + power distribution, one 1 kHz tick per :meth:`step`.

    ``params`` overrides firmware parameters by their parameter-tree name (see
    :mod:`.params`); the others keep the firmware defaults. ``gyro_lpf_hz`` is the cutoff of
    the sensor driver's gyro low-pass (80 Hz in the firmware; 0 feeds the gyro through
    unfiltered, for a controller fed already-filtered rates, as the recorded firmware vectors
    are). Parameters are resolved once here; they cannot change afterwards.

    State lives in the stage objects: three :class:`~.lpf2p.Lpf2p` (one per gyro axis), the
    :class:`~.position_controller.PositionController` and the
    :class:`~.attitude_controller.AttitudeController` with their :class:`~.pid.Pid`; this
    class keeps only ``controllerPid``'s own statics (attitudeDesired, rateDesired,
    actuatorThrust, the previous setpoint mode) and the last control and motor values.
    """

    __slots__ = ("_variant", "_params", "_gyro_lpf_hz", "_new", "_idle", "_mixer",
                 "_motors_zero", "_yaw_max_delta", "_gyro_lpf", "_pos", "_att", "_roll_sp",
                 "_pitch_sp", "_yaw_sp", "_rate_sp", "_thrust", "_control", "_prev_modes",
                 "_motors", "_gx", "_gy", "_gz")

    def __init__(self, variant: str = "2026.08", params: Mapping[str, float] | None = None,
                 gyro_lpf_hz: float = GYRO_LPF_CUTOFF_FREQ) -> None:
        self._variant = check_variant(variant)
        full = default_params(self._variant)
        full.update(validate_params(self._variant, params))
        self._params = full
        self._gyro_lpf_hz = _check_gyro_lpf(gyro_lpf_hz)
        self._new = self._variant == "2026.08"
        self._idle = int(full["powerDist.idleThrust"])
        # powerDistribution + the variant's saturation (firmware.md §8)
        self._mixer = power_distribution_2026 if self._new else power_distribution_2021
        self._motors_zero = self._mixer(ZERO, 0, 0, 0, self._idle)
        # attitudeControllerGetYawMaxDelta (2026.08; 0 = off, and 2021.06 has none)
        self._yaw_max_delta = f32(full.get("pid_attitude.yawMaxDelta", 0.0))
        self.reset()

    def reset(self) -> None:
        """Back to the just-constructed state (fresh PIDs, filters, setpoints, tick gating)."""
        if self._gyro_lpf_hz > 0.0:  # the driver's lpf2pInit, one filter per axis (§1, §3)
            self._gyro_lpf: tuple[Lpf2p, Lpf2p, Lpf2p] | None = tuple(
                Lpf2p(GYRO_LPF_SAMPLE_RATE, self._gyro_lpf_hz) for _ in range(3))
        else:
            self._gyro_lpf = None
        self._pos: PositionController = make_position_controller(self._variant, self._params)
        self._att = AttitudeController(self._variant, self._params)
        self._roll_sp = self._pitch_sp = self._yaw_sp = ZERO  # attitudeDesired
        self._rate_sp = _ZERO3  # rateDesired
        self._thrust = ZERO  # actuatorThrust
        self._control = (0, 0, 0)
        self._prev_modes = _NULL_MODES  # the firmware's zero-initialised mode struct
        self._motors = (0, 0, 0, 0)
        self._gx = self._gy = self._gz = ZERO

    def step(self, tick: int, setpoint: Setpoint | PositionTuple | None, position: Vec3,
             velocity: Vec3, attitude_deg: Vec3, gyro_deg_s: Vec3) -> tuple[int, int, int, int]:
        """Run firmware tick ``tick`` (1, 2, 3, … at 1 kHz); return the four PWM counts.

        ``setpoint``: a :class:`~.setpoint.Setpoint`, the 4-tuple (x, y, z m world ENU, yaw
        deg; x, y, z, yaw absolute) or None ("no setpoint"). Units (firmware.md §9):
        position m; velocity m/s world; attitude deg (roll, legacy pitch + = nose up, yaw);
        gyro deg/s body.

        None is the null setpoint (:func:`~.setpoint.null_setpoint`) with one difference, on
        2021.06 only: the yaw setpoint is held instead of taking the null setpoint's yaw 0.
        Motors, controls, thrust and PID states are the same either way (thrust 0 resets
        everything and sets the yaw setpoint to the measured yaw at the end of the tick); only
        the :attr:`rate_setpoint` read-out of those ticks differs. That is how the emulation
        behaved before setpoint modes existed, pinned by the recorded fixture of
        ``test/test_firmware_controller.py``; pass ``null_setpoint()`` for the firmware's
        numbers.
        """
        # -- sensor driver: sensorData.gyro (float32), applyAxis3fLpf (§1, §3) --
        gx, gy, gz = gyro_deg_s
        gx = f32(gx)
        gy = f32(gy)
        gz = f32(gz)
        lpf = self._gyro_lpf
        if lpf is not None:
            lpf_x, lpf_y, lpf_z = lpf
            gx = lpf_x.apply(gx)
            gy = lpf_y.apply(gy)
            gz = lpf_z.apply(gz)
        self._gx = gx
        self._gy = gy
        self._gz = gz
        if setpoint is None:
            setpoint = _NO_SETPOINT
        if isinstance(setpoint, Setpoint):
            return self._controller_pid(tick, setpoint, position, velocity, attitude_deg,
                                        gx, gy, gz)

        # -- controllerPid (§6) for the 4-tuple: _controller_pid with its modes folded in --
        if self._prev_modes is not _POSITION_MODES:
            prev = self._prev_modes
            self._prev_modes = _POSITION_MODES
            if self._new and prev != _POSITION_MODES:
                self._reinitialize(_f32x3(position), _f32x3(attitude_deg))
        if tick % ATTITUDE_DIVIDER:
            # No stage runs; thrust and controls are those of the last tick, so power
            # distribution would give the last motors again -- unless the thrust is 0
            # (zeroed and reset every tick, §6 step 5).
            if self._thrust == ZERO:
                self._thrust_zero(_f32x3(position), _f32x3(attitude_deg))
                self._motors = self._motors_zero
            return self._motors

        attitude = _f32x3(attitude_deg)
        roll, pitch, yaw = attitude
        yaw_cmd = setpoint[3]
        yaw_sp = f32(yaw_cmd)  # modeAbs, then capAngle (a no-op within ±180, NaN aside)
        if not -180.0 <= yaw_cmd <= 180.0:
            yaw_sp = cap_angle(yaw_sp)
        self._yaw_sp = yaw_sp
        if tick % POSITION_DIVIDER == 0:
            sp_pos = (f32(setpoint[0]), f32(setpoint[1]), f32(setpoint[2]))
            self._roll_sp, self._pitch_sp, self._thrust = self._pos.update(
                sp_pos, _ZERO3, _ABS3, False, _f32x3(position), _f32x3(velocity), yaw)
        att = self._att
        self._rate_sp = rr, pr, yr = att.correct_attitude(roll, pitch, yaw, self._roll_sp,
                                                         self._pitch_sp, yaw_sp)
        c_roll, c_pitch, c_yaw = att.correct_rate(gx, -gy, gz, rr, pr, yr)

        # -- control.thrust = latest thrust; thrust 0 → zero + reset (§6); mixing (§8) --
        thrust = self._thrust
        if thrust == ZERO:
            self._thrust_zero(_f32x3(position), attitude)
            self._motors = motors = self._motors_zero
            return motors
        c_yaw = -c_yaw  # control.yaw is the negated yaw output (§6)
        self._control = (c_roll, c_pitch, c_yaw)
        self._motors = motors = self._mixer(thrust, c_roll, c_pitch, c_yaw, self._idle)
        return motors

    def _controller_pid(self, tick: int, sp: Setpoint, position: Vec3, velocity: Vec3,
                        attitude_deg: Vec3, gx: np.float32, gy: np.float32,
                        gz: np.float32) -> tuple[int, int, int, int]:
        """``controllerPid`` + power distribution for any setpoint (steps 1–5 of the module
        docstring); the gyro is already filtered."""
        modes = sp.mode
        mode_x, mode_y, mode_z, mode_roll, mode_pitch, mode_yaw, mode_quat = modes
        # setpointModeChanged: memcmp of the whole mode struct with the previous call's
        prev = self._prev_modes
        if modes is not prev:
            self._prev_modes = modes
            if self._new and modes != prev:
                self._reinitialize(_f32x3(position), _f32x3(attitude_deg))
        if tick % ATTITUDE_DIVIDER:
            if self._thrust == ZERO:  # as in step
                self._thrust_zero(_f32x3(position), _f32x3(attitude_deg))
                self._motors = self._motors_zero
            return self._motors

        attitude = _f32x3(attitude_deg)
        roll, pitch, yaw = attitude
        self._yaw_sp = self._yaw_setpoint(sp, mode_yaw, mode_quat, yaw)
        if tick % POSITION_DIVIDER == 0:
            # positionController runs whatever the modes; an axis not in modeAbs takes the
            # setpoint velocity (velocity and disabled alike)
            self._roll_sp, self._pitch_sp, self._thrust = self._pos.update(
                _f32x3(sp.position), _f32x3(sp.velocity),
                (mode_x == _ABS, mode_y == _ABS, mode_z == _ABS), bool(sp.velocity_body),
                _f32x3(position), _f32x3(velocity), yaw)
        # Switch between manual and automatic position control
        if mode_z == _DISABLE:
            self._thrust = f32(sp.thrust)
        if mode_x == _DISABLE or mode_y == _DISABLE:
            sp_roll, sp_pitch, _ = sp.attitude
            self._roll_sp = f32(sp_roll)
            self._pitch_sp = f32(sp_pitch)
        att = self._att
        rr, pr, yr = att.correct_attitude(roll, pitch, yaw, self._roll_sp, self._pitch_sp,
                                          self._yaw_sp)
        # Rate mode for roll/pitch: the commanded rate replaces the attitude PID's output
        if mode_roll == _VELOCITY:
            rr = f32(sp.attitude_rate[0])
            if not self._new:
                att.reset_roll_attitude()
        if mode_pitch == _VELOCITY:
            pr = f32(sp.attitude_rate[1])
            if not self._new:
                att.reset_pitch_attitude()
        self._rate_sp = (rr, pr, yr)
        c_roll, c_pitch, c_yaw = att.correct_rate(gx, -gy, gz, rr, pr, yr)

        thrust = self._thrust  # control.thrust; thrust 0 → zero + reset (§6); mixing (§8)
        if thrust == ZERO:
            self._thrust_zero(_f32x3(position), attitude)
            self._motors = motors = self._motors_zero
            return motors
        c_yaw = -c_yaw
        self._control = (c_roll, c_pitch, c_yaw)
        self._motors = motors = self._mixer(thrust, c_roll, c_pitch, c_yaw, self._idle)
        return motors

    def _yaw_setpoint(self, sp: Setpoint, mode_yaw: Mode, mode_quat: Mode,
                      yaw: np.float32) -> np.float32:
        """attitudeDesired.yaw of this attitude tick (step 2 of the module docstring)."""
        yaw_sp = self._yaw_sp
        if mode_yaw == _VELOCITY:  # rate-controlled yaw moves the yaw angle setpoint
            yaw_sp = yaw_sp + f32(sp.attitude_rate[2]) * ATTITUDE_UPDATE_DT
            if self._new:
                yaw_sp = cap_angle(yaw_sp)
                max_delta = self._yaw_max_delta
                if max_delta != ZERO:  # keep it within ±yawMaxDelta of the measured yaw
                    delta = cap_angle(yaw_sp - yaw)
                    if delta > max_delta:
                        yaw_sp = yaw + max_delta
                    elif delta < -max_delta:
                        yaw_sp = yaw - max_delta
        elif not self._new:
            if sp is not _NO_SETPOINT:  # None holds the yaw setpoint (see step)
                yaw_sp = f32(sp.attitude[2])  # 2021.06: "else", whatever the yaw mode
        elif mode_yaw == _ABS:
            yaw_sp = f32(sp.attitude[2])
        elif mode_quat == _ABS:
            qx, qy, qz, qw = sp.attitude_quaternion
            yaw_sp = degrees(quat2rpy_yaw(f32(qx), f32(qy), f32(qz), f32(qw)))
        return cap_angle(yaw_sp)

    def _reinitialize(self, position: Vec3f, attitude: Vec3f) -> None:
        """2026.08 ``controllerPidReinitialize`` (firmware.md §6): position PIDs to the
        current position, velocity PIDs to 0, D filters re-initialised, attitude PIDs to the
        current attitude, rate PIDs to 0, roll/pitch setpoint to the current roll/pitch."""
        pos = self._pos
        pos.reset_all(position[0], position[1], position[2])
        pos.reset_filters()
        self._att.reset_all(attitude[0], attitude[1], attitude[2])
        self._roll_sp = attitude[0]
        self._pitch_sp = attitude[1]

    def _thrust_zero(self, position: Vec3f, attitude: Vec3f) -> None:
        """control.thrust == 0 (firmware.md §6): zero controls, reset all 12 PIDs."""
        self._control = (0, 0, 0)
        self._att.reset_all(attitude[0], attitude[1], attitude[2])
        self._pos.reset_all(position[0], position[1], position[2])
        self._yaw_sp = attitude[2]
        if self._new:
            self._reinitialize(position, attitude)

    # ---- read-only telemetry (the firmware's log variables after the tick) ----

    @property
    def variant(self) -> str:
        return self._variant

    @property
    def gyro_lpf_hz(self) -> float:
        return self._gyro_lpf_hz

    @property
    def params(self) -> dict[str, float]:
        """The full effective parameter tree (a copy)."""
        return dict(self._params)

    @property
    def velocity_setpoint(self) -> Vec3:
        """(vx, vy, vz) m/s world, as computed on the last position tick (float32 values)."""
        x, y, z = self._pos.velocity_setpoint
        return (float(x), float(y), float(z))

    @property
    def velocity_desired(self) -> Vec3:
        """The velocity PIDs' desired values (the firmware's ``posCtl.targetVX/VY/VZ``), m/s:
        yaw-aligned frame for x, y on 2026.08, world frame on 2021.06."""
        x, y, z = self._pos.velocity_desired
        return (float(x), float(y), float(z))

    @property
    def attitude_setpoint(self) -> Vec3:
        """(roll, pitch legacy, yaw) deg: the firmware's ``attitudeDesired`` after the tick."""
        return (float(self._roll_sp), float(self._pitch_sp), float(self._yaw_sp))

    @property
    def rate_setpoint(self) -> Vec3:
        """(roll, pitch legacy, yaw) deg/s: ``rateDesired`` of the last attitude tick."""
        r, p, y = self._rate_sp
        return (float(r), float(p), float(y))

    @property
    def setpoint_mode(self) -> dict[str, Mode]:
        """The modes of the last step's setpoint, by axis (``x`` … ``quat``); all disabled
        before the first step and for None. 2026.08 re-initialises when these change."""
        return dict(zip(AXES, self._prev_modes, strict=True))

    @property
    def thrust(self) -> float:
        """``actuatorThrust`` (= control.thrust), PWM counts, a float32 value."""
        return float(self._thrust)

    @property
    def control(self) -> tuple[int, int, int]:
        """(roll, pitch, yaw) int16 as sent to the mixer (yaw already negated)."""
        return self._control

    @property
    def motors(self) -> tuple[int, int, int, int]:
        """The four PWM counts of the last tick."""
        return self._motors

    @property
    def gyro_filtered(self) -> Vec3:
        """The gyro after the driver's low-pass, deg/s body (y not negated)."""
        return (float(self._gx), float(self._gy), float(self._gz))

    def __repr__(self) -> str:
        return (f"FirmwareController(variant={self._variant!r}, "
                f"gyro_lpf_hz={self._gyro_lpf_hz!r})")
