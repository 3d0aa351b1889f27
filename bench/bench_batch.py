"""Batch fast-path throughput: simulated drone-seconds per wall second for N flights.

    python bench/bench_batch.py [--n 1 64 1024] [--plan A] [--profile lab4] [--firmware V]
                                [--runs 3] [--engines compiled reference]
                                [--variants] [--no-compile-time]

Every flight flies the plan with its own gains (the plan's Table 5 gains jittered by
±10 %) and its own noise seed, as a sweep would. Throughput = Σ simulated flight time /
wall time of the whole ``run_batch`` call, median of ``--runs`` runs (the compiled kernel
is loaded before the first measured run, as the tuner reuses it; the kernel's compile time
is measured separately, see below). Engines:

* ``compiled`` — the numba kernel, one thread per core (``run_batch``'s default);
* ``reference`` — the reference core flight by flight (only for N ≤ ``--reference-max``).

The baseline measured alongside is ``run_fast(engine="reference")``, one drone on the
reference core. ``--variants`` adds the compiled engine's alternatives at the largest N:
normals drawn by numpy instead of the kernel (``noise="numpy"``) and numba's ``prange``
instead of threads. The compile time is measured in fresh
interpreters with a throw-away ``NUMBA_CACHE_DIR``: cold (compile) and again (load from
the cache). On a shared machine the wall time depends on what else runs (this one: 2
cores, timings drift ±40 %), so compare the engines within one run of this script, by
their ratios. Not a test.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from crazyflie_sil.batch import run_batch  # noqa: E402
from crazyflie_sil.config import load_config  # noqa: E402
from crazyflie_sil.flight.plan import load_plan  # noqa: E402
from crazyflie_sil.sim.fast import run_fast  # noqa: E402

TARGET_1024 = 10_000
"""Drone-seconds per wall second at N = 1024 the tuning issue asks of a 2-core machine."""
_COMPILE_PROBE = ("import time; t = time.perf_counter(); "
                  "from crazyflie_sil.batch.compiled import warm_up; w = warm_up(); "
                  "print(time.perf_counter() - t, w)")


def _flights(plan: Any, n: int) -> tuple[list[dict[str, float]], list[int]]:
    rng = np.random.Generator(np.random.PCG64(1))
    params = [{k: float(v * rng.uniform(0.9, 1.1)) for k, v in plan.gains.items()}
              for _ in range(n)]
    return params, list(range(n))


def _median_rate(fly: Callable[[], list[dict[str, Any]]], runs: int
                 ) -> tuple[float, dict[str, int], list[dict[str, Any]]]:
    rates = []
    res: list[dict[str, Any]] = []
    for _ in range(runs):
        t0 = time.perf_counter()
        res = fly()
        wall = time.perf_counter() - t0
        rates.append(sum(r["sim_time"] for r in res) / wall)
    stats = {s: sum(1 for r in res if r["status"] == s) for s in
             ("complete", "crashed", "timeout")}
    return statistics.median(rates), stats, res


def _compile_times() -> tuple[float, float]:
    """(cold, cached) seconds to import the engine and load every kernel entry point, in
    fresh interpreters sharing a throw-away numba cache."""
    out = []
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache,
                   PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
        for _ in range(2):
            p = subprocess.run([sys.executable, "-c", _COMPILE_PROBE], env=env,
                               capture_output=True, text=True, check=True)
            out.append(float(p.stdout.split()[0]))
    return out[0], out[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[1, 64, 1024])
    ap.add_argument("--plan", default="A")
    ap.add_argument("--profile", default="lab4")
    ap.add_argument("--firmware", default=None)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--engines", nargs="+", default=["compiled", "reference"],
                    choices=["compiled", "reference"])
    ap.add_argument("--reference-max", type=int, default=8,
                    help="largest N the reference engine is measured at (default 8)")
    ap.add_argument("--variants", action="store_true",
                    help="also the compiled engine's alternatives at the largest N")
    ap.add_argument("--no-compile-time", action="store_true")
    args = ap.parse_args()
    plan = load_plan(args.plan)
    cfg = load_config(args.profile, args.firmware, 0, None, plan.gains)
    cpus = os.cpu_count()
    print(f"plan {plan.name}, profile {cfg.profile}, firmware {cfg.firmware_variant}, "
          f"integrator {cfg.vehicle.integrator}; {cpus} CPUs; medians of {args.runs} runs")
    if "compiled" in args.engines:
        if not args.no_compile_time:
            cold, cached = _compile_times()
            print(f"  compiled kernel, first call in a process: {cold:.1f} s cold "
                  f"(compile), {cached:.2f} s from numba's cache")
        from crazyflie_sil.batch.compiled import default_noise, warm_up

        warm_up()  # this process: loaded before anything is measured
        print(f"  compiled engine noise source here: {default_noise()!r}")
    one = load_config(args.profile, args.firmware, 0, None, plan.gains)

    def fast_rate() -> float:
        """run_fast's drone-s/s, median of --runs: the machine's speed of the moment."""
        rs = []
        for _ in range(args.runs):
            t0 = time.perf_counter()
            r = run_fast(one, plan, None, record=False, engine="reference")
            rs.append(r.sim_time / (time.perf_counter() - t0))
        return statistics.median(rs)

    single = fast_rate()
    print(f"  run_fast (1 drone, reference core): {single:8.0f} drone-s/s  (median of "
          f"{args.runs}; a quiet moment of this machine gives ~115)")
    rates: dict[tuple[str, int], float] = {}
    for n in args.n:
        params, seeds = _flights(plan, n)
        ref = None
        for eng in args.engines:
            if eng == "reference" and n > args.reference_max:
                continue
            workers = None
            note = "flight by flight"
            if eng == "compiled":
                from crazyflie_sil.batch.compiled import default_threads

                note = f"{default_threads(n)} thread(s)"

            def fly(eng: str = eng, workers: int | None = workers,
                    params: list[dict[str, float]] = params, seeds: list[int] = seeds
                    ) -> list[dict[str, Any]]:
                return run_batch(cfg, plan, params, seeds, workers=workers, engine=eng)

            runs = args.runs if eng != "reference" or n == 1 else 1
            rate, stats, res = _median_rate(fly, runs)
            if ref is not None and res != ref:
                raise SystemExit(f"engine {eng} gave different summaries at N = {n}")
            ref = res
            rates[(eng, n)] = rate
            print(f"  N = {n:5d}  {eng:9s} {rate:8.0f} drone-s/s  ({note}; {stats})")
        base = rates.get(("compiled", n))
        if base:
            ratios = [f"{base / rates[(e, n)]:.1f}x {e}" for e in ("reference",)
                      if (e, n) in rates]
            # the machine's speed drifts; the ratio to run_fast (measured again now) does not
            single = 0.5 * (single + fast_rate())
            ratios.append(f"{base / single:.0f}x run_fast")
            print(f"  N = {n:5d}  compiled = {', '.join(ratios)}")
    if ("compiled", 1024) in rates:  # issue 5's target for this 2-core machine
        r = rates[("compiled", 1024)]
        print(f"  target >= {TARGET_1024:,} drone-s/s at N = 1024: "
              f"{'met' if r >= TARGET_1024 else 'NOT met'} ({r:,.0f}; at the moment's "
              f"machine speed, run_fast {single:.0f} drone-s/s)")
    if args.variants and "compiled" in args.engines:
        from crazyflie_sil.batch.compiled import CompiledEngine

        n = max(args.n)
        params, seeds = _flights(plan, n)
        variants: dict[str, Callable[[], list[dict[str, Any]]]] = {
            "default": lambda: run_batch(cfg, plan, params, seeds, engine="compiled"),
            "noise='numpy'": lambda: CompiledEngine(cfg, plan, params, seeds,
                                                    noise="numpy").run(),
            "mode='prange'": lambda: CompiledEngine(cfg, plan, params, seeds,
                                                    mode="prange").run(),
        }
        # round-robin, so that a drifting machine affects all alike
        samples: dict[str, list[float]] = {name: [] for name in variants}
        for _ in range(args.runs):
            for name, fly in variants.items():
                rate, _, _ = _median_rate(fly, 1)
                samples[name].append(rate)
        base = statistics.median(samples["default"])
        for name, v in samples.items():
            rate = statistics.median(v)
            print(f"  N = {n:5d}  compiled, {name:14s} {rate:8.0f} drone-s/s "
                  f"({rate / base:.2f}x default; interleaved runs)")

if __name__ == "__main__":
    main()
