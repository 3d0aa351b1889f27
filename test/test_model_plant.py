"""Plant: hover equilibrium, free fall, ground contact, torque signs through the dynamics,
crash detection, time keeping and the reset contract."""

from __future__ import annotations

import dataclasses
import math

import pytest

from crazyflie_sil.model import Plant, VehicleParams, hover_pwm
from crazyflie_sil.model.frames import euler_to_quat

LAB4 = VehicleParams()
INTEGRATORS = ["euler", "rk4"]


def params(integrator: str = "euler", **kw: object) -> VehicleParams:
    return dataclasses.replace(LAB4, integrator=integrator, **kw)


# ---------------------------------------------------------------- hover / free fall
@pytest.mark.parametrize("yaw_torque", ["cp", "kappa"])
@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_hover_equilibrium_holds_position(integrator: str, yaw_torque: str) -> None:
    p = params(integrator, yaw_torque=yaw_torque)
    h = hover_pwm(p)
    assert 41_400 < h < 41_800  # lab4 numbers, mass 28.6 g
    plant = Plant(p)
    plant.reset(position=(0.3, -0.2, 1.0), yaw=0.7, pwm=(h,) * 4)
    q0 = plant.quaternion
    for _ in range(500):  # 1 s
        plant.step((h, h, h, h))
    assert plant.t == pytest.approx(1.0)
    for got, want in zip(plant.position, (0.3, -0.2, 1.0), strict=True):
        assert abs(got - want) < 1e-9
    assert max(abs(v) for v in plant.velocity) < 1e-9
    assert max(abs(v) for v in plant.omega) < 1e-12
    assert plant.quaternion == pytest.approx(q0, abs=1e-12)
    assert max(abs(a) for a in plant.acceleration) < 1e-9
    assert sum(plant.rotor_thrust) == pytest.approx(p.mass * p.gravity, rel=1e-12)
    assert not plant.on_ground and plant.crashed is None


def test_integer_hover_pwm_drifts_only_by_quantisation() -> None:
    """The nearest integer PWM is within ~1e-5 of mg: < 1 mm drift in 1 s (documents why the
    exact equilibrium test uses the float PWM)."""
    h = round(hover_pwm(LAB4))
    plant = Plant(LAB4)
    plant.reset(position=(0.0, 0.0, 1.0), pwm=(h,) * 4)
    for _ in range(500):
        plant.step((h, h, h, h))
    assert abs(plant.position[2] - 1.0) < 1e-3


def test_free_fall_rk4_exact_then_rests_on_ground() -> None:
    plant = Plant(params("rk4"))
    plant.reset(position=(0.0, 0.0, 1.0))
    g = LAB4.gravity
    t_hit = math.sqrt(2.0 / g)
    landed_tick = None
    for _ in range(400):
        plant.step((0, 0, 0, 0))
        z = plant.position[2]
        assert z >= 0.0
        if plant.t < t_hit - 0.002:
            assert z == pytest.approx(1.0 - 0.5 * g * plant.t**2, abs=1e-12)
            assert plant.velocity[2] == pytest.approx(-g * plant.t, abs=1e-12)
            assert plant.acceleration == pytest.approx((0.0, 0.0, -g), abs=1e-12)
        elif landed_tick is None and plant.on_ground:
            landed_tick = plant.tick
    assert landed_tick is not None and abs(landed_tick * 0.002 - t_hit) <= 0.004
    assert plant.position == (0.0, 0.0, 0.0) and plant.velocity == (0.0, 0.0, 0.0)
    assert plant.on_ground and plant.crashed is None


def test_free_fall_euler_is_report_eq_11() -> None:
    """Forward Euler: z_k = 1 − ½·g·t_k·(t_k − dt) exactly (position uses the old velocity)."""
    plant = Plant(params("euler"))
    plant.reset(position=(0.0, 0.0, 1.0))
    g = LAB4.gravity
    for _ in range(200):
        plant.step((0, 0, 0, 0))
        t = plant.t
        assert plant.position[2] == pytest.approx(1.0 - 0.5 * g * t * (t - 0.002), abs=1e-12)


# ---------------------------------------------------------------- ground contact
@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_pwm_zero_on_ground_stays_put(integrator: str) -> None:
    plant = Plant(params(integrator))
    plant.reset(position=(1.0, 2.0, 0.0), yaw=0.5)
    assert plant.on_ground
    q0 = plant.quaternion
    for _ in range(500):
        plant.step((0, 0, 0, 0))
    assert plant.position == (1.0, 2.0, 0.0)
    assert plant.quaternion == q0 and plant.on_ground
    assert plant.acceleration == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_ground_holds_against_sub_hover_differential_thrust(integrator: str) -> None:
    plant = Plant(params(integrator))
    plant.reset()
    for _ in range(500):
        plant.step((40000, 0, 30000, 0))  # big roll/pitch/yaw torques, thrust < mg
    assert plant.position == (0.0, 0.0, 0.0)
    assert plant.quaternion == (1.0, 0.0, 0.0, 0.0) and plant.omega == (0.0, 0.0, 0.0)
    assert plant.on_ground


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_lift_off_with_full_thrust(integrator: str) -> None:
    plant = Plant(params(integrator))
    plant.reset()
    ticks_on_ground = 0
    for _ in range(250):
        plant.step((65535,) * 4)
        ticks_on_ground += plant.on_ground
    assert not plant.on_ground
    assert plant.position[2] > 0.1 and plant.velocity[2] > 0.5
    # the ramp means thrust only passes mg after ~0.11 s (hover RPM / rpm_max · 0.18 s)
    hover_rpm_fraction = 18_300 / LAB4.rpm_max
    assert ticks_on_ground * 0.002 == pytest.approx(hover_rpm_fraction * 0.18, abs=0.006)
    assert plant.position[:2] == (0.0, 0.0)


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_touchdown_clamps_levels_and_keeps_yaw(integrator: str) -> None:
    plant = Plant(params(integrator))
    q = euler_to_quat(0.2, -0.1, 1.2)
    plant.reset(position=(0.0, 0.0, 0.5), quaternion=q, velocity=(0.3, 0.0, -1.0),
                omega=(0.5, 0.2, 0.1))
    for _ in range(300):
        plant.step((0, 0, 0, 0))
        assert plant.position[2] >= 0.0
    assert plant.on_ground and plant.crashed is None
    assert plant.velocity == (0.0, 0.0, 0.0) and plant.omega == (0.0, 0.0, 0.0)
    roll, pitch, yaw = plant.euler_zyx()
    assert (roll, pitch) == (0.0, 0.0)
    assert yaw == pytest.approx(1.2, abs=0.05)  # yaw kept (plus the small yaw-rate motion)
    assert plant.position[0] > 0.0  # it slid while falling, then stopped


def test_touchdown_upside_down_is_a_crash() -> None:
    """Landing inverted within one tick: z clamped to 0, attitude kept, crash reported."""
    plant = Plant(params("rk4"))
    q = euler_to_quat(2.5, 0.0, 0.0)
    plant.reset(position=(0.0, 0.0, 1e-4), quaternion=q, velocity=(0.0, 0.0, -1.0))
    plant.step((0, 0, 0, 0))
    assert plant.crashed == "tilt past 90 deg"
    assert plant.position[2] == 0.0 and plant.velocity == (0.0, 0.0, 0.0)
    assert math.degrees(plant.euler_zyx()[0]) == pytest.approx(143.2, abs=0.1)


# ---------------------------------------------------------------- torque signs in motion
# firmware.md §11 table: sign of (p', q', r') for each motor alone
SIGNS = {0: (-1, -1, -1), 1: (-1, 1, 1), 2: (1, 1, -1), 3: (1, -1, 1)}


@pytest.mark.parametrize("motor", [0, 1, 2, 3])
def test_single_motor_spins_body_per_firmware_table(motor: int) -> None:
    p = params("rk4", motor_ramp_time=0.0)
    plant = Plant(p)
    plant.reset(position=(0.0, 0.0, 2.0))
    pwm = [0, 0, 0, 0]
    pwm[motor] = 50000
    plant.step(tuple(pwm))
    for rate, sign in zip(plant.omega, SIGNS[motor], strict=True):
        assert math.copysign(1.0, rate) == sign and abs(rate) > 1e-3


def test_back_motors_up_pitch_nose_down_and_accelerate_forward() -> None:
    """firmware.md §11 sign chain: M2, M3 up → τy > 0 → nose down → thrust tilts to +x."""
    p = params("rk4")
    h = hover_pwm(p)
    plant = Plant(p)
    plant.reset(position=(0.0, 0.0, 2.0), pwm=(h,) * 4)
    for _ in range(50):
        plant.step((h - 500, h + 500, h + 500, h - 500))
    assert plant.euler_zyx()[1] > 0.0  # standard pitch + = nose down
    assert plant.velocity[0] > 0.0 and plant.acceleration[0] > 0.0


# ---------------------------------------------------------------- large angles / crashes
def test_170_degree_roll_is_represented_then_crashes_on_tilt() -> None:
    plant = Plant(params("rk4"))
    q = euler_to_quat(math.radians(170), 0, 0)
    plant.reset(position=(0.0, 0.0, 5.0), quaternion=q)
    assert math.degrees(plant.euler_zyx()[0]) == pytest.approx(170.0)
    plant.step((0, 0, 0, 0))
    assert plant.crashed == "tilt past 90 deg"
    assert all(math.isfinite(v) for v in (*plant.position, *plant.quaternion, *plant.omega))


@pytest.mark.parametrize("integrator", INTEGRATORS)
def test_rolling_over_crashes_just_past_90_deg(integrator: str) -> None:
    plant = Plant(params(integrator))
    plant.reset(position=(0.0, 0.0, 5.0), omega=(5.0, 0.0, 0.0), pwm=(40000,) * 4)
    while plant.crashed is None:
        plant.step((40000,) * 4)
        assert plant.t < 1.0
    assert plant.crashed == "tilt past 90 deg"
    assert 90.0 < math.degrees(plant.euler_zyx()[0]) < 91.0


def test_non_finite_state_crashes() -> None:
    plant = Plant(params("rk4"))
    plant.reset(position=(0.0, 0.0, 5.0), omega=(1e200, 1e200, 1e200))
    plant.step((0, 0, 0, 0))
    assert plant.crashed == "non-finite state"


@pytest.mark.parametrize(
    ("position", "velocity", "axis"),
    [
        ((9.99, 0.0, 1.0), (10.0, 0.0, 0.0), "x"),
        ((-9.99, 0.0, 1.0), (-10.0, 0.0, 0.0), "x"),
        ((0.0, 9.99, 1.0), (0.0, 10.0, 0.0), "y"),
        ((0.0, -9.99, 1.0), (0.0, -10.0, 0.0), "y"),
        ((0.0, 0.0, 9.99), (0.0, 0.0, 10.0), "z"),
    ],
)
def test_leaving_bounding_box_crashes(position: tuple, velocity: tuple, axis: str) -> None:
    plant = Plant(params("euler"))
    plant.reset(position=position, velocity=velocity)
    for _ in range(10):
        plant.step((0, 0, 0, 0))
    assert plant.crashed is not None and plant.crashed.startswith(f"left bounding box: {axis}=")
    assert plant.tick == 1  # crossed in the first tick, then frozen


def test_crash_is_sticky_and_reset_clears_it() -> None:
    plant = Plant(params("rk4"))
    plant.reset(position=(0.0, 0.0, 5.0), quaternion=euler_to_quat(0, 2.0, 0))
    plant.step((0, 0, 0, 0))
    reason = plant.crashed
    state = (plant.tick, plant.position, plant.quaternion)
    for _ in range(10):
        plant.step((65535,) * 4)
    assert plant.crashed == reason and (plant.tick, plant.position, plant.quaternion) == state
    plant.reset()
    assert plant.crashed is None and plant.tick == 0 and plant.on_ground


# ---------------------------------------------------------------- time, reset, outputs
def test_time_is_tick_times_dt() -> None:
    plant = Plant(LAB4)
    for _ in range(12345):
        plant.step((0, 0, 0, 0))
    assert plant.tick == 12345
    assert plant.t == 12345 * 0.002  # exact product, no accumulated sum


def test_rotor_outputs() -> None:
    plant = Plant(params(motor_ramp_time=0.0))
    plant.step((20000, 30000, 40000, 50000))
    speeds = plant.rotor_speed
    thrusts = plant.rotor_thrust
    assert speeds[0] < speeds[1] < speeds[2] < speeds[3]
    assert thrusts[0] < thrusts[1] < thrusts[2] < thrusts[3]
    assert all(v > 0 for v in speeds)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"position": (0.0, 0.0, -0.1)}, "position"),
        ({"position": (0.0, float("nan"), 1.0)}, "finite"),
        ({"yaw": 0.3, "quaternion": (1, 0, 0, 0)}, "yaw"),
        ({"quaternion": (0, 0, 0, 0)}, "quaternion"),
        ({"pwm": (0, 0, 0, 70000)}, "pwm"),
    ],
)
def test_reset_validation(kwargs: dict, field: str) -> None:
    with pytest.raises(ValueError, match=field):
        Plant(LAB4).reset(**kwargs)


def test_bad_pwm_in_step_raises() -> None:
    with pytest.raises(ValueError, match="pwm"):
        Plant(LAB4).step((0, 0, -5, 0))


def test_landing_outside_the_box_is_still_a_crash() -> None:
    plant = Plant(params("euler"))
    plant.reset(position=(9.999, 0.0, 0.001), velocity=(5.0, 0.0, -5.0))
    plant.step((0, 0, 0, 0))  # touches down beyond x = 10 in this tick
    assert plant.position[2] == 0.0
    assert plant.crashed is not None and plant.crashed.startswith("left bounding box: x=")
