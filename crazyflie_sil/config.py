"""Run configuration: a vehicle profile (a ROS 2 params file), overrides, plan, seed.

The profiles in ``config/profiles/`` are ROS 2 params files (``/**: ros__parameters: …``) so
the nodes load them with ``--params-file``; the fast path reads the very same files here.
Every value is validated before anything flies, with an error naming the field.
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from crazyflie_sil import yamlio
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.paths import config_dir, profile_path
from crazyflie_sil.sensing.noise import NoiseParams
from crazyflie_sil.sim.timing import timing

PROFILES = ("lab4", "sysid")
NODE_PARAMETERS = ("profile", "firmware_variant", "gyro_lpf_hz", "seed", "plan", "plan_gains",
                   "record", "with_commander", "timeout_s", "real_time_factor",
                   "startup_timeout_s", "out", "flush_period_s", "quiet_s", "resend_period_s",
                   "settle_s", "use_sim_time", "run_id")
"""The names without a group that some node of the graph declares (one params file serves
all five nodes, so a node accepts the others' names too)."""


def _vehicle_params_cls() -> type:
    from crazyflie_sil.model.vehicle import VehicleParams

    return VehicleParams


@dataclass(frozen=True)
class RunConfig:
    """Everything a run needs besides the plan: recorded whole in the bag's run record."""

    profile: str
    firmware_variant: str
    vehicle: Any  # crazyflie_sil.model.VehicleParams
    sensing: NoiseParams
    firmware_params: dict[str, float] = field(default_factory=dict)  # overrides only
    gyro_lpf_hz: float = 80.0
    seed: int = 0

    def to_dict(self) -> dict[str, Any]:
        vehicle = dataclasses.asdict(self.vehicle)
        vehicle = {k: list(v) if isinstance(v, tuple) else v for k, v in vehicle.items()}
        return {
            "profile": self.profile,
            "firmware_variant": self.firmware_variant,
            "seed": self.seed,
            "gyro_lpf_hz": self.gyro_lpf_hz,
            "vehicle": vehicle,
            "sensing": dataclasses.asdict(self.sensing),
            "firmware_params": dict(self.firmware_params),
        }


@functools.cache
def known_parameter_names() -> frozenset[str]:
    """Every parameter name of a run: the vehicle's, the noise's, the firmware's of every
    variant, and :data:`NODE_PARAMETERS` — what a profile may hold and a node may be given."""
    from crazyflie_sil.firmware import VARIANTS, default_params

    names = set(NODE_PARAMETERS)
    names.update(f"vehicle.{f.name}" for f in dataclasses.fields(_vehicle_params_cls()))
    names.update(f"sensing.{f.name}" for f in dataclasses.fields(NoiseParams))
    for variant in VARIANTS:
        names.update(default_params(variant))
    return frozenset(names)


def unknown_name_error(name: str, known: frozenset[str] | set[str]) -> ConfigError:
    """The error for a parameter name no part of a run knows, with a did-you-mean."""
    close = difflib.get_close_matches(name, sorted(known), n=1)
    return ConfigError(name, "unknown parameter" + (f" (did you mean {close[0]}?)"
                                                    if close else ""))


def flatten(params: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested params-file mappings as ROS flattens them: ``{vehicle: {mass: …}}`` →
    ``{"vehicle.mass": …}``."""
    out: dict[str, Any] = {}
    for key, value in params.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, f"{name}."))
        else:
            out[name] = value
    return out


def read_params_file(path: Path) -> dict[str, Any]:
    """The ``ros__parameters`` mapping of a ROS 2 params file (wildcard node ``/**``)."""
    try:
        data = yamlio.load(yamlio.read_text(path))
    except yaml.YAMLError as exc:
        raise ConfigError("profile", f"malformed YAML: {exc}", str(path)) from exc
    except UnicodeError as exc:
        raise ConfigError("profile", f"not a UTF-8 text file ({exc.reason})",
                          str(path)) from exc
    except OSError as exc:
        raise ConfigError("profile", f"cannot read: {exc.strerror or exc}", str(path)) from exc
    try:
        params = data["/**"]["ros__parameters"]
    except (TypeError, KeyError) as exc:
        raise ConfigError("/**.ros__parameters", "missing: not a ROS 2 params file",
                          str(path)) from exc
    if not isinstance(params, dict):
        raise ConfigError("/**.ros__parameters", "must be a mapping", str(path))
    return params


def _coerce(section: str, key: str, value: Any, default: Any) -> Any:
    name = f"{section}.{key}"
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(name, f"must be a string, got {value!r}")
        return value
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)) or len(value) != len(default):
            raise ConfigError(name, f"must be a list of {len(default)} numbers, got {value!r}")
        return tuple(_coerce(section, f"{key}[{i}]", v, 0.0) for i, v in enumerate(value))
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(name, f"must be a number, got {value!r}")
    if not math.isfinite(float(value)):
        raise ConfigError(name, f"must be finite, got {value!r}")
    return float(value)


def _build(cls: type, section: str, values: dict[str, Any], base: Any | None = None) -> Any:
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for key in values:
        if key not in fields:
            close = difflib.get_close_matches(key, fields, n=1)
            hint = f" (did you mean {section}.{close[0]}?)" if close else ""
            raise ConfigError(f"{section}.{key}", f"unknown parameter{hint}")
    kwargs = {}
    for name, f in fields.items():
        if name in values:
            default = getattr(base, name) if base is not None else (
                f.default if f.default is not dataclasses.MISSING else 0.0)
            if default is dataclasses.MISSING:
                default = 0.0
            kwargs[name] = _coerce(section, name, values[name], default)
        elif base is not None:
            kwargs[name] = getattr(base, name)
        else:
            raise ConfigError(f"{section}.{name}", "missing from the profile")
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except (TypeError, ValueError) as exc:
        raise ConfigError(section, str(exc)) from exc


def parse_overrides(items: list[str] | None) -> dict[str, Any]:
    """``["vehicle.mass=0.03", "posCtlPid.xKp=2.5"]`` → ``{"vehicle.mass": 0.03, ...}``."""
    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise ConfigError(item, "an override must look like name=value")
        name, text = item.split("=", 1)
        try:
            value = yamlio.load(text)
        except yaml.YAMLError as exc:
            raise ConfigError(name, f"cannot parse value {text!r}") from exc
        out[name.strip()] = value
    return out


def load_config(profile: str = "lab4", firmware_variant: str | None = None, seed: int = 0,
                overrides: dict[str, Any] | None = None,
                plan_gains: dict[str, float] | None = None) -> RunConfig:
    """Build and validate a :class:`RunConfig`.

    Precedence, low to high: firmware defaults < profile < plan gains < overrides.
    Override names are ``vehicle.*``, ``sensing.*``, ``gyro_lpf_hz`` or firmware parameter
    names (``posCtlPid.xKp``, ``pid_rate.roll_kd``, …).
    """
    from crazyflie_sil.firmware import VARIANTS, validate_params

    path = Path(profile)
    if profile in PROFILES:
        path = profile_path(profile)
    elif not path.is_file():
        raise ConfigError("profile", f"unknown profile {profile!r} (known: {', '.join(PROFILES)}, "
                          f"or a params file path; profiles live in {config_dir() / 'profiles'})")
    params = read_params_file(path)
    known = known_parameter_names()
    flat = flatten(params)
    for name in flat:  # a typo'd section or name would otherwise fly the defaults
        if name not in known:
            raise unknown_name_error(name, known)
    overrides = dict(overrides or {})
    vehicle_over = {k.split(".", 1)[1]: overrides.pop(k) for k in list(overrides)
                    if k.startswith("vehicle.")}
    sensing_over = {k.split(".", 1)[1]: overrides.pop(k) for k in list(overrides)
                    if k.startswith("sensing.")}
    gyro = overrides.pop("gyro_lpf_hz", params.get("gyro_lpf_hz", 80.0))
    vehicle_cls = _vehicle_params_cls()
    vehicle = _build(vehicle_cls, "vehicle", params.get("vehicle") or {})
    if vehicle_over:
        vehicle = _build(vehicle_cls, "vehicle", vehicle_over, base=vehicle)
    timing(vehicle.dt)  # the plant step every mode runs: 2 ms or 1 ms, else vehicle.dt refused
    sensing = _build(NoiseParams, "sensing", params.get("sensing") or {}, base=NoiseParams())
    if sensing_over:
        sensing = _build(NoiseParams, "sensing", sensing_over, base=sensing)
    variant = firmware_variant or str(params.get("firmware_variant", "2021.06"))
    if variant not in VARIANTS:
        raise ConfigError("firmware_variant", f"unknown variant {variant!r} "
                          f"(known: {', '.join(VARIANTS)})")
    # firmware parameters in the profile (ROS gives them to the nodes too), then the plan's
    fw = {k: v for k, v in flat.items() if "." in k and not k.startswith(("vehicle.",
                                                                          "sensing."))}
    fw.update(plan_gains or {})
    fw.update(overrides)
    try:
        fw = dict(validate_params(variant, fw))
    except ConfigError:
        raise
    except ValueError as exc:
        raise ConfigError(str(exc).split(":")[0].strip("'\" "), str(exc)) from exc
    gyro = _coerce("", "gyro_lpf_hz", gyro, 0.0)
    if gyro < 0:
        raise ConfigError("gyro_lpf_hz", "must be >= 0 (0 disables the gyro low-pass)")
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**32:
        raise ConfigError("seed", f"must be an integer in [0, 2^32), got {seed!r}")
    return RunConfig(profile=str(params.get("profile", path.stem)), firmware_variant=variant,
                     vehicle=vehicle, sensing=sensing, firmware_params=fw, gyro_lpf_hz=gyro,
                     seed=seed)
