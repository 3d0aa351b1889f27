"""Flight metrics as pure numpy functions of arrays (no I/O, no plotting).

Why pure functions: each metric is tested on a synthetic trajectory whose answer is known
(a first-order step's rise and settling times, a second-order step's overshoot
``exp(−ζπ/√(1−ζ²))``, a path leaving and re-entering the 5 cm ball), independently of bags.

Definitions (design.md §6, report §IV):

* A *segment* runs between two setpoint changes (the commander moves to the next waypoint).
* Per axis and segment, the step is from the position at the segment's start to the new
  setpoint; an axis that moves less than ``min_step`` has no step metrics (its motion is
  noise and coupling). *Overshoot* is the largest travel beyond the setpoint, in m and in %
  of the step; *rise time* is from 10 % to 90 % of the step; *settling time* is from the
  segment start until the axis stays within the tolerance (5 cm) of its setpoint up to the
  segment end (``None`` if it is outside at the end).
* Waypoint timing replays the commander's rule (``flight/commander.py``): reached on the first
  sample within the ball, done when the position has stayed inside for the hold time (leaving
  restarts the hold); a hold-0 waypoint is done when reached.
* *time_to_reach* = ``t_reached − t_start``; *time_held* = ``t_done − t_reached`` (from the
  first entry, restarts included), so ``time = time_to_reach + time_held`` and the
  per-waypoint times add up to the flight time.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from crazyflie_sil.flight.status import Status

COMPLETE, INCOMPLETE = Status.COMPLETE.value, Status.INCOMPLETE.value  # replay statuses
TOLERANCE = 0.05      # m, the waypoint ball (design.md §6)
MIN_STEP = 0.1        # m, smallest per-axis step that gets overshoot/rise/settling metrics
PWM_MAX = 65535.0
LIFTOFF_HEIGHT = 0.05  # m above the start height that counts as lift-off
AIRBORNE_HEIGHT = 0.02  # m above the start height that counts as flying (saturation time)
AXES = ("x", "y", "z")


def _r(x: float | None, nd: int = 6) -> float | None:
    """Round for the summary; NaN/inf/None become None (JSON has no NaN)."""
    if x is None:
        return None
    x = float(x)
    return round(x, nd) if math.isfinite(x) else None


# ------------------------------------------------------------------------------------------
# sampling helpers


def zoh(t_src: np.ndarray, v_src: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Zero-order hold: the last sample at or before each ``t`` (the first before it starts)."""
    idx = np.searchsorted(t_src, t, side="right") - 1
    return v_src[np.clip(idx, 0, len(t_src) - 1)]


def interp(t_src: np.ndarray, v_src: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Linear interpolation of every column of ``v_src`` (N, k) at ``t``."""
    v = np.asarray(v_src, dtype=float)
    if v.ndim == 1:
        return np.interp(t, t_src, v)
    return np.column_stack([np.interp(t, t_src, v[:, j]) for j in range(v.shape[1])])


def crossing_time(t: np.ndarray, y: np.ndarray, level: float) -> float | None:
    """First time ``y`` reaches ``level`` from below, interpolated between samples."""
    above = np.nonzero(y >= level)[0]
    if above.size == 0:
        return None
    i = int(above[0])
    if i == 0:
        return float(t[0])
    y0, y1 = y[i - 1], y[i]
    frac = (level - y0) / (y1 - y0) if y1 != y0 else 1.0
    return float(t[i - 1] + frac * (t[i] - t[i - 1]))


def liftoff_time(t: np.ndarray, z: np.ndarray, height: float = LIFTOFF_HEIGHT) -> float | None:
    """When ``z`` first rises ``height`` above its start (median of the first 0.2 s)."""
    if len(t) == 0:
        return None
    z0 = float(np.median(z[t <= t[0] + 0.2]))
    return crossing_time(t, z, z0 + height)


# ------------------------------------------------------------------------------------------
# segments and step responses


@dataclass(frozen=True)
class Segment:
    """The time a setpoint was held: [t0, t1) with ``target`` (x, y, z)."""

    index: int
    t0: float
    t1: float
    target: tuple[float, float, float]


def setpoint_segments(t_sp: np.ndarray, sp: np.ndarray, t_end: float | None = None,
                      atol: float = 1e-9) -> list[Segment]:
    """Split a setpoint stream (x, y, z columns) where its position changes."""
    if len(t_sp) == 0:
        return []
    xyz = np.asarray(sp)[:, :3]
    change = np.nonzero(np.any(np.abs(np.diff(xyz, axis=0)) > atol, axis=1))[0] + 1
    starts = np.concatenate([[0], change])
    end = float(t_sp[-1]) if t_end is None else float(t_end)
    segs = []
    for n, i in enumerate(starts):
        t1 = float(t_sp[starts[n + 1]]) if n + 1 < len(starts) else max(end, float(t_sp[i]))
        segs.append(Segment(n, float(t_sp[i]), t1, tuple(float(v) for v in xyz[i])))
    return segs


def step_response(t: np.ndarray, y: np.ndarray, t0: float, t1: float, target: float,
                  y0: float | None = None, tol: float = TOLERANCE,
                  min_step: float = MIN_STEP) -> dict[str, float | None]:
    """Overshoot, 10–90 % rise time and ``tol`` settling time of one axis over [t0, t1].

    ``y0`` defaults to the value at ``t0`` (what the controller actually started from).
    Times are relative to ``t0``; ``None`` where not defined (no step, never reached, not
    settled by ``t1``).
    """
    sel = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    ts, ys = t[sel], y[sel]
    out: dict[str, float | None] = {"step": None, "overshoot": None, "overshoot_pct": None,
                                    "peak_time": None, "rise_time": None,
                                    "settling_time": None}
    if len(ts) < 2:
        return out
    if y0 is None:
        y0 = float(np.interp(t0, ts, ys))
    step = float(target - y0)
    out["step"] = _r(step)
    if abs(step) < min_step:
        return out
    s = math.copysign(1.0, step)
    mag = abs(step)
    progress = (ys - y0) * s
    k = int(np.argmax(progress))
    over = max(0.0, float(progress[k]) - mag)
    out["overshoot"] = _r(over)
    out["overshoot_pct"] = _r(100.0 * over / mag, 3)
    out["peak_time"] = _r(ts[k] - t0) if over > 0 else None
    t10 = crossing_time(ts, progress, 0.1 * mag)
    t90 = crossing_time(ts, progress, 0.9 * mag)
    out["rise_time"] = _r(t90 - t10) if t10 is not None and t90 is not None else None
    out["settling_time"] = _r(settling_time(ts, ys, target, tol, t0))
    return out


def settling_time(t: np.ndarray, y: np.ndarray, target: float, tol: float = TOLERANCE,
                  t0: float | None = None) -> float | None:
    """Time from ``t0`` (default ``t[0]``) until ``|y − target| ≤ tol`` for good.

    The last exit from the band is interpolated between samples; ``None`` if the last sample
    is outside the band.
    """
    t0 = float(t[0]) if t0 is None else t0
    err = np.abs(y - target)
    outside = np.nonzero(err > tol)[0]
    if outside.size == 0:
        return 0.0
    j = int(outside[-1])
    if j == len(err) - 1:
        return None
    e0, e1 = err[j], err[j + 1]
    frac = (e0 - tol) / (e0 - e1) if e0 != e1 else 1.0
    return float(t[j] + frac * (t[j + 1] - t[j]) - t0)


def segment_metrics(t: np.ndarray, pos: np.ndarray, segments: Sequence[Segment],
                    tol: float = TOLERANCE, min_step: float = MIN_STEP) -> list[dict[str, Any]]:
    """:func:`step_response` for every segment and axis of a position trajectory (N, 3)."""
    out = []
    for seg in segments:
        axes = {name: step_response(t, pos[:, j], seg.t0, seg.t1, seg.target[j], tol=tol,
                                    min_step=min_step)
                for j, name in enumerate(AXES)}
        out.append({"index": seg.index + 1, "t_start": _r(seg.t0), "t_end": _r(seg.t1),
                    "target": list(seg.target), "axes": axes})
    return out


# ------------------------------------------------------------------------------------------
# waypoint timing


def _wp_row(i: int, position: Sequence[float], hold: float | None) -> dict[str, Any]:
    return {"index": i + 1, "position": [float(v) for v in position], "hold": hold,
            "t_start": None, "t_reached": None, "t_done": None, "time": None, "restarts": 0,
            "_entries": 0}


def finish_waypoints(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Add ``time``, ``time_to_reach`` and ``time_held`` to commander-style waypoint rows."""
    out = []
    for row in rows:
        r = {k: v for k, v in row.items() if not k.startswith("_")}
        ts, tr, td = r.get("t_start"), r.get("t_reached"), r.get("t_done")
        r["time"] = _r(td - ts) if ts is not None and td is not None else r.get("time")
        r["time_to_reach"] = _r(tr - ts) if ts is not None and tr is not None else None
        r["time_held"] = _r(td - tr) if tr is not None and td is not None else None
        out.append(r)
    return out


def replay_waypoints(t: np.ndarray, pos: np.ndarray,
                     waypoints: Sequence[tuple[Sequence[float], float]],
                     tol: float = TOLERANCE) -> dict[str, Any]:
    """Apply the commander's reach/hold rules to position samples ``pos`` at times ``t``.

    ``t[0]`` is the first setpoint (the flight starts). Returns ``{"status", "flight_time",
    "t_first", "t_end", "waypoints": [...]}`` like ``Commander.summary()``; the status is
    ``complete`` or ``incomplete`` (the samples ended first).
    """
    rows = [_wp_row(i, p, float(h)) for i, (p, h) in enumerate(waypoints)]
    n = len(rows)
    if n == 0 or len(t) == 0:
        return {"status": INCOMPLETE, "flight_time": None, "t_first": None, "t_end": None,
                "waypoints": finish_waypoints(rows)}
    tol2 = tol * tol
    targets = np.array([r["position"] for r in rows])
    holds = [r["hold"] for r in rows]
    idx = 0
    hold_start: float | None = None
    rows[0]["t_start"] = float(t[0])
    t_end = None
    # a scalar state machine over the samples, each tested against the active waypoint only
    # (linear in samples + waypoints: a table of every sample against every waypoint would
    # be 10⁸ entries for a 10,000-waypoint plan)
    tt = t.tolist()
    pp = pos.tolist()
    tg = targets.tolist()

    def inside(k: int, i: int) -> bool:
        (x, y, z), (a, b, c) = pp[k], tg[i]
        dx, dy, dz = x - a, y - b, z - c
        return dx * dx + dy * dy + dz * dz <= tol2

    for k, ti in enumerate(tt):
        while True:
            if not inside(k, idx):
                hold_start = None
                break
            row = rows[idx]
            if hold_start is None:
                hold_start = ti
                row["_entries"] += 1
                if row["t_reached"] is None:
                    row["t_reached"] = ti
            if ti - hold_start < holds[idx] - 1e-6:
                break
            row["t_done"] = ti
            row["restarts"] = max(row["_entries"] - 1, 0)
            hold_start = None
            idx += 1
            if idx >= n:
                t_end = ti
                break
            rows[idx]["t_start"] = ti
        if t_end is not None:
            break
    if t_end is None and idx < n:
        rows[idx]["restarts"] = max(rows[idx]["_entries"] - 1, 0)
    t_first = float(t[0])
    return {"status": COMPLETE if t_end is not None else INCOMPLETE,
            "flight_time": _r(t_end - t_first) if t_end is not None else None,
            "t_first": t_first, "t_end": t_end, "waypoints": finish_waypoints(rows)}


def waypoints_from_setpoints(t_sp: np.ndarray, sp: np.ndarray, t_est: np.ndarray,
                             est: np.ndarray, tol: float = TOLERANCE,
                             last_done: float | None = None) -> dict[str, Any]:
    """Waypoint timing when the plan is unknown: the setpoint changes say when each was done.

    Holds are not known, so each row's ``hold`` is None; ``t_done`` of the last waypoint is
    ``last_done`` (e.g. from a final ``complete`` flight_status) or None.
    """
    segs = setpoint_segments(t_sp, sp)
    rows = []
    for n, seg in enumerate(segs):
        row = _wp_row(n, seg.target, None)
        row["t_start"] = seg.t0
        done = seg.t1 if n + 1 < len(segs) else last_done
        row["t_done"] = done
        end = done if done is not None else float(t_est[-1])
        sel = (t_est >= seg.t0) & (t_est <= end + 1e-9)
        inside = np.sum((est[sel] - np.array(seg.target)) ** 2, axis=1) <= tol * tol
        if inside.any():
            row["t_reached"] = float(t_est[sel][np.argmax(inside)])
            entries = int(np.sum(np.diff(inside.astype(np.int8)) == 1) + inside[0])
            row["restarts"] = max(entries - 1, 0)
        rows.append(row)
    t_first = segs[0].t0 if segs else None
    t_end = last_done if segs else None
    complete = t_end is not None
    return {"status": COMPLETE if complete else INCOMPLETE,
            "flight_time": _r(t_end - t_first) if complete and t_first is not None else None,
            "t_first": t_first, "t_end": t_end, "waypoints": finish_waypoints(rows)}


# ------------------------------------------------------------------------------------------
# errors, attitude, motors


def window(t: np.ndarray, t0: float | None, t1: float | None) -> np.ndarray:
    """Boolean mask of ``t0 ≤ t ≤ t1`` (an open end where None)."""
    m = np.ones(len(t), bool)
    if t0 is not None:
        m &= t >= t0 - 1e-9
    if t1 is not None:
        m &= t <= t1 + 1e-9
    return m


def error_stats(err: np.ndarray) -> dict[str, Any]:
    """RMS and max of the 3-D error norm and the RMS per axis of an (N, 3) error."""
    if len(err) == 0:
        return {"rms": None, "max": None, "rms_axis": dict.fromkeys(AXES)}
    norm = np.linalg.norm(err, axis=1)
    return {"rms": _r(np.sqrt(np.mean(norm ** 2))), "max": _r(norm.max()),
            "rms_axis": {a: _r(np.sqrt(np.mean(err[:, j] ** 2))) for j, a in enumerate(AXES)}}


def tracking_error(t: np.ndarray, pos: np.ndarray, t_sp: np.ndarray, sp: np.ndarray,
                   t0: float | None = None, t1: float | None = None) -> dict[str, Any]:
    """Position minus the setpoint in force (zero-order hold) over [t0, t1]. A sequence
    plan's non-absolute axes are NaN: the norm's RMS and max count the samples with all
    three axes, each axis's RMS the samples with that axis."""
    m = window(t, t0 if t0 is not None else float(t_sp[0]), t1)
    err = pos[m] - zoh(t_sp, np.asarray(sp)[:, :3], t[m])
    finite = np.isfinite(err)
    out = error_stats(err[finite.all(axis=1)])
    out["rms_axis"] = {a: _r(np.sqrt(np.mean(err[finite[:, j], j] ** 2)))
                       if finite[:, j].any() else None for j, a in enumerate(AXES)}
    return out


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Wrap to (−π, π]."""
    return np.pi - np.mod(np.pi - a, 2.0 * np.pi)


def quat_to_euler(q: np.ndarray) -> np.ndarray:
    """(N, 4) w, x, y, z → (N, 3) ZYX roll, pitch, yaw in rad (vectorised frames.py)."""
    w, x, y, z = q.T
    sinp = np.clip(2.0 * (w * y - z * x), -1.0, 1.0)
    return np.column_stack([np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y)),
                            np.arcsin(sinp),
                            np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))])


def tilt_deg(q: np.ndarray) -> np.ndarray:
    """Angle between body z and world z in degrees: acos(R₃₃) = acos(1 − 2(x² + y²))."""
    n2 = np.sum(q * q, axis=1)
    c = 1.0 - 2.0 * (q[:, 1] ** 2 + q[:, 2] ** 2) / np.where(n2 > 0, n2, 1.0)
    return np.degrees(np.arccos(np.clip(c, -1.0, 1.0)))


def body_to_world(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate body-frame vectors (N, 3) into the world frame with quaternions (N, 4) w,x,y,z."""
    w = q[:, 0:1]
    qv = q[:, 1:4]
    t = 2.0 * np.cross(qv, v)
    return v + w * t + np.cross(qv, t)


def estimate_error(t_truth: np.ndarray, truth_pos: np.ndarray, truth_q: np.ndarray,
                   t_est: np.ndarray, est_pos: np.ndarray, est_q: np.ndarray,
                   t0: float | None = None, t1: float | None = None) -> dict[str, Any]:
    """Estimate minus truth: position RMS per axis, and attitude RMS per angle in degrees."""
    m = window(t_truth, t0, t1) & (t_truth >= t_est[0]) & (t_truth <= t_est[-1])
    tt = t_truth[m]
    if len(tt) == 0:
        return error_stats(np.zeros((0, 3))) | {"attitude_rms_deg": None}
    same = len(t_est) == len(t_truth) and np.array_equal(t_est, t_truth)
    ep = est_pos[m] if same else interp(t_est, est_pos, tt)
    eq = est_q[m] if same else zoh(t_est, est_q, tt)
    stats = error_stats(ep - truth_pos[m])
    d = wrap_angle(quat_to_euler(eq) - quat_to_euler(truth_q[m]))
    stats["attitude_rms_deg"] = {n: _r(np.degrees(np.sqrt(np.mean(d[:, j] ** 2))), 4)
                                 for j, n in enumerate(("roll", "pitch", "yaw"))}
    return stats


def sample_durations(t: np.ndarray) -> np.ndarray:
    """How long each sample stands for (its spacing to the next; the median for the last)."""
    if len(t) < 2:
        return np.zeros(len(t))
    d = np.diff(t)
    return np.append(d, np.median(d))


def pwm_stats(t: np.ndarray, pwm: np.ndarray, flying: np.ndarray,
              names: Sequence[str] = ("m1", "m2", "m3", "m4")) -> dict[str, Any]:
    """Peak and mean PWM per motor, and time at the limits (≥ 65535 or ≤ 0) while ``flying``."""
    dt = sample_durations(t)
    out = {}
    for j, name in enumerate(names[: pwm.shape[1]]):
        p = pwm[flying, j]
        d = dt[flying]
        hi = float(np.sum(d[p >= PWM_MAX]))
        lo = float(np.sum(d[p <= 0.0]))
        out[name] = {"peak": _r(p.max(), 1) if len(p) else None,
                     "mean": _r(p.mean(), 1) if len(p) else None,
                     "saturation_time": _r(hi + lo, 4),
                     "saturated_high_time": _r(hi, 4), "saturated_low_time": _r(lo, 4)}
    return out
