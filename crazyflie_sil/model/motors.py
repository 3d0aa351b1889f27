"""Motor/propeller model: PWM counts → rotor RPM → thrust and torques on the airframe.

Per tick (``MotorModel.update``), for each motor i:

1. **Commanded RPM** from the report's cubic fit (Eq. 28). A PWM of exactly 0 means the
   motor is off: commanded RPM 0. The cubic's intercept (874 RPM) is an offset of a fit to
   powered test points (Bitcraze wiki data), not a speed an unpowered motor reaches; without
   this rule a vehicle "at rest" with PWM 0 would carry spinning rotors. PWM 1 therefore
   commands ≈875 RPM: a deliberate discontinuity of the fit at 0.
2. **Motor dynamics**, in this order:
   a. first-order lag dRPM/dt = (RPM_cmd − RPM)/tau, discretised exactly for a command
      held over the tick (RPM += (RPM_cmd − RPM)·(1 − e^(−dt/tau))), so a step reaches
      63.2 % exactly at t = tau whatever dt is; skipped when ``motor_lag_tau`` = 0;
   b. ramp (slew-rate) clamp |ΔRPM| ≤ rpm_max·dt/motor_ramp_time per tick (report
      §III.D.2, "180 ms from rest to full speed"; symmetric, spin-down is limited too);
      skipped when ``motor_ramp_time`` = 0.
   Lag first, clamp last, so the clamp is a hard bound on the RPM change per tick whatever
   the lag does — the report's ramp is a physical limit of the motor.
3. n = RPM/60 (Eq. 29); thrust F_i = C_T·ρ·n²·D⁴ (Eq. 30); spin-torque magnitude
   τ_i = C_P·ρ·n²·D⁵/(2π) (Eq. 31, ``yaw_torque="cp"``) or τ_i = kappa·F_i (``"kappa"``).
   Both are k·RPM², so the per-tick cost is the same.

The RPM reached at the end of the tick is held constant over the following rigid-body step
(zero-order hold): ``plant.py`` runs motors, then the rigid body.

**Layout and signs — firmware.md §8 and §11 (authoritative over the report):**
M1 front-right CCW, M2 back-right CW, M3 back-left CCW, M4 front-left CW (seen from above),
body FLU, motor i at (±d, ±d) with d = ``arm_lever``::

    τx = d·(−F1 − F2 + F3 + F4)          (= report Eq. 33 with d = L/2)
    τy = d·(−F1 + F2 + F3 − F4)          (= report Eq. 34; + = nose down)
    τz = −τ1 + τ2 − τ3 + τ4              (report Eq. 32 has the opposite sign)

A CCW rotor (M1, M3) is driven CCW by its motor, so the reaction on the airframe is CW,
i.e. negative about body +z (up). The report's τz = τ1 − τ2 + τ3 − τ4 is right only for a
z-down body frame; firmware.md §11/§12 show the z-up loop diverges with it.

Rotor speeds are exposed as **non-negative magnitudes** (rad/s); the spin direction of each
rotor is fixed by the layout and given by ``SPIN_DIRECTIONS``.

The per-tick code is scalar Python (plain floats in ``__slots__``), not numpy: numpy's
per-call overhead on 4-vectors costs more than the arithmetic (design.md §9, as in
crazyswarm2's simulator). ``test/test_model_reference.py`` pins it to a numpy reference.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from crazyflie_sil.model.vehicle import PWM_MAX, VehicleParams, rpm_from_pwm

SPIN_DIRECTIONS: tuple[int, int, int, int] = (1, -1, 1, -1)
"""Rotor spin seen from above, +1 = CCW (M1, M3), −1 = CW (M2, M4); firmware.md §8."""

MOTOR_POSITIONS_UNIT: tuple[tuple[int, int], ...] = ((1, -1), (-1, -1), (-1, 1), (1, 1))
"""Motor (x, y) in body FLU, in units of ``arm_lever``: M1 front-right … M4 front-left
(firmware.md §11 table)."""

RPM_TO_RAD_S = 2.0 * math.pi / 60.0
"""rad/s per RPM: the plant keeps rotor speeds in RPM (the report's unit), Förster's rotor
drag and ``rotor_speed`` need rad/s."""


class MotorModel:
    """Four motors with the report's RPM(PWM) map, ramp limit and optional first-order lag.

    ``update(pwm)`` advances the motors by one tick ``params.dt`` and returns the total
    thrust (body +z) and the body torques that the rigid body holds over the step.
    """

    __slots__ = (
        "params", "_c3", "_c2", "_c1", "_c0", "_kf", "_km", "_d", "_alpha", "_max_step",
        "rpm_max", "_r1", "_r2", "_r3", "_r4",
    )

    def __init__(self, params: VehicleParams) -> None:
        self.params = params
        self._c3, self._c2, self._c1, self._c0 = params.rpm_poly
        d4 = params.prop_diameter ** 4
        # F = C_T ρ n² D⁴ with n = RPM/60  →  F = kf·RPM²  (Eq. 29–30)
        self._kf = params.ct * params.rho * d4 / 3600.0
        if params.yaw_torque == "cp":
            # τ = C_P ρ n² D⁵ / (2π)  →  τ = km·RPM²  (Eq. 31)
            self._km = params.cp * params.rho * d4 * params.prop_diameter / (
                2.0 * math.pi * 3600.0
            )
        else:
            # τ = kappa·F = kappa·kf·RPM²
            self._km = params.kappa * self._kf
        self._d = params.arm_lever
        self.rpm_max = params.rpm_max
        # Exact zero-order-hold discretisation of the lag; alpha = 1 means "no lag".
        tau = params.motor_lag_tau
        self._alpha = 1.0 - math.exp(-params.dt / tau) if tau > 0.0 else 1.0
        ramp = params.motor_ramp_time
        self._max_step = self.rpm_max * params.dt / ramp if ramp > 0.0 else math.inf
        self._r1 = self._r2 = self._r3 = self._r4 = 0.0

    # ------------------------------------------------------------------ static maps
    def command_rpm(self, pwm: float) -> float:
        """Commanded (steady-state) RPM for one motor: Eq. 28, and 0 for PWM exactly 0."""
        if pwm == 0:
            return 0.0
        return ((self._c3 * pwm + self._c2) * pwm + self._c1) * pwm + self._c0

    def thrust_from_rpm(self, rpm: float) -> float:
        """Thrust of one rotor in N at ``rpm`` (Eqs. 29–30)."""
        return self._kf * rpm * rpm

    def spin_torque_from_rpm(self, rpm: float) -> float:
        """Spin-torque magnitude of one rotor in N m at ``rpm`` (Eq. 31 or kappa·F)."""
        return self._km * rpm * rpm

    # ------------------------------------------------------------------ state
    def reset(self, pwm: Sequence[float] | None = None) -> None:
        """Stop the motors, or (``pwm`` given) settle them at the steady RPM of that command."""
        if pwm is None:
            self._r1 = self._r2 = self._r3 = self._r4 = 0.0
            return
        p1, p2, p3, p4 = check_pwm(pwm)
        self._r1 = self.command_rpm(p1)
        self._r2 = self.command_rpm(p2)
        self._r3 = self.command_rpm(p3)
        self._r4 = self.command_rpm(p4)

    def update(self, pwm: Sequence[float]) -> tuple[float, float, float, float]:
        """Advance one tick with command ``pwm`` (4 values in 0..65535, M1..M4).

        Returns (total thrust N along body +z, τx, τy, τz N m in body FLU), firmware.md §11.
        Raises ValueError for a command outside 0..65535 (or NaN): the firmware's outputs
        are uint16, so such a value is a bug upstream and should not be silently clipped.
        """
        p1, p2, p3, p4 = pwm
        if not (0 <= p1 <= PWM_MAX and 0 <= p2 <= PWM_MAX and 0 <= p3 <= PWM_MAX
                and 0 <= p4 <= PWM_MAX):
            raise ValueError(f"pwm: each motor command must be in 0..{PWM_MAX}, got {pwm!r}")
        c3 = self._c3
        c2 = self._c2
        c1 = self._c1
        c0 = self._c0
        a = self._alpha
        s = self._max_step
        # Commanded RPM (Eq. 28; PWM 0 = off).
        u1 = ((c3 * p1 + c2) * p1 + c1) * p1 + c0 if p1 else 0.0
        u2 = ((c3 * p2 + c2) * p2 + c1) * p2 + c0 if p2 else 0.0
        u3 = ((c3 * p3 + c2) * p3 + c1) * p3 + c0 if p3 else 0.0
        u4 = ((c3 * p4 + c2) * p4 + c1) * p4 + c0 if p4 else 0.0
        r1 = self._r1
        r2 = self._r2
        r3 = self._r3
        r4 = self._r4
        # Lag, then the ramp clamp (module docstring). Without lag and inside the ramp
        # limit the rotor lands exactly on the command (r + (u − r) may differ from u in
        # the last bit, which would break exact hover equilibria).
        if a < 1.0:
            d1 = (u1 - r1) * a
            d2 = (u2 - r2) * a
            d3 = (u3 - r3) * a
            d4 = (u4 - r4) * a
            r1 = r1 + s if d1 > s else (r1 - s if d1 < -s else r1 + d1)
            r2 = r2 + s if d2 > s else (r2 - s if d2 < -s else r2 + d2)
            r3 = r3 + s if d3 > s else (r3 - s if d3 < -s else r3 + d3)
            r4 = r4 + s if d4 > s else (r4 - s if d4 < -s else r4 + d4)
        else:
            d1 = u1 - r1
            d2 = u2 - r2
            d3 = u3 - r3
            d4 = u4 - r4
            r1 = r1 + s if d1 > s else (r1 - s if d1 < -s else u1)
            r2 = r2 + s if d2 > s else (r2 - s if d2 < -s else u2)
            r3 = r3 + s if d3 > s else (r3 - s if d3 < -s else u3)
            r4 = r4 + s if d4 > s else (r4 - s if d4 < -s else u4)
        self._r1 = r1
        self._r2 = r2
        self._r3 = r3
        self._r4 = r4
        kf = self._kf
        km = self._km
        w1 = r1 * r1
        w2 = r2 * r2
        w3 = r3 * r3
        w4 = r4 * r4
        kfd = kf * self._d
        tx = kfd * (w3 + w4 - w1 - w2)
        ty = kfd * (w2 + w3 - w1 - w4)
        tz = km * (w2 + w4 - w1 - w3)
        return kf * (w1 + w2 + w3 + w4), tx, ty, tz

    # ------------------------------------------------------------------ constants
    # Read-only, for code that re-implements ``update`` elsewhere (the batch's compiled
    # kernel) and must use these exact floats rather than re-deriving them.
    @property
    def kf(self) -> float:
        """Thrust per RPM² (N/RPM²): F_i = kf·RPM_i²."""
        return self._kf

    @property
    def km(self) -> float:
        """Spin torque per RPM² (N m/RPM²): τ_i = km·RPM_i²."""
        return self._km

    @property
    def lag_alpha(self) -> float:
        """Per-tick lag factor 1 − e^(−dt/tau); exactly 1.0 when there is no lag."""
        return self._alpha

    @property
    def max_rpm_step(self) -> float:
        """Ramp clamp |ΔRPM| per tick; ``math.inf`` when there is no ramp limit."""
        return self._max_step

    # ------------------------------------------------------------------ read-outs
    @property
    def rpm(self) -> tuple[float, float, float, float]:
        """Current rotor speeds in RPM (M1..M4, non-negative)."""
        return (self._r1, self._r2, self._r3, self._r4)

    @property
    def rotor_speed(self) -> tuple[float, float, float, float]:
        """Current rotor speed magnitudes in rad/s (M1..M4); directions: ``SPIN_DIRECTIONS``."""
        k = RPM_TO_RAD_S
        return (self._r1 * k, self._r2 * k, self._r3 * k, self._r4 * k)

    @property
    def speed_sum(self) -> float:
        """Σω_i in rad/s, the rotor-drag factor (``vehicle.rotor_drag``), computed as
        (RPM1 + RPM2 + RPM3 + RPM4)·RPM_TO_RAD_S, in that order: summed in RPM, converted
        once (so it may differ in the last bit from ``sum(rotor_speed)``)."""
        return (self._r1 + self._r2 + self._r3 + self._r4) * RPM_TO_RAD_S

    @property
    def thrust(self) -> tuple[float, float, float, float]:
        """Current per-rotor thrust in N (M1..M4), along body +z."""
        kf = self._kf
        return (kf * self._r1 ** 2, kf * self._r2 ** 2, kf * self._r3 ** 2, kf * self._r4 ** 2)

    @property
    def spin_torque(self) -> tuple[float, float, float, float]:
        """Current per-rotor spin-torque magnitudes in N m (M1..M4)."""
        km = self._km
        return (km * self._r1 ** 2, km * self._r2 ** 2, km * self._r3 ** 2, km * self._r4 ** 2)


def check_pwm(pwm: Sequence[float]) -> tuple[float, float, float, float]:
    """Validate 4 motor commands in 0..65535 (ValueError naming ``pwm`` otherwise)."""
    if len(pwm) != 4:
        raise ValueError(f"pwm: expected 4 motor commands, got {pwm!r}")
    p1, p2, p3, p4 = pwm
    for p in (p1, p2, p3, p4):
        if not 0 <= p <= PWM_MAX:
            raise ValueError(f"pwm: each motor command must be in 0..{PWM_MAX}, got {pwm!r}")
    return p1, p2, p3, p4


def pwm_for_thrust(params: VehicleParams, thrust_per_motor: float) -> float:
    """PWM (float) whose steady RPM gives ``thrust_per_motor`` N, by bisection on Eq. 28–30.

    Needed because the cubic has no convenient inverse; valid because ``VehicleParams``
    checks that RPM(PWM) is non-decreasing. Raises ValueError if the thrust is out of range.
    """
    if thrust_per_motor == 0.0:
        return 0.0  # PWM 0 = motor off (module docstring)
    kf = params.ct * params.rho * params.prop_diameter ** 4 / 3600.0
    rpm_target = math.sqrt(thrust_per_motor / kf) if thrust_per_motor > 0.0 else 0.0
    lo, hi = 0.0, float(PWM_MAX)
    if not rpm_from_pwm(params.rpm_poly, lo) <= rpm_target <= rpm_from_pwm(params.rpm_poly, hi):
        raise ValueError(f"thrust_per_motor: {thrust_per_motor!r} N is outside the motor range")
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            break
        if rpm_from_pwm(params.rpm_poly, mid) < rpm_target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def hover_pwm(params: VehicleParams) -> float:
    """PWM (float, same on all motors) at which ΣF = m·g: ≈41,600 for the ``lab4`` vehicle."""
    return pwm_for_thrust(params, params.mass * params.gravity / 4.0)
