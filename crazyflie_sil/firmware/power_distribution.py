"""Power distribution: legacy X mixing and motor saturation (firmware.md §8).

Mixing (identical in all versions; ``QUAD_FORMATION_X`` / ``powerDistributionLegacy``)::

    r = int16(roll / 2.0f),  p = int16(pitch / 2.0f)    (C cast: truncation toward 0)
    m1 = T − r + p + Y    m2 = T − r − p − Y
    m3 = T + r − p + Y    m4 = T + r + p − Y

with T the float thrust, Y = control.yaw (already negated by the controller). Each sum is
float32 arithmetic, left to right (the int16 values converted to float first), and the result
is converted to int32: truncated toward 0 (NaN → 0 and saturation at the int32 range, as the
Cortex-M4's VCVT does). The float32 sums matter: where a partial sum crosses a power of two
its ulp doubles and the thrust's last fraction bit is rounded, so integer mixing of
``trunc(T)`` would differ by a count now and then.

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

import numpy as np

from .cfloat import f32, to_int32

__all__ = ["UINT16_MAX", "mix_legacy", "power_distribution", "power_distribution_2021",
           "power_distribution_2026", "saturate_cap", "saturate_clamp", "to_int32"]

UINT16_MAX = 65535
Motors = tuple[int, int, int, int]


def _half(v: int) -> int:
    """``(int16_t)(v / 2.0f)`` for an int16 ``v``: the exact half, truncated toward 0."""
    return v // 2 if v >= 0 else -(-v // 2)


def mix_legacy(thrust: np.float32 | float, roll: int, pitch: int, yaw: int) -> Motors:
    """Uncapped motor values (int32) of the legacy X mixer (firmware.md §8)."""
    t = f32(thrust)
    r = f32(_half(roll))
    p = f32(_half(pitch))
    y = f32(yaw)
    return (to_int32(t - r + p + y), to_int32(t - r - p - y),
            to_int32(t + r - p + y), to_int32(t + r + p - y))


def saturate_clamp(motors: Motors, idle_thrust: int = 0) -> Motors:
    """2021.06: per-motor ``limitUint16`` to [0, 65535], then the idle-thrust floor."""
    m1, m2, m3, m4 = motors
    m1 = 0 if m1 < 0 else (UINT16_MAX if m1 > UINT16_MAX else m1)
    m2 = 0 if m2 < 0 else (UINT16_MAX if m2 > UINT16_MAX else m2)
    m3 = 0 if m3 < 0 else (UINT16_MAX if m3 > UINT16_MAX else m3)
    m4 = 0 if m4 < 0 else (UINT16_MAX if m4 > UINT16_MAX else m4)
    if idle_thrust:
        m1 = idle_thrust if m1 < idle_thrust else m1
        m2 = idle_thrust if m2 < idle_thrust else m2
        m3 = idle_thrust if m3 < idle_thrust else m3
        m4 = idle_thrust if m4 < idle_thrust else m4
    return m1, m2, m3, m4


def saturate_cap(motors: Motors, idle_thrust: int = 0) -> Motors:
    """2026.08 ``powerDistributionCap``: shift all down so the largest is 65535, then idle floor."""
    m1, m2, m3, m4 = motors
    hi = max(m1, m2, m3, m4, 0)
    if hi > UINT16_MAX:
        hi -= UINT16_MAX
        m1 -= hi
        m2 -= hi
        m3 -= hi
        m4 -= hi
    m1 = idle_thrust if m1 < idle_thrust else m1
    m2 = idle_thrust if m2 < idle_thrust else m2
    m3 = idle_thrust if m3 < idle_thrust else m3
    m4 = idle_thrust if m4 < idle_thrust else m4
    return m1, m2, m3, m4


def power_distribution_2021(thrust: np.float32, roll: int, pitch: int, yaw: int,
                            idle_thrust: int = 0) -> Motors:
    """2021.06 ``powerDistribution``: mixing, then each motor clamped (the PWM counts)."""
    return saturate_clamp(mix_legacy(thrust, roll, pitch, yaw), idle_thrust)


def power_distribution_2026(thrust: np.float32, roll: int, pitch: int, yaw: int,
                            idle_thrust: int = 0) -> Motors:
    """2026.08 ``powerDistributionLegacy`` + ``powerDistributionCap`` (the PWM counts)."""
    return saturate_cap(mix_legacy(thrust, roll, pitch, yaw), idle_thrust)


def power_distribution(variant: str, thrust: np.float32 | float, roll: int, pitch: int,
                       yaw: int, idle_thrust: int = 0) -> Motors:
    """Mixing plus the saturation of ``variant``: the four PWM counts 0…65535."""
    uncapped = mix_legacy(thrust, roll, pitch, yaw)
    if variant == "2021.06":
        return saturate_clamp(uncapped, idle_thrust)
    if variant == "2026.08":
        return saturate_cap(uncapped, idle_thrust)
    raise ValueError(f"variant: unknown firmware variant {variant!r}")
