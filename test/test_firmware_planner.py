"""The planning state machine of ``planner.c`` (crazyflie_sil.firmware.planner)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crazyflie_sil.firmware.cfloat import f32
from crazyflie_sil.firmware.planner import Planner, PlannerState
from crazyflie_sil.firmware.pptraj import (
    PiecewiseTraj,
    Poly4d,
    TrajPoint,
    is_traj_eval_valid,
    piecewise_eval,
)


def fl(v) -> list[float]:
    return [float(c) for c in v]


def taken_off(t0: float = 1.0, height: float = 1.0, duration: float = 2.0) -> Planner:
    p = Planner()
    assert p.takeoff((0.5, -0.25, 0.0), 0.0, height, 0.0, duration, t0) == 0
    return p


def test_initial_state_is_idle_with_no_goal() -> None:
    p = Planner()
    assert p.state == PlannerState.IDLE and p.is_stopped() and not p.is_disabled()
    assert not is_traj_eval_valid(p.current_goal(0.0))
    assert p.is_finished(0.0)
    assert [int(s) for s in PlannerState] == [0, 1, 3, 4]


def test_takeoff_flies_up_then_hovers_and_is_refused_unless_idle() -> None:
    p = taken_off(t0=1.0, height=1.0, duration=2.0)
    assert p.state == PlannerState.FLYING
    start = p.current_goal(1.0)
    assert fl(start.pos) == [0.5, -0.25, 0.0]
    mid = p.current_goal(2.0)
    assert float(mid.pos[2]) == pytest.approx(0.5, abs=1e-6)
    assert float(mid.vel[2]) == pytest.approx(2.1875 * 1.0 / 2.0, rel=1e-6)
    assert fl(mid.pos[:2]) == [0.5, -0.25]
    for t in (3.0, 10.0):
        ev = p.current_goal(t)
        assert float(ev.pos[2]) == pytest.approx(1.0, abs=1e-6)
        assert fl(ev.vel) == [0.0, 0.0, 0.0]
    assert p.state == PlannerState.FLYING and p.is_finished(3.0) and not p.is_finished(2.9)
    assert p.takeoff((0.0, 0.0, 0.0), 0.0, 2.0, 0.0, 1.0, 4.0) == 1
    assert float(p.current_goal(4.0).pos[2]) == pytest.approx(1.0, abs=1e-6)


def test_land_goes_idle_at_its_end_returning_the_final_point() -> None:
    p = taken_off()
    assert p.land((0.5, -0.25, 1.0), 0.0, 0.0, 0.0, 2.0, 5.0) == 0
    assert p.state == PlannerState.LANDING
    assert p.land((0.5, -0.25, 1.0), 0.0, 0.0, 0.0, 2.0, 5.5) == 1   # already landing
    assert float(p.current_goal(6.0).pos[2]) == pytest.approx(0.5, abs=1e-6)
    assert p.state == PlannerState.LANDING
    final = p.current_goal(7.0)             # the evaluation that notices the end
    assert p.state == PlannerState.IDLE
    assert is_traj_eval_valid(final) and float(final.pos[2]) == pytest.approx(0.0, abs=1e-6)
    assert not is_traj_eval_valid(p.current_goal(7.01))
    # land is accepted from IDLE too
    assert p.land((0.0, 0.0, 0.3), 0.0, 0.0, 0.0, 1.0, 8.0) == 0
    assert p.state == PlannerState.LANDING


def test_stop_and_disable() -> None:
    p = taken_off()
    p.stop()
    assert p.state == PlannerState.IDLE and not is_traj_eval_valid(p.current_goal(2.0))
    p.disable()
    assert p.state == PlannerState.DISABLED and p.is_disabled()
    assert not is_traj_eval_valid(p.current_goal(2.0))
    assert p.takeoff((0, 0, 0), 0.0, 1.0, 0.0, 1.0, 3.0) == 1  # takeoff only from IDLE


def test_go_to_from_a_moving_plan_is_continuous() -> None:
    p = taken_off(t0=0.0, height=1.0, duration=2.0)
    assert p.go_to(False, False, (1.0, 1.0, 1.5), 0.8, 3.0, 0.6) == 0
    t0 = 1.7  # mid-way through the first go_to: moving and accelerating
    before = p.current_goal(t0)
    assert abs(float(before.acc[0])) > 0.1 and abs(float(before.omega[2])) > 0.1
    assert p.go_to(False, False, (-1.0, 0.0, 0.8), -0.5, 2.0, t0) == 0
    after = p.current_goal(t0)
    for a, b, tol in ((after.pos, before.pos, 1e-6), (after.vel, before.vel, 1e-6),
                      (after.acc, before.acc, 1e-5)):
        assert fl(a) == pytest.approx(fl(b), abs=tol)
    assert float(after.yaw) == pytest.approx(float(before.yaw), abs=1e-6)
    # the new yaw polynomial starts with the yaw rate ω_z = z_b.z·ψ̇ of the old evaluation
    # (firmware: plan_go_to_from takes omega.z as the yaw rate), so its own ω_z is again
    # scaled by z_b.z: tilted, the yaw rate shrinks a little at each go_to
    assert p.planned_trajectory.pieces[0].p[3][1] == before.omega[2]
    z_bz = float(after.omega[2]) / float(before.omega[2])
    assert 0.99 < z_bz < 1.0
    # and smooth just after the switch; it ends at rest at the goal
    dt = 1e-3
    nxt = p.current_goal(t0 + dt)
    for k in range(3):
        assert float(nxt.pos[k]) == pytest.approx(float(before.pos[k]) +
                                                  float(before.vel[k]) * dt, abs=1e-5)
    end = p.current_goal(t0 + 2.0)
    assert fl(end.pos) == pytest.approx([-1.0, 0.0, 0.8], abs=2e-5)
    assert float(end.yaw) == pytest.approx(-0.5, abs=1e-5)


def test_go_to_relative_adds_to_current_position_and_yaw() -> None:
    p = taken_off(t0=0.0)
    assert p.go_to(True, False, (1.0, -1.0, 0.5), 0.5, 2.0, 3.0) == 0
    end = p.current_goal(5.0)
    assert fl(end.pos) == pytest.approx([1.5, -1.25, 1.5], abs=1e-6)
    assert float(end.yaw) == pytest.approx(0.5, abs=1e-6)


def test_go_to_linear_is_a_constant_speed_line() -> None:
    p = taken_off(t0=0.0)
    assert p.go_to(False, True, (2.5, -0.25, 1.0), 1.0, 2.0, 3.0) == 0
    for k in range(21):
        t = 3.0 + 2.0 * k / 20
        ev = p.current_goal(t)
        assert fl(ev.vel) == pytest.approx([1.0, 0.0, 0.0], abs=2e-5)
        assert fl(ev.acc) == pytest.approx([0.0, 0.0, 0.0], abs=2e-4)
        assert float(ev.pos[0]) == pytest.approx(0.5 + (t - 3.0), abs=1e-5)
        assert float(ev.omega[2]) == pytest.approx(0.5, abs=2e-5)
    # the line ends at its goal and then holds it at rest
    held = p.current_goal(6.0)
    assert fl(held.pos) == pytest.approx([2.5, -0.25, 1.0], abs=1e-5)
    assert fl(held.vel) == [0.0, 0.0, 0.0]


def test_yaw_takes_the_shortest_way_across_pi() -> None:
    p = Planner()
    start = TrajPoint(pos=(f32(0), f32(0), f32(1)), yaw=f32(3.0))
    assert p.go_to_from(start, False, False, (0.0, 0.0, 1.0), -3.0, 1.0, 0.0) == 0
    yaws = [float(p.current_goal(k / 10).yaw) for k in range(11)]
    assert yaws == sorted(yaws)                    # +0.28 rad through π, not −6 rad
    assert yaws[-1] == pytest.approx(2 * math.pi - 3.0, abs=3e-5)
    # a yaw given beyond ±π is normalised first
    q = Planner()
    q.takeoff((0, 0, 0), 0.0, 1.0, 2 * math.pi + 0.25, 1.0, 0.0)
    assert float(q.current_goal(1.0).yaw) == pytest.approx(0.25, abs=1e-5)


def uploaded(t_begin: float = 0.0, timescale: float = 1.0) -> PiecewiseTraj:
    """x: 0 → 1 along a rest-to-rest profile in 1 s; yaw 0 → 0.3 linearly; z = 0."""
    s = [0, 0, 0, 0, 35, -84, 70, -20]
    return PiecewiseTraj([Poly4d(1.0, x=s, yaw=[0, 0.3, 0, 0, 0, 0, 0, 0])],
                         t_begin=t_begin, timescale=timescale)


def test_start_trajectory_absolute_and_relative() -> None:
    p = taken_off()
    traj = uploaded(t_begin=4.0)
    assert p.start_trajectory(traj, False, False, False, (9, 9, 9), 1.0) == 0
    assert p.state == PlannerState.FLYING
    assert fl(p.current_goal(4.0).pos) == [0.0, 0.0, 0.0]
    traj = uploaded(t_begin=4.0)
    p.start_trajectory(traj, False, True, False, (0.5, -0.25, 1.0), 1.0)
    assert fl(traj.shift) == [0.5, -0.25, 1.0]
    assert fl(p.current_goal(4.0).pos) == [0.5, -0.25, 1.0]
    assert fl(p.current_goal(5.0).pos) == pytest.approx([1.5, -0.25, 1.0], abs=1e-6)
    assert float(p.current_goal(5.0).yaw) == pytest.approx(0.3, abs=1e-6)
    # without relative, shift and shift_yaw are cleared again
    p.start_trajectory(traj, False, False, True, (0.5, -0.25, 1.0), 1.0)
    assert fl(traj.shift) == [0.0, 0.0, 0.0] and float(traj.shift_yaw) == 0.0


def test_start_trajectory_relative_yaw_rotates_about_the_start() -> None:
    p = taken_off()
    traj = uploaded(t_begin=4.0)
    p.start_trajectory(traj, False, True, True, (0.5, -0.25, 1.0), math.pi / 2)
    assert float(traj.shift_yaw) == pytest.approx(math.pi / 2, abs=1e-6)
    assert fl(p.current_goal(4.0).pos) == pytest.approx([0.5, -0.25, 1.0], abs=1e-6)
    end = p.current_goal(5.0)
    # the +x trajectory now goes +y from the start; yaw starts at the current yaw
    assert fl(end.pos) == pytest.approx([0.5, 0.75, 1.0], abs=1e-6)
    assert float(p.current_goal(4.0).yaw) == pytest.approx(math.pi / 2, abs=1e-6)
    assert float(end.yaw) == pytest.approx(math.pi / 2 + 0.3, abs=1e-6)
    mid = p.current_goal(4.5)
    assert float(mid.vel[1]) == pytest.approx(2.1875, rel=1e-5)
    assert abs(float(mid.vel[0])) < 1e-6


def test_relative_yaw_rotates_about_the_origin_before_the_shift() -> None:
    # firmware behaviour: the shift is computed unrotated, so a start away from the origin
    # is itself rotated: the trajectory starts at R·p0 + (start − p0)
    p = taken_off()
    traj = uploaded(t_begin=4.0)
    traj.pieces[0].p[0][0] = f32(1.0)    # starts at x = 1
    p.start_trajectory(traj, False, True, True, (0.0, 0.0, 1.0), math.pi / 2)
    assert fl(p.current_goal(4.0).pos) == pytest.approx([-1.0, 1.0, 1.0], abs=1e-6)


def test_start_trajectory_reversed_and_timescale() -> None:
    p = taken_off()
    traj = uploaded(t_begin=4.0, timescale=2.0)
    p.start_trajectory(traj, True, True, True, (0.5, -0.25, 1.0), math.pi / 2)
    # reversed: starts at the trajectory's end, shifted there; shift_yaw is not applied
    assert fl(traj.shift) == pytest.approx([-0.5, -0.25, 1.0], abs=1e-6)
    assert fl(p.current_goal(4.0).pos) == pytest.approx([0.5, -0.25, 1.0], abs=1e-6)
    assert float(p.current_goal(4.0).yaw) == pytest.approx(0.3, abs=1e-6)
    mid = p.current_goal(5.0)   # half-way at timescale 2: half the speed, backwards
    assert float(mid.vel[0]) == pytest.approx(-2.1875 / 2, rel=1e-5)
    assert not p.is_finished(5.99) and p.is_finished(6.0)
    end = p.current_goal(6.5)
    assert fl(end.pos) == pytest.approx([-0.5, -0.25, 1.0], abs=1e-6)
    assert float(end.yaw) == 0.0 and fl(end.vel) == [0.0, 0.0, 0.0]


def test_values_are_float32() -> None:
    p = taken_off()
    ev = p.current_goal(1.5)
    assert all(isinstance(c, np.float32) for v in (ev.pos, ev.vel, ev.acc, ev.jerk, ev.omega)
               for c in v)
    assert isinstance(ev.yaw, np.float32)
    assert isinstance(piecewise_eval(p.planned_trajectory, f32(1.5)).pos[0], np.float32)
