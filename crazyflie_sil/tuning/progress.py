"""A plain-text progress bar on stderr (no dependency, no ANSI codes).

On a terminal the bar redraws in place with ``\\r``; otherwise (a log file, a test's
captured stderr) it prints a line only every 10 %, so logs stay short.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["ProgressBar"]


class ProgressBar:
    """``bar(done, total, tick)`` — the signature of the batch's progress callback."""

    def __init__(self, label: str, stream: TextIO | None = None, width: int = 30,
                 dt: float = 0.002) -> None:
        self.label = label
        self.stream = stream or sys.stderr
        self.width = width
        self.dt = dt
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.t0 = time.perf_counter()
        self._last_decile = -1
        self._closed = False

    def __call__(self, done: int, total: int, tick: int) -> None:
        frac = done / total if total else 1.0
        decile = int(frac * 10)
        if not self.tty and decile == self._last_decile:
            return
        self._last_decile = decile
        fill = int(round(frac * self.width))
        wall = time.perf_counter() - self.t0
        text = (f"{self.label} [{'#' * fill}{'.' * (self.width - fill)}] "
                f"{done}/{total} flights done, t = {tick * self.dt:6.2f} s sim, "
                f"{wall:6.1f} s wall")
        if self.tty:
            self.stream.write("\r" + text)
            if done >= total:
                self.stream.write("\n")
                self._closed = True
        else:
            self.stream.write(text + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.tty and not self._closed:
            self.stream.write("\n")
            self.stream.flush()
            self._closed = True
