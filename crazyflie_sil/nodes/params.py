"""ROS 2 parameters of the nodes: declared with descriptors and ranges, read-only after start.

Why read-only: the core objects resolve their parameters once (the firmware controller, the
noise streams); changing a gain mid-flight would silently break the determinism contract.
Why the names: the profiles in ``config/profiles/`` are ROS 2 params files with nested
``vehicle:``/``sensing:`` blocks, which ROS flattens to ``vehicle.mass``…, and the firmware
parameters keep the firmware's parameter-tree names (``posCtlPid.xKp``, ``pid_rate.roll_kd``),
so ``--ros-args --params-file config/profiles/lab4.yaml -p posCtlPid.xKp:=2.5`` works as a ROS
user expects. Defaults are the ``lab4`` profile, so a bare ``ros2 run`` flies the report.

Every bad value is refused before anything runs, with a :class:`ConfigError` naming it.
"""

import dataclasses
from functools import cache
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterException,
)
from rclpy.node import Node

from crazyflie_sil.config import (
    RunConfig,
    known_parameter_names,
    read_params_file,
    unknown_name_error,
)
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.firmware import VARIANTS, default_params, validate_params
from crazyflie_sil.firmware.params import param_range
from crazyflie_sil.flight.plan import FlightPlan, load_plan
from crazyflie_sil.flight.sequence import SequencePlan
from crazyflie_sil.model.vehicle import VehicleParams
from crazyflie_sil.paths import profile_path
from crazyflie_sil.sensing.noise import NoiseParams
from crazyflie_sil.sim.timing import PLANT_DT, Timing, timing

_BIG = 1e9

# (low, high) per vehicle field; the dataclass adds the finer rules (e.g. > 0) with messages.
_VEHICLE_RANGES: dict[str, tuple[float, float]] = {
    "mass": (0.0, 100.0), "ixx": (0.0, 10.0), "iyy": (0.0, 10.0), "izz": (0.0, 10.0),
    "gravity": (0.0, 100.0), "ct": (0.0, 10.0), "cp": (0.0, 10.0), "rho": (0.0, 100.0),
    "prop_diameter": (0.0, 10.0), "arm_lever": (0.0, 10.0), "kappa": (0.0, 1.0),
    "motor_ramp_time": (0.0, 100.0), "motor_lag_tau": (0.0, 100.0), "dt": (1e-6, 1.0),
    "bbox_xy": (0.0, 1e6), "bbox_z": (0.0, 1e6),
}
_CHOICES = {"integrator": ("euler", "rk4"), "yaw_torque": ("cp", "kappa")}


@cache
def lab4_defaults() -> dict[str, Any]:
    """The ``lab4`` profile, flattened to ROS parameter names (the declared defaults)."""
    flat: dict[str, Any] = {}

    def walk(prefix: str, value: Any) -> None:
        if isinstance(value, dict):
            for k, v in value.items():
                walk(f"{prefix}{k}.", v)
        else:
            flat[prefix[:-1]] = value

    walk("", read_params_file(profile_path("lab4")))
    return flat


def check_parameter_names(node: Node) -> None:
    """Refuse a parameter given to ``node`` (params file or ``-p``) that no node knows, with
    a did-you-mean: ROS would ignore it silently, and a mistyped gain would fly the default.
    (``qos_overrides.*`` are rclpy's own.)"""
    known = known_parameter_names() | set(getattr(node, "_parameters", {}))  # + rclpy's own
    for name in sorted(getattr(node, "_parameter_overrides", {})):
        if name not in known and not name.startswith("qos_overrides."):
            raise unknown_name_error(name, known)


def declare(node: Node, name: str, default: Any, description: str, *,
            lo: float | None = None, hi: float | None = None, step: float = 0.0,
            choices: tuple[str, ...] | None = None) -> Any:
    """Declare one read-only parameter and return its value; errors name the parameter."""
    desc = ParameterDescriptor(name=name, description=description, read_only=True)
    if isinstance(default, bool):
        pass
    elif isinstance(default, int) and lo is not None:
        desc.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
    elif isinstance(default, float) and lo is not None:
        desc.floating_point_range = [FloatingPointRange(from_value=float(lo),
                                                        to_value=float(hi), step=step)]
    if choices:
        desc.additional_constraints = "one of: " + ", ".join(choices)
    try:
        value = node.declare_parameter(name, default, desc).value
    except InvalidParameterTypeException as exc:
        kind = type(default).__name__ if not isinstance(default, (list, tuple)) else "list"
        hint = " (write 1.0, not 1: ROS does not turn an integer into a float)" \
            if isinstance(default, float) else ""
        raise ConfigError(name, f"must be a {kind}{hint}; {exc}") from exc
    except InvalidParameterValueException as exc:
        where = f" [{lo:g}, {hi:g}]" if lo is not None else ""
        raise ConfigError(name, f"value out of range{where}: {exc}") from exc
    except ParameterException as exc:
        raise ConfigError(name, str(exc)) from exc
    if choices and value not in choices:
        raise ConfigError(name, f"must be one of {', '.join(choices)}, got {value!r}")
    return value


def declare_variant(node: Node, default: str) -> str:
    """``firmware_variant``, e.g. 2021.06: ``-p firmware_variant:=2026.08`` arrives as a
    double (YAML), so a number is accepted and read back as its text."""
    desc = ParameterDescriptor(name="firmware_variant", read_only=True, dynamic_typing=True,
                               description="firmware generation emulated",
                               additional_constraints="one of: " + ", ".join(VARIANTS))
    value = node.declare_parameter("firmware_variant", default, desc).value
    text = repr(value) if isinstance(value, float) else str(value)
    if text not in VARIANTS:
        raise ConfigError("firmware_variant", f"unknown firmware variant {value!r} "
                          f"(known: {', '.join(VARIANTS)})")
    return text


def declare_vehicle(node: Node) -> VehicleParams:
    """``vehicle.*`` (every :class:`VehicleParams` field) → a validated VehicleParams."""
    defaults = lab4_defaults()
    values: dict[str, Any] = {}
    for f in dataclasses.fields(VehicleParams):
        name = f"vehicle.{f.name}"
        default = defaults.get(name, f.default)
        if isinstance(default, tuple):
            default = [float(v) for v in default]
        elif isinstance(default, (int, float)) and not isinstance(default, bool):
            default = float(default)
        lo, hi = _VEHICLE_RANGES.get(f.name, (None, None))
        values[f.name] = declare(node, name, default,
                                 f"{name}: see crazyflie_sil.model.vehicle (SI units)",
                                 lo=lo, hi=hi, choices=_CHOICES.get(f.name))
    timing(values["dt"])  # 2 ms or 1 ms, else a ConfigError naming vehicle.dt
    try:
        return VehicleParams(**values)
    except ValueError as exc:
        field = str(exc).split(":", 1)[0]
        raise ConfigError(f"vehicle.{field}", str(exc).split(":", 1)[-1].strip()) from exc


def declare_timing(node: Node) -> Timing:
    """``vehicle.dt`` alone (the nodes that need only the rates): its :class:`Timing`."""
    dt = declare(node, "vehicle.dt", float(lab4_defaults().get("vehicle.dt", PLANT_DT)),
                 "plant tick, s: 0.002 (two 1 kHz firmware ticks per plant tick) or 0.001",
                 lo=1e-6, hi=1.0)
    return timing(dt)


def declare_sensing(node: Node) -> NoiseParams:
    """``sensing.*`` (report Table 3 noise) → NoiseParams."""
    defaults = lab4_defaults()
    values = {}
    for f in dataclasses.fields(NoiseParams):
        name = f"sensing.{f.name}"
        default = float(defaults.get(name, f.default))
        values[f.name] = declare(node, name, default, f"noise {f.name} (report Table 3)",
                                 lo=0.0, hi=1e3)
    return NoiseParams(**values)


def declare_seed(node: Node) -> int:
    return declare(node, "seed", 0, "seed of every random stream of the run",
                   lo=0, hi=2**32 - 1)


def declare_plan(node: Node, vehicle: VehicleParams | None = None
                 ) -> FlightPlan | SequencePlan:
    """``plan``: A, B (report Tables 4–5) or the path of a plan YAML, waypoints or a
    sequence."""
    spec = declare(node, "plan", "A", "flight plan: A, B or a plan YAML path")
    bbox = (vehicle.bbox_xy, vehicle.bbox_z) if vehicle is not None else (10.0, 10.0)
    return load_plan(spec, *bbox)


def declare_firmware(node: Node, plan: FlightPlan | SequencePlan | None
                     ) -> tuple[str, dict[str, float], float]:
    """``firmware_variant``, ``gyro_lpf_hz`` and every firmware parameter of that variant.

    Precedence: firmware default < the plan's gains (when ``plan_gains`` is true, the default,
    so a hand-started graph flies a plan with its Table 5 gains) < an explicit parameter.
    Returns (variant, the overrides as the fast path's ``RunConfig.firmware_params`` holds
    them, gyro cut-off).
    """
    defaults = lab4_defaults()
    variant = declare_variant(node, str(defaults.get("firmware_variant", "2021.06")))
    gyro = declare(node, "gyro_lpf_hz", float(defaults.get("gyro_lpf_hz", 80.0)),
                   "gyro low-pass cut-off, Hz (0 = off)", lo=0.0, hi=499.0)
    use_gains = declare(node, "plan_gains", True,
                        "apply the plan's position-PID gains as the firmware defaults")
    base = default_params(variant)
    gains = dict(plan.gains) if (plan is not None and use_gains) else {}
    try:
        gains = validate_params(variant, gains)
    except ValueError as exc:
        raise ConfigError(f"plan.gains.{str(exc).split(':', 1)[0]}", str(exc)) from exc
    values = {}
    for name, value in base.items():
        lo, hi, step = param_range(name)
        values[name] = declare(node, name, float(gains.get(name, value)),
                               f"firmware parameter {name} (firmware.md §4)",
                               lo=lo, hi=hi, step=step)
    explicit = [k for k in getattr(node, "_parameter_overrides", {}) if k in base]
    overrides = dict(gains)
    for name in explicit:
        overrides[name] = values[name]
    try:
        overrides = validate_params(variant, overrides)
    except ValueError as exc:
        raise ConfigError(str(exc).split(":", 1)[0], str(exc).split(":", 1)[-1].strip()) \
            from exc
    return variant, overrides, gyro


def declare_run_config(node: Node) -> tuple[RunConfig, FlightPlan | SequencePlan]:
    """Everything of the run (the recorder stores it whole): a RunConfig and the plan."""
    defaults = lab4_defaults()
    profile = declare(node, "profile", str(defaults.get("profile", "lab4")),
                      "vehicle profile name (recorded)")
    vehicle = declare_vehicle(node)
    sensing = declare_sensing(node)
    seed = declare_seed(node)
    plan = declare_plan(node, vehicle)
    variant, fw, gyro = declare_firmware(node, plan)
    cfg = RunConfig(profile=profile, firmware_variant=variant, vehicle=vehicle, sensing=sensing,
                    firmware_params=fw, gyro_lpf_hz=gyro, seed=seed)
    return cfg, plan


def declare_common(node: Node) -> tuple[bool, bool, float]:
    """The graph's shape and its wall-clock timeout, shared by every node."""
    record = declare(node, "record", True,
                     "a recorder is part of the run: wait for it before publishing")
    with_commander = declare(node, "with_commander", True,
                             "a commander is part of the run (setpoints on position ticks)")
    timeout_s = declare(node, "timeout_s", 10.0,
                        "wall-clock seconds an input may be missing before the run ends",
                        lo=0.01, hi=1e5)
    node.run_id = declare(node, "run_id", "",
                          "the run this node belongs to: it obeys only a plant of that run "
                          "('' = any run; the launcher gives each run its own)")
    return record, with_commander, timeout_s


def run_params_yaml(cfg: RunConfig, plan_file: str, extra: dict[str, Any]) -> dict[str, Any]:
    """The ``/**: ros__parameters`` mapping that makes the nodes run ``cfg`` exactly.

    Written by the launcher; the controller gets the firmware overrides explicitly and
    ``plan_gains: false``, exactly like ``run_fast(cfg, plan)``, which flies
    ``cfg.firmware_params`` and nothing else.
    """
    d = cfg.to_dict()
    params: dict[str, Any] = {
        "profile": d["profile"],
        "firmware_variant": d["firmware_variant"],
        "seed": int(d["seed"]),
        "gyro_lpf_hz": float(d["gyro_lpf_hz"]),
        "vehicle": {k: ([float(x) for x in v] if isinstance(v, list) else
                        (float(v) if isinstance(v, (int, float)) else v))
                    for k, v in d["vehicle"].items()},
        "sensing": {k: float(v) for k, v in d["sensing"].items()},
        "plan": plan_file,
        "plan_gains": False,
    }
    for name, value in d["firmware_params"].items():
        params[name] = float(value)
    params.update(extra)
    return {"/**": {"ros__parameters": params}}
