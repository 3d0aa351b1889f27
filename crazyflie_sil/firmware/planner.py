"""The high-level commander's planning state machine (``planner.c``), commander.md §4.

A :class:`Planner` is what follows one trajectory at a time: either its own single-piece plan
(takeoff, land, go_to — :func:`~.pptraj.piecewise_plan_7th_order_no_jerk`) or an uploaded
piecewise trajectory (start_trajectory). Its state (:class:`PlannerState`):

* ``IDLE`` (0): motors off; :meth:`Planner.current_goal` is invalid (NaN position);
* ``FLYING`` (1): follow the trajectory, then hold its end point (the end hold of
  :func:`~.pptraj.piecewise_eval`);
* ``LANDING`` (3): follow it, and at its end go to ``IDLE`` — the evaluation that notices the
  end still returns the (held) final point, but the state is already ``IDLE``;
* ``DISABLED`` (4): no opinion (preempted by streaming setpoints), motors not requested off.

Transitions: takeoff only from ``IDLE`` (else refused, result 1); land from anything but
``LANDING``; go_to and start_trajectory always (→ ``FLYING``); stop → ``IDLE``; disable →
``DISABLED``. Yaw goals take the shortest way: both yaws are normalised into [−π, π] and the
goal is ``current + shortest_signed_angle(current, goal)``, so the polynomial may end outside
[−π, π]. A go_to starts from the current evaluation (position, velocity, acceleration, yaw,
and ω_z = z_b.z·ψ̇ taken as the yaw rate, so a tilted vehicle's yaw rate shrinks a little at
each go_to) and ends at rest; ``relative`` adds the goal to the current position and yaw;
``linear`` instead gives both ends the velocity Δp/T and yaw rate Δψ/T with zero acceleration
(a straight constant-speed line). start_trajectory with ``relative`` shifts the trajectory so
it starts at ``start_from``, evaluating its start with zero shift (the reversed start if
``reversed``); with ``relative_yaw`` too it rotates the forward evaluation about z by the
shortest angle from the trajectory's start yaw to ``start_yaw`` — about the world origin and
before the shift, which was computed unrotated, so a trajectory whose start is not the origin
starts off ``start_from`` by (R − I)·p_start (as the firmware does).

Times are the firmware's float32 seconds; yaw in radians; every value float32 (:mod:`.cfloat`).
Results are the C's ``int`` (0 accepted, 1 refused). Followed: bitcraze/crazyflie-firmware
``src/modules/src/planner.c`` / ``planner.h`` with ``linear`` go_to and ``relative_yaw``
(2025). Not emulated: the compressed trajectories and ``plan_spiral_from``.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import IntEnum

import numpy as np

from .cfloat import ZERO, f32
from .pptraj import (
    PiecewiseTraj,
    Poly4d,
    TrajPoint,
    normalize_radians,
    piecewise_eval,
    piecewise_eval_reversed,
    piecewise_is_finished,
    piecewise_plan_7th_order_no_jerk,
    shortest_signed_angle_radians,
    traj_eval_invalid,
)

__all__ = ["Planner", "PlannerState"]

Vec = tuple[np.float32, np.float32, np.float32]
_VZERO: Vec = (ZERO, ZERO, ZERO)
_ONE = f32(1.0)


class PlannerState(IntEnum):
    """``enum trajectory_state``."""

    IDLE = 0
    FLYING = 1
    LANDING = 3
    DISABLED = 4


def _vec(v: Sequence[float], name: str) -> Vec:
    if len(v) != 3:
        raise ValueError(f"{name}: expected 3 values, got {len(v)}")
    return (f32(v[0]), f32(v[1]), f32(v[2]))


class Planner:
    """``struct planner`` and the ``plan_*`` functions (module docstring).

    ``trajectory`` is the one being followed (``None`` before the first plan):
    ``planned_trajectory`` (the planner's own single piece) or an uploaded one passed to
    :meth:`start_trajectory`, which the planner then shares with its owner, as the C's pointer.
    """

    __slots__ = ("state", "reversed", "trajectory", "planned_trajectory")

    def __init__(self) -> None:
        """``plan_init``."""
        self.state = PlannerState.IDLE
        self.reversed = False
        self.trajectory: PiecewiseTraj | None = None
        self.planned_trajectory = PiecewiseTraj([Poly4d(0.0)])

    # -------------------------------------------------------------- state

    def stop(self) -> None:
        """``plan_stop``: → IDLE (motors off)."""
        self.state = PlannerState.IDLE

    def is_stopped(self) -> bool:
        """``plan_is_stopped``."""
        return self.state == PlannerState.IDLE

    def disable(self) -> None:
        """``plan_disable``: → DISABLED."""
        self.state = PlannerState.DISABLED

    def is_disabled(self) -> bool:
        """``plan_is_disabled``."""
        return self.state == PlannerState.DISABLED

    def is_finished(self, t: float) -> bool:
        """``plan_is_finished``: true without a trajectory, else ``t − t_begin >= duration``."""
        if self.trajectory is None:
            return True
        return piecewise_is_finished(self.trajectory, f32(t))

    # -------------------------------------------------------------- evaluation

    def eval(self, t: float) -> TrajPoint:
        """``plan_eval``: the trajectory at ``t``, forward or reversed, whatever the state."""
        if self.trajectory is None:
            return traj_eval_invalid()  # the C would dereference NULL
        if self.reversed:
            return piecewise_eval_reversed(self.trajectory, f32(t))
        return piecewise_eval(self.trajectory, f32(t))

    def current_goal(self, t: float) -> TrajPoint:
        """``plan_current_goal``: LANDING past its end → IDLE, then (LANDING or FLYING) the
        evaluation at ``t``; IDLE and DISABLED give the invalid evaluation."""
        if self.state == PlannerState.LANDING:
            if self.is_finished(t):
                self.state = PlannerState.IDLE
            return self.eval(t)
        if self.state == PlannerState.FLYING:
            return self.eval(t)
        return traj_eval_invalid()

    # -------------------------------------------------------------- plans

    def _takeoff_or_landing(self, curr_pos: Vec, curr_yaw: np.float32,
                            hover_height: np.float32, hover_yaw: np.float32,
                            duration: np.float32) -> None:
        """``plan_takeoff_or_landing``: straight up or down to ``hover_height`` at rest."""
        hover_pos = (curr_pos[0], curr_pos[1], hover_height)
        hover_yaw = normalize_radians(hover_yaw)
        curr_yaw = normalize_radians(curr_yaw)
        goal_yaw = curr_yaw + shortest_signed_angle_radians(curr_yaw, hover_yaw)
        piecewise_plan_7th_order_no_jerk(self.planned_trajectory, duration,
                                         curr_pos, curr_yaw, _VZERO, ZERO, _VZERO,
                                         hover_pos, goal_yaw, _VZERO, ZERO, _VZERO)

    def _fly_planned(self, state: PlannerState, t: np.float32) -> None:
        self.reversed = False
        self.state = state
        self.planned_trajectory.t_begin = t
        self.trajectory = self.planned_trajectory

    def takeoff(self, curr_pos: Sequence[float], curr_yaw: float, hover_height: float,
                hover_yaw: float, duration: float, t: float) -> int:
        """``plan_takeoff``: refused (1) unless IDLE; else the vertical plan from ``t`` and
        FLYING (0)."""
        if self.state != PlannerState.IDLE:
            return 1
        self._takeoff_or_landing(_vec(curr_pos, "curr_pos"), f32(curr_yaw), f32(hover_height),
                                 f32(hover_yaw), f32(duration))
        self._fly_planned(PlannerState.FLYING, f32(t))
        return 0

    def land(self, curr_pos: Sequence[float], curr_yaw: float, hover_height: float,
             hover_yaw: float, duration: float, t: float) -> int:
        """``plan_land``: refused (1) when already LANDING; else the vertical plan from ``t``
        and LANDING (0)."""
        if self.state == PlannerState.LANDING:
            return 1
        self._takeoff_or_landing(_vec(curr_pos, "curr_pos"), f32(curr_yaw), f32(hover_height),
                                 f32(hover_yaw), f32(duration))
        self._fly_planned(PlannerState.LANDING, f32(t))
        return 0

    def go_to_from(self, curr_eval: TrajPoint, relative: bool, linear: bool,
                   hover_pos: Sequence[float], hover_yaw: float, duration: float,
                   t: float) -> int:
        """``plan_go_to_from``: a plan from ``curr_eval`` to ``hover_pos``/``hover_yaw``
        (module docstring: relative, linear, shortest yaw); always FLYING (0)."""
        goal = _vec(hover_pos, "hover_pos")
        goal_yaw_in = f32(hover_yaw)
        duration = f32(duration)
        pos = curr_eval.pos
        if relative:
            goal = (goal[0] + pos[0], goal[1] + pos[1], goal[2] + pos[2])
            goal_yaw_in = goal_yaw_in + curr_eval.yaw
        curr_yaw = normalize_radians(curr_eval.yaw)
        goal_yaw_in = normalize_radians(goal_yaw_in)
        delta_yaw = shortest_signed_angle_radians(curr_yaw, goal_yaw_in)
        goal_yaw = curr_yaw + delta_yaw
        if linear:
            recip = _ONE / duration   # vdiv: vscl(1.0f / duration, ·)
            vel = ((goal[0] - pos[0]) * recip, (goal[1] - pos[1]) * recip,
                   (goal[2] - pos[2]) * recip)
            omz = delta_yaw / duration
            piecewise_plan_7th_order_no_jerk(self.planned_trajectory, duration,
                                             pos, curr_yaw, vel, omz, _VZERO,
                                             goal, goal_yaw, vel, omz, _VZERO)
        else:
            piecewise_plan_7th_order_no_jerk(self.planned_trajectory, duration,
                                             pos, curr_yaw, curr_eval.vel, curr_eval.omega[2],
                                             curr_eval.acc,
                                             goal, goal_yaw, _VZERO, ZERO, _VZERO)
        self._fly_planned(PlannerState.FLYING, f32(t))
        return 0

    def go_to(self, relative: bool, linear: bool, hover_pos: Sequence[float],
              hover_yaw: float, duration: float, t: float) -> int:
        """``plan_go_to``: :meth:`go_to_from` the current goal at ``t`` (which must be valid:
        the commander calls this only when FLYING or LANDING)."""
        return self.go_to_from(self.current_goal(t), relative, linear, hover_pos, hover_yaw,
                               duration, t)

    def start_trajectory(self, trajectory: PiecewiseTraj, reversed: bool, relative: bool,
                         relative_yaw: bool, start_from: Sequence[float],
                         start_yaw: float) -> int:
        """``plan_start_trajectory``: follow ``trajectory`` (its ``t_begin``, ``timescale``
        and pieces set by the caller), FLYING (0). ``relative`` sets its ``shift`` so it starts
        at ``start_from``; ``relative_yaw`` (only with ``relative``) its ``shift_yaw``; without
        ``relative`` both are zeroed. ``start_from``/``start_yaw`` are ignored otherwise."""
        self.reversed = bool(reversed)
        self.state = PlannerState.FLYING
        self.trajectory = trajectory
        if relative:
            trajectory.shift = _VZERO
            trajectory.shift_yaw = ZERO
            if reversed:
                traj_init = piecewise_eval_reversed(trajectory, trajectory.t_begin)
            else:
                traj_init = piecewise_eval(trajectory, trajectory.t_begin)
            start = _vec(start_from, "start_from")
            p = traj_init.pos
            trajectory.shift = (start[0] - p[0], start[1] - p[1], start[2] - p[2])
            if relative_yaw:
                traj_yaw = normalize_radians(traj_init.yaw)
                yaw0 = normalize_radians(f32(start_yaw))
                trajectory.shift_yaw = shortest_signed_angle_radians(traj_yaw, yaw0)
        else:
            trajectory.shift = _VZERO
            trajectory.shift_yaw = ZERO
        return 0
