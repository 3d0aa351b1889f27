"""SIGINT and SIGTERM on the in-process paths: the run stops at the next tick, its bag is
closed and its summary kept, however many signals follow.

Why: by default SIGTERM kills the process where it stands (no MCAP footer, no
``metadata.yaml``, no ``summary.json``), and a second Ctrl-C while the bag is being closed
interrupts the close itself. An exception raised straight from a signal handler could also
land in the middle of writing a chunk. So inside :func:`catch_interrupts` a signal only
records itself; the flying loops call :func:`check` at safe points (every tick of the
reference loop, every kernel call of the recorded kernel flight), which raises
:class:`Interrupted` — a ``KeyboardInterrupt``, so code that handles Ctrl-C handles it —
after the first signal. The fast path closes its bag with the ``interrupted`` result and
attaches that result to the exception; the command line prints it, writes
``summary.json`` and exits 130 (SIGINT) or 143 (SIGTERM). A signal that arrives outside
any loop is raised when the ``with`` block ends.

No ROS import (the node graph has its own handling, ``nodes.base.Signals``).
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from typing import Any

__all__ = ["Interrupted", "catch_interrupts", "check", "exit_code_for"]

_received: list[str] = []
"""Names of the signals caught by the active :func:`catch_interrupts`, in order."""


class Interrupted(KeyboardInterrupt):
    """A SIGINT or SIGTERM ended the run; ``result`` is what was flown (if the run got as
    far as making one)."""

    def __init__(self, signame: str = "SIGINT") -> None:
        super().__init__(f"{signame} received")
        self.signame = signame
        self.result: Any = None

    @property
    def exit_code(self) -> int:
        return exit_code_for(self.signame)


def exit_code_for(reason: str) -> int:
    """128 + the signal number: 143 for a SIGTERM, 130 otherwise (SIGINT, Ctrl-C)."""
    return 128 + (signal.SIGTERM if "SIGTERM" in reason else signal.SIGINT)


def check() -> None:
    """Raise :class:`Interrupted` if a signal has arrived (a safe point of a loop; costs a
    list test)."""
    if _received:
        raise Interrupted(_received[0])


@contextlib.contextmanager
def catch_interrupts(exiting: bool = False) -> Iterator[list[str]]:
    """SIGINT/SIGTERM are recorded for :func:`check` (main thread; elsewhere a no-op).
    Yields the names of the signals received, in order. ``exiting``: the process ends after
    an interrupted block (the command line), so signals stay ignored after it instead of
    getting their old handlers back (a second Ctrl-C just after the first must not turn
    exit 130 into a death by SIGINT)."""
    if threading.current_thread() is not threading.main_thread():
        yield []
        return

    def on_signal(signum: int, _frame: object) -> None:
        _received.append(signal.Signals(signum).name)

    _received.clear()
    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    interrupted = False
    try:
        yield _received
    except Interrupted:
        interrupted = True
        raise
    finally:
        received = bool(_received)
        for s, handler in old.items():
            signal.signal(s, signal.SIG_IGN if exiting and received else handler)
        first = _received[0] if _received else ""
        _received.clear()
    if first and not interrupted:  # a signal no loop saw: raised now
        raise Interrupted(first)
