"""A batch's per-flight parameters and summaries, shared by the kernel and the reference.

Whatever flies a flight (the compiled kernel, or the reference core when the kernel is not
usable), its summary is made here from integer ticks, with ``Commander.summary``'s
arithmetic, so that every path formats alike and compares with ``==``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from crazyflie_sil.config import RunConfig
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.firmware import default_params, validate_params
from crazyflie_sil.firmware.setpoint import Mode
from crazyflie_sil.flight.plan import FlightPlan
from crazyflie_sil.sim.timing import timing

__all__ = ["ProgressFn", "TrackingProbe", "check_seeds", "crash_reason", "flight_params",
           "flight_summary", "summary_metrics", "waypoint_directions"]

# crash codes (Plant._check_crash order), as the kernel reports them
NONFINITE, TILT, BOX_X, BOX_Y, BOX_Z = 1, 2, 3, 4, 5

ProgressFn = Callable[[int, int, int], None]
"""``progress(flights_done, flights_total, tick)``."""


def flight_params(cfg: RunConfig, plan: FlightPlan, overrides: Mapping[str, Any] | None
                  ) -> dict[str, float]:
    """The full firmware parameter tree flight ``overrides`` flies with.

    Same precedence as ``load_config(..., overrides, plan_gains=plan.gains)``: firmware
    defaults < plan gains < the run config's own overrides < ``overrides``. Raises
    :class:`ConfigError` naming the parameter (unknown name, bad value).
    """
    merged: dict[str, Any] = dict(plan.gains)
    merged.update(cfg.firmware_params)
    merged.update(overrides or {})
    for name in merged:
        if not isinstance(name, str) or "." not in name or name.split(".", 1)[0] in (
                "vehicle", "sensing"):
            raise ConfigError(str(name), "a batch varies firmware parameters only "
                              "(vehicle and sensing come from the run config)")
    try:
        checked = validate_params(cfg.firmware_variant, merged)
    except ValueError as exc:  # "<name>: <problem>"
        name, _, problem = str(exc).partition(": ")
        raise ConfigError(name.strip("'\" "), problem or str(exc)) from exc
    full = default_params(cfg.firmware_variant)
    full.update(checked)
    return full


def waypoint_directions(plan: FlightPlan) -> np.ndarray:
    """Unit direction of travel into each waypoint (from the previous one; from the
    take-off point for the first), (n_wp, 3); zero for a zero-length leg. Overshoot is
    measured along it."""
    wp = np.array([w.position for w in plan.waypoints], dtype=float)
    prev = np.vstack([np.zeros((1, 3)), wp[:-1]])
    d = wp - prev
    norm = np.sqrt((d * d).sum(axis=1))[:, None]
    return np.where(norm > 0.0, d / np.where(norm > 0.0, norm, 1.0), 0.0)


def summary_metrics(overshoot: Sequence[float], xy2max: float, crash_reason: str | None
                    ) -> dict[str, Any]:
    """The sweep metrics of a summary: overshoot past each waypoint (m, ≥ 0), the largest,
    max tilt in degrees (from the largest qx² + qy², tilt = acos(1 − 2(qx² + qy²)))."""
    over = [round(float(v), 6) for v in overshoot]
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * float(xy2max)))))
    return {"overshoot": over, "max_overshoot": max(over) if over else 0.0,
            "max_tilt_deg": round(tilt, 6), "crash_reason": crash_reason}


def crash_reason(code: int, px: float, py: float, pz: float, bb_xy: float, bb_z: float
                 ) -> str:
    """``Plant._check_crash``'s message for crash ``code`` (position of the crashed state)."""
    return {NONFINITE: "non-finite state", TILT: "tilt past 90 deg",
            BOX_X: f"left bounding box: x={px:.3f} m (limit ±{bb_xy:g} m)",
            BOX_Y: f"left bounding box: y={py:.3f} m (limit ±{bb_xy:g} m)",
            BOX_Z: f"left bounding box: z={pz:.3f} m (limit {bb_z:g} m)"}[code]


def flight_summary(plan: FlightPlan, dt: float, status: str, reason: str, k_end: int,
                   k_loop: int, t_first: int, t_start: Sequence[int], t_reached: Sequence[int],
                   t_done: Sequence[int], entries: Sequence[int], overshoot: Sequence[float],
                   xy2max: float, seed: int, params: Mapping[str, Any]) -> dict[str, Any]:
    """One flight's summary from integer ticks (−1 = never): ``RunResult.to_dict()``'s
    fields with ``Commander.summary``'s arithmetic (t = tick·dt, then differences, then
    ``round(·, 6)``), plus the inputs and the sweep metrics. Shared by every engine so that
    they format alike; ``k_end`` is the commander's end tick, ``k_loop`` ``run_fast``'s k."""
    def t(tick: int) -> float | None:
        return None if tick < 0 else tick * dt

    def r(x: float | None) -> float | None:
        return None if x is None or not math.isfinite(x) else round(x, 6)

    t0 = t(t_first)
    t_end = k_end * dt
    flight_time = None if t0 is None else t_end - t0
    wps = []
    for i, w in enumerate(plan.waypoints):
        ts = t(int(t_start[i]))
        td = t(int(t_done[i]))
        seg = None if ts is None or td is None else td - ts
        wps.append({"index": i + 1, "position": list(w.position), "hold": w.hold,
                    "t_start": r(ts), "t_reached": r(t(int(t_reached[i]))),
                    "t_done": r(td), "time": r(seg),
                    "restarts": max(int(entries[i]) - 1, 0)})
    return {
        "status": status,
        "reason": reason,
        "flight_time": r(flight_time),
        "waypoints": wps,
        "ticks": k_loop + 1,
        "sim_time": round(k_loop * dt, 6),
        "seed": seed,
        "params": dict(params),
        **summary_metrics(overshoot, xy2max, reason if status == "crashed" else None),
    }


def check_seeds(seeds: Sequence[object]) -> None:
    """Seeds as ``load_config`` accepts them: integers in [0, 2^32)."""
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or not (
                0 <= int(s) < 2**32):
            raise ConfigError("seed", f"must be an integer in [0, 2^32), got {s!r}")


class _TiltProbe:
    """The largest qx² + qy² of a flight's truth (its tilt, ``summary_metrics``), shared by
    the probes below."""

    __slots__ = ("xy2max",)

    def __init__(self) -> None:
        self.xy2max = 0.0

    def tilt(self, quaternion: Sequence[float]) -> None:
        xy2 = quaternion[1] * quaternion[1] + quaternion[2] * quaternion[2]
        if xy2 > self.xy2max:
            self.xy2max = xy2

    def crashed(self, quaternion: Sequence[float]) -> None:
        """The crashed state was never measured: count its attitude."""
        self.tilt(quaternion)


class MetricsProbe(_TiltProbe):
    """The sweep metrics of one flight on the reference core (the kernel computes the same
    in its commander stage): overshoot past each waypoint, measured from the truth on
    position ticks along the direction of travel, and the largest qx² + qy² (tilt)."""

    __slots__ = ("wps", "dirs", "k_first", "overshoot")

    def __init__(self, plan: FlightPlan, dt: float) -> None:
        super().__init__()
        self.wps = [w.position for w in plan.waypoints]
        self.dirs = waypoint_directions(plan).tolist()
        self.k_first = timing(dt).first_position_tick
        self.overshoot = [0.0] * len(self.wps)

    def tick(self, k: int, position: Sequence[float], quaternion: Sequence[float],
             flying: bool, index: int, position_tick: bool) -> None:
        """Plant tick ``k``'s truth, before the commander's update."""
        self.tilt(quaternion)
        if position_tick and k > self.k_first and flying:
            (wx, wy, wz), (ux, uy, uz) = self.wps[index], self.dirs[index]
            proj = (position[0] - wx) * ux + (position[1] - wy) * uy
            proj += (position[2] - wz) * uz
            if proj > self.overshoot[index]:
                self.overshoot[index] = proj


_XYZ_ABS = (Mode.ABS, Mode.ABS, Mode.ABS)  # setpoint_t's x, y, z modes (its first three)


class TrackingProbe(_TiltProbe):
    """The batch metrics of a sequence plan's flight (reference core; its duration is the
    plan's, so how well it tracks is what gains change): the distance from the ground truth
    to the position setpoint the controller flies, on the position ticks from the first
    command on where x, y and z are all absolute (a velocity or attitude stream has no
    position to track), and the largest qx² + qy² (tilt)."""

    __slots__ = ("sum2", "n", "max2")

    def __init__(self) -> None:
        super().__init__()
        self.sum2 = 0.0
        self.n = 0
        self.max2 = 0.0

    def tick(self, position: Sequence[float], quaternion: Sequence[float], setpoint: Any,
             flying: bool, position_tick: bool) -> None:
        """Plant tick ``k``'s truth and the setpoint the controller flew on it."""
        self.tilt(quaternion)
        if position_tick and flying and setpoint.mode[:3] == _XYZ_ABS:
            sp = setpoint.position
            d2 = ((position[0] - float(sp[0])) ** 2 + (position[1] - float(sp[1])) ** 2
                   + (position[2] - float(sp[2])) ** 2)
            self.sum2 += d2
            self.n += 1
            if d2 > self.max2:
                self.max2 = d2

    def metrics(self) -> dict[str, Any]:
        """``tracking_rms``/``tracking_max`` in m (None when nothing was tracked) and the
        number of position ticks they cover."""
        rms = round(math.sqrt(self.sum2 / self.n), 6) if self.n else None
        peak = round(math.sqrt(self.max2), 6) if self.n else None
        return {"tracking_rms": rms, "tracking_max": peak, "tracked_ticks": self.n}
