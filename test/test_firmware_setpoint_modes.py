"""FirmwareController with ``setpoint_t`` modes (controller_pid.c, position_controller_pid.c):
the 4-tuple equals its Setpoint bit for bit, per-axis velocity modes, manual overrides, yaw
rate/quaternion modes, capAngle, yawMaxDelta, resets and the 2026.08 re-initialisation."""

from __future__ import annotations

import math
import random
import struct
from typing import Any

import numpy as np
import pytest

from crazyflie_sil.firmware import FirmwareController
from crazyflie_sil.firmware.controller import ATTITUDE_UPDATE_DT, cap_angle
from crazyflie_sil.firmware.setpoint import Mode, Setpoint, null_setpoint, position_setpoint

F = np.float32
ABS, VEL, DIS = Mode.ABS, Mode.VELOCITY, Mode.DISABLE
VARIANTS = ("2021.06", "2026.08")
HOVER = (0.0, 0.0, 1.0)
ZERO3 = (0.0, 0.0, 0.0)
GAINS = {"posCtlPid.xKi": 0.1, "posCtlPid.xKd": 0.1, "posCtlPid.zKd": 0.1,
         "velCtlPid.vyKd": 0.2, "pid_attitude.roll_kd": 0.1, "pid_rate.yaw_kd": 0.5}


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def readout(fc: FirmwareController) -> tuple[Any, ...]:
    """Every read-out after a tick, floats as bit patterns (−0.0 ≠ 0.0, NaN == NaN)."""
    floats = (fc.thrust, *fc.attitude_setpoint, *fc.rate_setpoint, *fc.velocity_setpoint,
              *fc.velocity_desired, *fc.gyro_filtered)
    return (fc.motors, fc.control, tuple(_bits(v) for v in floats))


def _random_state(rng: random.Random, yaw: float) -> tuple[Any, ...]:
    return ((rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0, 2)),
            (rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)),
            (rng.uniform(-20, 20), rng.uniform(-20, 20), yaw),
            (rng.uniform(-300, 300), rng.uniform(-300, 300), rng.uniform(-100, 100)))


def fly(fc: FirmwareController, setpoint: Any, ticks: int, start: int = 1,
        position: tuple[float, float, float] = HOVER, velocity: tuple[float, ...] = ZERO3,
        attitude: tuple[float, ...] = ZERO3, gyro: tuple[float, ...] = ZERO3) -> None:
    for t in range(start, start + ticks):
        fc.step(t, setpoint, position, velocity, attitude, gyro)


# ---- the 4-tuple (and None) path equals the general path ----

@pytest.mark.parametrize("variant", VARIANTS)
@pytest.mark.parametrize("params", [{}, GAINS], ids=["default", "gains"])
def test_tuple_equals_position_setpoint_bit_for_bit(variant: str, params: dict) -> None:
    a = FirmwareController(variant, params)
    b = FirmwareController(variant, params)
    rng = random.Random(7)
    yaw = 170.0
    yaws = [179.0, -175.0, 0.0, 190.0, 370.0, -545.0, 1000.0, 180.0, -180.0]
    for k in range(400):
        yaw += rng.uniform(-1.0, 2.0)
        if yaw > 180.0:
            yaw -= 360.0
        sp_tuple = (0.5 * math.sin(k / 60), -0.3, 1.0 + 0.2 * math.cos(k / 40),
                    yaws[(k // 40) % len(yaws)])
        sp_obj = position_setpoint(*sp_tuple)
        pos, vel, att, gyro = _random_state(rng, yaw)
        for tick in (2 * k + 1, 2 * k + 2):
            assert a.step(tick, sp_tuple, pos, vel, att, gyro) == \
                b.step(tick, sp_obj, pos, vel, att, gyro)
            assert readout(a) == readout(b), (variant, tick)
    assert a.motors != (0, 0, 0, 0)


@pytest.mark.parametrize("variant", VARIANTS)
def test_none_and_null_setpoint(variant: str) -> None:
    """None is null_setpoint(); on 2021.06 it holds the yaw setpoint (rate read-out only)."""
    a = FirmwareController(variant)
    b = FirmwareController(variant)
    rng = random.Random(3)
    sp = (0.2, -0.1, 1.0, 30.0)
    rate_from_gap = False  # the rate setpoint read-out is that of the last attitude tick
    for k in range(300):
        gap = 100 <= k < 140 or k == 201
        pos, vel, att, gyro = _random_state(rng, 20.0 + k / 10)
        for tick in (2 * k + 1, 2 * k + 2):
            a.step(tick, None if gap else sp, pos, vel, att, gyro)
            b.step(tick, null_setpoint() if gap else sp, pos, vel, att, gyro)
            if tick % 2 == 0:
                rate_from_gap = gap
            ra, rb = readout(a), readout(b)
            if variant == "2026.08" or not (gap or rate_from_gap):
                assert ra == rb, tick
            else:  # the rate setpoints (floats 4..6) differ, nothing else
                assert ra[:2] == rb[:2] and ra[2][:4] == rb[2][:4] and ra[2][7:] == rb[2][7:]
                if tick % 2 == 0:  # (an odd tick keeps the last attitude tick's thrust)
                    assert a.motors == (0, 0, 0, 0)


def test_setpoint_is_not_modified() -> None:
    sp = Setpoint(position=(1.0, 2.0, 1.0), velocity=(0.3, 0.2, 0.1), velocity_body=True,
                  mode={"x": VEL, "y": VEL, "z": ABS, "yaw": ABS})
    before = (sp.position, sp.velocity, sp.attitude, sp.attitude_rate, sp.thrust, sp.mode)
    for variant in VARIANTS:
        fly(FirmwareController(variant), sp, 40, attitude=(0.0, 0.0, 30.0))
    assert (sp.position, sp.velocity, sp.attitude, sp.attitude_rate, sp.thrust,
            sp.mode) == before


# ---- position controller: per-axis modes ----

@pytest.mark.parametrize("variant", VARIANTS)
def test_velocity_mode_axes_skip_the_position_pid(variant: str) -> None:
    sp = Setpoint(position=(5.0, -5.0, 3.0), velocity=(0.3, -0.2, 0.1),
                  attitude=(0.0, 0.0, 0.0), mode={"x": VEL, "y": VEL, "z": VEL, "yaw": ABS})
    runs = []
    for position in (HOVER, (2.0, -1.0, 0.3)):
        fc = FirmwareController(variant)
        out = []
        for t in range(1, 101):
            fc.step(t, sp, position, ZERO3, ZERO3, ZERO3)
            out.append(readout(fc))
        runs.append(out)
        # the setpoint velocity reached the velocity PIDs as it is (yaw 0: no rotation)
        assert fc.velocity_desired == (float(F(0.3)), float(F(-0.2)), float(F(0.1)))
        assert fc._pos.pid_x.integ == 0.0 and fc._pos.pid_z.integ == 0.0  # never ran
        # pitch = −PID_vx(0.3 − 0) after 10 position ticks: −(25·0.3 + 1·10·0.3·0.01)
        assert fc.attitude_setpoint[1] == pytest.approx(-(25 * 0.3 + 0.03), abs=1e-5)
        assert fc.thrust == pytest.approx(36000 + 1000 * (25 * 0.1 + 15 * 10 * 0.1 * 0.01),
                                          abs=0.01)
    assert runs[0] == runs[1]  # the measured position changes nothing


@pytest.mark.parametrize("variant", VARIANTS)
def test_mixed_axes_position_pid_only_where_absolute(variant: str) -> None:
    sp = Setpoint(position=(0.0, 0.0, 1.0), velocity=(0.0, 0.4, 0.0),
                  mode={"x": ABS, "y": VEL, "z": ABS, "yaw": ABS})
    fc = FirmwareController(variant)
    fly(fc, sp, 10, position=(-0.1, 0.7, 1.0))
    vx, vy, vz = fc.velocity_desired
    assert vx == pytest.approx(0.2)  # 2·(0 − (−0.1)): the x position PID
    assert vy == pytest.approx(0.4)  # y takes the setpoint velocity, position ignored
    assert vz == 0.0


@pytest.mark.parametrize(("variant", "body", "desired", "world"), [
    # measured yaw 90°: a world command (0.3, −0.2) is (−0.2, −0.3) in the yaw frame
    ("2026.08", False, (-0.2, -0.3), (0.3, -0.2)),
    ("2026.08", True, (0.3, -0.2), (0.2, 0.3)),
    ("2021.06", False, (0.3, -0.2), (0.3, -0.2)),   # world-frame PIDs
    ("2021.06", True, (0.2, 0.3), (0.2, 0.3)),      # body command rotated into the world
])
def test_velocity_frames(variant: str, body: bool, desired: tuple[float, float],
                         world: tuple[float, float]) -> None:
    sp = Setpoint(velocity=(0.3, -0.2, 0.0), velocity_body=body, attitude=(0.0, 0.0, 90.0),
                  mode={"x": VEL, "y": VEL, "z": VEL, "yaw": ABS})
    fc = FirmwareController(variant)
    fly(fc, sp, 10, attitude=(0.0, 0.0, 90.0))
    assert fc.velocity_desired[:2] == pytest.approx(desired, abs=1e-6)
    assert fc.velocity_setpoint[:2] == pytest.approx(world, abs=1e-6)


@pytest.mark.parametrize("variant", VARIANTS)
def test_position_stage_runs_whatever_the_modes(variant: str) -> None:
    """Manual attitude + thrust: the velocity PIDs still run (outputs overridden)."""
    sp = Setpoint(attitude=(1.0, 2.0, 0.0), thrust=30000.0)  # x, y, z, yaw disabled
    fc = FirmwareController(variant)
    fly(fc, sp, 20, velocity=(0.2, -0.1, 0.05))
    assert fc._pos.pid_vx.integ != 0.0 and fc._pos.pid_vz.integ != 0.0
    assert fc.velocity_setpoint == (0.0, 0.0, 0.0)
    assert fc.thrust == 30000.0 and fc.attitude_setpoint[:2] == (1.0, 2.0)


# ---- controller_pid.c: manual overrides ----

def test_absolute_roll_pitch_with_z_disabled_gives_the_expected_controls_2026() -> None:
    sp = Setpoint(attitude=(5.0, -3.0, 0.0), thrust=40000.0,
                  mode={"roll": ABS, "pitch": ABS})
    fc = FirmwareController("2026.08", gyro_lpf_hz=0.0)
    fly(fc, sp, 2)
    assert fc.thrust == 40000.0
    assert fc.attitude_setpoint == (5.0, -3.0, 0.0)
    # attitude PIDs: 6·e + 3·(e·0.002); rate PIDs (gyro 0, no D on the measurement):
    # 250·r + 500·(r·0.002) = 251·r, truncated to int16
    rr, pr = 6 * 5.0 + 3 * 0.01, 6 * -3.0 + 3 * -0.006
    assert fc.rate_setpoint == pytest.approx((rr, pr, 0.0), rel=1e-6)
    assert fc.control == (int(251 * rr), int(251 * pr), 0) == (7537, -4522, 0)
    r, p = 7537 // 2, -(4522 // 2)  # int16(control / 2.0f)
    assert fc.motors == (40000 - r + p, 40000 - r - p, 40000 + r - p, 40000 + r + p)


def test_absolute_roll_pitch_with_z_disabled_2021() -> None:
    sp = Setpoint(attitude=(5.0, -3.0, 0.0), thrust=40000.0,
                  mode={"roll": ABS, "pitch": ABS})
    fc = FirmwareController("2021.06", gyro_lpf_hz=0.0)
    fly(fc, sp, 2)
    assert fc.thrust == 40000.0 and fc.attitude_setpoint[:2] == (5.0, -3.0)
    assert fc.rate_setpoint[:2] == pytest.approx((30.03, -18.018), rel=1e-6)
    # D on the rate error: the derivative kick 2.5·r/0.002 on top of 251·r (roll saturates)
    pr = 6 * -3.0 + 3 * -0.006
    assert fc.control == (32767, int(251 * pr + 2.5 * pr / 0.002), 0) == (32767, -27045, 0)


@pytest.mark.parametrize("variant", VARIANTS)
def test_thrust_direct_when_z_disabled(variant: str) -> None:
    """x, y absolute, z disabled: the position tick's thrust is replaced by setpoint.thrust."""
    sp = Setpoint(position=(0.0, 0.0, 1.0), thrust=25000.0,
                  mode={"x": ABS, "y": ABS, "yaw": ABS})
    fc = FirmwareController(variant)
    for t in range(1, 31):
        fc.step(t, sp, (0.0, 0.0, 0.5), (0.0, 0.0, 0.1), ZERO3, ZERO3)
        if t >= 2:
            assert fc.thrust == 25000.0
    # z not absolute: no z position PID; the VZ PID ran on 0 − 0.1, its thrust unused
    assert fc._pos.pid_z.integ == 0.0 and fc._pos.pid_vz.integ < 0.0
    assert fc.attitude_setpoint[:2] == (0.0, 0.0)  # x, y absolute: from the position loop


@pytest.mark.parametrize("variant", VARIANTS)
def test_zero_thrust_resets(variant: str) -> None:
    flying = Setpoint(attitude=(3.0, -2.0, 0.0), thrust=35000.0,
                      mode={"roll": ABS, "pitch": ABS})
    fc = FirmwareController(variant)
    fly(fc, flying, 200, velocity=(0.1, 0.1, 0.1), attitude=(1.0, 1.0, 40.0),
        gyro=(5.0, -5.0, 2.0))
    assert fc._att.pid_roll.integ != 0.0 and fc._att.pid_roll_rate.integ != 0.0
    assert fc.motors != (0, 0, 0, 0)
    idle = Setpoint(attitude=(3.0, -2.0, 0.0), thrust=0.0, mode={"roll": ABS, "pitch": ABS})
    last = fc.motors  # an odd tick keeps the last attitude tick's thrust and controls
    assert fc.step(201, idle, HOVER, ZERO3, (1.0, 1.0, 40.0), ZERO3) == last
    assert fc.step(202, idle, HOVER, ZERO3, (1.0, 1.0, 40.0), ZERO3) == (0, 0, 0, 0)
    assert fc.control == (0, 0, 0) and fc.thrust == 0.0
    assert fc.attitude_setpoint[2] == 40.0  # the measured yaw
    for pid in (fc._att.pid_roll, fc._att.pid_pitch, fc._att.pid_yaw, fc._att.pid_roll_rate,
                fc._pos.pid_vx, fc._pos.pid_vz):
        assert pid.integ == 0.0


# ---- yaw setpoint ----

@pytest.mark.parametrize("variant", VARIANTS)
def test_yaw_rate_mode_integrates_and_wraps(variant: str) -> None:
    sp = Setpoint(attitude_rate=(0.0, 0.0, 100.0), thrust=30000.0, mode={"yaw": VEL})
    fc = FirmwareController(variant)
    want = F(179.5)  # tick 1: thrust still 0, so the yaw setpoint is the measured yaw
    fc.step(1, sp, HOVER, ZERO3, (0.0, 0.0, 179.5), ZERO3)
    assert fc.attitude_setpoint[2] == 179.5
    wrapped = False
    for t in range(2, 80):
        fc.step(t, sp, HOVER, ZERO3, (0.0, 0.0, 179.5), ZERO3)
        if t % 2 == 0:  # yaw_sp + 100 · ATTITUDE_UPDATE_DT, in float32, then capAngle
            want = want + F(100.0) * ATTITUDE_UPDATE_DT
            if want > F(180.0):
                want = want - F(360.0)
                wrapped = True
        assert _bits(fc.attitude_setpoint[2]) == _bits(float(want)), t
    assert wrapped and -180.0 < fc.attitude_setpoint[2] < -170.0


def test_yaw_max_delta_2026() -> None:
    sp = Setpoint(attitude_rate=(0.0, 0.0, 100.0), thrust=30000.0, mode={"yaw": VEL})
    for rate, measured, want in ((100.0, 10.0, 15.0), (-100.0, 10.0, 5.0),
                                 (100.0, 178.0, 183.0 - 360.0)):
        sp = Setpoint(attitude_rate=(0.0, 0.0, rate), thrust=30000.0, mode={"yaw": VEL})
        fc = FirmwareController("2026.08", {"pid_attitude.yawMaxDelta": 5.0})
        fly(fc, sp, 200, attitude=(0.0, 0.0, measured))
        assert fc.attitude_setpoint[2] == want
        free = FirmwareController("2026.08")  # default 0: off
        fly(free, sp, 200, attitude=(0.0, 0.0, measured))
        assert abs(free.attitude_setpoint[2] - fc.attitude_setpoint[2]) > 1.0
    with pytest.raises(ValueError, match=r"^pid_attitude\.yawMaxDelta: unknown parameter"):
        FirmwareController("2021.06", {"pid_attitude.yawMaxDelta": 5.0})
    with pytest.raises(ValueError, match=r"^pid_attitude\.yawMaxDelta: must be >= 0"):
        FirmwareController("2026.08", {"pid_attitude.yawMaxDelta": -1.0})


def _quat_yaw_deg(qx: float, qy: float, qz: float, qw: float) -> np.float32:
    x, y, z, w = F(qx), F(qy), F(qz), F(qw)
    rad = F(math.atan2(F(2.0) * (w * z + x * y), F(1.0) - F(2.0) * (y * y + z * z)))
    return (F(180.0) / F(math.pi)) * rad


@pytest.mark.parametrize("yaw_deg", [30.0, -150.0, 179.9])
def test_quaternion_mode_2026(yaw_deg: float) -> None:
    h = math.radians(yaw_deg) / 2
    q = (0.0, 0.0, math.sin(h), math.cos(h))
    sp = Setpoint(position=HOVER, attitude_quaternion=q, mode={"x": ABS, "y": ABS, "z": ABS,
                                                             "quat": ABS})
    fc = FirmwareController("2026.08")
    fly(fc, sp, 12)
    assert fc.attitude_setpoint[2] == float(_quat_yaw_deg(*q))
    assert fc.attitude_setpoint[2] == pytest.approx(yaw_deg, abs=1e-4)
    # yaw absolute takes precedence; 2021.06 has no quaternion mode (the "else": attitude.yaw)
    both = Setpoint(position=HOVER, attitude=(0.0, 0.0, 12.0), attitude_quaternion=q,
                    mode={"x": ABS, "y": ABS, "z": ABS, "yaw": ABS, "quat": ABS})
    quat_only = Setpoint(position=HOVER, attitude=(0.0, 0.0, 12.0), attitude_quaternion=q,
                         mode={"x": ABS, "y": ABS, "z": ABS, "quat": ABS})
    for variant, setpoint in (("2026.08", both), ("2021.06", quat_only)):
        fc = FirmwareController(variant)
        fly(fc, setpoint, 12)
        assert fc.attitude_setpoint[2] == 12.0


def test_yaw_disabled_keeps_2026_takes_attitude_yaw_2021() -> None:
    sp = Setpoint(position=HOVER, attitude=(0.0, 0.0, 50.0), mode={"x": ABS, "y": ABS,
                                                                    "z": ABS})
    new, old = FirmwareController("2026.08"), FirmwareController("2021.06")
    for fc in (new, old):
        fly(fc, sp, 20, attitude=(0.0, 0.0, 20.0))
    assert new.attitude_setpoint[2] == 20.0  # the measured yaw of the thrust-0 ticks, held
    assert old.attitude_setpoint[2] == 50.0


def test_cap_angle_equals_the_loops() -> None:
    def loops(x: np.float32) -> np.float32:
        while x > F(180.0):
            x = x - F(360.0)
        while x < F(-180.0):
            x = x + F(360.0)
        return x

    rng = random.Random(5)
    values = [F(v) for v in (0.0, -0.0, 180.0, -180.0, 180.00002, 540.0, 540.00006, -540.0,
                             900.0, 1e5, -123456.7, 3.3e6, 1e7, -2.0**26, 2.0**27 - 8)]
    values += [F(rng.uniform(-1e6, 1e6)) for _ in range(200)]
    for v in values:
        assert _bits(float(cap_angle(v))) == _bits(float(loops(v))), v
    assert math.isnan(cap_angle(F(math.nan)))
    for bad in (2.0**27, -1e12, math.inf, -math.inf):
        with pytest.raises(ValueError, match=r"^yaw: "):
            cap_angle(F(bad))


@pytest.mark.parametrize("variant", VARIANTS)
def test_abs_yaw_beyond_180_is_wrapped(variant: str) -> None:
    a, b = FirmwareController(variant), FirmwareController(variant)
    fly(a, (0.0, 0.0, 1.0, 190.0), 20, attitude=(0.0, 0.0, 175.0))
    fly(b, (0.0, 0.0, 1.0, -170.0), 20, attitude=(0.0, 0.0, 175.0))
    assert readout(a) == readout(b) and a.attitude_setpoint[2] == -170.0


# ---- roll/pitch rate mode ----

@pytest.mark.parametrize("variant", VARIANTS)
def test_roll_pitch_rate_mode(variant: str) -> None:
    sp = Setpoint(attitude_rate=(20.0, -10.0, 0.0), thrust=30000.0,
                  mode={"roll": VEL, "pitch": VEL, "yaw": VEL})
    fc = FirmwareController(variant, gyro_lpf_hz=0.0)
    fly(fc, sp, 40, attitude=(2.0, -1.0, 0.0))
    assert fc.rate_setpoint[:2] == (20.0, -10.0)
    att = fc._att
    if variant == "2021.06":  # attitudeControllerResetRoll/PitchAttitudePID every tick
        assert att.pid_roll.integ == 0.0 and att.pid_pitch.integ == 0.0
        assert att.pid_roll.prev_error == 0.0
    else:  # 2026.08 no longer resets them: the attitude error keeps integrating
        assert att.pid_roll.integ == pytest.approx(20 * -2.0 * 0.002, rel=1e-5)
        assert att.pid_pitch.integ == pytest.approx(20 * 1.0 * 0.002, rel=1e-5)
    # the rate PIDs track the commanded rate: roll output > 0, pitch < 0 (gyro 0)
    assert fc.control[0] > 0 and fc.control[1] < 0


# ---- 2026.08: re-initialisation on a mode change ----

def _integrals(fc: FirmwareController) -> list[float]:
    p, a = fc._pos, fc._att
    return [float(pid.integ) for pid in (p.pid_x, p.pid_z, p.pid_vx, p.pid_vz, a.pid_roll,
                                         a.pid_roll_rate, a.pid_yaw_rate)]


@pytest.mark.parametrize("variant", VARIANTS)
def test_mode_change_reinitialises_2026_only(variant: str) -> None:
    fc = FirmwareController(variant)
    state = dict(position=(-0.2, 0.1, 0.8), velocity=(0.05, 0.0, -0.05),
                 attitude=(2.0, -1.5, 5.0), gyro=(3.0, -2.0, 1.0))
    fly(fc, (0.0, 0.0, 1.0, 0.0), 300, **state)
    before = _integrals(fc)
    assert all(v != 0.0 for v in before)
    # same values, one more mode bit (quat: without effect while yaw is absolute), odd tick
    sp = Setpoint(position=(0.0, 0.0, 1.0), mode={"x": ABS, "y": ABS, "z": ABS, "yaw": ABS,
                                                  "quat": ABS})
    fc.step(301, sp, state["position"], state["velocity"], state["attitude"], state["gyro"])
    assert fc.setpoint_mode["quat"] == ABS
    if variant == "2026.08":
        assert _integrals(fc) == [0.0] * 7
        assert fc.attitude_setpoint[:2] == (2.0, -1.5)  # roll/pitch setpoint = measured
    else:
        assert _integrals(fc) == before
    # the same modes again (another object, other values): no re-initialisation
    fly(fc, sp, 50, start=302, **state)
    mid = _integrals(fc)
    same = Setpoint(position=(0.3, 0.0, 1.0), mode=dict(fc.setpoint_mode))
    fc.step(353, same, state["position"], state["velocity"], state["attitude"], state["gyro"])
    assert _integrals(fc) == mid


def test_full_state_acceleration_and_jerk_are_ignored() -> None:
    modes = {"x": ABS, "y": ABS, "z": ABS, "quat": ABS}
    q = (0.0, 0.0, math.sin(0.2), math.cos(0.2))
    plain = Setpoint(position=(0.3, -0.2, 1.0), velocity=(0.1, 0.0, 0.0),
                     attitude_quaternion=q, mode=modes)
    full = Setpoint(position=(0.3, -0.2, 1.0), velocity=(0.1, 0.0, 0.0),
                    acceleration=(1.0, -2.0, 3.0), jerk=(5.0, 5.0, -5.0),
                    attitude_rate=(0.0, 0.0, 0.0), attitude_quaternion=q, mode=modes)
    for variant in VARIANTS:
        a, b = FirmwareController(variant), FirmwareController(variant)
        rng = random.Random(1)
        for k in range(100):
            pos, vel, att, gyro = _random_state(rng, 10.0)
            for tick in (2 * k + 1, 2 * k + 2):
                a.step(tick, plain, pos, vel, att, gyro)
                b.step(tick, full, pos, vel, att, gyro)
                assert readout(a) == readout(b)
