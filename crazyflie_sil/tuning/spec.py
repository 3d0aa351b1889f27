"""Command-line specs of a sweep or a tuning run, validated before anything flies.

Why here and strict: a sweep of thousands of flights that dies (or, worse, silently sweeps
the wrong parameter) after minutes because of a typo costs real time, so every spec is
checked up front and an error names the spec as written (``posCtlPid.xKq=1:2:3``) and the
parameter, as :class:`~crazyflie_sil.errors.ConfigError` does everywhere else.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from crazyflie_sil.errors import ConfigError
from crazyflie_sil.firmware import default_params, validate_params

__all__ = ["GridSpec", "check_param", "grid_points", "parse_bounds", "parse_grid",
           "parse_params", "parse_seeds", "random_points"]


@dataclass(frozen=True)
class GridSpec:
    """``name=start:stop:count`` — ``count`` evenly spaced values from start to stop."""

    name: str
    start: float
    stop: float
    count: int
    text: str

    def values(self) -> np.ndarray:
        return np.linspace(self.start, self.stop, self.count)


def check_param(variant: str, name: str, value: float, where: str) -> None:
    """``name`` must be a firmware parameter of ``variant`` and accept ``value``."""
    try:
        validate_params(variant, {name: value})
    except ValueError as exc:
        raise ConfigError(where, str(exc)) from exc


def _number(text: str, what: str, where: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise ConfigError(where, f"{what} {text.strip()!r} is not a number") from None
    if not math.isfinite(v):
        raise ConfigError(where, f"{what} must be finite, got {text.strip()!r}")
    return v


def parse_grid(items: Sequence[str], variant: str, allow_no_count: bool = False
               ) -> list[GridSpec]:
    """Parse ``NAME=START:STOP:COUNT`` items (COUNT optional if ``allow_no_count``, for
    random sampling). Raises ConfigError naming the item for an unknown parameter, a
    non-numeric part, an empty range (stop <= start), count < 1, a duplicate name, or
    grid values the parameter does not accept (e.g. a non-integer ``thrustBase``)."""
    if not items:
        raise ConfigError("--grid", "give at least one NAME=START:STOP:COUNT")
    specs: list[GridSpec] = []
    seen: set[str] = set()
    for item in items:
        where = f"--grid {item}"
        if "=" not in item:
            raise ConfigError(where, "must look like NAME=START:STOP:COUNT")
        name, rng = (s.strip() for s in item.split("=", 1))
        if not name:
            raise ConfigError(where, "missing parameter name before '='")
        parts = rng.split(":")
        if len(parts) not in ((2, 3) if allow_no_count else (3,)):
            raise ConfigError(where, "must look like NAME=START:STOP:COUNT"
                              + (" (or NAME=START:STOP with --random)" if allow_no_count
                                 else ""))
        start = _number(parts[0], "start", where)
        stop = _number(parts[1], "stop", where)
        count = 1
        if len(parts) == 3:
            text = parts[2].strip()
            try:
                count = int(text)
            except ValueError:
                raise ConfigError(where, f"count {text!r} is not an integer") from None
            if count < 1:
                raise ConfigError(where, f"count must be >= 1, got {count}")
        if not stop > start and not (count == 1 and stop == start):
            raise ConfigError(where, f"empty range: stop ({stop:g}) must be greater than "
                              f"start ({start:g})")
        if name in seen:
            raise ConfigError(where, f"{name} is swept twice")
        seen.add(name)
        spec = GridSpec(name, start, stop, count, item)
        for v in ((start, stop) if allow_no_count else spec.values()):
            check_param(variant, name, float(v), where)
        specs.append(spec)
    return specs


def grid_points(specs: Sequence[GridSpec]) -> list[dict[str, float]]:
    """The full factorial grid, first spec varying slowest."""
    axes = [s.values() for s in specs]
    mesh = np.meshgrid(*axes, indexing="ij")
    flat = [m.ravel() for m in mesh]
    return [{s.name: float(f[i]) for s, f in zip(specs, flat, strict=True)}
            for i in range(flat[0].size)]


def random_points(specs: Sequence[GridSpec], count: int, seed: int, variant: str
                  ) -> list[dict[str, float]]:
    """``count`` points uniform in the box of the specs (integer parameters rounded)."""
    if count < 1:
        raise ConfigError("--random", f"must be >= 1, got {count}")
    rng = np.random.Generator(np.random.PCG64(seed))
    ints = _integer_params(variant)
    out = []
    for _ in range(count):
        p = {}
        for s in specs:
            v = float(rng.uniform(s.start, s.stop))
            p[s.name] = float(round(v)) if s.name in ints else v
        out.append(p)
    return out


def _integer_params(variant: str) -> set[str]:
    return {n for n in default_params(variant)
            if n.endswith(("thrustBase", "thrustMin", "idleThrust"))}


MAX_FLIGHTS = 100_000
"""Flights a sweep or tune starts without ``--max-flights`` (a mistyped range like
``--seeds 0-100000000`` would otherwise start 10⁸ flights)."""


def check_flight_count(n: int, limit: int, what: str) -> None:
    """Refuse ``n`` flights above ``limit`` with the way to ask for them anyway."""
    if n > limit:
        raise ConfigError("--max-flights", f"{what} = {n:,} flights, more than {limit:,}; "
                          f"pass --max-flights {n} to fly them")


def count_seeds(text: str) -> int:
    """How many seeds ``--seeds`` names, without listing them (ranges counted)."""
    n = 0
    for part in str(text).split(","):
        part = part.strip()
        if "-" in part:
            lo, _, hi = part.partition("-")
            try:
                n += max(int(hi) - int(lo) + 1, 0)
            except ValueError:
                n += 1  # parse_seeds names the bad part
        elif part:
            n += 1
    return n


def parse_seeds(text: str, limit: int | None = None) -> list[int]:
    """``"0,1,5-7"`` → [0, 1, 5, 6, 7]: seeds and inclusive ranges (at most ``limit``,
    counted before any list is made)."""
    if limit is not None and count_seeds(text) > limit:
        raise ConfigError("--seeds", f"{count_seeds(text):,} seeds, more than the "
                          f"{limit:,} flights allowed (--max-flights)")
    seeds: list[int] = []
    for part in str(text).split(","):
        part = part.strip()
        if not part:
            continue
        try:
            if "-" in part:
                lo, hi = part.split("-", 1)
                a, b = int(lo), int(hi)
                if b < a:
                    raise ValueError
                seeds.extend(range(a, b + 1))
            else:
                seeds.append(int(part))
        except ValueError:
            raise ConfigError("--seeds", f"{part!r} is not a seed or a range a-b") from None
    if not seeds:
        raise ConfigError("--seeds", "no seeds given")
    for s in seeds:
        if not 0 <= s < 2**32:
            raise ConfigError("--seeds", f"seed {s} is outside [0, 2^32)")
    if len(set(seeds)) != len(seeds):
        raise ConfigError("--seeds", "a seed is listed twice")
    return seeds


def parse_params(text: str, variant: str) -> list[str]:
    """``"posCtlPid.xKp,posCtlPid.yKp"`` → names, each a firmware parameter of ``variant``."""
    names = [p.strip() for p in str(text).split(",") if p.strip()]
    if not names:
        raise ConfigError("--params", "no parameter names given")
    defaults = default_params(variant)
    for name in names:
        check_param(variant, name, defaults.get(name, 0.0), f"--params {name}")
    if len(set(names)) != len(names):
        raise ConfigError("--params", "a parameter is listed twice")
    return names


def parse_bounds(items: Sequence[str] | None, variant: str) -> dict[str, tuple[float, float]]:
    """``NAME=LO:HI`` items → {name: (lo, hi)} (lo < hi)."""
    out: dict[str, tuple[float, float]] = {}
    for item in items or []:
        where = f"--bounds {item}"
        if "=" not in item or item.count(":") != 1:
            raise ConfigError(where, "must look like NAME=LO:HI")
        name, rng = (s.strip() for s in item.split("=", 1))
        lo_t, hi_t = rng.split(":")
        lo = _number(lo_t, "LO", where)
        hi = _number(hi_t, "HI", where)
        if not hi > lo:
            raise ConfigError(where, f"empty range: HI ({hi:g}) must be greater than LO "
                              f"({lo:g})")
        check_param(variant, name, lo, where)
        check_param(variant, name, hi, where)
        out[name] = (lo, hi)
    return out
