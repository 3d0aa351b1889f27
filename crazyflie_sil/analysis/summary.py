"""One flight's metrics dict from a :class:`~crazyflie_sil.analysis.load.FlightData`.

Why a separate step from :mod:`metrics`: this is where the sources are chosen — the run
record's end summary when the bag has one (the commander's own numbers, exact to the tick),
otherwise the commander's rules replayed on the recorded estimate at the setpoint stamps
(which is what the commander saw, so a complete bag gives the same numbers; the report checks
that and records the largest difference as ``cross_check``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from crazyflie_sil.analysis import metrics as M
from crazyflie_sil.analysis.load import FlightData
from crazyflie_sil.flight.status import FLIGHT_ENDS, Status

TERMINAL = (*FLIGHT_ENDS, Status.ABORTED)
"""The recorded statuses that end a flight or a run (an interrupted run's bag keeps its
last flight status instead)."""
POSITION_RATE = 100.0  # Hz, the commander's rate (design.md §4)


def run_config(data: FlightData) -> dict[str, Any]:
    """Profile, firmware variant, seed, plan, gains and version from the run record."""
    rec = data.run_start or data.run_end
    if rec is None:
        return {}
    cfg = data.config
    run = cfg.get("run") if isinstance(cfg.get("run"), dict) else {}
    plan = cfg.get("plan") if isinstance(cfg.get("plan"), dict) else {}
    gains = run.get("firmware_params") or plan.get("gains") or {}
    return {"profile": rec.get("profile"), "firmware_variant": rec.get("firmware_variant"),
            "seed": rec.get("seed"), "plan": rec.get("plan"),
            "package_version": rec.get("package_version"), "gains": dict(gains),
            "tolerance": plan.get("tolerance")}


def plan_waypoints(data: FlightData) -> tuple[list[tuple[list[float], float]], float] | None:
    """The plan's ``[(position, hold)]`` and tolerance from the start record, if known."""
    plan = data.plan
    if plan is None:
        return None
    wps = [(list(map(float, w["position"])), float(w.get("hold", 0.0)))
           for w in plan["waypoints"]]
    return wps, float(plan.get("tolerance", M.TOLERANCE))


def commander_samples(data: FlightData, t_first: float | None = None) -> tuple[np.ndarray,
                                                                              np.ndarray]:
    """The estimate as the commander saw it: at the setpoint stamps (100 Hz position ticks).

    Without a setpoint stream (a CSV) the estimate is resampled at 100 Hz from ``t_first``
    (default: its first sample), linearly interpolated.
    """
    est = data.estimate if data.estimate is not None else data.position
    assert est is not None
    if data.setpoint is not None and len(data.setpoint):
        ts = data.setpoint.t
        ts = ts[(ts >= est.t[0]) & (ts <= est.t[-1])]
    else:
        start = est.t[0] if t_first is None else max(t_first, est.t[0])
        n = int(np.floor((est.t[-1] - start) * POSITION_RATE + 1e-6)) + 1
        ts = start + np.arange(max(n, 0)) / POSITION_RATE
    return ts, M.interp(est.t, est.position, ts)


def waypoint_timing(data: FlightData) -> dict[str, Any]:
    """Status, flight time, t_first/t_end and waypoint rows, with where they came from."""
    last = data.status[-1] if data.status else None
    result = (data.run_end or {}).get("result")
    if isinstance(result, dict) and isinstance(result.get("waypoints"), list):
        rows = M.finish_waypoints(result["waypoints"])
        t_first = rows[0]["t_start"] if rows else None
        ft = result.get("flight_time")
        t_end = t_first + ft if (t_first is not None and ft is not None) else None
        if t_end is None:  # crashed/timeout: the end is the last recorded instant
            t_end = last.t if last is not None else None
        return {"source": "run_record", "status": result.get("status"), "flight_time": ft,
                "reason": result.get("reason") or "", "t_first": t_first, "t_end": t_end,
                "waypoints": rows}
    planned = plan_waypoints(data)
    if planned is not None:
        wps, tol = planned
        ts, est = commander_samples(data)
        out = M.replay_waypoints(ts, est, wps, tol)
        source = "recomputed"
    elif data.setpoint is not None and len(data.setpoint) and data.estimate is not None:
        done = last.t if last is not None and last.status == Status.COMPLETE else None
        out = M.waypoints_from_setpoints(data.setpoint.t, data.setpoint.v, data.estimate.t,
                                         data.estimate.position, last_done=done)
        source = "setpoints"
    else:
        return {"source": "none", "status": Status.UNKNOWN.value, "flight_time": None, "reason": "",
                "t_first": None, "t_end": None, "waypoints": []}
    status = out["status"]
    if status != Status.COMPLETE and last is not None and last.status in TERMINAL:
        status = last.status
    t_end = out["t_end"]
    if t_end is None and last is not None and last.status in TERMINAL:
        t_end = last.t
    return {"source": source, "status": status, "flight_time": out["flight_time"],
            "reason": "", "t_first": out["t_first"], "t_end": t_end,
            "waypoints": out["waypoints"]}


def cross_check(data: FlightData, rows: list[dict[str, Any]]) -> dict[str, Any] | None:
    """The record's waypoint rows against the commander's rules replayed on the estimate.

    ``max_t_done_diff`` over the waypoints done in both; ``agree`` also requires the same
    waypoints to be done (to 1 µs) — False flags a bag whose streams and record disagree.
    """
    planned = plan_waypoints(data)
    if planned is None or data.estimate is None:
        return None
    ts, est = commander_samples(data)
    replay = M.replay_waypoints(ts, est, planned[0], planned[1])["waypoints"]
    diffs = []
    agree = len(rows) == len(replay)
    for a, b in zip(rows, replay, strict=False):
        ta, tb = a.get("t_done"), b.get("t_done")
        if ta is None or tb is None:
            agree = agree and ta is None and tb is None
            continue
        diffs.append(abs(ta - tb))
    worst = max(diffs) if diffs else 0.0
    return {"max_t_done_diff": M._r(worst), "agree": bool(agree and worst < 1e-6)}


def flight_metrics(data: FlightData) -> dict[str, Any]:
    """Every metric of one flight as plain data (JSON-ready)."""
    timing = waypoint_timing(data)
    pos = data.position
    assert pos is not None
    t_first = timing["t_first"]
    if t_first is None:
        t_first = float(data.setpoint.t[0]) if data.setpoint is not None else float(pos.t[0])
    t_end = timing["t_end"] if timing["t_end"] is not None else float(pos.t[-1])
    tol = float((data.plan or {}).get("tolerance", M.TOLERANCE))
    out: dict[str, Any] = {
        "source": str(data.source),
        "kind": data.kind,
        "complete_bag": data.complete_bag if data.kind == "bag" else None,
        "file_complete": data.file_complete,
        "status": timing["status"] if (data.complete_bag or data.kind != "bag")
        else _incomplete_status(data, timing["status"]),
        "reason": timing["reason"],
        "flight_time": timing["flight_time"],
        "t_first": M._r(t_first),
        "t_end": M._r(t_end),
        "data_duration": M._r(pos.t[-1] - pos.t[0]),
        "config": run_config(data),
        "waypoint_source": timing["source"],
        "waypoints": timing["waypoints"],
    }
    if data.status:
        out["last_flight_status"] = data.status[-1].status
    if timing["source"] == "run_record":
        out["cross_check"] = cross_check(data, timing["waypoints"])
    sequence = data.is_sequence
    if data.setpoint is not None and len(data.setpoint):
        if not sequence:  # step responses between waypoints (a sequence's setpoint glides)
            segs = M.setpoint_segments(data.setpoint.t, data.setpoint.v, t_end)
            out["segments"] = M.segment_metrics(pos.t, pos.position, segs, tol)
        out["tracking_error"] = M.tracking_error(pos.t, pos.position, data.setpoint.t,
                                                 data.setpoint.v, t_first, t_end)
    if sequence:
        out["commands"] = [{k: e.get(k) for k in ("t", "plan_t", "command", "accepted",
                                                  "reason", "planner")} for e in data.events]
    flying_t = M.window(pos.t, t_first, t_end)
    if data.truth is not None and data.estimate is not None and data.kind == "bag":
        tr, es = data.truth, data.estimate
        out["estimate_error"] = M.estimate_error(tr.t, tr.position, tr.orientation, es.t,
                                                 es.position, es.orientation, t_first, t_end)
    if data.truth is not None and flying_t.any():
        tilt = M.tilt_deg(pos.orientation[flying_t])
        k = int(np.argmax(tilt))
        out["peak_tilt_deg"] = M._r(tilt[k], 3)
        out["peak_tilt_t"] = M._r(pos.t[flying_t][k])
    if data.motors is not None and len(data.motors):
        mt = data.motors.t
        z = M.interp(pos.t, pos.position[:, 2], mt)
        z0 = float(np.median(pos.position[pos.t <= pos.t[0] + 0.2, 2]))
        flying = M.window(mt, t_first, t_end) & (z > z0 + M.AIRBORNE_HEIGHT)
        out["motors"] = M.pwm_stats(mt, data.motors.v, flying)
        out["airborne_time"] = M._r(float(np.sum(M.sample_durations(mt)[flying])), 4)
    out["notes"] = list(data.notes)
    return out


def _incomplete_status(data: FlightData, status: str) -> str:
    """A bag without its end record: keep a terminal status seen in it, else 'incomplete'."""
    if status in TERMINAL:
        return status
    return Status.INCOMPLETE.value
