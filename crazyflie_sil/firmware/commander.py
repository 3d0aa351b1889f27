"""The firmware's setpoint arbitration: ``commander.c`` (commander.md §1), and for 2026.08 the
commander watchdog that moved into ``supervisor.c``.

Why it matters: every setpoint source — the radio's streaming packets
(:mod:`.generic_setpoints`), an app, the high-level commander — goes through one slot with a
priority, and what the controller gets each tick, and when the motors stop, is decided here.

``commanderSetSetpoint(setpoint, priority)`` stores the setpoint (a copy, stamped with the tick
count ``xTaskGetTickCount()``) and its priority when ``priority >=`` the current one, so a lower
source is ignored while a higher one is active and an equal one replaces it.
``commanderGetSetpoint`` hands the stored setpoint to the stabilizer. Time is an explicit
argument everywhere (``now_ms``: the firmware's 1 kHz tick count, uint32 arithmetic), never a
clock. Before any setpoint the slot holds the null setpoint (timestamp 0) at priority DISABLE.

Two versions (:data:`~.params.VARIANTS`):

* **2026.08** (``commander.c`` since firmware PR #903, 2022, and #1298, 2023): priorities
  DISABLE 0, HIGHLEVEL 1 (= LOWEST), CRTP 2, EXTRX 3. The high-level commander is a setpoint
  source of priority HIGHLEVEL; accepting any priority above it stops the high-level commander
  (``crtpCommanderHighLevelStop``). *Notify setpoint stop* is ``commanderRelaxPriority``: tell
  the high-level commander the last state estimate, priority → LOWEST (``remain_valid_ms`` is
  ignored). ``commanderGetSetpoint`` has no watchdog: the supervisor (``supervisor.c``,
  :class:`SupervisorWatchdog`) looks at the setpoint's age at 25 Hz and, while flying, levels out
  after 500 ms (``WarningLevelOut``) and after 2000 ms goes ``ExceptFreeFall`` (null setpoint,
  motors off) and then ``Locked`` (motors off until a reboot). The priority is not reset.
* **2021.06**: priorities DISABLE 0, CRTP 1, EXTRX 2 — the high-level commander is no priority
  source. Every accepted setpoint stops it. ``commanderNotifySetpointsStop(remain_valid_ms)``
  back-dates the stored setpoint's timestamp so that it times out (> 2000 ms) after
  ``remain_valid_ms``, and tells the high-level commander the state. ``commanderGetSetpoint``
  runs the watchdog on the stored setpoint's age: > 500 ms the returned copy is levelled out and
  the priority reset to DISABLE; > 2000 ms the high-level commander's setpoint is used if
  ``commander.enHighLevel`` is set (default 0) and it is not stopped, else the null setpoint.
  No lock: the next accepted setpoint flies again.

*Level out* (both: :func:`level_out`) changes exactly mode x and y → disabled, mode roll and
pitch → absolute, mode yaw → velocity, attitude roll and pitch → 0, attitude-rate yaw → 0;
everything else (z and its mode, thrust, position, velocity, yaw angle, quaternion mode, …) is
kept.

Where the high-level setpoint enters, per 1 kHz stabilizer tick (``stabilizerTask``,
:meth:`Commander.tick`):

* 2026.08: ``canFly = supervisorCanFly()`` (as of the last supervisor update);
  ``crtpCommanderBlock(!canFly)``; if canFly, ``crtpCommanderHighLevelGetSetpoint(&temp, state,
  step)`` — true only on 100 Hz ticks (``step % 10 == 0``), with the plan's setpoint or, when
  its planner is stopped, the null setpoint — and if true ``commanderSetSetpoint(&temp,
  HIGHLEVEL)``; then ``commanderGetSetpoint``; ``supervisorUpdate`` (25 Hz: ``step % 40 ==
  0``); ``supervisorOverrideSetpoint``; the controller; motors only if
  ``supervisorAreMotorsAllowedToRun()``. The nine ticks between high-level ticks reuse the
  stored setpoint. Radio packets are decoded in the CRTP task between ticks and submitted at
  priority CRTP.
* 2021.06: ``commanderGetSetpoint`` alone, which evaluates the high-level commander itself
  (every tick) once the stored setpoint is older than 2000 ms.

The high-level commander (``crtp_commander_high_level.c``) is another module; the coupling is
the small :class:`HighLevelHook` protocol, named after the firmware's functions.

Not modelled: ``commander.enHighLevel`` on 2026.08 (deprecated, no effect); the supervisor's
pre-flight/arming sequence (the watchdog starts ready to fly and auto-armed), tumble and
emergency-stop checks, the crashed state and the landing timeout (Landed → Reset → pre-flight
checks); ``stabilizer.c``'s newest "setpoint zeroed while !canFly" (after 2026.08?).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from enum import IntEnum
from typing import Protocol

from .cfloat import ZERO
from .params import check_variant
from .setpoint import AXES, Mode, Setpoint, null_setpoint

__all__ = ["COMMANDER_PRIORITY_CRTP", "COMMANDER_PRIORITY_DISABLE", "COMMANDER_PRIORITY_EXTRX",
           "COMMANDER_PRIORITY_HIGHLEVEL", "COMMANDER_PRIORITY_LOWEST",
           "COMMANDER_WDT_TIMEOUT_SHUTDOWN", "COMMANDER_WDT_TIMEOUT_STABILIZE", "Commander",
           "HighLevelHook", "RATE_HL_COMMANDER", "RATE_SUPERVISOR", "SupervisorState",
           "SupervisorWatchdog", "commander_priorities", "level_out"]

COMMANDER_WDT_TIMEOUT_STABILIZE = 500
"""ms (``M2T(500)``): a setpoint older than this is levelled out."""
COMMANDER_WDT_TIMEOUT_SHUTDOWN = 2000
"""ms (``M2T(2000)``): older than this, shutdown (2021.06: null or high-level setpoint;
2026.08: the supervisor's free fall and lock)."""

COMMANDER_PRIORITY_DISABLE = 0
COMMANDER_PRIORITY_LOWEST = 1
COMMANDER_PRIORITY_HIGHLEVEL = 1
COMMANDER_PRIORITY_CRTP = 2
COMMANDER_PRIORITY_EXTRX = 3
"""The 2026.08 priorities (``commander.h``); 2021.06's are in :func:`commander_priorities`."""

_PRIORITIES: dict[str, dict[str, int]] = {
    "2021.06": {"DISABLE": 0, "CRTP": 1, "EXTRX": 2},
    "2026.08": {"DISABLE": 0, "LOWEST": 1, "HIGHLEVEL": 1, "CRTP": 2, "EXTRX": 3},
}

RATE_MAIN_LOOP = 1000
RATE_HL_COMMANDER = 100
"""Hz: ``crtpCommanderHighLevelGetSetpoint`` returns a setpoint on every 10th step (2026.08)."""
RATE_SUPERVISOR = 25
"""Hz: ``supervisorUpdate`` runs on every 40th step (2026.08)."""
IS_FLYING_HYSTERESIS_THRESHOLD = 2000
"""ms: the supervisor says *flying* until 2 s after the last motor output above idle."""

_U32 = 0xFFFFFFFF


def commander_priorities(variant: str) -> dict[str, int]:
    """The priority names of ``variant``'s ``commander.h`` and their values (a new dict)."""
    return dict(_PRIORITIES[check_variant(variant)])


def _check_u32(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value <= _U32:
        raise ValueError(f"{name}: must be an integer tick count in 0…{_U32} (ms), "
                         f"got {value!r}")
    return value


def _copy(setpoint: Setpoint, timestamp: int) -> Setpoint:
    """A copy of the struct (``xQueueOverwrite``/``xQueuePeek`` copy it) with a new timestamp.
    Field values are immutable tuples and float32 scalars, so a shallow copy is a copy."""
    out = Setpoint.__new__(Setpoint)
    for slot in Setpoint.__slots__:
        setattr(out, slot, getattr(setpoint, slot))
    out.timestamp = timestamp
    return out


def level_out(setpoint: Setpoint) -> Setpoint:
    """The watchdog's level-out of ``setpoint`` (``commanderGetSetpoint`` 2021.06,
    ``supervisorOverrideSetpoint`` in ``WarningLevelOut`` 2026.08): x, y disabled; roll,
    pitch absolute at 0°; yaw in velocity mode at 0 deg/s; everything else kept ("Keep Z as it
    is")."""
    modes = dict(zip(AXES, setpoint.mode, strict=True))
    modes["x"] = Mode.DISABLE
    modes["y"] = Mode.DISABLE
    modes["roll"] = Mode.ABS
    modes["pitch"] = Mode.ABS
    modes["yaw"] = Mode.VELOCITY
    out = _copy(setpoint, setpoint.timestamp)
    out.attitude = (ZERO, ZERO, setpoint.attitude[2])
    out.attitude_rate = (setpoint.attitude_rate[0], setpoint.attitude_rate[1], ZERO)
    out.mode = tuple(modes[a] for a in AXES)
    return out


class HighLevelHook(Protocol):
    """What the commander calls of the high-level commander (``crtp_commander_high_level.c``).

    * ``stop()`` — ``crtpCommanderHighLevelStop``: planner → stopped. Called when a setpoint of
      priority above HIGHLEVEL is accepted (2026.08), when any setpoint is accepted (2021.06).
    * ``tell_state(state)`` — ``crtpCommanderHighLevelTellState``: the state estimate to start
      the next plan from; called by notify-setpoint-stop with the ``state`` last given to
      :meth:`Commander.get_setpoint` (``None`` before the first: the firmware's zeroed
      ``state_t``).
    * ``get_setpoint(setpoint, state, now_ms, step)`` — ``crtpCommanderHighLevelGetSetpoint``:
      ``setpoint`` is the struct the firmware passes (2026.08: the scratch ``tempSetpoint``,
      holding what the last call returned; 2021.06: the stored streaming setpoint, which the
      high-level commander overwrites only in part); return the struct after the call, or
      ``None`` for "not written" (2026.08: ``false`` — not a 100 Hz step, or planner disabled;
      2021.06: plan evaluation invalid); build a new struct rather than rebinding the
      argument's fields. ``step`` is the stabilizer step on 2026.08 (the
      function rate-gates itself on it) and ``None`` on 2021.06 (no gating: every tick).
    * ``is_stopped()`` — ``crtpCommanderHighLevelIsStopped`` (2021.06's watchdog asks it).
    * ``block(do_block)`` — ``crtpCommanderBlock`` (2026.08: every tick, ``!canFly``; a blocked
      high-level commander refuses new plans and stops the current one).

    ``state`` is the stabilizer's state estimate, passed through untouched (the high-level
    commander reads position, velocity and ``attitude.yaw`` of it).
    """

    def stop(self) -> None: ...

    def tell_state(self, state: object) -> None: ...

    def get_setpoint(self, setpoint: Setpoint, state: object, now_ms: int,
                     step: int | None) -> Setpoint | None: ...

    def is_stopped(self) -> bool: ...

    def block(self, do_block: bool) -> None: ...


class SupervisorState(IntEnum):
    """``supervisorState_t`` (``supervisor_state_machine.h``, the newest order). Only
    READY_TO_FLY, FLYING, LANDED, WARNING_LEVEL_OUT, EXCEPT_FREE_FALL and LOCKED are reached by
    :class:`SupervisorWatchdog`."""

    NOT_INITIALIZED = 0
    PRE_FLIGHT_CHECKS_NOT_PASSED = 1
    PRE_FLIGHT_CHECKS_PASSED = 2
    READY_TO_FLY = 3
    FLYING = 4
    LANDED = 5
    RESET = 6
    WARNING_LEVEL_OUT = 7
    EXCEPT_FREE_FALL = 8
    LOCKED = 9
    CRASHED = 10


_MOTORS_ALLOWED = (SupervisorState.READY_TO_FLY, SupervisorState.FLYING,
                   SupervisorState.WARNING_LEVEL_OUT, SupervisorState.LANDED)
_NO_OVERRIDE = (SupervisorState.READY_TO_FLY, SupervisorState.LANDED, SupervisorState.FLYING)


class SupervisorWatchdog:
    """The commander-watchdog part of 2026.08's ``supervisor.c`` (``supervisorUpdate`` with
    ``supervisorStateUpdate``, ``supervisorOverrideSetpoint``,
    ``supervisorAreMotorsAllowedToRun``, ``supervisorCanFly``).

    :meth:`update` runs on steps divisible by 40 (25 Hz) and does nothing on others. Its
    conditions: *flying* — a motor output above ``idle_thrust`` within the last 2000 ms
    (``isFlyingCheck``); *WDT warning* / *WDT timeout* — ``now − setpoint.timestamp`` > 500 /
    > 2000 ms. Transitions (firmware order, one per update, armed, no tumble, no emergency
    stop): ReadyToFly → Flying when flying; Flying → ExceptFreeFall on timeout, else →
    WarningLevelOut on warning, else → Landed when not flying; WarningLevelOut → ExceptFreeFall
    on timeout, → Flying when neither; Landed → Flying when flying; ExceptFreeFall → Locked;
    Locked forever. :meth:`override` levels out in WarningLevelOut, passes the setpoint in
    ReadyToFly/Flying/Landed, and gives the null setpoint otherwise; motors may run in
    ReadyToFly, Flying, WarningLevelOut and Landed. ``Locked`` needs a reboot: :meth:`reset`.
    """

    __slots__ = ("_idle_thrust", "_state", "_latest_thrust_tick", "_can_fly")

    def __init__(self, idle_thrust: int = 0) -> None:
        if isinstance(idle_thrust, bool) or not isinstance(idle_thrust, int) \
                or not 0 <= idle_thrust <= 0xFFFF:
            raise ValueError(f"idle_thrust: must be an integer in 0…65535 (powerDist."
                             f"idleThrust), got {idle_thrust!r}")
        self._idle_thrust = idle_thrust
        self.reset()

    def reset(self) -> None:
        """A reboot: ready to fly (the pre-flight checks and auto-arming are not modelled)."""
        self._state = SupervisorState.READY_TO_FLY
        self._latest_thrust_tick = 0
        self._can_fly = True

    @property
    def state(self) -> SupervisorState:
        return self._state

    @property
    def locked(self) -> bool:
        """``supervisorIsLocked()``: motors off until :meth:`reset`."""
        return self._state == SupervisorState.LOCKED

    @property
    def can_fly(self) -> bool:
        """``supervisorCanFly()``: whether motors were allowed at the last update (the
        stabilizer reads it at the start of a tick)."""
        return self._can_fly

    @property
    def motors_allowed(self) -> bool:
        """``supervisorAreMotorsAllowedToRun()`` in the current state."""
        return self._state in _MOTORS_ALLOWED

    def _is_flying(self, now: int, motor_ratios: Sequence[int]) -> bool:
        """``isFlyingCheck``: motor type 1 × ``motorsGetRatio(i)`` above the idle thrust."""
        if len(motor_ratios) != 4:
            raise ValueError(f"motor_ratios: expected 4 motor outputs, got {len(motor_ratios)}")
        for ratio in motor_ratios:
            if isinstance(ratio, bool) or not isinstance(ratio, int):
                raise ValueError(f"motor_ratios: must be integers, got {tuple(motor_ratios)}")
            if ratio > self._idle_thrust:
                self._latest_thrust_tick = now
                break
        return (self._latest_thrust_tick != 0
                and ((now - self._latest_thrust_tick) & _U32) < IS_FLYING_HYSTERESIS_THRESHOLD)

    def update(self, setpoint: Setpoint, step: int, now_ms: int,
               motor_ratios: Sequence[int] = (0, 0, 0, 0)) -> None:
        """``supervisorUpdate(sensors, &setpoint, step)`` with the setpoint the commander just
        returned and ``motor_ratios`` the motor outputs currently set (the previous tick's)."""
        step = _check_u32("step", step)
        now = _check_u32("now_ms", now_ms)
        if step % (RATE_MAIN_LOOP // RATE_SUPERVISOR) != 0:
            return
        flying = self._is_flying(now, motor_ratios)
        age = (now - setpoint.timestamp) & _U32
        warning = age > COMMANDER_WDT_TIMEOUT_STABILIZE
        timeout = age > COMMANDER_WDT_TIMEOUT_SHUTDOWN
        s = self._state
        S = SupervisorState
        if s == S.READY_TO_FLY:
            if flying:
                s = S.FLYING
        elif s == S.FLYING:
            if timeout:
                s = S.EXCEPT_FREE_FALL
            elif warning:
                s = S.WARNING_LEVEL_OUT
            elif not flying:
                s = S.LANDED
        elif s == S.LANDED:
            if flying:
                s = S.FLYING
        elif s == S.WARNING_LEVEL_OUT:
            if timeout:
                s = S.EXCEPT_FREE_FALL
            elif not warning:
                s = S.FLYING
        elif s == S.EXCEPT_FREE_FALL:
            s = S.LOCKED
        self._state = s
        self._can_fly = self.motors_allowed  # updateLogData: canFly

    def override(self, setpoint: Setpoint) -> Setpoint:
        """``supervisorOverrideSetpoint``."""
        if self._state in _NO_OVERRIDE:
            return setpoint
        if self._state == SupervisorState.WARNING_LEVEL_OUT:
            return level_out(setpoint)
        return null_setpoint()  # memcpy(setpoint, &nullSetpoint): timestamp 0 too


class Commander:
    """``commander.c`` for one firmware ``variant``.

    ``high_level`` is the high-level commander (:class:`HighLevelHook`) or ``None`` (then
    nothing is stopped or told, and no high-level setpoint is ever produced).
    ``enable_high_level`` is 2021.06's ``commander.enHighLevel`` (default 0, as the firmware:
    the watchdog then never hands over to the high-level commander); 2026.08 ignores it.
    ``idle_thrust`` (``powerDist.idleThrust``) feeds the 2026.08 supervisor's flying check.
    ``now_ms`` is the tick count at ``commanderInit``.

    Setpoints returned are the commander's copies: treat them as read-only.
    """

    __slots__ = ("_variant", "_new", "_prio", "_hl", "_enable_hl", "_stored", "_priority",
                 "_last_update", "_last_state", "_temp", "supervisor")

    def __init__(self, variant: str = "2026.08", high_level: HighLevelHook | None = None, *,
                 enable_high_level: bool = False, idle_thrust: int = 0,
                 now_ms: int = 0) -> None:
        self._variant = check_variant(variant)
        self._new = self._variant == "2026.08"
        self._prio: Mapping[str, int] = _PRIORITIES[self._variant]
        self._hl = high_level
        self._enable_hl = bool(enable_high_level)
        self._stored = null_setpoint()  # xQueueSend(setpointQueue, &nullSetpoint)
        self._priority = COMMANDER_PRIORITY_DISABLE  # xQueueSend(priorityQueue, &priorityDisable)
        self._last_update = _check_u32("now_ms", now_ms)
        self._last_state: object = None
        self._temp = null_setpoint()  # stabilizer.c's static tempSetpoint (2026.08)
        self.supervisor: SupervisorWatchdog | None = (
            SupervisorWatchdog(idle_thrust) if self._new else None)
        """2026.08: the supervisor's commander watchdog, run by :meth:`tick`; 2021.06: None."""

    @property
    def variant(self) -> str:
        return self._variant

    @property
    def active_priority(self) -> int:
        """``commanderGetActivePriority()``."""
        return self._priority

    @property
    def stored_setpoint(self) -> Setpoint:
        """The setpoint in the slot (``setpointQueue``) as last stored, before any watchdog:
        read-only. A new object each time the slot is written, so a caller can tell by
        identity whether a tick replaced it (the stabilizer's telemetry does)."""
        return self._stored

    def priority(self, name: str) -> int:
        """The value of priority ``name`` ("DISABLE", "HIGHLEVEL", "CRTP", "EXTRX", …) in this
        variant's ``commander.h``."""
        if name not in self._prio:
            raise ValueError(f"priority: {name!r} does not exist in firmware {self._variant} "
                             f"(known: {', '.join(self._prio)})")
        return self._prio[name]

    def set_setpoint(self, setpoint: Setpoint, priority: int, now_ms: int) -> bool:
        """``commanderSetSetpoint``: accepted (and ``True`` returned) when ``priority`` ≥ the
        active one; the stored copy gets ``timestamp = now_ms``."""
        if not isinstance(setpoint, Setpoint):
            raise ValueError(f"setpoint: must be a Setpoint, got {type(setpoint).__name__}")
        if isinstance(priority, bool) or not isinstance(priority, int):
            raise ValueError(f"priority: must be an int, got {priority!r}")
        now = _check_u32("now_ms", now_ms)
        if priority < self._priority:
            return False
        self._stored = _copy(setpoint, now)
        self._priority = priority
        if self._hl is not None and (not self._new or priority > COMMANDER_PRIORITY_HIGHLEVEL):
            self._hl.stop()
        return True

    def relax_priority(self) -> None:
        """``commanderRelaxPriority`` (2026.08): tell the high-level commander the last state,
        then priority → LOWEST, so that any source is accepted again."""
        if not self._new:
            raise ValueError("relax_priority: commanderRelaxPriority does not exist in firmware "
                             "2021.06; use notify_setpoints_stop")
        if self._hl is not None:
            self._hl.tell_state(self._last_state)
        self._priority = COMMANDER_PRIORITY_LOWEST

    def notify_setpoints_stop(self, remain_valid_ms: int, now_ms: int) -> None:
        """The *notify setpoint stop* meta command. 2026.08: :meth:`relax_priority`
        (``remain_valid_ms`` ignored). 2021.06: ``commanderNotifySetpointsStop``: the stored
        setpoint's timestamp is set back by ``min(2000 − remain_valid_ms, now)`` (unsigned), so
        the watchdog times it out ``remain_valid_ms`` later, and the high-level commander is
        told the last state. The priority is untouched (the watchdog resets it)."""
        remain = _check_u32("remain_valid_ms", remain_valid_ms)
        now = _check_u32("now_ms", now_ms)
        if self._new:
            self.relax_priority()
            return
        time_setback = min((COMMANDER_WDT_TIMEOUT_SHUTDOWN - remain) & _U32, now)
        self._stored = _copy(self._stored, (now - time_setback) & _U32)
        if self._hl is not None:
            self._hl.tell_state(self._last_state)

    def get_setpoint(self, state: object, now_ms: int) -> Setpoint:
        """``commanderGetSetpoint(&setpoint, state)``: the stored setpoint (2021.06: through the
        watchdog, see the module docstring); remembers ``state`` for notify-setpoint-stop."""
        now = _check_u32("now_ms", now_ms)
        setpoint = self._stored
        self._last_update = setpoint.timestamp
        if not self._new:
            age = (now - setpoint.timestamp) & _U32
            if age > COMMANDER_WDT_TIMEOUT_SHUTDOWN:
                if self._enable_hl and self._hl is not None:
                    written = self._hl.get_setpoint(_copy(setpoint, setpoint.timestamp),
                                                    state, now, None)
                    if written is not None:
                        setpoint = written
                if not self._enable_hl or self._hl is None or self._hl.is_stopped():
                    setpoint = null_setpoint()
            elif age > COMMANDER_WDT_TIMEOUT_STABILIZE:
                self._priority = COMMANDER_PRIORITY_DISABLE
                setpoint = level_out(setpoint)
        self._last_state = state
        return setpoint

    def inactivity_time(self, now_ms: int) -> int:
        """``commanderGetInactivityTime()``: ms since the timestamp of the setpoint last handed
        out (uint32)."""
        return (_check_u32("now_ms", now_ms) - self._last_update) & _U32

    def tick(self, step: int, now_ms: int, state: object,
             motor_ratios: Sequence[int] = (0, 0, 0, 0)) -> tuple[Setpoint, bool]:
        """The setpoint path of one stabilizer tick, in the firmware's order (module docstring):
        returns the setpoint the controller gets and whether the motors may run (2021.06:
        always; its emergency stops are not modelled). ``step`` is ``stabilizerStep``,
        ``now_ms`` the tick count, ``motor_ratios`` the motor outputs set at the previous tick.
        """
        step = _check_u32("step", step)
        now = _check_u32("now_ms", now_ms)
        if not self._new:
            return self.get_setpoint(state, now), True
        supervisor = self.supervisor
        assert supervisor is not None
        can_fly = supervisor.can_fly
        hl = self._hl
        if hl is not None:
            hl.block(not can_fly)
            if can_fly:
                written = hl.get_setpoint(self._temp, state, now, step)
                if written is not None:
                    self._temp = written
                    self.set_setpoint(written, COMMANDER_PRIORITY_HIGHLEVEL, now)
        setpoint = self.get_setpoint(state, now)
        supervisor.update(setpoint, step, now, motor_ratios)
        return supervisor.override(setpoint), supervisor.motors_allowed
