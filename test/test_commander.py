"""Commander hold/pass rules and flight time on scripted positions (design.md §6)."""

from __future__ import annotations

import json

from crazyflie_sil.flight.commander import COMPLETE, FLYING, Commander
from crazyflie_sil.flight.plan import FlightPlan, Waypoint

DT = 0.002


def _plan(holds):
    wps = tuple(Waypoint((float(i), 0.0, 1.0), h) for i, h in enumerate(holds))
    return FlightPlan("t", wps, tolerance=0.05)


def _fly(cmd: Commander, path, start=0, step=5):
    """Feed positions every ``step`` ticks; path(tick) -> position."""
    k = start
    while not cmd.done and k < 100_000:
        cmd.update(k, path(k))
        k += step
    return k


def test_hold_counts_exactly_and_flight_time_adds_up():
    cmd = Commander(_plan([1.0, 1.0]), DT)
    # at waypoint 0 from t=0; jump to waypoint 1 once the commander asks for it
    _fly(cmd, lambda k: cmd.setpoint()[:3])
    s = cmd.summary()
    assert s["status"] == COMPLETE
    # waypoint 1 is seen at the next 100 Hz update after it became active (+10 ms)
    assert s["waypoints"][0]["time"] == 1.0 and s["waypoints"][1]["time"] == 1.01
    assert s["flight_time"] == 2.01
    assert sum(w["time"] for w in s["waypoints"]) == s["flight_time"]


def test_leaving_the_ball_restarts_the_hold():
    cmd = Commander(_plan([1.0]), DT)

    def path(k):  # inside, out for 0.1 s at t=0.5 s, then inside
        return (0.0, 0.0, 1.0) if not 250 <= k < 300 else (0.0, 0.2, 1.0)

    _fly(cmd, path)
    rec = cmd.records[0]
    assert rec.entries == 2
    assert abs(cmd.flight_time - 1.6) < 1e-9  # restarted at t=0.6, held until 1.6
    assert cmd.summary()["waypoints"][0]["restarts"] == 1


def test_pass_waypoints_complete_on_first_entry_and_chain_in_one_tick():
    cmd = Commander(_plan([0.0, 0.0]), DT)
    cmd.update(0, (5.0, 0.0, 1.0))
    assert cmd.status == FLYING and cmd.index == 0
    changed = cmd.update(5, (0.0, 0.0, 1.0))
    assert changed and cmd.index == 1
    cmd.update(10, (1.0, 0.0, 1.03))
    assert cmd.status == COMPLETE and cmd.flight_time == 10 * DT


def test_status_text_is_json_and_end_marks_crash():
    cmd = Commander(_plan([1.0]), DT)
    cmd.update(0, (3.0, 0.0, 1.0))
    cmd.end(100, "crashed")
    msg = json.loads(cmd.status_text(0.2))
    assert msg == {"status": "crashed", "waypoint": 1, "of": 1, "t": 0.2}
    assert cmd.done and cmd.flight_time == 0.2
