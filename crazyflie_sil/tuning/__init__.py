"""Tuning in simulation: gain sweeps and flight-time optimisation on the batch fast path.

The report's Lab 3 tuned the position PID gains on the real drone to minimise flight time;
here the same search runs on simulated flights, thousands at a time
(:mod:`crazyflie_sil.batch`). Two ``crazyflie-sil`` subcommands, registered by the CLI:

* ``sweep`` (:func:`add_sweep_parser`) — a grid or random sample of gains → CSV, figure,
  the best few recorded as bags;
* ``tune`` (:func:`add_tune_parser`) — differential evolution (one batch per generation),
  robust over noise seeds → best gains as cflib calls, the winning flight as a bag.
"""

from .sweep import add_sweep_parser
from .tune import add_tune_parser

__all__ = ["add_sweep_parser", "add_tune_parser"]
