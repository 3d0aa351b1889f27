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

Two ways to fly a batch, the project's two implementations of the per-tick maths, returning
the same dicts (tested):

* ``engine="compiled"`` — :mod:`.kernel` through :class:`~.compiled.CompiledEngine`: 16
  flights in lockstep as SIMD lanes per thread, one thread per core;
* ``engine="reference"`` — the reference core, flight after flight (``sim/fast.py``'s
  reference loop with the metrics probe of :mod:`.summaries`).

``"auto"`` takes the kernel when :func:`compiled_available`, else says once why not and
flies the reference.

A sequence plan's flights fly the same two ways: the kernel through
:class:`~.compiled_sequence.SequenceEngine` (lanes as for waypoint plans; each flight's
commands handed to its reference stabilizer between kernel calls), or the reference core,
one process per core (``workers``). Their summaries have no waypoints or overshoot but their
tracking metrics (``tracking_rms``, ``tracking_max``, ``tracked_ticks``:
:class:`~.summaries.TrackingProbe`), which ``sweep`` and ``tune`` minimise for them.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Mapping, Sequence
from typing import Any

from crazyflie_sil.config import RunConfig
from crazyflie_sil.flight.plan import FlightPlan
from crazyflie_sil.flight.sequence import SequencePlan

from .summaries import ProgressFn, check_seeds, flight_params, summary_metrics

__all__ = ["ENGINES", "compiled_available", "flight_params", "pick_engine", "run_batch"]

ENGINES = ("auto", "compiled", "reference")

_COMPILED: tuple[bool, str] | None = None
_WARNED = False


def compiled_available() -> tuple[bool, str]:
    """(usable, why not) for the compiled kernel: numba importable, and the compiled C-library
    calls and normals give :mod:`math`'s and numpy's bits here
    (:func:`.compiled.kernel_trig_is_exact`). The first call imports numba and loads (or
    compiles) the kernel's check functions."""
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


def pick_engine(engine: str) -> str:
    """``"compiled"`` or ``"reference"`` for ``engine`` (one of :data:`ENGINES`), for the fast
    path and the batch alike: ``"auto"`` takes the kernel when :func:`compiled_available`,
    else says once per process why not and takes the reference core. ValueError for an
    unknown name, RuntimeError for ``"compiled"`` when the kernel is not usable."""
    global _WARNED
    if engine not in ENGINES:
        raise ValueError(f"engine: must be one of {', '.join(map(repr, ENGINES))}, "
                         f"got {engine!r}")
    if engine == "reference":
        return engine
    ok, why = compiled_available()
    if ok:
        return "compiled"
    if engine == "compiled":
        raise RuntimeError(f"engine 'compiled' is not available: {why}")
    if not _WARNED:
        _WARNED = True
        print(f"crazyflie-sil: the compiled kernel is not usable here ({why}); "
              f"flying the reference core", file=sys.stderr)
    return "reference"


def run_batch(cfg: RunConfig, plan: FlightPlan | SequencePlan,
              params: Sequence[Mapping[str, float]],
              seeds: Sequence[int], *, workers: int | None = None,
              progress: ProgressFn | None = None,
              engine: str = "auto") -> list[dict[str, Any]]:
    """Fly ``len(seeds)`` flights of ``plan``; return one summary dict per flight, in order.

    ``cfg`` fixes profile, vehicle, sensing, firmware variant and gyro filter for the whole
    batch (its ``seed`` is ignored); ``params[i]`` overrides firmware parameters of flight i
    on top of the plan's gains and ``cfg.firmware_params``; ``seeds[i]`` is its noise seed.
    ``engine``: ``"compiled"``, ``"reference"`` or ``"auto"`` (module docstring); both give
    the same dicts. ``workers``: the compiled engine's threads, or a sequence plan's
    processes (``None`` = one per core).
    ``progress(done, total, tick)`` is called now and then. Raises
    :class:`~crazyflie_sil.errors.ConfigError` for a bad parameter or seed, and RuntimeError
    for ``engine="compiled"`` when it is not available.
    """
    if engine not in ENGINES:  # before the validation below, as pick_engine would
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
    if pick_engine(engine) == "compiled":
        from .compiled import CompiledEngine
        from .compiled_sequence import SequenceEngine

        threads = None if workers is None else max(1, int(workers))
        kind = SequenceEngine if isinstance(plan, SequencePlan) else CompiledEngine
        return kind(cfg, plan, params, seeds, threads=threads,  # type: ignore[arg-type]
                    trees=trees).run(progress)
    if isinstance(plan, SequencePlan):
        from .compiled import usable_cores

        n_proc = min(len(seeds), usable_cores() if workers is None else max(1, int(workers)))
        if n_proc > 1 and _spawn_works():
            return _fly_sequences_in_processes(cfg, plan, params, trees, seeds, n_proc,
                                               progress)
    fly = _fly_sequence if isinstance(plan, SequencePlan) else _fly_reference
    out = [fly(cfg, plan, p, t, s) for p, t, s in zip(params, trees, seeds, strict=True)]
    if progress is not None:
        progress(len(seeds), len(seeds), max(r["ticks"] for r in out) - 1)
    return out


def _fly_reference(cfg: RunConfig, plan: FlightPlan, overrides: dict[str, float],
                   tree: dict[str, float], seed: int) -> dict[str, Any]:
    """One flight's summary on the reference core (the kernel's dict, same fields)."""
    from crazyflie_sil.sim.fast import fly_reference

    from .summaries import MetricsProbe

    probe = MetricsProbe(plan, cfg.vehicle.dt)
    result = fly_reference(dataclasses.replace(cfg, seed=seed, firmware_params=tree), plan,
                           probe)
    out = {k: v for k, v in result.to_dict().items() if k != "bag"}
    out.update(seed=seed, params=dict(overrides),
               **summary_metrics(probe.overshoot, probe.xy2max,
                                 result.reason if result.status == "crashed" else None))
    return out


def _fly_sequence(cfg: RunConfig, plan: SequencePlan, overrides: dict[str, float],
                  tree: dict[str, float], seed: int) -> dict[str, Any]:
    """One sequence-plan flight's summary on the reference core: the fields of a waypoint
    flight's (no waypoints, no overshoot) plus its tracking metrics (``TrackingProbe``)."""
    from crazyflie_sil.sim.fast import fly_sequence

    from .summaries import TrackingProbe

    probe = TrackingProbe()
    result = fly_sequence(dataclasses.replace(cfg, seed=seed, firmware_params=tree), plan,
                          probe)
    out = {k: v for k, v in result.to_dict().items() if k != "bag"}
    out.update(seed=seed, params=dict(overrides),
               **summary_metrics((), probe.xy2max,
                                 result.reason if result.status == "crashed" else None),
               **probe.metrics())
    return out


def _spawn_works() -> bool:
    """A spawned worker re-imports ``__main__`` from its file: a program read from stdin has
    none to re-import, so its flights stay in this process."""
    import os

    main_file = getattr(sys.modules.get("__main__"), "__file__", None)
    return main_file is None or os.path.exists(main_file)


def _quiet_worker() -> None:
    """A flying worker ignores SIGINT/SIGTERM: the parent decides (between two flights)."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _fly_sequences_in_processes(cfg: RunConfig, plan: SequencePlan,
                                params: list[dict[str, float]], trees: list[dict[str, float]],
                                seeds: list[int], n_proc: int,
                                progress: ProgressFn | None) -> list[dict[str, Any]]:
    """A sequence plan's flights on ``n_proc`` processes (the reference core holds the GIL,
    so threads would not help), in order; the same dicts as one by one. A signal is seen
    between two finished flights (``interrupts.check``): the flights not started are
    cancelled and the :class:`~crazyflie_sil.interrupts.Interrupted` goes on."""
    import concurrent.futures as cf
    import multiprocessing as mp

    from crazyflie_sil.interrupts import check

    pool = cf.ProcessPoolExecutor(n_proc, mp_context=mp.get_context("spawn"),
                                  initializer=_quiet_worker)
    try:
        futures = [pool.submit(_fly_sequence, cfg, plan, p, t, s)
                   for p, t, s in zip(params, trees, seeds, strict=True)]
        pending = set(futures)
        while pending:
            done, pending = cf.wait(pending, timeout=0.2, return_when=cf.FIRST_COMPLETED)
            check()
            if progress is not None and done:
                tick = max(f.result()["ticks"] for f in done) - 1
                progress(len(futures) - len(pending), len(futures), tick)
        return [f.result() for f in futures]
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    finally:
        pool.shutdown(wait=True)
