"""Position/velocity (firmware.md §5) and attitude/rate (§7) stages on their own."""

from __future__ import annotations

import pytest

from crazyflie_sil.firmware import default_params
from crazyflie_sil.firmware.attitude_controller import AttitudeController
from crazyflie_sil.firmware.pid import Pid2021, Pid2026
from crazyflie_sil.firmware.position_controller import PositionController, make_position_controller

ABS = (True, True, True)
ZERO = (0.0, 0.0, 0.0)


def _pos(variant: str, **over: float) -> PositionController:
    p = default_params(variant)
    p.update(over)
    return make_position_controller(variant, p)


@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_x_error_gives_nose_down_pitch(variant: str) -> None:
    pc = _pos(variant)
    roll, pitch, thrust = pc.update((0.0, 0.0, 1.0), ZERO, ABS, False, (-0.1, 0.0, 1.0), ZERO,
                                    0.0)
    # position P 0.2 m/s → velocity P 5 + I 0.002 → legacy pitch −5.002 (firmware.md §12)
    assert pitch == pytest.approx(-5.002)
    assert roll == 0.0
    assert thrust == 36000.0
    assert pc.velocity_setpoint == pytest.approx((0.2, 0.0, 0.0))


@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_y_error_gives_negative_roll(variant: str) -> None:
    pc = _pos(variant)
    roll, pitch, _ = pc.update((0.0, 0.1, 1.0), ZERO, ABS, False, (0.0, 0.0, 1.0), ZERO, 0.0)
    assert roll == pytest.approx(-5.002)
    assert pitch == 0.0


@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_yaw_90_world_x_error_maps_to_roll(variant: str) -> None:
    # ψ = 90°: body x = world +y, body y = world −x. A +x world error needs a tilt towards
    # body −y: roll > 0 (right side down), no pitch.
    pc = _pos(variant)
    roll, pitch, _ = pc.update((0.1, 0.0, 1.0), ZERO, ABS, False, ZERO[:2] + (1.0,), ZERO,
                               90.0)
    assert roll == pytest.approx(5.002)
    assert pitch == pytest.approx(0.0, abs=1e-6)  # cosf(float32(π/2)) = −4.4e-8
    assert pc.velocity_setpoint == pytest.approx((0.2, 0.0, 0.0), abs=1e-7)  # world frame


def test_variants_identical_for_pure_p_at_constant_yaw() -> None:
    zero_i = {f"velCtlPid.{a}Ki": 0.0 for a in ("vx", "vy", "vz")}
    zero_i["posCtlPid.zKi"] = 0.0
    old, new = _pos("2021.06", **zero_i), _pos("2026.08", **zero_i)
    for k in range(20):
        args = ((0.4, -0.3, 1.2), ZERO, ABS, False, (0.01 * k, -0.02 * k, 1.0),
                (0.05, -0.02, 0.01 * k), 33.0)
        # equal up to float32 rounding (the two round their rotations differently)
        assert old.update(*args) == pytest.approx(new.update(*args), abs=1e-5)


def test_variants_differ_with_integral_when_yaw_changes() -> None:
    old, new = _pos("2021.06"), _pos("2026.08")
    out_old = out_new = None
    for k in range(50):
        args = ((0.4, -0.3, 1.0), ZERO, ABS, False, (0.0, 0.0, 1.0), ZERO, 2.0 * k)
        out_old, out_new = old.update(*args), new.update(*args)
    assert out_old is not None and out_new is not None
    assert abs(out_old[0] - out_new[0]) > 1e-3  # the integrators live in different frames


@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_velocity_and_attitude_limits(variant: str) -> None:
    pc = _pos(variant)
    roll, pitch, _ = pc.update((10.0, 10.0, 1.0), ZERO, ABS, False, (0.0, 0.0, 1.0), ZERO, 0.0)
    assert pc.velocity_setpoint[:2] == pytest.approx((1.1, 1.1))  # ±velMax·1.1
    assert (roll, pitch) == (-20.0, -20.0)  # ±rpLimit after the mapping
    assert pc.pid_vx.output_limit == pytest.approx(22.0)
    assert pc.pid_vz.output_limit == pytest.approx(32.767)


def test_2026_separate_roll_pitch_and_velocity_limits() -> None:
    pc = _pos("2026.08", **{"posCtlPid.rLimit": 10.0, "posCtlPid.pLimit": 12.0,
                            "posCtlPid.xVelMax": 0.5, "posCtlPid.yVelMax": 0.8})
    roll, pitch, _ = pc.update((10.0, 10.0, 1.0), ZERO, ABS, False, (0.0, 0.0, 1.0), ZERO, 0.0)
    assert pc.velocity_setpoint[:2] == pytest.approx((0.55, 0.88))
    # VX: 25·0.55 + 0.0055 = 13.7555 → ±pLimit·1.1 = 13.2 → ±pLimit; VY: 22.0 → 11 → 10
    assert pc.pid_vx.output_limit == pytest.approx(13.2)  # VX feeds pitch
    assert pc.pid_vy.output_limit == pytest.approx(11.0)
    assert (roll, pitch) == (-10.0, -12.0)
    small = _pos("2026.08", **{"posCtlPid.pLimit": 15.0, "posCtlPid.xVelMax": 0.5})
    _, pitch, _ = small.update((10.0, 0.0, 1.0), ZERO, ABS, False, (0.0, 0.0, 1.0), ZERO, 0.0)
    assert pitch == pytest.approx(-13.7555)  # inside both limits


def test_z_limit_has_half_metre_floor() -> None:
    pc = _pos("2021.06", **{"posCtlPid.zVelMax": 0.2})
    assert pc.pid_z.output_limit == pytest.approx(0.55)
    pc.update((0.0, 0.0, 5.0), ZERO, ABS, False, ZERO, ZERO, 0.0)
    assert pc.velocity_setpoint[2] == pytest.approx(0.55)


def test_thrust_range_per_variant() -> None:
    up = ((0.0, 0.0, 100.0), ZERO, ABS, False, ZERO, ZERO, 0.0)
    down = ((0.0, 0.0, -100.0), ZERO, ABS, False, ZERO, ZERO, 0.0)
    old, new = _pos("2021.06"), _pos("2026.08")
    for _ in range(100):  # let the VZ integrator reach the ±32.767 output limit
        thrust_old, thrust_new = old.update(*up)[2], new.update(*up)[2]
    # VZ output ±32.767 → thrust 36000 ± 32767; 2021 is not capped at 65535 here
    assert thrust_old == pytest.approx(68767.0)
    assert thrust_new == 65535.0
    assert _pos("2021.06").update(*down)[2] == 20000.0  # thrustMin
    assert _pos("2026.08").update(*down)[2] == 20000.0
    low = _pos("2026.08", **{"posCtlPid.thrustMin": 0.0, "posCtlPid.thrustBase": 10000.0})
    assert low.update(*down)[2] == 0.0  # the final [0, 65535] clamp


def test_thrust_scale_and_base() -> None:
    pc = _pos("2026.08", **{"posCtlPid.thrustBase": 38000.0})
    _, _, thrust = pc.update((0.0, 0.0, 1.0), ZERO, ABS, False, (0.0, 0.0, 0.9), ZERO, 0.0)
    # 1000·(25·0.2005 + 15·0.002005) + 38000 (firmware.md §12, +0.1 m z with base 38000)
    assert thrust == pytest.approx(43042.575)


def test_non_absolute_axes_use_commanded_velocity() -> None:
    for variant in ("2021.06", "2026.08"):
        pc = _pos(variant)
        pc.update((5.0, 5.0, 5.0), (0.3, 0.0, -0.2), (False, False, False), False, ZERO, ZERO,
                  0.0)
        assert pc.velocity_setpoint == pytest.approx((0.3, 0.0, -0.2))
        assert pc.pid_x.integ == 0.0  # the position PIDs did not run


def test_reset_all_per_variant() -> None:
    old, new = _pos("2021.06"), _pos("2026.08")
    for pc in (old, new):
        pc.update((1.0, 1.0, 1.0), ZERO, ABS, False, ZERO, (0.1, 0.1, 0.1), 0.0)
        pc.reset_all(0.5, 0.6, 0.7)
        assert pc.pid_z.integ == 0.0 and pc.pid_vz.integ == 0.0
    assert (new.pid_x.prev_measured, new.pid_y.prev_measured, new.pid_z.prev_measured) == \
        (0.5, 0.6, 0.7)
    assert new.pid_vx.prev_measured == 0.0
    assert old.pid_x.prev_error == 0.0


@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_attitude_yaw_error_wrapped_once(variant: str) -> None:
    att = AttitudeController(variant, default_params(variant))
    assert isinstance(att.pid_yaw, Pid2021 if variant == "2021.06" else Pid2026)
    att.reset_all(0.0, 0.0, -170.0)  # 2026: no D from the measurement
    _, _, yr = att.correct_attitude(0.0, 0.0, -170.0, 0.0, 0.0, 170.0)
    # 340° → −20°: P −120, I −0.04; 2021 adds the D kick on the (wrapped) error
    expected = -120.0 - 0.04 + (0.35 * -20.0 / 0.002 if variant == "2021.06" else 0.0)
    assert yr == pytest.approx(expected)


def test_attitude_2026_yaw_d_on_wrapped_measurement() -> None:
    att = AttitudeController("2026.08", default_params("2026.08"))
    att.reset_all(0.0, 0.0, 179.0)
    _, _, yr = att.correct_attitude(0.0, 0.0, -179.0, 0.0, 0.0, -179.0)
    assert yr == pytest.approx(-0.35 * 2.0 / 0.002)


def test_rate_outputs_saturate_and_truncate() -> None:
    att = AttitudeController("2026.08", default_params("2026.08"))
    att.correct_rate(0.0, 0.0, 0.0, 1000.0, -1000.0, 0.01)
    r, p, y = att.actuator_output()
    assert (r, p) == (32767, -32767)
    assert y == int(120.0 * 0.01 + 16.7 * 0.01 * 0.002)  # 1.2003 → 1
    assert isinstance(r, int) and isinstance(y, int)


def test_attitude_integral_limits_are_firmware_constants() -> None:
    att = AttitudeController("2021.06", default_params("2021.06"))
    assert (att.pid_roll.i_limit, att.pid_pitch.i_limit, att.pid_yaw.i_limit) == (20, 20, 360)
    assert (att.pid_roll_rate.i_limit, att.pid_pitch_rate.i_limit,
            att.pid_yaw_rate.i_limit) == (33.3, 33.3, 166.7)
    for _ in range(10000):
        att.correct_attitude(0.0, 0.0, 0.0, 30.0, 0.0, 0.0)
    assert att.pid_roll.integ == 20.0
