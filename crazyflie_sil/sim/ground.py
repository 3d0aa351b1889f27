"""A sequence plan's radio link, both ends: the ground station's timed commands and the
drone's side that hands each to the firmware's stabilizer at its millisecond.

Why in two halves: on the fast path both live in one loop; in the node graph the ground
station is the commander node and the drone the controller node, with the commands
travelling between them on ``commands`` (one message per position tick). Both paths use
these two classes, so a command reaches the stabilizer between the same two firmware ticks
on each, and the flights are bit-identical.

**Sequence-plan time.** Plan time 0 is firmware time :data:`BOOT_MS` (3000 ms: plant tick
``3000 ms / dt``, simulated t = 3 s): the vehicle sits on the ground, motors off (the boot
null setpoint), for 3 s before the first step, on both firmware variants. Why: on 2021.06
the high-level commander reaches the controller only after 2000 ms of firmware time (the
boot setpoint's watchdog, ``firmware/stabilizer.py``), so a takeoff sent earlier would fly
from there with its plan already under way; one delay for both variants keeps their flights
comparable. A command at plan time ``t`` (a multiple of 10 ms) is due at firmware
millisecond ``ms = BOOT_MS + 1000 t`` and handed over with ``now_ms = ms`` — between
firmware ticks ``ms`` and ``ms + 1``, i.e. before the plant tick that starts with firmware
tick ``ms + 1``. The ground station sends it one position tick ahead: on the position tick
whose last firmware tick is ``ms`` (:meth:`GroundStation.due`). The flight ends:

* ``complete`` on the plant tick at simulated ``BOOT_MS + 1000 end_time(plan)`` ms
  (:attr:`SequenceClock.complete_tick`, the one whose firmware ticks follow that
  millisecond: the end's commands, e.g. a final ``stop``, were handed over before it, and
  it ran), flight time ``flight_time(plan)`` — from the first command to the plan's end,
  not from t = 0 (the boot delay is not flight time);
* ``crashed`` on the plant's crash rules, ``timeout`` once simulated time passes
  ``BOOT_MS + timeout`` (:attr:`SequenceClock.max_tick`: the plan's timeout counts from
  plan time 0, like its steps), by :func:`~crazyflie_sil.flight.status.end_of_flight` as
  for waypoint plans.
"""

from __future__ import annotations

import json
from collections import deque
from dataclasses import dataclass
from typing import Any

from crazyflie_sil.firmware.controller import POSITION_DIVIDER, RATE_MAIN_LOOP
from crazyflie_sil.firmware.stabilizer import Stabilizer
from crazyflie_sil.flight.sequence import SequencePlan, commands, end_time, flight_time
from crazyflie_sil.flight.status import Status, last_tick
from crazyflie_sil.sim.timing import timing

__all__ = ["BOOT_MS", "COMMAND_TICK", "GroundStation", "Sent", "SequenceClock", "Uplink",
           "status_text"]

BOOT_MS = 3000
"""Firmware time (ms, the stabilizer's tick count) of a sequence plan's t = 0 (module
docstring): the same boot delay on both firmware variants, past 2021.06's 2000 ms."""
COMMAND_TICK = POSITION_DIVIDER / RATE_MAIN_LOOP
"""s: the ground station's command tick for sequence plans, the position tick period
(10 ms, the firmware's 100 Hz high-level commander / position rate)."""


@dataclass(frozen=True)
class Sent:
    """One command on its way to the drone: due at firmware millisecond ``ms``."""

    ms: int
    plan_t: float | None  # None: not a plan's (a user's command)
    name: str
    args: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        return {"ms": self.ms, "plan_t": self.plan_t, "name": self.name, "args": self.args}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Sent:
        """The inverse of :meth:`to_dict` (a ``commands`` message's entry); KeyError or
        TypeError for a malformed one."""
        args = d["args"]
        if not isinstance(args, dict):
            raise TypeError("args: must be a mapping")
        plan_t = d.get("plan_t")
        return cls(int(d["ms"]), None if plan_t is None else float(plan_t), str(d["name"]),
                   args)


@dataclass(frozen=True)
class SequenceClock:
    """The ticks that end a sequence plan's flight, and its flight time (module docstring)."""

    complete_tick: int
    max_tick: int
    first_ms: int | None
    flight_time: float
    dt: float

    @classmethod
    def of(cls, plan: SequencePlan, dt: float) -> SequenceClock:
        n = timing(dt).firmware_per_plant
        end_ms = BOOT_MS + round(end_time(plan, COMMAND_TICK) / COMMAND_TICK) * POSITION_DIVIDER
        queue = commands(plan, COMMAND_TICK)
        first = _ms_of(queue[0].t) if queue else None
        return cls(complete_tick=end_ms // n,
                   max_tick=last_tick(BOOT_MS / RATE_MAIN_LOOP + plan.timeout, dt),
                   first_ms=first, flight_time=flight_time(plan, COMMAND_TICK), dt=dt)

    def started(self, k: int) -> bool:
        """True once the first command has been handed over, in plant tick ``k`` or before."""
        n = timing(self.dt).firmware_per_plant
        return self.first_ms is not None and self.first_ms <= n * k + n - 1

    def flight_time_at(self, status: str, k: int) -> float | None:
        """The flight time of a flight that ended with ``status`` at plant tick ``k``: the
        plan's if complete, else from the first command to ``k`` (None if none was sent)."""
        if status == Status.COMPLETE:
            return self.flight_time
        if self.started(k):
            assert self.first_ms is not None
            return k * self.dt - self.first_ms / RATE_MAIN_LOOP
        return None


def _ms_of(plan_t: float) -> int:
    return BOOT_MS + round(plan_t / COMMAND_TICK) * POSITION_DIVIDER


class GroundStation:
    """The ground side: the plan's commands (``flight.sequence.commands``), by the firmware
    millisecond each is due."""

    __slots__ = ("queue", "_i", "_n")

    def __init__(self, plan: SequencePlan, dt: float) -> None:
        # the arguments as they travel in a ``commands`` message (JSON: lists, not tuples),
        # so that every path hands the stabilizer the same values
        self.queue = [Sent(_ms_of(c.t), c.t, c.name, json.loads(json.dumps(dict(c.kwargs))))
                      for c in commands(plan, COMMAND_TICK)]
        self._i = 0
        self._n = timing(dt).firmware_per_plant

    def due(self, k: int) -> list[Sent]:
        """What the ground station sends on position tick ``k``: the commands due by its
        last firmware tick (handed over just after it, in tick ``k + 1``)."""
        last_ms = self._n * (k + 1)
        queue, i = self.queue, self._i
        j = i
        while j < len(queue) and queue[j].ms <= last_ms:
            j += 1
        self._i = j
        return queue[i:j]

    @property
    def sent(self) -> int:
        """Commands sent so far."""
        return self._i


class Uplink:
    """The drone's side: commands received, each handed to the stabilizer at its millisecond
    (``ground(now_ms)`` of :meth:`~crazyflie_sil.sim.onboard.OnboardStabilizer.step`); the
    drone's answers (its event log) become ``events`` lines, handed on by :meth:`drain`."""

    __slots__ = ("stabilizer", "_queue", "_texts", "handed")

    def __init__(self, stabilizer: Stabilizer) -> None:
        self.stabilizer = stabilizer
        self._queue: deque[Sent] = deque()
        self._texts: list[str] = []
        self.handed = 0

    def receive(self, sent: list[Sent]) -> None:
        self._queue.extend(sent)

    def __call__(self, now_ms: int) -> None:
        queue, stab = self._queue, self.stabilizer
        while queue and queue[0].ms <= now_ms:
            cmd = queue.popleft()
            self.handed += 1
            error = ""
            try:
                stab.command(cmd.name, cmd.args, now_ms=now_ms)
            except ValueError as exc:
                error = str(exc)  # refused by the drone's argument checks
            planner = stab.planner.state.name.lower()
            events = stab.drain_events()
            if not events:  # refused before the firmware could log it (a bad name)
                self._texts.append(_event_text(now_ms, cmd, cmd.name, False, error, planner))
            for ev in events:
                self._texts.append(_event_text(now_ms, cmd, ev.name, ev.accepted, ev.reason,
                                               planner))

    def drain(self) -> list[str]:
        texts, self._texts = self._texts, []
        return texts


def _event_text(now_ms: int, cmd: Sent, name: str, accepted: bool, reason: str,
                planner: str) -> str:
    return json.dumps({"t": round(now_ms / RATE_MAIN_LOOP, 6), "plan_t": cmd.plan_t,
                       "command": name, "args": cmd.args, "accepted": accepted,
                       "reason": reason, "planner": planner})


def status_text(status: Status | str, t: float) -> str:
    """A sequence plan's ``flight_status`` line: its end, ``{"status", "t"}``."""
    return json.dumps({"status": Status(status).value, "t": round(t, 6)})
