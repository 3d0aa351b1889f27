"""Attitude and attitude-rate PIDs (``attitude_pid_controller.c``), firmware.md §7.

Both stages run at 500 Hz with dt = 0.002 s (firmware.md §1):

* **attitude** (deg → deg/s): roll and pitch PIDs on setpoint − measured (legacy pitch on both
  sides); the yaw error is wrapped **once** into ±180 — outside the PID and injected with
  ``pidSetError`` in 2021.06, inside ``pidUpdate`` with ``isYawAngle`` in 2026.08. No output
  limit; integration limits 20 / 20 / 360; kd only on yaw (0.35).
* **rate** (deg/s → actuator units): three PIDs, integration limits 33.3 / 33.3 / 166.7, no
  output limit in the PID; each output is saturated to ±32767 and truncated toward 0 to an
  int16 (:func:`saturate_int16`).

The D filters are disabled on all six PIDs in every version (15/30 Hz are defined, unused).
Inputs and outputs are float32 (:mod:`.cfloat`); the rate outputs are ints.
"""

from __future__ import annotations

import numpy as np

from .cfloat import INT16_MAX, ZERO, f32, to_int16_saturated
from .pid import Pid, make_pid

__all__ = ["ATTITUDE_RATE", "ATTITUDE_DT", "INT16_MAX", "AttitudeController",
           "saturate_int16"]

ATTITUDE_RATE = 500
"""Hz, ``ATTITUDE_RATE`` (firmware.md §1)."""
ATTITUDE_DT = 1.0 / ATTITUDE_RATE
"""s, ``ATTITUDE_UPDATE_DT`` (firmware.md §1); the PIDs hold it as float32."""
ATTITUDE_LPF_CUTOFF = 15.0
ATTITUDE_RATE_LPF_CUTOFF = 30.0
"""Hz, defined in the firmware but disabled (firmware.md §4, §7)."""
_180 = f32(180.0)
_360 = f32(360.0)

# Integration limits on ∫e dt (firmware.md §4), fixed firmware constants.
PID_ROLL_INTEGRATION_LIMIT = 20.0
PID_PITCH_INTEGRATION_LIMIT = 20.0
PID_YAW_INTEGRATION_LIMIT = 360.0
PID_ROLL_RATE_INTEGRATION_LIMIT = 33.3
PID_PITCH_RATE_INTEGRATION_LIMIT = 33.3
PID_YAW_RATE_INTEGRATION_LIMIT = 166.7


saturate_int16 = to_int16_saturated
"""``saturateSignedInt16`` (:func:`.cfloat.to_int16_saturated`)."""


class AttitudeController:
    """The six attitude/rate PIDs of one firmware variant and their last outputs."""

    __slots__ = ("variant", "pid_roll", "pid_pitch", "pid_yaw", "pid_roll_rate",
                 "pid_pitch_rate", "pid_yaw_rate", "roll_output", "pitch_output",
                 "yaw_output", "yaw_error_outside")

    def __init__(self, variant: str, params: dict[str, float]) -> None:
        self.variant = variant
        self.yaw_error_outside = variant == "2021.06"
        """2021.06 wraps the yaw error outside the PID (``pidSetError``); 2026.08 inside."""

        def pid(group: str, ax: str, i_limit: float, cutoff: float,
                is_yaw: bool = False) -> Pid:
            kff = params.get(f"{group}.{ax}_kff", 0.0)
            return make_pid(variant, params[f"{group}.{ax}_kp"], params[f"{group}.{ax}_ki"],
                            params[f"{group}.{ax}_kd"], ATTITUDE_DT, kff=kff,
                            sampling_rate=ATTITUDE_RATE, cutoff_freq=cutoff,
                            enable_d_filter=False, i_limit=i_limit,
                            is_yaw_angle=is_yaw and variant != "2021.06")

        self.pid_roll = pid("pid_attitude", "roll", PID_ROLL_INTEGRATION_LIMIT,
                            ATTITUDE_LPF_CUTOFF)
        self.pid_pitch = pid("pid_attitude", "pitch", PID_PITCH_INTEGRATION_LIMIT,
                             ATTITUDE_LPF_CUTOFF)
        self.pid_yaw = pid("pid_attitude", "yaw", PID_YAW_INTEGRATION_LIMIT,
                           ATTITUDE_LPF_CUTOFF, is_yaw=True)
        self.pid_roll_rate = pid("pid_rate", "roll", PID_ROLL_RATE_INTEGRATION_LIMIT,
                                 ATTITUDE_RATE_LPF_CUTOFF)
        self.pid_pitch_rate = pid("pid_rate", "pitch", PID_PITCH_RATE_INTEGRATION_LIMIT,
                                  ATTITUDE_RATE_LPF_CUTOFF)
        self.pid_yaw_rate = pid("pid_rate", "yaw", PID_YAW_RATE_INTEGRATION_LIMIT,
                                ATTITUDE_RATE_LPF_CUTOFF)
        self.roll_output = self.pitch_output = self.yaw_output = 0

    def correct_attitude(self, roll: np.float32, pitch: np.float32, yaw: np.float32,
                         roll_sp: np.float32, pitch_sp: np.float32, yaw_sp: np.float32
                         ) -> tuple[np.float32, np.float32, np.float32]:
        """``attitudeControllerCorrectAttitudePID``: return the rate setpoints (deg/s)."""
        roll_rate_sp = self.pid_roll.update(roll_sp, roll)
        pitch_rate_sp = self.pid_pitch.update(pitch_sp, pitch)
        pid_yaw = self.pid_yaw
        if self.yaw_error_outside:
            # Old: wrap once outside the PID, inject with pidSetError (firmware.md §7).
            err = yaw_sp - yaw
            if err > _180:
                err = err - _360
            elif err < -_180:
                err = err + _360
            pid_yaw.set_error(err)
            yaw_rate_sp = pid_yaw.update(yaw_sp, yaw, False)
        else:
            yaw_rate_sp = pid_yaw.update(yaw_sp, yaw)  # isYawAngle wraps inside
        return roll_rate_sp, pitch_rate_sp, yaw_rate_sp

    def correct_rate(self, roll_rate: np.float32, pitch_rate: np.float32,
                     yaw_rate: np.float32, roll_rate_sp: np.float32,
                     pitch_rate_sp: np.float32, yaw_rate_sp: np.float32
                     ) -> tuple[int, int, int]:
        """``attitudeControllerCorrectRatePID``: outputs saturated to int16 (firmware.md §7).

        ``pitch_rate`` is in the legacy sign; the caller passes −gyro.y (firmware.md §6).
        Returns the three outputs, which :meth:`actuator_output` also reads afterwards.
        """
        self.roll_output = roll = saturate_int16(
            self.pid_roll_rate.update(roll_rate_sp, roll_rate))
        self.pitch_output = pitch = saturate_int16(
            self.pid_pitch_rate.update(pitch_rate_sp, pitch_rate))
        self.yaw_output = yaw = saturate_int16(
            self.pid_yaw_rate.update(yaw_rate_sp, yaw_rate))
        return roll, pitch, yaw

    def actuator_output(self) -> tuple[int, int, int]:
        """``attitudeControllerGetActuatorOutput``: (roll, pitch, yaw) int16, yaw not negated."""
        return self.roll_output, self.pitch_output, self.yaw_output

    def reset_roll_attitude(self, roll: np.float32 = ZERO) -> None:
        """``attitudeControllerResetRollAttitudePID``: the roll attitude PID alone (2021.06:
        ``pidReset(&pidRoll)``, ``roll`` ignored; 2026.08 takes the measured roll as the
        previous measurement). 2021.06's ``controllerPid`` calls it on every attitude tick of
        roll-rate mode; 2026.08's no longer does (firmware.md §6)."""
        self.pid_roll.reset(roll)

    def reset_pitch_attitude(self, pitch: np.float32 = ZERO) -> None:
        """``attitudeControllerResetPitchAttitudePID``: as :meth:`reset_roll_attitude`."""
        self.pid_pitch.reset(pitch)

    def reset_all(self, roll: np.float32, pitch: np.float32, yaw: np.float32) -> None:
        """``attitudeControllerResetAllPID``: attitude PIDs to the current attitude (2026; 2021
        ignores it), rate PIDs to 0 (firmware.md §6)."""
        self.pid_roll.reset(roll)
        self.pid_pitch.reset(pitch)
        self.pid_yaw.reset(yaw)
        self.pid_roll_rate.reset(ZERO)
        self.pid_pitch_rate.reset(ZERO)
        self.pid_yaw_rate.reset(ZERO)
