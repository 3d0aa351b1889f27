"""Fast-path speed: real-time factor of plan A and cost per 2 ms tick (median of runs).

    python bench/bench_fast_path.py [--runs 5] [--plan A] [--profile lab4] [--firmware 2021.06]

Prints the median real-time factor (simulated seconds per wall second) and µs per tick, with
the bag recorded and without, plus the per-component cost per tick measured in isolation.
Not a test: numbers depend on the machine (this one: 2 cores).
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
    onboard = OnboardController(cfg.firmware_variant, cfg.firmware_params, cfg.gyro_lpf_hz)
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
    out["controller (2 fw ticks)"] = (time.perf_counter() - t0) / n * 1e6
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
    args = ap.parse_args()
    plan = load_plan(args.plan)
    cfg = load_config(args.profile, args.firmware, 0, None, plan.gains)
    print(f"plan {plan.name}, profile {cfg.profile}, firmware {cfg.firmware_variant}, "
          f"integrator {cfg.vehicle.integrator}")
    for record in (True, False):
        rtf, per_tick = [], []
        for i in range(args.runs):
            with tempfile.TemporaryDirectory() as tmp:
                r = run_fast(cfg, plan, Path(tmp) / "bag" if record else None, record=record)
            rtf.append(r.real_time_factor)
            per_tick.append(r.wall_time / r.ticks * 1e6)
            if i == 0:
                print(f"  {'recorded' if record else 'no bag  '}: {r.status}, flight time "
                      f"{r.flight_time} s, {r.ticks} ticks")
        print(f"  {'recorded' if record else 'no bag  '}: median real-time factor "
              f"{statistics.median(rtf):7.1f}x  ({statistics.median(per_tick):6.1f} us/tick; "
              f"runs {', '.join(f'{x:.0f}' for x in rtf)})")
    print("  per-component cost per tick (us):")
    for name, us in _components(cfg).items():
        print(f"    {name:28s} {us:6.2f}")


if __name__ == "__main__":
    main()
