"""MotorModel: RPM(PWM) cubic with PWM 0 = off, ramp limit (report §III.D.2), first-order
lag, thrust/torque coefficients (Eqs. 29–31) and torque signs (firmware.md §11)."""

from __future__ import annotations

import dataclasses
import math

import pytest

from crazyflie_sil.model import MotorModel, VehicleParams, hover_pwm, pwm_for_thrust

LAB4 = VehicleParams()
NO_DYN = dataclasses.replace(LAB4, motor_ramp_time=0.0, motor_lag_tau=0.0)


def test_pwm_zero_is_off_and_cubic_otherwise() -> None:
    m = MotorModel(NO_DYN)
    assert m.command_rpm(0) == 0.0
    assert m.command_rpm(1) == pytest.approx(874.0 + 0.8267, rel=1e-6)
    x = 30000
    assert m.command_rpm(x) == pytest.approx(1.280e-10 * x**3 - 1.513e-5 * x**2 + 0.8267 * x + 874)
    m.update((0, 0, 0, 0))
    assert m.rpm == (0.0, 0.0, 0.0, 0.0) and m.thrust == (0.0, 0.0, 0.0, 0.0)


def test_thrust_and_torque_coefficients_eqs_30_31() -> None:
    m = MotorModel(NO_DYN)
    m.update((40000, 40000, 40000, 40000))
    rpm = m.command_rpm(40000)
    n = rpm / 60.0
    f = 0.15 * 1.225 * n**2 * 0.045**4
    tau = 0.10 * 1.225 * n**2 * 0.045**5 / (2 * math.pi)
    assert m.thrust == pytest.approx((f,) * 4, rel=1e-12)
    assert m.spin_torque == pytest.approx((tau,) * 4, rel=1e-12)
    assert m.rotor_speed == pytest.approx((rpm * 2 * math.pi / 60,) * 4, rel=1e-12)
    k = MotorModel(dataclasses.replace(NO_DYN, yaw_torque="kappa", kappa=0.006))
    k.update((40000,) * 4)
    assert k.spin_torque == pytest.approx((0.006 * f,) * 4, rel=1e-12)


def test_hover_pwm_lab4_is_about_41600() -> None:
    h = hover_pwm(LAB4)
    assert 41_400 < h < 41_800
    m = MotorModel(NO_DYN)
    thrust, *_ = m.update((h,) * 4)
    assert thrust == pytest.approx(LAB4.mass * LAB4.gravity, rel=1e-12)
    assert pwm_for_thrust(LAB4, 0.0) == 0.0
    with pytest.raises(ValueError):
        pwm_for_thrust(LAB4, 10.0)


def test_ramp_zero_to_full_takes_180_ms() -> None:
    m = MotorModel(LAB4)
    rpm_max = LAB4.rpm_max
    max_step = rpm_max * LAB4.dt / LAB4.motor_ramp_time
    prev = 0.0
    ticks = 0
    while m.rpm[0] < rpm_max:
        m.update((65535,) * 4)
        ticks += 1
        assert m.rpm[0] - prev <= max_step * (1 + 1e-12)
        prev = m.rpm[0]
        assert ticks < 200
    assert m.rpm[0] == rpm_max
    assert 0.178 <= ticks * LAB4.dt <= 0.1821
    # half way in time, half of full speed
    m.reset()
    for _ in range(45):
        m.update((65535,) * 4)
    assert m.rpm[0] == pytest.approx(0.5 * rpm_max, rel=1e-9)
    # spin-down is rate limited too (symmetric limit)
    m.reset((65535,) * 4)
    m.update((0, 0, 0, 0))
    assert m.rpm[0] == pytest.approx(rpm_max - max_step, rel=1e-12)


def test_first_order_lag_reaches_63_percent_at_tau() -> None:
    tau = 0.02
    p = dataclasses.replace(LAB4, motor_ramp_time=0.0, motor_lag_tau=tau)
    m = MotorModel(p)
    cmd = m.command_rpm(50000)
    n = round(tau / p.dt)
    for _ in range(n):
        m.update((50000,) * 4)
    assert m.rpm[0] / cmd == pytest.approx(1 - math.exp(-1), abs=1e-12)
    for _ in range(40 * n):
        m.update((50000,) * 4)
    assert m.rpm[0] == pytest.approx(cmd, rel=1e-12)


def test_lag_then_ramp_clamp_bounds_change_per_tick() -> None:
    p = dataclasses.replace(LAB4, motor_lag_tau=0.005)  # lag faster than the ramp
    m = MotorModel(p)
    max_step = p.rpm_max * p.dt / p.motor_ramp_time
    m.update((65535,) * 4)
    assert m.rpm[0] == pytest.approx(max_step)  # the clamp, not the lag, bound this tick
    p2 = dataclasses.replace(LAB4, motor_lag_tau=0.2)  # lag slower than the ramp
    m2 = MotorModel(p2)
    m2.update((65535,) * 4)
    assert m2.rpm[0] == pytest.approx(m2.command_rpm(65535) * (1 - math.exp(-p2.dt / 0.2)))
    assert m2.rpm[0] < max_step


# Signs of firmware.md §11 table: (τx, τy, τz) for each motor alone.
SIGNS = {0: (-1, -1, -1), 1: (-1, 1, 1), 2: (1, 1, -1), 3: (1, -1, 1)}


@pytest.mark.parametrize("yaw_torque", ["cp", "kappa"])
@pytest.mark.parametrize("motor", [0, 1, 2, 3])
def test_single_motor_torque_signs_firmware_table(motor: int, yaw_torque: str) -> None:
    p = dataclasses.replace(NO_DYN, yaw_torque=yaw_torque, arm_lever=0.0325)
    m = MotorModel(p)
    pwm = [0, 0, 0, 0]
    pwm[motor] = 40000
    thrust, tx, ty, tz = m.update(tuple(pwm))
    f = m.thrust[motor]
    assert thrust == pytest.approx(f)
    assert tx == pytest.approx(SIGNS[motor][0] * 0.0325 * f, rel=1e-12)
    assert ty == pytest.approx(SIGNS[motor][1] * 0.0325 * f, rel=1e-12)
    assert tz == pytest.approx(SIGNS[motor][2] * m.spin_torque[motor], rel=1e-12)
    assert math.copysign(1, tz) == SIGNS[motor][2]


def test_equal_motors_give_zero_torque() -> None:
    _, tx, ty, tz = MotorModel(NO_DYN).update((33333,) * 4)
    assert (tx, ty, tz) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("bad", [(-1, 0, 0, 0), (0, 0, 0, 65536), (0, float("nan"), 0, 0)])
def test_out_of_range_pwm_rejected(bad: tuple[float, ...]) -> None:
    with pytest.raises(ValueError, match="pwm"):
        MotorModel(LAB4).update(bad)
    with pytest.raises(ValueError, match="pwm"):
        MotorModel(LAB4).reset(bad)
