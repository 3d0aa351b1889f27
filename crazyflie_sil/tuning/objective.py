"""What "better gains" means: the flight-time objective shared by ``sweep`` and ``tune``.

The lab tuned the position PID gains to minimise the flight time of a plan (report §II,
§IV). Noise makes one flight a sample, so a candidate is flown over several noise seeds and
scored robustly: the worst (``max``, default) or the mean flight time over the seeds. A
candidate with any seed that does not complete (crash, timeout, cut off) is not a valid
answer — its cost is :data:`FAIL_COST` or more, above any real flight time, and ordered by
how far it got (fewer missed waypoints is less bad), which gives the optimiser a slope to
follow out of a failing region instead of a flat plateau.

A sequence plan lasts as long as its steps, whatever the gains: its cost is how closely the
drone followed the position setpoint instead — the tracking RMS in m (``tracking_rms`` of
the batch's summary) — again ``max``/``mean`` over the seeds, :data:`FAIL_COST` for a
flight that did not complete.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["FAIL_COST", "CandidateScore", "cost_name", "flight_cost", "score"]

FAIL_COST = 1000.0
"""Cost of a failed flight, plus 10 per waypoint not done (all real flight times are far
below: plan timeouts are tens of seconds)."""


def cost_name(plan: Any) -> tuple[str, str]:
    """(what the cost is, its unit) for ``plan``: flight time, or a sequence plan's tracking
    RMS."""
    from crazyflie_sil.flight.sequence import SequencePlan

    if isinstance(plan, SequencePlan):
        return "tracking RMS", "m"
    return "flight time", "s"


def flight_cost(summary: dict[str, Any]) -> float:
    """Flight time if the flight completed, else :data:`FAIL_COST` + 10 per missed waypoint;
    a sequence plan's flight (it has ``tracking_rms``): its tracking RMS, else
    :data:`FAIL_COST`."""
    if "tracking_rms" in summary:
        rms = summary["tracking_rms"]
        ok = summary["status"] == "complete" and rms is not None
        return float(rms) if ok else FAIL_COST
    if summary["status"] == "complete" and summary["flight_time"] is not None:
        return float(summary["flight_time"])
    missed = sum(1 for w in summary["waypoints"] if w["t_done"] is None)
    return FAIL_COST + 10.0 * missed


@dataclass(frozen=True)
class CandidateScore:
    """One candidate over its seeds."""

    cost: float
    complete: int
    seeds: int
    flight_times: tuple[float | None, ...]

    @property
    def ok(self) -> bool:
        return self.complete == self.seeds


def score(summaries: Sequence[dict[str, Any]], robust: str = "max") -> CandidateScore:
    """Aggregate one candidate's per-seed summaries into its cost (``max`` or ``mean``)."""
    if robust not in ("max", "mean"):
        raise ValueError(f"robust: must be 'max' or 'mean', got {robust!r}")
    costs = [flight_cost(s) for s in summaries]
    complete = sum(1 for s in summaries if s["status"] == "complete")
    if not costs:
        cost = math.inf
    elif robust == "max" or complete < len(costs):
        cost = max(costs)
    else:
        cost = sum(costs) / len(costs)
    times = tuple(s["flight_time"] if s["status"] == "complete" else None for s in summaries)
    return CandidateScore(cost, complete, len(costs), times)
