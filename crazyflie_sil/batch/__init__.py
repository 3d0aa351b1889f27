"""Batch fast path: many independent flights of one plan stepped together (tuning, sweeps).

:func:`run_batch` is the entry point. Each flight has its own firmware parameters and noise
seed; plan, vehicle profile and firmware variant are shared. Every flight's summary equals
what the single-drone fast path gives for it::

    run_batch(cfg, plan, params, seeds)[i]  ⊇  run_fast(load_config(cfg.profile,
        cfg.firmware_variant, seeds[i], overrides=params[i], plan_gains=plan.gains),
        plan, None, record=False).to_dict()     (status, reason, flight_time, waypoints,
                                                 ticks, sim_time; exactly)

plus per-flight sweep metrics (``overshoot`` per waypoint, ``max_overshoot``,
``max_tilt_deg``, ``crash_reason``) and the inputs (``seed``, ``params``).

Four ways to fly a batch, all returning the same dicts (tested):

* :class:`~.compiled.CompiledEngine` (``engine="compiled"``, what ``"auto"`` picks when
  numba is installed and its checks pass) — :mod:`.kernel`, the fast path's loop as
  numba-compiled scalar code, 16 flights in lockstep per thread, one thread per core
  (2 cores: ~2.5-4x the vector engine at 1024 flights, ~20-30x at 64, ~40x the scalar
  core for a single flight);
* :class:`~.engine.BatchEngine` (``engine="vector"``) — numpy over the flights, in this
  process or, from 32 flights per core on, in persistent worker processes (:mod:`.pool`),
  which start numpy without its AVX-512 SVML kernels so that ``atan2``/``asin`` are the C
  library's at C speed (:mod:`.trig`); the reference and fallback;
* :mod:`.scalar` (``engine="scalar"``) — one flight after the other on the core objects;
  ``"auto"`` uses it without numba below :data:`SCALAR_BELOW` flights.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

from crazyflie_sil.config import RunConfig
from crazyflie_sil.flight.plan import FlightPlan

from .engine import BatchEngine, ProgressFn, check_seeds, flight_params

__all__ = ["ENGINES", "SCALAR_BELOW", "BatchEngine", "auto_workers", "compiled_available",
           "flight_params", "run_batch"]

ENGINES = ("auto", "compiled", "vector", "scalar")

MIN_FLIGHTS_PER_WORKER = 32
"""Below this a worker's start-up and the per-tick numpy overhead outweigh the parallelism."""
SCALAR_BELOW = 12
"""Fewer flights than this fly one by one on the scalar core (:mod:`.scalar`): the
vectorised engine's fixed ~250 µs of numpy calls per tick costs more than ~25 µs per
flight-tick of scalar Python there."""


_COMPILED: tuple[bool, str] | None = None


def compiled_available() -> tuple[bool, str]:
    """(usable, why not) for the compiled engine: numba importable, and the compiled C-library
    calls give :mod:`math`'s bits here (:func:`.compiled.kernel_trig_is_exact`). The first
    call imports numba and loads (or compiles) the kernel's check function."""
    global _COMPILED
    if _COMPILED is None:
        try:
            from .compiled import kernel_trig_is_exact
        except ImportError as exc:
            _COMPILED = (False, f"numba not importable ({exc})")
        else:
            _COMPILED = ((True, "") if kernel_trig_is_exact() else
                         (False, "compiled atan2/asin/sin/cos differ from math's here"))
    return _COMPILED


def auto_workers(n_flights: int) -> int:
    """Worker processes for a batch of ``n_flights`` when the caller does not say (0 = in
    this process): one per core, at most 8, each with at least
    :data:`MIN_FLIGHTS_PER_WORKER` flights."""
    cpus = os.cpu_count() or 1
    return min(cpus, 8, n_flights // MIN_FLIGHTS_PER_WORKER)


def run_batch(cfg: RunConfig, plan: FlightPlan, params: Sequence[Mapping[str, float]],
              seeds: Sequence[int], *, workers: int | None = None,
              progress: ProgressFn | None = None, chunk: int = 256,
              engine: str = "auto") -> list[dict[str, Any]]:
    """Fly ``len(seeds)`` flights of ``plan``; return one summary dict per flight, in order.

    ``cfg`` fixes profile, vehicle, sensing, firmware variant and gyro filter for the whole
    batch (its ``seed`` is ignored); ``params[i]`` overrides firmware parameters of flight i
    on top of the plan's gains and ``cfg.firmware_params``; ``seeds[i]`` is its noise seed.
    ``engine``: ``"compiled"``, ``"vector"``, ``"scalar"`` or ``"auto"`` (compiled when
    :func:`compiled_available`, else scalar below :data:`SCALAR_BELOW` flights and vector
    above); all give the same dicts. ``workers``: how many flights fly in parallel —
    compiled: threads (``None`` = one per core, 0 = one thread); vector: worker processes
    (``None`` = :func:`auto_workers`, 0 = in this process). ``progress(done, total, tick)``
    is called now and then. ``chunk``: the vector engine's noise chunk (ticks).
    Raises :class:`~crazyflie_sil.errors.ConfigError` for a bad parameter or seed, and
    RuntimeError for ``engine="compiled"`` when it is not available.
    """
    if engine not in ENGINES:
        raise ValueError(f"engine: must be one of {', '.join(map(repr, ENGINES))}, "
                         f"got {engine!r}")
    if len(params) != len(seeds):
        from crazyflie_sil.errors import ConfigError

        raise ConfigError("seeds", f"{len(seeds)} seeds for {len(params)} parameter sets")
    check_seeds(seeds)
    seeds = [int(s) for s in seeds]
    params = [dict(p) for p in params]
    # validate here, so that a bad name is a ConfigError, not a worker crash
    trees = [flight_params(cfg, plan, p) for p in params]
    if not seeds:
        return []
    if engine in ("auto", "compiled"):
        ok, why = compiled_available()
        if ok:
            from .compiled import CompiledEngine

            threads = None if workers is None else max(1, int(workers))
            return CompiledEngine(cfg, plan, params, seeds, threads=threads,
                                  trees=trees).run(progress)
        if engine == "compiled":
            raise RuntimeError(f"engine 'compiled' is not available: {why}")
    if engine == "scalar" or (engine == "auto" and len(seeds) < SCALAR_BELOW):
        from .scalar import run_scalar

        out = run_scalar(cfg, plan, params, seeds)
        if progress is not None:
            progress(len(seeds), len(seeds), max(r["ticks"] for r in out) - 1)
        return out
    n_workers = auto_workers(len(seeds)) if workers is None else int(workers)
    if n_workers <= 0:
        return BatchEngine(cfg, plan, params, seeds, chunk=chunk).run(progress)
    from .pool import get_pool, shutdown_pool

    pool = get_pool(n_workers)
    try:
        return pool.run(cfg, plan, params, seeds, chunk=chunk, progress=progress)
    except BaseException:
        shutdown_pool()  # a half-finished job would leave stale replies in the pipes
        raise
