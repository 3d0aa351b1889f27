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

Two implementations of the same thing: :class:`ReferenceController` composes the stage objects
of :mod:`.position_controller`, :mod:`.attitude_controller` and :mod:`.power_distribution` one
firmware function per call, and :class:`FirmwareController` (the one to use) calls the 100 Hz
position stage the same way but inlines the gyro filter and the 500 Hz attitude/rate PIDs and
uses the one-call mixers, because the simulator calls it 1000 times per simulated second and
CPython's call overhead dominates. ``test/test_firmware_controller.py`` checks the two
number-for-number over random flights of both variants.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from .attitude_controller import ATTITUDE_DT, ATTITUDE_RATE, INT16_MAX, AttitudeController
from .lpf2p import Lpf2p
from .params import check_variant, default_params, validate_params
from .position_controller import POSITION_RATE, PositionController, make_position_controller
from .power_distribution import power_distribution, power_distribution_2021, power_distribution_2026

__all__ = ["FirmwareController", "ReferenceController", "GYRO_LPF_SAMPLE_RATE",
           "GYRO_LPF_CUTOFF_FREQ", "RATE_MAIN_LOOP"]

RATE_MAIN_LOOP = 1000
"""Hz, the stabilizer loop (firmware.md §1)."""
GYRO_LPF_SAMPLE_RATE = 1000.0
GYRO_LPF_CUTOFF_FREQ = 80.0
"""Hz: the BMI088 driver's gyro low-pass (firmware.md §1)."""
ATTITUDE_DIVIDER = RATE_MAIN_LOOP // ATTITUDE_RATE  # 2
POSITION_DIVIDER = RATE_MAIN_LOOP // POSITION_RATE  # 10

Vec3 = tuple[float, float, float]
Setpoint = tuple[float, float, float, float]

_INT16_MAX_F = float(INT16_MAX)  # float constant: float/int mixed comparisons are slow
_ZERO3 = (0.0, 0.0, 0.0)
_ABS3 = (True, True, True)
_DISABLED3 = (False, False, False)


class ReferenceController:
    """The plain composition of the stage objects, one call per firmware function.

    Slow but easy to read against firmware.md §6; :class:`FirmwareController` must give
    exactly the same numbers (tested). Same constructor and :meth:`step` as the fast class.
    """

    def __init__(self, variant: str = "2026.08", params: Mapping[str, float] | None = None,
                 gyro_lpf_hz: float = GYRO_LPF_CUTOFF_FREQ) -> None:
        self.variant = check_variant(variant)
        full = default_params(self.variant)
        full.update(validate_params(self.variant, params))
        self.params = full
        self.gyro_lpf_hz = _check_gyro_lpf(gyro_lpf_hz)
        self.reset()

    def reset(self) -> None:
        self.pos = make_position_controller(self.variant, self.params)
        self.att = AttitudeController(self.variant, self.params)
        self.gyro_lpf = [Lpf2p(GYRO_LPF_SAMPLE_RATE, self.gyro_lpf_hz) for _ in range(3)]
        self.attitude_desired = [0.0, 0.0, 0.0]
        self.rate_desired = (0.0, 0.0, 0.0)
        self.actuator_thrust = 0.0
        self.thrust = 0.0
        self.control = (0, 0, 0)
        self.previous_mode_abs = False  # the firmware's zero-initialised mode struct
        self.velocity_setpoint = _ZERO3
        self.gyro_filtered = _ZERO3
        self.motors = (0, 0, 0, 0)

    def _reinitialize(self, position: Vec3, attitude: Vec3) -> None:
        """2026.08 ``controllerPidReinitialize`` (firmware.md §6)."""
        self.pos.reset_all(*position)
        self.pos.reset_filters()
        self.att.reset_all(*attitude)
        self.attitude_desired[0] = attitude[0]
        self.attitude_desired[1] = attitude[1]

    def step(self, tick: int, setpoint: Setpoint | None, position: Vec3, velocity: Vec3,
             attitude_deg: Vec3, gyro_deg_s: Vec3) -> tuple[int, int, int, int]:
        new = self.variant == "2026.08"
        if self.gyro_lpf_hz > 0.0:
            gyro = tuple(f.apply(g) for f, g in zip(self.gyro_lpf, gyro_deg_s, strict=True))
        else:
            gyro = tuple(gyro_deg_s)
        self.gyro_filtered = gyro
        mode_abs = setpoint is not None
        if new and mode_abs != self.previous_mode_abs:
            self.previous_mode_abs = mode_abs
            self._reinitialize(position, attitude_deg)
        ad = self.attitude_desired
        attitude_tick = tick % ATTITUDE_DIVIDER == 0
        if attitude_tick and mode_abs:
            ad[2] = setpoint[3]
        if tick % POSITION_DIVIDER == 0:
            if mode_abs:
                sp_pos, modes = (setpoint[0], setpoint[1], setpoint[2]), _ABS3
            else:
                sp_pos, modes = _ZERO3, _DISABLED3
            ad[0], ad[1], self.actuator_thrust = self.pos.update(
                sp_pos, _ZERO3, modes, False, position, velocity, attitude_deg[2])
            self.velocity_setpoint = self.pos.velocity_setpoint
        if attitude_tick:
            if not mode_abs:
                self.actuator_thrust = 0.0
                ad[0] = ad[1] = 0.0
            self.rate_desired = self.att.correct_attitude(*attitude_deg, *ad)
            self.att.correct_rate(gyro[0], -gyro[1], gyro[2], *self.rate_desired)
            r, p, y = self.att.actuator_output()
            self.control = (r, p, -y)
        self.thrust = self.actuator_thrust
        if self.thrust == 0:
            self.control = (0, 0, 0)
            self.att.reset_all(*attitude_deg)
            self.pos.reset_all(*position)
            ad[2] = attitude_deg[2]
            if new:
                self._reinitialize(position, attitude_deg)
        self.motors = power_distribution(self.variant, self.thrust, *self.control,
                                         int(self.params["powerDist.idleThrust"]))
        return self.motors

    @property
    def attitude_setpoint(self) -> Vec3:
        return (self.attitude_desired[0], self.attitude_desired[1], self.attitude_desired[2])

    @property
    def rate_setpoint(self) -> Vec3:
        return self.rate_desired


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
    unfiltered, for a controller fed already-filtered rates). Parameters are resolved once
    here; they cannot change afterwards.

    The PID state lives in the stage objects (:class:`~.position_controller.PositionController`,
    :class:`~.attitude_controller.AttitudeController` and their :class:`~.pid.Pid`), whose
    reset methods are used as they are. The 500 Hz attitude and rate PIDs, the gyro filter
    and the mixer are inlined in :meth:`step` (call overhead is most of the cost in CPython);
    the inlined code updates only the state that affects later outputs (integral, previous
    error/measurement, filter delay line), not the PIDs' logging fields.
    """

    __slots__ = ("_variant", "_params", "_gyro_lpf_hz", "_new", "_pos", "_att", "_idle",
                 "_mixer", "_gyro_on", "_g_b0", "_g_b1", "_g_a1", "_g_a2", "_gx1", "_gx2",
                 "_gy1", "_gy2", "_gz1", "_gz2", "_pids", "_roll_sp", "_pitch_sp", "_yaw_sp",
                 "_rr_sp", "_pr_sp", "_yr_sp", "_thrust", "_c_roll", "_c_pitch", "_c_yaw",
                 "_prev_mode_abs", "_motors", "_motors_zero", "_gx", "_gy", "_gz")

    def __init__(self, variant: str = "2026.08", params: Mapping[str, float] | None = None,
                 gyro_lpf_hz: float = GYRO_LPF_CUTOFF_FREQ) -> None:
        self._variant = check_variant(variant)
        full = default_params(self._variant)
        full.update(validate_params(self._variant, params))
        self._params = full
        self._gyro_lpf_hz = _check_gyro_lpf(gyro_lpf_hz)
        self._new = self._variant == "2026.08"
        self._idle = int(full["powerDist.idleThrust"])
        self._mixer = power_distribution_2026 if self._new else power_distribution_2021
        self._motors_zero = self._mixer(0.0, 0, 0, 0, self._idle)
        self._gyro_on = self._gyro_lpf_hz > 0.0
        # One gyro biquad per axis, all with the same coefficients (firmware.md §1, §3).
        gyro_filter = Lpf2p(GYRO_LPF_SAMPLE_RATE, self._gyro_lpf_hz)
        self._g_b0, self._g_b1 = gyro_filter.b0, gyro_filter.b1  # b2 == b0
        self._g_a1, self._g_a2 = gyro_filter.a1, gyro_filter.a2
        self.reset()

    def reset(self) -> None:
        """Back to the just-constructed state (fresh PIDs, filters, setpoints, tick gating)."""
        self._pos: PositionController = make_position_controller(self._variant, self._params)
        att = self._att = AttitudeController(self._variant, self._params)
        pids = (att.pid_roll, att.pid_pitch, att.pid_yaw, att.pid_roll_rate,
                att.pid_pitch_rate, att.pid_yaw_rate)
        # What the inlined attitude/rate code assumes (firmware constants, firmware.md §4, §7).
        assert all(not p.enable_d_filter and p.output_limit == 0.0 and p.i_limit != 0.0
                   and p.dt == ATTITUDE_DT for p in pids)
        self._pids = pids
        self._gx1 = self._gx2 = self._gy1 = self._gy2 = self._gz1 = self._gz2 = 0.0
        self._roll_sp = self._pitch_sp = self._yaw_sp = 0.0
        self._rr_sp = self._pr_sp = self._yr_sp = 0.0
        self._thrust = 0.0
        self._c_roll = self._c_pitch = self._c_yaw = 0
        self._prev_mode_abs = False
        self._motors = (0, 0, 0, 0)
        self._gx = self._gy = self._gz = 0.0

    def step(self, tick: int, setpoint: Setpoint | None, position: Vec3, velocity: Vec3,
             attitude_deg: Vec3, gyro_deg_s: Vec3) -> tuple[int, int, int, int]:
        """Run firmware tick ``tick`` (1, 2, 3, … at 1 kHz); return the four PWM counts.

        Units (firmware.md §9): setpoint (x, y, z m world ENU, yaw deg) or None; position m;
        velocity m/s world; attitude deg (roll, legacy pitch + = nose up, yaw); gyro deg/s body.
        """
        # -- sensor driver: 2nd-order low-pass on each gyro axis (lpf2pApply, §1, §3) --
        gx, gy, gz = gyro_deg_s
        if self._gyro_on:
            b0 = self._g_b0
            b1 = self._g_b1
            a1 = self._g_a1
            a2 = self._g_a2
            d1 = self._gx1
            d2 = self._gx2
            s = gx - a1 * d1 - a2 * d2
            if s - s != 0.0:  # not finite → the input sample (§3)
                s = gx
            self._gx2 = d1
            self._gx1 = s
            gx = b0 * s + b1 * d1 + b0 * d2
            d1 = self._gy1
            d2 = self._gy2
            s = gy - a1 * d1 - a2 * d2
            if s - s != 0.0:
                s = gy
            self._gy2 = d1
            self._gy1 = s
            gy = b0 * s + b1 * d1 + b0 * d2
            d1 = self._gz1
            d2 = self._gz2
            s = gz - a1 * d1 - a2 * d2
            if s - s != 0.0:
                s = gz
            self._gz2 = d1
            self._gz1 = s
            gz = b0 * s + b1 * d1 + b0 * d2
        self._gx = gx
        self._gy = gy
        self._gz = gz

        # -- controllerPid (§6) --
        mode_abs = setpoint is not None
        new = self._new
        if new and mode_abs is not self._prev_mode_abs:
            self._prev_mode_abs = mode_abs
            self._reinitialize(position, attitude_deg)
        if tick % ATTITUDE_DIVIDER:
            # Not an attitude tick: thrust and controls are those of the last tick, so are
            # the motors -- unless the thrust is 0 (reset every tick, §6 step 5).
            if self._thrust == 0:
                self._thrust_zero(position, attitude_deg)
                self._motors = self._motors_zero
            return self._motors

        roll, pitch, yaw = attitude_deg
        if mode_abs:
            self._yaw_sp = yaw_sp = setpoint[3]
        else:
            yaw_sp = self._yaw_sp
        if tick % POSITION_DIVIDER == 0:
            if mode_abs:
                sp_pos, modes = (setpoint[0], setpoint[1], setpoint[2]), _ABS3
            else:
                sp_pos, modes = _ZERO3, _DISABLED3
            self._roll_sp, self._pitch_sp, self._thrust = self._pos.update(
                sp_pos, _ZERO3, modes, False, position, velocity, yaw)
        if mode_abs:
            roll_sp = self._roll_sp
            pitch_sp = self._pitch_sp
        else:
            # Manual overrides with the null setpoint: thrust and roll/pitch from it (0).
            self._thrust = 0.0
            self._roll_sp = self._pitch_sp = roll_sp = pitch_sp = 0.0

        # -- attitude PIDs, deg → deg/s (§7); inline of Pid.update, no filter, no limit --
        dt = ATTITUDE_DT
        p_roll, p_pitch, p_yaw, p_rr, p_pr, p_yr = self._pids
        p = p_roll
        e = roll_sp - roll
        if new:
            deriv = (p.prev_measured - roll) / dt
            p.prev_measured = roll
        else:
            deriv = (e - p.prev_error) / dt
            p.prev_error = e
        if deriv != deriv:
            deriv = 0.0
        i = p.integ + e * dt
        lim = p.i_limit
        if i > lim:
            i = lim
        elif i < -lim:
            i = -lim
        p.integ = i
        rr = p.kp * e + p.ki * i + p.kd * deriv
        if new:
            rr += p.kff * roll_sp

        p = p_pitch
        e = pitch_sp - pitch
        if new:
            deriv = (p.prev_measured - pitch) / dt
            p.prev_measured = pitch
        else:
            deriv = (e - p.prev_error) / dt
            p.prev_error = e
        if deriv != deriv:
            deriv = 0.0
        i = p.integ + e * dt
        lim = p.i_limit
        if i > lim:
            i = lim
        elif i < -lim:
            i = -lim
        p.integ = i
        pr = p.kp * e + p.ki * i + p.kd * deriv
        if new:
            pr += p.kff * pitch_sp

        # Yaw: error wrapped once into ±180 (2021: pidSetError; 2026: isYawAngle, which also
        # wraps the measurement difference of the derivative).
        p = p_yaw
        e = yaw_sp - yaw
        if e > 180.0:
            e -= 360.0
        elif e < -180.0:
            e += 360.0
        if new:
            delta = p.prev_measured - yaw
            if delta > 180.0:
                delta -= 360.0
            elif delta < -180.0:
                delta += 360.0
            deriv = delta / dt
            p.prev_measured = yaw
        else:
            deriv = (e - p.prev_error) / dt
            p.prev_error = e
            p.error = e
        if deriv != deriv:
            deriv = 0.0
        i = p.integ + e * dt
        lim = p.i_limit
        if i > lim:
            i = lim
        elif i < -lim:
            i = -lim
        p.integ = i
        yr = p.kp * e + p.ki * i + p.kd * deriv
        if new:
            yr += p.kff * yaw_sp
        self._rr_sp = rr
        self._pr_sp = pr
        self._yr_sp = yr

        # -- rate PIDs on (gyro.x, −gyro.y, gyro.z), deg/s → int16 (§6, §7) --
        p = p_rr
        e = rr - gx
        if new:
            deriv = (p.prev_measured - gx) / dt
            p.prev_measured = gx
        else:
            deriv = (e - p.prev_error) / dt
            p.prev_error = e
        if deriv != deriv:
            deriv = 0.0
        i = p.integ + e * dt
        lim = p.i_limit
        if i > lim:
            i = lim
        elif i < -lim:
            i = -lim
        p.integ = i
        v = p.kp * e + p.ki * i + p.kd * deriv
        if new:
            v += p.kff * rr
        c_roll = (INT16_MAX if v > _INT16_MAX_F else -INT16_MAX if v < -_INT16_MAX_F
                  else int(v) if v == v else 0)  # saturate_int16

        gy = -gy
        p = p_pr
        e = pr - gy
        if new:
            deriv = (p.prev_measured - gy) / dt
            p.prev_measured = gy
        else:
            deriv = (e - p.prev_error) / dt
            p.prev_error = e
        if deriv != deriv:
            deriv = 0.0
        i = p.integ + e * dt
        lim = p.i_limit
        if i > lim:
            i = lim
        elif i < -lim:
            i = -lim
        p.integ = i
        v = p.kp * e + p.ki * i + p.kd * deriv
        if new:
            v += p.kff * pr
        c_pitch = (INT16_MAX if v > _INT16_MAX_F else -INT16_MAX if v < -_INT16_MAX_F
                   else int(v) if v == v else 0)

        p = p_yr
        e = yr - gz
        if new:
            deriv = (p.prev_measured - gz) / dt
            p.prev_measured = gz
        else:
            deriv = (e - p.prev_error) / dt
            p.prev_error = e
        if deriv != deriv:
            deriv = 0.0
        i = p.integ + e * dt
        lim = p.i_limit
        if i > lim:
            i = lim
        elif i < -lim:
            i = -lim
        p.integ = i
        v = p.kp * e + p.ki * i + p.kd * deriv
        if new:
            v += p.kff * yr
        c_yaw = -(INT16_MAX if v > _INT16_MAX_F else -INT16_MAX if v < -_INT16_MAX_F
                  else int(v) if v == v else 0)  # control.yaw is negated (§6)

        # -- control.thrust = latest thrust; thrust 0 → zero + reset (§6); mixing (§8) --
        thrust = self._thrust
        if thrust == 0:
            self._thrust_zero(position, attitude_deg)
            self._motors = motors = self._motors_zero
            return motors
        self._c_roll = c_roll
        self._c_pitch = c_pitch
        self._c_yaw = c_yaw
        self._motors = motors = self._mixer(thrust, c_roll, c_pitch, c_yaw, self._idle)
        return motors

    def _reinitialize(self, position: Vec3, attitude: Vec3) -> None:
        """2026.08 ``controllerPidReinitialize`` (firmware.md §6): position PIDs to the
        current position, velocity PIDs to 0, D filters re-initialised, attitude PIDs to the
        current attitude, rate PIDs to 0, roll/pitch setpoint to the current roll/pitch."""
        pos = self._pos
        pos.reset_all(position[0], position[1], position[2])
        pos.reset_filters()
        self._att.reset_all(attitude[0], attitude[1], attitude[2])
        self._roll_sp = attitude[0]
        self._pitch_sp = attitude[1]

    def _thrust_zero(self, position: Vec3, attitude: Vec3) -> None:
        """control.thrust == 0 (firmware.md §6): zero controls, reset all 12 PIDs."""
        self._c_roll = self._c_pitch = self._c_yaw = 0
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
        """(vx, vy, vz) m/s world, as computed on the last position tick."""
        return self._pos.velocity_setpoint

    @property
    def attitude_setpoint(self) -> Vec3:
        """(roll, pitch legacy, yaw) deg: the firmware's ``attitudeDesired`` after the tick."""
        return (self._roll_sp, self._pitch_sp, self._yaw_sp)

    @property
    def rate_setpoint(self) -> Vec3:
        """(roll, pitch legacy, yaw) deg/s: ``rateDesired`` of the last attitude tick."""
        return (self._rr_sp, self._pr_sp, self._yr_sp)

    @property
    def thrust(self) -> float:
        """control.thrust, PWM counts (float)."""
        return self._thrust

    @property
    def control(self) -> tuple[int, int, int]:
        """(roll, pitch, yaw) int16 as sent to the mixer (yaw already negated)."""
        return (self._c_roll, self._c_pitch, self._c_yaw)

    @property
    def motors(self) -> tuple[int, int, int, int]:
        """The four PWM counts of the last tick."""
        return self._motors

    @property
    def gyro_filtered(self) -> Vec3:
        """The gyro after the driver's low-pass, deg/s body (y not negated)."""
        return (self._gx, self._gy, self._gz)

    def __repr__(self) -> str:
        return (f"FirmwareController(variant={self._variant!r}, "
                f"gyro_lpf_hz={self._gyro_lpf_hz!r})")
