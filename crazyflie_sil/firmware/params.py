"""The firmware's parameter tree: every exposed controller parameter and its default.

Names and defaults are those of firmware.md §4 (table and "Runtime parameter names"), grouped
as the firmware's parameter groups are: ``posCtlPid.*`` and ``velCtlPid.*``
(``position_controller_pid.c``), ``pid_attitude.*`` and ``pid_rate.*``
(``attitude_pid_controller.c``) and ``powerDist.idleThrust`` (firmware.md §8).

Differences between the variants (firmware.md §0, §4, §5):

* 2021.06 has one roll/pitch limit ``posCtlPid.rpLimit`` and one horizontal velocity limit
  ``posCtlPid.xyVelMax``; 2026.08 has ``rLimit``/``pLimit`` and ``xVelMax``/``yVelMax``.
* 2026.08 has a feed-forward gain on every PID (``kff`` was added in 2022.12): ``posCtlPid.xKff``,
  ``velCtlPid.vxKff``, ``pid_attitude.roll_kff``, ``pid_rate.roll_kff`` …, all 0 by default.
* 2026.08 has ``pid_attitude.yawMaxDelta`` (deg, ``attitude_pid_controller.c``, default
  ``YAW_MAX_DELTA`` = 0 = off): in yaw-rate mode ``controllerPid`` keeps the integrated yaw
  setpoint within ±yawMaxDelta of the measured yaw. 2021.06 has no such limit (it came in
  2022.01 as a compile-time define, and became this parameter later).

Not parameters here, because they are compile-time constants of the firmware: the integration
limits (5000 on position/velocity, 20/20/360 attitude, 33.3/33.3/166.7 rate), the 1.1 limit
overhead, ``thrustScale`` = 1000, the D-filter cutoffs (20 Hz) and the sample rates.
"""

from __future__ import annotations

import difflib
import math
import numbers
from collections.abc import Mapping

__all__ = ["VARIANTS", "default_params", "validate_params"]

VARIANTS: tuple[str, ...] = ("2021.06", "2026.08")
"""The firmware tags emulated (firmware.md §0)."""

_AXES_POS = ("x", "y", "z")
_AXES_VEL = ("vx", "vy", "vz")
_AXES_ATT = ("roll", "pitch", "yaw")

# Default gains, firmware.md §4 table: (kp, ki, kd) per PID.
_POS_GAINS = {"x": (2.0, 0.0, 0.0), "y": (2.0, 0.0, 0.0), "z": (2.0, 0.5, 0.0)}
_VEL_GAINS = {"vx": (25.0, 1.0, 0.0), "vy": (25.0, 1.0, 0.0), "vz": (25.0, 15.0, 0.0)}
_ATT_GAINS = {"roll": (6.0, 3.0, 0.0), "pitch": (6.0, 3.0, 0.0), "yaw": (6.0, 1.0, 0.35)}
_RATE_GAINS = {"roll": (250.0, 500.0, 2.5), "pitch": (250.0, 500.0, 2.5),
               "yaw": (120.0, 16.7, 0.0)}

_UINT16_PARAMS = ("posCtlPid.thrustBase", "posCtlPid.thrustMin", "powerDist.idleThrust")
"""Integer parameters: uint16 thrust values in firmware.md §4 (idleThrust is used as a motor
PWM floor, so 0…65535 is its meaningful range too)."""

_POSITIVE_PARAMS = ("posCtlPid.rpLimit", "posCtlPid.rLimit", "posCtlPid.pLimit",
                    "posCtlPid.xyVelMax", "posCtlPid.xVelMax", "posCtlPid.yVelMax",
                    "posCtlPid.zVelMax")
"""Limits must be > 0: a 0 output limit would silently mean "no limit" in the PID (§2)."""
GAIN_RANGE = (-1e6, 1e6)
"""Gains: any number of this size (plan A's kd is negative); beyond it a float32 PID only
overflows."""
LIMIT_MAX = 1e4
"""Angle (deg) and velocity (m/s) limits: at most this."""


def param_range(name: str) -> tuple[float, float, float]:
    """(low, high, step) of a firmware parameter: the one range every mode checks
    (:func:`validate_params`, the nodes' ROS parameter descriptors). A limit's low end is
    exclusive (> 0)."""
    if name in _UINT16_PARAMS:
        return 0.0, 65535.0, 1.0  # uint16 in the firmware
    if name in _POSITIVE_PARAMS or name in _NON_NEGATIVE_PARAMS:
        return 0.0, LIMIT_MAX, 0.0
    return GAIN_RANGE[0], GAIN_RANGE[1], 0.0

_NON_NEGATIVE_PARAMS = ("pid_attitude.yawMaxDelta",)
"""Must be ≥ 0: 0 is "off"; a negative delta would pull the yaw setpoint off the measured yaw
on every tick (the firmware accepts it; the emulation refuses it as a mistake)."""


def _build_defaults(variant: str) -> dict[str, float]:
    new = variant == "2026.08"
    p: dict[str, float] = {}
    for ax in _AXES_POS:
        kp, ki, kd = _POS_GAINS[ax]
        p[f"posCtlPid.{ax}Kp"] = kp
        p[f"posCtlPid.{ax}Ki"] = ki
        p[f"posCtlPid.{ax}Kd"] = kd
        if new:
            p[f"posCtlPid.{ax}Kff"] = 0.0
    p["posCtlPid.thrustBase"] = 36000.0
    p["posCtlPid.thrustMin"] = 20000.0
    if new:
        p["posCtlPid.rLimit"] = 20.0
        p["posCtlPid.pLimit"] = 20.0
        p["posCtlPid.xVelMax"] = 1.0
        p["posCtlPid.yVelMax"] = 1.0
    else:
        p["posCtlPid.rpLimit"] = 20.0
        p["posCtlPid.xyVelMax"] = 1.0
    p["posCtlPid.zVelMax"] = 1.0
    for ax in _AXES_VEL:
        kp, ki, kd = _VEL_GAINS[ax]
        p[f"velCtlPid.{ax}Kp"] = kp
        p[f"velCtlPid.{ax}Ki"] = ki
        p[f"velCtlPid.{ax}Kd"] = kd
        if new:
            p[f"velCtlPid.{ax}Kff"] = 0.0
    for group, gains in (("pid_attitude", _ATT_GAINS), ("pid_rate", _RATE_GAINS)):
        for ax in _AXES_ATT:
            kp, ki, kd = gains[ax]
            p[f"{group}.{ax}_kp"] = kp
            p[f"{group}.{ax}_ki"] = ki
            p[f"{group}.{ax}_kd"] = kd
            if new:
                p[f"{group}.{ax}_kff"] = 0.0
    if new:
        p["pid_attitude.yawMaxDelta"] = 0.0
    p["powerDist.idleThrust"] = 0.0
    return p


_DEFAULTS: dict[str, dict[str, float]] = {v: _build_defaults(v) for v in VARIANTS}


def check_variant(variant: object) -> str:
    """Return ``variant`` if it is one of :data:`VARIANTS`, else raise ValueError naming it."""
    if variant not in VARIANTS:
        close = difflib.get_close_matches(str(variant), VARIANTS, n=1)
        hint = f"; did you mean {close[0]!r}?" if close else ""
        raise ValueError(f"variant: unknown firmware variant {variant!r} "
                         f"(known: {', '.join(VARIANTS)}){hint}")
    return str(variant)


def default_params(variant: str) -> dict[str, float]:
    """Every parameter of ``variant`` with its firmware default (a new dict; firmware.md §4)."""
    return dict(_DEFAULTS[check_variant(variant)])


def _check_value(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name}: must be a number, got {value!r} ({type(value).__name__})")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    if name in _UINT16_PARAMS:
        if not 0.0 <= v <= 65535.0:
            raise ValueError(f"{name}: must be in [0, 65535] (PWM counts), got {value!r}")
        if v != int(v):
            raise ValueError(f"{name}: must be an integer (a uint16 in the firmware), "
                             f"got {value!r}")
    elif name in _POSITIVE_PARAMS:
        if not 0.0 < v <= LIMIT_MAX:
            raise ValueError(f"{name}: must be > 0 and <= {LIMIT_MAX:g}, got {value!r}")
    elif name in _NON_NEGATIVE_PARAMS:
        if not 0.0 <= v <= LIMIT_MAX:
            raise ValueError(f"{name}: must be >= 0 (0 = off) and <= {LIMIT_MAX:g}, "
                             f"got {value!r}")
    elif not GAIN_RANGE[0] <= v <= GAIN_RANGE[1]:
        raise ValueError(f"{name}: must be in [{GAIN_RANGE[0]:g}, {GAIN_RANGE[1]:g}], "
                         f"got {value!r}")
    return v


def validate_params(variant: str, params: Mapping[str, object] | None) -> dict[str, float]:
    """Check parameter overrides for ``variant``; return them as a new ``{name: float}`` dict.

    Only the names given are returned (merge with :func:`default_params` for the full tree).
    Raises ValueError whose message starts with ``"<name>: "`` for an unknown name (with the
    closest valid name suggested, and a note when the name belongs to the other variant), a
    non-numeric or non-finite value, or a value out of range (thrustBase/thrustMin/idleThrust
    integers in [0, 65535]; limits > 0; yawMaxDelta ≥ 0; gains any finite number — plan A's kd
    is negative).
    """
    defaults = _DEFAULTS[check_variant(variant)]
    out: dict[str, float] = {}
    if params is None:
        return out
    if not isinstance(params, Mapping):
        raise ValueError(f"params: must be a mapping of parameter name to value, "
                         f"got {type(params).__name__}")
    for name, value in params.items():
        if name not in defaults:
            if not isinstance(name, str):
                raise ValueError(f"{name!r}: parameter names must be strings")
            close = difflib.get_close_matches(name, list(defaults), n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            others = [v for v in VARIANTS if v != variant and name in _DEFAULTS[v]]
            if others:
                hint += f" ({name!r} exists only in firmware {', '.join(others)})"
            raise ValueError(f"{name}: unknown parameter for firmware {variant}{hint}")
        out[name] = _check_value(name, value)
    return out
