"""Fast-path speed: real-time factor of plan A and cost per 2 ms tick (median of runs).

    python bench/bench_fast_path.py [--runs 5] [--plan A] [--profile lab4] [--firmware 2021.06]
                                    [--engines compiled reference]

Prints, per engine (``fly --fast``'s compiled kernel, ``--engine reference``'s loop over the
reference core), the median real-time factor (simulated seconds per wall second, in-loop:
the flight's loop with its recording, not the process start or the kernel's load) and µs per
tick, with the bag recorded and without, plus the reference pieces' cost per tick measured
in isolation. The engines' runs are interleaved, so a drifting machine affects them alike.
Not a test: numbers depend on the machine (this one: 2 cores, ±40 % within minutes).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from crazyflie_sil.config import load_config  # noqa: E402
from crazyflie_sil.flight.plan import load_plan  # noqa: E402
from crazyflie_sil.sim.fast import run_fast  # noqa: E402


def _components(cfg, n: int = 20000) -> dict[str, float]:
    """µs per tick of each core piece alone, on hover-like inputs."""
    from crazyflie_sil.model import Plant
    from crazyflie_sil.sensing.estimator import Sensors, truth_fields
    from crazyflie_sil.sim.onboard import OnboardController

    plant = Plant(cfg.vehicle)
    plant.reset(position=(0.0, 0.0, 0.5))
    sensors = Sensors(cfg.sensing, 0, cfg.vehicle.dt)
    onboard = OnboardController(cfg.firmware_variant, cfg.firmware_params, cfg.gyro_lpf_hz,
                                cfg.vehicle.dt)
    pwm = (41600, 41600, 41600, 41600)
    out = {}
    t0 = time.perf_counter()
    for _ in range(n):
        plant.step(pwm)
    out["plant.step"] = (time.perf_counter() - t0) / n * 1e6
    args = (plant.position, plant.velocity, plant.quaternion, plant.omega)
    truth = truth_fields(*args)
    odom = (truth.position, truth.orientation, truth.linear, truth.angular)
    t0 = time.perf_counter()
    for _ in range(n):
        est = sensors.measure(*odom)
    out["sensors.measure"] = (time.perf_counter() - t0) / n * 1e6
    sp = (0.0, 0.0, 0.5, 0.0)
    t0 = time.perf_counter()
    for k in range(n):
        onboard.step(k, est, sp)
    out["controller (1 plant tick)"] = (time.perf_counter() - t0) / n * 1e6
    t0 = time.perf_counter()
    for _ in range(n):
        truth_fields(*args)
    out["truth_fields"] = (time.perf_counter() - t0) / n * 1e6
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--plan", default="A")
    ap.add_argument("--profile", default="lab4")
    ap.add_argument("--firmware", default=None)
    ap.add_argument("--engines", nargs="+", default=["compiled", "reference"],
                    choices=["compiled", "reference"])
    args = ap.parse_args()
    plan = load_plan(args.plan)
    cfg = load_config(args.profile, args.firmware, 0, None, plan.gains)
    print(f"plan {plan.name}, profile {cfg.profile}, firmware {cfg.firmware_variant}, "
          f"integrator {cfg.vehicle.integrator}")
    run_fast(cfg, plan, None, record=False, engine=args.engines[0])  # kernel loaded
    for record in (True, False):
        rtf: dict[str, list[float]] = {e: [] for e in args.engines}
        per_tick: dict[str, list[float]] = {e: [] for e in args.engines}
        what = "recorded" if record else "no bag  "
        for i in range(args.runs):
            for engine in args.engines:
                with tempfile.TemporaryDirectory() as tmp:
                    r = run_fast(cfg, plan, Path(tmp) / "bag" if record else None,
                                 record=record, engine=engine)
                rtf[engine].append(r.real_time_factor)
                per_tick[engine].append(r.wall_time / r.ticks * 1e6)
                if i == 0:
                    print(f"  {what} {engine:9s}: {r.status}, flight time {r.flight_time} s, "
                          f"{r.ticks} ticks")
        for engine in args.engines:
            print(f"  {what} {engine:9s}: median real-time factor "
                  f"{statistics.median(rtf[engine]):8.1f}x  "
                  f"({statistics.median(per_tick[engine]):7.2f} us/tick; "
                  f"runs {', '.join(f'{x:.0f}' for x in rtf[engine])})")
    print("  per-component cost per tick (us):")
    for name, us in _components(cfg).items():
        print(f"    {name:28s} {us:6.2f}")


if __name__ == "__main__":
    main()
