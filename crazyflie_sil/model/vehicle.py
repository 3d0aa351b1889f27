"""Vehicle parameters of the plant (`VehicleParams`).

The field names are a contract: the config loader builds this dataclass from the
``vehicle:`` block of a profile (``config/profiles/*.yaml``) by name, so every field here
is a YAML key there. The defaults are the ``lab4`` profile, i.e. the values of the AE 483
Lab 4 report (``shared/seed/000_7f5176f2057ca554.txt``), so ``VehicleParams()`` is the
report's vehicle.

Validation happens once, in ``__post_init__``, so that the per-tick code in
``motors.py`` / ``rigid_body.py`` can run without checks: every error names the field,
because a profile typo should be found at load time, not as a NaN 3 s into a flight.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

PWM_MAX = 65535
"""Largest motor command: the firmware's motor outputs are uint16 (firmware.md §8)."""

_INTEGRATORS = ("euler", "rk4")
_YAW_TORQUE_MODELS = ("cp", "kappa")

# Fields that must be strictly positive (a zero would be unphysical or divide by zero).
_POSITIVE = (
    "mass", "ixx", "iyy", "izz", "gravity", "ct", "cp", "rho", "prop_diameter",
    "arm_lever", "kappa", "dt", "bbox_xy", "bbox_z",
)
# Fields where 0 is meaningful ("disabled") but a negative value is not.
_NON_NEGATIVE = ("motor_ramp_time", "motor_lag_tau")


def _as_float(name: str, value: Any) -> float:
    """Coerce a YAML scalar to float (YAML may give an int), rejecting bools and non-finite."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name}: expected a number, got {value!r}")
    out = float(value)
    if not math.isfinite(out):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    return out


@dataclass(frozen=True)
class VehicleParams:
    """Physical and numerical parameters of the simulated Crazyflie (SI units).

    Defaults: the report's ``lab4`` values (design.md §3). ``rpm_max`` (RPM at PWM 65535 from
    the cubic) is derived, not a field.
    """

    mass: float = 0.0286
    """kg. Report §III.D.1: 27 g Crazyflie 2.1 + 1.6 g Flow Deck v2."""
    ixx: float = 2.965e-5
    """kg m². Report Eq. 36 (diagonal inertia; cross terms neglected)."""
    iyy: float = 2.990e-5
    """kg m². Report Eq. 36."""
    izz: float = 5.948e-5
    """kg m². Report Eq. 36."""
    gravity: float = 9.81
    """m/s², acts along world −z (ENU, design.md §2)."""
    rpm_poly: tuple[float, float, float, float] = (1.280e-10, -1.513e-5, 0.8267, 874.0)
    """(c3, c2, c1, c0) of RPM = c3·pwm³ + c2·pwm² + c1·pwm + c0, report Eq. 28."""
    ct: float = 0.15
    """Thrust coefficient C_T in F = C_T·ρ·n²·D⁴, report Eq. 30 (taken constant)."""
    cp: float = 0.10
    """Power coefficient C_P in τ = C_P·ρ·n²·D⁵/(2π), report Eq. 31 (taken constant)."""
    rho: float = 1.225
    """Air density kg/m³, report §III.C.6."""
    prop_diameter: float = 0.045
    """Propeller diameter D in m, report §III.C.6 (45 mm)."""
    arm_lever: float = 0.046
    """Per-axis moment arm d in m: τx = d·(−F1 −F2 +F3 +F4) (firmware.md §11).

    0.046 is the report's reading (L/2, L = 92 mm, Eqs. 33–34); firmware.md §10.8 shows
    92 mm is the diagonal, so the physical lever is 46 mm/√2 = 0.0325 (``sysid`` profile).
    """
    yaw_torque: str = "cp"
    """Spin-torque model: ``"cp"`` (report Eq. 31) or ``"kappa"`` (τ_i = kappa·F_i)."""
    kappa: float = 0.006
    """Yaw torque / thrust ratio in m for ``yaw_torque="kappa"`` (Förster 2015; firmware
    THRUST2TORQUE 0.00599–0.00699, firmware.md §8). Validated even when unused."""
    motor_ramp_time: float = 0.18
    """s from rest to rpm_max: |ΔRPM| ≤ rpm_max·dt/motor_ramp_time per tick (report
    §III.D.2). 0 disables the ramp limit."""
    motor_lag_tau: float = 0.0
    """s, first-order motor lag dRPM/dt = (RPM_cmd − RPM)/tau. 0 disables it."""
    integrator: str = "euler"
    """``"euler"`` (report Eq. 11, forward Euler) or ``"rk4"``."""
    dt: float = 0.002
    """Plant tick in s (500 Hz, design.md §4)."""
    bbox_xy: float = 10.0
    """m: |x| or |y| beyond this is a crash (design.md §6)."""
    bbox_z: float = 10.0
    """m: z beyond this is a crash (the ground, z = 0, is a surface, not a crash)."""
    rotor_drag: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """(kx, ky, kz) in kg/rad: rotor drag F_body = diag(kx, ky, kz)·(Σω_i)·v_body, Σω_i the
    sum of the four rotor speeds in rad/s, v_body the velocity in body FLU (Förster 2015,
    K_aero; ``rigid_body.py``). Each k ≤ 0, so the force opposes the motion. (0, 0, 0), the
    report's model, switches the term off: the integrators then skip it entirely."""

    def __post_init__(self) -> None:
        # Coerce YAML ints to float and lists to tuples (the dataclass is frozen, hence
        # object.__setattr__), then check ranges; each message starts with the field name.
        for f in fields(self):
            name = f.name
            value = getattr(self, name)
            if name in ("yaw_torque", "integrator"):
                continue
            if name == "rpm_poly":
                object.__setattr__(self, name, _check_rpm_poly(value))
                continue
            if name == "rotor_drag":
                object.__setattr__(self, name, _check_rotor_drag(value))
                continue
            object.__setattr__(self, name, _as_float(name, value))
        for name in _POSITIVE:
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name}: must be > 0, got {getattr(self, name)!r}")
        for name in _NON_NEGATIVE:
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name}: must be >= 0 (0 disables), got {getattr(self, name)!r}")
        if self.yaw_torque not in _YAW_TORQUE_MODELS:
            raise ValueError(
                f"yaw_torque: must be one of {_YAW_TORQUE_MODELS}, got {self.yaw_torque!r}"
            )
        if self.integrator not in _INTEGRATORS:
            raise ValueError(f"integrator: must be one of {_INTEGRATORS}, got {self.integrator!r}")

    @property
    def rpm_max(self) -> float:
        """RPM at PWM 65535 from the cubic: the ramp limit's full speed (report §III.D.2)."""
        return rpm_from_pwm(self.rpm_poly, PWM_MAX)


def rpm_from_pwm(poly: tuple[float, float, float, float], pwm: float) -> float:
    """Report Eq. 28 in Horner form (no PWM-0 special case here; see ``motors.py``)."""
    c3, c2, c1, c0 = poly
    return ((c3 * pwm + c2) * pwm + c1) * pwm + c0


def _check_rpm_poly(value: Any) -> tuple[float, float, float, float]:
    """Four finite coefficients, RPM ≥ 0 and non-decreasing on [0, 65535].

    Monotonicity is what makes "more PWM = more thrust" true, which the controller relies
    on and which lets the hover PWM be found by bisection (``motors.pwm_for_thrust``).
    With a non-decreasing cubic, RPM ≥ 0 on the whole range iff c0 ≥ 0.
    """
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 4:
        raise ValueError(f"rpm_poly: expected 4 coefficients (c3, c2, c1, c0), got {value!r}")
    c3, c2, c1, c0 = (_as_float(f"rpm_poly[{i}]", v) for i, v in enumerate(value))
    if c0 < 0.0:
        raise ValueError(f"rpm_poly: RPM at PWM 0 (c0) must be >= 0, got {c0!r}")
    # d RPM / d pwm = 3c3 x² + 2c2 x + c1: its minimum on [0, PWM_MAX] is at an end point or
    # at the vertex x = −c2/(3c3) when that lies inside.
    candidates = [0.0, float(PWM_MAX)]
    if c3 != 0.0:
        vertex = -c2 / (3.0 * c3)
        if 0.0 < vertex < PWM_MAX:
            candidates.append(vertex)
    slope = min(3.0 * c3 * x * x + 2.0 * c2 * x + c1 for x in candidates)
    if slope < 0.0:
        raise ValueError("rpm_poly: RPM(PWM) must be non-decreasing on [0, 65535]")
    if rpm_from_pwm((c3, c2, c1, c0), PWM_MAX) <= 0.0:
        raise ValueError("rpm_poly: RPM at PWM 65535 must be > 0")
    return (c3, c2, c1, c0)


def _check_rotor_drag(value: Any) -> tuple[float, float, float]:
    """Three finite coefficients (kx, ky, kz), each ≤ 0.

    A positive k would push the vehicle along its own velocity — energy from nowhere, and a
    velocity that grows exponentially: almost surely Förster's K_aero typed without its
    minus sign, so it is refused rather than flown.
    """
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
        raise ValueError(f"rotor_drag: expected 3 coefficients (kx, ky, kz), got {value!r}")
    kx, ky, kz = (_as_float(f"rotor_drag[{i}]", v) for i, v in enumerate(value))
    for i, k in enumerate((kx, ky, kz)):
        if k > 0.0:
            raise ValueError(f"rotor_drag[{i}]: must be <= 0 (the drag opposes the motion; "
                             f"Förster's K_aero is negative), got {k!r}")
    return (kx, ky, kz)
