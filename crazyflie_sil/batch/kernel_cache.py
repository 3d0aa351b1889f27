"""Keeps numba's cache of the compiled kernel in step with every source it was compiled from.

Why: numba keys a cached function on its own source file alone (its modification time and
size), but the kernel's functions compile in code and constants of other modules — the
trajectory evaluation into the commander stage, both into the flight loop, the plant's drag
function, the status and crash codes, the tick dividers. An edit to one of those leaves the
others' cached machine code as it was: a flight on stale code, silently. So the first import
of a kernel module hashes all of those sources and, when the hash differs from the one
stamped beside the cache, deletes the kernel modules' cache files (numba then compiles
afresh, once) and stamps the new hash.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

__all__ = ["SOURCES", "cache_dir", "ensure_fresh_cache", "sources_digest"]

_PACKAGE = Path(__file__).resolve().parent.parent
SOURCES = ("batch/kernel_layout.py", "batch/kernel_traj.py", "batch/kernel_commander.py",
           "batch/kernel.py", "batch/summaries.py", "model/rigid_body.py",
           "flight/status.py", "sim/timing.py")
"""The files (under ``crazyflie_sil/``) whose code or constants the kernel compiles in."""
KERNEL_MODULES = ("kernel_traj", "kernel_commander", "kernel")
"""The modules whose numba cache files go together (``batch/``)."""
_STAMP = "crazyflie_sil-kernel.sha256"


def sources_digest() -> str:
    h = hashlib.sha256()
    for rel in SOURCES:
        h.update(rel.encode())
        h.update((_PACKAGE / rel).read_bytes())
    return h.hexdigest()


def _probe() -> None:  # a function of this package, for numba's cache locators
    pass


def cache_dir(module: str = "kernel") -> Path | None:
    """Where numba keeps ``batch/<module>.py``'s cache (its own locators, in its order:
    ``NUMBA_CACHE_DIR``, beside the source, the user's cache directory); None if numba
    finds none or its internals have moved."""
    from numba.core import caching

    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    if impl is None:  # pragma: no cover - another numba layout: nothing to keep fresh
        return None
    source = str(_PACKAGE / "batch" / f"{module}.py")
    for cls in impl._locator_classes:
        try:
            locator = cls.from_function(_probe, source)
        except Exception:  # pragma: no cover - a locator that does not apply here
            continue
        if locator is not None:
            return Path(locator.get_cache_path())
    return None  # pragma: no cover


def ensure_fresh_cache() -> bool:
    """Delete the kernel modules' numba cache files if any source changed since they were
    made; True if it deleted (or found nothing stamped yet)."""
    want = sources_digest()
    dirs = {d for d in (cache_dir(m) for m in KERNEL_MODULES) if d is not None}
    stale = False
    for d in dirs:
        stamp = d / _STAMP
        try:
            if stamp.read_text() == want:
                continue
        except OSError:
            pass
        stale = True
        for module in KERNEL_MODULES:
            for f in list(d.glob(f"{module}.*.nbi")) + list(d.glob(f"{module}.*.nbc")):
                try:
                    f.unlink()
                except OSError:
                    pass
        try:
            d.mkdir(parents=True, exist_ok=True)
            stamp.write_text(want)
        except OSError:  # a read-only cache: numba cannot write there either
            pass
    return stale


ensure_fresh_cache()
