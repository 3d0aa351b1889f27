"""Sequence plans on the compiled kernel: the kernel flies the ticks, the reference firmware
handles the commands between its calls.

Why split there: a command (a takeoff's plan, a decoded packet, a trajectory's upload and
start) is rare and is the firmware's per-command work, which exists once, in the readable
reference (:class:`~crazyflie_sil.firmware.stabilizer.Stabilizer` behind an
:class:`~crazyflie_sil.sim.ground.Uplink`, as every other path uses it); what runs every tick
(the commander's arbitration and watchdog, the supervisor, the high-level commander's
trajectory evaluation, the controller with every setpoint mode) is the kernel's
(:mod:`.kernel_commander`, :mod:`.kernel`). A sequence plan's commands are due on plant-tick
boundaries (:mod:`crazyflie_sil.sim.ground`: at millisecond ``ms``, before the plant tick
whose first firmware tick is ``ms + 1``), so a kernel call ends where the next command is
due; the flight's per-tick state then goes into its reference stabilizer
(:func:`~.kernel_commander.store_state`), the uplink hands the commands over, and the state
comes back (:func:`~.kernel_commander.load_state`). Nothing a command reads is written by the
sensors of the tick it arrives in, so handing it before that tick's measurement is the same
as the reference loop's handing it between measurement and firmware tick.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

import numpy as np

from crazyflie_sil.config import RunConfig
from crazyflie_sil.firmware.stabilizer import Stabilizer
from crazyflie_sil.flight.sequence import SequencePlan
from crazyflie_sil.flight.status import FLIGHT_ENDS, timeout_reason
from crazyflie_sil.sim.ground import GroundStation, Sent, SequenceClock, Uplink
from crazyflie_sil.sim.timing import timing

from . import kernel as K
from .compiled import CompiledEngine
from .kernel_commander import N_C, N_CI, TP_COLS, TP_ROWS, load_state, store_state
from .kernel_layout import N_SP
from .summaries import crash_reason, summary_metrics

__all__ = ["SequenceEngine", "SequenceSink"]

_STATUS = {s.code: s.value for s in FLIGHT_ENDS}  # the kernel's end codes → status text

SequenceSink = Callable[[np.ndarray, np.ndarray, list[tuple[int, str]]], None]
"""``sink(T, TS, events)``: a call's telemetry rows, its setpoint rows (position ticks) and
the ``events`` lines of the commands handed over before it, as ``(k, text)``."""


class SequenceEngine(CompiledEngine):
    """:class:`~.compiled.CompiledEngine` for a :class:`SequencePlan`: the same gains,
    limits, noise and plant; no waypoints; per flight a reference stabilizer for its commands
    and the kernel's copy of its per-tick state (``CC``, ``CCI``, ``TPS``)."""

    def __init__(self, cfg: RunConfig, plan: SequencePlan, params: Sequence[Mapping[str, Any]],
                 seeds: Sequence[int], **kwargs: Any) -> None:
        super().__init__(cfg, plan, params, seeds, **kwargs)  # type: ignore[arg-type]
        n = self.n
        self.fw_n = timing(cfg.vehicle.dt).firmware_per_plant
        self.CC = np.zeros((n, N_C))
        self.CCI = np.zeros((n, N_CI), dtype=np.int64)
        self.TPS = np.zeros((n, TP_ROWS, TP_COLS))
        self.stabilizers: list[Stabilizer] = []
        self.uplinks: list[Uplink] = []
        for j in range(n):
            params_j = dict(cfg.firmware_params)
            params_j.update(self.overrides[j])
            stab = Stabilizer(cfg.firmware_variant, params_j, cfg.gyro_lpf_hz)
            load_state(stab, self.CC, self.CCI, self.TPS, j)
            self.stabilizers.append(stab)
            self.uplinks.append(Uplink(stab))
        self.commands: dict[int, list[Sent]] = {}
        for sent in GroundStation(plan, cfg.vehicle.dt).queue:
            self.commands.setdefault(sent.ms // self.fw_n, []).append(sent)

    def _plan_constants(self) -> dict[str, Any]:
        plan, dt = self.plan, self.cfg.vehicle.dt
        assert isinstance(plan, SequencePlan)
        self.clock = SequenceClock.of(plan, dt)
        self.wp = np.zeros((0, 3))
        self.wdir = np.zeros((0, 3))
        self.hold = np.zeros(0, dtype=np.int64)
        fw_n = timing(dt).firmware_per_plant
        first = self.clock.first_ms  # flying (tracked) from the tick it is handed over in
        return dict(tol2=0.0, yaw_sp=0.0, plan_yaw=0.0, max_tick=self.clock.max_tick,
                    k_first=self.clock.max_tick + 1 if first is None else first // fw_n,
                    seq=True, k_complete=self.clock.complete_tick)

    def _hand_over(self, j: int, k: int) -> list[tuple[int, str]]:
        """The commands due before plant tick ``k`` into flight ``j``'s stabilizer; its
        ``events`` lines."""
        stab, uplink = self.stabilizers[j], self.uplinks[j]
        store_state(self.CC, self.CCI, self.TPS, j, stab)
        uplink.receive(self.commands[k])
        uplink(k * self.fw_n)
        load_state(stab, self.CC, self.CCI, self.TPS, j)
        return [(k, text) for text in uplink.drain()]

    def _calls(self, cols: np.ndarray, fly: Callable[[np.ndarray, int, int], None]) -> None:
        """Flights ``cols`` to their ends: ``fly(cols, k0, nt)`` ticks ``k0 … k0 + nt − 1``
        per call, each call ending where the next command is due, whose hand-over to every
        flight still flying comes before the next call."""
        done = self.IS[:, K.DONE]
        due = sorted(self.commands)
        i = 0
        k0 = 0
        cols = cols[done[cols] == 0]
        while len(cols):
            if i < len(due) and due[i] == k0:
                for j in cols.tolist():
                    self._hand_over(j, k0)
                i += 1
            nt = self.c.max_tick + 1 - k0 if i >= len(due) else due[i] - k0
            fly(cols, k0, nt)
            k0 += nt
            cols = cols[done[cols] == 0]

    def _fly_block(self, lo: int, hi: int, white: np.ndarray | None) -> None:
        """Flights lo … hi−1 from tick 0 to their ends, unrecorded (the batch)."""
        args = self._kernel_args()
        no_t = np.zeros((0, K.N_TEL))
        no_ts = np.zeros((0, N_SP + 2))
        rngs = [np.random.Generator(np.random.PCG64(s)) for s in self.seeds[lo:hi]]

        def fly(cols: np.ndarray, k0: int, nt: int) -> None:
            if self.noise == "kernel":
                w = np.zeros((1, 1, 12))
            else:  # each flight's numpy normals of these ticks, in its generator's order
                w = np.empty((len(cols), nt, 12))
                for r, j in enumerate(cols.tolist()):
                    rngs[j - lo].standard_normal(out=w[r])
            K.fly_chunk(cols, k0, nt, w, self.P, *args, no_t, self.CC, self.CCI, self.TPS,
                        no_ts)

        self._calls(np.arange(lo, hi, dtype=np.int64), fly)

    def _summary(self, j: int) -> dict[str, Any]:
        """Flight ``j``'s batch summary, as :func:`crazyflie_sil.batch._fly_sequence_flight`
        makes it on the reference core."""
        iv = self.IS[j]
        status = _STATUS[int(iv[K.STATUS])]
        k = int(iv[K.K_LOOP])
        reason = ""
        if status == "timeout":
            reason = timeout_reason(self.plan.timeout)
        elif status == "crashed":
            px, py, pz = (float(v) for v in self.S[j, K.PX:K.PZ + 1])
            reason = crash_reason(int(iv[K.CRASH]), px, py, pz, self.c.bb_xy, self.c.bb_z)
        dt = self.c.dt
        n = int(iv[K.TRK_N])
        sum2, max2 = float(self.S[j, K.TRK_SUM2]), float(self.S[j, K.TRK_MAX2])
        out: dict[str, Any] = {
            "status": status, "reason": reason,
            "flight_time": self.clock.flight_time_at(status, k), "waypoints": [],
            "ticks": k + 1, "sim_time": round(k * dt, 6), "seed": self.seeds[j],
            "params": dict(self.overrides[j])}
        out.update(summary_metrics((), float(self.S[j, K.XY2MAX]),
                                   reason if status == "crashed" else None))
        out.update(tracking_rms=round(math.sqrt(sum2 / n), 6) if n else None,
                   tracking_max=round(math.sqrt(max2), 6) if n else None, tracked_ticks=n)
        return out

    def fly_recorded_sequence(self, ticks_per_call: int, sink: SequenceSink,
                              record: bool = True) -> int:
        """Fly flight 0 alone to its end, at most ``ticks_per_call`` ticks per kernel call and
        never past a tick where a command is due, handing each call's rows to ``sink`` (none
        without ``record``: the kernel then records nothing, ``sink`` is still called between
        calls); return the last plant tick (the loop's end).

        Recorded, as for a waypoint plan (:meth:`~.compiled.CompiledEngine.fly_recorded`), the
        kernel releases the GIL and flies the next call in a second thread while ``sink``
        records this one (two buffers); the commands due before the next call are handed over
        first, once this call has ended."""
        self._setup_block(0, 1)
        cols = np.zeros(1, dtype=np.int64)
        rows = ticks_per_call if record else 0
        bufs = [(np.zeros((rows, K.N_TEL)), np.zeros((rows, N_SP + 2))) for _ in range(2)]
        kernel_noise = self.noise == "kernel"
        whites = [np.zeros((1, 1 if kernel_noise else ticks_per_call, 12)) for _ in range(2)]
        rng = np.random.Generator(np.random.PCG64(self.seeds[0]))
        args = self._kernel_args()
        iv = self.IS[0]
        due = sorted(self.commands)
        nxt = [0]  # the index in ``due`` of the next command tick

        def prepare(k0: int) -> tuple[int, list[tuple[int, str]]]:
            """The commands due at ``k0`` handed over; the next call's tick count."""
            events: list[tuple[int, str]] = []
            if nxt[0] < len(due) and due[nxt[0]] == k0:
                events = self._hand_over(0, k0)
                nxt[0] += 1
            if nxt[0] >= len(due):
                return ticks_per_call, events
            return min(ticks_per_call, due[nxt[0]] - k0), events

        def call(k0: int, nt: int, b: int) -> tuple[np.ndarray, np.ndarray, bool]:
            T, TS = bufs[b]
            K.fly_chunk(cols, k0, nt, whites[b], self.P, *args, T[:nt], self.CC, self.CCI,
                        self.TPS, TS[:nt])
            if iv[K.DONE]:
                last = int(iv[K.K_LOOP]) - (1 if iv[K.STATUS] == K.CRASHED else 0)
                return T[:last - k0 + 1], TS[:last - k0 + 1], True
            return T[:nt], TS[:nt], False

        def submit(ex: ThreadPoolExecutor, k0: int, nt: int, b: int) -> Future:
            if not kernel_noise:
                rng.standard_normal(out=whites[b][0, :nt])
            return ex.submit(call, k0, nt, b)

        if not record:  # nothing to overlap with: one thread
            k0 = 0
            while True:
                nt, events = prepare(k0)
                if not kernel_noise:
                    rng.standard_normal(out=whites[0][0, :nt])
                T, TS, done = call(k0, nt, 0)
                sink(T, TS, events)
                if done:
                    return int(iv[K.K_LOOP])
                k0 += nt
        with ThreadPoolExecutor(1) as ex:
            k0, b = 0, 0
            nt, events = prepare(k0)
            future = submit(ex, k0, nt, b)
            while True:
                T, TS, done = future.result()
                said = events
                if not done:
                    k0 += nt
                    b = 1 - b
                    nt, events = prepare(k0)
                    future = submit(ex, k0, nt, b)
                sink(T, TS, said)
                if done:
                    return int(iv[K.K_LOOP])
