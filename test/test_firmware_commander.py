"""commander.c (priorities, watchdog, notify-setpoint-stop) and the 2026.08 supervisor's commander
watchdog, against the firmware's behaviour (commander.md §1)."""

from __future__ import annotations

import numpy as np
import pytest

from crazyflie_sil.firmware.commander import (
    COMMANDER_PRIORITY_CRTP,
    COMMANDER_PRIORITY_DISABLE,
    COMMANDER_PRIORITY_EXTRX,
    COMMANDER_PRIORITY_HIGHLEVEL,
    Commander,
    SupervisorState,
    SupervisorWatchdog,
    commander_priorities,
    level_out,
)
from crazyflie_sil.firmware.setpoint import AXES, Mode, Setpoint, null_setpoint

V, A, D = Mode.VELOCITY, Mode.ABS, Mode.DISABLE
FLYING_MOTORS = (20000, 20000, 20000, 20000)


def hover(z: float = 0.5) -> Setpoint:
    """A hover-like streaming setpoint with every field non-zero somewhere."""
    return Setpoint(position=(0.25, -0.75, z), velocity=(0.1, 0.2, 0.0),
                    attitude=(1.5, -2.5, 30.0), attitude_rate=(4.0, 5.0, 6.0), thrust=1234.0,
                    acceleration=(0.5, 0.0, -0.5), velocity_body=True,
                    mode={"x": V, "y": V, "z": A, "yaw": V})


def modes(sp: Setpoint) -> dict[str, Mode]:
    return dict(zip(AXES, sp.mode, strict=True))


def same_fields(a: Setpoint, b: Setpoint) -> bool:
    """Every field but the timestamp equal (float32 values bit for bit)."""
    return all(getattr(a, f) == getattr(b, f) for f in Setpoint.__slots__ if f != "timestamp")


def is_null(sp: Setpoint) -> bool:
    return same_fields(sp, null_setpoint()) and sp.timestamp == 0


class FakeHighLevel:
    """A HighLevelHook recording its calls; 100 Hz gating when given a step, as the firmware's."""

    def __init__(self, setpoint: Setpoint | None = None, stopped: bool = True) -> None:
        self.setpoint = setpoint
        self.stopped = stopped
        self.calls: list[tuple] = []
        self.blocked: bool | None = None

    def stop(self) -> None:
        self.calls.append(("stop",))

    def tell_state(self, state: object) -> None:
        self.calls.append(("tell_state", state))

    def get_setpoint(self, setpoint: Setpoint, state: object, now_ms: int,
                     step: int | None) -> Setpoint | None:
        self.calls.append(("get_setpoint", now_ms, step))
        if step is not None and step % 10 != 0:
            return None
        return self.setpoint

    def is_stopped(self) -> bool:
        return self.stopped

    def block(self, do_block: bool) -> None:
        self.blocked = do_block

    def count(self, name: str) -> int:
        return sum(1 for c in self.calls if c[0] == name)


# ---- first setpoint, priorities ----------------------------------------------------------------
@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_the_first_setpoint_is_null_at_priority_disable(variant: str) -> None:
    c = Commander(variant)
    assert c.active_priority == COMMANDER_PRIORITY_DISABLE
    assert is_null(c.get_setpoint(None, 0))
    assert is_null(c.tick(1, 1, None)[0])


def test_priority_values_per_version() -> None:
    assert commander_priorities("2026.08") == {"DISABLE": 0, "LOWEST": 1, "HIGHLEVEL": 1,
                                               "CRTP": 2, "EXTRX": 3}
    assert commander_priorities("2021.06") == {"DISABLE": 0, "CRTP": 1, "EXTRX": 2}
    assert Commander("2021.06").priority("CRTP") == 1
    with pytest.raises(ValueError, match="^priority: 'HIGHLEVEL' does not exist"):
        Commander("2021.06").priority("HIGHLEVEL")


def test_lower_priority_is_ignored_equal_replaces_and_the_timestamp_is_set() -> None:
    c = Commander("2026.08")
    a, b, d = hover(0.5), hover(0.7), hover(0.9)
    assert c.set_setpoint(a, COMMANDER_PRIORITY_CRTP, 10)
    assert not c.set_setpoint(hover(9.0), COMMANDER_PRIORITY_HIGHLEVEL, 11)
    got = c.get_setpoint(None, 12)
    assert got.position[2] == np.float32(0.5) and got.timestamp == 10
    assert c.set_setpoint(b, COMMANDER_PRIORITY_CRTP, 13)  # equal priority replaces
    assert c.get_setpoint(None, 14).position[2] == np.float32(0.7)
    assert c.set_setpoint(d, COMMANDER_PRIORITY_EXTRX, 15)
    assert not c.set_setpoint(a, COMMANDER_PRIORITY_CRTP, 16)
    got = c.get_setpoint(None, 17)
    assert got.position[2] == np.float32(0.9) and got.timestamp == 15
    assert c.active_priority == COMMANDER_PRIORITY_EXTRX
    assert a.timestamp == 0  # the caller's setpoint is not the stored copy


def test_2021_priorities_crtp_1_extrx_2() -> None:
    c = Commander("2021.06")
    assert c.set_setpoint(hover(0.5), 1, 10)
    assert c.set_setpoint(hover(0.6), 2, 11)
    assert not c.set_setpoint(hover(0.7), 1, 12)
    assert c.get_setpoint(None, 13).position[2] == np.float32(0.6)


# ---- the high-level commander hook -------------------------------------------------------------
def test_streaming_setpoint_stops_the_high_level_commander_2026() -> None:
    hl = FakeHighLevel()
    c = Commander("2026.08", hl)
    assert c.set_setpoint(null_setpoint(), COMMANDER_PRIORITY_HIGHLEVEL, 1)
    assert hl.count("stop") == 0  # its own setpoints do not stop it
    assert c.set_setpoint(hover(), COMMANDER_PRIORITY_CRTP, 2)
    assert hl.count("stop") == 1
    assert c.set_setpoint(hover(), COMMANDER_PRIORITY_EXTRX, 3)
    assert hl.count("stop") == 2
    assert not c.set_setpoint(hover(), COMMANDER_PRIORITY_CRTP, 4)  # refused: no stop
    assert hl.count("stop") == 2


def test_every_accepted_setpoint_stops_the_high_level_commander_2021() -> None:
    hl = FakeHighLevel()
    c = Commander("2021.06", hl)
    assert c.set_setpoint(hover(), 1, 1)
    assert c.set_setpoint(hover(), 1, 2)
    assert not c.set_setpoint(hover(), 0, 3)
    assert hl.count("stop") == 2


def test_notify_stop_relaxes_the_priority_and_tells_the_state_2026() -> None:
    hl = FakeHighLevel()
    c = Commander("2026.08", hl)
    c.get_setpoint("state-1", 5)
    assert c.set_setpoint(hover(), COMMANDER_PRIORITY_CRTP, 10)
    assert not c.set_setpoint(null_setpoint(), COMMANDER_PRIORITY_HIGHLEVEL, 11)
    c.get_setpoint("state-2", 12)
    c.notify_setpoints_stop(1234, 13)  # remain_valid_ms is ignored on 2026.08
    assert ("tell_state", "state-2") in hl.calls
    assert c.active_priority == 1
    assert c.set_setpoint(null_setpoint(), COMMANDER_PRIORITY_HIGHLEVEL, 14)
    sp = c.get_setpoint(None, 15)
    assert same_fields(sp, null_setpoint()) and sp.timestamp == 14
    assert hl.count("stop") == 1  # only the CRTP setpoint stopped it


def test_notify_stop_back_dates_the_setpoint_2021() -> None:
    hl = FakeHighLevel(setpoint=hover(1.0), stopped=False)
    c = Commander("2021.06", hl, enable_high_level=True)
    c.set_setpoint(hover(0.5), 1, 10_000)
    c.get_setpoint("state", 10_100)
    c.notify_setpoints_stop(0, 10_100)  # timestamp 10_100 − 2000
    assert ("tell_state", "state") in hl.calls
    assert c.active_priority == 1  # untouched by the notify itself
    sp = c.get_setpoint("state", 10_100)  # age exactly 2000: level out, priority reset
    assert modes(sp)["roll"] == A and sp.attitude[0] == 0.0
    assert c.active_priority == 0
    assert hl.count("get_setpoint") == 0
    sp = c.get_setpoint("state", 10_101)  # 2001: the high-level commander takes over
    assert hl.calls[-1] == ("get_setpoint", 10_101, None)
    assert sp.position[2] == np.float32(1.0)


def test_notify_stop_keeps_the_setpoint_valid_for_remain_valid_ms_2021() -> None:
    c = Commander("2021.06")
    c.set_setpoint(hover(), 1, 10_000)
    c.notify_setpoints_stop(300, 10_100)  # timestamp 10_100 − 1700 = 8400
    assert modes(c.get_setpoint(None, 10_400))["yaw"] == V  # age 2000: level-out branch
    assert is_null(c.get_setpoint(None, 10_401))  # 2001, no high-level: null


def test_notify_stop_early_after_boot_sets_back_at_most_to_zero_2021() -> None:
    c = Commander("2021.06")
    c.set_setpoint(hover(), 1, 1000)
    c.notify_setpoints_stop(0, 1100)  # MIN(2000, 1100): timestamp 0
    assert not is_null(c.get_setpoint(None, 2000))
    assert is_null(c.get_setpoint(None, 2001))


def test_relax_priority_does_not_exist_in_2021() -> None:
    with pytest.raises(ValueError, match="^relax_priority:"):
        Commander("2021.06").relax_priority()


# ---- the 2021.06 watchdog in commanderGetSetpoint ---------------------------------------------
def test_watchdog_2021_at_499_501_1999_2001_ms() -> None:
    c = Commander("2021.06")
    streamed = hover()
    c.set_setpoint(streamed, 1, 1000)
    sp = c.get_setpoint(None, 1499)
    assert same_fields(sp, streamed) and sp.timestamp == 1000
    assert same_fields(c.get_setpoint(None, 1500), streamed)  # 500 is not > 500
    assert c.active_priority == 1
    sp = c.get_setpoint(None, 1501)
    assert c.active_priority == 0
    assert modes(sp) == {"x": D, "y": D, "z": A, "roll": A, "pitch": A, "yaw": V, "quat": D}
    assert sp.attitude == (0.0, 0.0, np.float32(30.0))
    assert sp.attitude_rate == (np.float32(4.0), np.float32(5.0), 0.0)
    for field in ("position", "velocity", "acceleration", "thrust", "velocity_body",
                  "attitude_quaternion", "jerk"):
        assert getattr(sp, field) == getattr(streamed, field)  # kept ("Keep Z as it is")
    assert sp.timestamp == 1000
    assert sp.position == (np.float32(0.25), np.float32(-0.75), np.float32(0.5))
    assert sp.thrust == np.float32(1234.0) and sp.velocity_body
    assert same_fields(c.get_setpoint(None, 2999), sp)  # 1999 ms: still levelled out
    assert same_fields(c.get_setpoint(None, 3000), sp)  # 2000 ms: still
    assert is_null(c.get_setpoint(None, 3001))  # 2001 ms: the null setpoint
    # no lock in 2021.06: the next streaming setpoint flies again
    assert c.set_setpoint(hover(0.8), 1, 3002)
    assert c.get_setpoint(None, 3003).position[2] == np.float32(0.8)


def test_stored_setpoint_is_not_levelled_only_the_returned_copy_2021() -> None:
    c = Commander("2021.06")
    c.set_setpoint(hover(), 1, 0)
    assert modes(c.get_setpoint(None, 600))["x"] == D
    c.notify_setpoints_stop(2000, 600)  # setback 0: the stored copy is back at 600
    assert modes(c.get_setpoint(None, 601))["x"] == V


@pytest.mark.parametrize(("enabled", "stopped", "expect_high_level"),
                         [(False, False, False), (True, True, False), (True, False, True)])
def test_watchdog_2021_hands_over_only_to_an_enabled_running_high_level(
        enabled: bool, stopped: bool, expect_high_level: bool) -> None:
    hl = FakeHighLevel(setpoint=hover(2.0), stopped=stopped)
    c = Commander("2021.06", hl, enable_high_level=enabled)
    c.set_setpoint(hover(), 1, 0)
    sp = c.get_setpoint(None, 2001)
    assert hl.count("get_setpoint") == (1 if enabled else 0)
    if expect_high_level:
        assert sp.position[2] == np.float32(2.0)
    else:
        assert is_null(sp)


def test_uint32_tick_wraparound_2021() -> None:
    c = Commander("2021.06")
    c.set_setpoint(hover(), 1, 2**32 - 100)
    assert modes(c.get_setpoint(None, 99))["x"] == V  # age 199 across the wrap
    assert c.inactivity_time(99) == 199
    assert modes(c.get_setpoint(None, 401))["x"] == D  # age 501


def test_level_out_is_pure() -> None:
    sp = hover()
    out = level_out(sp)
    assert modes(sp)["x"] == V and sp.attitude[0] == np.float32(1.5)
    assert modes(out)["x"] == D and out.attitude[0] == 0.0


# ---- the 2026.08 supervisor watchdog --------------------------------------------------------
def run_ticks(c: Commander, first: int, last: int, motors=FLYING_MOTORS):
    """tick() at every ms from first to last (step == now); the last result."""
    out = None
    for t in range(first, last + 1):
        out = c.tick(t, t, None, motors)
    return out


@pytest.mark.parametrize(("stamp", "warned"), [(1021, False), (1019, True)])
def test_supervisor_levels_out_after_500_ms_2026(stamp: int, warned: bool) -> None:
    c = Commander("2026.08")
    streamed = hover()
    c.set_setpoint(streamed, COMMANDER_PRIORITY_CRTP, stamp)
    sp, motors_on = run_ticks(c, stamp, 1520)  # the supervisor runs at 1040, …, 1480, 1520
    assert motors_on
    assert c.supervisor is not None
    # at step 1520 the age is 499 or 501
    if warned:
        assert c.supervisor.state == SupervisorState.WARNING_LEVEL_OUT
        assert same_fields(sp, level_out(streamed))
    else:
        assert c.supervisor.state == SupervisorState.FLYING
        assert same_fields(sp, streamed)
        sp, _ = run_ticks(c, 1521, 1559)  # age > 500 but no supervisor tick yet
        assert same_fields(sp, streamed)
        sp, _ = run_ticks(c, 1560, 1560)
        assert same_fields(sp, level_out(streamed))


@pytest.mark.parametrize(("stamp", "shutdown"), [(1001, False), (999, True)])
def test_supervisor_shuts_down_after_2000_ms_and_locks_2026(stamp: int, shutdown: bool) -> None:
    c = Commander("2026.08")
    streamed = hover()
    c.set_setpoint(streamed, COMMANDER_PRIORITY_CRTP, stamp)
    sp, motors_on = run_ticks(c, stamp, 3000)  # at step 3000 the age is 1999 or 2001
    sup = c.supervisor
    assert sup is not None
    if not shutdown:
        assert sup.state == SupervisorState.WARNING_LEVEL_OUT and motors_on
        assert same_fields(sp, level_out(streamed))
        return
    assert sup.state == SupervisorState.EXCEPT_FREE_FALL
    assert is_null(sp) and not motors_on
    run_ticks(c, 3001, 3040)
    assert sup.locked and sup.state == SupervisorState.LOCKED
    assert c.active_priority == COMMANDER_PRIORITY_CRTP  # the watchdog resets no priority
    assert c.set_setpoint(hover(0.9), COMMANDER_PRIORITY_CRTP, 3041)  # accepted, but …
    sp, motors_on = c.tick(3042, 3042, None, FLYING_MOTORS)
    assert is_null(sp) and not motors_on  # … motors off until the reboot
    run_ticks(c, 3043, 9000)
    assert sup.locked
    sup.reset()
    assert not sup.locked and sup.motors_allowed
    assert c.set_setpoint(hover(0.9), COMMANDER_PRIORITY_CRTP, 9001)
    sp, motors_on = c.tick(9002, 9002, None, FLYING_MOTORS)
    assert motors_on and sp.position[2] == np.float32(0.9)


def test_supervisor_returns_to_flying_when_setpoints_resume_2026() -> None:
    c = Commander("2026.08")
    c.set_setpoint(hover(), COMMANDER_PRIORITY_CRTP, 1000)
    run_ticks(c, 1000, 1520)
    assert c.supervisor is not None
    assert c.supervisor.state == SupervisorState.WARNING_LEVEL_OUT
    c.set_setpoint(hover(), COMMANDER_PRIORITY_CRTP, 1530)
    sp, _ = run_ticks(c, 1530, 1560)
    assert c.supervisor.state == SupervisorState.FLYING and modes(sp)["x"] == V


def test_supervisor_flying_check_has_a_2_s_hysteresis() -> None:
    sup = SupervisorWatchdog(idle_thrust=100)
    sp = null_setpoint()
    sup.update(_stamped(sp, 40), 40, 40, (0, 0, 100, 0))  # at idle: not flying
    assert sup.state == SupervisorState.READY_TO_FLY
    sup.update(_stamped(sp, 80), 80, 80, (0, 0, 101, 0))
    assert sup.state == SupervisorState.FLYING
    sup.update(_stamped(sp, 2040), 2040, 2040, (0, 0, 0, 0))  # 1960 ms after: flying
    assert sup.state == SupervisorState.FLYING
    sup.update(_stamped(sp, 2041), 2041, 2041, (0, 0, 0, 0))  # not a supervisor step
    sup.update(_stamped(sp, 2080), 2080, 2080, (0, 0, 0, 0))  # 2000 ms after: landed
    assert sup.state == SupervisorState.LANDED and sup.motors_allowed


def _stamped(sp: Setpoint, t: int) -> Setpoint:
    c = Commander("2026.08")
    c.set_setpoint(sp, 2, t)
    return c.get_setpoint(None, t)


def test_high_level_setpoint_path_through_tick_2026() -> None:
    hl_sp = hover(1.5)
    hl = FakeHighLevel(setpoint=hl_sp, stopped=False)
    c = Commander("2026.08", hl)
    sp, _ = c.tick(10, 10, "s", FLYING_MOTORS)  # a 100 Hz step: submitted, then handed out
    assert hl.calls[-1] == ("get_setpoint", 10, 10)
    assert sp.position[2] == np.float32(1.5) and sp.timestamp == 10
    assert c.active_priority == COMMANDER_PRIORITY_HIGHLEVEL
    assert hl.blocked is False
    sp, _ = c.tick(11, 11, "s", FLYING_MOTORS)  # not a 100 Hz step: the stored one again
    assert sp.timestamp == 10
    c.set_setpoint(hover(0.3), COMMANDER_PRIORITY_CRTP, 12)  # streaming takes over
    assert hl.count("stop") == 1
    sp, _ = c.tick(20, 20, "s", FLYING_MOTORS)
    assert sp.position[2] == np.float32(0.3)  # the high-level setpoint was refused
    c.notify_setpoints_stop(0, 21)
    assert ("tell_state", "s") in hl.calls
    sp, _ = c.tick(30, 30, "s", FLYING_MOTORS)
    assert sp.position[2] == np.float32(1.5) and sp.timestamp == 30


def test_a_locked_supervisor_blocks_the_high_level_commander_2026() -> None:
    hl = FakeHighLevel(setpoint=None, stopped=False)  # never writes: the slot goes stale
    c = Commander("2026.08", hl)
    c.set_setpoint(hover(), COMMANDER_PRIORITY_CRTP, 1)
    run_ticks(c, 1, 2100)
    assert c.supervisor is not None and c.supervisor.locked
    before = hl.count("get_setpoint")
    c.tick(2110, 2110, None, FLYING_MOTORS)
    assert hl.blocked is True and hl.count("get_setpoint") == before


# ---- input checks -------------------------------------------------------------------------------
def test_bad_inputs_raise_value_errors_naming_the_field() -> None:
    c = Commander("2026.08")
    with pytest.raises(ValueError, match="^priority:"):
        c.set_setpoint(hover(), True, 0)
    with pytest.raises(ValueError, match="^now_ms:"):
        c.set_setpoint(hover(), 2, -1)
    with pytest.raises(ValueError, match="^setpoint:"):
        c.set_setpoint((0.0, 0.0, 0.5, 0.0), 2, 0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="^remain_valid_ms:"):
        c.notify_setpoints_stop(-1, 0)
    with pytest.raises(ValueError, match="^variant:"):
        Commander("2024.01")
    with pytest.raises(ValueError, match="^motor_ratios:"):
        c.tick(40, 40, None, (1, 2, 3))
    with pytest.raises(ValueError, match="^idle_thrust:"):
        SupervisorWatchdog(-1)
