"""A flight's status, and the one rule that says when a flight ends.

Why one module: the fast path, the compiled kernel's summary, the plant and commander nodes,
the launcher, the recorder and the analysis all name a flight's status, and those names are
in bags, ``summary.json`` and messages, so they must agree; and they must agree on *when* a
flight ends, so that every path ends the same flight on the same tick with the same reason.

:class:`Status` is a ``str`` enum: a member equals, prints and serialises (JSON) as its
value, so ``status == "complete"`` and the recorded strings stay what they were. Its
:attr:`~Status.code` is the integer the numba kernel stores (it cannot hold strings).
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import Enum
from typing import Any, NamedTuple


class Status(str, Enum):
    """Every status a flight, a run or a recorded bag can have."""

    # the commander's states; the first five in kernel code order (0..4)
    WAITING = "waiting"
    """Before the commander's first setpoint."""
    FLYING = "flying"
    COMPLETE = "complete"
    """Every waypoint reached and held."""
    CRASHED = "crashed"
    """The plant left the bounding box, tilted past 90° or went non-finite."""
    TIMEOUT = "timeout"
    """The plan's ``timeout`` (simulated seconds) passed before it was complete."""
    # how a run ends besides the flight's own end
    INTERRUPTED = "interrupted"
    """SIGINT/SIGTERM stopped the run."""
    STALLED = "stalled"
    """The plant's end cause when an input stopped arriving (wall clock); the flight's
    status is then ``timeout`` (:func:`status_of_cause`)."""
    ABORTED = "aborted"
    """The run stopped without an end of flight (an error in the loop, a recorder that saw
    no end)."""
    # what the analysis can tell from a bag
    INCOMPLETE = "incomplete"
    """A bag or replay without an end of flight."""
    UNKNOWN = "unknown"
    """A recording with nothing to tell the status from."""

    def __str__(self) -> str:
        return self.value

    def __format__(self, spec: str) -> str:
        return format(self.value, spec)

    @property
    def code(self) -> int:
        """The kernel's integer for this status (definition order: WAITING = 0 …)."""
        return _MEMBERS.index(self)

    @classmethod
    def of_code(cls, code: int) -> Status:
        """The status of a kernel code."""
        return _MEMBERS[int(code)]

    @property
    def ends_flight(self) -> bool:
        """True for the commander's end states: complete, crashed, timeout."""
        return self in FLIGHT_ENDS


_MEMBERS: tuple[Status, ...] = tuple(Status)
FLIGHT_ENDS = (Status.COMPLETE, Status.CRASHED, Status.TIMEOUT)
"""The statuses that end a flight (the commander's ``done``)."""

_STATUS_OF_CAUSE = {Status.COMPLETE: Status.COMPLETE, Status.CRASHED: Status.CRASHED,
                    Status.TIMEOUT: Status.TIMEOUT, Status.STALLED: Status.TIMEOUT,
                    Status.INTERRUPTED: Status.INTERRUPTED}


def status_of_cause(cause: str, unknown: str | None = None) -> str:
    """The flight status a plant's end cause (``plant/status``) means: a stalled input ends
    the flight as ``timeout``; complete, crashed, timeout and interrupted are themselves.
    Any other cause gives ``unknown`` (default: the cause unchanged, shown as it came)."""
    try:
        return _STATUS_OF_CAUSE[Status(cause)]
    except (ValueError, KeyError):
        return str(cause) if unknown is None else unknown


def run_status(result: Mapping[str, Any] | None, end: Mapping[str, Any] | None,
               no_end: Status = Status.ABORTED) -> str:
    """A node graph's run status (the launcher's and the recorder's): the commander's
    ``flight_result`` status, else what the plant's ``ended`` cause means, else ``no_end``."""
    if result:
        return str(result.get("status"))
    if end:
        return status_of_cause(str(end.get("cause")))
    return no_end.value


class FlightEnd(NamedTuple):
    """How a flight ended: the status and the reason shown to the user ("" if complete)."""

    status: Status
    reason: str


def last_tick(timeout_s: float, dt: float) -> int:
    """The last plant tick of a plan with ``timeout_s`` at plant step ``dt``."""
    return int(round(timeout_s / dt))


def timeout_reason(timeout_s: float) -> str:
    """The reason of a ``timeout`` end, as every path words it."""
    return f"plan not complete after timeout {timeout_s:g} s"


def end_of_flight(k: int, max_tick: int, complete: bool, crashed: str,
                  timeout_s: float) -> FlightEnd | None:
    """The end-of-flight rule at plant tick ``k``; None while the flight goes on.

    Asked twice per tick, with the same ``k`` (design.md §5's order, the same on every path):
    after the controller answered tick ``k`` (``crashed=""``, the plant has not moved) — the
    commander ``complete`` ends it, else ``k >= max_tick`` (:func:`last_tick`) ends it as
    ``timeout``, and the plant does not step; then after the plant's step out of tick ``k``,
    with ``crashed`` = the plant's crash reason (``Plant.crashed``): a crash ends the flight
    at tick ``k + 1``, the state the plant reached (nothing reads that state). A crash is
    checked first because it is what the plant reports when it is set.
    """
    if crashed:
        return FlightEnd(Status.CRASHED, crashed)
    if complete:
        return FlightEnd(Status.COMPLETE, "")
    if k >= max_tick:
        return FlightEnd(Status.TIMEOUT, timeout_reason(timeout_s))
    return None
