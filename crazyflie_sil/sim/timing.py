"""The mapping between plant ticks and the firmware's 1 kHz tick counter.

The plant and the message graph step at 500 Hz (2 ms, design.md §4). The firmware's
stabilizer loop runs at 1 kHz with a tick counter starting at 1 (firmware.md §1), so plant
tick ``k`` (time ``k·dt``) runs firmware ticks ``2k+1`` (power distribution only) and
``2k+2`` (attitude and rate, and on every 10th firmware tick position and velocity). Both the
fast path and the nodes use these functions, so they agree on which ticks carry a setpoint.
"""

from __future__ import annotations

PLANT_DT = 0.002
FIRMWARE_TICKS_PER_PLANT_TICK = 2
POSITION_DIVIDER = 10  # firmware ticks per position/velocity update (100 Hz)


def firmware_ticks(k: int) -> tuple[int, int]:
    """The firmware ticks run for plant tick ``k``."""
    return 2 * k + 1, 2 * k + 2


def is_position_tick(k: int) -> bool:
    """True when plant tick ``k`` runs the 100 Hz position/velocity stage (k = 4, 9, 14, …)."""
    return (2 * k + 2) % POSITION_DIVIDER == 0


def stamp_ns(k: int, dt: float = PLANT_DT) -> int:
    """Simulated time of plant tick ``k`` in integer nanoseconds (exact, no float drift)."""
    return k * round(dt * 1e9)
