"""The high-level commander of ``crtp_commander_high_level.c``
(crazyflie_sil.firmware.high_level_commander)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crazyflie_sil.firmware.high_level_commander import (
    EBUSY,
    HL_DIVIDER,
    MAX_PIECES,
    NUM_TRAJECTORY_DEFINITIONS,
    TRAJECTORY_MEMORY_SIZE,
    HighLevelCommander,
    firmware_time,
)
from crazyflie_sil.firmware.planner import PlannerState
from crazyflie_sil.firmware.setpoint import AXES, Mode, Setpoint

GROUND = ((0.2, -0.3, 0.01), (0.0, 0.0, 0.0), 30.0)   # state estimate: position, velocity, yaw°


def modes(sp: Setpoint) -> dict[str, Mode]:
    return dict(zip(AXES, sp.mode, strict=True))


def is_null(sp: Setpoint | None) -> bool:
    return (sp is not None and all(m == Mode.DISABLE for m in sp.mode)
            and float(sp.thrust) == 0.0 and all(float(c) == 0.0 for c in sp.position))


def run(hl: HighLevelCommander, t0: float, t1: float, state=GROUND) -> list[tuple[float,
                                                                                   object]]:
    """Updates every 10 ms from t0 to t1 (inclusive) with a fixed state estimate."""
    out = []
    n = round((t1 - t0) / 0.01)
    for k in range(n + 1):
        t = t0 + 0.01 * k
        out.append((t, hl.update(t, *state)))
    return out


def flying(t: float = 1.0, height: float = 1.0, duration: float = 2.0) -> HighLevelCommander:
    hl = HighLevelCommander()
    hl.update(t - 0.01, *GROUND)
    assert hl.takeoff(t, height, duration) == 0
    return hl


def test_idle_emits_null_setpoint_and_tracks_the_state() -> None:
    hl = HighLevelCommander()
    assert hl.view.state == PlannerState.IDLE and hl.is_stopped()
    sp = hl.update(0.5, (1.0, 2.0, 3.0), (0.1, 0.2, 0.3), 90.0)
    assert is_null(sp)
    pos, vel, yaw = hl.last_setpoint
    assert pos == (1.0, 2.0, 3.0) and vel == pytest.approx((0.1, 0.2, 0.3))
    assert yaw == pytest.approx(math.pi / 2, rel=1e-7)
    assert HL_DIVIDER == 10


def test_takeoff_setpoints_then_hover() -> None:
    hl = flying(t=1.0, height=1.0, duration=2.0)
    assert hl.view.state == PlannerState.FLYING
    sp = hl.update(1.0, *GROUND)
    assert isinstance(sp, Setpoint) and not is_null(sp)
    m = modes(sp)
    assert all(m[a] == Mode.ABS for a in ("x", "y", "z", "yaw"))
    assert all(m[a] == Mode.DISABLE for a in ("roll", "pitch", "quat"))
    assert [float(c) for c in sp.position] == [pytest.approx(0.2), pytest.approx(-0.3),
                                               pytest.approx(0.01)]
    assert float(sp.attitude[2]) == pytest.approx(30.0, rel=1e-6)   # kept the current yaw
    mid = hl.update(2.0, *GROUND)
    assert float(mid.position[2]) == pytest.approx(0.505, abs=1e-5)
    assert float(mid.velocity[2]) == pytest.approx(2.1875 * 0.99 / 2.0, rel=1e-5)
    assert float(mid.thrust) == 0.0 and not mid.velocity_body
    assert all(isinstance(c, np.float32) for c in (*mid.position, *mid.jerk))
    # at t = 3.0 itself the polynomial is still evaluated (t − t_begin <= duration): its end
    # derivatives are 0 to float32 precision; after it, the end hold's are exactly 0
    end = hl.update(3.0, *GROUND)
    assert float(end.position[2]) == pytest.approx(1.0, abs=5e-6)
    assert [float(c) for c in (*end.velocity, *end.acceleration)] == pytest.approx(
        [0.0] * 6, abs=1e-4)
    for t in (3.01, 10.0):
        sp = hl.update(t, *GROUND)
        assert sp.position == end.position
        assert [float(c) for c in (*sp.velocity, *sp.acceleration, *sp.jerk)] == [0.0] * 9
        assert [float(c) for c in sp.attitude_rate] == [0.0] * 3
    assert hl.last_setpoint[0][2] == pytest.approx(1.0, abs=5e-6)
    # takeoff is only accepted when IDLE
    assert hl.takeoff(10.0, 2.0, 1.0) == 1
    assert float(hl.update(10.5, *GROUND).position[2]) == pytest.approx(1.0, abs=5e-6)


def test_takeoff_with_yaw_turns_the_short_way_in_degrees() -> None:
    hl = HighLevelCommander()
    hl.update(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 170.0)
    assert hl.takeoff(0.0, 1.0, 1.0, yaw=math.radians(-170.0)) == 0
    yaws = [float(sp.attitude[2]) for _, sp in run(hl, 0.0, 1.0, ((0, 0, 0), (0, 0, 0), 170.0))]
    assert yaws == sorted(yaws) and yaws[-1] == pytest.approx(190.0, abs=1e-3)
    rates = [float(sp.attitude_rate[2]) for _, sp in run(hl, 0.0, 1.0)]
    assert max(rates) == pytest.approx(2.1875 * 20.0, rel=1e-3)   # deg/s


def test_land_goes_idle_and_null_at_its_end() -> None:
    hl = flying(t=0.0)
    run(hl, 0.0, 3.0)
    assert hl.land(3.0, 0.0, 2.0) == 0
    assert hl.view.state == PlannerState.LANDING
    assert hl.land(3.5, 0.0, 2.0) == 1     # refused only while already landing
    out = run(hl, 3.0, 6.0)
    landing = [(t, sp) for t, sp in out if t < 5.0 - 1e-9]
    assert all(not is_null(sp) for _, sp in landing)
    assert float(landing[-1][1].position[2]) < 0.01
    # from the tick that reaches the end: the null setpoint, planner IDLE
    assert all(is_null(sp) for t, sp in out if t >= 5.0 - 1e-9)
    assert hl.view.state == PlannerState.IDLE
    # IDLE tracks the state again: a new takeoff starts from the estimate
    assert hl.last_setpoint[0] == pytest.approx(GROUND[0])
    assert hl.takeoff(6.0, 0.5, 1.0) == 0


def test_land_is_accepted_from_flying_and_idle() -> None:
    hl = flying()
    assert hl.land(1.5, 0.0, 1.0) == 0
    idle = HighLevelCommander()
    assert idle.land(0.0, 0.0, 1.0) == 0 and idle.view.state == PlannerState.LANDING


def test_stop_and_disable() -> None:
    hl = flying()
    hl.update(1.5, *GROUND)
    assert hl.stop() == 0
    assert is_null(hl.update(1.6, *GROUND))
    hl.disable()
    state = ((5.0, 6.0, 7.0), (0.5, 0.0, 0.0), 0.0)
    assert hl.update(1.7, *state) is None                   # no opinion
    assert hl.last_setpoint[0] == (5.0, 6.0, 7.0)            # but tracks the estimate
    assert hl.takeoff(1.8, 1.0, 1.0) == 1                    # takeoff needs IDLE


def test_go_to_always_accepted_and_flies_from_the_ground() -> None:
    hl = HighLevelCommander()
    moving = ((0.0, 0.0, 0.5), (0.4, 0.0, 0.0), 0.0)
    hl.update(0.0, *moving)
    assert hl.go_to(0.0, 1.0, 0.0, 0.5, 0.0, 2.0) == 0
    assert hl.view.state == PlannerState.FLYING
    sp = hl.update(0.0, *moving)
    # from IDLE the plan starts at the estimate, with its velocity and zero acceleration
    assert float(sp.velocity[0]) == pytest.approx(0.4)
    assert float(sp.acceleration[0]) == 0.0
    assert float(hl.update(2.0, *moving).position[0]) == pytest.approx(1.0, abs=1e-5)
    # while flying, from the plan's evaluation: continuous
    t0 = 2.5
    assert hl.go_to(t0 - 0.5, 0.0, 1.0, 1.0, 0.0, 2.0) == 0
    before = hl.update(t0, *moving)
    assert hl.go_to(t0, 0.5, 0.5, 0.5, 1.0, 1.0, relative=True) == 0
    after = hl.update(t0, *moving)
    for a, b in ((after.position, before.position), (after.velocity, before.velocity),
                 (after.acceleration, before.acceleration)):
        assert [float(c) for c in a] == pytest.approx([float(c) for c in b], abs=2e-5)
    end = hl.update(t0 + 1.0, *moving)
    goal = [float(c) + 0.5 for c in before.position]
    assert [float(c) for c in end.position] == pytest.approx(goal, abs=1e-4)


def test_go_to_linear() -> None:
    hl = flying(t=0.0)
    run(hl, 0.0, 2.0)
    assert hl.go_to(2.0, 1.2, -0.3, 1.0, 0.0, 1.0, linear=True) == 0
    for _, sp in run(hl, 2.0, 3.0):
        assert [float(c) for c in sp.velocity] == pytest.approx([1.0, 0.0, 0.0], abs=2e-5)


def test_group_mask() -> None:
    hl = HighLevelCommander({"hlCommander.groupmask": 0b0010})
    hl.update(0.0, *GROUND)
    assert hl.takeoff(0.0, 1.0, 1.0, group_mask=0b0100) == 0     # not ours: ignored
    assert hl.view.state == PlannerState.IDLE
    assert hl.takeoff(0.0, 1.0, 1.0, group_mask=0b0110) == 0
    assert hl.view.state == PlannerState.FLYING
    assert hl.stop(group_mask=0b1000) == 0 and hl.view.state == PlannerState.FLYING
    assert hl.stop(group_mask=0) == 0 and hl.view.state == PlannerState.IDLE  # all groups
    # groupmask 0 (the default): only commands to all groups reach it
    plain = HighLevelCommander()
    assert plain.takeoff(0.0, 1.0, 1.0, group_mask=0xFF) == 0
    assert plain.view.state == PlannerState.IDLE
    assert plain.in_group(0) and not plain.in_group(1)
    with pytest.raises(ValueError, match=r"^hlCommander.groupmask: .*uint8"):
        hl.set_param("hlCommander.groupmask", 256)
    with pytest.raises(ValueError, match=r"^group_mask: "):
        hl.takeoff(0.0, 1.0, 1.0, group_mask=-1)


def test_velocity_variants_use_vtoff_vland() -> None:
    hl = HighLevelCommander({"hlCommander.vtoff": 0.25})
    assert hl.params["hlCommander.vland"] == 0.5
    hl.update(0.0, (0.0, 0.0, 0.1), (0.0, 0.0, 0.0), 0.0)
    assert hl.takeoff_with_velocity(0.0, 1.0) == 0            # velocity 0 → vtoff
    assert hl.view.duration == pytest.approx(0.9 / 0.25, rel=1e-6)
    run(hl, 0.0, 4.0)
    assert hl.land_with_velocity(4.0, 0.5, velocity=0.5, relative=True) == 0  # 0.5 m down
    assert hl.view.duration == pytest.approx(1.0, rel=1e-6)
    assert float(hl.update(5.0 - 0.01, *GROUND).position[2]) == pytest.approx(0.5, abs=1e-3)
    hl2 = HighLevelCommander()
    hl2.update(0.0, (0.0, 0.0, 0.2), (0.0, 0.0, 0.0), 0.0)
    hl2.takeoff_with_velocity(0.0, 0.3, velocity=-1.0, relative=True)   # ≤ 0 → vtoff 0.5
    assert hl2.view.duration == pytest.approx(0.6, rel=1e-6)
    assert float(hl2.update(0.6, *GROUND).position[2]) == pytest.approx(0.5, abs=1e-6)
    with pytest.raises(ValueError, match=r"^hlCommander.vmax: not a high-level"):
        HighLevelCommander({"hlCommander.vmax": 1.0})


def rest_piece(duration: float, dx: float, yaw_rate: float = 0.0) -> list[float]:
    """33 floats: x from 0 by dx rest to rest, yaw = yaw_rate·t, y = z = 0."""
    T = duration
    x = [0, 0, 0, 0, 35 * dx / T**4, -84 * dx / T**5, 70 * dx / T**6, -20 * dx / T**7]
    return x + [0.0] * 16 + [0.0, yaw_rate] + [0.0] * 6 + [duration]


def test_trajectory_memory_limits() -> None:
    hl = HighLevelCommander()
    assert MAX_PIECES == 31 and NUM_TRAJECTORY_DEFINITIONS == 31
    assert TRAJECTORY_MEMORY_SIZE == 4096
    pieces = [rest_piece(1.0, 0.1)] * MAX_PIECES
    assert hl.upload_trajectory(30, pieces) == 0              # 31 pieces, the last id
    assert hl.is_trajectory_defined(30) and not hl.is_trajectory_defined(0)
    with pytest.raises(ValueError, match=r"^pieces: 32 pieces .* holds 4096"):
        hl.upload_trajectory(0, pieces + [rest_piece(1.0, 0.1)])
    with pytest.raises(ValueError, match=r"^pieces: 1 pieces .* from offset 4000"):
        hl.write_trajectory_memory(4000, [rest_piece(1.0, 0.1)])
    with pytest.raises(ValueError, match=r"^trajectory_id: .*31 trajectory ids"):
        hl.define_trajectory(31, 0, 1)
    with pytest.raises(ValueError, match=r"^trajectory_id: "):
        hl.start_trajectory(0.0, 31)
    with pytest.raises(ValueError, match=r"^n_pieces: 2 pieces .* past the 4096"):
        hl.define_trajectory(1, 4096 - 132, 2)
    with pytest.raises(ValueError, match=r"^n_pieces: must be >= 1"):
        hl.define_trajectory(1, 0, 0)
    with pytest.raises(ValueError, match=r"^offset: "):
        hl.define_trajectory(1, -4, 1)
    with pytest.raises(ValueError, match=r"^pieces: piece 0 has 32 floats"):
        hl.write_trajectory_memory(0, [rest_piece(1.0, 0.1)[:32]])
    assert hl.define_trajectory(1, 4096 - 132, 1) == 0       # the last piece fits


def test_start_trajectory_relative_reversed_timescale() -> None:
    hl = flying(t=0.0)
    run(hl, 0.0, 2.0)
    pieces = [rest_piece(1.0, 1.0), rest_piece(2.0, 0.5)]
    # the second piece starts where the first ends (x = 1)
    pieces[1][0] = 1.0
    assert hl.upload_trajectory(3, pieces, offset=264) == 0
    assert hl.start_trajectory(2.0, 3, relative=True) == 0
    v = hl.view
    assert (v.state, v.plan, v.trajectory_id, v.t_begin, v.duration) == (
        PlannerState.FLYING, "trajectory", 3, 2.0, 3.0)
    start = hl.update(2.0, *GROUND)
    assert [float(c) for c in start.position] == pytest.approx([0.2, -0.3, 1.0], abs=5e-6)
    assert float(hl.update(3.0, *GROUND).position[0]) == pytest.approx(1.2, abs=1e-6)
    assert float(hl.update(5.0, *GROUND).position[0]) == pytest.approx(1.7, abs=1e-5)
    held = hl.update(7.0, *GROUND)
    assert float(held.position[0]) == pytest.approx(1.7, abs=1e-5)
    assert hl.is_trajectory_finished(5.0) and not hl.is_trajectory_finished(4.99)
    # reversed at half speed: from the end back to the (shifted) start
    assert hl.start_trajectory(7.0, 3, timescale=2.0, relative=True, reversed=True) == 0
    assert hl.view.duration == 6.0 and hl.view.reversed
    first = hl.update(7.0, *GROUND)
    assert float(first.position[0]) == pytest.approx(1.7, abs=1e-5)
    assert float(hl.update(11.0, *GROUND).position[0]) == pytest.approx(1.2, abs=1e-5)
    # the reversed start (the trajectory's end, x = 1.5) was shifted to x = 1.7: it ends
    # 1.5 back, at 0.2
    assert float(hl.update(13.0, *GROUND).position[0]) == pytest.approx(0.2, abs=1e-5)
    # absolute: jumps to the trajectory's own coordinates
    assert hl.start_trajectory(14.0, 3) == 0
    assert float(hl.update(14.0, *GROUND).position[2]) == 0.0


def test_start_trajectory_relative_yaw_and_undefined_ids() -> None:
    hl = HighLevelCommander()
    hl.update(0.0, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 90.0)
    assert hl.go_to(0.0, 0.0, 0.0, 1.0, math.pi / 2, 0.0) == 0   # T = 0: at the goal at once
    hl.upload_trajectory(0, [rest_piece(1.0, 1.0, yaw_rate=0.3)])
    assert hl.start_trajectory(0.0, 5) == 0                      # undefined: nothing happens
    assert hl.view.plan == "planned"
    assert hl.start_trajectory(0.0, 0, relative=True, relative_yaw=True) == 0
    end = hl.update(1.0, (0.0, 0.0, 1.0), (0.0, 0.0, 0.0), 90.0)
    assert [float(c) for c in end.position] == pytest.approx([0.0, 1.0, 1.0], abs=1e-6)
    assert float(end.attitude[2]) == pytest.approx(90.0 + math.degrees(0.3), abs=1e-4)
    assert float(end.attitude_rate[2]) == pytest.approx(math.degrees(0.3), rel=1e-5)


def test_trajectory_pieces_are_stored_as_float32() -> None:
    hl = HighLevelCommander()
    piece = rest_piece(1.0, 0.1)
    piece[24] = 0.1                           # yaw constant term
    hl.upload_trajectory(0, [piece])
    hl.start_trajectory(0.0, 0)
    sp = hl.update(0.0, *GROUND)
    assert float(sp.attitude[2]) == pytest.approx(math.degrees(float(np.float32(0.1))),
                                                  rel=1e-7)
    assert hl.planner.trajectory.pieces[0].p[3][0] == np.float32(0.1)


def test_block_stops_and_refuses_planning_commands() -> None:
    hl = flying()
    hl.block(True)
    assert hl.is_blocked and hl.view.blocked and hl.view.state == PlannerState.IDLE
    assert hl.takeoff(2.0, 1.0, 1.0) == EBUSY
    assert hl.go_to(2.0, 0.0, 0.0, 1.0, 0.0, 1.0) == EBUSY
    assert hl.land(2.0, 0.0, 1.0) == EBUSY
    assert hl.start_trajectory(2.0, 0) == EBUSY
    assert hl.stop() == 0
    hl.block(False)
    assert hl.takeoff(2.0, 1.0, 1.0) == 0


def test_firmware_time_is_a_double_division_rounded_once() -> None:
    usec = 123_456_789
    t = firmware_time(usec)
    assert isinstance(t, np.float32) and t == np.float32(123.456789)
    assert t != np.float32(usec) / np.float32(1e6)   # not the float32 division
    with pytest.raises(ValueError, match=r"^usec: "):
        firmware_time(-1)
    # commands and updates take that float32 time: a plan started at t0 is finished exactly
    # when the float32 difference reaches its duration
    hl = HighLevelCommander()
    hl.update(t, *GROUND)
    hl.takeoff(t, 1.0, 1.0)
    assert hl.view.t_begin == float(t)
    assert not hl.is_trajectory_finished(firmware_time(usec + 999_990))
    assert hl.is_trajectory_finished(firmware_time(usec + 1_000_000))
