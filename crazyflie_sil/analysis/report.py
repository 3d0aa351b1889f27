"""``crazyflie-sil report BAG [--compare OTHER] [--out DIR]``: metrics, summary.json, figures.

The flight report of GitHub issue "Flight report from a bag": everything the lab report's
§IV shows (Figs. 4–9: 3-D trajectory with waypoints, per-axis profiles, time per waypoint,
simulation vs real flight) plus what a controller designer needs next (step metrics per
segment, tracking and estimate errors, tilt, motor PWM and saturation, controller stages).
A bag without its end-of-run record (truncated, salvaged) still gets a report, marked
``"complete_bag": false``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import Any, TextIO

from crazyflie_sil.errors import ConfigError
from crazyflie_sil.flight.status import Status

__all__ = ["add_report_parser", "cmd_report", "format_report", "make_report"]


def default_out(bag: Path) -> Path:
    """``<bag's parent>/report``: next to the bag in its run directory (``runs/<run>/``)."""
    return Path(bag).resolve().parent / "report"


def _clean(obj: Any) -> Any:
    """JSON-safe copy: numpy scalars → Python, NaN/inf → None (JSON has neither)."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def make_report(bag: Path, compare: Path | None = None, out: Path | None = None,
                ) -> dict[str, Any]:
    """Compute the metrics of ``bag``, write ``summary.json`` and the PNGs into ``out``.

    ``compare`` is a second bag or a real-flight CSV (``t, x, y, z[, yaw]``), overlaid in every
    figure after aligning the lift-offs (see :mod:`crazyflie_sil.analysis.compare`). Returns
    the metrics dict, with ``"figures"`` (name → path) and ``"compare"`` (or None).
    """
    # imported here so that registering the subcommand (every CLI start) stays cheap:
    # matplotlib alone takes about a second to import
    from crazyflie_sil.analysis import figures
    from crazyflie_sil.analysis.compare import compare as compare_flights
    from crazyflie_sil.analysis.load import load_bag, load_flight
    from crazyflie_sil.analysis.summary import flight_metrics

    bag = Path(bag)
    data = load_bag(bag, "BAG")
    other = load_flight(Path(compare), "--compare") if compare is not None else None
    metrics = flight_metrics(data)
    cmp, al = (compare_flights(data, metrics, other) if other is not None else (None, None))
    metrics["compare"] = cmp
    out = Path(out) if out is not None else default_out(bag)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ConfigError("--out", f"cannot create {out}: {exc.strerror or exc}") from exc
    metrics["figures"] = figures.all_figures(data, metrics, out, other, al, cmp)
    summary = out / "summary.json"
    metrics["summary"] = str(summary)
    summary.write_text(json.dumps(_clean(metrics), indent=2, allow_nan=False) + "\n")
    return metrics


# ------------------------------------------------------------------------------------------
# text output


def _f(x: Any, fmt: str = "{:.3f}", none: str = "-") -> str:
    return none if x is None else fmt.format(x)


def format_report(m: dict[str, Any]) -> str:
    """The metrics as a readable table (what the CLI prints)."""
    lines = []
    tag = ("complete bag" if m.get("complete_bag") else
           "INCOMPLETE bag (no end-of-run record)")
    lines.append(f"flight report: {m['source']}  [{tag}]")
    reason = f" ({m['reason']})" if m.get("reason") else ""
    lines.append(f"status: {m['status']}{reason}   flight time: "
                 f"{_f(m['flight_time'], '{:.3f} s')}   (waypoint times: "
                 f"{m['waypoint_source']})")
    cfg = m.get("config") or {}
    if cfg:
        lines.append(f"run: profile {cfg.get('profile')}, firmware {cfg.get('firmware_variant')}"
                     f", seed {cfg.get('seed')}, plan {cfg.get('plan')}, "
                     f"version {cfg.get('package_version')}")
        if cfg.get("gains"):
            lines.append("gains: " + ", ".join(f"{k}={v:g}" for k, v in cfg["gains"].items()))
    wps = m.get("waypoints") or []
    if wps:
        lines.append("")
        lines.append(" wp  position            hold   reach    held    time  restarts")
        total = 0.0
        for w in wps:
            pos = "[" + ", ".join(f"{v:g}" for v in w["position"]) + "]"
            total = total + w["time"] if w.get("time") is not None else math.nan
            lines.append(f" {w['index']:>2}  {pos:<18} {_f(w.get('hold'), '{:4.1f}'):>4} "
                         f"{_f(w.get('time_to_reach'), '{:7.3f}'):>7} "
                         f"{_f(w.get('time_held'), '{:7.3f}'):>7} "
                         f"{_f(w.get('time'), '{:7.3f}'):>7}  {w.get('restarts', 0):>3}")
        lines.append(f" sum{'':39}{total:7.3f}" if math.isfinite(total) else
                     f" sum{'':39}      -  (not every waypoint was done)")
    segs = m.get("segments") or []
    if segs:
        lines.append("")
        lines.append(" segment  axis   step  overshoot        rise    settle(5 cm)")
        for s in segs:
            for axis, a in s["axes"].items():
                if a.get("overshoot") is None:
                    continue
                lines.append(f"   {s['index']:>3}     {axis}  {a['step']:+6.2f} "
                             f"{a['overshoot'] * 100:6.1f} cm ({a['overshoot_pct']:5.1f} %) "
                             f"{_f(a['rise_time'], '{:6.3f} s'):>8}  "
                             f"{_f(a['settling_time'], '{:6.3f} s'):>8}")
    lines.append("")
    te = m.get("tracking_error")
    if te:
        axes = ", ".join(f"{a} {_f(v)} m" for a, v in (te.get("rms_axis") or {}).items()
                         if v is not None)
        lines.append(f"tracking error (truth − setpoint): RMS {_f(te['rms'])} m, "
                     f"max {_f(te['max'])} m" + (f"; per axis RMS {axes}" if axes else ""))
    cmds = m.get("commands")
    if cmds is not None:
        refused = [c for c in cmds if not c.get("accepted")]
        lines.append(f"commands: {len(cmds)} handled by the drone, {len(refused)} refused"
                     + "".join(f"\n  refused at t = {_f(c.get('t'))} s: {c.get('command')}"
                               f" ({c.get('reason')})" for c in refused[:10]))
    ee = m.get("estimate_error")
    if ee and ee.get("rms") is not None:
        ax = ee["rms_axis"]
        att = ee.get("attitude_rms_deg") or {}
        lines.append("estimate − truth RMS: " + ", ".join(
            f"{k} {v * 1000:.2f} mm" for k, v in ax.items()) + "; " + ", ".join(
            f"{k} {v:.3f}°" for k, v in att.items()))
    if m.get("peak_tilt_deg") is not None:
        lines.append(f"peak tilt: {m['peak_tilt_deg']:.2f}° at t = {m['peak_tilt_t']:.3f} s")
    for name, st in (m.get("motors") or {}).items():
        lines.append(f"motor {name}: peak {_f(st['peak'], '{:.0f}')}, mean "
                     f"{_f(st['mean'], '{:.0f}')}, saturated {st['saturation_time']:.3f} s "
                     f"(high {st['saturated_high_time']:.3f}, low {st['saturated_low_time']:.3f})")
    c = m.get("compare")
    if c:
        al = c["alignment"]
        lines.append("")
        lines.append(f"compared with {c['other']} ({c['kind']}, {c['series']}): aligned by "
                     f"{al['method']}, shift {_f(al['shift'], '{:+.3f} s')}")
        lines.append(f"  flight time {_f(c['flight_time'], '{:.3f} s')} vs "
                     f"{_f(c['flight_time_this'], '{:.3f} s')}: difference "
                     f"{_f(c['flight_time_difference'], '{:+.3f} s')}")
        pd = c["position_difference"]
        lines.append(f"  position difference after alignment: RMS {_f(pd['rms'])} m, "
                     f"max {_f(pd['max'])} m over {pd['samples']} samples")
        for w in c["waypoints"]:
            lines.append(f"  wp {w['index']:>2}: {_f(w['time'], '{:.3f}')} s vs "
                         f"{_f(w['time_this'], '{:.3f}')} s "
                         f"({_f(w['time_difference'], '{:+.3f}')})")
    for note in m.get("notes") or []:
        lines.append(f"note: {note}")
    figs = m.get("figures") or {}
    if figs:
        lines.append("")
        lines.append("figures:")
        lines.extend(f"  {name}: {path}" for name, path in figs.items())
    if m.get("summary"):
        lines.append(f"summary: {m['summary']}")
    return "\n".join(lines)


# ------------------------------------------------------------------------------------------
# CLI


def cmd_report(args: argparse.Namespace, out: TextIO | None = None) -> int:
    """Handler of ``report``: 0 for a completed (or incomplete) flight, 1 if it crashed or
    timed out (as ``fly``); bad input raises ConfigError (the CLI's exit code 2)."""
    m = make_report(args.bag, args.compare, args.out)
    print(format_report(m), file=out or sys.stdout)
    return 1 if m["status"] in (Status.CRASHED, Status.TIMEOUT, Status.ABORTED) else 0


def add_report_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``report BAG [--compare OTHER] [--out DIR]`` on an argparse subparsers object."""
    p = subparsers.add_parser(
        "report", help="metrics and figures of a recorded flight",
        description="Flight report from a bag: status, flight time, time per waypoint, step "
        "metrics, tracking/estimate errors, tilt, motor PWM and saturation; writes "
        "summary.json and PNG figures. Exit code 0, or 1 if the flight crashed or timed out.")
    p.add_argument("bag", type=Path, metavar="BAG", help="a run's bag directory (or its .mcap)")
    p.add_argument("--compare", type=Path, default=None, metavar="OTHER",
                   help="a second bag or a real-flight CSV (columns t, x, y, z in s and m, "
                   "optional yaw in deg), aligned at lift-off and overlaid")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output directory (default: <BAG's parent>/report)")
    p.set_defaults(func=cmd_report)
    return p
