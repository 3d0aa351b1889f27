"""Benchmark: wall time of ``crazyflie-sil report`` on a 60 s flight (budget: < 5 s), or on
a plan of thousands of waypoints (``--waypoints 10000``: budget < 10 s).

Why: the report is run after every flight and in parameter sweeps; the issue fixes its
budget at 5 s for a 60 s flight, and at 10 s for 10,000 waypoints. Run:

    python bench/bench_report.py [--bag DIR] [--sim] [--waypoints N] [--repeats 3] [--compare]

Without ``--bag`` a synthetic ≥ 60 s flight (``analysis/synthetic.py``: plan A repeated, the
real commander, every topic at the simulator's rates) is written to a temporary directory;
``--sim`` flies plan A on the fast path repeatedly instead (needs ``sim.fast.run_fast``).
Reports the median of ``--repeats`` in-process ``make_report`` calls split into load,
metrics and figures, and one cold ``report`` subprocess (imports included, as a user runs it).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from crazyflie_sil.analysis import figures, make_report  # noqa: E402
from crazyflie_sil.analysis.load import load_bag  # noqa: E402
from crazyflie_sil.analysis.summary import flight_metrics  # noqa: E402


def synthetic_bag(tmp: Path) -> Path:
    from crazyflie_sil.analysis.synthetic import fly_synthetic, plan_a, write_synthetic_bag

    f = fly_synthetic(plan_a(6, hold=0.8), noise_std=0.005)
    return write_synthetic_bag(tmp / "bag", f)


def sim_bag(tmp: Path) -> Path:
    """Plan A on the fast path with its waypoints repeated until the flight lasts ≥ 60 s."""
    from crazyflie_sil.config import load_config
    from crazyflie_sil.flight.plan import FlightPlan, load_plan
    from crazyflie_sil.sim.fast import run_fast

    a = load_plan("A")
    wps = a.waypoints + a.waypoints[1:] * 4  # ≈ 70 s with lab4 (≥ 60 s)
    plan = FlightPlan("A-long", wps, a.tolerance, 120.0, a.yaw_deg, dict(a.gains))
    cfg = load_config("lab4", None, 0, None, plan.gains)
    run_fast(cfg, plan, tmp / "bag")
    return tmp / "bag"


def many_waypoints_bag(tmp: Path, n: int) -> Path:
    """A fast-path flight of ``n`` waypoints a centimetre apart around a hover, each reached
    at once (tolerance 10 cm): the report's per-waypoint work, not a long flight."""
    from crazyflie_sil.config import load_config
    from crazyflie_sil.flight.plan import FlightPlan, Waypoint
    from crazyflie_sil.sim.fast import run_fast

    wps = (Waypoint((0.0, 0.0, 0.5), 1.0),) + tuple(
        Waypoint((0.01 * (i % 3 - 1), 0.005 * (i % 5 - 2), 0.5), 0.0) for i in range(n - 1))
    plan = FlightPlan(f"many-{n}", wps, 0.1, 400.0, 0.0, {})
    run_fast(load_config("lab4", None, 0, None, {}), plan, tmp / "bag")
    return tmp / "bag"


_CLI = """
import argparse, sys
from crazyflie_sil.analysis import add_report_parser
p = argparse.ArgumentParser(); add_report_parser(p.add_subparsers(dest="c", required=True))
a = p.parse_args(sys.argv[1:]); sys.exit(a.func(a))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bag", type=Path, default=None)
    ap.add_argument("--sim", action="store_true", help="fly plan A on the fast path")
    ap.add_argument("--waypoints", type=int, default=0, metavar="N",
                    help="fly a plan of N waypoints instead (budget 10 s)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--compare", action="store_true",
                    help="also compare against a CSV of the same flight shifted by 0.5 s")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmpdir:
        tmp = Path(tmpdir)
        t0 = time.perf_counter()
        budget = 10.0 if args.waypoints else 5.0
        bag = args.bag or (many_waypoints_bag(tmp, args.waypoints) if args.waypoints else
                           sim_bag(tmp) if args.sim else synthetic_bag(tmp))
        print(f"bag: {bag} (made in {time.perf_counter() - t0:.2f} s)")
        csv = None
        if args.compare:
            import numpy as np

            est = load_bag(bag).estimate
            assert est is not None
            csv = tmp / "shifted.csv"
            np.savetxt(csv, np.column_stack([est.t + 0.5, est.position]), delimiter=",",
                       header="t,x,y,z", comments="")
        parts: dict[str, list[float]] = {"load": [], "metrics": [], "figures": [],
                                         "make_report": []}
        for i in range(args.repeats):
            t = time.perf_counter()
            data = load_bag(bag)
            parts["load"].append(time.perf_counter() - t)
            t = time.perf_counter()
            m = flight_metrics(data)
            parts["metrics"].append(time.perf_counter() - t)
            t = time.perf_counter()
            figures.all_figures(data, m, tmp / f"fig{i}")
            parts["figures"].append(time.perf_counter() - t)
            t = time.perf_counter()
            m = make_report(bag, csv, tmp / f"report{i}")
            parts["make_report"].append(time.perf_counter() - t)
        dur = data.position.t[-1] - data.position.t[0] if data.position is not None else 0.0
        print(f"flight: {dur:.1f} s of data, status {m['status']}, "
              f"flight time {m['flight_time']} s, {len(data.truth or [])} ground-truth samples")
        for name, vals in parts.items():
            print(f"  {name:12s} median {statistics.median(vals):6.3f} s  "
                  f"(min {min(vals):.3f}, max {max(vals):.3f})")
        cmd = [sys.executable, "-c", _CLI, "report", str(bag), "--out", str(tmp / "cli")]
        if csv is not None:
            cmd += ["--compare", str(csv)]
        t = time.perf_counter()
        subprocess.run(cmd, check=False, capture_output=True, cwd=ROOT)
        cold = time.perf_counter() - t
        verdict = "OK" if cold < budget else "OVER BUDGET"
        print(f"  cold CLI     {cold:6.3f} s (imports included; budget {budget:g} s: {verdict})")


if __name__ == "__main__":
    main()
