"""A ROS domain of one's own: every run's node graph is isolated from every other's.

Two graphs in one DDS domain on one machine see each other's topics: a second ``fly``
started beside a first one would drive the first one's drone (its controller's motor
commands reach the other plant) and record the other run's odometry. So each run claims a
free domain id for as long as it flies, from a pool arbitrated by lock files that every run
of this package (``fly`` in any mode, the test suite, benchmarks) takes from: an id is held
by an exclusive ``flock`` on ``<tmp>/crazyflie_sil_domains/<id>.lock``, released when the run
ends or its process dies. A user who wants to join a graph on purpose (their own rclpy node,
a second tool) passes the run's domain explicitly (``fly --domain N``, ``ROS_DOMAIN_ID=N``).

No ROS import: the launcher claims the id before any node process starts.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from collections.abc import Iterator
from pathlib import Path

__all__ = ["DOMAIN_POOL", "MAX_DOMAIN_ID", "check_domain", "claim_domain"]

DOMAIN_POOL = range(10, 100)
"""Domain ids claimed through the lock files. 0 (ROS's default) and ids outside the pool are
never taken, so a user's own graphs there are left alone; the test suite's unlocked default
(``test/conftest.py``) is in 100–199."""
MAX_DOMAIN_ID = 232
"""Fast DDS's port mapping (7400 + 250·id + …) fits 16 bits up to id 232."""

_LOCK_DIR = Path(os.environ.get("TMPDIR", "/tmp")) / "crazyflie_sil_domains"
_calls = 0


def check_domain(value: int, field: str = "--domain") -> int:
    """A domain id given by the user: an integer 0 … 232, else ValueError naming ``field``."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ValueError(f"{field}: must be an integer 0 … {MAX_DOMAIN_ID}, got {value!r}")
    if not 0 <= value <= MAX_DOMAIN_ID:
        raise ValueError(f"{field}: must be 0 … {MAX_DOMAIN_ID}, got {value}")
    return value


@contextlib.contextmanager
def claim_domain(start: int | None = None) -> Iterator[int]:
    """A domain id of :data:`DOMAIN_POOL` that no other run holds, for the ``with`` block.

    Consecutive claims of one process start at different ids (late DDS traffic of a run
    that just ended cannot reach the next one); ``start`` picks the first id tried.
    """
    global _calls
    _LOCK_DIR.mkdir(parents=True, exist_ok=True)
    n = len(DOMAIN_POOL)
    _calls += 1
    first = (os.getpid() * 7 + _calls if start is None else start) % n
    for i in range(n):
        domain = DOMAIN_POOL[(first + i) % n]
        f = open(_LOCK_DIR / f"{domain}.lock", "w")  # noqa: SIM115 - held while yielding
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        try:
            yield domain
        finally:
            fcntl.flock(f, fcntl.LOCK_UN)
            f.close()
        return
    raise RuntimeError(f"no free ROS domain id in {DOMAIN_POOL.start}…{DOMAIN_POOL.stop - 1}: "
                       f"{n} runs of crazyflie_sil are flying on this machine")
