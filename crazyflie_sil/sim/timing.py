"""The rates of a run in one place: plant ticks and the firmware's 1 kHz tick counter.

The plant and the message graph step at the report's 2 ms (500 Hz, design.md §4) or at 1 ms
(1 kHz). The firmware's stabilizer loop runs at 1 kHz with a tick counter starting at 1
(firmware.md §1), so plant tick ``k`` (time ``k·dt``) runs ``n = dt / 1 ms`` firmware ticks,
``n·k + 1 … n·k + n``: at 2 ms ticks ``2k+1`` (power distribution only) and ``2k+2``
(attitude and rate), at 1 ms tick ``k+1``. The 100 Hz position/velocity stage runs on the
firmware ticks divisible by 10; the plant tick that holds one is a *position tick*, where
the commander publishes a setpoint (k = 4, 9, 14, … at 2 ms; 9, 19, 29, … at 1 ms). Noise is
drawn once per plant tick. Every path (reference loop, kernel, nodes) asks this module, so
they agree on which ticks carry a setpoint; any other ``vehicle.dt`` is refused here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from crazyflie_sil.errors import ConfigError
from crazyflie_sil.firmware.controller import ATTITUDE_DIVIDER, POSITION_DIVIDER, RATE_MAIN_LOOP

__all__ = ["ATTITUDE_DIVIDER", "PLANT_DT", "PLANT_DTS", "POSITION_DIVIDER", "Timing",
           "timing"]

PLANT_DTS = {dt: round(dt * RATE_MAIN_LOOP) for dt in (0.002, 0.001)}
"""The plant steps the simulator supports (s) → firmware ticks per plant tick (2, 1); the
firmware's rates and dividers are its own (``firmware/controller.py``)."""
PLANT_DT = 0.002
"""The report's plant tick (the default)."""


@dataclass(frozen=True)
class Timing:
    """The tick mapping of one plant step ``dt`` (one of :data:`PLANT_DTS`)."""

    dt: float = PLANT_DT
    firmware_per_plant: int = field(init=False, compare=False)
    """Firmware ticks per plant tick (2 at 2 ms, 1 at 1 ms)."""

    def __post_init__(self) -> None:
        if self.dt not in PLANT_DTS:
            raise ConfigError("vehicle.dt", f"must be 0.002 (the report's 2 ms) or 0.001 s, "
                              f"got {self.dt!r}")
        object.__setattr__(self, "firmware_per_plant", PLANT_DTS[self.dt])  # frozen

    @property
    def dt_ns(self) -> int:
        return round(self.dt * 1e9)

    def firmware_ticks(self, k: int) -> range:
        """The firmware ticks run for plant tick ``k``, in order."""
        n = self.firmware_per_plant
        return range(n * k + 1, n * k + n + 1)

    def is_position_tick(self, k: int) -> bool:
        """True when plant tick ``k`` runs the 100 Hz position/velocity stage (its last
        firmware tick is divisible by 10; the divider is a multiple of every ``n``)."""
        n = self.firmware_per_plant
        return (n * k + n) % POSITION_DIVIDER == 0

    @property
    def position_period(self) -> int:
        """Plant ticks between two position ticks (5 at 2 ms, 10 at 1 ms)."""
        return POSITION_DIVIDER // self.firmware_per_plant

    @property
    def first_position_tick(self) -> int:
        """The first position tick: the plant tick of the commander's first setpoint."""
        return self.position_period - 1

    def stamp_ns(self, k: int) -> int:
        """Simulated time of plant tick ``k`` in integer nanoseconds (exact, no float drift)."""
        return k * self.dt_ns


def timing(dt: float) -> Timing:
    """The :class:`Timing` of plant step ``dt``; ConfigError naming ``vehicle.dt`` otherwise."""
    return Timing(float(dt))
