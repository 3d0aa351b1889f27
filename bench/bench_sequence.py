"""Sequence plans on ``fly --fast``: their speed against a waypoint plan's, flown alongside.

    python bench/bench_sequence.py [--runs 5] [--firmware 2026.08] [--waypoint A]
                                   [--sequence plan_a_hlc figure8 hover_stream]

Prints the median real-time factor (simulated seconds per wall second of the flight's loop,
as ``fly --fast`` reports it; not the process start or the kernel's load) of each plan on the
compiled kernel, recorded and without a bag, and each sequence plan's ratio to the waypoint
plan's. The plans' runs are interleaved, so a drifting machine affects them alike. The
real-time factor divides by each plan's own simulated time, so plans of different lengths
compare per simulated second. Not a test: numbers depend on the machine.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from crazyflie_sil.config import load_config  # noqa: E402
from crazyflie_sil.flight.plan import load_plan  # noqa: E402
from crazyflie_sil.sim.fast import run_fast  # noqa: E402


def _plan(name: str):
    path = ROOT / "config" / "plans" / f"{name}.yaml"
    return load_plan(path if path.exists() else name)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--firmware", default=None)
    ap.add_argument("--waypoint", default="A")
    ap.add_argument("--sequence", nargs="+", default=["plan_a_hlc", "figure8", "hover_stream"])
    args = ap.parse_args()
    names = [args.waypoint, *args.sequence]
    runs = {}
    for name in names:
        plan = _plan(name)
        runs[name] = (load_config("lab4", args.firmware, 0, None, plan.gains), plan)
    cfg0 = runs[args.waypoint][0]
    print(f"firmware {cfg0.firmware_variant}, engine compiled, {args.runs} runs each")
    for cfg, plan in runs.values():  # kernel loaded, first-call costs paid
        run_fast(cfg, plan, None, record=False, engine="compiled")
    for record in (False, True):
        rtf: dict[str, list[float]] = {n: [] for n in names}
        for _ in range(args.runs):
            for name, (cfg, plan) in runs.items():
                with tempfile.TemporaryDirectory() as tmp:
                    r = run_fast(cfg, plan, Path(tmp) / "bag" if record else None,
                                 record=record, engine="compiled")
                assert r.status == "complete", (name, r.status)
                rtf[name].append(r.real_time_factor)
        base = statistics.median(rtf[args.waypoint])
        what = "recorded" if record else "no bag"
        for name in names:
            m = statistics.median(rtf[name])
            print(f"  {what:8s} {name:14s} {m:8.0f}x  ratio {m / base:5.2f}  "
                  f"(runs {', '.join(f'{x:.0f}' for x in rtf[name])})")


if __name__ == "__main__":
    main()
