"""Benchmark: median µs per ``Plant.step`` for the Euler and RK4 integrators.

Why: the whole simulator must run ≥100× real time in pure Python (~20 µs per 2 ms tick for
everything), which leaves the plant roughly 6 µs (Euler) / 15 µs (RK4). Run:

    python bench/bench_model.py [--steps 2000] [--repeats 31]

Each sample times ``--steps`` consecutive steps of a vehicle flying (so the integrator runs,
not the ground fast path) with a slowly varying PWM (so the motor ramp and mixing do real
work), reports the median over ``--repeats`` samples, and also the resting-on-ground case.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

from crazyflie_sil.model import Plant, VehicleParams, hover_pwm


def _pwm_sequence(base: float, n: int) -> list[tuple[int, int, int, int]]:
    """Small differential commands around hover: the vehicle wobbles but stays airborne."""
    out = []
    for k in range(n):
        d = 200 if (k // 25) % 2 else -200
        b = int(base)
        out.append((b + d, b - d, b + d, b - d))
    return out


def bench(integrator: str, lag: bool, steps: int, repeats: int, on_ground: bool) -> float:
    """Median µs per step."""
    params = dataclasses.replace(
        VehicleParams(), integrator=integrator, motor_lag_tau=0.02 if lag else 0.0,
        bbox_z=1e6, bbox_xy=1e6,
    )
    plant = Plant(params)
    hover = hover_pwm(params)
    seq = [(0, 0, 0, 0)] * steps if on_ground else _pwm_sequence(hover, steps)
    samples = []
    for _ in range(repeats):
        if on_ground:
            plant.reset()
        else:
            plant.reset(position=(0.0, 0.0, 5.0), pwm=(hover,) * 4)
        step = plant.step
        t0 = time.perf_counter_ns()
        for pwm in seq:
            step(pwm)
        t1 = time.perf_counter_ns()
        assert plant.crashed is None, plant.crashed
        samples.append((t1 - t0) / steps / 1000.0)
    return statistics.median(samples)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=31)
    args = ap.parse_args()
    print(f"{'case':<34} {'µs/step':>8}")
    for integrator in ("euler", "rk4"):
        for lag in (False, True):
            us = bench(integrator, lag, args.steps, args.repeats, on_ground=False)
            label = f"{integrator}, flying, {'lag+ramp' if lag else 'ramp'}"
            print(f"{label:<34} {us:8.2f}")
    us = bench("euler", False, args.steps, args.repeats, on_ground=True)
    print(f"{'resting on ground (any integrator)':<34} {us:8.2f}")


if __name__ == "__main__":
    main()
