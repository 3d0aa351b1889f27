"""Persistent worker processes for :func:`~crazyflie_sil.batch.run_batch`.

Why persistent: starting a Python with numpy and this package costs ~0.5 s, and the tuner
runs one batch per optimiser generation, so the workers are started once and reused
(:func:`get_pool`), and stopped at interpreter exit.

Flights are independent, so splitting a batch into contiguous slices, one per worker, and
concatenating the results gives exactly the summaries of one big batch (the engine's result
for a flight depends only on that flight's config, plan, parameters and seed).

Each worker is started with ``NPY_DISABLE_CPU_FEATURES`` naming numpy's AVX-512 dispatch
targets (from ``numpy._core._multiarray_umath.__cpu_dispatch__``), so that its
``np.arctan2``/``np.arcsin`` are the C library's (exact and fast; :mod:`.trig`). The
parent's own numpy is untouched.
"""

from __future__ import annotations

import atexit
import os
import queue
import subprocess
import sys
import threading
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from crazyflie_sil.config import RunConfig
from crazyflie_sil.flight.plan import FlightPlan

from .engine import ProgressFn
from .worker import recv, send

__all__ = ["WorkerPool", "get_pool", "shutdown_pool", "worker_env"]


def _avx512_targets() -> list[str]:
    try:
        from numpy._core import _multiarray_umath as mu  # numpy >= 2
    except ImportError:  # pragma: no cover - numpy 1.x
        from numpy.core import _multiarray_umath as mu  # type: ignore[no-redef]
    targets = list(getattr(mu, "__cpu_dispatch__", []))
    return [t for t in targets if "AVX512" in t or t == "X86_V4"]


def worker_env() -> dict[str, str]:
    """The environment of a worker: this one, plus the numpy dispatch switch and a
    PYTHONPATH that finds this package even when it is not installed."""
    env = dict(os.environ)
    disable = _avx512_targets()
    if disable:
        env["NPY_DISABLE_CPU_FEATURES"] = " ".join(disable)
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH")
                                else "")
    return env


class _Worker:
    def __init__(self, env: dict[str, str]) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "crazyflie_sil.batch.worker"], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, env=env)
        self.inbox: queue.Queue[Any] = queue.Queue()
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()
        self.exact_ufuncs: tuple[str, ...] = ()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        while True:
            msg = recv(self.proc.stdout)
            self.inbox.put(msg)
            if msg is None:
                return

    def send(self, msg: Any) -> None:
        assert self.proc.stdin is not None
        send(self.proc.stdin, msg)

    def close(self) -> None:
        try:
            self.send(("exit",))
            assert self.proc.stdin is not None
            self.proc.stdin.close()
        except (BrokenPipeError, OSError, ValueError):
            pass
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


class WorkerPool:
    """``size`` worker processes; :meth:`run` spreads one batch over them."""

    def __init__(self, size: int) -> None:
        if size < 1:
            raise ValueError(f"workers: must be >= 1, got {size}")
        env = worker_env()
        self.workers = [_Worker(env) for _ in range(size)]
        self._job = 0
        self.last_cpu: list[float] = []
        """CPU seconds each worker spent on the last :meth:`run` (for benchmarks: on a
        loaded machine wall time says little, CPU time per worker says what one idle core
        each would take)."""
        for w in self.workers:
            msg = w.inbox.get()
            if msg is None or msg[0] != "ready":
                self.close()
                raise RuntimeError("batch worker failed to start (see its stderr above)")
            w.exact_ufuncs = tuple(msg[1])

    @property
    def size(self) -> int:
        return len(self.workers)

    def run(self, cfg: RunConfig, plan: FlightPlan, params: Sequence[dict[str, float]],
            seeds: Sequence[int], chunk: int = 256, progress: ProgressFn | None = None,
            progress_every: int = 250, engine: str = "vector", noise: str | None = None
            ) -> list[dict[str, Any]]:
        """The flights in contiguous slices, one per worker, on ``engine`` (``"vector"``:
        :class:`~.engine.BatchEngine` with ``chunk``; ``"compiled"``:
        :class:`~.compiled.CompiledEngine`, one thread, ``noise`` (None: its default))."""
        n = len(seeds)
        size = min(self.size, max(1, n))
        bounds = [round(i * n / size) for i in range(size + 1)]
        jobs = {}
        for i in range(size):
            lo, hi = bounds[i], bounds[i + 1]
            self._job += 1
            jobs[self._job] = (i, lo, hi)
            self.workers[i].send(("run", self._job, cfg, plan, list(params[lo:hi]),
                                  list(seeds[lo:hi]), chunk, progress_every if progress else 0,
                                  engine, noise))
        results: dict[int, list[dict[str, Any]]] = {}
        cpu: dict[int, float] = {}
        done = dict.fromkeys(jobs, 0)
        ticks = dict.fromkeys(jobs, 0)
        pending = set(jobs)
        error = None
        while pending:
            for job in list(pending):
                w = self.workers[jobs[job][0]]
                try:
                    msg = w.inbox.get(timeout=0.05)
                except queue.Empty:
                    continue
                if msg is None:
                    error = error or RuntimeError("batch worker died (see its stderr above)")
                    pending.discard(job)
                elif msg[0] == "progress":
                    done[job], ticks[job] = msg[2], msg[4]
                    if progress is not None:
                        progress(sum(done.values()), n, max(ticks.values()))
                elif msg[0] == "result":
                    results[job] = msg[2]
                    cpu[job] = msg[3]
                    pending.discard(job)
                elif msg[0] == "error":
                    error = error or RuntimeError(f"batch worker failed:\n{msg[2]}")
                    pending.discard(job)
        if error is not None:
            raise error
        self.last_cpu = [cpu[j] for j in sorted(jobs, key=lambda j: jobs[j][1])]
        if progress is not None:
            progress(n, n, max(ticks.values(), default=0))
        out: list[dict[str, Any]] = []
        for job in sorted(jobs, key=lambda j: jobs[j][1]):
            out.extend(results[job])
        return out

    def close(self) -> None:
        for w in self.workers:
            w.close()
        self.workers = []


_POOL: WorkerPool | None = None
_LOCK = threading.Lock()


def get_pool(size: int) -> WorkerPool:
    """A pool of ``size`` workers, reused between calls (restarted if the size changes)."""
    global _POOL
    with _LOCK:
        if _POOL is not None and (_POOL.size != size or any(
                w.proc.poll() is not None for w in _POOL.workers)):
            _POOL.close()
            _POOL = None
        if _POOL is None:
            _POOL = WorkerPool(size)
        return _POOL


def shutdown_pool() -> None:
    """Stop the shared workers (also done at interpreter exit)."""
    global _POOL
    with _LOCK:
        if _POOL is not None:
            _POOL.close()
            _POOL = None


atexit.register(shutdown_pool)
