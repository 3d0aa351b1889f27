"""The drone's side of a flight: ``stabilizer.c``'s 1 kHz loop after the estimator — the setpoint
path (high-level commander, ``commander.c``, the supervisor), ``controllerPid`` and power
distribution — and the CRTP handlers that feed it (``crtp_commander.c``,
``crtp_commander_generic.c``, ``crtp_commander_rpyt.c``, ``crtp_commander_high_level.c`` and its
trajectory memory).

Why one object: the modules it owns (:class:`~.controller.FirmwareController`,
:class:`~.commander.Commander`, :class:`~.high_level_commander.HighLevelCommander`,
:class:`~.generic_setpoints.CrtpSetpointDecoder`, 2026.08's
:class:`~.commander.SupervisorWatchdog`) were written separately; what the vehicle does with a
ground station's command depends on all of them at once and on *when* each runs. The ground
side (``crazyflie_sil/flight/sequence.py``) calls one method per command of the shared
vocabulary (``COMMANDS.md``: cflib's method names, arguments and units) between ticks, and
:meth:`Stabilizer.step` once per 1 kHz tick.

**Time.** Everything derives from the tick number ``N`` the caller passes to :meth:`step`; no
clock is read anywhere:

* ``N`` is at once ``stabilizerStep`` (the rate gates: ``RATE_DO_EXECUTE(rate, N)`` is
  ``N % (1000 / rate) == 0``) and ``xTaskGetTickCount()`` (ms, ``configTICK_RATE_HZ`` 1000, the
  commander's setpoint timestamps and watchdog ages, the supervisor's flying check). On the
  vehicle the two differ by the time from boot to the first stabilizer step (the sensor
  calibration); the emulation takes them equal (a caller may start at any first tick);
* ``usecTimestamp()`` is ``N·1000`` µs, so the high-level commander's time is
  ``float t = usecTimestamp() / 1e6`` = :func:`hl_time` ``(N)`` (the double quotient rounded
  once to float32, :func:`~.high_level_commander.firmware_time`). The µs the real timer has
  advanced past the tick interrupt when the code reads it are not modelled;
* a command handled between ``step(N)`` and ``step(N + 1)`` (the CRTP tasks run between
  stabilizer ticks) arrives at tick count ``N``: the caller passes ``now_ms=N``. Streaming
  setpoints are stamped ``N``; high-level plans start at ``hl_time(N)``. Time may not go
  backwards: ``now_ms`` must be at least the last tick run, and the next tick at least the last
  ``now_ms`` (a command given ``now_ms = N + 1`` before ``step(N + 1)`` counts as arriving in
  the same millisecond). Ticks are consecutive.

**Per tick** (:meth:`Stabilizer.step`, ``stabilizerTask`` after ``stateEstimator``), 2026.08:

1. ``canFly = supervisorCanFly()`` (as of the last supervisor update);
   ``crtpCommanderBlock(!canFly)``;
2. if canFly: ``crtpCommanderHighLevelGetSetpoint(&tempSetpoint, &state, N)`` — only on
   ``N % 10 == 0``: the plan's evaluation at ``hl_time(N)``, or the null setpoint while the
   planner is IDLE — and if it wrote, ``commanderSetSetpoint(&tempSetpoint, HIGHLEVEL)``;
3. ``commanderGetSetpoint(&setpoint, &state)`` (no watchdog in 2026.08);
4. ``supervisorUpdate`` on ``N % 40 == 0`` (25 Hz: flying check on the motor outputs set at the
   previous tick, the 500/2000 ms setpoint-age checks, one state transition);
5. ``supervisorOverrideSetpoint`` (level-out in WarningLevelOut; null in ExceptFreeFall and
   Locked);
6. ``controllerPid`` on that setpoint (with the driver's gyro low-pass in front) and power
   distribution;
7. ``supervisorAreMotorsAllowedToRun()`` ? the motors : ``motorsStop()`` (0, 0, 0, 0).

2021.06: ``commanderGetSetpoint`` alone (its watchdog: > 500 ms level-out and priority
DISABLE; > 2000 ms the high-level commander, evaluated at every tick with no rate gate, if
``commander.enHighLevel`` and it is not stopped, else the null setpoint), then steps 6 and 7
without a supervisor (motors always allowed; the emergency-stop timeout is not modelled).
Steps 1–5 are :meth:`~.commander.Commander.tick`; step 2's high-level call goes through
:class:`HighLevelAdapter`. Two consequences worth knowing: on 2021.06 the boot setpoint is the
null setpoint stamped 0, so the high-level commander reaches the controller only from tick 2001
(a takeoff sent earlier flies from there, its plan already under way); and the controller's
stages run on even ticks (attitude, 500 Hz) and ticks divisible by 10 (position), so a new
setpoint's thrust reaches the motors at the next such tick, not necessarily at once.

**Commands** (one method each, named and parametrised as cflib's, plus keyword ``now_ms``):
a malformed argument — one cflib could not pack, or a value the firmware would misbehave on
(NaN, a negative duration, a wrong piece length, a 2021.06 ``relative_yaw``) — raises
``ValueError`` naming the field (and is logged as refused); what the firmware itself refuses
or ignores — a takeoff when not IDLE, anything while the supervisor blocks the high-level
commander (EBUSY), a group mask that is not ours, an undefined trajectory, an upload past the
4096-byte memory, a trajectory id past the definitions — is logged as refused with the reason
and the method returns ``False``. The event log (:meth:`Stabilizer.drain_events`) holds every
command with its time, name, whether it was accepted and a reason or note (a bad ``now_ms``
itself raises without an entry: the entry would have no time).

* Streaming setpoints are encoded as cflib 0.1.34 sends them to this firmware (its protocol
  version, :data:`~.generic_setpoints.FIRMWARE_PROTOCOL_VERSION`), decoded by the firmware's
  decoder (the shared static setpoint, the legacy thrust lock) and submitted with
  ``commanderSetSetpoint(&sp, CRTP)``; *notify setpoint stop* goes to the commander
  (2026.08 ``commanderRelaxPriority``, 2021.06 ``commanderNotifySetpointsStop``).
* High-level commands go to the high-level commander at ``hl_time(now_ms)``. cflib's
  ``yaw=None`` is ``useCurrentYaw`` (the default here is ``None``, as ``COMMANDS.md`` has it;
  cflib's own default is 0.0). On 2021.06 (protocol 4 < 8) cflib cannot send ``go_to``'s
  *linear* flag (it warns and sends the old GO_TO): a linear go_to is a smooth one there.
* ``upload_trajectory`` is cflib's trajectory-memory write of the pieces at offset 0 (x[8] y[8]
  z[8] yaw[8] duration, float32) followed by ``define_trajectory(id, 0, len(pieces))``; cflib
  does not define the trajectory when the write fails. A write past the memory is refused as a
  whole (the vehicle would store the write packets that fit before the first that does not:
  not modelled). Every upload writes at offset 0, so a later upload overwrites the pieces of
  every trajectory defined before (as on the vehicle; the event's note names them).
  Trajectory ids: 31 on 2026.08, 10 on 2021.06 (``NUM_TRAJECTORY_DEFINITIONS`` was 10 until
  firmware PR #1394, 2024).

**Telemetry** after each tick (read-only): :attr:`~Stabilizer.setpoint` (what the controller
got: every field and mode, :func:`setpoint_fields`), :attr:`~Stabilizer.override` (what the
watchdog/supervisor made of the stored setpoint), :attr:`~Stabilizer.priority` and its name,
:attr:`~Stabilizer.source` (who wrote the stored setpoint), :attr:`~Stabilizer.planner`
(:class:`~.high_level_commander.PlannerView`), :attr:`~Stabilizer.supervisor_state`,
:attr:`~Stabilizer.motors`; :attr:`~Stabilizer.view` bundles them.

Parameters: one mapping with the firmware's parameter names — the controller's (:mod:`.params`),
``hlCommander.*``, ``flightmode.*``/``cppm.*`` and 2021.06's ``commander.enHighLevel``.
That one defaults to 1 here, not to the firmware's boot value 0, because a 2021-era cflib
script sets it before using the high-level commander (cflib's examples do) and without it no
high-level command ever reaches the controller; give 0 for the firmware's default.

Not modelled: the estimator (the caller gives the state estimate), battery compensation, the
supervisor's arming, tumble and crash checks (see :mod:`.commander`), the CRTP link (no loss,
no latency: a command takes effect before the next tick), the memory-read path, compressed
trajectories, the newest ``stabilizer.c``'s "setpoint zeroed while !canFly" (after 2026.08).
"""

from __future__ import annotations

import functools
import inspect
import math
import numbers
import struct
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import NamedTuple, TypeVar

import numpy as np

from .commander import (
    COMMANDER_PRIORITY_HIGHLEVEL,
    Commander,
    SupervisorState,
    commander_priorities,
)
from .controller import GYRO_LPF_CUTOFF_FREQ, FirmwareController
from .generic_setpoints import (
    FIRMWARE_PROTOCOL_VERSION,
    CrtpSetpointDecoder,
    decode_notify_setpoint_stop,
    encode_full_state,
    encode_hover,
    encode_notify_setpoint_stop,
    encode_position,
    encode_rpyt,
    encode_stop,
    encode_velocity_world,
    encode_zdistance,
)
from .high_level_commander import (
    EBUSY,
    HL_DIVIDER,
    MAX_PIECES,
    TRAJECTORY_MEMORY_SIZE,
    HighLevelCommander,
    PlannerView,
    firmware_time,
)
from .params import check_variant
from .planner import PlannerState
from .pptraj import POLY4D_BYTES, POLY4D_FLOATS
from .setpoint import AXES, Setpoint

__all__ = ["COMMAND_NAMES", "CommandEvent", "HighLevelAdapter", "NUM_TRAJECTORY_DEFINITIONS",
           "StabilizerView", "StateEstimate", "Stabilizer", "hl_time", "setpoint_fields"]

COMMAND_NAMES: tuple[str, ...] = (
    "takeoff", "land", "go_to", "stop", "upload_trajectory", "start_trajectory",
    "set_group_mask", "send_setpoint", "send_stop_setpoint", "send_notify_setpoint_stop",
    "send_velocity_world_setpoint", "send_zdistance_setpoint", "send_hover_setpoint",
    "send_full_state_setpoint", "send_position_setpoint",
)
"""The command vocabulary (``COMMANDS.md``): one :class:`Stabilizer` method each."""

NUM_TRAJECTORY_DEFINITIONS: dict[str, int] = {"2021.06": 10, "2026.08": 31}
"""Trajectory ids per variant (``crtp_commander_high_level.h``; 10 → 31 in PR #1394, 2024)."""

_U32 = 0xFFFFFFFF
_MOTORS_OFF = (0, 0, 0, 0)
_ZERO3 = (0.0, 0.0, 0.0)
_PIECE_DURATION = 0
"""Index of the duration in a piece of the sequence plan (cflib's CSV order)."""
_T = TypeVar("_T")


def hl_time(now_ms: int) -> np.float32:
    """The high-level commander's time at tick count ``now_ms``: ``usecTimestamp() / 1e6``
    with ``usecTimestamp() = now_ms · 1000`` (module docstring)."""
    return firmware_time(now_ms * 1000)


class StateEstimate(NamedTuple):
    """The ``state_t`` fields the stabilizer passes on (firmware units: m, m/s world, deg with
    the legacy pitch sign). The commander keeps the last one for notify-setpoint-stop, the
    high-level commander reads position, velocity and ``attitude_deg[2]`` (yaw)."""

    position: tuple[float, float, float]
    velocity: tuple[float, float, float]
    attitude_deg: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class CommandEvent:
    """One command as the drone handled it: ``now_ms`` (tick count at arrival), the command
    ``name``, whether it was ``accepted``, and the reason for a refusal or a note ("" if
    none)."""

    now_ms: int
    name: str
    accepted: bool
    reason: str


@dataclass(frozen=True, slots=True)
class StabilizerView:
    """A snapshot of the stabilizer after a tick, for recording (see :class:`Stabilizer`'s
    properties of the same names)."""

    tick: int
    setpoint: Setpoint
    override: str
    priority: int
    priority_name: str
    source: str
    planner: PlannerView
    supervisor_state: SupervisorState | None
    can_fly: bool
    motors_allowed: bool
    motors: tuple[int, int, int, int]


def setpoint_fields(setpoint: Setpoint) -> dict[str, float | int | bool]:
    """Every field of ``setpoint`` flattened for a recorder: ``timestamp``, ``position.x`` …,
    ``velocity.*``, ``acceleration.*``, ``jerk.*``, ``attitude.roll/pitch/yaw``,
    ``attitude_rate.*``, ``quaternion.x/y/z/w``, ``thrust``, ``velocity_body`` and
    ``mode.<axis>`` (the ``stab_mode_t`` integer) — float32 values as Python floats."""
    out: dict[str, float | int | bool] = {"timestamp": setpoint.timestamp}
    for name, names in (("position", "xyz"), ("velocity", "xyz"), ("acceleration", "xyz"),
                        ("jerk", "xyz")):
        for axis, value in zip(names, getattr(setpoint, name), strict=True):
            out[f"{name}.{axis}"] = float(value)
    for name in ("attitude", "attitude_rate"):
        for axis, value in zip(("roll", "pitch", "yaw"), getattr(setpoint, name), strict=True):
            out[f"{name}.{axis}"] = float(value)
    for axis, value in zip("xyzw", setpoint.attitude_quaternion, strict=True):
        out[f"quaternion.{axis}"] = float(value)
    out["thrust"] = float(setpoint.thrust)
    out["velocity_body"] = bool(setpoint.velocity_body)
    for axis, mode in zip(AXES, setpoint.mode, strict=True):
        out[f"mode.{axis}"] = int(mode)
    return out


# ---- argument checks (cflib's struct.pack would refuse these, or the firmware misbehave) -----
def _number(name: str, value: object) -> float:
    """A finite number that cflib can pack as a float32."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name}: must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name}: must be finite, got {value!r}")
    try:
        struct.pack("<f", v)
    except OverflowError:
        raise ValueError(f"{name}: {value!r} is out of float32 range") from None
    return v


def _positive(name: str, value: object) -> float:
    v = _number(name, value)
    if not v > 0.0:
        raise ValueError(f"{name}: must be > 0, got {value!r}")
    return v


def _yaw(name: str, value: object) -> float | None:
    return None if value is None else _number(name, value)


def _uint(name: str, value: object, bits: int) -> int:
    top = (1 << bits) - 1
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) \
            or not 0 <= int(value) <= top:
        raise ValueError(f"{name}: must be an integer in 0…{top}, got {value!r}")
    return int(value)


def _flag(name: str, value: object) -> bool:
    if isinstance(value, bool):
        return value
    if isinstance(value, numbers.Integral) and int(value) in (0, 1):
        return bool(value)
    raise ValueError(f"{name}: must be a bool, got {value!r}")


def _vector(name: str, value: object, n: int) -> list[float]:
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence) or len(value) != n:
        raise ValueError(f"{name}: expected {n} numbers, got {value!r}")
    return [_number(name, v) for v in value]


def _state_parts(state: object) -> tuple[tuple[float, float, float],
                                         tuple[float, float, float], float]:
    """Position, velocity and yaw (deg) of a :class:`StateEstimate`; ``None`` (no tick yet) is
    the firmware's zeroed ``state_t``."""
    if state is None:
        return _ZERO3, _ZERO3, 0.0
    assert isinstance(state, StateEstimate)
    return state.position, state.velocity, state.attitude_deg[2]


def _copy_setpoint(setpoint: Setpoint) -> Setpoint:
    out = Setpoint.__new__(Setpoint)
    for slot in Setpoint.__slots__:
        setattr(out, slot, getattr(setpoint, slot))
    return out


class HighLevelAdapter:
    """The :class:`~.commander.HighLevelHook` the commander calls, onto a
    :class:`~.high_level_commander.HighLevelCommander`.

    ``get_setpoint`` is ``crtpCommanderHighLevelGetSetpoint``. 2026.08 (a ``step`` given): only
    on ``step % 10 == 0`` (``RATE_DO_EXECUTE(RATE_HL_COMMANDER, step)``), the commander's
    :meth:`~.high_level_commander.HighLevelCommander.update` at :func:`hl_time` — the plan's
    setpoint, the null setpoint when IDLE, ``None`` (not written) when DISABLED. 2021.06
    (``step`` None: every tick the watchdog asks): the plan's fields written into a copy of the
    setpoint passed in (position, velocity, acceleration, yaw, the body rates and the modes; the
    thrust, roll/pitch, quaternion, jerk and body-velocity flag of the stored streaming setpoint
    stay, as the 2021 C writes only those fields), and nothing written when the planner is IDLE
    (the 2021 C finds the evaluation invalid; the commander then gives the null setpoint).
    ``state`` is the stabilizer's :class:`StateEstimate`.
    """

    __slots__ = ("_hl",)

    def __init__(self, high_level: HighLevelCommander) -> None:
        self._hl = high_level

    def stop(self) -> None:
        """``crtpCommanderHighLevelStop``: a stop for all groups."""
        self._hl.stop()

    def tell_state(self, state: object) -> None:
        """``crtpCommanderHighLevelTellState``."""
        position, velocity, yaw_deg = _state_parts(state)
        self._hl.tell_state(position, velocity, yaw_deg)

    def get_setpoint(self, setpoint: Setpoint, state: object, now_ms: int,
                     step: int | None) -> Setpoint | None:
        if step is not None and step % HL_DIVIDER != 0:
            return None
        position, velocity, yaw_deg = _state_parts(state)
        written = self._hl.update(hl_time(now_ms), position, velocity, yaw_deg)
        if step is not None or written is None:
            return written
        if self._hl.is_stopped():
            return None
        out = _copy_setpoint(setpoint)
        out.position = written.position
        out.velocity = written.velocity
        out.acceleration = written.acceleration
        out.attitude = (setpoint.attitude[0], setpoint.attitude[1], written.attitude[2])
        out.attitude_rate = written.attitude_rate
        out.mode = written.mode
        return out

    def is_stopped(self) -> bool:
        return self._hl.is_stopped()

    def block(self, do_block: bool) -> None:
        self._hl.block(do_block)


_ENCODERS_WITH_PROTOCOL = {
    "send_velocity_world_setpoint": encode_velocity_world,
    "send_zdistance_setpoint": encode_zdistance,
    "send_hover_setpoint": encode_hover,
}


@functools.cache
def _signature(name: str) -> inspect.Signature:
    """The signature of command method ``name`` (``self`` first): made once, bound per
    command (streams send tens a second)."""
    return inspect.signature(getattr(Stabilizer, name))


class Stabilizer:
    """The firmware of one Crazyflie from the state estimate to the motors (module docstring).

    ``variant`` is the firmware tag; ``params`` overrides firmware parameters by name (the
    controller's, ``hlCommander.*``, ``flightmode.*``, ``cppm.*``, ``commander.enHighLevel``);
    ``gyro_lpf_hz`` is the gyro driver's low-pass cutoff (0 = none), as
    :class:`~.controller.FirmwareController` takes it.
    """

    __slots__ = ("_variant", "_new", "_controller", "_hl", "_adapter", "_commander",
                 "_decoder", "_protocol", "_n_defs", "_enable_hl", "_priority_names",
                 "_events", "_last_tick", "_last_now", "_motors", "_setpoint", "_override",
                 "_source", "_stored_ref", "_motors_allowed")

    def __init__(self, variant: str = "2026.08", params: Mapping[str, float] | None = None,
                 gyro_lpf_hz: float = GYRO_LPF_CUTOFF_FREQ) -> None:
        self._variant = check_variant(variant)
        self._new = self._variant == "2026.08"
        if params is not None and not isinstance(params, Mapping):
            raise ValueError(f"params: must be a mapping of parameter name to value, "
                             f"got {type(params).__name__}")
        controller_params: dict[str, float] = {}
        hl_params: dict[str, float] = {}
        decoder_params: dict[str, float] = {}
        enable_hl = True
        for name, value in (params or {}).items():
            if not isinstance(name, str):
                raise ValueError(f"{name!r}: parameter names must be strings")
            if name.startswith("hlCommander."):
                hl_params[name] = value
            elif name.startswith(("flightmode.", "cppm.")):
                decoder_params[name] = value
            elif name == "commander.enHighLevel":
                if self._new:
                    raise ValueError("commander.enHighLevel: not a parameter of firmware "
                                     "2026.08 (the high-level commander is a priority source)")
                enable_hl = _uint(name, value, 8) != 0
            else:
                controller_params[name] = value
        self._controller = FirmwareController(self._variant, controller_params, gyro_lpf_hz)
        self._hl = HighLevelCommander(hl_params)
        self._adapter = HighLevelAdapter(self._hl)
        idle = int(self._controller.params["powerDist.idleThrust"])
        self._enable_hl = enable_hl
        self._commander = Commander(self._variant, self._adapter, enable_high_level=enable_hl,
                                    idle_thrust=idle)
        self._decoder = CrtpSetpointDecoder(self._variant, decoder_params)
        self._protocol = FIRMWARE_PROTOCOL_VERSION[self._variant]
        self._n_defs = NUM_TRAJECTORY_DEFINITIONS[self._variant]
        names: dict[int, str] = {}
        for name, value in commander_priorities(self._variant).items():
            names[value] = name  # 2026.08: 1 is LOWEST and HIGHLEVEL; the later name wins
        self._priority_names = names
        self._events: list[CommandEvent] = []
        self._last_tick: int | None = None
        self._last_now = 0
        self._motors = _MOTORS_OFF
        self._setpoint = self._commander.stored_setpoint
        self._override = "none"
        self._source = "boot"
        self._stored_ref = self._commander.stored_setpoint
        self._motors_allowed = True

    # ------------------------------------------------------------------ the 1 kHz tick

    def step(self, tick: int, position: Sequence[float], velocity: Sequence[float],
             attitude_deg: Sequence[float],
             gyro_deg_s: Sequence[float]) -> tuple[int, int, int, int]:
        """Run stabilizer tick ``tick`` (module docstring, "Per tick") on the state estimate —
        position m, velocity m/s world, attitude deg (roll, legacy pitch + = nose up, yaw),
        gyro deg/s body, as :meth:`~.controller.FirmwareController.step` takes them — and
        return the four motor PWM counts."""
        tick = self._check_tick(tick)
        for name, v in (("position", position), ("velocity", velocity),
                        ("attitude_deg", attitude_deg), ("gyro_deg_s", gyro_deg_s)):
            if len(v) != 3:
                raise ValueError(f"{name}: expected 3 values, got {len(v)}")
        state = StateEstimate(tuple(position), tuple(velocity),  # type: ignore[arg-type]
                              tuple(attitude_deg))  # type: ignore[arg-type]
        commander = self._commander
        setpoint, allowed = commander.tick(tick, tick, state, self._motors)
        motors = self._controller.step(tick, setpoint, position, velocity, attitude_deg,
                                       gyro_deg_s)
        if not allowed:
            motors = _MOTORS_OFF  # motorsStop()
        stored = commander.stored_setpoint
        if stored is not self._stored_ref:  # only the high-level commander writes in a tick
            self._stored_ref = stored
            self._source = "high_level"
        self._override = self._what_override(setpoint, stored, tick)
        self._setpoint = setpoint
        self._motors = motors
        self._motors_allowed = allowed
        self._last_tick = tick
        self._last_now = tick
        return motors

    def _check_tick(self, tick: object) -> int:
        if isinstance(tick, bool) or not isinstance(tick, numbers.Integral) \
                or not 1 <= int(tick) <= _U32:
            raise ValueError(f"tick: must be an integer tick count in 1…{_U32}, got {tick!r}")
        tick = int(tick)
        last = self._last_tick
        if last is not None and tick != last + 1:
            raise ValueError(f"tick: the stabilizer runs every tick: expected {last + 1} after "
                             f"{last}, got {tick}")
        if tick < self._last_now:
            raise ValueError(f"tick: {tick} is before the last command's now_ms "
                             f"{self._last_now}")
        return tick

    def _what_override(self, setpoint: Setpoint, stored: Setpoint, tick: int) -> str:
        """What the watchdog or supervisor did to the stored setpoint this tick."""
        if setpoint is stored:
            return "none"
        if self._new:
            if self._commander.supervisor is not None and \
                    self._commander.supervisor.state == SupervisorState.WARNING_LEVEL_OUT:
                return "level_out"
            return "null"
        age = (tick - stored.timestamp) & _U32
        if age > 2000:
            return "high_level" if self._enable_hl and not self._hl.is_stopped() else "null"
        return "level_out"

    # ------------------------------------------------------------------ telemetry

    @property
    def variant(self) -> str:
        return self._variant

    @property
    def controller(self) -> FirmwareController:
        """The controller (its read-outs: thrust, attitude/rate setpoints, …)."""
        return self._controller

    @property
    def high_level_commander(self) -> HighLevelCommander:
        """The high-level commander (for inspection; commands go through this class)."""
        return self._hl

    @property
    def commander(self) -> Commander:
        return self._commander

    @property
    def tick(self) -> int | None:
        """The last tick run (None before the first)."""
        return self._last_tick

    @property
    def setpoint(self) -> Setpoint:
        """The setpoint the controller got at the last tick (read-only; every field and mode:
        :func:`setpoint_fields`). Before the first tick: the boot null setpoint."""
        return self._setpoint

    @property
    def override(self) -> str:
        """``"none"`` (the stored setpoint as is), ``"level_out"`` (the 500 ms watchdog),
        ``"null"`` (the 2000 ms watchdog, 2026.08's free fall or lock) or ``"high_level"``
        (2021.06's watchdog handing over to the high-level commander)."""
        return self._override

    @property
    def priority(self) -> int:
        """``commanderGetActivePriority()`` now."""
        return self._commander.active_priority

    @property
    def priority_name(self) -> str:
        return self._priority_names[self._commander.active_priority]

    @property
    def source(self) -> str:
        """Who wrote the stored setpoint: ``"boot"`` (the null setpoint of ``commanderInit``),
        ``"high_level"``, or the name of the streaming command (``"send_hover_setpoint"``…)."""
        return self._source

    @property
    def planner(self) -> PlannerView:
        """The high-level commander's :class:`~.high_level_commander.PlannerView`."""
        return self._hl.view

    @property
    def supervisor_state(self) -> SupervisorState | None:
        """2026.08: the supervisor's state; 2021.06: None (no supervisor)."""
        sup = self._commander.supervisor
        return None if sup is None else sup.state

    @property
    def can_fly(self) -> bool:
        """``supervisorCanFly()`` (2021.06: always True)."""
        sup = self._commander.supervisor
        return True if sup is None else sup.can_fly

    @property
    def motors_allowed(self) -> bool:
        """Whether the motors were allowed to run at the last tick."""
        return self._motors_allowed

    @property
    def motors(self) -> tuple[int, int, int, int]:
        """The PWM counts set at the last tick."""
        return self._motors

    @property
    def view(self) -> StabilizerView:
        """All of the above as one frozen snapshot."""
        return StabilizerView(
            tick=self._last_tick or 0, setpoint=self._setpoint, override=self._override,
            priority=self.priority, priority_name=self.priority_name, source=self._source,
            planner=self._hl.view, supervisor_state=self.supervisor_state,
            can_fly=self.can_fly, motors_allowed=self._motors_allowed, motors=self._motors)

    def drain_events(self) -> list[CommandEvent]:
        """The commands handled since the last drain, oldest first (the log is emptied)."""
        events = self._events
        self._events = []
        return events

    # ------------------------------------------------------------------ command plumbing

    def command(self, name: str, kwargs: Mapping[str, object], *, now_ms: int) -> bool:
        """Call command ``name`` with ``kwargs`` (the ground side's ``(t, name, kwargs)``)."""
        if name not in COMMAND_NAMES:
            raise ValueError(f"name: unknown command {name!r} (known: "
                             f"{', '.join(COMMAND_NAMES)})")
        if not isinstance(kwargs, Mapping):
            raise ValueError(f"kwargs: must be a mapping, got {type(kwargs).__name__}")
        try:
            _signature(name).bind(self, **kwargs, now_ms=now_ms)
        except TypeError as exc:
            raise ValueError(f"kwargs: {name}: {exc}") from None
        return bool(getattr(self, name)(**kwargs, now_ms=now_ms))

    def _now(self, name: str, now_ms: object) -> int:
        if isinstance(now_ms, bool) or not isinstance(now_ms, numbers.Integral) \
                or not 0 <= int(now_ms) <= _U32:
            raise ValueError(f"now_ms: must be an integer tick count in 0…{_U32} (ms), "
                             f"got {now_ms!r}")
        now = int(now_ms)
        if self._last_tick is not None and now < self._last_tick:
            raise ValueError(f"now_ms: {now} is before the last tick run ({self._last_tick}); "
                             f"a command between step(N) and step(N + 1) has now_ms = N")
        if now < self._last_now:
            raise ValueError(f"now_ms: {now} is before the previous command's "
                             f"{self._last_now}")
        self._last_now = now
        return now

    def _log(self, now: int, name: str, accepted: bool, reason: str = "") -> bool:
        self._events.append(CommandEvent(now, name, accepted, reason))
        return accepted

    def _checked(self, name: str, now: int, check: Callable[[], _T]) -> _T:
        """Run the argument checks; a ValueError is logged as a refusal, then raised."""
        try:
            return check()
        except ValueError as exc:
            self._log(now, name, False, str(exc))
            raise

    def _submit(self, name: str, now: int, setpoint: Setpoint, note: str = "") -> bool:
        """``commanderSetSetpoint(&setpoint, COMMANDER_PRIORITY_CRTP)``."""
        commander = self._commander
        priority = commander.priority("CRTP")
        active = commander.active_priority
        if not commander.set_setpoint(setpoint, priority, now):
            return self._log(now, name, False,
                             f"priority: CRTP ({priority}) is below the active "
                             f"{self._priority_names.get(active, active)} ({active})")
        self._stored_ref = commander.stored_setpoint
        self._source = name
        return self._log(now, name, True, note)

    def _hl_note(self) -> str:
        """Why an accepted plan may not reach the controller (yet)."""
        if self._new:
            if self._commander.active_priority > COMMANDER_PRIORITY_HIGHLEVEL:
                return ("planned; streaming setpoints (priority "
                        f"{self.priority_name}) take precedence until "
                        "send_notify_setpoint_stop")
            return ""
        if not self._enable_hl:
            return "planned; commander.enHighLevel is 0: the plan never reaches the controller"
        return ""

    def _hl_result(self, name: str, now: int, result: int, refused: str,
                   note: str = "") -> bool:
        if result == 0:
            return self._log(now, name, True, "; ".join(s for s in (note, self._hl_note())
                                                        if s))
        if result == EBUSY:
            return self._log(now, name, False, "supervisor: the high-level commander is "
                             "blocked while the supervisor does not allow flying (EBUSY)")
        return self._log(now, name, False, refused)

    def _group_refusal(self, name: str, now: int, group_mask: int) -> bool:
        mask = self._hl.params["hlCommander.groupmask"]
        return self._log(now, name, False, f"group_mask: {group_mask:#04x} does not include "
                         f"this drone's groups {int(mask):#04x}; ignored (the firmware "
                         "answers 0)")

    # ------------------------------------------------------------------ high-level commands

    def takeoff(self, absolute_height_m: float, duration_s: float, group_mask: int = 0,
                yaw: float | None = None, *, now_ms: int) -> bool:
        """cflib ``takeoff``: ``takeoff2`` — straight up from the last setpoint to
        ``absolute_height_m`` in ``duration_s``, turning to ``yaw`` (rad; None keeps the
        current yaw). Refused unless the planner is IDLE."""
        name = "takeoff"
        now = self._now(name, now_ms)
        height, duration, g, hover_yaw = self._checked(name, now, lambda: (
            _number("absolute_height_m", absolute_height_m),
            _positive("duration_s", duration_s), _uint("group_mask", group_mask, 8),
            _yaw("yaw", yaw)))
        if not self._hl.is_blocked and not self._hl.in_group(g):
            return self._group_refusal(name, now, g)
        state = self._hl.planner.state
        result = self._hl.takeoff(hl_time(now), height, duration, hover_yaw, g)
        return self._hl_result(name, now, result, f"planner: takeoff needs the planner IDLE, "
                               f"it is {PlannerState(state).name}")

    def land(self, absolute_height_m: float, duration_s: float, group_mask: int = 0,
             yaw: float | None = None, *, now_ms: int) -> bool:
        """cflib ``land``: ``land2`` — straight down to ``absolute_height_m`` in
        ``duration_s``; the planner goes IDLE (motors off) at the end. Refused while already
        landing."""
        name = "land"
        now = self._now(name, now_ms)
        height, duration, g, hover_yaw = self._checked(name, now, lambda: (
            _number("absolute_height_m", absolute_height_m),
            _positive("duration_s", duration_s), _uint("group_mask", group_mask, 8),
            _yaw("yaw", yaw)))
        if not self._hl.is_blocked and not self._hl.in_group(g):
            return self._group_refusal(name, now, g)
        result = self._hl.land(hl_time(now), height, duration, hover_yaw, g)
        return self._hl_result(name, now, result, "planner: already landing")

    def go_to(self, x: float, y: float, z: float, yaw: float, duration_s: float,
              relative: bool = False, linear: bool = False, group_mask: int = 0, *,
              now_ms: int) -> bool:
        """cflib ``go_to``: to (x, y, z) m and ``yaw`` rad in ``duration_s``, then hover
        (``relative`` to the current setpoint; ``linear`` a constant-speed line, 2026.08 only:
        cflib sends the old GO_TO to 2021.06)."""
        name = "go_to"
        now = self._now(name, now_ms)
        gx, gy, gz, gyaw, duration, rel, lin, g = self._checked(name, now, lambda: (
            _number("x", x), _number("y", y), _number("z", z), _number("yaw", yaw),
            _positive("duration_s", duration_s), _flag("relative", relative),
            _flag("linear", linear), _uint("group_mask", group_mask, 8)))
        note = ""
        if lin and not self._new:
            lin = False
            note = ("linear: not in protocol version 4; cflib warns and sends a smooth "
                    "go_to")
        if not self._hl.is_blocked and not self._hl.in_group(g):
            return self._group_refusal(name, now, g)
        result = self._hl.go_to(hl_time(now), gx, gy, gz, gyaw, duration, rel, lin, g)
        return self._hl_result(name, now, result, "planner: go_to refused", note)

    def stop(self, group_mask: int = 0, *, now_ms: int) -> bool:
        """cflib ``stop``: planner → IDLE; the next high-level tick gives the null setpoint
        (motors off) where the high-level commander has the priority. Never blocked."""
        name = "stop"
        now = self._now(name, now_ms)
        g = self._checked(name, now, lambda: _uint("group_mask", group_mask, 8))
        if not self._hl.in_group(g):
            return self._group_refusal(name, now, g)
        self._hl.stop(g)
        return self._log(now, name, True)

    def set_group_mask(self, group_mask: int = 0, *, now_ms: int) -> bool:
        """cflib ``set_group_mask``: the groups this drone belongs to (uint8)."""
        name = "set_group_mask"
        now = self._now(name, now_ms)
        g = self._checked(name, now, lambda: _uint("group_mask", group_mask, 8))
        self._hl.set_param("hlCommander.groupmask", g)
        return self._log(now, name, True)

    def _pieces(self, pieces: object) -> list[list[float]]:
        """The sequence plan's pieces ([duration, x0..x7, y0..y7, z0..z7, yaw0..yaw7]) in the
        firmware's memory order (x[8] y[8] z[8] yaw[8] duration), checked."""
        if isinstance(pieces, (str, bytes)) or not isinstance(pieces, Sequence):
            raise ValueError(f"pieces: must be a list of pieces, got {type(pieces).__name__}")
        if len(pieces) == 0:
            raise ValueError("pieces: a trajectory needs at least one piece")
        out = []
        for i, piece in enumerate(pieces):
            if isinstance(piece, (str, bytes)) or not isinstance(piece, Sequence) \
                    or len(piece) != POLY4D_FLOATS:
                n = len(piece) if isinstance(piece, Sequence) else type(piece).__name__
                raise ValueError(f"pieces: piece {i} must be {POLY4D_FLOATS} numbers "
                                 f"[duration, x0..x7, y0..y7, z0..z7, yaw0..yaw7], got {n}")
            values = [_number(f"pieces: piece {i}", v) for v in piece]
            if not values[_PIECE_DURATION] > 0.0:
                raise ValueError(f"pieces: piece {i} duration must be > 0, "
                                 f"got {values[_PIECE_DURATION]!r}")
            out.append(values[1:] + values[:1])
        return out

    def upload_trajectory(self, trajectory_id: int, pieces: Sequence[Sequence[float]], *,
                          now_ms: int) -> bool:
        """cflib's trajectory upload: the memory write of ``pieces`` at offset 0, then
        ``define_trajectory(trajectory_id, 0, len(pieces))`` (module docstring). Refused when
        the pieces do not fit the 4096-byte memory (nothing written, nothing defined) or the id
        is past this firmware's definitions (memory written, definition refused)."""
        name = "upload_trajectory"
        now = self._now(name, now_ms)
        tid, memory = self._checked(name, now, lambda: (
            _uint("trajectory_id", trajectory_id, 8), self._pieces(pieces)))
        n = len(memory)
        if n * POLY4D_BYTES > TRAJECTORY_MEMORY_SIZE:
            return self._log(now, name, False,
                             f"pieces: {n} pieces of {POLY4D_BYTES} bytes need "
                             f"{n * POLY4D_BYTES} bytes; the trajectory memory holds "
                             f"{TRAJECTORY_MEMORY_SIZE} ({MAX_PIECES} pieces): the memory "
                             f"write fails and cflib defines nothing")
        self._hl.write_trajectory_memory(0, memory)
        if tid >= self._n_defs:
            return self._log(now, name, False,
                             f"trajectory_id: {tid} is past the {self._n_defs} trajectory "
                             f"definitions of firmware {self._variant} (0…{self._n_defs - 1}):"
                             f" define_trajectory answers ENOEXEC (the memory was written)")
        self._hl.define_trajectory(tid, 0, n)
        shared = [i for i in range(self._n_defs)
                  if i != tid and self._hl.is_trajectory_defined(i)]
        note = ""
        if shared:
            note = (f"offset 0 is shared with trajectory {', '.join(map(str, shared))}: "
                    "their pieces are overwritten")
        return self._log(now, name, True, note)

    def start_trajectory(self, trajectory_id: int, time_scale: float = 1.0,
                         relative: bool = False, reversed: bool = False, group_mask: int = 0,
                         relative_yaw: bool = False, *, now_ms: int) -> bool:
        """cflib ``start_trajectory``: fly trajectory ``trajectory_id`` from now, ``time_scale``
        > 1 slower, ``relative`` starting at the current setpoint (``relative_yaw``, 2026.08
        only: turned to the current yaw too), ``reversed`` backwards. An undefined id is
        ignored (refused in the log)."""
        name = "start_trajectory"
        now = self._now(name, now_ms)

        def check() -> tuple[int, float, bool, bool, int, bool]:
            values = (_uint("trajectory_id", trajectory_id, 8),
                      _positive("time_scale", time_scale), _flag("relative", relative),
                      _flag("reversed", reversed), _uint("group_mask", group_mask, 8),
                      _flag("relative_yaw", relative_yaw))
            if values[5] and not self._new:
                raise ValueError("relative_yaw: firmware 2021.06 has no relative yaw "
                                 "(START_TRAJECTORY_2 came in 2025)")
            return values

        tid, scale, rel, rev, g, rel_yaw = self._checked(name, now, check)
        if self._hl.is_blocked:
            return self._hl_result(name, now, EBUSY, "")
        if not self._hl.in_group(g):
            return self._group_refusal(name, now, g)
        if tid >= self._n_defs or not self._hl.is_trajectory_defined(tid):
            return self._log(now, name, False, f"trajectory_id: {tid} is not defined; "
                             "ignored (the firmware answers 0)")
        result = self._hl.start_trajectory(hl_time(now), tid, scale, rel, rel_yaw, rev, g)
        return self._hl_result(name, now, result, "planner: start_trajectory refused")

    # ------------------------------------------------------------------ streaming setpoints

    def send_setpoint(self, roll: float, pitch: float, yawrate: float, thrust: int, *,
                      now_ms: int) -> bool:
        """cflib ``send_setpoint`` (legacy RPYT: deg, deg, deg/s, 0…65535): the RPYT decoder
        (thrust locked until a packet with thrust 0, and again by a packet arriving while the
        priority is DISABLE), then the commander at priority CRTP."""
        name = "send_setpoint"
        now = self._now(name, now_ms)
        data = self._checked(name, now, lambda: (
            _number("roll", roll), _number("pitch", pitch), _number("yawrate", yawrate),
            encode_rpyt(roll, pitch, yawrate, _uint("thrust", thrust, 16)))[-1])
        setpoint = self._decoder.decode_rpyt(data, self._commander.active_priority)
        note = ""
        if thrust != 0 and self._decoder.thrust_locked:
            note = "thrust locked: 0 until a setpoint with thrust 0 arrives"
        return self._submit(name, now, setpoint, note)

    def send_stop_setpoint(self, *, now_ms: int) -> bool:
        """cflib ``send_stop_setpoint``: the null setpoint at priority CRTP (motors off)."""
        name = "send_stop_setpoint"
        now = self._now(name, now_ms)
        return self._submit(name, now, self._decoder.decode_generic(encode_stop()))

    def send_notify_setpoint_stop(self, remain_valid_milliseconds: int = 0, *,
                                  now_ms: int) -> bool:
        """cflib ``send_notify_setpoint_stop``: 2026.08 ``commanderRelaxPriority`` (the
        high-level commander told the state, priority → LOWEST; the milliseconds are ignored);
        2021.06 ``commanderNotifySetpointsStop`` (the stored setpoint times out after
        ``remain_valid_milliseconds``)."""
        name = "send_notify_setpoint_stop"
        now = self._now(name, now_ms)
        remain = self._checked(name, now, lambda: decode_notify_setpoint_stop(
            encode_notify_setpoint_stop(remain_valid_milliseconds)))
        self._commander.notify_setpoints_stop(remain, now)
        self._stored_ref = self._commander.stored_setpoint  # 2021.06 back-dates a copy
        note = ""
        if self._new and remain:
            note = "remain_valid_milliseconds ignored (commanderRelaxPriority)"
        return self._log(now, name, True, note)

    def _send_generic(self, name: str, now: int, data: bytes) -> bool:
        return self._submit(name, now, self._decoder.decode_generic(data))

    def _protocol_packet(self, name: str, now: int, fields: tuple[tuple[str, object], ...]
                         ) -> bool:
        values = self._checked(name, now, lambda: [_number(f, v) for f, v in fields])
        data = _ENCODERS_WITH_PROTOCOL[name](*values, self._protocol)
        return self._send_generic(name, now, data)

    def send_velocity_world_setpoint(self, vx: float, vy: float, vz: float, yawrate: float, *,
                                     now_ms: int) -> bool:
        """cflib ``send_velocity_world_setpoint`` (m/s world, deg/s)."""
        name = "send_velocity_world_setpoint"
        now = self._now(name, now_ms)
        return self._protocol_packet(name, now, (("vx", vx), ("vy", vy), ("vz", vz),
                                                 ("yawrate", yawrate)))

    def send_zdistance_setpoint(self, roll: float, pitch: float, yawrate: float,
                                zdistance: float, *, now_ms: int) -> bool:
        """cflib ``send_zdistance_setpoint`` (deg, deg, deg/s, m)."""
        name = "send_zdistance_setpoint"
        now = self._now(name, now_ms)
        return self._protocol_packet(name, now, (("roll", roll), ("pitch", pitch),
                                                 ("yawrate", yawrate),
                                                 ("zdistance", zdistance)))

    def send_hover_setpoint(self, vx: float, vy: float, yawrate: float, zdistance: float, *,
                            now_ms: int) -> bool:
        """cflib ``send_hover_setpoint`` (m/s body, deg/s, m)."""
        name = "send_hover_setpoint"
        now = self._now(name, now_ms)
        return self._protocol_packet(name, now, (("vx", vx), ("vy", vy),
                                                 ("yawrate", yawrate),
                                                 ("zdistance", zdistance)))

    def send_full_state_setpoint(self, pos: Sequence[float], vel: Sequence[float],
                                 acc: Sequence[float], orientation: Sequence[float],
                                 rollrate: float, pitchrate: float, yawrate: float, *,
                                 now_ms: int) -> bool:
        """cflib ``send_full_state_setpoint`` (m, m/s, m/s², quaternion [x, y, z, w], rates
        deg/s — which the firmware reads as mrad/s, see
        :func:`~.generic_setpoints.encode_full_state`)."""
        name = "send_full_state_setpoint"
        now = self._now(name, now_ms)

        def check() -> bytes:
            p = _vector("pos", pos, 3)
            v = _vector("vel", vel, 3)
            a = _vector("acc", acc, 3)
            q = _vector("orientation", orientation, 4)
            rates = [_number(f, r) for f, r in (("rollrate", rollrate),
                                                ("pitchrate", pitchrate),
                                                ("yawrate", yawrate))]
            for f, r in zip(("rollrate", "pitchrate", "yawrate"), rates, strict=True):
                if not -32768 <= int(r * 1000) <= 32767:
                    raise ValueError(f"{f}: {r!r} does not fit the packet's int16 ×1000 "
                                     f"(±32.767)")
            return encode_full_state(p, v, a, q, *rates)

        data = self._checked(name, now, check)
        return self._send_generic(name, now, data)

    def send_position_setpoint(self, x: float, y: float, z: float, yaw: float, *,
                               now_ms: int) -> bool:
        """cflib ``send_position_setpoint`` (m, yaw deg)."""
        name = "send_position_setpoint"
        now = self._now(name, now_ms)
        values = self._checked(name, now, lambda: [
            _number(f, v) for f, v in (("x", x), ("y", y), ("z", z), ("yaw", yaw))])
        return self._send_generic(name, now, encode_position(*values))

    def __repr__(self) -> str:
        return f"Stabilizer(variant={self._variant!r}, tick={self._last_tick!r})"
