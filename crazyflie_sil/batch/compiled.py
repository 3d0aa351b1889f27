"""The compiled kernel's set-up and drivers: :mod:`.kernel` over threads (batch) or for one
recorded flight (``fly --fast``), summaries as :mod:`.summaries` makes them.

Why this shape:

* **Parallelism**: the kernel releases the GIL, so plain threads fly flights on every core
  of *this* process — no worker start-up, no pickling, one JIT cache load. Flights are
  handed out in blocks of :data:`BLOCK` from a shared counter (dynamic, so a block of early
  crashes does not leave a core idle); a thread sets up its block's gains, flies it, all
  lanes in lockstep (:func:`~.kernel.fly_block`), to the end, and writes its summaries — the
  Python parts overlap the other threads' flying. Measured on 2 cores at N = 1024, this and
  numba's ``prange`` (``mode="prange"``) are within noise of each other; threads are the
  simplest and balance load best.
* **Noise** is each flight's numpy ``Generator(PCG64(seed)).standard_normal`` stream
  (``SensorNoise`` draws it; value-sequential, so any chunking gives its 2048-row blocks).
  ``noise="numpy"`` draws it with numpy, from Python, ``chunk`` ticks per flight at a time;
  ``noise="kernel"`` (the default) computes the same PCG64 and the same ziggurat inside the
  kernel — ~50 ns per flight-tick instead of ~200, the largest cost after the C library's
  trigonometry — and is used only after :func:`kernel_normals_are_numpys` has checked it
  against numpy in this process.
* **Exactness** rests on the kernel (its docstring) and the C library: at first use
  :func:`kernel_trig_is_exact` checks the compiled atan2/asin/sin/cos against :mod:`math`;
  ``run_batch`` picks this engine only when they agree.

The first call in a process loads the kernel from numba's cache (``cache=True``; compiled
once per machine, ~30 s cold); :func:`warm_up` does it up front.
"""

from __future__ import annotations

import dataclasses
import math
import os
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor, wait
from typing import Any

import numpy as np

from crazyflie_sil.config import RunConfig
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.firmware import FirmwareController
from crazyflie_sil.firmware.attitude_controller import AttitudeController
from crazyflie_sil.firmware.cfloat import f32
from crazyflie_sil.firmware.controller import GYRO_LPF_SAMPLE_RATE, cap_angle
from crazyflie_sil.firmware.lpf2p import Lpf2p
from crazyflie_sil.firmware.position_controller import make_position_controller
from crazyflie_sil.flight.plan import FlightPlan
from crazyflie_sil.flight.status import FLIGHT_ENDS, last_tick, timeout_reason
from crazyflie_sil.model import Plant
from crazyflie_sil.model.motors import RPM_TO_RAD_S
from crazyflie_sil.sensing.noise import SensorNoise
from crazyflie_sil.sim.timing import timing
from crazyflie_sil.streams import TELEMETRY, telemetry_fields

from . import kernel as K
from .summaries import (
    ProgressFn,
    check_seeds,
    crash_reason,
    flight_params,
    flight_summary,
    waypoint_directions,
)

__all__ = ["BLOCK", "CHUNK", "NOISE_SOURCES", "CompiledEngine", "default_noise",
           "default_threads", "kernel_normals_are_numpys", "kernel_trig_is_exact",
           "usable_cores", "warm_up"]

BLOCK = K.LANES
"""Flights a thread flies together (the kernel's :data:`~.kernel.LANES`): whole SIMD
vectors for the kernel's arithmetic, and independent chains for the CPU to overlap in its
C-library calls, yet few enough to balance 2-8 threads over a few hundred flights."""
CHUNK = 512
"""``noise="numpy"``: ticks of normals drawn per flight at a time (48 KB)."""
NOISE_SOURCES = ("kernel", "numpy")

_STATUS = {s.code: s.value for s in FLIGHT_ENDS}  # the kernel's end codes → status text
_NO_T = np.zeros((0, K.N_TEL))  # no telemetry
_DEG = 180.0 / math.pi       # sim/onboard.py writes it so


_missing = {name for name, _ in telemetry_fields()} ^ set(K.TELEMETRY_COLUMNS)
if _missing:  # pragma: no cover - a developer's slip, caught at import
    raise ImportError(f"batch.compiled: TELEMETRY fields without a kernel column (or the "
                      f"other way round): {sorted(_missing)}")


def _gather() -> tuple[int, np.ndarray]:
    """TELEMETRY's float fields are consecutive float64s from a fixed offset: (that offset in
    float64s, the kernel column of each), so a block converts in one gather."""
    first = TELEMETRY.fields[telemetry_fields()[0][0]][1]
    assert first % 8 == 0 and TELEMETRY.itemsize % 8 == 0
    cols = []
    for name, width in telemetry_fields():
        assert TELEMETRY.fields[name][1] == first + 8 * len(cols)  # no padding between
        cols += range(K.TELEMETRY_COLUMNS[name], K.TELEMETRY_COLUMNS[name] + width)
    assert first + 8 * len(cols) == TELEMETRY.itemsize
    return first // 8, np.array(cols)


_FLOATS_AT, _GATHER = _gather()


def telemetry_records(T: np.ndarray) -> np.ndarray:
    """The kernel's telemetry rows ``T`` as :data:`~crazyflie_sil.streams.TELEMETRY`
    records (what :meth:`~crazyflie_sil.sim.recording.TickLog.write_rows` takes)."""
    rec = np.empty(len(T), TELEMETRY)
    rec.view(np.float64).reshape(len(T), -1)[:, _FLOATS_AT:] = T[:, _GATHER]
    rec["k"] = T[:, K.T_K]
    rec["position_tick"] = T[:, K.T_POS_TICK] != 0.0
    return rec


def usable_cores() -> int:
    """The cores this process may run on (its CPU affinity)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def default_threads(n_flights: int) -> int:
    """Threads for ``n_flights``: one per usable core, but each with at least one block."""
    return max(1, min(usable_cores(), -(-n_flights // BLOCK)))


def default_noise() -> str:
    """``"kernel"`` when the kernel's generator matches numpy's here, else ``"numpy"``."""
    return "kernel" if kernel_normals_are_numpys() else "numpy"


class CompiledEngine:
    """N independent flights of one plan, profile and firmware variant on the compiled
    kernel; :meth:`run` returns the summaries ``run_batch`` gives.

    ``threads``: flights flying at the same time, in blocks of :data:`BLOCK` (None =
    :func:`default_threads`); ``mode``: ``"threads"`` or ``"prange"`` (numba's threads,
    all flights chunk by chunk); ``noise``: see the module docstring (None =
    :func:`default_noise`).
    """

    def __init__(self, cfg: RunConfig, plan: FlightPlan, params: Sequence[Mapping[str, Any]],
                 seeds: Sequence[int], chunk: int = CHUNK, threads: int | None = None,
                 mode: str = "threads", noise: str | None = None,
                 trees: Sequence[dict[str, float]] | None = None) -> None:
        if len(params) != len(seeds):
            raise ConfigError("seeds", f"{len(seeds)} seeds for {len(params)} parameter sets")
        if mode not in ("threads", "prange"):
            raise ValueError(f"mode: must be 'threads' or 'prange', got {mode!r}")
        noise = default_noise() if noise is None else noise
        if noise not in NOISE_SOURCES:
            raise ValueError(f"noise: must be one of {NOISE_SOURCES}, got {noise!r}")
        check_seeds(seeds)
        self.cfg = cfg
        self.plan = plan
        self.n = len(seeds)
        self.seeds = [int(s) for s in seeds]
        self.overrides = [dict(p) for p in params]
        self.chunk = max(1, int(chunk))
        self.threads = default_threads(self.n) if threads is None else max(1, int(threads))
        self.mode = mode
        self.noise = noise
        # ``trees``: the flights' full parameter trees, when the caller has validated them
        self.full = (list(trees) if trees is not None and len(trees) == self.n
                     else [flight_params(cfg, plan, p) for p in self.overrides])
        try:  # the reference controller validates the gyro cutoff: the same error
            FirmwareController(cfg.firmware_variant, self.full[0] if self.full else None,
                               cfg.gyro_lpf_hz)
        except ValueError as exc:
            raise ConfigError("gyro_lpf_hz", str(exc)) from exc
        self._setup_firmware()
        self._setup_constants()
        self.S, self.IS = K.new_state(self.n)
        self.P = (K.pcg_rows(self.seeds) if noise == "kernel"
                  else np.zeros((self.n, K.N_PCG), dtype=np.uint64))
        nw = len(self.wp)
        cols = (nw + 7) // 8 * 8  # whole cache lines per flight (threads: no false sharing)
        self.t_start = np.full((self.n, cols), -1, dtype=np.int64)
        self.t_reached = np.full((self.n, cols), -1, dtype=np.int64)
        self.t_done = np.full((self.n, cols), -1, dtype=np.int64)
        self.entries = np.zeros((self.n, cols), dtype=np.int64)
        self.over = np.zeros((self.n, cols))
        self._out: list[dict[str, Any] | None] = [None] * self.n

    # ------------------------------------------------------------------ set-up
    def _setup_firmware(self) -> None:
        """The batch's gain and limit arrays (filled block by block, :meth:`_setup_block`)
        and what the kernel hard-codes (filters, dts, thrust scale), from flight 0."""
        n = self.n
        self.G = np.zeros((n, K.N_PIDS, K.N_FIELDS))
        self.L = np.zeros((n, K.N_LIMITS))
        self.idle = np.zeros(n, dtype=np.int64)
        self._rows: dict[tuple[tuple[str, float], ...],
                         tuple[np.ndarray, tuple[float, ...], int]] = {}
        f0 = self.full[0] if self.full else flight_params(self.cfg, self.plan, {})
        pos = make_position_controller(self.cfg.firmware_variant, f0)
        att = AttitudeController(self.cfg.firmware_variant, f0)
        d = pos.pid_x.d_filter  # float32 values, handed to the kernel as Python floats
        self.pf: tuple[float, ...] = tuple(float(v) for v in (d.b0, d.b1, d.b2, d.a1, d.a2))
        self.pos_dt = float(pos.pid_x.dt)
        self.att_dt = float(att.pid_roll.dt)
        self.thrust_scale = float(pos.thrust_scale)
        self._stage_rows(f0)  # flight 0's checks now, before any flight flies

    def _stage_rows(self, f: dict[str, float]) -> tuple[np.ndarray, tuple[float, ...], int]:
        """(gains, limits, idle thrust) of one parameter tree, read from the reference stage
        objects built from it (so derived limits like ``max(zVelMax, 0.5)·1.1`` are the
        core's), checking what the kernel hard-codes; cached per tree (e.g. a tuner's K
        seeds of one candidate)."""
        key = tuple(sorted(f.items()))
        hit = self._rows.get(key)
        if hit is not None:
            return hit
        variant = self.cfg.firmware_variant
        pos = make_position_controller(variant, f)
        att = AttitudeController(variant, f)
        pids = (pos.pid_x, pos.pid_y, pos.pid_z, pos.pid_vx, pos.pid_vy, pos.pid_vz,
                att.pid_roll, att.pid_pitch, att.pid_yaw, att.pid_roll_rate,
                att.pid_pitch_rate, att.pid_yaw_rate)
        gains = np.array([(p.kp, p.ki, p.kd, p.kff, p.i_limit, p.output_limit)
                          for p in pids])
        for p in pids[:6]:
            d = p.d_filter
            if (not p.enable_d_filter or (d.b0, d.b1, d.b2, d.a1, d.a2) != self.pf
                    or p.dt != self.pos_dt or p.is_yaw_angle):
                raise NotImplementedError("compiled batch: position/velocity PIDs differ "
                                          "from the firmware's set-up")
        for p in pids[6:]:  # what the kernel's attitude and rate PIDs assume
            if (p.enable_d_filter or p.output_limit != 0.0 or p.i_limit == 0.0
                    or p.dt != self.att_dt):
                raise NotImplementedError("compiled batch: unexpected attitude PID set-up")
        if pos.thrust_scale != self.thrust_scale:
            raise NotImplementedError("compiled batch: thrust scales differ")

        yaw_max_delta = f32(f.get("pid_attitude.yawMaxDelta", 0.0))
        out = (gains, (pos.thrust_base, pos.thrust_min, pos.roll_limit, pos.pitch_limit,
                       yaw_max_delta),
               int(f["powerDist.idleThrust"]))
        self._rows[key] = out
        return out

    def _setup_block(self, lo: int, hi: int) -> None:
        """Gains, limits and idle thrust of flights lo … hi−1 (a thread does it for its
        block: Python work that overlaps the other threads' flying)."""
        for j in range(lo, hi):
            self.G[j], self.L[j], self.idle[j] = self._stage_rows(self.full[j])

    def _setup_constants(self) -> None:
        """The batch's shared constants, from the core objects' public read-outs."""
        cfg = self.cfg
        vp = cfg.vehicle
        plant = Plant(vp)
        motors, body = plant.motors, plant.body
        dt = vp.dt
        noise = SensorNoise(cfg.sensing, 0, dt)
        gm_a, gm_gain = noise.gauss_markov
        self.sig = noise.sigma
        self.gms = gm_gain * self.sig            # SensorNoise._refill's gain·σ
        hz = cfg.gyro_lpf_hz
        gf = Lpf2p(GYRO_LPF_SAMPLE_RATE, hz)     # FirmwareController's gyro filter
        c3, c2, c1, c0 = vp.rpm_poly             # MotorModel's coefficients
        inv_ixx, inv_iyy, inv_izz = body.inv_inertia
        jx, jy, jz = body.gyro_coupling
        dkx, dky, dkz = body.drag_per_mass
        b0, b1, b2, a1, a2 = self.pf
        self.c = K.Constants(
            new=cfg.firmware_variant == "2026.08", rk4=vp.integrator == "rk4",
            gyro_on=hz > 0.0, correlated=gm_a != 0.0,
            inline_noise=self.noise == "kernel", dt=dt, pos_dt=self.pos_dt,
            att_dt=self.att_dt, thrust_scale=self.thrust_scale, pf_b0=b0, pf_b1=b1,
            pf_b2=b2, pf_a1=a1, pf_a2=a2, gf_b0=float(gf.b0), gf_b1=float(gf.b1),
            gf_a1=float(gf.a1), gf_a2=float(gf.a2),
            c3=c3, c2=c2, c1=c1, c0=c0, kf=motors.kf, km=motors.km, arm=vp.arm_lever,
            alpha=motors.lag_alpha, max_step=motors.max_rpm_step, inv_m=body.inv_mass,
            inv_ixx=inv_ixx, inv_iyy=inv_iyy, inv_izz=inv_izz, jx=jx, jy=jy, jz=jz,
            gravity=body.gravity, drag=body.has_drag, dkx=dkx, dky=dky, dkz=dkz,
            mg=plant.weight, bb_xy=vp.bbox_xy, bb_z=vp.bbox_z, gm_a=gm_a,
            deg=_DEG,
            fw_n=timing(dt).firmware_per_plant, rpm_to_rad=RPM_TO_RAD_S, two=2.0,
            **self._plan_constants())

    def _plan_constants(self) -> dict[str, Any]:
        """The plan's part of :class:`~.kernel.Constants`, and its waypoint arrays."""
        plan, dt = self.plan, self.cfg.vehicle.dt
        self.wp = np.array([w.position for w in plan.waypoints], dtype=float)
        self.wdir = np.ascontiguousarray(waypoint_directions(plan))
        self.hold = np.array([round(w.hold / dt) for w in plan.waypoints], dtype=np.int64)
        return dict(
            tol2=plan.tolerance * plan.tolerance,
            # the attitude yaw setpoint as controllerPid makes it from the plan's constant yaw
            # (float32, capAngle), once for the whole flight
            yaw_sp=float(cap_angle(f32(plan.yaw_deg))), plan_yaw=plan.yaw_deg,
            max_tick=last_tick(plan.timeout, dt), k_first=timing(dt).first_position_tick,
            seq=False, k_complete=-1)

    # ------------------------------------------------------------------ flying
    def _kernel_args(self) -> tuple[Any, ...]:
        return (self.S, self.IS, self.G, self.L, self.idle, self.t_start, self.t_reached,
                self.t_done, self.entries, self.over, self.wp, self.wdir, self.hold,
                self.sig, self.gms, self.c)

    def _fly_block(self, lo: int, hi: int, white: np.ndarray | None) -> None:
        """Flights lo … hi−1 from tick 0 to their ends."""
        cols = np.arange(lo, hi, dtype=np.int64)
        args = self._kernel_args()
        if self.noise == "kernel":  # the whole block in one GIL-free call
            K.fly_block(cols, self.P, *args)
            return
        assert white is not None
        rngs = [np.random.Generator(np.random.PCG64(s)) for s in self.seeds[lo:hi]]
        done = self.IS[:, K.DONE]
        k0 = 0
        while len(cols):
            for i, j in enumerate(cols.tolist()):
                rngs[j - lo].standard_normal(out=white[i])
            K.fly_chunk(cols, k0, self.chunk, white, self.P, *args, _NO_T, *K.no_sequence())
            k0 += self.chunk
            cols = cols[done[cols] == 0]

    def _run_threads(self, progress: ProgressFn | None) -> None:
        n = self.n
        starts = list(range(0, n, BLOCK))
        lock = threading.Lock()
        state = {"next": 0, "finished": 0, "stop": False}

        def worker() -> None:
            white = np.empty((BLOCK, self.chunk, 12)) if self.noise == "numpy" else None
            while True:
                with lock:
                    b = state["next"]
                    state["next"] += 1
                if b >= len(starts) or state["stop"]:
                    return
                lo = starts[b]
                hi = min(lo + BLOCK, n)
                self._setup_block(lo, hi)
                self._fly_block(lo, hi, white)
                for j in range(lo, hi):  # Python again, while the other threads fly
                    self._out[j] = self._summary(j)
                with lock:
                    state["finished"] += hi - lo

        if self.threads == 1 and progress is None:
            worker()
            return
        with ThreadPoolExecutor(self.threads) as ex:
            futures = [ex.submit(worker) for _ in range(self.threads)]
            try:
                pending = set(futures)
                while pending:
                    _, pending = wait(pending, timeout=0.25)
                    if progress is not None and pending:
                        done = self.IS[:, K.DONE] != 0
                        ticks = int(self.IS[done, K.K_LOOP].max()) if done.any() else 0
                        progress(state["finished"], n, ticks)
            finally:
                state["stop"] = True  # e.g. KeyboardInterrupt: no new blocks
            for f in futures:
                f.result()  # re-raise a worker's exception here

    def _run_prange(self, progress: ProgressFn | None) -> None:
        n = self.n
        self._setup_block(0, n)
        rngs = [np.random.Generator(np.random.PCG64(s)) for s in self.seeds]
        nt = self.chunk if self.noise == "numpy" else self.c.max_tick + 1
        white = np.empty((n, self.chunk if self.noise == "numpy" else 1, 12))
        cols = np.arange(n, dtype=np.int64)
        args = self._kernel_args()
        done = self.IS[:, K.DONE]
        k0 = 0

        def draw(lo: int) -> None:
            for i, j in enumerate(cols[lo:lo + BLOCK].tolist()):
                rngs[j].standard_normal(out=white[lo + i])

        with ThreadPoolExecutor(self.threads) as ex:
            while len(cols):
                if self.noise == "numpy":
                    list(ex.map(draw, range(0, len(cols), BLOCK)))
                K.fly_chunk_parallel(cols, k0, nt, white, self.P, *args)
                k0 += nt
                cols = cols[done[cols] == 0]
                if progress is not None:
                    progress(n - len(cols), n, k0)

    def run(self, progress: ProgressFn | None = None) -> list[dict[str, Any]]:
        """Fly every flight to its end; summaries in input order. ``progress(done, total,
        tick)`` is called now and then (from this thread)."""
        if self.n:
            if self.mode == "prange":
                self._run_prange(progress)
            else:
                self._run_threads(progress)
        out = [r if r is not None else self._summary(j) for j, r in enumerate(self._out)]
        if progress is not None:
            progress(self.n, self.n, max((r["ticks"] for r in out), default=1) - 1)
        return out

    def fly_recorded(self, ticks_per_call: int,
                     sink: Callable[[np.ndarray], None]) -> dict[str, Any]:
        """Fly flight 0 alone to its end, ``ticks_per_call`` ticks per kernel call, handing
        each call's telemetry rows (``T[:, K.T_*]``, one per plant tick flown) to ``sink``;
        return its summary. The single-drone fast path (``fly --fast``).

        The kernel releases the GIL, so a second thread flies the next call while ``sink``
        records this one (two buffers; a call starts only once ``sink`` is done with the
        buffer it fills)."""
        self._setup_block(0, 1)
        bufs = (np.zeros((ticks_per_call, K.N_TEL)), np.zeros((ticks_per_call, K.N_TEL)))
        cols = np.zeros(1, dtype=np.int64)
        white = np.zeros((1, ticks_per_call if self.noise == "numpy" else 1, 12))
        rng = np.random.Generator(np.random.PCG64(self.seeds[0]))
        args = self._kernel_args()
        iv = self.IS[0]

        def call(k0: int, T: np.ndarray) -> tuple[np.ndarray, bool]:
            if self.noise == "numpy":
                rng.standard_normal(out=white[0])
            K.fly_chunk(cols, k0, ticks_per_call, white, self.P, *args, T, *K.no_sequence())
            if not iv[K.DONE]:
                return T, False
            # the last tick recorded: the loop's end, or the one before a crash
            last = int(iv[K.K_LOOP]) - (1 if iv[K.STATUS] == K.CRASHED else 0)
            return T[:last - k0 + 1], True

        with ThreadPoolExecutor(1) as ex:
            future = ex.submit(call, 0, bufs[0])
            i = 0
            while True:
                rows, done = future.result()
                i += 1
                if not done:
                    future = ex.submit(call, i * ticks_per_call, bufs[i % 2])
                sink(rows)
                if done:
                    break
        return self._summary(0)

    def _summary(self, j: int) -> dict[str, Any]:
        iv = self.IS[j]
        nw = len(self.plan.waypoints)
        status = int(iv[K.STATUS])
        reason = ""
        if status == K.TIMEOUT:
            reason = timeout_reason(self.plan.timeout)
        elif status == K.CRASHED:
            px, py, pz = (float(v) for v in self.S[j, K.PX:K.PZ + 1])
            reason = crash_reason(int(iv[K.CRASH]), px, py, pz, self.c.bb_xy, self.c.bb_z)
        return flight_summary(
            self.plan, self.c.dt, _STATUS[status], reason, int(iv[K.K_END]),
            int(iv[K.K_LOOP]), int(iv[K.T_FIRST]), self.t_start[j, :nw].tolist(),
            self.t_reached[j, :nw].tolist(), self.t_done[j, :nw].tolist(),
            self.entries[j, :nw].tolist(), self.over[j, :nw].tolist(),
            float(self.S[j, K.XY2MAX]), self.seeds[j], self.overrides[j])



# ---------------------------------------------------------------------- checks, warm-up
_TRIG_OK: bool | None = None
_NORMALS_OK: bool | None = None


def kernel_trig_is_exact() -> bool:
    """Do the compiled atan2/asin/sin/cos (as the kernel calls them) return :mod:`math`'s
    bits here? Checked once per process on ~50,000 arguments like the simulator's
    (near-level and arbitrary attitudes, half angles, wide angles)."""
    global _TRIG_OK
    if _TRIG_OK is None:
        rng = np.random.Generator(np.random.PCG64(20260822))
        m = 8000
        q = rng.normal(0.0, 1.0, (4, m))
        q /= np.sqrt((q * q).sum(axis=0))
        w, x, y, z = q
        ys = np.concatenate([2.0 * (w * x + y * z), 2.0 * (w * z + x * y),
                             rng.normal(0.0, 0.05, m), rng.uniform(-math.pi, math.pi, m),
                             rng.normal(0.0, 1e-4, m), rng.uniform(-8.0, 8.0, m)])
        xs = np.concatenate([1.0 - 2.0 * (x * x + y * y), 1.0 - 2.0 * (y * y + z * z),
                             1.0 - np.abs(rng.normal(0.0, 0.05, m)),
                             rng.uniform(-1.0, 1.0, m), rng.uniform(0.5, 1.0, m),
                             rng.uniform(-2.0, 2.0, m)])
        out = np.empty((6, len(ys)))
        K.trig_probe(ys, xs, out)
        yl, xl = ys.tolist(), xs.tolist()
        sl = [min(1.0, max(-1.0, v)) for v in yl]
        hl = [0.5 * v for v in yl]
        expect = np.array([list(map(math.atan2, yl, xl)), list(map(math.asin, sl)),
                           list(map(math.sin, hl)), list(map(math.cos, hl)),
                           list(map(math.sin, yl)), list(map(math.cos, yl))])
        _TRIG_OK = bool(np.array_equal(out, expect))
    return _TRIG_OK




def kernel_normals_are_numpys() -> bool:
    """Does the kernel's generator (:func:`.kernel.normals_probe`) give numpy's
    ``Generator(PCG64(seed)).standard_normal`` values here? Checked once per process on
    16 streams × 50,000 normals (the ziggurat's rare paths — wedge rejections ~1 %, tail
    ~0.03 % — occur hundreds of times)."""
    global _NORMALS_OK
    if _NORMALS_OK is None:
        seeds = list(range(7, 7 + 16))
        got = np.empty((16, 50_000))
        if K.HAVE_ZIGGURAT:
            K.normals_probe(K.pcg_rows(seeds), got)
        want = np.array([np.random.Generator(np.random.PCG64(s)).standard_normal(50_000)
                         for s in seeds])
        _NORMALS_OK = K.HAVE_ZIGGURAT and bool(np.array_equal(got, want))
    return _NORMALS_OK


def warm_up() -> float:
    """Load (or, the first time on a machine, compile) every kernel entry point now and run
    the exactness checks; returns the seconds it took. numba compiles per argument types,
    not values, so one tiny flight per entry point suffices."""
    from crazyflie_sil.config import load_config
    from crazyflie_sil.flight.plan import load_plan

    t0 = time.perf_counter()
    kernel_trig_is_exact()
    kernel_normals_are_numpys()
    plan = dataclasses.replace(load_plan("B"), timeout=0.02)
    cfg = load_config("lab4", None, 0, None, plan.gains)
    for noise in NOISE_SOURCES:
        for mode in ("threads", "prange"):
            CompiledEngine(cfg, plan, [{}], [0], chunk=8, threads=1, mode=mode,
                           noise=noise).run()
    return time.perf_counter() - t0
