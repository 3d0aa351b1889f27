"""Legacy X mixing and the per-variant motor saturation of firmware.md §8, int16 handling."""

from __future__ import annotations

import random

import pytest

from crazyflie_sil.firmware.attitude_controller import saturate_int16
from crazyflie_sil.firmware.power_distribution import (
    mix_legacy,
    power_distribution,
    power_distribution_2021,
    power_distribution_2026,
    saturate_cap,
    saturate_clamp,
    to_int32,
)


def test_mixing_signs_roll_pitch_yaw() -> None:
    # roll → +r on M3, M4 (left); pitch (legacy, nose up) → +p on M1, M4 (front);
    # yaw → +Y on M1, M3 (CCW) (firmware.md §8, §11 table)
    assert mix_legacy(36000.0, 1000, 0, 0) == (35500, 35500, 36500, 36500)
    assert mix_legacy(36000.0, 0, 1000, 0) == (36500, 35500, 35500, 36500)
    assert mix_legacy(36000.0, 0, 0, 1000) == (37000, 35000, 37000, 35000)


def test_half_roll_pitch_truncates_toward_zero() -> None:
    # int16(−7541 / 2) = −3770 (C truncation), not −3771 (floor)
    assert mix_legacy(36000.0, 0, -7541, 0) == (32230, 39770, 39770, 32230)
    assert mix_legacy(36000.0, -7541, 0, 0) == (39770, 39770, 32230, 32230)
    assert mix_legacy(36000.0, 7541, 0, 0) == (32230, 32230, 39770, 39770)


def test_float_thrust_truncated_per_motor() -> None:
    assert mix_legacy(41042.575, 0, 0, 0) == (41042,) * 4
    assert mix_legacy(0.7, 2, 0, 0) == (0, 0, 1, 1)  # −0.3 → 0 toward zero, 1.7 → 1


def test_2021_clamps_each_motor_on_its_own() -> None:
    # thrust 60000, pitch 20000 (p = 10000): uncapped 70000 / 50000 / 50000 / 70000
    assert mix_legacy(60000.0, 0, 20000, 0) == (70000, 50000, 50000, 70000)
    assert power_distribution("2021.06", 60000.0, 0, 20000, 0) == (65535, 50000, 50000, 65535)
    # negatives → 0
    assert power_distribution("2021.06", 1000.0, 10000, 0, 0) == (0, 0, 6000, 6000)


def test_2026_cap_shifts_all_motors_keeping_differences() -> None:
    assert power_distribution("2026.08", 60000.0, 0, 20000, 0) == (65535, 45535, 45535, 65535)
    assert power_distribution("2026.08", 1000.0, 10000, 0, 0) == (0, 0, 6000, 6000)
    # below 65535 nothing moves
    assert power_distribution("2026.08", 36000.0, 0, -7540, 0) == (32230, 39770, 39770, 32230)


def test_idle_thrust_floor_per_variant() -> None:
    assert saturate_clamp((-5, 3000, 70000, 8000), 7000) == (7000, 7000, 65535, 8000)
    # cap: shift by 70000 − 65535 = 4465 first, then the floor; negatives → idle
    assert saturate_cap((-5, 3000, 70000, 12000), 7000) == (7000, 7000, 65535, 7535)
    assert saturate_cap((-5, 3000, 60000, 12000), 0) == (0, 3000, 60000, 12000)


def test_fast_mixers_equal_reference_composition() -> None:
    rng = random.Random(7)
    for _ in range(20000):
        thrust = rng.choice([rng.uniform(0.0, 68767.0), rng.uniform(0.0, 2.0),
                             float(rng.randint(0, 68767)), rng.uniform(-5.0, 0.0)])
        c = [rng.choice([rng.randint(-32767, 32767), -32767, 32767, -1, 1, 0, -3])
             for _ in range(3)]
        idle = rng.choice([0, 0, 1, 7000, 65535])
        assert power_distribution_2021(thrust, *c, idle) == \
            saturate_clamp(mix_legacy(thrust, *c), idle)
        assert power_distribution_2026(thrust, *c, idle) == \
            saturate_cap(mix_legacy(thrust, *c), idle)


def test_non_finite_thrust_converts_like_cortex_m4() -> None:
    assert to_int32(float("nan")) == 0
    assert to_int32(1e12) == 2147483647
    assert to_int32(-1e12) == -2147483648
    assert to_int32(-2.9) == -2
    assert power_distribution_2021(float("nan"), 100, 0, 0) == (0, 0, 0, 0)
    assert power_distribution_2026(float("nan"), 100, 0, 0, 7000) == (7000,) * 4
    assert power_distribution_2021(float("inf"), 0, 0, 0) == (65535,) * 4


def test_saturate_int16_symmetric_and_truncating() -> None:
    assert saturate_int16(32767.9) == 32767
    assert saturate_int16(40000.0) == 32767
    assert saturate_int16(-40000.0) == -32767  # symmetric: −32768 is never produced
    assert saturate_int16(-7540.54) == -7540
    assert saturate_int16(-1.9) == -1
    assert saturate_int16(1.9) == 1
    assert saturate_int16(float("nan")) == 0
    assert saturate_int16(float("-inf")) == -32767


def test_unknown_variant() -> None:
    with pytest.raises(ValueError, match="1999"):
        power_distribution("1999.01", 0.0, 0, 0, 0)
