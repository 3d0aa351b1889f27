"""Benchmark of :class:`crazyflie_sil.firmware.FirmwareController` (not a test).

Prints the median µs per *tick pair* (one odd + one even 1 kHz firmware tick, i.e. one 2 ms
plant tick; one pair in five contains the 100 Hz position tick), which is what the simulator
pays per plant tick. The inputs are realistic: a closed loop of the controller with a crude
rigid-body plant (firmware.md §11 signs, small noise) is recorded first, then replayed into a
fresh controller with only the ``step`` calls inside the timed region (replay reproduces the
closed loop exactly, since the controller is deterministic).

    python bench/bench_firmware.py [--pairs 5000] [--repeats 7]
"""

from __future__ import annotations

import argparse
import math
import random
import statistics
import time

from crazyflie_sil.firmware import FirmwareController

_DEG = 180.0 / math.pi


def record_inputs(variant: str, pairs: int, seed: int = 1) -> list[tuple]:
    """Fly a crude plant with the controller; return per pair (setpoint, pos, vel, att, gyro)."""
    rng = random.Random(seed)
    fc = FirmwareController(variant=variant)
    mass, g, dt = 0.0286, 9.81, 0.002
    k_f = mass * g / (4 * 41600.0)          # N per PWM count: hover ≈ 41 600 (design.md §3)
    arm, kappa = 0.0325, 0.006               # firmware.md §11
    ixx, iyy, izz = 1.657e-5, 1.666e-5, 2.926e-5
    x = y = 0.0
    z = 1.0
    vx = vy = vz = 0.0
    phi = theta = psi = 0.0
    p = q = r = 0.0
    setpoint = (0.3, -0.2, 1.2, 20.0)
    out = []
    for k in range(pairs):
        att = (phi * _DEG + rng.gauss(0, 0.2), -theta * _DEG + rng.gauss(0, 0.2),
               psi * _DEG + rng.gauss(0, 0.2))
        pos = (x + rng.gauss(0, 0.005), y + rng.gauss(0, 0.005), z + rng.gauss(0, 0.005))
        vel = (vx + rng.gauss(0, 0.02), vy + rng.gauss(0, 0.02), vz + rng.gauss(0, 0.02))
        gyro = (p * _DEG + rng.gauss(0, 3), q * _DEG + rng.gauss(0, 3),
                r * _DEG + rng.gauss(0, 3))
        out.append((setpoint, pos, vel, att, gyro))
        fc.step(2 * k + 1, setpoint=setpoint, position=pos, velocity=vel, attitude_deg=att,
                gyro_deg_s=gyro)
        m1, m2, m3, m4 = fc.step(2 * k + 2, setpoint=setpoint, position=pos, velocity=vel,
                                 attitude_deg=att, gyro_deg_s=gyro)
        f1, f2, f3, f4 = m1 * k_f, m2 * k_f, m3 * k_f, m4 * k_f
        ft = f1 + f2 + f3 + f4
        tx = arm * (-f1 - f2 + f3 + f4)
        ty = arm * (-f1 + f2 + f3 - f4)
        tz = kappa * (-f1 + f2 - f3 + f4)
        cph, sph = math.cos(phi), math.sin(phi)
        cth, sth = math.cos(theta), math.sin(theta)
        cps, sps = math.cos(psi), math.sin(psi)
        ax = ft / mass * (cps * sth * cph + sps * sph)
        ay = ft / mass * (sps * sth * cph - cps * sph)
        az = ft / mass * (cth * cph) - g
        x, y, z = x + vx * dt, y + vy * dt, z + vz * dt
        vx, vy, vz = vx + ax * dt, vy + ay * dt, vz + az * dt
        phi, theta, psi = phi + p * dt, theta + q * dt, psi + r * dt   # small-angle rates
        p, q, r = p + tx / ixx * dt, q + ty / iyy * dt, r + tz / izz * dt
    return out


def bench(variant: str, inputs: list[tuple], repeats: int, gyro_lpf_hz: float) -> list[float]:
    """µs per tick pair for each block of 5 pairs (one 100 Hz period), all repeats pooled."""
    per_pair: list[float] = []
    clock = time.perf_counter_ns
    for _ in range(repeats):
        fc = FirmwareController(variant=variant, gyro_lpf_hz=gyro_lpf_hz)
        step = fc.step
        tick = 1
        for b in range(0, len(inputs) - 4, 5):
            block = inputs[b:b + 5]
            t0 = clock()
            for sp, pos, vel, att, gyro in block:
                step(tick, sp, pos, vel, att, gyro)
                step(tick + 1, sp, pos, vel, att, gyro)
                tick += 2
            per_pair.append((clock() - t0) / 5000.0)
    return per_pair


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=5000, help="tick pairs per repeat")
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args()
    for variant in ("2021.06", "2026.08"):
        inputs = record_inputs(variant, args.pairs)
        for lpf in (80.0, 0.0):
            t = bench(variant, inputs, args.repeats, lpf)
            print(f"{variant}  gyro_lpf_hz={lpf:4.0f}  median {statistics.median(t):6.2f} µs "
                  f"per tick pair  (mean {statistics.fmean(t):6.2f}, "
                  f"p90 {sorted(t)[int(0.9 * len(t))]:6.2f}; {len(t)} blocks of 5 pairs)")
    last = inputs[-1]
    print(f"closed-loop end state (2026.08): position {tuple(round(v, 3) for v in last[1])} "
          "(setpoint (0.3, -0.2, 1.2))")


if __name__ == "__main__":
    main()
