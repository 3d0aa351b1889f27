"""``FirmwareController``: the tick-gated cascaded PID of ``controller_pid.c`` (firmware.md §1, §6).

One :meth:`FirmwareController.step` is one pass of the firmware's 1 kHz stabilizer loop after
the estimator: the sensor driver's 80 Hz gyro low-pass, ``controllerPid`` and power
distribution. Scheduling (firmware.md §1): a stage runs when ``tick % (1000 / rate) == 0``;
attitude + rate at 500 Hz (even ticks, dt 0.002 s), position + velocity at 100 Hz (ticks
divisible by 10, dt 0.01 s), power distribution every tick. Order inside ``controllerPid``:

1. (2026.08) setpoint mode changed since the last call → ``controllerPidReinitialize``;
2. (attitude ticks) yaw setpoint: modeAbs → the commanded yaw;
3. (position ticks) position PID → velocity PID → roll/pitch setpoint and thrust;
4. (attitude ticks) manual overrides (modes disabled: thrust and roll/pitch from the raw
   setpoint, i.e. 0 for "no setpoint"), attitude PID, rate PID on (gyro.x, −gyro.y, gyro.z),
   actuator outputs with control.yaw negated;
5. (every tick) control thrust = the latest thrust; if it is 0: controls zeroed, all 12 PIDs
   reset (variant-specific reset), yaw setpoint = measured yaw, and on 2026.08 also
   ``controllerPidReinitialize``.

"No setpoint" (``setpoint=None``) is the firmware's null setpoint: all modes disabled, thrust 0,
so motors are 0 and the PIDs are reset every tick. Every ``setpoint`` given is all-modes
absolute (x, y, z, yaw).

This module is only the orchestration of ``controllerPid``: every computation is a call into
the stage modules (:mod:`.lpf2p`, :mod:`.position_controller`, :mod:`.attitude_controller`,
:mod:`.power_distribution`), one call per firmware function. The firmware's structs hold
float32: the inputs are rounded to float32 as they are written into them (``state_t``,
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
from .cfloat import ZERO, f32
from .lpf2p import Lpf2p
from .params import check_variant, default_params, validate_params
from .position_controller import POSITION_RATE, PositionController, make_position_controller
from .power_distribution import power_distribution_2021, power_distribution_2026

__all__ = ["FirmwareController", "GYRO_LPF_SAMPLE_RATE", "GYRO_LPF_CUTOFF_FREQ",
           "RATE_MAIN_LOOP"]

RATE_MAIN_LOOP = 1000
"""Hz, the stabilizer loop (firmware.md §1)."""
GYRO_LPF_SAMPLE_RATE = 1000.0
GYRO_LPF_CUTOFF_FREQ = 80.0
"""Hz: the BMI088 driver's gyro low-pass (firmware.md §1)."""
ATTITUDE_DIVIDER = RATE_MAIN_LOOP // ATTITUDE_RATE  # 2
POSITION_DIVIDER = RATE_MAIN_LOOP // POSITION_RATE  # 10

Vec3 = tuple[float, float, float]
Vec3f = tuple[np.float32, np.float32, np.float32]
Setpoint = tuple[float, float, float, float]

_ZERO3 = (ZERO, ZERO, ZERO)
_ABS3 = (True, True, True)
_DISABLED3 = (False, False, False)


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
                 "_motors_zero", "_gyro_lpf", "_pos", "_att", "_roll_sp", "_pitch_sp",
                 "_yaw_sp", "_rate_sp", "_thrust", "_control", "_prev_mode_abs", "_motors",
                 "_gx", "_gy", "_gz")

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
        self._prev_mode_abs = False  # the firmware's zero-initialised mode struct
        self._motors = (0, 0, 0, 0)
        self._gx = self._gy = self._gz = ZERO

    def step(self, tick: int, setpoint: Setpoint | None, position: Vec3, velocity: Vec3,
             attitude_deg: Vec3, gyro_deg_s: Vec3) -> tuple[int, int, int, int]:
        """Run firmware tick ``tick`` (1, 2, 3, … at 1 kHz); return the four PWM counts.

        Units (firmware.md §9): setpoint (x, y, z m world ENU, yaw deg) or None; position m;
        velocity m/s world; attitude deg (roll, legacy pitch + = nose up, yaw); gyro deg/s body.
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

        # -- controllerPid (§6) --
        mode_abs = setpoint is not None
        if self._new and mode_abs is not self._prev_mode_abs:
            self._prev_mode_abs = mode_abs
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
        if mode_abs:
            self._yaw_sp = f32(setpoint[3])
        if tick % POSITION_DIVIDER == 0:
            if mode_abs:
                sp_pos, modes = (f32(setpoint[0]), f32(setpoint[1]), f32(setpoint[2])), _ABS3
            else:
                sp_pos, modes = _ZERO3, _DISABLED3
            self._roll_sp, self._pitch_sp, self._thrust = self._pos.update(
                sp_pos, _ZERO3, modes, False, _f32x3(position), _f32x3(velocity), yaw)
        if not mode_abs:
            # Manual overrides with the null setpoint: thrust and roll/pitch from it (0).
            self._thrust = ZERO
            self._roll_sp = self._pitch_sp = ZERO
        att = self._att
        self._rate_sp = rr, pr, yr = att.correct_attitude(roll, pitch, yaw, self._roll_sp,
                                                         self._pitch_sp, self._yaw_sp)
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
