"""Flight plans: waypoints with hold times, a tolerance ball and position-PID gains.

The report's plans A and B (Tables 4–5) ship as ``config/plans/plan_{a,b}.yaml``; a user
writes their own in the same format. Everything is validated here, before flying, with an
error naming the field (``waypoints[3].hold: must be >= 0``), because a typo found 20 s into
a flight costs a run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from crazyflie_sil import yamlio
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.flight.sequence import SequencePlan, sequence_plan_from_dict
from crazyflie_sil.paths import plan_path

BUILTIN_PLANS = ("A", "B")


@dataclass(frozen=True)
class Waypoint:
    position: tuple[float, float, float]
    hold: float  # s inside the tolerance ball; 0 = pass through


@dataclass(frozen=True)
class FlightPlan:
    name: str
    waypoints: tuple[Waypoint, ...]
    tolerance: float = 0.05
    timeout: float = 60.0
    yaw_deg: float = 0.0
    gains: dict[str, float] = field(default_factory=dict)
    source: str = ""

    def to_dict(self) -> dict[str, Any]:
        """The plan as plain data (recorded in the bag's run record)."""
        return {
            "name": self.name,
            "tolerance": self.tolerance,
            "timeout": self.timeout,
            "yaw_deg": self.yaw_deg,
            "gains": dict(self.gains),
            "waypoints": [
                {"position": list(w.position), "hold": w.hold} for w in self.waypoints
            ],
        }


def _number(value: Any, name: str, source: str, *, minimum: float | None = None,
            strictly_positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(name, f"must be a number, got {value!r}", source)
    x = float(value)
    if not math.isfinite(x):
        raise ConfigError(name, f"must be finite, got {value!r}", source)
    if strictly_positive and x <= 0.0:
        raise ConfigError(name, f"must be > 0, got {value!r}", source)
    if minimum is not None and x < minimum:
        raise ConfigError(name, f"must be >= {minimum:g}, got {value!r}", source)
    return x


_PLAN_KEYS = {"name", "tolerance", "timeout", "yaw_deg", "gains", "waypoints"}
_WAYPOINT_KEYS = {"position", "hold"}


def plan_from_dict(data: Any, source: str = "<plan>",
                   bbox_xy: float = 10.0, bbox_z: float = 10.0) -> FlightPlan:
    """Validate plain data (as parsed from YAML) into a :class:`FlightPlan`.

    ``bbox_xy``/``bbox_z`` are the vehicle's crash box: a waypoint outside it (or below
    the ground) is unreachable and refused here rather than ending the flight as a crash.
    """
    if not isinstance(data, dict):
        raise ConfigError("<plan>", f"must be a mapping, got {type(data).__name__}", source)
    unknown = sorted(set(data) - _PLAN_KEYS)
    if unknown:
        raise ConfigError(unknown[0], f"unknown plan field (known: {sorted(_PLAN_KEYS)})", source)
    if "waypoints" not in data:
        raise ConfigError("waypoints", "missing", source)
    raw_wps = data["waypoints"]
    if not isinstance(raw_wps, list) or not raw_wps:
        raise ConfigError("waypoints", "must be a non-empty list", source)
    tolerance = _number(data.get("tolerance", 0.05), "tolerance", source, strictly_positive=True)
    waypoints = []
    for i, raw in enumerate(raw_wps):
        where = f"waypoints[{i}]"
        if not isinstance(raw, dict):
            raise ConfigError(where, "must be a mapping with position and hold", source)
        unknown = sorted(set(raw) - _WAYPOINT_KEYS)
        if unknown:
            raise ConfigError(f"{where}.{unknown[0]}", "unknown waypoint field", source)
        for key in ("position", "hold"):
            if key not in raw:
                raise ConfigError(f"{where}.{key}", "missing", source)
        pos = raw["position"]
        if not isinstance(pos, (list, tuple)) or len(pos) != 3:
            raise ConfigError(f"{where}.position", f"must be [x, y, z], got {pos!r}", source)
        xyz = tuple(_number(v, f"{where}.position[{j}]", source) for j, v in enumerate(pos))
        if abs(xyz[0]) >= bbox_xy or abs(xyz[1]) >= bbox_xy or xyz[2] >= bbox_z:
            raise ConfigError(f"{where}.position",
                              f"{list(xyz)} is outside the flight box "
                              f"(|x|,|y| < {bbox_xy:g} m, z < {bbox_z:g} m): unreachable", source)
        if xyz[2] < tolerance:
            raise ConfigError(f"{where}.position",
                              f"z = {xyz[2]:g} m is at or below the ground: unreachable "
                              f"(must be >= tolerance {tolerance:g} m)", source)
        hold = _number(raw["hold"], f"{where}.hold", source, minimum=0.0)
        waypoints.append(Waypoint(position=xyz, hold=hold))  # type: ignore[arg-type]
    gains_raw = data.get("gains") or {}
    if not isinstance(gains_raw, dict):
        raise ConfigError("gains", "must be a mapping of firmware parameter names to numbers",
                          source)
    gains = {str(k): _number(v, f"gains.{k}", source) for k, v in gains_raw.items()}
    return FlightPlan(
        name=str(data.get("name", Path(source).stem)),
        waypoints=tuple(waypoints),
        tolerance=tolerance,
        timeout=_number(data.get("timeout", 60.0), "timeout", source, strictly_positive=True),
        yaw_deg=_number(data.get("yaw_deg", 0.0), "yaw_deg", source),
        gains=gains,
        source=source,
    )


def load_plan(spec: str | Path, bbox_xy: float = 10.0,
              bbox_z: float = 10.0) -> FlightPlan | SequencePlan:
    """Load ``A``, ``B`` (the report's plans) or a path to a user's plan YAML: a waypoint
    plan (:class:`FlightPlan`), or a sequence plan (a ``sequence:`` key,
    :class:`~crazyflie_sil.flight.sequence.SequencePlan`)."""
    path = plan_path(str(spec)) if str(spec).upper() in BUILTIN_PLANS else Path(spec)
    if not path.is_file():
        raise ConfigError("plan", f"no such plan file: {path} (use A, B or a YAML path)")
    try:
        data = yamlio.load(yamlio.read_text(path))
    except yaml.YAMLError as exc:
        raise ConfigError("plan", f"malformed YAML: {exc}", str(path)) from exc
    except UnicodeError as exc:
        raise ConfigError("plan", f"not a UTF-8 text file ({exc.reason})", str(path)) from exc
    except OSError as exc:
        raise ConfigError("plan", f"cannot read: {exc.strerror or exc}", str(path)) from exc
    if isinstance(data, dict) and "sequence" in data:
        return sequence_plan_from_dict(data, str(path), bbox_xy, bbox_z)
    return plan_from_dict(data, str(path), bbox_xy, bbox_z)


def waypoint_plan(plan: FlightPlan | SequencePlan, field: str = "--plan") -> FlightPlan:
    """``plan`` if it is a waypoint plan; a sequence plan is refused with a one-line
    :class:`ConfigError` naming ``field`` (for the callers that fly waypoint plans only:
    the compiled kernel, ``fly_reference``)."""
    if isinstance(plan, SequencePlan):
        raise ConfigError(field, f"{plan.name!r} is a sequence plan; a waypoint plan is "
                          "needed here (run_fast and fly_sequence fly sequence plans)")
    return plan

