"""FirmwareController: firmware.md §12 reference vectors, tick gating (§1), resets (§6),
recorded outputs (bit for bit) and the real firmware's recorded vectors."""

from __future__ import annotations

import ctypes
import ctypes.util
import importlib.util
import math
import os
import random
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from crazyflie_sil.firmware import FirmwareController, lpf2p, position_controller
from crazyflie_sil.firmware.lpf2p import Lpf2p
from crazyflie_sil.firmware.power_distribution import mix_legacy

Vec3 = tuple[float, float, float]
Setpoint = tuple[float, float, float, float]
Inputs = list[tuple[Setpoint | None, Vec3, Vec3, Vec3, Vec3]]

SP: Setpoint = (0.0, 0.0, 1.0, 0.0)
HOVER: Vec3 = (0.0, 0.0, 1.0)
ZERO: Vec3 = (0.0, 0.0, 0.0)


def run(variant: str = "2026.08", position: Vec3 = HOVER, attitude: Vec3 = ZERO,
        gyro: Vec3 = ZERO, velocity: Vec3 = ZERO, setpoint: Setpoint | None = SP,
        ticks: int = 10, **kw: Any) -> FirmwareController:
    fc = FirmwareController(variant=variant, **kw)
    for t in range(1, ticks + 1):
        m = fc.step(t, setpoint=setpoint, position=position, velocity=velocity,
                    attitude_deg=attitude, gyro_deg_s=gyro)
    assert m == fc.motors
    return fc


# ---- firmware.md §12: 2026.08, default gains, setpoint (0, 0, 1), yaw 0, ticks 1..10 ----
# "+0.1 m x error" means setpoint − measured = +0.1, i.e. measured x = −0.1: that is the case
# that gives a negative (nose-down, legacy) pitch and raises the back motors M2, M3.
REFERENCE = [
    ("hover", HOVER, ZERO, 36000.0, (0, 0, 0), (36000, 36000, 36000, 36000)),
    ("x+0.1", (-0.1, 0.0, 1.0), ZERO, 36000.0, (0, -7540, 0), (32230, 39770, 39770, 32230)),
    # 41042.6 in firmware.md: float32 1000·vz_pid + 36000 is 41042.578125 (double: 41042.575)
    ("z+0.1", (0.0, 0.0, 0.9), ZERO, 41042.578125, (0, 0, 0), (41042, 41042, 41042, 41042)),
    ("yaw10", HOVER, (0.0, 0.0, 10.0), 36000.0, (0, 0, 7204), (43204, 28796, 43204, 28796)),
]


@pytest.mark.parametrize(("name", "position", "attitude", "thrust", "control", "motors"),
                         REFERENCE, ids=[r[0] for r in REFERENCE])
def test_reference_vectors_2026(name: str, position: Vec3, attitude: Vec3, thrust: float,
                                control: tuple[int, int, int],
                                motors: tuple[int, int, int, int]) -> None:
    for lpf in (80.0, 0.0):  # gyro 0 → the filter makes no difference here
        fc = run("2026.08", position=position, attitude=attitude, gyro_lpf_hz=lpf)
        assert fc.thrust == thrust
        assert round(fc.thrust, 1) == round(thrust, 1)
        assert fc.control == control
        assert fc.motors == motors
        assert all(type(m) is int for m in fc.motors)


def test_reference_x_case_hand_check() -> None:
    fc = run("2026.08", position=(-0.1, 0.0, 1.0))
    assert fc.velocity_setpoint == pytest.approx((0.2, 0.0, 0.0))
    assert fc.attitude_setpoint == pytest.approx((0.0, -5.002, 0.0))
    assert fc.rate_setpoint == pytest.approx((0.0, -30.042012, 0.0))


def test_x_error_sign_mirror() -> None:
    fc = run("2026.08", position=(0.1, 0.0, 1.0))  # measured ahead of the setpoint
    assert fc.control == (0, 7540, 0)
    assert fc.motors == (39770, 32230, 32230, 39770)  # front motors up, nose up


def test_derivative_kick_2021() -> None:
    fc = run("2021.06", position=(-0.1, 0.0, 1.0))
    # D on the rate error right after the reset: 2.5·(−30.04)/0.002 ≈ −37 552 → saturated
    assert fc.control == (0, -32767, 0)
    assert fc.motors == (19617, 52383, 52383, 19617)  # int16(−32767/2) = −16383


@pytest.mark.parametrize("name", ["hover", "z+0.1"])
def test_2021_equals_2026_without_derivative_terms(name: str) -> None:
    row = next(r for r in REFERENCE if r[0] == name)
    fc = run("2021.06", position=row[1], attitude=row[2])
    assert fc.motors == row[5]


# ---- tick gating (firmware.md §1) ----

def test_motors_zero_until_first_position_tick() -> None:
    fc = FirmwareController("2026.08")
    for t in range(1, 10):
        assert fc.step(t, SP, HOVER, ZERO, ZERO, ZERO) == (0, 0, 0, 0)
        assert fc.thrust == 0.0 and fc.control == (0, 0, 0)
    assert fc.step(10, SP, HOVER, ZERO, ZERO, ZERO) == (36000,) * 4


def test_odd_ticks_keep_last_motors_even_ticks_update() -> None:
    fc = run("2026.08", position=(-0.1, 0.0, 1.0))
    m10 = fc.motors
    # an attitude disturbance on the odd tick 11 is not seen until the attitude tick 12
    assert fc.step(11, SP, (-0.1, 0.0, 1.0), ZERO, (5.0, 0.0, 0.0), ZERO) == m10
    m12 = fc.step(12, SP, (-0.1, 0.0, 1.0), ZERO, (5.0, 0.0, 0.0), ZERO)
    assert m12 != m10
    assert fc.control[0] < 0  # roll 5° → negative roll command


def test_position_stage_only_every_tenth_tick_with_dt_0_01() -> None:
    fc = run("2026.08", position=(-0.1, 0.0, 1.0))
    assert fc.attitude_setpoint[1] == pytest.approx(-5.002)
    # ticks 11..19: the measured x changes but the position stage does not run
    for t in range(11, 20):
        fc.step(t, SP, (-0.3, 0.0, 1.0), ZERO, ZERO, ZERO)
        assert fc.velocity_setpoint == pytest.approx((0.2, 0.0, 0.0))
        assert fc.attitude_setpoint[1] == pytest.approx(-5.002)
    fc.step(20, SP, (-0.1, 0.0, 1.0), ZERO, ZERO, ZERO)
    # second position tick: VX integral 2·0.2·0.01 → pitch −(5 + 0.004)
    assert fc.attitude_setpoint[1] == pytest.approx(-5.004)


def test_attitude_stage_dt_0_002() -> None:
    fc = run("2026.08", position=(-0.1, 0.0, 1.0))
    fc.step(11, SP, (-0.1, 0.0, 1.0), ZERO, ZERO, ZERO)
    fc.step(12, SP, (-0.1, 0.0, 1.0), ZERO, ZERO, ZERO)
    # attitude pitch PID, second update: P 6·(−5.002) + I 3·(2·−5.002·0.002)
    assert fc.rate_setpoint[1] == pytest.approx(6 * -5.002 + 3 * (2 * -5.002 * 0.002))


# ---- rate loop inputs and outputs (firmware.md §6) ----

@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_rate_pids_see_negated_gyro_y_and_yaw_output_is_negated(variant: str) -> None:
    # hover state, gyro filter off; rate PIDs start from 0 after the reset on tick 9, so the
    # first update carries a derivative of the full rate in both variants:
    # 250·10 + 500·10·0.002 + 2.5·10/0.002 = 15 010
    fc = run(variant, gyro=(0.0, 10.0, 0.0), gyro_lpf_hz=0.0)
    assert fc.control == (0, 15010, 0)  # pitch-rate measurement −10 (nose down) → +pitch
    fc = run(variant, gyro=(10.0, 0.0, 0.0), gyro_lpf_hz=0.0)
    assert fc.control == (-15010, 0, 0)
    fc = run(variant, gyro=(0.0, 0.0, 10.0), gyro_lpf_hz=0.0)
    # yaw rate PID −1200.334 → int16 −1200 → control.yaw = +1200 (negated)
    assert fc.control == (0, 0, 1200)


def test_gyro_lowpass_80hz_applied_every_tick() -> None:
    rng = random.Random(5)
    fc = FirmwareController("2026.08")
    filters = [Lpf2p(1000.0, 80.0) for _ in range(3)]
    for t in range(1, 60):
        g = (rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-100, 100))
        fc.step(t, SP, HOVER, ZERO, ZERO, g)
        expected = tuple(f.apply(x) for f, x in zip(filters, g, strict=True))
        assert fc.gyro_filtered == pytest.approx(expected, abs=1e-12)
    raw = FirmwareController("2026.08", gyro_lpf_hz=0.0)
    raw.step(1, SP, HOVER, ZERO, ZERO, (1.0, 2.0, 3.0))
    assert raw.gyro_filtered == (1.0, 2.0, 3.0)


def test_gyro_lowpass_changes_what_the_rate_loop_sees() -> None:
    filtered = run("2026.08", gyro=(0.0, 10.0, 0.0))
    raw = run("2026.08", gyro=(0.0, 10.0, 0.0), gyro_lpf_hz=0.0)
    f = Lpf2p(1000.0, 80.0)
    step = [f.apply(10.0) for _ in range(10)]
    assert filtered.gyro_filtered[1] == pytest.approx(step[-1])
    assert filtered.control[1] != raw.control[1]


def test_unfiltered_option_fed_with_filtered_gyro_is_identical() -> None:
    # gyro_lpf_hz=0 exists so that the controller can be fed already-filtered rates.
    a = FirmwareController("2021.06")
    b = FirmwareController("2021.06", gyro_lpf_hz=0.0)
    filters = [Lpf2p(1000.0, 80.0) for _ in range(3)]
    for k, (sp, pos, vel, att, gyro) in enumerate(_random_inputs(300, 4)):
        for tick in (2 * k + 1, 2 * k + 2):
            pre = tuple(fl.apply(g) for fl, g in zip(filters, gyro, strict=True))
            assert a.step(tick, sp, pos, vel, att, gyro) == b.step(tick, sp, pos, vel, att, pre)
            assert a.control == b.control


# ---- no setpoint, thrust 0 and resets (firmware.md §6) ----

@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_no_setpoint_gives_zero_motors_and_measured_yaw_setpoint(variant: str) -> None:
    fc = FirmwareController(variant)
    for t in range(1, 41):
        m = fc.step(t, None, (0.3, 0.2, 0.0), ZERO, (1.0, -2.0, 33.0), (5.0, 5.0, 5.0))
        assert m == (0, 0, 0, 0)
        assert fc.thrust == 0.0 and fc.control == (0, 0, 0)
        assert fc.attitude_setpoint[2] == 33.0


def test_yaw_setpoint_is_commanded_once_thrust_is_up() -> None:
    fc = FirmwareController("2026.08")
    for t in range(1, 10):
        fc.step(t, (0.0, 0.0, 1.0, 45.0), HOVER, ZERO, (0.0, 0.0, 20.0), ZERO)
        assert fc.attitude_setpoint[2] == 20.0  # thrust 0: reset to the measured yaw
    fc.step(10, (0.0, 0.0, 1.0, 45.0), HOVER, ZERO, (0.0, 0.0, 20.0), ZERO)
    assert fc.attitude_setpoint[2] == 45.0
    assert fc.control[2] < 0  # yaw error +25° → yaw-rate PID > 0 → control.yaw < 0


def _flight(fc: FirmwareController, ticks: int, start: int = 1,
            setpoint: Setpoint | None = SP, rng_seed: int = 0) -> list[tuple[Any, ...]]:
    rng = random.Random(rng_seed)
    out = []
    for t in range(start, start + ticks):
        pos = (-0.2 + rng.uniform(-0.01, 0.01), 0.1, 0.8 + rng.uniform(-0.01, 0.01))
        att = (rng.uniform(-2, 2), rng.uniform(-2, 2), 5.0 + rng.uniform(-1, 1))
        gyro = (rng.uniform(-20, 20), rng.uniform(-20, 20), rng.uniform(-5, 5))
        vel = (rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1))
        out.append((fc.step(t, setpoint, pos, vel, att, gyro), fc.control, fc.thrust,
                    fc.attitude_setpoint, fc.rate_setpoint, fc.velocity_setpoint))
    return out


@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_thrust_zero_resets_all_pids(variant: str) -> None:
    fc = FirmwareController(variant, gyro_lpf_hz=0.0)
    _flight(fc, 300)
    assert fc._pos.pid_vz.integ != 0.0 and fc._att.pid_roll_rate.integ != 0.0
    fc.step(301, None, HOVER, ZERO, ZERO, ZERO)
    fc.step(302, None, HOVER, ZERO, ZERO, ZERO)  # attitude tick: thrust override 0 → reset
    att = fc._att
    pids = (fc._pos.pid_x, fc._pos.pid_y, fc._pos.pid_z, fc._pos.pid_vx, fc._pos.pid_vy,
            fc._pos.pid_vz, att.pid_roll, att.pid_pitch, att.pid_yaw, att.pid_roll_rate,
            att.pid_pitch_rate, att.pid_yaw_rate)
    assert len(pids) == 12
    assert all(p.integ == 0.0 for p in pids)
    # Black box: back on the setpoint, the controller flies exactly like a fresh one.
    # (Telemetry of stages that have not run yet still shows the old values, as the
    # firmware's log variables would, so compare it from the first position tick, 320, on.)
    fresh = FirmwareController(variant, gyro_lpf_hz=0.0)
    again = _flight(fc, 200, start=311, rng_seed=9)
    reference = _flight(fresh, 200, start=311, rng_seed=9)
    assert [r[:3] for r in again] == [r[:3] for r in reference]
    assert again[9:] == reference[9:]


def test_2026_reinitialise_sets_roll_pitch_setpoint_to_current_attitude() -> None:
    new = FirmwareController("2026.08")
    old = FirmwareController("2021.06")
    for fc in (new, old):
        for t in range(1, 8):
            fc.step(t, SP, HOVER, ZERO, (5.0, -3.0, 0.0), ZERO)
    assert new.attitude_setpoint[:2] == (5.0, -3.0)
    assert new.rate_setpoint[:2] == (0.0, 0.0)  # attitude error 0 on the attitude ticks
    assert old.attitude_setpoint[:2] == (0.0, 0.0)
    assert old.rate_setpoint[0] == pytest.approx(6 * -5.0 + 3 * -5.0 * 0.002)


def test_2026_mode_change_reinitialises_even_on_odd_tick() -> None:
    for variant, cleared in (("2026.08", True), ("2021.06", False)):
        fc = FirmwareController(variant, gyro_lpf_hz=0.0)
        _flight(fc, 100)
        integ = fc._att.pid_roll_rate.integ
        assert integ != 0.0 and fc.thrust != 0.0
        m = fc.motors
        assert fc.step(101, None, HOVER, ZERO, ZERO, ZERO) == m  # odd: thrust still set
        assert bool(fc._att.pid_roll_rate.integ == 0.0) is cleared
        assert bool(fc._pos.pid_vz.integ == 0.0) is cleared
        assert fc.step(102, None, HOVER, ZERO, ZERO, ZERO) == (0, 0, 0, 0)


def test_2021_reset_gives_kick_on_return_2026_does_not() -> None:
    # Plan-B style gains with kd on x: after a None gap the 2021 position PID sees e/dt.
    params = {"posCtlPid.xKd": 0.1}
    for variant, expect_kick in (("2021.06", True), ("2026.08", False)):
        fc = FirmwareController(variant, params=params)
        for t in range(1, 10):
            fc.step(t, SP, (-0.1, 0.0, 1.0), ZERO, ZERO, ZERO)
        fc.step(10, SP, (-0.1, 0.0, 1.0), ZERO, ZERO, ZERO)
        vx = fc.velocity_setpoint[0]
        # D on error (2021): 0.1·b0·0.1/0.01 ≈ 0.2066 on top of kp·e = 0.2
        assert (vx > 0.3) is expect_kick
        assert vx == pytest.approx(0.2 + (0.1 * 0.2065721 * 10.0 if expect_kick else 0.0),
                                   abs=1e-6)


# ---- determinism, reset(), recorded outputs ----

@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_same_inputs_same_outputs_after_reset(variant: str) -> None:
    fc = FirmwareController(variant, params={"posCtlPid.xKd": -0.05, "posCtlPid.zKd": 0.05})
    first = _flight(fc, 500, rng_seed=3)
    fc.reset()
    assert fc.motors == (0, 0, 0, 0) and fc.thrust == 0.0 and fc.control == (0, 0, 0)
    assert fc.gyro_filtered == ZERO and fc.velocity_setpoint == ZERO
    assert _flight(fc, 500, rng_seed=3) == first
    other = FirmwareController(variant, params={"posCtlPid.xKd": -0.05, "posCtlPid.zKd": 0.05})
    assert _flight(other, 500, rng_seed=3) == first


def _random_inputs(n: int, seed: int) -> Inputs:
    """Smooth-ish random inputs with gaps without setpoint and yaw crossing ±180°."""
    rng = random.Random(seed)
    out: Inputs = []
    yaw = 170.0
    for k in range(n):
        yaw += rng.uniform(-1.0, 2.0)
        if yaw > 180.0:
            yaw -= 360.0
        gap = 300 <= k < 340 or 1201 <= k < 1204 or k == 777
        sp = None if gap else (0.5 * math.sin(k / 300), -0.3, 1.0 + 0.2 * math.cos(k / 200),
                               rng.choice([175.0, -175.0, 0.0]) if k % 400 == 0 else 179.0)
        out.append((sp, (rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0, 2)),
                    (rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)),
                    (rng.uniform(-20, 20), rng.uniform(-20, 20), yaw),
                    (rng.uniform(-300, 300), rng.uniform(-300, 300), rng.uniform(-100, 100))))
    return out


def _load_recorder() -> Any:
    path = Path(__file__).with_name("data") / "record_firmware_reference.py"
    spec = importlib.util.spec_from_file_location("record_firmware_reference", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


RECORDER = _load_recorder()
RECORDED = np.load(RECORDER.OUT)


def _bits(a: np.ndarray) -> np.ndarray:
    """Floats as their bit patterns, so −0.0 ≠ 0.0 and NaN == the same NaN."""
    if a.dtype.kind != "f":
        return a
    return a.view(np.int64 if a.dtype.itemsize == 8 else np.int32)


@pytest.mark.parametrize("scenario", RECORDER.SCENARIOS, ids=[s[0] for s in RECORDER.SCENARIOS])
def test_outputs_equal_recorded_outputs_bit_for_bit(scenario: tuple[Any, ...]) -> None:
    """Every telemetry value after every tick equals the one recorded from the float32
    controller (test/data/record_firmware_reference.py): rewriting the stages must keep
    the same floating-point operations in the same order. Both variants, gyro filter on and
    off, non-default gains on every stage, gaps without setpoint, yaw across ±180°,
    saturation, NaN/inf inputs."""
    name, variant, lpf, params, seed, n, nonfinite = scenario
    inputs = RECORDER.random_inputs(n, seed, nonfinite)
    assert RECORDER.inputs_digest(inputs) == str(RECORDED[f"{name}/inputs_sha256"])
    got = RECORDER.replay(variant, lpf, params, inputs)
    for key, value in got.items():
        want = RECORDED[f"{name}/{key}"]
        assert value.shape == want.shape, key
        diff = np.flatnonzero((_bits(value) != _bits(want)).any(axis=1))
        assert diff.size == 0, (f"{key} differs first at firmware tick {diff[0] + 1}: "
                                f"{value[diff[0]]} != {want[diff[0]]}")
    assert (got["motors"] != 0).any()


VECTORS = Path(os.environ.get("CRAZYFLIE_SIL_VECTORS", "/work/shared/spec/vectors"))
needs_vectors = pytest.mark.skipif(not (VECTORS / "replay.py").is_file(),
                                   reason="firmware vectors absent")


def _vector_controller(variant: str, pos_gains: Any) -> FirmwareController:
    """A fresh controller with an episode's posCtlPid gains (the float32 values in effect),
    the gyro straight into controllerPid as the harness fed it (no driver filter)."""
    params = {f"posCtlPid.{ax}{name}": float(pos_gains[i][k])
              for i, ax in enumerate("xyz") for k, name in enumerate(("Kp", "Ki", "Kd"))}
    return FirmwareController(variant, params, gyro_lpf_hz=0.0)


@needs_vectors
@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_real_firmware_vectors_every_pwm_equal(variant: str) -> None:
    """The vectors recorded from the compiled firmware (spec/vectors/README.md) through the
    harness, a fresh controller per episode: with float32 sin/cos/tan as rounded doubles
    (``libm='f64round'``) every PWM of every tick equals the firmware's."""
    sys.path.insert(0, str(VECTORS))
    try:
        import replay  # type: ignore[import-not-found]
    finally:
        sys.path.remove(str(VECTORS))

    def factory(gains: dict[str, Any]) -> Any:
        pos = [[gains["pos"][ax][k] for k in ("kp", "ki", "kd")] for ax in "xyz"]
        fc = _vector_controller(gains["variant"], pos)
        return lambda _g, tick, sp, pos, vel, att, gyro: fc.step(tick, sp, pos, vel, att, gyro)

    res = replay.compare(None, str(VECTORS / f"public_{variant}.npz"), factory=factory,
                         libm="f64round")
    assert res.details["n_ticks"] == 30000
    assert res.first_mismatch is None
    assert res.frac_equal == 1.0
    assert res.max_abs_diff == 0.0


def _glibc_float_functions() -> dict[str, Any]:
    """glibc's own ``sinf``/``cosf``/``tanf`` (ctypes), as the oracle that recorded the
    vectors called them."""
    libm = ctypes.CDLL(ctypes.util.find_library("m"))
    out = {}
    for name in ("sinf", "cosf", "tanf"):
        fn = getattr(libm, name)
        fn.restype = ctypes.c_float
        fn.argtypes = [ctypes.c_float]
        out[name] = lambda x, fn=fn: np.float32(fn(float(x)))
    return out


@needs_vectors
@pytest.mark.slow  # 60 000 ticks through the Python reference
@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_real_firmware_vectors_internals_equal(variant: str,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    """The firmware's internal values after every tick equal the recorded ones, bit for bit:
    control (thrust and the int16 roll/pitch/yaw), attitudeDesired, rateDesired,
    actuatorThrust, the velocity PIDs' desired values and (2026.08) the uncapped motors,
    and the PWMs of the default ``libm='glibc'`` reference. The oracle recorded them with
    glibc's float32 ``sinf``/``cosf``/``tanf``, so the emulation calls those here instead
    of its rounded doubles (the vectors' README, "libm")."""
    glibc = _glibc_float_functions()
    for module in (position_controller, lpf2p):
        for name, fn in glibc.items():
            if hasattr(module, name):
                monkeypatch.setattr(module, name, fn)
    with np.load(VECTORS / f"public_{variant}.npz", allow_pickle=False) as z:
        data = {k: z[k] for k in z.files}
    assert str(data["variant"]) == variant
    keys = ("setpoint", "position", "velocity", "attitude", "gyro")
    names = ("pwm", "control", "attitude_desired", "rate_desired", "actuator_thrust",
             "velocity_setpoint") + (("motor_uncapped",) if variant == "2026.08" else ())
    n_ep, n_t = data["pwm"].shape[:2]
    for e in range(n_ep):
        fc = _vector_controller(variant, data["pos_gains"][e])
        inputs = [data[k][e].astype(np.float64).tolist() for k in keys]
        got = {name: np.empty(data[name][e].shape, data[name].dtype) for name in names}
        for i, tick in enumerate(data["tick"].tolist()):
            sp, pos, vel, att, gyro = (v[i] for v in inputs)
            got["pwm"][i] = fc.step(tick, tuple(sp), tuple(pos), tuple(vel), tuple(att),
                                    tuple(gyro))
            got["control"][i] = (fc.thrust, *fc.control)
            got["attitude_desired"][i] = fc.attitude_setpoint
            got["rate_desired"][i] = fc.rate_setpoint
            got["actuator_thrust"][i] = fc.thrust
            got["velocity_setpoint"][i] = fc.velocity_desired
            if "motor_uncapped" in got:
                got["motor_uncapped"][i] = mix_legacy(fc.thrust, *fc.control)
        for name in names:
            want = data[name][e]
            bad = np.flatnonzero((_bits(got[name]) != _bits(want)).any(axis=-1))
            assert bad.size == 0, (f"episode {e} {name}: first differs at tick {bad[0] + 1}: "
                                   f"{got[name][bad[0]]} != {want[bad[0]]}")


def test_motors_are_uint16_ints_under_saturation() -> None:
    fc = FirmwareController("2026.08")
    for k, (sp, pos, vel, att, gyro) in enumerate(_random_inputs(400, 2)):
        m = fc.step(k + 1, sp, pos, vel, att, gyro)
        assert len(m) == 4 and all(type(x) is int and 0 <= x <= 65535 for x in m)
        assert all(type(c) is int and -32767 <= c <= 32767 for c in fc.control)


def test_velocity_setpoint_reported_in_world_frame_2026() -> None:
    for variant in ("2021.06", "2026.08"):
        fc = run(variant, position=(-0.1, 0.05, 1.0), attitude=(0.0, 0.0, 90.0))
        assert fc.velocity_setpoint == pytest.approx((0.2, -0.1, 0.0), abs=1e-7)  # float32


def test_telemetry_is_read_only() -> None:
    fc = FirmwareController()
    for name in ("velocity_setpoint", "attitude_setpoint", "rate_setpoint", "thrust", "control",
                 "motors", "gyro_filtered", "params"):
        with pytest.raises(AttributeError):
            setattr(fc, name, None)
    assert fc.variant == "2026.08"
