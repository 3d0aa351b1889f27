"""Batch fast-path throughput: simulated drone-seconds per wall second for N flights.

    python bench/bench_batch.py [--n 1 64 1024] [--plan A] [--profile lab4] [--firmware V]
                                [--workers auto|K] [--in-process] [--runs 1]

Every flight flies the plan with its own gains (the plan's Table 5 gains jittered by
±10 %) and its own noise seed, as a sweep would. Throughput = Σ simulated flight time /
wall time of the whole ``run_batch`` call (the worker pool is started before, and reused,
as the tuner reuses it). On a shared machine the wall time depends on what else runs, so
the CPU time is reported too: "idle estimate" = Σ simulated time / the largest CPU time of
one process (each worker on a core of its own), what an otherwise idle machine would give.
The single-drone ``run_fast`` is measured too, for reference. Not a test: numbers depend on
the machine (this one: 2 cores, shared with other jobs).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

from crazyflie_sil.batch import auto_workers, run_batch  # noqa: E402
from crazyflie_sil.batch.pool import get_pool  # noqa: E402
from crazyflie_sil.batch.trig import backend  # noqa: E402
from crazyflie_sil.config import load_config  # noqa: E402
from crazyflie_sil.flight.plan import load_plan  # noqa: E402
from crazyflie_sil.sim.fast import run_fast  # noqa: E402


def _flights(plan, n: int) -> tuple[list[dict[str, float]], list[int]]:
    rng = np.random.Generator(np.random.PCG64(1))
    params = [{k: float(v * rng.uniform(0.9, 1.1)) for k, v in plan.gains.items()}
              for _ in range(n)]
    return params, list(range(n))


def _measure(cfg, plan, n: int, workers: int, runs: int) -> tuple[float, float, float, dict]:
    params, seeds = _flights(plan, n)
    rates, idle, walls = [], [], []
    stats = {}
    for _ in range(runs):
        t0 = time.perf_counter()
        c0 = time.process_time()
        res = run_batch(cfg, plan, params, seeds, workers=workers)
        wall = time.perf_counter() - t0
        cpu = max(get_pool(workers).last_cpu) if workers > 0 else time.process_time() - c0
        sim = sum(r["sim_time"] for r in res)
        rates.append(sim / wall)
        idle.append(sim / cpu)
        walls.append(wall)
        stats = {s: sum(1 for r in res if r["status"] == s) for s in
                 ("complete", "crashed", "timeout")}
    return statistics.median(rates), statistics.median(idle), statistics.median(walls), stats


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[1, 64, 1024])
    ap.add_argument("--plan", default="A")
    ap.add_argument("--profile", default="lab4")
    ap.add_argument("--firmware", default=None)
    ap.add_argument("--workers", default="auto", help="auto (default) or a number; 0 = "
                    "in this process")
    ap.add_argument("--in-process", action="store_true",
                    help="also measure every N in this process (workers=0)")
    ap.add_argument("--runs", type=int, default=1)
    args = ap.parse_args()
    plan = load_plan(args.plan)
    cfg = load_config(args.profile, args.firmware, 0, None, plan.gains)
    print(f"plan {plan.name}, profile {cfg.profile}, firmware {cfg.firmware_variant}, "
          f"integrator {cfg.vehicle.integrator}; {os.cpu_count()} CPUs; "
          f"exact numpy ufuncs here: {', '.join(backend().exact_ufuncs) or 'none'}")
    t0 = time.perf_counter()
    c0 = time.process_time()
    r = run_fast(load_config(args.profile, args.firmware, 0, None, plan.gains), plan, None,
                 record=False)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    print(f"  run_fast (1 drone, scalar):      {r.sim_time / wall:7.0f} drone-s/s wall, "
          f"{r.sim_time / cpu:7.0f} idle estimate  ({r.status}, {r.sim_time:.2f} s simulated)")
    for n in args.n:
        workers = auto_workers(n) if args.workers == "auto" else int(args.workers)
        if workers > 0:
            t0 = time.perf_counter()
            pool = get_pool(workers)
            start = time.perf_counter() - t0
            extra = (f", {workers} worker(s) started in {start:.2f} s "
                     f"(exact ufuncs: {', '.join(pool.workers[0].exact_ufuncs)})")
        else:
            extra = ", in this process"
        rate, idle, wall, stats = _measure(cfg, plan, n, workers, args.runs)
        print(f"  run_batch N = {n:5d}:              {rate:7.0f} drone-s/s wall, "
              f"{idle:7.0f} idle estimate  ({wall:.2f} s wall{extra}; {stats})")
        if args.in_process and workers > 0:
            rate, idle, wall, stats = _measure(cfg, plan, n, 0, args.runs)
            print(f"  run_batch N = {n:5d} in-process:   {rate:7.0f} drone-s/s wall, "
                  f"{idle:7.0f} idle estimate  ({wall:.2f} s wall)")


if __name__ == "__main__":
    main()
