"""The kernel's per-tick setpoint path (batch/kernel_commander.py) against the reference
Stabilizer's commander, in lockstep, bit for bit.

Two Stabilizers of one variant and parameters: A ticks its own commander (``Commander.tick``),
B only handles commands, its per-tick path being :func:`commander_tick` on the arrays (one
flight, ``j`` = 0; its output row 0 of a one-row array), with
:func:`store_state` before and :func:`load_state` after each command. Every tick compares the
setpoint the controller gets (every field's bits, NaN-aware), whether the motors may run, the
planner state, the priority, the supervisor and the high-level commander's last setpoint; at
every command the reference objects B got back from the arrays are compared with A's, and the
commands' results and log entries must be equal.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
import yaml

from crazyflie_sil.batch.kernel_commander import (
    C_HL_POS,
    C_HL_YAW,
    CI_BLOCKED,
    CI_PLANNER,
    CI_PRIORITY,
    CI_SUP_STATE,
    commander_tick,
    load_state,
    new_commander_state,
    store_state,
)
from crazyflie_sil.batch.kernel_layout import N_SP, SP_MODE, SP_VBODY
from crazyflie_sil.firmware.commander import SupervisorState
from crazyflie_sil.firmware.planner import PlannerState
from crazyflie_sil.firmware.stabilizer import Stabilizer, StateEstimate, setpoint_fields

pytestmark = pytest.mark.compiled

VARIANTS = ("2021.06", "2026.08")
ROOT = Path(__file__).resolve().parents[1]
FIGURE8 = yaml.safe_load((ROOT / "config/plans/figure8.yaml").read_text())[
    "sequence"][0]["upload_trajectory"]["pieces"]
IDLE = 6000
"""powerDist.idleThrust of the 2026.08 scenarios that give it (motors below it: not flying)."""
FLY = (41000, 40200, 39800, 40600)
LOW = (3000, 2500, 5900, 1000)   # below IDLE, above 0
OFF = (0, 0, 0, 0)

Commands = dict[int, list[tuple[str, dict]]]
Motors = list[tuple[int, tuple[int, int, int, int]]]


def _bits(values: np.ndarray) -> np.ndarray:
    return values.view(np.uint64)


def _same(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Element-wise: equal bit patterns, or both NaN."""
    return (_bits(a) == _bits(b)) | (np.isnan(a) & np.isnan(b))


def _f64(values) -> np.ndarray:
    return np.array([float(v) for v in values], dtype=np.float64)


def _estimates(n_ticks: int, seed: int) -> list[tuple[tuple[float, ...], ...]]:
    """A synthetic state estimate per tick 0…n_ticks: rising to 1.2 m, drifting in x/y, yaw
    swinging over ±200° (past ±180°), with seeded noise; Python floats."""
    rng = np.random.default_rng(seed)
    k = np.arange(n_ticks + 1, dtype=np.float64)
    e = rng.standard_normal((n_ticks + 1, 9))
    pos = np.stack([0.4 * np.sin(k / 2500.0) + 0.002 * e[:, 0],
                    0.3 * np.sin(k / 3100.0 + 1.0) + 0.002 * e[:, 1],
                    np.clip((k - 500.0) * 0.0004, 0.0, 1.2) + 0.002 * e[:, 2]], axis=1)
    vel = np.stack([0.4 / 2.5 * np.cos(k / 2500.0) + 0.01 * e[:, 3],
                    0.3 / 3.1 * np.cos(k / 3100.0 + 1.0) + 0.01 * e[:, 4],
                    0.4 * ((k > 500) & (k < 3500)) + 0.01 * e[:, 5]], axis=1)
    att = np.stack([2.0 * e[:, 6], 2.0 * e[:, 7],
                    200.0 * np.sin(k / 4000.0) + 0.5 * e[:, 8]], axis=1)
    return [(tuple(p), tuple(v), tuple(a))
            for p, v, a in zip(pos.tolist(), vel.tolist(), att.tolist(), strict=True)]


def _motor_schedule(motors: Motors, n_ticks: int) -> list[tuple[int, int, int, int]]:
    """Motor outputs per tick 0…n_ticks, piecewise constant: ``motors`` is [(from_tick,
    outputs), …] ascending, with a small tick-dependent wobble on non-zero outputs."""
    out = np.zeros((n_ticks + 1, 4), dtype=np.int64)
    for start, value in motors:
        out[start:] = value
    wobble = (np.arange(n_ticks + 1) * 37) % 200 - 100
    on = out.any(axis=1)
    out[on] = np.clip(out[on] + wobble[on, None], 0, 65535)
    return [tuple(m) for m in out.tolist()]  # type: ignore[misc]


class Lockstep:
    """A (reference commander) and B (the kernel's tick on B's arrays) side by side."""

    def __init__(self, variant: str, params: dict | None = None, seed: int = 1) -> None:
        self.variant = variant
        self.a = Stabilizer(variant, params)
        self.b = Stabilizer(variant, params)
        self.C, self.CI, self.TP = new_commander_state(self.b)   # flight j = 0
        self.SPO = np.zeros((1, N_SP))
        self.out = self.SPO[0]      # the output row commander_tick writes (ln = 0)
        self.seed = seed
        self.n = 0
        self.seen_planner: set[int] = set()
        self.seen_supervisor: set[int] = set()
        self.seen_allowed: set[bool] = set()
        self.seen_modes: set[tuple[int, int]] = set()
        """(mode.x, velocity_body) of the setpoints given: (1, 1) is 2021.06's plan written
        into a hover setpoint."""
        self.results: list[bool] = []

    def command(self, name: str, kwargs: dict) -> bool:
        """The command on A, and on B through the bridge (both at now_ms = the last tick)."""
        now = self.n
        a, b = self.a, self.b
        store_state(self.C, self.CI, self.TP, 0, b)
        self._compare_objects(name)
        ra = a.command(name, kwargs, now_ms=now)
        rb = b.command(name, kwargs, now_ms=now)
        load_state(b, self.C, self.CI, self.TP, 0)
        assert ra == rb, (self.n, name)
        ea, eb = a.drain_events(), b.drain_events()
        assert ea == eb, (self.n, name, ea, eb)
        self.results.append(ra)
        return ra

    def _compare_objects(self, when: str) -> None:
        """B's reference objects as store_state wrote them == A's."""
        ca, cb = self.a.commander, self.b.commander
        where = (self.n, when)
        assert setpoint_fields(ca.stored_setpoint).keys() == setpoint_fields(
            cb.stored_setpoint).keys()
        fa = _f64(setpoint_fields(ca.stored_setpoint).values())
        fb = _f64(setpoint_fields(cb.stored_setpoint).values())
        assert _same(fa, fb).all(), where
        assert ca._priority == cb._priority, where
        assert ca._last_update == cb._last_update, where
        assert ca._last_state == cb._last_state, where
        if ca.supervisor is not None:
            sa, sb = ca.supervisor, cb.supervisor
            assert (sa.state, sa._latest_thrust_tick, sa.can_fly) == \
                (sb.state, sb._latest_thrust_tick, sb.can_fly), where
        ha, hb = self.a.high_level_commander, self.b.high_level_commander
        assert _same(_f64((*ha._pos, *ha._vel, ha._yaw)),
                     _f64((*hb._pos, *hb._vel, hb._yaw))).all(), where
        assert ha.is_blocked == hb.is_blocked, where
        assert ha.planner.state == hb.planner.state, where
        assert type(hb.planner.state) is PlannerState
        assert ha.planner.reversed == hb.planner.reversed, where
        assert self.b.tick == self.n or self.n == 0

    def run(self, n_ticks: int, commands: Commands, motors: Motors) -> None:
        estimates = _estimates(n_ticks, self.seed)
        motor_at = _motor_schedule(motors, n_ticks)
        a_cmd = self.a.commander
        sup_a = a_cmd.supervisor
        hl_a = self.a.high_level_commander
        planner_a = hl_a.planner
        CC, CCI, TPS, SPO, out = self.C, self.CI, self.TP, self.SPO, self.out
        C, CI = CC[0], CCI[0]   # flight 0's rows, for the comparisons
        last_sp = last_ref = last_hl = None
        last_hl_bytes = b""
        prev = OFF
        for n in range(1, n_ticks + 1):
            self.n = n
            pos, vel, att = estimates[n]
            sp, allowed = a_cmd.tick(n, n, StateEstimate(pos, vel, att), prev)
            allowed2 = commander_tick(CC, CCI, TPS, 0, n, pos[0], pos[1], pos[2], vel[0],
                                      vel[1], vel[2], att[0], att[1], att[2], prev[0],
                                      prev[1], prev[2], prev[3], SPO, 0)
            if sp is not last_sp:  # a new setpoint object: its fields
                last_sp = sp
                last_ref = _f64(setpoint_fields(sp).values()).tobytes()
            if out.tobytes() != last_ref:
                self._fail_setpoint(sp)
            assert allowed == allowed2, n
            planner = planner_a.state
            assert CI[CI_PLANNER] == planner, n
            assert CI[CI_PRIORITY] == a_cmd._priority, n
            assert CI[CI_BLOCKED] == hl_a._blocked, n
            hl_bytes = C[C_HL_POS:C_HL_YAW + 1].tobytes()
            hl_objects = (hl_a._pos, hl_a._vel, hl_a._yaw)
            if last_hl is None or hl_bytes != last_hl_bytes or any(
                    x is not y for x, y in zip(hl_objects, last_hl, strict=True)):
                last_hl, last_hl_bytes = hl_objects, hl_bytes
                ref = _f64((*hl_a._pos, *hl_a._vel, hl_a._yaw))
                assert _same(ref, C[C_HL_POS:C_HL_YAW + 1]).all(), n
            if sup_a is not None:
                assert CI[CI_SUP_STATE] == sup_a._state, n
                self.seen_supervisor.add(int(sup_a._state))
            self.seen_planner.add(int(planner))
            self.seen_allowed.add(bool(allowed))
            self.seen_modes.add((int(out[SP_MODE]), int(out[SP_VBODY])))
            prev = motor_at[n]
            for name, kwargs in commands.get(n, ()):
                self.command(name, kwargs)
        store_state(CC, CCI, TPS, 0, self.b)
        self._compare_objects("end")

    def _fail_setpoint(self, sp: object) -> None:
        fields = setpoint_fields(sp)  # type: ignore[arg-type]
        ref = _f64(fields.values())
        bad = ~_same(ref, self.out)
        if bad.any():
            pytest.fail(f"tick {self.n}: setpoint fields differ: " + ", ".join(
                f"{k}: {ref[i]!r} != {self.out[i]!r}"
                for i, k in enumerate(fields) if bad[i]))


def _add(commands: Commands, tick: int, name: str, **kwargs) -> None:
    commands.setdefault(tick, []).append((name, kwargs))


def _stream(commands: Commands, name: str, start: int, stop: int, period: int,
            make: Callable[[int], dict]) -> None:
    for n in range(start, stop, period):
        _add(commands, n, name, **make(n))


# ---------------------------------------------------------------- high-level plans

@pytest.mark.parametrize("variant", VARIANTS)
def test_takeoff_go_to_land_stop(variant: str) -> None:
    new = variant == "2026.08"
    params = {"powerDist.idleThrust": IDLE} if new else {}
    c: Commands = {}
    _add(c, 300, "takeoff", absolute_height_m=1.0, duration_s=1.5)
    _add(c, 900, "takeoff", absolute_height_m=2.0, duration_s=1.0)      # refused: not IDLE
    _add(c, 2000, "go_to", x=0.5, y=-0.3, z=1.2, yaw=1.0, duration_s=1.0)
    _add(c, 3000, "go_to", x=0.2, y=0.2, z=0.0, yaw=-2.5, duration_s=0.8, relative=True)
    _add(c, 3900, "go_to", x=-0.4, y=0.1, z=0.8, yaw=3.0, duration_s=1.0, linear=True)
    _add(c, 4900, "set_group_mask", group_mask=2)
    _add(c, 4910, "go_to", x=0.0, y=0.0, z=1.0, yaw=0.0, duration_s=1.0, group_mask=1)
    _add(c, 5000, "land", absolute_height_m=0.0, duration_s=1.5, yaw=0.5)
    _add(c, 5100, "land", absolute_height_m=0.0, duration_s=2.0)        # refused: landing
    _add(c, 7200, "go_to", x=0.1, y=0.1, z=0.5, yaw=0.2, duration_s=0.8)   # from IDLE
    _add(c, 8100, "go_to", x=0.3, y=0.0, z=0.0, yaw=0.0, duration_s=0.6, relative=True,
         linear=True)
    _add(c, 8800, "stop")
    _add(c, 9200, "takeoff", absolute_height_m=0.7, duration_s=0.8, yaw=-1.0)
    _add(c, 10100, "land", absolute_height_m=0.05, duration_s=0.6)
    # motors below idle from the landing on (2026.08: Landed 2 s later), up again, off
    motors: Motors = [(300, FLY), (5000, LOW), (7300, FLY), (8800, OFF), (9200, FLY),
                      (10800, OFF)]
    ls = Lockstep(variant, params)
    ls.run(11000, c, motors)
    assert {0, 1, 3} <= ls.seen_planner
    assert ls.results.count(False) == 3     # two refused by the planner, one by the group
    if new:   # Landed (motors below idle, fresh setpoints) and back
        assert {int(SupervisorState.FLYING), int(SupervisorState.LANDED)} <= ls.seen_supervisor


@pytest.mark.parametrize("variant", VARIANTS)
def test_trajectories(variant: str) -> None:
    """figure8: plain (twice as fast, to its end hold), relative, reversed (to its end
    hold), time_scale 2, a go_to from it, 2026.08's relative_yaw, land."""
    new = variant == "2026.08"
    c: Commands = {}
    _add(c, 100, "upload_trajectory", trajectory_id=1, pieces=FIGURE8)
    _add(c, 200, "takeoff", absolute_height_m=1.0, duration_s=2.0)
    _add(c, 2300, "start_trajectory", trajectory_id=1, time_scale=0.5)   # ends at 5942
    _add(c, 6500, "start_trajectory", trajectory_id=1, relative=True)
    _add(c, 9500, "start_trajectory", trajectory_id=1, relative=True, reversed=True,
         time_scale=0.6)                                                 # ends at 13870
    _add(c, 14300, "start_trajectory", trajectory_id=1, time_scale=2.0, relative=True)
    _add(c, 16500, "go_to", x=0.2, y=0.0, z=0.0, yaw=0.5, duration_s=0.5, relative=True)
    _add(c, 17100, "start_trajectory", trajectory_id=2)                  # undefined: ignored
    end = 17200
    if new:
        _add(c, 17200, "start_trajectory", trajectory_id=1, relative=True, relative_yaw=True)
        _add(c, 20000, "start_trajectory", trajectory_id=1, relative=True, relative_yaw=True,
             reversed=True, time_scale=1.3)
        end = 22500
    _add(c, end, "land", absolute_height_m=0.0, duration_s=1.5)
    motors: Motors = [(200, FLY), (end + 1600, OFF)]
    ls = Lockstep(variant, seed=2)
    ls.run(end + 2000, c, motors)
    assert ls.results.count(False) == 1
    assert ls.seen_planner == {0, 1, 3}


@pytest.mark.parametrize("variant", VARIANTS)
def test_invalid_evaluation_disables_the_planner(variant: str) -> None:
    """x overflows float32 mid-piece: inf through the rotation gives a NaN position, the
    planner goes DISABLED (tell_state on every high-level tick); a go_to flies again."""
    huge = [4.0] + [0.0] * 7 + [3e38] + [0.0] * 24   # x = 3e38·t⁷: inf from t ≈ 1.02 s
    c: Commands = {}
    _add(c, 50, "upload_trajectory", trajectory_id=3, pieces=[huge])
    _add(c, 100, "takeoff", absolute_height_m=1.0, duration_s=1.0)
    _add(c, 2500, "start_trajectory", trajectory_id=3)
    _add(c, 4500, "go_to", x=0.0, y=0.0, z=1.0, yaw=0.0, duration_s=1.0)
    _add(c, 5000, "start_trajectory", trajectory_id=3, reversed=True, relative=True)
    _add(c, 6000, "go_to", x=0.0, y=0.0, z=1.0, yaw=0.0, duration_s=1.0)
    ls = Lockstep(variant, seed=3)
    ls.run(7000, c, [(100, FLY)])
    assert 4 in ls.seen_planner


# ---------------------------------------------------------------- streaming setpoints

def _hover(n: int) -> dict:
    return {"vx": 0.1 * math.sin(n / 300.0), "vy": -0.05, "yawrate": 10.0 * math.cos(n / 500.0),
            "zdistance": 0.4 + n * 1e-4}


@pytest.mark.parametrize("variant", VARIANTS)
def test_streaming_gap_level_out_and_shutdown(variant: str) -> None:
    """Hover at 10 Hz, a 3 s gap (500 ms level-out; 2000 ms: 2021.06 null / high-level
    handover, 2026.08 WarningLevelOut → ExceptFreeFall → Locked and the high-level commander
    blocked: EBUSY), then streaming again."""
    new = variant == "2026.08"
    c: Commands = {}
    _stream(c, "send_hover_setpoint", 100, 3000, 100, _hover)
    # during the gap: a takeoff 2.5 s in (2021.06: flies, written into the old hover setpoint
    # once it is 2 s old; 2026.08: blocked once locked)
    _add(c, 5500, "takeoff", absolute_height_m=1.0, duration_s=1.5)
    _add(c, 7000, "go_to", x=0.3, y=0.3, z=1.0, yaw=0.0, duration_s=1.0)
    _stream(c, "send_hover_setpoint", 8500, 9500, 100, _hover)
    _add(c, 9600, "start_trajectory", trajectory_id=0)
    _add(c, 9700, "stop")
    motors: Motors = [(100, FLY), (11000, OFF)]
    ls = Lockstep(variant, seed=4)
    ls.run(12000, c, motors)
    assert (0, 1) in ls.seen_modes    # the hover setpoint
    assert ((1, 1) in ls.seen_modes) == (not new)   # 2021.06: the plan over the hover
    if new:
        assert {int(SupervisorState.WARNING_LEVEL_OUT), int(SupervisorState.EXCEPT_FREE_FALL),
                int(SupervisorState.LOCKED)} <= ls.seen_supervisor
        assert ls.seen_allowed == {True, False}
        assert ls.b.high_level_commander.is_blocked


def _streaming_kinds(c: Commands) -> None:
    _stream(c, "send_hover_setpoint", 100, 1000, 100, _hover)
    _stream(c, "send_position_setpoint", 1000, 2000, 100, lambda n: {
        "x": 0.1 * math.sin(n / 200.0), "y": 0.2, "z": 0.5, "yaw": 190.0 * math.sin(n / 400.0)})
    _stream(c, "send_velocity_world_setpoint", 2000, 3000, 100, lambda n: {
        "vx": 0.2, "vy": -0.1 * math.cos(n / 300.0), "vz": 0.05, "yawrate": -15.0})
    _stream(c, "send_setpoint", 3000, 3600, 100, lambda n: {   # locked: thrust 0 …
        "roll": 1.5, "pitch": -2.0, "yawrate": 5.0, "thrust": 38000})
    _add(c, 3650, "send_setpoint", roll=0.0, pitch=0.0, yawrate=0.0, thrust=0)  # … unlocks
    _stream(c, "send_setpoint", 3700, 4000, 100, lambda n: {
        "roll": -1.0, "pitch": 2.5, "yawrate": -3.0, "thrust": 36000 + n})
    # 700 ms without a packet: level-out (2021.06: priority DISABLE, which locks the thrust
    # of the next legacy packet again)
    _stream(c, "send_setpoint", 4700, 5000, 100, lambda n: {
        "roll": 0.5, "pitch": 0.5, "yawrate": 1.0, "thrust": 37000})
    _stream(c, "send_full_state_setpoint", 5000, 6000, 100, lambda n: {
        "pos": [0.1, -0.2, 0.6 + n * 1e-5], "vel": [0.05, 0.0, -0.02], "acc": [0.0, 0.1, 0.0],
        "orientation": [0.0, 0.0, math.sin(0.2), math.cos(0.2)], "rollrate": 1.0,
        "pitchrate": -2.0, "yawrate": 3.0})
    _stream(c, "send_zdistance_setpoint", 6000, 7000, 100, lambda n: {
        "roll": 2.0, "pitch": -1.0, "yawrate": 12.0, "zdistance": 0.6})
    _add(c, 7000, "send_stop_setpoint")
    _stream(c, "send_position_setpoint", 7100, 8000, 100, lambda n: {
        "x": 0.0, "y": 0.0, "z": 0.7, "yaw": 20.0})
    _add(c, 8000, "send_notify_setpoint_stop", remain_valid_milliseconds=300)
    _add(c, 8000, "takeoff", absolute_height_m=1.0, duration_s=1.0)
    _add(c, 9500, "go_to", x=0.2, y=-0.2, z=0.9, yaw=1.2, duration_s=1.0)
    _stream(c, "send_hover_setpoint", 11000, 12000, 100, _hover)   # stops the plan
    _add(c, 12000, "send_notify_setpoint_stop")
    _add(c, 12001, "land", absolute_height_m=0.0, duration_s=1.5)
    _add(c, 14500, "send_notify_setpoint_stop", remain_valid_milliseconds=100)
    _add(c, 14600, "takeoff", absolute_height_m=0.5, duration_s=1.0)


@pytest.mark.parametrize("variant", VARIANTS)
def test_streaming_kinds_then_high_level(variant: str) -> None:
    new = variant == "2026.08"
    params = {"powerDist.idleThrust": IDLE} if new else {}
    c: Commands = {}
    _streaming_kinds(c)
    motors: Motors = [(100, FLY), (7000, LOW), (7100, FLY), (16500, OFF)]
    ls = Lockstep(variant, params, seed=5)
    ls.run(17000, c, motors)
    assert {0, 1, 3} <= ls.seen_planner


def test_2021_without_enhighlevel() -> None:
    """2021.06 with the firmware's default ``commander.enHighLevel`` 0: plans never reach the
    controller; the watchdog gives the null setpoint."""
    c: Commands = {}
    _streaming_kinds(c)
    _add(c, 15000, "upload_trajectory", trajectory_id=1, pieces=FIGURE8)
    _add(c, 15100, "start_trajectory", trajectory_id=1, relative=True)
    ls = Lockstep("2021.06", {"commander.enHighLevel": 0}, seed=6)
    ls.run(19000, c, [(100, FLY)])
    assert ls.seen_planner == {0, 1, 3}   # never evaluated: the landing never ends


def test_2026_blocking_stops_a_running_plan() -> None:
    """A plan accepted while streaming has the priority; the stream stops, the supervisor
    locks and blocks the high-level commander, which stops the plan (FLYING → IDLE) and
    refuses the next commands (EBUSY)."""
    c: Commands = {}
    _stream(c, "send_hover_setpoint", 100, 1500, 100, _hover)
    _add(c, 1450, "takeoff", absolute_height_m=1.0, duration_s=5.0)
    _add(c, 4500, "go_to", x=0.0, y=0.0, z=1.0, yaw=0.0, duration_s=1.0)
    _add(c, 4600, "land", absolute_height_m=0.0, duration_s=1.0)
    _add(c, 4700, "stop")
    ls = Lockstep("2026.08", {"powerDist.idleThrust": IDLE}, seed=7)
    ls.run(5000, c, [(100, FLY)])
    assert ls.results[-4:] == [True, False, False, True]  # takeoff; go_to, land: EBUSY
    assert ls.b.supervisor_state == SupervisorState.LOCKED
    assert ls.b.high_level_commander.planner.state == PlannerState.IDLE


@pytest.mark.parametrize("variant", VARIANTS)
def test_state_round_trip(variant: str) -> None:
    """load_state then store_state into a fresh Stabilizer reproduces the per-tick state."""
    ls = Lockstep(variant, seed=8)
    c: Commands = {}
    _add(c, 100, "takeoff", absolute_height_m=1.0, duration_s=2.0)
    ls.run(1200, c, [(100, FLY)])
    C, CI, TP = new_commander_state(ls.a)
    fresh = Stabilizer(variant)
    store_state(C, CI, TP, 0, fresh)
    assert setpoint_fields(fresh.commander.stored_setpoint) == setpoint_fields(
        ls.a.commander.stored_setpoint)
    assert fresh.commander._last_state == ls.a.commander._last_state
    assert fresh.high_level_commander.last_setpoint == ls.a.high_level_commander.last_setpoint
    assert fresh.high_level_commander.planner.state == ls.a.high_level_commander.planner.state
    assert fresh.tick == ls.a.tick or ls.a.tick is None


@pytest.mark.slow  # compiles the code afresh to read it: a minute or two
def test_the_tick_is_one_function_without_reference_counting() -> None:
    """commander_tick as the flight loop calls it, freshly compiled (a cached function has
    no code to read): its helpers and the trajectory evaluation inlined (no call but libm's),
    no reference counting of the arrays, no allocation, no fused multiply-add."""
    import re

    import numba

    from crazyflie_sil.batch.kernel_commander import N_C, N_CI, TP_COLS, TP_ROWS

    t = numba.types
    d, i = t.float64, t.int64
    sig = (numba.typeof(np.zeros((2, N_C))), numba.typeof(np.zeros((2, N_CI), np.int64)),
           numba.typeof(np.zeros((2, TP_ROWS, TP_COLS))), i, i, d, d, d, d, d, d, d, d, d,
           i, i, i, i, numba.typeof(np.zeros((2, N_SP))), i)
    fresh = numba.njit(sig, cache=False, nogil=True, error_model="numpy")(
        commander_tick.py_func)
    llvm = fresh.inspect_llvm(fresh.signatures[0])
    bodies = {re.match(r"[^@]*@([\w.$]+)\(", b).group(1): b   # type: ignore[union-attr]
              for b in llvm.split("\ndefine ")[1:]}
    names = [n for n in bodies if "commander_tick" in n
             and not n.startswith(("_ZN7cpython", "cfunc."))]
    assert len(names) == 1, list(bodies)
    body = bodies[names[0]]
    calls = set(re.findall(r"call [^@]*@([\w.$]+)\(", body))
    assert all(c.startswith("llvm.") or c in {"sincos", "sin", "cos", "fmod"}
               for c in calls), calls     # LLVM's intrinsics and libm's functions only
    assert "NRT_" not in body
    assert not re.search(r"fmuladd|llvm\.fma|\bcontract\b|\bfast\b", body)
