"""Set-up shared by ``sweep`` and ``tune``: the same plan/profile/override handling as
``crazyflie-sil fly``, so a gain found here flies identically with ``fly --set``."""

from __future__ import annotations

import argparse
import datetime as _dt
import json
from pathlib import Path
from typing import Any

from crazyflie_sil.config import RunConfig, load_config, parse_overrides
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.flight.plan import FlightPlan, load_plan
from crazyflie_sil.flight.sequence import SequencePlan
from crazyflie_sil.sim.fast import RunResult, run_fast
from crazyflie_sil.tuning.spec import MAX_FLIGHTS

__all__ = ["add_common_args", "load_setup", "record_flight", "run_dir", "write_json"]

SUMMARY_KEYS = ("status", "reason", "flight_time", "waypoints", "ticks", "sim_time")
"""The fields a batch summary shares with ``RunResult.to_dict()`` (equal by contract)."""


def add_common_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--plan", default="A", help="A, B (report Tables 4-5) or a plan YAML path")
    p.add_argument("--profile", default="lab4",
                   help="vehicle profile: lab4 (default), sysid, or a params file")
    p.add_argument("--firmware", default=None,
                   help="firmware variant 2021.06 or 2026.08 (default: the profile's)")
    p.add_argument("--set", dest="overrides", action="append", default=[],
                   metavar="NAME=VALUE",
                   help="fixed override for every flight (vehicle.*, sensing.*, firmware "
                   "parameters), as in `fly --set` (repeatable)")
    p.add_argument("--out", type=Path, default=None,
                   help="output directory (default runs/<date-time>_<command>_<plan>/)")
    p.add_argument("--max-flights", type=int, default=MAX_FLIGHTS, metavar="N",
                   help=f"refuse to start more flights than this (default {MAX_FLIGHTS:,})")
    p.add_argument("--workers", type=int, default=None,
                   help="threads flying the batch (processes for a sequence plan on the "
                   "reference core; default: one per core)")


def load_setup(args: argparse.Namespace
               ) -> tuple[RunConfig, FlightPlan | SequencePlan, dict[str, Any]]:
    """(base config, plan, overrides) exactly as ``cmd_fly`` builds them (a waypoint or a
    sequence plan: the latter's cost is the tracking RMS, ``tuning.objective``)."""
    overrides = parse_overrides(args.overrides)
    vehicle = {k: v for k, v in overrides.items() if k.startswith("vehicle.")}
    base = load_config(args.profile, args.firmware, 0, vehicle)
    plan = load_plan(args.plan, base.vehicle.bbox_xy, base.vehicle.bbox_z)
    cfg = load_config(args.profile, args.firmware, 0, overrides, plan.gains)
    return cfg, plan, overrides


def run_dir(args: argparse.Namespace, command: str, marker: str) -> Path:
    """The output directory; refuses one that already holds this command's results."""
    if args.out is not None:
        out = Path(args.out)
    else:
        stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        out = Path("runs") / f"{stamp}_{command}_{Path(str(args.plan)).stem}"
    if (out / marker).exists():
        raise ConfigError("--out", f"{out} already holds a {command} ({marker}); choose "
                          "another directory")
    out.mkdir(parents=True, exist_ok=True)
    return out


def record_flight(args: argparse.Namespace, overrides: dict[str, Any],
                  plan: FlightPlan | SequencePlan,
                  params: dict[str, float], seed: int, out: Path) -> RunResult:
    """Fly one flight on the single-drone fast path and record it as a bag in ``out/bag``."""
    cfg = load_config(args.profile, args.firmware, seed, {**overrides, **params}, plan.gains)
    out.mkdir(parents=True, exist_ok=True)
    result = run_fast(cfg, plan, out / "bag", record=True)
    write_json(out / "summary.json", {**result.to_dict(), "seed": seed, "params": params})
    return result


def write_json(path: Path, data: Any) -> None:
    path.write_text(json.dumps(data, indent=2) + "\n")


DRONE_S_PER_S_PER_CORE = 4500.0
"""The batch's throughput per core, rounded down from bench/bench_batch.py (plan A, N = 1024:
9,000-10,000 drone-s/s on 2 cores): for the estimate printed before a sweep or tune."""


SEQUENCE_DRONE_S_PER_S_PER_CORE = 400.0
"""A sequence plan's flights on the kernel, per core, rounded down from a streaming plan's
(its commands are handled in Python: ``hover_stream`` at N = 64, ~980 drone-s/s on 2 cores;
``plan_a_hlc`` ~4,800)."""
SEQUENCE_REFERENCE_DRONE_S_PER_S_PER_CORE = 4.0
"""A sequence plan's flights on the reference core, one process per core: about 4-5
simulated s per wall s and core here."""


def estimate_text(n_flights: int, max_sim_s: float, sequence: bool = False) -> str:
    """"up to about 3 min" for ``n_flights`` of at most ``max_sim_s`` simulated seconds
    (``sequence``: a sequence plan's, on the kernel if it is usable, else the reference)."""
    from crazyflie_sil.batch import compiled_available
    from crazyflie_sil.batch.compiled import usable_cores

    cores = usable_cores()
    if not sequence:
        per_core = DRONE_S_PER_S_PER_CORE
    elif compiled_available()[0]:
        per_core = SEQUENCE_DRONE_S_PER_S_PER_CORE
    else:
        per_core = SEQUENCE_REFERENCE_DRONE_S_PER_S_PER_CORE
    rate = per_core * cores
    wall = n_flights * max_sim_s / rate
    if wall < 120:
        when = f"{wall:.0f} s"
    elif wall < 7200:
        when = f"{wall / 60:.0f} min"
    else:
        when = f"{wall / 3600:.1f} h"
    return f"up to about {when} on {cores} core(s)"
