"""The generic PID of firmware.md §2, both behaviours (crazyflie_sil.firmware.pid)."""

from __future__ import annotations

import math

import pytest

from crazyflie_sil.firmware.lpf2p import lpf2p_coefficients
from crazyflie_sil.firmware.pid import Pid2021, Pid2026, make_pid

BOTH = (Pid2021, Pid2026)


@pytest.mark.parametrize("cls", BOTH)
def test_first_output_already_contains_current_error_in_integral(cls: type) -> None:
    pid = cls(0.0, 10.0, 0.0, 0.01)
    assert pid.update(1.0, 0.0) == pytest.approx(10.0 * 1.0 * 0.01)


@pytest.mark.parametrize("cls", BOTH)
def test_integral_clamp_acts_on_running_integral_state(cls: type) -> None:
    # ki = 10, iLimit = 0.05: the clamp bounds ∫e dt (0.05 → I = 0.5), not ki·∫e dt (0.05).
    pid = cls(0.0, 10.0, 0.0, 0.01, i_limit=0.05)
    for _ in range(20):  # ∫e dt would reach 0.2
        out = pid.update(1.0, 0.0)
    assert pid.integ == 0.05
    assert out == pytest.approx(0.5)
    # The state is saturated, not wound up: one negative step unwinds from the clamp at once.
    out = pid.update(-1.0, 0.0)
    assert pid.integ == pytest.approx(0.04)
    assert out == pytest.approx(0.4)


@pytest.mark.parametrize("cls", BOTH)
def test_integral_limit_zero_means_unlimited(cls: type) -> None:
    pid = cls(0.0, 1.0, 0.0, 0.01, i_limit=0.0)
    for _ in range(1000):
        pid.update(1e6, 0.0)
    assert pid.integ == pytest.approx(1e7)


@pytest.mark.parametrize("cls", BOTH)
def test_default_integral_limit_is_5000(cls: type) -> None:
    pid = cls(0.0, 1.0, 0.0, 1.0)
    pid.update(1e9, 0.0)
    assert pid.integ == 5000.0


@pytest.mark.parametrize("cls", BOTH)
def test_output_clamp_symmetric_and_zero_means_none(cls: type) -> None:
    pid = cls(100.0, 0.0, 0.0, 0.01, output_limit=1.1)
    assert pid.update(1.0, 0.0) == 1.1
    assert pid.update(-1.0, 0.0) == -1.1
    assert pid.update(0.005, 0.0) == pytest.approx(0.5)
    unlimited = cls(100.0, 0.0, 0.0, 0.01, output_limit=0.0)
    assert unlimited.update(1.0, 0.0) == 100.0


def test_d_on_error_2021_kicks_on_setpoint_step() -> None:
    pid = Pid2021(0.0, 0.0, 0.5, 0.01)
    pid.update(0.0, 0.0)
    # setpoint step 0 → 1 with the measurement constant: D = kd·Δe/dt = 0.5·1/0.01
    assert pid.update(1.0, 0.0) == pytest.approx(50.0)


def test_d_on_measurement_2026_ignores_setpoint_step() -> None:
    pid = Pid2026(0.0, 0.0, 0.5, 0.01)
    pid.update(0.0, 0.0)
    assert pid.update(1.0, 0.0) == 0.0


@pytest.mark.parametrize("cls", BOTH)
def test_d_term_on_measurement_change_has_the_same_sign_in_both(cls: type) -> None:
    pid = cls(0.0, 0.0, 0.5, 0.01)
    pid.update(0.0, 0.0)
    # measurement rises by 0.1 with a constant setpoint: −kd·Δy/dt in both behaviours
    assert pid.update(0.0, 0.1) == pytest.approx(-5.0)


@pytest.mark.parametrize("cls", BOTH)
def test_d_lowpass_filters_the_derivative(cls: type) -> None:
    b0, b1, b2, a1, a2 = lpf2p_coefficients(100.0, 20.0)
    raw = cls(0.0, 0.0, 1.0, 0.01)
    filt = cls(0.0, 0.0, 1.0, 0.01, sampling_rate=100.0, cutoff_freq=20.0,
               enable_d_filter=True)
    # The measurement steps 0 → −1 at the first update (previous error/measurement are 0),
    # so the raw derivative sequence is an impulse 100, 0, 0, … in both behaviours.
    raw_out = [raw.update(0.0, -1.0) for _ in range(4)]
    filt_out = [filt.update(0.0, -1.0) for _ in range(4)]
    assert raw_out == [pytest.approx(100.0), 0.0, 0.0, 0.0]
    # first filtered derivative = b0·x0 (delay line starts at 0), then the biquad recurrence
    assert filt_out[0] == pytest.approx(b0 * 100.0)
    s0 = 100.0
    s1 = 0.0 - a1 * s0
    assert filt_out[1] == pytest.approx(b0 * s1 + b1 * s0)
    assert filt_out[0] < raw_out[0]


@pytest.mark.parametrize("cls", BOTH)
def test_d_filter_disabled_when_not_enabled(cls: type) -> None:
    pid = cls(0.0, 0.0, 1.0, 0.01, sampling_rate=100.0, cutoff_freq=20.0,
              enable_d_filter=False)
    pid.update(0.0, 0.0)
    assert pid.update(0.0, -1.0) == pytest.approx(100.0)


def test_nan_derivative_becomes_zero_2026() -> None:
    pid = Pid2026(2.0, 1.0, 3.0, 0.01)
    pid.reset(float("nan"))  # previous measurement NaN → raw derivative NaN
    out = pid.update(1.0, 0.0)
    assert out == pytest.approx(2.0 + 1.0 * 0.01)  # P + I, D = kd·0
    assert pid.update(1.0, 0.0) == pytest.approx(2.0 + 1.0 * 0.02)  # and the state is clean


def test_nan_derivative_becomes_zero_2021() -> None:
    pid = Pid2021(2.0, 1.0, 3.0, 0.01)
    pid.prev_error = float("nan")
    assert pid.update(1.0, 0.0) == pytest.approx(2.0 + 0.01)


def test_kff_2026_adds_feedforward_on_desired() -> None:
    pid = Pid2026(0.0, 0.0, 0.0, 0.01, kff=0.3)
    assert pid.update(2.0, 2.0) == pytest.approx(0.6)
    pid_clamped = Pid2026(0.0, 0.0, 0.0, 0.01, kff=1.0, output_limit=1.0)
    assert pid_clamped.update(5.0, 0.0) == 1.0  # FF is inside the output clamp


def test_kff_rejected_on_2021() -> None:
    with pytest.raises(ValueError, match="kff"):
        make_pid("2021.06", 1.0, 0.0, 0.0, 0.01, kff=0.5)
    assert isinstance(make_pid("2021.06", 1.0, 0.0, 0.0, 0.01, kff=0.0), Pid2021)
    with pytest.raises(ValueError, match="2099"):
        make_pid("2099.01", 1.0, 0.0, 0.0, 0.01)


def test_reset_2021_gives_derivative_kick() -> None:
    pid = Pid2021(0.0, 0.0, 0.5, 0.01)
    for _ in range(5):
        out = pid.update(1.0, 0.0)  # constant error 1: D = 0 in steady state
    assert out == 0.0
    pid.reset()
    assert pid.integ == 0.0 and pid.prev_error == 0.0
    assert pid.update(1.0, 0.0) == pytest.approx(0.5 * 1.0 / 0.01)  # e/dt kick


def test_reset_2026_to_actual_gives_no_kick() -> None:
    pid = Pid2026(0.0, 0.0, 0.5, 0.01)
    for _ in range(5):
        pid.update(1.0, 0.3)
    pid.reset(0.3)
    assert pid.integ == 0.0
    assert pid.update(1.0, 0.3) == 0.0
    # with reset(0) and a measurement of 0.3 the derivative sees −0.3/dt
    pid.reset(0.0)
    assert pid.update(1.0, 0.3) == pytest.approx(-0.5 * 0.3 / 0.01)


def test_reset_2021_keeps_lpf_state_2026_filter_reset_clears_it() -> None:
    old = Pid2021(0.0, 0.0, 1.0, 0.01, sampling_rate=100.0, cutoff_freq=20.0,
                  enable_d_filter=True)
    old.update(1.0, 0.0)
    d1 = old.d_filter.d1
    assert d1 != 0.0
    old.reset()
    assert old.d_filter.d1 == d1  # not cleared (firmware.md §2)
    new = Pid2026(0.0, 0.0, 1.0, 0.01, sampling_rate=100.0, cutoff_freq=20.0,
                  enable_d_filter=True)
    new.update(0.0, 1.0)
    new.reset(1.0)
    assert new.d_filter.d1 != 0.0  # pidReset alone does not touch the filter either
    new.filter_reset()
    assert new.d_filter.d1 == 0.0 and new.d_filter.d2 == 0.0
    assert new.d_filter.b0 == pytest.approx(0.2065721, abs=5e-8)


def test_2021_set_error_overrides_desired_minus_measured() -> None:
    pid = Pid2021(2.0, 0.0, 0.0, 0.002)
    pid.set_error(-20.0)
    assert pid.update(170.0, -170.0, False) == pytest.approx(-40.0)
    assert pid.update(170.0, -170.0) == pytest.approx(680.0)  # no wrap in the 2021 PID


def test_2026_yaw_error_wrapped_once() -> None:
    pid = Pid2026(1.0, 0.0, 0.0, 0.002, is_yaw_angle=True)
    assert pid.update(170.0, -170.0) == pytest.approx(-20.0)
    pid.reset(0.0)
    assert pid.update(-170.0, 170.0) == pytest.approx(20.0)
    pid.reset(0.0)
    # 580° wraps once to 220°, not twice to −140° (firmware.md §7: wrapped once)
    assert pid.update(400.0, -180.0) == pytest.approx(220.0)
    plain = Pid2026(1.0, 0.0, 0.0, 0.002, is_yaw_angle=False)
    assert plain.update(170.0, -170.0) == pytest.approx(340.0)


def test_2026_yaw_derivative_wraps_measurement_difference() -> None:
    pid = Pid2026(0.0, 0.0, 0.35, 0.002, is_yaw_angle=True)
    pid.reset(179.0)
    # 179 → −179 is +2° through ±180, not −358°: D = −kd·2/dt
    assert pid.update(0.0, -179.0) == pytest.approx(-0.35 * 2.0 / 0.002)
    plain = Pid2026(0.0, 0.0, 0.35, 0.002)
    plain.reset(179.0)
    assert plain.update(0.0, -179.0) == pytest.approx(0.35 * 358.0 / 0.002)


def test_nan_output_becomes_the_lower_limit_like_c_constrain() -> None:
    # constrain is fminf(max, fmaxf(min, v)) (num.c): fmaxf(min, NaN) is min
    pid = Pid2026(1.0, 0.0, 0.0, 0.01, output_limit=1.0)
    assert pid.update(float("nan"), 0.0) == -1.0
    unlimited = Pid2026(1.0, 0.0, 0.0, 0.01)
    assert math.isnan(unlimited.update(float("nan"), 0.0))


def test_invalid_dt_rejected() -> None:
    with pytest.raises(ValueError, match="dt"):
        Pid2026(1.0, 0.0, 0.0, 0.0)
