"""Emulation of the Crazyflie firmware's cascaded PID controller (firmware.md), pure Python.

One module per firmware stage, named after the firmware files they emulate:

* :mod:`.pid` — the generic PID (``pid.c``), both behaviours (firmware.md §2);
* :mod:`.lpf2p` — the 2nd-order Butterworth low-pass (``filter.c``, §3);
* :mod:`.position_controller` — position + velocity PIDs (``position_controller_pid.c``, §5);
* :mod:`.attitude_controller` — attitude + rate PIDs (``attitude_pid_controller.c``, §7);
* :mod:`.power_distribution` — X mixing and motor saturation (§8);
* :mod:`.controller` — :class:`FirmwareController`, the tick-gated ``controllerPid`` (§1, §6)
  with the sensor driver's 80 Hz gyro low-pass in front;
* :mod:`.params` — the parameter tree and its defaults per variant (§4);
* :mod:`.cfloat` — C ``float`` arithmetic: float32 values, ``constrain``, ``sinf``/``cosf``/
  ``tanf``, the float → integer conversions;
* :mod:`.setpoint` — ``setpoint_t`` with its per-axis modes (commander.md §2), which the
  controller handles mode by mode;
* :mod:`.commander` — ``commander.c``: setpoint priorities, notify-stop, the watchdog (and
  2026.08's supervisor watchdog);
* :mod:`.generic_setpoints` — the streaming packets (``crtp_commander_generic.c``,
  ``crtp_commander_rpyt.c``) as cflib sends them;
* :mod:`.high_level_commander`, :mod:`.planner`, :mod:`.pptraj` — takeoff, land, go_to and
  uploaded polynomial trajectories (``crtp_commander_high_level.c``, ``planner.c``,
  ``pptraj.c``).

Two firmware tags are emulated, :data:`VARIANTS`: ``"2021.06"`` (the seed-era firmware) and
``"2026.08"`` (current). Units are the firmware's own (firmware.md §9): m, m/s, degrees with
the legacy pitch sign (+ = nose up), deg/s, PWM counts. No ROS and no numpy here.

Arithmetic is the firmware's: IEEE float32, each operation rounded, in the C's order of
evaluation, with float32 constants and C's casts (:mod:`.cfloat`). Replayed through the
real firmware's recorded inputs, every motor PWM of every tick equals the firmware's
(``spec/vectors``, ``libm='f64round'``: ``sinf``/``cosf``/``tanf`` are the double results
rounded to float32, which is where libm implementations differ in the last bit).
"""

from .controller import FirmwareController
from .params import VARIANTS, default_params, validate_params

__all__ = ["FirmwareController", "VARIANTS", "default_params", "validate_params"]
