"""Record ``firmware_controller_reference.npz``: FirmwareController outputs on fixed inputs.

The fixture pins the emulated firmware's numbers: ``test/test_firmware_controller.py`` replays
the stored inputs and requires every output to equal the stored one bit for bit. It was
recorded from the float32 controller (issue 13, which changed every bit on purpose), so it
proves that a rewrite keeps the same float32 operations. Re-record only when the emulated
behaviour changes on purpose:

    PYTHONPATH=. python test/data/record_firmware_reference.py
"""

from __future__ import annotations

import hashlib
import math
import random
from pathlib import Path

import numpy as np

from crazyflie_sil.firmware import FirmwareController

OUT = Path(__file__).with_name("firmware_controller_reference.npz")

GAINS = {"posCtlPid.xKp": 3.3, "posCtlPid.xKi": 0.1, "posCtlPid.xKd": 0.1,
         "posCtlPid.zKd": 0.1, "velCtlPid.vyKd": 0.2, "pid_attitude.roll_kd": 0.1,
         "pid_rate.yaw_kd": 0.5, "powerDist.idleThrust": 3000}
GAINS_2026 = {"posCtlPid.yKff": 0.2, "velCtlPid.vzKff": 0.1, "pid_attitude.yaw_kff": 0.05,
              "pid_rate.pitch_kff": 0.5, "posCtlPid.rLimit": 15.0}


def inputs_digest(inputs: np.ndarray) -> str:
    """SHA-256 of the inputs' bytes: the fixture stores this, not the inputs themselves."""
    return hashlib.sha256(np.ascontiguousarray(inputs, dtype="<f8").tobytes()).hexdigest()


def random_inputs(n: int, seed: int, nonfinite: bool = False) -> np.ndarray:
    """(n, 16) per plant tick: setpoint (4, NaN row = no setpoint), position, velocity,
    attitude (deg), gyro (deg/s). Smooth-ish, with gaps without setpoint, the yaw crossing
    ±180°, saturating rates; with ``nonfinite`` also NaN/inf samples late in the flight."""
    rng = random.Random(seed)
    rows = []
    yaw = 170.0
    for k in range(n):
        yaw += rng.uniform(-1.0, 2.0)
        if yaw > 180.0:
            yaw -= 360.0
        gap = 300 <= k < 340 or 901 <= k < 904 or k == 777
        sp = ((math.nan,) * 4 if gap else
              (0.5 * math.sin(k / 300), -0.3, 1.0 + 0.2 * math.cos(k / 200),
               rng.choice([175.0, -175.0, 0.0]) if k % 400 == 0 else 179.0))
        pos = [rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0, 2)]
        vel = [rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)]
        att = [rng.uniform(-20, 20), rng.uniform(-20, 20), yaw]
        gyro = [rng.uniform(-300, 300), rng.uniform(-300, 300), rng.uniform(-100, 100)]
        if nonfinite:
            if k == 450:
                gyro[0] = math.nan
            elif k == 451:
                gyro[1] = math.inf
            elif k == 500:
                vel[2] = -1e6  # thrust far beyond the motors' range
            elif k >= 580:
                att[0] = math.nan
        rows.append((*sp, *pos, *vel, *att, *gyro))
    return np.array(rows, dtype=np.float64)


SCENARIOS = [  # name, variant, gyro_lpf_hz, params, input seed, plant ticks, non-finite
    # (the inputs come from random.Random, whose uniform() and choice() are stable across
    # CPython versions; their digest is stored to catch a change anyway)
    ("gains_2021_lpf80", "2021.06", 80.0, GAINS, 11, 1000, False),
    ("gains_2021_lpf0", "2021.06", 0.0, GAINS, 11, 400, False),
    ("gains_2026_lpf80", "2026.08", 80.0, {**GAINS, **GAINS_2026}, 11, 1000, False),
    ("gains_2026_lpf0", "2026.08", 0.0, {**GAINS, **GAINS_2026}, 11, 400, False),
    ("default_2021", "2021.06", 80.0, {}, 4, 620, True),
    ("default_2026", "2026.08", 80.0, {}, 4, 620, True),
]

FLOAT_OUTPUTS = ("thrust", "attitude_setpoint", "rate_setpoint", "velocity_setpoint",
                 "gyro_filtered")
INT_OUTPUTS = ("motors", "control")


def replay(variant: str, lpf: float, params: dict[str, float],
           inputs: np.ndarray) -> dict[str, np.ndarray]:
    """Two firmware ticks per input row (2k+1, 2k+2); every output after every tick."""
    fc = FirmwareController(variant, params, lpf)
    out: dict[str, list] = {k: [] for k in FLOAT_OUTPUTS + INT_OUTPUTS}
    for k, row in enumerate(inputs.tolist()):
        sp = None if row[0] != row[0] else tuple(row[0:4])
        pos, vel, att, gyro = tuple(row[4:7]), tuple(row[7:10]), tuple(row[10:13]), \
            tuple(row[13:16])
        for tick in (2 * k + 1, 2 * k + 2):
            motors = fc.step(tick, sp, pos, vel, att, gyro)
            assert motors == fc.motors
            for name in FLOAT_OUTPUTS + INT_OUTPUTS:
                value = getattr(fc, name)
                out[name].append(value if isinstance(value, tuple) else (value,))
    return {k: np.array(v, dtype=np.int64 if k in INT_OUTPUTS else np.float64)
            for k, v in out.items()}


def main() -> None:
    arrays: dict[str, np.ndarray] = {}
    for name, variant, lpf, params, seed, n, nonfinite in SCENARIOS:
        inputs = random_inputs(n, seed, nonfinite)
        arrays[f"{name}/inputs_sha256"] = np.array(inputs_digest(inputs))
        for key, value in replay(variant, lpf, params, inputs).items():
            arrays[f"{name}/{key}"] = value
    np.savez_compressed(OUT, **arrays)
    print(f"wrote {OUT} ({OUT.stat().st_size} bytes)")


if __name__ == "__main__":
    main()
