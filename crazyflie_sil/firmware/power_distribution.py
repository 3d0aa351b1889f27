"""Power distribution: legacy X mixing and motor saturation (firmware.md §8).

Mixing (identical in all versions; ``QUAD_FORMATION_X`` / ``powerDistributionLegacy``)::

    r = int16(roll / 2),  p = int16(pitch / 2)          (C cast: truncation toward 0)
    m1 = T − r + p + Y    m2 = T − r − p − Y
    m3 = T + r − p + Y    m4 = T + r + p − Y

with T the float thrust, Y = control.yaw (already negated by the controller); the float sum is
converted to int32, i.e. truncated toward 0 (NaN → 0 and saturation at the int32 range, as the
Cortex-M4's VCVT does).

Saturation:

* 2021.06 (:func:`saturate_clamp`): each motor clamped on its own to [0, 65535]
  (``limitUint16``), then raised to at least ``powerDist.idleThrust``.
* 2026.08 (:func:`saturate_cap`, ``powerDistributionCap``): all motors reduced by the same amount
  so that the largest is 65535 (keeps the torque differences), then each raised to at least the
  idle thrust — negatives end up at the idle value.

Battery compensation is not emulated: the plant's motor model takes the PWM counts directly
(firmware.md §8, "Battery compensation … not part of the controller").
"""

from __future__ import annotations

from math import trunc

__all__ = ["UINT16_MAX", "mix_legacy", "power_distribution", "power_distribution_2021",
           "power_distribution_2026", "saturate_cap", "saturate_clamp", "to_int32"]

UINT16_MAX = 65535
_INT32_MAX = 2147483647
_INT32_MIN = -2147483648
_THRUST_FAST = 1.0e9
"""Thrust below this cannot take an int16-mixed motor value out of the int32 range, so the
fast mixers can mix on Python ints; anything else (NaN, inf) goes through :func:`to_int32`."""


def to_int32(value: float) -> int:
    """C float → int32 conversion on the Cortex-M4: truncate toward 0, saturate, NaN → 0."""
    if value != value:
        return 0
    if value >= _INT32_MAX:
        return _INT32_MAX
    if value <= _INT32_MIN:
        return _INT32_MIN
    return int(value)


def mix_legacy(thrust: float, roll: int, pitch: int, yaw: int) -> tuple[int, int, int, int]:
    """Uncapped motor values (int32) of the legacy X mixer (firmware.md §8)."""
    r = int(roll / 2)
    p = int(pitch / 2)
    return (to_int32(thrust - r + p + yaw), to_int32(thrust - r - p - yaw),
            to_int32(thrust + r - p + yaw), to_int32(thrust + r + p - yaw))


def saturate_clamp(motors: tuple[int, int, int, int],
                   idle_thrust: int = 0) -> tuple[int, int, int, int]:
    """2021.06: per-motor ``limitUint16`` to [0, 65535], then the idle-thrust floor."""
    out = []
    for m in motors:
        if m < 0:
            m = 0
        elif m > UINT16_MAX:
            m = UINT16_MAX
        if m < idle_thrust:
            m = idle_thrust
        out.append(m)
    return out[0], out[1], out[2], out[3]


def saturate_cap(motors: tuple[int, int, int, int],
                 idle_thrust: int = 0) -> tuple[int, int, int, int]:
    """2026.08 ``powerDistributionCap``: shift all down so the largest is 65535, then idle floor."""
    highest = 0
    for m in motors:
        if m > highest:
            highest = m
    reduction = highest - UINT16_MAX if highest > UINT16_MAX else 0
    out = []
    for m in motors:
        m -= reduction
        if m < idle_thrust:
            m = idle_thrust
        out.append(m)
    return out[0], out[1], out[2], out[3]


def power_distribution_2021(thrust: float, roll: int, pitch: int, yaw: int,
                            idle_thrust: int = 0) -> tuple[int, int, int, int]:
    """2021.06 mixing + per-motor clamp in one call: the hot-path form of
    ``saturate_clamp(mix_legacy(...))``, with the same results (tested).

    For 0 ≤ thrust < 1e9 the mixing is done on integers: with t = trunc(thrust) and k the
    integer part −r ± p ± Y, trunc(thrust + k) = t + k whenever thrust + k ≥ 0, and when it is
    negative both forms saturate to the same motor value, so no float→int conversion per motor
    is needed (mixed float/int arithmetic and conversions dominate the cost in CPython). Other
    thrust values (NaN, negative, huge) take the literal path.
    """
    if not 0.0 <= thrust < _THRUST_FAST:
        return saturate_clamp(mix_legacy(thrust, roll, pitch, yaw), idle_thrust)
    t = trunc(thrust)
    r = roll // 2 if roll >= 0 else -(-roll // 2)
    p = pitch // 2 if pitch >= 0 else -(-pitch // 2)
    m1 = t - r + p + yaw
    m2 = t - r - p - yaw
    m3 = t + r - p + yaw
    m4 = t + r + p - yaw
    if m1 < 0:
        m1 = 0
    elif m1 > UINT16_MAX:
        m1 = UINT16_MAX
    if m2 < 0:
        m2 = 0
    elif m2 > UINT16_MAX:
        m2 = UINT16_MAX
    if m3 < 0:
        m3 = 0
    elif m3 > UINT16_MAX:
        m3 = UINT16_MAX
    if m4 < 0:
        m4 = 0
    elif m4 > UINT16_MAX:
        m4 = UINT16_MAX
    if idle_thrust:
        if m1 < idle_thrust:
            m1 = idle_thrust
        if m2 < idle_thrust:
            m2 = idle_thrust
        if m3 < idle_thrust:
            m3 = idle_thrust
        if m4 < idle_thrust:
            m4 = idle_thrust
    return m1, m2, m3, m4


def power_distribution_2026(thrust: float, roll: int, pitch: int, yaw: int,
                            idle_thrust: int = 0) -> tuple[int, int, int, int]:
    """2026.08 mixing + ``powerDistributionCap`` in one call: the hot-path form of
    ``saturate_cap(mix_legacy(...))``, same results (tested); integer mixing as in
    :func:`power_distribution_2021` (a motor in (−1, 0) truncates to 0 in C and floors to −1
    here, and both end at the idle value after the shift and the idle floor)."""
    if not 0.0 <= thrust < _THRUST_FAST:
        return saturate_cap(mix_legacy(thrust, roll, pitch, yaw), idle_thrust)
    t = trunc(thrust)
    r = roll // 2 if roll >= 0 else -(-roll // 2)
    p = pitch // 2 if pitch >= 0 else -(-pitch // 2)
    m1 = t - r + p + yaw
    m2 = t - r - p - yaw
    m3 = t + r - p + yaw
    m4 = t + r + p - yaw
    hi = m1
    if m2 > hi:
        hi = m2
    if m3 > hi:
        hi = m3
    if m4 > hi:
        hi = m4
    if hi > UINT16_MAX:
        hi -= UINT16_MAX
        m1 -= hi
        m2 -= hi
        m3 -= hi
        m4 -= hi
    if m1 < idle_thrust:
        m1 = idle_thrust
    if m2 < idle_thrust:
        m2 = idle_thrust
    if m3 < idle_thrust:
        m3 = idle_thrust
    if m4 < idle_thrust:
        m4 = idle_thrust
    return m1, m2, m3, m4


def power_distribution(variant: str, thrust: float, roll: int, pitch: int, yaw: int,
                       idle_thrust: int = 0) -> tuple[int, int, int, int]:
    """Mixing plus the saturation of ``variant``: the four PWM counts 0…65535."""
    uncapped = mix_legacy(thrust, roll, pitch, yaw)
    if variant == "2021.06":
        return saturate_clamp(uncapped, idle_thrust)
    if variant == "2026.08":
        return saturate_cap(uncapped, idle_thrust)
    raise ValueError(f"variant: unknown firmware variant {variant!r}")
