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

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from crazyflie_sil.config import RunConfig
from crazyflie_sil.firmware.stabilizer import Stabilizer
from crazyflie_sil.flight.sequence import SequencePlan
from crazyflie_sil.sim.ground import GroundStation, Sent, SequenceClock, Uplink
from crazyflie_sil.sim.timing import timing

from . import kernel as K
from .compiled import CompiledEngine
from .kernel_commander import N_C, N_CI, TP_ROWS, load_state, new_commander_state, store_state
from .kernel_layout import N_SP, PIECE_FLOATS

__all__ = ["SequenceEngine", "SequenceSink"]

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
        self.TPS = np.zeros((n, TP_ROWS, PIECE_FLOATS))
        self.stabilizers: list[Stabilizer] = []
        self.uplinks: list[Uplink] = []
        for j in range(n):
            params_j = dict(cfg.firmware_params)
            params_j.update(self.overrides[j])
            stab = Stabilizer(cfg.firmware_variant, params_j, cfg.gyro_lpf_hz)
            self.CC[j], self.CCI[j], self.TPS[j] = new_commander_state(stab)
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
        return dict(tol2=0.0, yaw_sp=0.0, plan_yaw=0.0, max_tick=self.clock.max_tick,
                    seq=True, k_complete=self.clock.complete_tick)

    def _hand_over(self, j: int, k: int) -> list[tuple[int, str]]:
        """The commands due before plant tick ``k`` into flight ``j``'s stabilizer; its
        ``events`` lines."""
        stab, uplink = self.stabilizers[j], self.uplinks[j]
        store_state(self.CC[j], self.CCI[j], self.TPS[j], stab)
        uplink.receive(self.commands[k])
        uplink(k * self.fw_n)
        load_state(stab, self.CC[j], self.CCI[j], self.TPS[j])
        return [(k, text) for text in uplink.drain()]

    @property
    def handed(self) -> int:
        """Commands handed to flight 0 so far."""
        return self.uplinks[0].handed

    def fly_recorded_sequence(self, ticks_per_call: int, sink: SequenceSink) -> int:
        """Fly flight 0 alone to its end, at most ``ticks_per_call`` ticks per kernel call and
        never past a tick where a command is due, handing each call's rows to ``sink``;
        return the last plant tick (the loop's end)."""
        self._setup_block(0, 1)
        cols = np.zeros(1, dtype=np.int64)
        T = np.zeros((ticks_per_call, K.N_TEL))
        TS = np.zeros((ticks_per_call, N_SP + 2))
        kernel_noise = self.noise == "kernel"
        white = np.zeros((1, 1 if kernel_noise else ticks_per_call, 12))
        rng = np.random.Generator(np.random.PCG64(self.seeds[0]))
        args = self._kernel_args()
        iv = self.IS[0]
        due = sorted(self.commands)
        i = 0
        k0 = 0
        while True:
            events: list[tuple[int, str]] = []
            if i < len(due) and due[i] == k0:
                events = self._hand_over(0, k0)
                i += 1
            nt = ticks_per_call if i >= len(due) else min(ticks_per_call, due[i] - k0)
            if not kernel_noise:
                rng.standard_normal(out=white[0, :nt])
            K.fly_chunk(cols, k0, nt, white, self.P, *args, T[:nt], self.CC, self.CCI,
                        self.TPS, TS[:nt])
            if iv[K.DONE]:
                last = int(iv[K.K_LOOP]) - (1 if iv[K.STATUS] == K.CRASHED else 0)
                sink(T[:last - k0 + 1], TS[:last - k0 + 1], events)
                return int(iv[K.K_LOOP])
            sink(T[:nt], TS[:nt], events)
            k0 += nt
