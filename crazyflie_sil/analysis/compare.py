"""Compare a flight with a second one: another bag, or a real flight's cflib CSV.

Alignment — the time of lift-off. Both clocks start at arbitrary instants (a real flight's
log starts when logging was switched on, the simulator's at t = 0), so the other flight is
shifted by ``shift = liftoff_other − liftoff_this``: lift-off is the first instant the
compared series rises :data:`~crazyflie_sil.analysis.metrics.LIFTOFF_HEIGHT` (5 cm) above its
start height, interpolated between samples. Why lift-off and not cross-correlation: it is
observable in both kinds of data (a CSV has no setpoint stream), it is one sharp event well
above the estimate's noise (5 mm σ), and it does not depend on how similar the rest of the
flights are — cross-correlating two flights of different duration and damping (the very thing
being compared, report §IV) biases the shift toward matching their middles, and a 0.5 s
offset would partly hide a 0.5 s difference in flight time.

What is compared with what: a CSV holds ``stateEstimate`` (what the drone believed), so it is
compared with this flight's estimate (``odom``); two bags are compared ground truth with
ground truth. Waypoint times of a CSV are obtained by replaying this flight's plan (waypoints,
holds, tolerance) with the commander's rules on the CSV resampled at the commander's 100 Hz,
starting at this flight's first setpoint mapped through the shift (the flight starts the same
time before lift-off in both).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from crazyflie_sil.analysis import metrics as M
from crazyflie_sil.analysis.load import FlightData, OdomSeries
from crazyflie_sil.analysis.summary import commander_samples, flight_metrics, plan_waypoints


@dataclass(frozen=True)
class Alignment:
    """``t_this = t_other − shift``."""

    shift: float
    liftoff: float | None
    liftoff_other: float | None
    method: str

    def to_dict(self) -> dict[str, Any]:
        return {"method": self.method, "shift": M._r(self.shift),
                "liftoff": M._r(self.liftoff), "liftoff_other": M._r(self.liftoff_other),
                "liftoff_height": M.LIFTOFF_HEIGHT}


def compared_series(this: FlightData, other: FlightData) -> tuple[OdomSeries, OdomSeries, str]:
    """The pair of trajectories that describe the same thing in both flights."""
    if other.kind == "csv" or this.kind == "csv":
        a = this.estimate if this.estimate is not None else this.position
        b = other.estimate if other.estimate is not None else other.position
        return a, b, "estimate"  # type: ignore[return-value]
    return this.position, other.position, "ground_truth"  # type: ignore[return-value]


def align(a: OdomSeries, b: OdomSeries) -> Alignment:
    """Shift that puts ``b``'s lift-off on ``a``'s (first samples if either never lifts)."""
    la = M.liftoff_time(a.t, a.position[:, 2])
    lb = M.liftoff_time(b.t, b.position[:, 2])
    if la is None or lb is None:
        return Alignment(float(b.t[0] - a.t[0]), la, lb, "first sample (no lift-off found)")
    return Alignment(lb - la, la, lb, "lift-off")


def _other_timing(this: FlightData, this_metrics: dict[str, Any], other: FlightData,
                  shift: float) -> dict[str, Any]:
    """The other flight's status, flight time and waypoint rows (times in its own clock)."""
    if other.kind == "bag":
        m = flight_metrics(other)
        return {k: m[k] for k in ("status", "flight_time", "t_first", "waypoints")}
    planned = plan_waypoints(this)
    if planned is not None:
        wps, tol = planned
    else:
        wps = [(w["position"], float(w.get("hold") or 0.0)) for w in this_metrics["waypoints"]]
        tol = M.TOLERANCE
    t_first = (this_metrics["t_first"] or 0.0) + shift
    ts, pos = commander_samples(other, t_first)
    r = M.replay_waypoints(ts, pos, wps, tol)
    return {"status": r["status"], "flight_time": r["flight_time"], "t_first": r["t_first"],
            "waypoints": r["waypoints"]}


def compare(this: FlightData, this_metrics: dict[str, Any],
            other: FlightData) -> tuple[dict[str, Any], Alignment]:
    """The comparison section of the summary, and the alignment the figures use."""
    a, b, series = compared_series(this, other)
    al = align(a, b)
    timing = _other_timing(this, this_metrics, other, al.shift)
    ft_a, ft_b = this_metrics.get("flight_time"), timing["flight_time"]
    rows = []
    mine = {w["index"]: w for w in this_metrics.get("waypoints", [])}
    for w in timing["waypoints"]:
        ref = mine.get(w["index"], {})
        d = (w["time"] - ref["time"]) if (w.get("time") is not None
                                          and ref.get("time") is not None) else None
        rows.append({"index": w["index"], "time": w.get("time"), "time_this": ref.get("time"),
                     "time_difference": M._r(d), "time_to_reach": w.get("time_to_reach"),
                     "time_held": w.get("time_held"), "restarts": w.get("restarts")})
    # position difference on this flight's samples inside its flight window and the overlap
    t0 = this_metrics.get("t_first")
    t1 = this_metrics.get("t_end")
    tb = b.t - al.shift
    m = M.window(a.t, t0, t1) & (a.t >= tb[0]) & (a.t <= tb[-1])
    diff = M.interp(tb, b.position, a.t[m]) - a.position[m]
    pos = M.error_stats(diff)
    pos["samples"] = int(m.sum())
    pos["window"] = [M._r(a.t[m][0]), M._r(a.t[m][-1])] if m.any() else None
    out = {
        "other": str(other.source),
        "kind": other.kind,
        "series": series,
        "alignment": al.to_dict(),
        "status": timing["status"],
        "flight_time": ft_b,
        "flight_time_this": ft_a,
        "flight_time_difference": M._r(ft_b - ft_a) if ft_a is not None and ft_b is not None
        else None,
        "waypoints": rows,
        "position_difference": pos,
        "notes": list(other.notes),
    }
    if other.kind == "bag" and not other.complete_bag:
        out["notes"].append("the other bag is incomplete")
    return out, al


def aligned_times(t: np.ndarray, al: Alignment | None) -> np.ndarray:
    """The other flight's times on this flight's clock."""
    return t if al is None else t - al.shift
