"""stabilizer.c's loop as Stabilizer: commands of COMMANDS.md through the firmware's setpoint path
(high-level commander, commander priorities and watchdogs, 2026.08's supervisor) into the
controller, closed around the project's plant where the drone has to fly."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crazyflie_sil.config import load_config
from crazyflie_sil.firmware.cfloat import f32
from crazyflie_sil.firmware.commander import SupervisorState
from crazyflie_sil.firmware.high_level_commander import firmware_time
from crazyflie_sil.firmware.planner import PlannerState
from crazyflie_sil.firmware.pptraj import PiecewiseTraj, Poly4d, degrees, piecewise_eval
from crazyflie_sil.firmware.setpoint import Mode, Setpoint, null_setpoint
from crazyflie_sil.firmware.stabilizer import (
    COMMAND_NAMES,
    CommandEvent,
    Stabilizer,
    hl_time,
    setpoint_fields,
)
from crazyflie_sil.model.frames import quat_to_euler
from crazyflie_sil.model.plant import Plant

VARIANTS = ("2021.06", "2026.08")
A, V, D = Mode.ABS, Mode.VELOCITY, Mode.DISABLE
_DEG = 180.0 / math.pi
GROUND = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
"""A state estimate at rest on the ground (position, velocity, attitude, gyro)."""
T0 = 2500
"""Start of the high-level tests (ms): after 2021.06's 2000 ms watchdog on the boot setpoint."""


class Loop:
    """The stabilizer closed around the plant at 1 ms plant steps (one firmware tick each), with
    the ground truth as the state estimate in the firmware's units (as sim/onboard.py)."""

    def __init__(self, variant: str, **params: float) -> None:
        cfg = load_config("lab4", variant, 0, {"vehicle.dt": 0.001})
        self.plant = Plant(cfg.vehicle)
        self.stab = Stabilizer(variant, {**cfg.firmware_params, **params}, cfg.gyro_lpf_hz)
        self.tick = 0

    def estimate(self):
        plant = self.plant
        w, x, y, z = plant.quaternion
        roll, pitch, yaw = quat_to_euler(w, x, y, z)
        p, q, r = plant.omega
        return (plant.position, plant.velocity, (roll * _DEG, -pitch * _DEG, yaw * _DEG),
                (p * _DEG, q * _DEG, r * _DEG))

    def send(self, name: str, **kwargs) -> bool:
        """A command arriving now: after the last tick, before the next."""
        return self.stab.command(name, kwargs, now_ms=self.tick)

    def run(self, until: int, each=None):
        """Run ticks up to ``until``; ``each(loop)`` after every tick."""
        while self.tick < until:
            self.tick += 1
            motors = self.stab.step(self.tick, *self.estimate())
            self.plant.step(motors)
            assert self.plant.crashed is None, self.plant.crashed
            if each is not None:
                each(self)


def same_fields(a: Setpoint, b: Setpoint) -> bool:
    return all(getattr(a, f) == getattr(b, f) for f in Setpoint.__slots__ if f != "timestamp")


def is_null(sp: Setpoint) -> bool:
    return same_fields(sp, null_setpoint())


def modes(sp: Setpoint) -> dict[str, Mode]:
    return {k.split(".")[1]: Mode(v) for k, v in setpoint_fields(sp).items()
            if k.startswith("mode.")}


# ---------------------------------------------------------------- time


def test_the_high_level_time_is_the_tick_count_in_microseconds_over_1e6() -> None:
    for n in (0, 1, 10, 2500, 123457, 3_600_000):
        assert hl_time(n) == firmware_time(n * 1000) == np.float32(n * 1000 / 1e6)
    stab = Stabilizer("2026.08")
    for tick in range(1, 11):
        stab.step(tick, *GROUND)
    assert stab.takeoff(1.0, 2.0, now_ms=10)
    assert stab.planner.t_begin == float(f32(0.01))


def test_ticks_are_consecutive_and_time_does_not_go_backwards() -> None:
    stab = Stabilizer("2026.08")
    stab.send_stop_setpoint(now_ms=0)
    stab.step(1, *GROUND)
    with pytest.raises(ValueError, match="^tick: "):
        stab.step(3, *GROUND)
    stab.step(2, *GROUND)
    with pytest.raises(ValueError, match="^now_ms: "):
        stab.send_stop_setpoint(now_ms=1)
    stab.send_stop_setpoint(now_ms=3)  # the same millisecond as the next tick
    with pytest.raises(ValueError, match="^now_ms: "):
        stab.send_stop_setpoint(now_ms=2)
    stab.step(3, *GROUND)
    stab.send_stop_setpoint(now_ms=5)
    with pytest.raises(ValueError, match="^tick: "):
        stab.step(4, *GROUND)  # a command already arrived at 5 ms


# ---------------------------------------------------------------- no command


@pytest.mark.parametrize("variant", VARIANTS)
def test_with_no_command_the_motors_stay_off(variant: str) -> None:
    stab = Stabilizer(variant)
    for tick in range(1, 4001):
        assert stab.step(tick, *GROUND) == (0, 0, 0, 0)
        sp = stab.setpoint
        if variant == "2026.08":
            assert is_null(sp)
            # the IDLE high-level commander sends the null setpoint from the first 100 Hz tick
            assert stab.source == ("boot" if tick < 10 else "high_level")
            assert stab.priority_name == ("DISABLE" if tick < 10 else "HIGHLEVEL")
            assert stab.override == "none"
            assert stab.supervisor_state == SupervisorState.READY_TO_FLY
        else:
            # the boot null setpoint ages through commanderGetSetpoint's watchdog
            assert stab.source == "boot"
            assert stab.override == ("none" if tick <= 500 else
                                     "level_out" if tick <= 2000 else "null")
            assert stab.supervisor_state is None
            if stab.override == "level_out":  # roll/pitch 0 absolute, yaw rate 0, thrust 0
                assert sp.thrust == 0 and modes(sp)["z"] == D and modes(sp)["roll"] == A
            else:
                assert is_null(sp)
    assert stab.planner.state == PlannerState.IDLE
    assert stab.drain_events() == []


# ---------------------------------------------------------------- a whole flight


@pytest.mark.slow  # a closed-loop flight in Python: seconds
@pytest.mark.parametrize("variant", VARIANTS)
def test_takeoff_hover_go_to_land_stop(variant: str) -> None:
    loop = Loop(variant)
    stab = loop.stab
    loop.run(T0)
    assert stab.motors == (0, 0, 0, 0)
    assert loop.send("takeoff", absolute_height_m=1.0, duration_s=2.0)
    heights: list[float] = []
    loop.run(T0 + 2000)
    assert 0.85 < loop.plant.position[2] < 1.15
    loop.run(T0 + 4000, lambda lp: heights.append(lp.plant.position[2]))
    assert min(heights) > 0.9 and max(heights) < 1.1, (min(heights), max(heights))
    x, y, _ = loop.plant.position
    assert abs(x) < 0.05 and abs(y) < 0.05
    assert stab.setpoint.position[2] == f32(1.0)  # the plan's end, held

    assert loop.send("go_to", x=0.5, y=-0.3, z=1.2, yaw=0.0, duration_s=2.0)
    loop.run(T0 + 8000)
    x, y, z = loop.plant.position
    assert abs(x - 0.5) < 0.08 and abs(y + 0.3) < 0.08 and abs(z - 1.2) < 0.1, (x, y, z)

    assert loop.send("land", absolute_height_m=0.0, duration_s=2.5)
    assert stab.planner.state == PlannerState.LANDING
    loop.run(T0 + 11000)
    assert stab.planner.state == PlannerState.IDLE  # the landing's end
    assert loop.send("stop")
    motors: list[tuple[int, int, int, int]] = []
    loop.run(T0 + 12000, lambda lp: motors.append(lp.stab.motors))
    assert set(motors) == {(0, 0, 0, 0)}
    assert is_null(stab.setpoint)
    assert loop.plant.on_ground
    assert loop.plant.velocity == (0.0, 0.0, 0.0)
    x, y, z = loop.plant.position
    assert z == 0.0 and abs(x - 0.5) < 0.08 and abs(y + 0.3) < 0.08
    names = [(e.name, e.accepted) for e in stab.drain_events()]
    assert names == [("takeoff", True), ("go_to", True), ("land", True), ("stop", True)]


def test_the_high_level_setpoint_reaches_the_controller_on_100_hz_ticks_2026() -> None:
    stab = Stabilizer("2026.08")
    for tick in range(1, 2501):
        stab.step(tick, *GROUND)
    stab.takeoff(1.0, 2.0, now_ms=2500)
    for tick in range(2501, 2510):
        stab.step(tick, *GROUND)
        assert is_null(stab.setpoint)  # the IDLE commander's null of tick 2500
    stab.step(2510, *GROUND)
    sp = stab.setpoint
    assert modes(sp) == {"x": A, "y": A, "z": A, "roll": D, "pitch": D, "yaw": A, "quat": D}
    assert sp.timestamp == 2510
    assert 0.0 < sp.position[2] < 0.001  # 10 ms into a 2 s takeoff
    for tick in range(2511, 2520):
        stab.step(tick, *GROUND)
        assert stab.setpoint is sp
    stab.step(2520, *GROUND)
    assert stab.setpoint.position[2] > sp.position[2]


def test_2021_high_level_commander_only_after_the_boot_setpoint_times_out() -> None:
    """2021.06 consults the high-level commander once the stored setpoint is > 2000 ms old: at
    boot that is the null setpoint of tick 0, so a takeoff at 0 flies from tick 2001."""
    stab = Stabilizer("2021.06")
    assert stab.takeoff(1.0, 2.0, now_ms=0)
    for tick in range(1, 2001):
        stab.step(tick, *GROUND)
        assert stab.override in ("none", "level_out") and stab.motors == (0, 0, 0, 0)
    stab.step(2001, *GROUND)
    assert stab.override == "high_level"
    assert stab.setpoint.position[2] == f32(1.0)  # the 2 s plan is already over
    assert modes(stab.setpoint)["z"] == A


def test_2021_without_en_high_level_plans_never_fly() -> None:
    stab = Stabilizer("2021.06", {"commander.enHighLevel": 0})
    assert stab.takeoff(1.0, 2.0, now_ms=0)
    assert "enHighLevel" in stab.drain_events()[0].reason
    for tick in range(1, 3001):
        assert stab.step(tick, *GROUND) == (0, 0, 0, 0)
    assert stab.planner.state == PlannerState.FLYING and stab.override == "null"
    with pytest.raises(ValueError, match=r"^commander\.enHighLevel: "):
        Stabilizer("2026.08", {"commander.enHighLevel": 1})


# ---------------------------------------------------------------- the watchdog


def _hover_then_gap(variant: str):
    """Hover packets at 10 Hz for 0…3000 ms (z 0.5 m), then nothing: per tick, what the
    controller got, the motors, the override and the supervisor state."""
    loop = Loop(variant)
    record: dict[int, tuple] = {}

    def each(lp: Loop) -> None:
        s = lp.stab
        record[lp.tick] = (s.setpoint, s.motors, s.override, s.supervisor_state,
                           s.priority_name, lp.plant.position[2])

    while loop.tick < 3000:
        if loop.tick % 100 == 0:
            assert loop.send("send_hover_setpoint", vx=0.0, vy=0.0, yawrate=0.0, zdistance=0.5)
        loop.run(loop.tick + 100, each)
    assert loop.send("send_hover_setpoint", vx=0.0, vy=0.0, yawrate=0.0, zdistance=0.5)
    loop.run(5100, each)
    return loop, record


LEVELLED = {"x": D, "y": D, "z": A, "roll": A, "pitch": A, "yaw": V, "quat": D}
HOVER = {"x": V, "y": V, "z": A, "roll": D, "pitch": D, "yaw": V, "quat": D}


def test_hover_stream_gap_levels_out_then_shuts_down_and_locks_2026() -> None:
    """Last packet at 3000 ms; the supervisor looks at 25 Hz (ticks divisible by 40): the first
    look at an age > 500 ms is tick 3520, at > 2000 ms tick 5040; Locked one look later."""
    loop, rec = _hover_then_gap("2026.08")
    for tick in range(2990, 3520):
        sp, motors, override, sup, prio, _ = rec[tick]
        assert override == "none" and sup == SupervisorState.FLYING and prio == "CRTP"
        assert modes(sp) == HOVER and min(motors) > 0
    for tick in range(3520, 5040):
        sp, motors, override, sup, prio, z = rec[tick]
        assert override == "level_out" and sup == SupervisorState.WARNING_LEVEL_OUT
        assert modes(sp) == LEVELLED and sp.position[2] == f32(0.5) and sp.attitude[:2] == (0, 0)
        assert sp.attitude_rate[2] == 0 and min(motors) > 0 and prio == "CRTP"
    assert abs(rec[5039][5] - 0.5) < 0.1  # still hovering, level, at its height
    for tick in range(5040, 5100):
        sp, motors, override, sup, prio, _ = rec[tick]
        assert override == "null" and is_null(sp) and sp.timestamp == 0
        assert motors == (0, 0, 0, 0)
        assert sup == (SupervisorState.EXCEPT_FREE_FALL if tick < 5080 else
                       SupervisorState.LOCKED)
    stab = loop.stab
    assert not stab.can_fly and not stab.motors_allowed
    # locked until a reboot: streaming is accepted by the commander but the motors stay off,
    # the high-level commander is blocked
    assert loop.send("send_hover_setpoint", vx=0.0, vy=0.0, yawrate=0.0, zdistance=0.5)
    assert not loop.send("takeoff", absolute_height_m=1.0, duration_s=2.0)
    assert "EBUSY" in stab.drain_events()[-1].reason
    motors: list[tuple[int, int, int, int]] = []
    loop.run(6000, lambda lp: motors.append(lp.stab.motors))
    assert set(motors) == {(0, 0, 0, 0)} and loop.plant.on_ground


def test_hover_stream_gap_levels_out_then_stops_2021() -> None:
    """2021.06: commanderGetSetpoint checks the age every tick — levelled out from 501 ms
    (priority DISABLE), the null setpoint from 2001 ms; no lock: the next packet flies."""
    loop, rec = _hover_then_gap("2021.06")
    for tick in range(2990, 3501):
        sp, motors, override, _, prio, _ = rec[tick]
        assert override == "none" and modes(sp) == HOVER and min(motors) > 0 and prio == "CRTP"
    for tick in range(3501, 5001):
        sp, motors, override, _, prio, _ = rec[tick]
        assert override == "level_out" and modes(sp) == LEVELLED and prio == "DISABLE"
        assert sp.position[2] == f32(0.5) and min(motors) > 0
    # tick 5001 is odd: the controller's stages run on even ticks, so power distribution
    # still mixes the last thrust; the null setpoint's thrust 0 takes effect at 5002
    assert rec[5001][2] == "null" and is_null(rec[5001][0]) and rec[5001][1] == rec[5000][1]
    for tick in range(5002, 5101):
        sp, motors, override, _, _, _ = rec[tick]
        assert override == "null" and is_null(sp) and motors == (0, 0, 0, 0)
    loop.run(5500)
    assert loop.plant.on_ground and loop.stab.motors == (0, 0, 0, 0)
    assert loop.send("send_hover_setpoint", vx=0.0, vy=0.0, yawrate=0.0, zdistance=0.5)
    loop.run(5510)  # the position stage's first 100 Hz tick gives the thrust
    assert min(loop.stab.motors) > 0 and loop.stab.override == "none"
    loop.run(6500)
    assert loop.plant.position[2] > 0.2


# ---------------------------------------------------------------- priorities


@pytest.mark.parametrize("variant", VARIANTS)
def test_streaming_stops_the_high_level_commander_notify_and_land_hand_back(
        variant: str) -> None:
    loop = Loop(variant)
    stab = loop.stab
    loop.run(T0)
    loop.send("takeoff", absolute_height_m=1.0, duration_s=2.0)
    loop.run(T0 + 2500)
    assert stab.planner.state == PlannerState.FLYING and abs(loop.plant.position[2] - 1) < 0.15

    seen: list[tuple] = []
    start = loop.tick
    while loop.tick < start + 1000:
        loop.send("send_hover_setpoint", vx=0.0, vy=0.0, yawrate=0.0, zdistance=0.8)
        if loop.tick == start:
            assert stab.planner.state == PlannerState.IDLE  # crtpCommanderHighLevelStop
            assert stab.source == "send_hover_setpoint" and stab.priority_name == "CRTP"
        loop.run(loop.tick + 100, lambda lp: seen.append(
            (lp.stab.source, modes(lp.stab.setpoint), min(lp.stab.motors))))
    # the IDLE commander's null setpoints (2026.08: priority HIGHLEVEL < CRTP) are ignored
    assert all(src == "send_hover_setpoint" and m == HOVER and low > 0 for src, m, low in seen)
    assert abs(loop.plant.position[2] - 0.8) < 0.1
    # a takeoff now is planned but does not reach the controller while streaming goes on
    if variant == "2026.08":
        assert loop.send("takeoff", absolute_height_m=1.0, duration_s=2.0)
        assert "precedence" in stab.drain_events()[-1].reason
        loop.send("send_hover_setpoint", vx=0.0, vy=0.0, yawrate=0.0, zdistance=0.8)
        assert stab.planner.state == PlannerState.IDLE

    z_handover = loop.plant.position[2]
    assert loop.send("send_notify_setpoint_stop")
    assert loop.send("land", absolute_height_m=0.0, duration_s=2.0)
    first = loop.tick + (10 - loop.tick % 10 if variant == "2026.08" else 1)
    loop.run(first)
    assert stab.planner.state == PlannerState.LANDING
    if variant == "2026.08":
        assert stab.source == "high_level" and stab.priority_name == "HIGHLEVEL"
        assert stab.override == "none"
    else:
        assert stab.override == "high_level"
    sp = stab.setpoint
    assert modes(sp)["z"] == A and abs(float(sp.position[2]) - z_handover) < 0.01
    # 2021.06's high-level commander writes only its fields into the stored hover setpoint
    # (its body-frame velocity flag stays); 2026.08's comes in its own struct
    assert sp.velocity_body is (variant == "2021.06")
    loop.run(first + 3000)
    assert stab.planner.state == PlannerState.IDLE
    assert stab.motors == (0, 0, 0, 0) and loop.plant.on_ground


# ---------------------------------------------------------------- trajectories


def _rest_to_rest(a: float, b: float, duration: float) -> list[float]:
    """Ascending coefficients of a + (b − a)·(35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷), τ = t / duration."""
    d = b - a
    return [a, 0.0, 0.0, 0.0, 35 * d / duration**4, -84 * d / duration**5,
            70 * d / duration**6, -20 * d / duration**7]


def _plan_pieces() -> list[list[float]]:
    """Two 1.5 s pieces in the sequence plan's order [duration, x…, y…, z…, yaw…]: out to
    x = 0.4, y = −0.2, z = 1.1 turning 0.3 rad, and back to the hover point (0, 0, 1)."""
    out = []
    for (x0, x1), (y0, y1), (z0, z1), (w0, w1) in (
            ((0.0, 0.4), (0.0, -0.2), (1.0, 1.1), (0.0, 0.3)),
            ((0.4, 0.0), (-0.2, 0.0), (1.1, 1.0), (0.3, 0.0))):
        out.append([1.5] + _rest_to_rest(x0, x1, 1.5) + _rest_to_rest(y0, y1, 1.5)
                   + _rest_to_rest(z0, z1, 1.5) + _rest_to_rest(w0, w1, 1.5))
    return out


@pytest.mark.slow  # a closed-loop flight in Python: seconds
@pytest.mark.parametrize("variant", VARIANTS)
def test_uploaded_trajectory_is_flown_as_evaluated_at_the_tick_time(variant: str) -> None:
    loop = Loop(variant)
    stab = loop.stab
    loop.run(T0)
    loop.send("takeoff", absolute_height_m=1.0, duration_s=2.0)
    loop.run(T0 + 3000)
    pieces = _plan_pieces()
    assert loop.send("upload_trajectory", trajectory_id=3, pieces=pieces)
    start = loop.tick
    assert loop.send("start_trajectory", trajectory_id=3)
    view = stab.planner
    assert view.plan == "trajectory" and view.trajectory_id == 3
    assert view.t_begin == float(hl_time(start)) and view.duration == pytest.approx(3.0)

    # the reference: the same pieces in the firmware's memory order, evaluated independently
    ref = PiecewiseTraj([Poly4d.from_floats(p[1:] + p[:1]) for p in pieces],
                        t_begin=hl_time(start), timescale=f32(1.0))
    divider = 10 if variant == "2026.08" else 1
    errors: list[float] = []
    last_written: list[Setpoint] = []

    def each(lp: Loop) -> None:
        sp = lp.stab.setpoint
        if lp.tick % divider == 0:
            ev = piecewise_eval(ref, hl_time(lp.tick))
            assert sp.position == ev.pos and sp.velocity == ev.vel
            assert sp.acceleration == ev.acc and sp.attitude[2] == degrees(ev.yaw)
            assert sp.attitude_rate == tuple(degrees(w) for w in ev.omega)
            assert modes(sp) == {"x": A, "y": A, "z": A, "roll": D, "pitch": D, "yaw": A,
                                 "quat": D}
            last_written[:] = [sp]
        elif last_written:
            assert same_fields(sp, last_written[0])  # the nine ticks in between reuse it
        errors.append(math.dist(lp.plant.position, tuple(map(float, sp.position))))

    loop.run(start + 750, each)
    # half way through the first piece: the plan's own numbers (double precision, float32 tol)
    t = float(hl_time(start + 750)) - float(hl_time(start))
    tau = t / 1.5
    s = 35 * tau**4 - 84 * tau**5 + 70 * tau**6 - 20 * tau**7
    assert (start + 750) % 10 == 0  # a 100 Hz tick: both variants evaluated it now
    assert float(stab.setpoint.position[0]) == pytest.approx(0.4 * s, abs=1e-5)
    assert float(stab.setpoint.position[1]) == pytest.approx(-0.2 * s, abs=1e-5)
    assert float(stab.setpoint.position[2]) == pytest.approx(1.0 + 0.1 * s, abs=1e-5)
    assert float(stab.setpoint.attitude[2]) == pytest.approx(math.degrees(0.3 * s), abs=1e-3)
    far: list[tuple[float, float, float]] = []
    loop.run(start + 4000, lambda lp: (each(lp), far.append(lp.plant.position)))
    # the PID position loop lags a moving setpoint (no velocity feed-forward by default)
    assert max(errors) < 0.35, max(errors)
    assert max(p[0] for p in far) > 0.3 and min(p[1] for p in far) < -0.12
    x, y, z = loop.plant.position
    assert abs(x) < 0.05 and abs(y) < 0.05 and abs(z - 1.0) < 0.1
    end = tuple(map(float, stab.setpoint.position))  # the end, held (float32 polynomials)
    assert end == pytest.approx((0.0, 0.0, 1.0), abs=1e-5)
    assert stab.setpoint.velocity == (0.0, 0.0, 0.0)


# ---------------------------------------------------------------- legacy thrust lock


@pytest.mark.parametrize("variant", VARIANTS)
def test_legacy_setpoint_thrust_is_locked_until_a_zero_arrives(variant: str) -> None:
    stab = Stabilizer(variant)
    tick = 0

    def run(n: int) -> None:
        nonlocal tick
        for _ in range(n):
            tick += 1
            stab.step(tick, *GROUND)

    run(100)
    assert stab.send_setpoint(0.0, 0.0, 0.0, 40000, now_ms=tick)
    assert "thrust locked" in stab.drain_events()[0].reason
    run(20)
    assert stab.setpoint.thrust == 0 and stab.motors == (0, 0, 0, 0)
    assert modes(stab.setpoint)["z"] == D and stab.source == "send_setpoint"
    stab.send_setpoint(0.0, 0.0, 0.0, 0, now_ms=tick)  # unlock
    run(20)
    stab.send_setpoint(0.0, 0.0, 0.0, 40000, now_ms=tick)
    assert stab.drain_events()[-1].reason == ""
    run(20)
    assert stab.setpoint.thrust == 40000 and min(stab.motors) > 30000
    # 600 ms without packets: 2021.06's watchdog reset the priority to DISABLE, and a packet
    # arriving then locks the thrust again; 2026.08 keeps the priority CRTP
    run(600)
    stab.send_setpoint(0.0, 0.0, 0.0, 40000, now_ms=tick)
    run(20)
    if variant == "2021.06":
        assert stab.setpoint.thrust == 0 and stab.motors == (0, 0, 0, 0)
    else:
        assert stab.setpoint.thrust == 40000 and min(stab.motors) > 30000


# ---------------------------------------------------------------- group masks


def test_group_masks_select_the_high_level_commands() -> None:
    stab = Stabilizer("2026.08")
    stab.step(1, *GROUND)
    assert stab.set_group_mask(0b0101, now_ms=1)
    assert not stab.takeoff(1.0, 2.0, group_mask=0b0010, now_ms=1)
    assert stab.planner.state == PlannerState.IDLE
    assert stab.takeoff(1.0, 2.0, group_mask=0b0110, now_ms=1)
    assert stab.planner.state == PlannerState.FLYING
    assert not stab.stop(group_mask=0b1000, now_ms=1)
    assert stab.planner.state == PlannerState.FLYING
    assert stab.stop(now_ms=1)  # 0: all groups
    assert stab.planner.state == PlannerState.IDLE
    events = stab.drain_events()
    assert [e.accepted for e in events] == [True, False, True, False, True]
    assert events[1].reason.startswith("group_mask: ")


# ---------------------------------------------------------------- refusals


BAD = [
    ("takeoff", {"absolute_height_m": 1.0, "duration_s": -1.0}, "duration_s"),
    ("takeoff", {"absolute_height_m": math.nan, "duration_s": 2.0}, "absolute_height_m"),
    ("takeoff", {"absolute_height_m": 1.0, "duration_s": 2.0, "group_mask": 256}, "group_mask"),
    ("takeoff", {"absolute_height_m": 1.0, "duration_s": 2.0, "yaw": "north"}, "yaw"),
    ("land", {"absolute_height_m": 1e39, "duration_s": 2.0}, "absolute_height_m"),
    ("go_to", {"x": 0, "y": 0, "z": 1, "yaw": 0, "duration_s": 0.0}, "duration_s"),
    ("go_to", {"x": 0, "y": math.inf, "z": 1, "yaw": 0, "duration_s": 1.0}, "y"),
    ("go_to", {"x": 0, "y": 0, "z": 1, "yaw": 0, "duration_s": 1.0, "relative": 2}, "relative"),
    ("stop", {"group_mask": -1}, "group_mask"),
    ("set_group_mask", {"group_mask": 1.5}, "group_mask"),
    ("upload_trajectory", {"trajectory_id": 256, "pieces": [[1.0] + [0.0] * 32]},
     "trajectory_id"),
    ("upload_trajectory", {"trajectory_id": 1, "pieces": [[1.0] + [0.0] * 31]}, "pieces"),
    ("upload_trajectory", {"trajectory_id": 1, "pieces": [[0.0] + [0.0] * 32]}, "pieces"),
    ("upload_trajectory", {"trajectory_id": 1, "pieces": []}, "pieces"),
    ("start_trajectory", {"trajectory_id": 1, "time_scale": 0.0}, "time_scale"),
    ("start_trajectory", {"trajectory_id": -1}, "trajectory_id"),
    ("send_setpoint", {"roll": 0, "pitch": 0, "yawrate": 0, "thrust": 70000}, "thrust"),
    ("send_setpoint", {"roll": math.nan, "pitch": 0, "yawrate": 0, "thrust": 0}, "roll"),
    ("send_notify_setpoint_stop", {"remain_valid_milliseconds": -5},
     "remain_valid_milliseconds"),
    ("send_velocity_world_setpoint", {"vx": 0, "vy": 0, "vz": None, "yawrate": 0}, "vz"),
    ("send_zdistance_setpoint", {"roll": 0, "pitch": 0, "yawrate": 0, "zdistance": math.nan},
     "zdistance"),
    ("send_hover_setpoint", {"vx": math.nan, "vy": 0, "yawrate": 0, "zdistance": 0.5}, "vx"),
    ("send_full_state_setpoint", {"pos": [0, 0], "vel": [0, 0, 0], "acc": [0, 0, 0],
                                  "orientation": [0, 0, 0, 1], "rollrate": 0,
                                  "pitchrate": 0, "yawrate": 0}, "pos"),
    ("send_full_state_setpoint", {"pos": [0, 0, 40.0], "vel": [0, 0, 0], "acc": [0, 0, 0],
                                  "orientation": [0, 0, 0, 1], "rollrate": 0,
                                  "pitchrate": 0, "yawrate": 0}, "pos"),
    ("send_full_state_setpoint", {"pos": [0, 0, 0], "vel": [0, 0, 0], "acc": [0, 0, 0],
                                  "orientation": [0, 0, 0], "rollrate": 0,
                                  "pitchrate": 0, "yawrate": 0}, "orientation"),
    ("send_full_state_setpoint", {"pos": [0, 0, 0], "vel": [0, 0, 0], "acc": [0, 0, 0],
                                  "orientation": [0, 0, 0, 1], "rollrate": 0,
                                  "pitchrate": 40.0, "yawrate": 0}, "pitchrate"),
    ("send_position_setpoint", {"x": 0, "y": 0, "z": 1, "yaw": math.inf}, "yaw"),
]


@pytest.mark.parametrize(("name", "kwargs", "field"), BAD,
                         ids=[f"{n}-{f}" for n, _, f in BAD])
def test_bad_arguments_raise_naming_the_field_and_are_logged(name, kwargs, field) -> None:
    stab = Stabilizer("2026.08")
    stab.step(1, *GROUND)
    with pytest.raises(ValueError) as info:
        getattr(stab, name)(**kwargs, now_ms=1)
    assert str(info.value).startswith(f"{field}: "), str(info.value)
    assert stab.drain_events() == [CommandEvent(1, name, False, str(info.value))]
    assert stab.planner.state == PlannerState.IDLE and stab.source == "boot"


def test_bad_now_ms_and_relative_yaw_on_2021() -> None:
    stab = Stabilizer("2021.06")
    with pytest.raises(ValueError, match="^now_ms: "):
        stab.stop(now_ms=-1)
    with pytest.raises(ValueError, match="^now_ms: "):
        stab.stop(now_ms=True)
    with pytest.raises(ValueError, match="^relative_yaw: "):
        stab.start_trajectory(0, relative=True, relative_yaw=True, now_ms=0)
    assert Stabilizer("2026.08").start_trajectory(0, relative=True, relative_yaw=True,
                                                  now_ms=0) is False  # undefined id


def test_the_command_dispatcher() -> None:
    stab = Stabilizer("2026.08")
    assert set(COMMAND_NAMES) <= set(dir(stab))
    assert stab.command("takeoff", {"absolute_height_m": 1.0, "duration_s": 2.0}, now_ms=0)
    with pytest.raises(ValueError, match="^name: "):
        stab.command("fly", {}, now_ms=0)
    with pytest.raises(ValueError, match="^kwargs: "):
        stab.command("land", {"height": 0.0, "duration_s": 2.0}, now_ms=0)
    with pytest.raises(ValueError, match="^kwargs: "):
        stab.command("stop", [], now_ms=0)  # type: ignore[arg-type]


@pytest.mark.parametrize("variant", VARIANTS)
def test_trajectory_memory_and_id_limits_are_refused(variant: str) -> None:
    stab = Stabilizer(variant)
    piece = [0.5] + [0.0] * 32
    n_ids = 31 if variant == "2026.08" else 10
    # 31 pieces of 132 bytes fill 4092 of the 4096 bytes; 32 do not fit
    assert stab.upload_trajectory(n_ids - 1, [piece] * 31, now_ms=0)
    assert stab.high_level_commander.is_trajectory_defined(n_ids - 1)
    assert not stab.upload_trajectory(0, [piece] * 32, now_ms=0)
    event = stab.drain_events()[-1]
    assert not event.accepted and event.reason.startswith("pieces: ") and "4096" in event.reason
    assert not stab.high_level_commander.is_trajectory_defined(0)
    # an id past the definitions: the memory is written, the definition refused
    assert not stab.upload_trajectory(n_ids, [piece], now_ms=0)
    assert stab.drain_events()[-1].reason.startswith("trajectory_id: ")
    assert not stab.start_trajectory(n_ids, now_ms=0)
    assert not stab.start_trajectory(0, now_ms=0)  # undefined
    assert stab.drain_events()[-1].reason.startswith("trajectory_id: ")
    assert stab.planner.state == PlannerState.IDLE
    assert stab.start_trajectory(n_ids - 1, now_ms=0)
    assert stab.planner.state == PlannerState.FLYING
    # every upload writes at offset 0 (cflib): the earlier trajectory's pieces are overwritten
    assert stab.upload_trajectory(1, [[2.0] + [0.0] * 32], now_ms=0)
    assert stab.drain_events()[-1].reason == (f"offset 0 is shared with trajectory {n_ids - 1}:"
                                              " their pieces are overwritten")
    if variant == "2021.06":
        # ids 10…30 exist only since 2024
        assert not stab.upload_trajectory(12, [piece], now_ms=0)
        assert "ENOEXEC" in stab.drain_events()[-1].reason


def test_planner_refusals_are_logged() -> None:
    stab = Stabilizer("2026.08")
    assert stab.takeoff(1.0, 2.0, now_ms=0)
    assert not stab.takeoff(1.0, 2.0, now_ms=0)  # not IDLE
    assert stab.land(0.0, 2.0, now_ms=0)
    assert not stab.land(0.0, 2.0, now_ms=0)  # already landing
    events = stab.drain_events()
    assert [e.accepted for e in events] == [True, False, True, False]
    assert events[1].reason.startswith("planner: ") and "FLYING" in events[1].reason
    assert events[3].reason == "planner: already landing"


def test_linear_go_to_is_smooth_on_2021() -> None:
    stab = Stabilizer("2021.06")
    assert stab.go_to(1.0, 0.0, 1.0, 0.0, 2.0, linear=True, now_ms=0)
    assert stab.drain_events()[-1].reason.startswith("linear: ")
    ev = stab.high_level_commander.planner.eval(f32(0.0))
    assert ev.vel == (0.0, 0.0, 0.0)  # a linear plan would start at 0.5 m/s


def test_setpoint_fields_flatten_every_field() -> None:
    sp = Setpoint(position=(1, 2, 3), velocity=(4, 5, 6), attitude=(7, 8, 9),
                  attitude_rate=(10, 11, 12), attitude_quaternion=(0, 0, 0, 1), thrust=5,
                  velocity_body=True, mode={"x": A, "yaw": V}, timestamp=42)
    fields = setpoint_fields(sp)
    assert fields["timestamp"] == 42 and fields["position.z"] == 3.0
    assert fields["attitude.pitch"] == 8.0 and fields["attitude_rate.yaw"] == 12.0
    assert fields["quaternion.w"] == 1.0 and fields["velocity_body"] is True
    assert fields["mode.x"] == 1 and fields["mode.yaw"] == 2 and fields["mode.z"] == 0
    assert len(fields) == 1 + 12 + 6 + 4 + 2 + 7
