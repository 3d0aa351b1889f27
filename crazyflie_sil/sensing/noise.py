"""Sensor noise and the estimator stand-in (report §III.D.3, Table 3).

The report replaces the Crazyflie's sensors and Kalman filter by ground truth plus
zero-mean Gaussian noise on all 12 states. Here the noise is drawn from a seeded
``numpy.random.Generator`` in blocks (one numpy call per block, not per tick, so the per-tick
cost is a list lookup) and handed out row by row, so a run is reproducible from its seed, and
the fast path and the sensors node consume the identical sequence.

Options beyond the report (design.md §3): the rate noise is added to the *raw* gyro, before
the firmware's 80 Hz gyro low-pass (which lives in the controller, as on the drone), and the
noise may be time-correlated (first-order Gauss–Markov with ``correlation_time``); white
noise drawn fresh every tick stays the ``lab4`` default because the report uses it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from crazyflie_sil.errors import ConfigError

_BLOCK = 2048


@dataclass(frozen=True)
class NoiseParams:
    position_std: float = 0.005      # m, report Table 3
    velocity_std: float = 0.02       # m/s
    attitude_std_deg: float = 0.2    # deg
    rate_std_deg_s: float = 3.0      # deg/s
    correlation_time: float = 0.0    # s; 0 = white

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise ConfigError(f"sensing.{name}", f"must be a finite number >= 0, got {value!r}")

    def sigmas(self) -> np.ndarray:
        """Standard deviations of the 12 states in SI units (m, m/s, rad, rad/s)."""
        a = math.radians(self.attitude_std_deg)
        r = math.radians(self.rate_std_deg_s)
        p, v = self.position_std, self.velocity_std
        return np.array([p, p, p, v, v, v, a, a, a, r, r, r])


class SensorNoise:
    """A reproducible stream of 12-state noise rows: (pos3, vel3, roll/pitch/yaw, p/q/r)."""

    __slots__ = ("params", "seed", "dt", "_rng", "_rows", "_i", "_sigma", "_a", "_state")

    def __init__(self, params: NoiseParams, seed: int, dt: float) -> None:
        self.params = params
        self.seed = int(seed)
        self.dt = dt
        self._sigma = params.sigmas()
        tau = params.correlation_time
        self._a = math.exp(-dt / tau) if tau > 0 else 0.0
        self.reset()

    def reset(self) -> None:
        self._rng = np.random.Generator(np.random.PCG64(self.seed))
        self._state = np.zeros(12)
        self._rows: list[list[float]] = []
        self._i = 0

    def _refill(self) -> None:
        white = self._rng.standard_normal((_BLOCK, 12))
        if self._a == 0.0:
            block = white * self._sigma
        else:
            # Gauss–Markov: n_k = a n_{k-1} + sqrt(1 - a²) σ w_k (stationary std σ).
            a, gain = self.gauss_markov
            block = np.empty_like(white)
            state = self._state
            for k in range(_BLOCK):
                state = a * state + gain * self._sigma * white[k]
                block[k] = state
            self._state = state
        self._rows = block.tolist()
        self._i = 0

    @property
    def sigma(self) -> np.ndarray:
        """The 12 standard deviations (a copy), SI units, in noise-row order."""
        return self._sigma.copy()

    @property
    def gauss_markov(self) -> tuple[float, float]:
        """(a, sqrt(1 − a²)) of n_k = a·n_{k−1} + sqrt(1 − a²)·σ·w_k; a = 0 for white noise."""
        return self._a, math.sqrt(1.0 - self._a * self._a)

    def sample(self) -> list[float]:
        """The next tick's 12 noise values."""
        if self._i >= len(self._rows):
            self._refill()
        row = self._rows[self._i]
        self._i += 1
        return row
