"""Node-graph speed: real-time factor of a plan (default A), recorded, in one process and as
five processes, beside the fast path — median of ``--runs`` runs, all in one invocation.

    python bench/bench_graph.py [--runs 3] [--plan A] [--executor events] [--single]

The real-time factor is simulated seconds per wall second of the flight loop (t_0 to the
end); the start-up of the processes is reported separately (``total``). Not a test: the
numbers depend on the machine and on what else runs on it (this one: 2 cores). Targets:
in-process >= 8x, multi-process >= 1.5x.
"""

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
os.environ.setdefault("FASTDDS_DEFAULT_PROFILES_FILE",
                      str(ROOT / "config" / "dds" / "fastdds_localhost.xml"))
os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"

from crazyflie_sil.config import load_config  # noqa: E402
from crazyflie_sil.flight.plan import load_plan  # noqa: E402
from crazyflie_sil.launch import run_graph  # noqa: E402
from crazyflie_sil.nodes.testing import private_domain  # noqa: E402
from crazyflie_sil.sim.fast import run_fast  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--plan", default="A")
    ap.add_argument("--executor", default="events", choices=("events", "single"))
    ap.add_argument("--single", action="store_true",
                    help="also time the in-process graph on the SingleThreadedExecutor")
    args = ap.parse_args()
    plan = load_plan(args.plan)
    cfg = load_config("lab4", None, 0, None, plan.gains)
    cases = [("fast path", None, args.executor), ("inprocess", "inprocess", args.executor),
             ("multiprocess", "multiprocess", args.executor)]
    if args.single:
        cases.insert(2, ("inprocess single", "inprocess", "single"))
    rtf: dict[str, list[float]] = {name: [] for name, _, _ in cases}
    total: dict[str, list[float]] = {name: [] for name, _, _ in cases}
    print(f"plan {plan.name}, profile {cfg.profile}, firmware {cfg.firmware_variant}, "
          f"recorded, {args.runs} run(s) each, {os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as tmp, private_domain() as domain:
        for i in range(args.runs):
            for name, mode, executor in cases:
                out = Path(tmp) / f"{name.replace(' ', '_')}_{i}"
                t0 = time.perf_counter()
                if mode is None:
                    r = run_fast(cfg, plan, out)
                else:
                    r = run_graph(cfg, plan, out, mode=mode, executor=executor,
                                  domain_id=domain)
                total[name].append(time.perf_counter() - t0)
                if r.status != "complete":
                    print(f"  {name}: {r.status} ({r.reason})")
                rtf[name].append(r.real_time_factor)
                print(f"  run {i + 1} {name:17s} {r.real_time_factor:7.2f}x real time "
                      f"({r.sim_time:.2f} s simulated in {r.wall_time:.2f} s, "
                      f"total {total[name][-1]:.2f} s)", flush=True)
    print("\nmedian real-time factor (simulated s per wall s of the flight loop):")
    for name, _, _ in cases:
        print(f"  {name:17s} {statistics.median(rtf[name]):7.2f}x   "
              f"(min {min(rtf[name]):.2f}, max {max(rtf[name]):.2f}; median total wall "
              f"{statistics.median(total[name]):.2f} s incl. start-up)")


if __name__ == "__main__":
    main()
