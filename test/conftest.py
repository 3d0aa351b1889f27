"""Test-wide settings: DDS confined to this machine before anything can import rclpy."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
os.environ.setdefault("FASTDDS_DEFAULT_PROFILES_FILE",
                      str(ROOT / "config" / "dds" / "fastdds_localhost.xml"))
os.environ.setdefault("ROS_DOMAIN_ID", str(100 + os.getpid() % 100))
os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
sys.path.insert(0, str(ROOT))


def _remove_stale_fastdds_shm() -> int:
    """Delete Fast DDS shared-memory files no live process has open or mapped.

    A killed DDS process leaves its segments and port files in /dev/shm (design.md §8); a
    later run that lands on the same domain and port can then receive the dead run's last
    buffered messages. Only files that no process references are removed, so a concurrent
    run is never disturbed.
    """
    shm = Path("/dev/shm")
    stale = {p for pattern in ("fastdds_*", "sem.fastdds_*") for p in shm.glob(pattern)
             if p.is_file()}
    if not stale:
        return 0
    in_use: set[str] = set()
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            for line in (proc / "maps").read_text().splitlines():
                if "/dev/shm/" in line and "fastdds_" in line:
                    in_use.add(line.split()[-1])
            for fd in (proc / "fd").iterdir():
                target = os.readlink(fd)
                if target.startswith("/dev/shm/") and "fastdds_" in target:
                    in_use.add(target)
        except OSError:
            continue
    removed = 0
    for p in stale:
        if str(p) not in in_use:
            try:
                p.unlink()
                removed += 1
            except OSError:
                pass
    return removed


def pytest_sessionstart(session) -> None:  # noqa: ARG001 - pytest hook signature
    _remove_stale_fastdds_shm()


def pytest_sessionfinish(session, exitstatus) -> None:  # noqa: ARG001
    _remove_stale_fastdds_shm()


def pytest_collection_modifyitems(config, items) -> None:  # noqa: ARG001 - pytest hook
    """A ``slow`` test belongs to the outer loop with the graph: marked ``graph`` too, so the
    inner loop ``-m "not graph"`` leaves it out (and ``-m "not slow"`` still works alone)."""
    for item in items:
        if item.get_closest_marker("slow") is not None:
            item.add_marker(pytest.mark.graph)
