"""The waypoint commander: hold/pass rules and flight time (design.md §6, report §IV).

Runs at the position rate (100 Hz) on the state estimate, as the lab's commander did on the
drone's estimate. Waypoint *i* is reached inside the tolerance ball; a waypoint with a hold
time must stay inside for that long, and leaving the ball restarts the hold. Flight time runs
from the first setpoint to the end of the last hold. Time is counted in integer plant ticks,
so "held for 1 s" is exact, not subject to float accumulation.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

from crazyflie_sil.flight.plan import FlightPlan
from crazyflie_sil.flight.status import Status

# the commander's states (the names its callers import)
WAITING, FLYING = Status.WAITING, Status.FLYING
COMPLETE, CRASHED, TIMEOUT = Status.COMPLETE, Status.CRASHED, Status.TIMEOUT


def status_text(status: Status, index: int, n_waypoints: int, t: float) -> str:
    """The flight_status message: compact JSON a human and a tool can both read (also what
    the kernel's flight reports, from its status code and waypoint index)."""
    return json.dumps({"status": Status(status).value, "waypoint": min(index + 1, n_waypoints),
                       "of": n_waypoints, "t": round(t, 6)})


@dataclass
class WaypointRecord:
    index: int
    position: tuple[float, float, float]
    hold: float
    t_start: float | None = None     # became the active setpoint
    t_reached: float | None = None   # first entry into the ball
    t_done: float | None = None      # hold finished (or passed)
    entries: int = 0                 # how many times the ball was entered (restarts = entries-1)

    @property
    def segment_time(self) -> float | None:
        """Time spent on this waypoint, from becoming active to done (report Figs. 6/9)."""
        if self.t_start is None or self.t_done is None:
            return None
        return self.t_done - self.t_start


@dataclass
class Commander:
    """State machine over a :class:`FlightPlan`; :meth:`update` once per position tick."""

    plan: FlightPlan
    dt: float = 0.002
    status: Status = WAITING
    index: int = 0
    t_first: float | None = None
    t_end: float | None = None
    records: list[WaypointRecord] = field(default_factory=list)
    _hold_start_tick: int | None = None
    _tol2: float = 0.0

    def __post_init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.status = WAITING
        self.index = 0
        self.t_first = None
        self.t_end = None
        self._hold_start_tick = None
        self._tol2 = self.plan.tolerance * self.plan.tolerance
        self.records = [WaypointRecord(i, w.position, w.hold)
                        for i, w in enumerate(self.plan.waypoints)]

    @property
    def done(self) -> bool:
        return self.status.ends_flight

    @property
    def flight_time(self) -> float | None:
        if self.t_first is None or self.t_end is None:
            return None
        return self.t_end - self.t_first

    def setpoint(self) -> tuple[float, float, float, float]:
        """The current setpoint (x, y, z, yaw_deg); the last waypoint once complete."""
        i = min(self.index, len(self.plan.waypoints) - 1)
        x, y, z = self.plan.waypoints[i].position
        return (x, y, z, self.plan.yaw_deg)

    def update(self, tick: int, position: tuple[float, float, float]) -> bool:
        """Advance on the estimate at plant tick ``tick``; returns True if the status changed."""
        if self.done:
            return False
        t = tick * self.dt
        changed = False
        if self.status == WAITING:
            self.status = FLYING
            self.t_first = t
            self.records[0].t_start = t
            changed = True
        while True:  # a hold-0 waypoint may be passed in the same tick as the next starts
            rec = self.records[self.index]
            wx, wy, wz = rec.position
            dx, dy, dz = position[0] - wx, position[1] - wy, position[2] - wz
            inside = dx * dx + dy * dy + dz * dz <= self._tol2
            if not inside:
                self._hold_start_tick = None
                return changed
            if self._hold_start_tick is None:
                self._hold_start_tick = tick
                rec.entries += 1
                if rec.t_reached is None:
                    rec.t_reached = t
            hold_ticks = round(rec.hold / self.dt)
            if tick - self._hold_start_tick < hold_ticks:
                return changed
            rec.t_done = t
            self._hold_start_tick = None
            self.index += 1
            changed = True
            if self.index >= len(self.records):
                self.status = COMPLETE
                self.t_end = t
                return changed
            self.records[self.index].t_start = t

    def end(self, tick: int, status: Status | str) -> None:
        """End the flight early (crash, timeout, interrupted) at plant tick ``tick``."""
        if not self.done:
            self.status = Status(status)
            self.t_end = tick * self.dt

    def status_text(self, t: float) -> str:
        """The flight_status message of the commander's state at time ``t``."""
        return status_text(self.status, self.index, len(self.records), t)

    def summary(self) -> dict:
        """Status, flight time and time per waypoint, as plain data."""
        def r(x: float | None) -> float | None:
            return None if x is None or not math.isfinite(x) else round(x, 6)

        return {
            "status": self.status.value,
            "flight_time": r(self.flight_time),
            "waypoints": [
                {"index": rec.index + 1, "position": list(rec.position), "hold": rec.hold,
                 "t_start": r(rec.t_start), "t_reached": r(rec.t_reached),
                 "t_done": r(rec.t_done), "time": r(rec.segment_time),
                 "restarts": max(rec.entries - 1, 0)}
                for rec in self.records
            ],
        }
