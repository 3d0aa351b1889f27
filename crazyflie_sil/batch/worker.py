"""Batch worker process: ``python -m crazyflie_sil.batch.worker`` (started by :mod:`.pool`).

Why a separate process rather than a thread: the batch loop is CPython-bound (hundreds of
numpy calls per tick), so only processes use more than one core; and a fresh process can
start numpy with its AVX-512 dispatch disabled, which makes ``np.arctan2``/``np.arcsin``
call the C library — the exact values :mod:`math` gives — at C-loop speed (see
:mod:`.trig`). Whether that worked is checked here, not assumed: the worker reports which
ufuncs passed :func:`~.trig.backend`'s check, and falls back to :mod:`math` for the rest.

Protocol on stdin/stdout: length-prefixed pickles (see :func:`send`/:func:`recv`).
Requests ``("run", job, cfg, plan, params, seeds, chunk, progress_every, engine, noise)``
(engine ``"vector"`` or ``"compiled"``; noise: the compiled engine's) or ``("exit",)``;
replies ``("ready", exact_ufuncs)``, ``("progress", job, done, total, tick)``,
``("result", job, summaries, cpu_seconds)``, ``("error", job, traceback_text)``.
"""

from __future__ import annotations

import pickle
import struct
import sys
import time
import traceback
from typing import IO, Any

_HEADER = struct.Struct("<Q")


def send(stream: IO[bytes], message: Any) -> None:
    data = pickle.dumps(message, protocol=pickle.HIGHEST_PROTOCOL)
    stream.write(_HEADER.pack(len(data)))
    stream.write(data)
    stream.flush()


def recv(stream: IO[bytes]) -> Any:
    """One message, or None at end of stream."""
    head = stream.read(_HEADER.size)
    if len(head) < _HEADER.size:
        return None
    (size,) = _HEADER.unpack(head)
    data = stream.read(size)
    if len(data) < size:
        return None
    return pickle.loads(data)


def main() -> int:
    inp = sys.stdin.buffer
    out = sys.stdout.buffer
    sys.stdout = sys.stderr  # stray prints must not corrupt the protocol
    from crazyflie_sil.batch.engine import BatchEngine
    from crazyflie_sil.batch.trig import backend

    trig = backend()
    send(out, ("ready", trig.exact_ufuncs))
    while True:
        msg = recv(inp)
        if msg is None or msg[0] == "exit":
            return 0
        _, job, cfg, plan, params, seeds, chunk, every, kind, noise = msg
        try:
            def progress(done: int, total: int, k: int, _job: int = job) -> None:
                send(out, ("progress", _job, done, total, k))

            cpu0 = time.process_time()
            if kind == "compiled":  # one thread per worker: the pool is the parallelism
                from crazyflie_sil.batch.compiled import CompiledEngine

                results = CompiledEngine(cfg, plan, params, seeds, threads=1,
                                         noise=noise).run(progress if every else None)
            else:
                engine = BatchEngine(cfg, plan, params, seeds, chunk=chunk, trig=trig)
                results = engine.run(progress if every else None, every or 250)
            send(out, ("result", job, results, time.process_time() - cpu0))
        except BaseException as exc:  # reported to the parent, which re-raises
            send(out, ("error", job, "".join(traceback.format_exception(exc))))


if __name__ == "__main__":
    sys.exit(main())
