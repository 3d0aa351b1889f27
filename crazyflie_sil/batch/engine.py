"""The fast path for N flights at once: ``run_fast``'s loop with every state a numpy row.

Why a second implementation of the core: tuning needs thousands of flights, and the scalar
core (``sim/fast.py`` with ``Plant``, ``Sensors``, ``OnboardController``) spends ~20 µs of
CPython per 2 ms tick on one drone. Here each quantity is an array over the flights (shape
``(n,)``, or ``(3, n)``/``(4, n)`` blocks for vectors and the four motors), so one numpy
call does one operation for every flight, and the per-call overhead is shared.

Since the compiled engine (:mod:`.kernel`, :mod:`.compiled`; ~2.5-30x faster, depending
on N) this is the reference it is tested against besides the scalar core, and the fallback
where numba is missing or its checks fail. The module also holds what every engine shares:
parameter merging (:func:`flight_params`), seed checks and the summary formatting
(:func:`flight_summary`, :func:`crash_reason`, :func:`summary_metrics`).

**Exactness contract.** For flight i the summary equals that of
``run_fast(load_config(profile, variant, seed_i, params_i, plan.gains), plan, record=False)``
exactly. That holds because every floating-point operation of the scalar core is repeated
here on float64 in the same order, and IEEE 754 rounds +, −, ×, ÷ and sqrt identically in
numpy and in Python floats. The rules followed throughout (each was checked against the
scalar source, function by function):

* the same association: ``a + b + c`` is ``(a + b) + c``; ``h * f * x`` is ``(h * f) * x``;
* the same constants: taken from the core's own objects (``MotorModel``, ``RigidBody``,
  ``Plant``, ``Pid``, ``Lpf2p``, ``SensorNoise``), never re-derived;
* rewrites only where IEEE guarantees the same bits: ``(−a)·b = −(a·b)``,
  ``(−a) − b = −(a + b)`` and ``−a + b = b − a`` (round-to-nearest is symmetric), and
  filtering ``−g`` gives exactly ``−filter(g)`` (the biquad is odd), so the gyro is kept in
  the firmware's legacy pitch sign (x, −y, z) from the start;
* integer arithmetic (int16 truncation, int32/uint16 mixing) on integer-valued floats, exact
  below 2**53;
* ``atan2``/``asin``/``sin``/``cos`` from :mod:`.trig`, which returns exactly
  :mod:`math`'s values;
* terms whose gain is 0 for every flight of the batch are skipped (e.g. ``kd·D`` with
  kd = 0). That can only change the sign of a zero, and no later operation turns a signed
  zero into a different non-zero value (no division by, or atan2 of, a controller value);
* the scalar code's NaN guards (a NaN derivative → 0, a non-finite filter state → the input)
  are not repeated: the controller only ever sees finite estimates, because the plant ends
  a flight on the first non-finite state.

**Loop order** (``run_fast``): measure (noise row k) → commander on position ticks →
firmware ticks 2k+1 and 2k+2 → complete? → timeout? → plant step → k += 1 → crashed? A
flight that ends is *frozen*: its summary is taken at that moment, its column keeps being
computed harmlessly until the next compaction drops it, and it takes no further decisions.

**Noise**: each flight has its own ``PCG64(seed)`` stream, drawn in chunks of
``chunk`` rows of 12 standard normals. numpy's normal generator consumes its bit stream
value by value, so chunks of any size give the same sequence as ``SensorNoise``'s blocks of
2048 (tested).

**Speed** (why the code looks the way it does): at a few hundred flights a numpy call costs
~0.5 µs of overhead plus ~0.3 ns per element, but 2-4x more when an operand is broadcast, a
strided or reversed view, or a ``where=`` mask. So: every buffer is preallocated per batch
width and written with ``out=``; per-flight constants are stored at full width; the plant
state keeps copies of (p, q) and (qx, qy) after (p, q, r) and (qw … qz) so that the permuted
operands of cross products are plain contiguous slices; 1-D row operations replace stacked
ones where stacking would need broadcasting; rare branches (wrap-around, ground contact,
thrust-zero resets, crashes) hide behind one min/max reduction. What remains is dominated by
work the contract requires: 12 normals from each flight's PCG64 and ~12 C-library
transcendental calls per flight and tick.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from crazyflie_sil.config import RunConfig
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.firmware import FirmwareController, default_params, validate_params
from crazyflie_sil.firmware.attitude_controller import AttitudeController
from crazyflie_sil.firmware.lpf2p import Lpf2p
from crazyflie_sil.firmware.position_controller import make_position_controller
from crazyflie_sil.flight.plan import FlightPlan
from crazyflie_sil.model import Plant
from crazyflie_sil.sensing.noise import SensorNoise
from crazyflie_sil.sim.timing import is_position_tick

from .trig import Trig, backend

__all__ = ["BatchEngine", "check_seeds", "crash_reason", "first_position_tick", "flight_params",
           "flight_summary", "summary_metrics", "waypoint_directions"]

_DEG = 180.0 / math.pi       # sim/onboard.py: rad → deg
_DEG2RAD = math.pi / 180.0   # firmware/position_controller.py: deg → rad
_PI = math.pi
_INT16 = 32767.0
_UINT16 = 65535.0

# status codes (commander)
_WAITING, _FLYING, _COMPLETE, _CRASHED, _TIMEOUT = 0, 1, 2, 3, 4
_STATUS = {_WAITING: "waiting", _FLYING: "flying", _COMPLETE: "complete",
           _CRASHED: "crashed", _TIMEOUT: "timeout"}
# crash codes (Plant._check_crash order)
_NONFINITE, _TILT, _BOX_X, _BOX_Y, _BOX_Z = 1, 2, 3, 4, 5
# Plant state rows: px py pz | vx vy vz | p q r | p q (copy) | qw qx qy qz | qx qy (copy).
# The copies make the permuted operands of cross products views (X[7:10] = q, r, p), so one
# numpy call covers three axes; every write to p, q, r, qx, qy refreshes them.

ProgressFn = Callable[[int, int, int], None]
"""``progress(flights_done, flights_total, tick)``."""


def flight_params(cfg: RunConfig, plan: FlightPlan, overrides: Mapping[str, Any] | None
                  ) -> dict[str, float]:
    """The full firmware parameter tree flight ``overrides`` flies with.

    Same precedence as ``load_config(..., overrides, plan_gains=plan.gains)``: firmware
    defaults < plan gains < the run config's own overrides < ``overrides``. Raises
    :class:`ConfigError` naming the parameter (unknown name, bad value).
    """
    merged: dict[str, Any] = dict(plan.gains)
    merged.update(cfg.firmware_params)
    merged.update(overrides or {})
    for name in merged:
        if not isinstance(name, str) or "." not in name or name.split(".", 1)[0] in (
                "vehicle", "sensing"):
            raise ConfigError(str(name), "a batch varies firmware parameters only "
                              "(vehicle and sensing come from the run config)")
    try:
        checked = validate_params(cfg.firmware_variant, merged)
    except ValueError as exc:  # "<name>: <problem>"
        name, _, problem = str(exc).partition(": ")
        raise ConfigError(name.strip("'\" "), problem or str(exc)) from exc
    full = default_params(cfg.firmware_variant)
    full.update(checked)
    return full


def first_position_tick() -> int:
    """The first plant tick with a position update: the first setpoint (``run_fast`` has
    none before it, so the firmware sees the null setpoint)."""
    k = 0
    while not is_position_tick(k):
        k += 1
    return k


def waypoint_directions(plan: FlightPlan) -> np.ndarray:
    """Unit direction of travel into each waypoint (from the previous one; from the
    take-off point for the first), (n_wp, 3); zero for a zero-length leg. Overshoot is
    measured along it."""
    wp = np.array([w.position for w in plan.waypoints], dtype=float)
    prev = np.vstack([np.zeros((1, 3)), wp[:-1]])
    d = wp - prev
    norm = np.sqrt((d * d).sum(axis=1))[:, None]
    return np.where(norm > 0.0, d / np.where(norm > 0.0, norm, 1.0), 0.0)


def summary_metrics(overshoot: Sequence[float], xy2max: float, crash_reason: str | None
                    ) -> dict[str, Any]:
    """The sweep metrics of a summary: overshoot past each waypoint (m, ≥ 0), the largest,
    max tilt in degrees (from the largest qx² + qy², tilt = acos(1 − 2(qx² + qy²)))."""
    over = [round(float(v), 6) for v in overshoot]
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, 1.0 - 2.0 * float(xy2max)))))
    return {"overshoot": over, "max_overshoot": max(over) if over else 0.0,
            "max_tilt_deg": round(tilt, 6), "crash_reason": crash_reason}


def crash_reason(code: int, px: float, py: float, pz: float, bb_xy: float, bb_z: float
                 ) -> str:
    """``Plant._check_crash``'s message for crash ``code`` (position of the crashed state)."""
    return {_NONFINITE: "non-finite state", _TILT: "tilt past 90 deg",
            _BOX_X: f"left bounding box: x={px:.3f} m (limit ±{bb_xy:g} m)",
            _BOX_Y: f"left bounding box: y={py:.3f} m (limit ±{bb_xy:g} m)",
            _BOX_Z: f"left bounding box: z={pz:.3f} m (limit {bb_z:g} m)"}[code]


def flight_summary(plan: FlightPlan, dt: float, status: str, reason: str, k_end: int,
                   k_loop: int, t_first: int, t_start: Sequence[int], t_reached: Sequence[int],
                   t_done: Sequence[int], entries: Sequence[int], overshoot: Sequence[float],
                   xy2max: float, seed: int, params: Mapping[str, Any]) -> dict[str, Any]:
    """One flight's summary from integer ticks (−1 = never): ``RunResult.to_dict()``'s
    fields with ``Commander.summary``'s arithmetic (t = tick·dt, then differences, then
    ``round(·, 6)``), plus the inputs and the sweep metrics. Shared by every engine so that
    they format alike; ``k_end`` is the commander's end tick, ``k_loop`` ``run_fast``'s k."""
    def t(tick: int) -> float | None:
        return None if tick < 0 else tick * dt

    def r(x: float | None) -> float | None:
        return None if x is None or not math.isfinite(x) else round(x, 6)

    t0 = t(t_first)
    t_end = k_end * dt
    flight_time = None if t0 is None else t_end - t0
    wps = []
    for i, w in enumerate(plan.waypoints):
        ts = t(int(t_start[i]))
        td = t(int(t_done[i]))
        seg = None if ts is None or td is None else td - ts
        wps.append({"index": i + 1, "position": list(w.position), "hold": w.hold,
                    "t_start": r(ts), "t_reached": r(t(int(t_reached[i]))),
                    "t_done": r(td), "time": r(seg),
                    "restarts": max(int(entries[i]) - 1, 0)})
    return {
        "status": status,
        "reason": reason,
        "flight_time": r(flight_time),
        "waypoints": wps,
        "ticks": k_loop + 1,
        "sim_time": round(k_loop * dt, 6),
        "seed": seed,
        "params": dict(params),
        **summary_metrics(overshoot, xy2max, reason if status == "crashed" else None),
    }


def check_seeds(seeds: Sequence[object]) -> None:
    """Seeds as ``load_config`` accepts them: integers in [0, 2^32)."""
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or not (
                0 <= int(s) < 2**32):
            raise ConfigError("seed", f"must be an integer in [0, 2^32), got {s!r}")


@dataclass
class _Gains:
    """Per-PID-group constants (3, n), and which optional terms any flight uses."""

    kp: np.ndarray
    ki: np.ndarray
    kd: np.ndarray
    kff: np.ndarray
    i_lim: np.ndarray
    ni_lim: np.ndarray
    o_lim: np.ndarray | None
    no_lim: np.ndarray | None
    has_i: bool
    has_d: bool
    has_ff: bool


def _column(values: list[list[float]]) -> np.ndarray:
    """rows × flights, full width even when every flight has the same value: an operand of
    the same shape keeps numpy on its fast contiguous loop (a broadcast column costs ~3×)."""
    return np.array(values, dtype=float).reshape(len(values), -1)


def _group(pids: list[list[Any]], with_olim: bool) -> _Gains:
    """``pids[flight][axis]`` → stacked gains of one 3-PID group."""
    def rows(attr: str) -> list[list[float]]:
        return [[float(getattr(f[ax], attr)) for f in pids] for ax in range(3)]

    kp, ki, kd, kff = (_column(rows(a)) for a in ("kp", "ki", "kd", "kff"))
    i_lim = _column(rows("i_limit"))
    if np.any(i_lim == 0.0):
        raise NotImplementedError("batch: a PID integration limit of 0 (no clamp)")
    o_lim = None
    if with_olim:
        o_lim = _column(rows("output_limit"))
        if np.any(o_lim == 0.0):
            raise NotImplementedError("batch: a PID output limit of 0 (no clamp)")
    return _Gains(kp, ki, kd, kff, i_lim, -i_lim, o_lim, None if o_lim is None else -o_lim,
                  bool(np.any(ki != 0.0)), bool(np.any(kd != 0.0)), bool(np.any(kff != 0.0)))


class BatchEngine:
    """N independent flights of one plan, profile and firmware variant, stepped together.

    ``params[i]`` are firmware-parameter overrides of flight i (on top of the plan's gains
    and ``cfg.firmware_params``), ``seeds[i]`` its noise seed. :meth:`run` returns one
    summary dict per flight, in input order.
    """

    def __init__(self, cfg: RunConfig, plan: FlightPlan, params: Sequence[Mapping[str, Any]],
                 seeds: Sequence[int], chunk: int = 256, trig: Trig | None = None) -> None:
        if len(params) != len(seeds):
            raise ConfigError("seeds", f"{len(seeds)} seeds for {len(params)} parameter sets")
        check_seeds(seeds)
        self.cfg = cfg
        self.plan = plan
        self.n_total = len(seeds)
        self.seeds = [int(s) for s in seeds]
        self.overrides = [dict(p) for p in params]
        self.trig = trig or backend()
        self.chunk = int(chunk)
        variant = cfg.firmware_variant
        self.new = variant == "2026.08"
        full = [flight_params(cfg, plan, p) for p in self.overrides]
        # The scalar controller validates the gyro cutoff; build one to get the same error.
        try:
            FirmwareController(variant, full[0] if full else None, cfg.gyro_lpf_hz)
        except ValueError as exc:
            raise ConfigError("gyro_lpf_hz", str(exc)) from exc
        self._setup_firmware(full)
        self._setup_plant()
        self._setup_plan()
        self._setup_state()

    # ------------------------------------------------------------------ set-up
    def _setup_firmware(self, full: list[dict[str, float]]) -> None:
        """Gains and limits per flight, taken from the scalar stage objects built from each
        flight's parameter tree (so limits like ``max(zVelMax, 0.5)·1.1`` are the core's)."""
        variant = self.cfg.firmware_variant
        pos = [make_position_controller(variant, f) for f in full]
        att = [AttitudeController(variant, f) for f in full]
        self.g_pos = _group([[p.pid_x, p.pid_y, p.pid_z] for p in pos], True)
        self.g_vel = _group([[p.pid_vx, p.pid_vy, p.pid_vz] for p in pos], True)
        self.g_att = _group([[a.pid_roll, a.pid_pitch, a.pid_yaw] for a in att], False)
        self.g_rate = _group([[a.pid_roll_rate, a.pid_pitch_rate, a.pid_yaw_rate]
                              for a in att], False)
        p0 = pos[0].pid_x if pos else make_position_controller(
            variant, default_params(variant)).pid_x
        a0 = att[0].pid_roll if att else AttitudeController(variant,
                                                            default_params(variant)).pid_roll
        self.pos_dt = p0.dt
        self.att_dt = a0.dt
        f = p0.d_filter  # same coefficients for all six position/velocity PIDs (§4)
        self.pf = (f.b0, f.b1, f.b2, f.a1, f.a2)
        for p in pos:
            for q in (p.pid_x, p.pid_y, p.pid_z, p.pid_vx, p.pid_vy, p.pid_vz):
                g = q.d_filter
                if (g.b0, g.b1, g.b2, g.a1, g.a2) != self.pf or q.dt != self.pos_dt:
                    raise NotImplementedError("batch: position/velocity D filters differ")
                if not q.enable_d_filter:
                    raise NotImplementedError("batch: position PID without its D filter")
        for a in att:
            for q in (a.pid_roll, a.pid_pitch, a.pid_yaw, a.pid_roll_rate, a.pid_pitch_rate,
                      a.pid_yaw_rate):
                if q.enable_d_filter or q.output_limit != 0.0 or q.dt != self.att_dt:
                    raise NotImplementedError("batch: unexpected attitude PID set-up")
        self.thrust_base = _column([[p.thrust_base for p in pos]])[0]
        self.thrust_min = _column([[p.thrust_min for p in pos]])[0]
        self.thrust_scale = pos[0].thrust_scale if pos else 1000.0
        self.roll_limit = _column([[p.roll_limit for p in pos]])[0]
        self.pitch_limit = _column([[p.pitch_limit for p in pos]])[0]
        self.idle = _column([[float(int(f["powerDist.idleThrust"])) for f in full]])[0]
        self.has_idle = bool(np.any(self.idle != 0.0))
        hz = self.cfg.gyro_lpf_hz
        self.gyro_on = hz > 0.0
        gf = Lpf2p(1000.0, hz)  # FirmwareController: GYRO_LPF_SAMPLE_RATE
        self.gf = (gf.b0, gf.b1, gf.a1, gf.a2)

    def _setup_plant(self) -> None:
        """Plant and noise constants, read from the core's own objects (their read-only
        accessors): recomputing ``kf = ct·ρ·D⁴/3600`` here could round differently if the
        core ever changes its expression, and exactness would break silently."""
        vp = self.cfg.vehicle
        plant = Plant(vp)
        motors = plant.motors
        body = plant.body
        self.dt = vp.dt
        self.c3, self.c2, self.c1, self.c0 = vp.rpm_poly  # MotorModel's coefficients
        self.kf = motors.kf
        self.km = motors.km
        self.kfd = motors.kf * vp.arm_lever               # MotorModel.update's kf·d
        self.alpha = motors.lag_alpha
        self.max_step = motors.max_rpm_step
        self.inv_m = body.inv_mass
        self.inv_i = np.array(body.inv_inertia).reshape(3, 1)
        self.jj = np.array(body.gyro_coupling).reshape(3, 1)
        self.gravity = body.gravity
        self.mg = plant.weight
        self.bb_xy = vp.bbox_xy
        self.bb_z = vp.bbox_z
        self.rk4 = vp.integrator == "rk4"
        noise = SensorNoise(self.cfg.sensing, 0, self.dt)
        self.sigma = noise.sigma
        self.gm_a, gain = noise.gauss_markov
        self.gm_gain_sigma = gain * self.sigma if self.gm_a != 0.0 else None

    def _setup_plan(self) -> None:
        plan = self.plan
        wps = plan.waypoints
        self.n_wp = len(wps)
        self.wp = np.array([w.position for w in wps], dtype=float).T.copy()  # (3, n_wp)
        self.hold_ticks = np.array([round(w.hold / self.dt) for w in wps], dtype=np.int64)
        self.tol2 = plan.tolerance * plan.tolerance
        self.yaw_sp = plan.yaw_deg
        self.max_tick = int(round(plan.timeout / self.dt))
        self.wp_dir = waypoint_directions(plan).T.copy()       # (3, n_wp)
        self.k_first = first_position_tick()

    def _setup_state(self) -> None:
        n = self.n_total
        self.n = n
        self.fid = np.arange(n)
        self.live = np.ones(n, dtype=bool)
        # Plant state, one row per variable (rows: see the module constants' comment):
        # at rest, level, on the ground (Plant.reset).
        self.X = np.zeros((17, n))
        self.X[11] = 1.0
        self.R = np.zeros((4, n))             # rotor RPM
        self.on_ground = np.ones(n, dtype=bool)
        self.any_on_ground = True
        # firmware state (3, n) blocks; gyro in legacy sign (x, −y, z)
        z3 = lambda: np.zeros((3, n))  # noqa: E731
        self.gd1, self.gd2 = z3(), z3()
        self.att_prev, self.att_i = z3(), z3()
        self.rate_prev, self.rate_i = z3(), z3()
        self.pos_prev, self.pos_i, self.pos_d1, self.pos_d2 = z3(), z3(), z3(), z3()
        self.vel_prev, self.vel_i, self.vel_d1, self.vel_d2 = z3(), z3(), z3(), z3()
        self.spa = z3()                        # roll_sp, pitch_sp (legacy), yaw_sp (deg)
        self.thr = np.zeros(n)                 # control thrust
        self.ctl = z3()                        # rate-PID int16 outputs (roll, pitch, yaw)
        # commander
        nw = self.n_wp
        self.status = np.full(n, _WAITING, dtype=np.int8)
        self.index = np.zeros(n, dtype=np.int64)
        self.hold_start = np.full(n, -1, dtype=np.int64)
        self.t_start = np.full((nw, n), -1, dtype=np.int64)
        self.t_reached = np.full((nw, n), -1, dtype=np.int64)
        self.t_done = np.full((nw, n), -1, dtype=np.int64)
        self.entries = np.zeros((nw, n), dtype=np.int64)
        self.t_first = np.full(n, -1, dtype=np.int64)
        self.sp = np.repeat(self.wp[:, :1], n, axis=1)  # current setpoint position
        self.sp_dir = np.repeat(self.wp_dir[:, :1], n, axis=1)  # its direction of travel
        self.ov_cur = np.zeros(n)               # running overshoot past the active waypoint
        # metrics
        self.xy2max = np.zeros(n)               # max of qx²+qy² (tilt = acos(1 − 2·this))
        self.overshoot = np.zeros((nw, n))
        # noise
        self.rngs = [np.random.Generator(np.random.PCG64(s)) for s in self.seeds]
        self.gm_state = np.zeros((12, n)) if self.gm_gain_sigma is not None else None
        self.nb: np.ndarray | None = None
        self.nb_cols: np.ndarray | None = None
        self.results: list[dict[str, Any] | None] = [None] * n
        self._dirty = 0
        self.n_done = 0
        # constant operands of the stacked expressions
        self._sgn3 = np.array([[1.0], [-1.0], [1.0]])
        self._deg = np.array([[_DEG], [-_DEG], [_DEG]])
        self._sig_col = self.sigma[:, None].copy()
        self._alloc()

    def _alloc(self) -> None:
        """Scratch arrays for the current width (after start-up and every compaction)."""
        n = self.n
        e = np.empty
        self.b_noise = e((12, n))
        for name in ("t1", "t2", "n3", "sq_true", "sq", "ang", "ang2", "h", "att",
                     "gyro", "pos", "gs1", "gs2", "gt", "gout", "e", "der", "rr", "tmp3",
                     "v", "e2", "der2", "tq", "ta", "dw", "dp"):
            setattr(self, "b_" + name, e((3, n)))
        for name in ("den", "sums_true", "sums", "rp", "ab2", "cd"):
            setattr(self, "b_" + name, e((2, n)))
        for name in ("ab", "u", "d", "dc", "rc", "w", "k", "kb", "sq4"):
            setattr(self, "b_" + name, e((4, n)))
        for name in ("t", "hi", "thrust", "fz", "hf", "vz", "nrm"):
            setattr(self, "b_" + name, e(n))
        self.b_tr = e((6, n))
        self.b_qe = e((6, n))
        self.b_m = e((4, n))
        self.b_mask = e((4, n), dtype=bool)
        self.b_c3 = e((3, n))
        self.b_c1 = e(n)
        self.b_in = e(n, dtype=bool)
        self.b_nq = e((5, n))
        self.b_v5 = e((5, n))
        self.b_l5 = e((5, n))
        self.b_t5 = e((5, n))
        self.b_r1 = e((3, n))
        self.b_r2 = e((3, n))
        self.b_vel = e((3, n))
        self.b_des = e((3, n))
        self.b_meas = e((3, n))
        self.b_pe = e((3, n))
        self.b_pd = e((3, n))
        self.b_pt = e((3, n))
        self.b_po = e((3, n))
        self.b_ps = e((3, n))
        self.b_cs = e(n)
        self.b_sn = e(n)
        self.b_yr = e(n)
        self.b_roll = e(n)
        self.b_pitch = e(n)
        self.b_pout = e((3, n))
        self.n_roll_limit = -self.roll_limit
        self.n_pitch_limit = -self.pitch_limit
        full = lambda col, rows: np.ascontiguousarray(np.broadcast_to(col, (rows, n)))  # noqa
        self.sgn3 = full(self._sgn3, 3)
        self.deg = full(self._deg, 3)
        self.sig_col = full(self._sig_col, 12)
        self.inv_i_full = full(self.inv_i, 3)
        self.jj_full = full(self.jj, 3)
        self.b_abs = e((17, n))

    # arrays whose last axis is the flight (compacted together)
    _COMPACT = ("fid", "live", "X", "R", "on_ground", "gd1", "gd2", "att_prev", "att_i",
                "rate_prev", "rate_i", "pos_prev", "pos_i", "pos_d1", "pos_d2", "vel_prev",
                "vel_i", "vel_d1", "vel_d2", "spa", "thr", "ctl", "status", "index",
                "hold_start", "t_start", "t_reached", "t_done", "entries", "t_first", "sp",
                "sp_dir", "ov_cur", "xy2max", "overshoot", "thrust_base", "thrust_min",
                "roll_limit", "pitch_limit", "idle", "gm_state")

    def _compact(self) -> None:
        """Drop the columns of finished flights (keeps the per-tick work proportional to the
        flights still flying)."""
        keep = np.nonzero(self.live)[0]
        n = self.n
        for name in self._COMPACT:
            a = getattr(self, name)
            if a is not None and a.shape[-1] == n:
                setattr(self, name, np.ascontiguousarray(a[..., keep]))
        for g in (self.g_pos, self.g_vel, self.g_att, self.g_rate):
            for attr in ("kp", "ki", "kd", "kff", "i_lim", "ni_lim", "o_lim", "no_lim"):
                a = getattr(g, attr)
                if a is not None and a.shape[-1] == n:
                    setattr(g, attr, np.ascontiguousarray(a[..., keep]))
        self.rngs = [self.rngs[j] for j in keep]
        self.nb_cols = keep if self.nb_cols is None else self.nb_cols[keep]
        self.n = len(keep)
        self._dirty = 0
        self.any_on_ground = bool(self.on_ground.any())
        self._alloc()

    # ------------------------------------------------------------------ noise
    def _noise_row(self, k: int) -> np.ndarray:
        """The 12 noise values of tick k for every column, (12, n).

        The white normals of a chunk are kept as drawn, (chunk, flights, 12), so that each
        flight's draw is one contiguous write; σ (or the Gauss–Markov recursion of
        ``SensorNoise._refill``) is applied per tick while transposing to (12, n), which
        gives the same products as ``white * sigma`` on the whole block.
        """
        c = self.chunk
        r = k % c
        if r == 0 or self.nb is None:
            n = self.n
            if self.nb is None or self.nb.shape[1] != n:
                self.nb = np.empty((c, n, 12))
                self._nb_tmp = np.empty((c, 12))
            nb = self.nb
            tmp = self._nb_tmp
            for j, rng in enumerate(self.rngs):
                rng.standard_normal(out=tmp)
                nb[:, j, :] = tmp
            self.nb_cols = None
        white = self.nb[r]
        if self.nb_cols is not None:
            white = white[self.nb_cols]
        if self.gm_gain_sigma is None:
            out = self.b_noise
            np.copyto(out, white.T)
            out *= self.sig_col
            return out
        # SensorNoise: state = a * state + gain * sigma * white[k]
        state = self.gm_state * self.gm_a
        state += self.gm_gain_sigma[:, None] * white.T
        self.gm_state = state
        return state

    # ------------------------------------------------------------------ sensing
    def _euler(self, q: np.ndarray, ang: np.ndarray, sq: np.ndarray, sums: np.ndarray
               ) -> None:
        """``quat_to_euler``: q is (6, n), rows (w, x, y, z, x, y), so that the permuted
        operands are views; → ang (3, n) roll, pitch, yaw. Leaves (x², y², z²) in ``sq``
        and (x² + y², y² + z²) in ``sums``."""
        w = q[0]
        t1 = self.b_t1
        t2 = self.b_t2
        n3 = self.b_n3
        den = self.b_den
        np.multiply(q[1:4], w, out=t1)           # wx, wy, wz
        np.multiply(q[2:5], q[3:6], out=t2)      # yz, zx, xy
        np.multiply(t2, self.sgn3, out=t2)       # yz, −zx, xy
        np.add(t1, t2, out=n3)                   # wx + yz, wy − zx, wz + xy
        n3 *= 2.0
        sinp = n3[1]
        np.minimum(sinp, 1.0, out=sinp)
        np.maximum(sinp, -1.0, out=sinp)
        np.multiply(q[1:4], q[1:4], out=sq)      # xx, yy, zz
        np.add(sq[0:2], sq[1:3], out=sums)       # xx + yy, yy + zz
        np.multiply(sums, 2.0, out=den)
        np.subtract(1.0, den, out=den)
        self.trig.atan2(n3[0::2], den, ang[0::2])
        self.trig.asin(sinp, ang[1])

    def _measure(self, noise: np.ndarray) -> np.ndarray:
        """``Sensors.measure`` → the noisy quaternion (6, n) (rows w, x, y, z, x, y)."""
        ang = self.b_ang
        self._euler(self.X[11:17], ang, self.b_sq_true, self.b_sums_true)
        ang += noise[6:9]
        yaw = ang[2]
        if not (np.minimum.reduce(yaw) > -_PI and np.maximum.reduce(yaw) <= _PI):
            for j in np.nonzero(~((yaw > -_PI) & (yaw <= _PI)))[0]:
                v = float(yaw[j])
                yaw[j] = math.atan2(math.sin(v), math.cos(v))
        h = np.multiply(ang, 0.5, out=self.b_h)
        tr = self.b_tr                           # cr, cp, cy, sr, sp, sy
        self.trig.cos(h, tr[0:3])
        self.trig.sin(h, tr[3:6])
        cr, cp, cy, sr, sp, sy = tr
        a, c, d, b = self.b_ab
        np.multiply(cr, cp, out=a)
        np.multiply(sr, sp, out=b)
        np.multiply(sr, cp, out=c)
        np.multiply(cr, sp, out=d)
        qe = self.b_qe                           # euler_to_quat (1-D rows: numpy's fast loop)
        t = self.b_c1
        np.multiply(a, cy, out=qe[0])            # w = a·cy + b·sy
        np.multiply(b, sy, out=t)
        qe[0] += t
        np.multiply(c, cy, out=qe[1])            # x = c·cy − d·sy
        np.multiply(d, sy, out=t)
        qe[1] -= t
        np.multiply(d, cy, out=qe[2])            # y = d·cy + c·sy
        np.multiply(c, sy, out=t)
        qe[2] += t
        np.multiply(a, sy, out=qe[3])            # z = a·sy − b·cy
        np.multiply(b, cy, out=t)
        qe[3] -= t
        qe[4:6] = qe[1:3]
        return qe

    def _rot(self, w: np.ndarray, u5: np.ndarray, v5: np.ndarray, out: np.ndarray) -> None:
        """``frames.rotate``: t = 2 (u × v), out = v + w t + u × t. ``u5``/``v5`` are
        (5, n) with rows (x, y, z, x, y), so the permuted factors are views."""
        t5 = self.b_t5
        t = t5[0:3]
        r1 = self.b_r1
        np.multiply(u5[1:4], v5[2:5], out=t)      # y·vz, z·vx, x·vy
        np.multiply(u5[2:5], v5[1:4], out=r1)     # z·vy, x·vz, y·vx
        t -= r1
        t *= 2.0
        t5[3:5] = t5[0:2]
        np.multiply(t, w, out=out)
        out += v5[0:3]
        np.multiply(u5[1:4], t5[2:5], out=r1)     # y·tz, z·tx, x·ty
        r2 = self.b_r2
        np.multiply(u5[2:5], t5[1:4], out=r2)     # z·ty, x·tz, y·tx
        r1 -= r2
        out += r1

    def _velocity(self, qe: np.ndarray, noise: np.ndarray) -> np.ndarray:
        """The controller's world velocity: ``rotate(qe, rotate_inverse(qe, v' + noise))``
        — the estimate's twist is in its body frame, and the onboard code rotates it back;
        v' is the true velocity as ``Sensors.measure`` gets it: ground_truth/odom's body
        twist rotated back with the true attitude."""
        X = self.X
        q = X[11:17]                              # true attitude, rows w, x, y, z, x, y
        v5 = self.b_v5
        v5[0:3] = X[3:6]
        v5[3:5] = v5[0:2]
        nq = np.negative(q[1:6], out=self.b_nq)
        l5 = self.b_l5
        self._rot(q[0], nq, v5, l5[0:3])          # truth_fields: the body twist
        l5[3:5] = l5[0:2]
        self._rot(q[0], q[1:6], l5, v5[0:3])      # Sensors.measure: back to world
        v5[0:3] += noise[3:6]
        v5[3:5] = v5[0:2]
        nq = np.negative(qe[1:6], out=self.b_nq)  # rotate_inverse: the conjugate
        l5 = self.b_l5
        self._rot(qe[0], nq, v5, l5[0:3])
        l5[3:5] = l5[0:2]
        vel = self.b_vel
        self._rot(qe[0], qe[1:6], l5, vel)
        return vel

    # ------------------------------------------------------------------ firmware pieces
    def _gyro_two(self, g: np.ndarray) -> np.ndarray:
        """The gyro low-pass applied twice to the same sample (firmware ticks 2k+1 and
        2k+2); the first output is never used (no rate loop on odd ticks), only its state."""
        b0, b1, a1, a2 = self.gf
        d1 = self.gd1
        d2 = self.gd2
        s1 = self.b_gs1
        s2 = self.b_gs2
        t = self.b_gt
        out = self.b_gout
        np.multiply(d1, a1, out=t)
        np.subtract(g, t, out=s1)
        np.multiply(d2, a2, out=t)
        s1 -= t
        np.multiply(s1, a1, out=t)
        np.subtract(g, t, out=s2)
        np.multiply(d1, a2, out=t)
        s2 -= t
        np.multiply(s2, b0, out=out)
        np.multiply(s1, b1, out=t)
        out += t
        np.multiply(d1, b0, out=t)
        out += t
        self.gd1, self.gd2, self.b_gs1, self.b_gs2 = s2, s1, d1, d2
        return out

    def _dfilter(self, x: np.ndarray, d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
        """``Lpf2p.apply`` of the position/velocity D filter, in place on ``x``; updates
        d1/d2 (s = x − a1·d1 − a2·d2; y = b0·s + b1·d1 + b2·d2)."""
        b0, b1, b2, a1, a2 = self.pf
        t = self.b_pt
        s = self.b_ps
        np.multiply(d1, a1, out=t)
        np.subtract(x, t, out=s)
        np.multiply(d2, a2, out=t)
        s -= t
        np.multiply(s, b0, out=x)
        np.multiply(d1, b1, out=t)
        x += t
        np.multiply(d2, b2, out=t)
        x += t
        np.copyto(d2, d1)
        np.copyto(d1, s)
        return x

    def _pid_pos(self, g: _Gains, des: np.ndarray, meas: np.ndarray, prev: np.ndarray,
                 integ: np.ndarray, d1: np.ndarray, d2: np.ndarray, out: np.ndarray
                 ) -> np.ndarray:
        """Three position/velocity PIDs (``Pid2021/2026.update`` with D filter, limits)."""
        dt = self.pos_dt
        e = np.subtract(des, meas, out=self.b_pe)
        t = self.b_pt
        np.multiply(e, g.kp, out=out)
        if g.has_i:
            np.multiply(e, dt, out=t)
            integ += t
            np.minimum(integ, g.i_lim, out=integ)
            np.maximum(integ, g.ni_lim, out=integ)
            np.multiply(integ, g.ki, out=t)
            out += t
        if g.has_d:
            deriv = self.b_pd
            if self.new:
                np.subtract(prev, meas, out=deriv)
            else:
                np.subtract(e, prev, out=deriv)
            deriv /= dt
            self._dfilter(deriv, d1, d2)
            deriv *= g.kd
            out += deriv
        if self.new:
            if g.has_ff:
                np.multiply(des, g.kff, out=t)
                out += t
            np.copyto(prev, meas)
        else:
            np.copyto(prev, e)
        np.minimum(out, g.o_lim, out=out)
        np.maximum(out, g.no_lim, out=out)
        return out

    def _position_stage(self, est_pos: np.ndarray, est_vel: np.ndarray, yaw_deg: np.ndarray
                        ) -> None:
        """``positionController`` + ``velocityController`` (modeAbs on every axis)."""
        yaw = np.multiply(yaw_deg, _DEG2RAD, out=self.b_yr)
        cs = self.b_cs
        sn = self.b_sn
        self.trig.cos(yaw, cs)
        self.trig.sin(yaw, sn)
        sp = self.sp
        vsp = self.b_po
        u = self.b_pout
        t = self.b_c1
        roll = self.b_roll
        pitch = self.b_pitch
        if self.new:
            # into the yaw-aligned frame: x_b = x·c + y·s, y_b = y·c − x·s
            des = self.b_des
            meas = self.b_meas
            np.multiply(sp[0], cs, out=des[0])
            np.multiply(sp[1], sn, out=t)
            des[0] += t
            np.multiply(sp[1], cs, out=des[1])
            np.multiply(sp[0], sn, out=t)
            des[1] -= t
            des[2] = sp[2]
            np.multiply(est_pos[0], cs, out=meas[0])
            np.multiply(est_pos[1], sn, out=t)
            meas[0] += t
            np.multiply(est_pos[1], cs, out=meas[1])
            np.multiply(est_pos[0], sn, out=t)
            meas[1] -= t
            meas[2] = est_pos[2]
            self._pid_pos(self.g_pos, des, meas, self.pos_prev, self.pos_i, self.pos_d1,
                          self.pos_d2, vsp)
            np.multiply(est_vel[0], cs, out=meas[0])
            np.multiply(est_vel[1], sn, out=t)
            meas[0] += t
            np.multiply(est_vel[1], cs, out=meas[1])
            np.multiply(est_vel[0], sn, out=t)
            meas[1] -= t
            meas[2] = est_vel[2]
            self._pid_pos(self.g_vel, vsp, meas, self.vel_prev, self.vel_i, self.vel_d1,
                          self.vel_d2, u)
            np.negative(u[0], out=pitch)
            np.negative(u[1], out=roll)
        else:
            # world-frame PIDs, output rotated by the yaw
            self._pid_pos(self.g_pos, sp, est_pos, self.pos_prev, self.pos_i, self.pos_d1,
                          self.pos_d2, vsp)
            self._pid_pos(self.g_vel, vsp, est_vel, self.vel_prev, self.vel_i, self.vel_d1,
                          self.vel_d2, u)
            np.multiply(u[0], cs, out=pitch)          # pitch = −(ux·c) − (uy·s)
            np.multiply(u[1], sn, out=t)
            pitch += t
            np.negative(pitch, out=pitch)
            np.multiply(u[0], sn, out=roll)           # roll = −(uy·c) + (ux·s)
            np.multiply(u[1], cs, out=t)
            roll -= t
        spa = self.spa
        np.minimum(roll, self.roll_limit, out=spa[0])
        np.maximum(spa[0], self.n_roll_limit, out=spa[0])
        np.minimum(pitch, self.pitch_limit, out=spa[1])
        np.maximum(spa[1], self.n_pitch_limit, out=spa[1])
        thr = self.thr
        np.multiply(u[2], self.thrust_scale, out=thr)
        thr += self.thrust_base
        np.maximum(thr, self.thrust_min, out=thr)
        if self.new:
            np.minimum(thr, _UINT16, out=thr)
            np.maximum(thr, 0.0, out=thr)

    @staticmethod
    def _wrap(x: np.ndarray) -> None:
        """Wrap once into ±180 (``if e > 180: e -= 360 elif e < -180: e += 360``)."""
        if np.maximum.reduce(x) > 180.0:
            np.subtract(x, 360.0, out=x, where=x > 180.0)
        if np.minimum.reduce(x) < -180.0:
            np.add(x, 360.0, out=x, where=x < -180.0)

    def _attitude_rate(self, att: np.ndarray, gyro: np.ndarray) -> None:
        """Attitude PIDs (deg → deg/s) then rate PIDs (deg/s → int16) into ``self.ctl``."""
        rr = self._pids3(self.spa, att, self.att_prev, self.att_i, self.g_att, self.b_e,
                         self.b_rr, self.b_der, wrap=True)
        v = self._pids3(rr, gyro, self.rate_prev, self.rate_i, self.g_rate, self.b_e2,
                        self.b_v, self.b_der2, wrap=False)
        ctl = self.ctl
        np.minimum(v, _INT16, out=ctl)
        np.maximum(ctl, -_INT16, out=ctl)
        np.trunc(ctl, out=ctl)

    def _pids3(self, sp: np.ndarray, meas: np.ndarray, prev: np.ndarray, integ: np.ndarray,
               g: Any, e: np.ndarray, out: np.ndarray, der: np.ndarray, wrap: bool
               ) -> np.ndarray:
        """Three PIDs as ``FirmwareController.step`` inlines them (roll, pitch, yaw rows;
        no filter, no output limit) → ``out``; ``wrap``: the yaw row's error, and on 2026.08
        its derivative's difference, wrapped once into ±180 (the attitude PIDs)."""
        dt = self.att_dt
        new = self.new
        tmp = self.b_tmp3
        np.subtract(sp, meas, out=e)
        if wrap:
            self._wrap(e[2])
        np.multiply(e, g.kp, out=out)
        if new:
            np.subtract(prev, meas, out=der)
            if wrap:
                self._wrap(der[2])
            np.copyto(prev, meas)
        else:
            np.subtract(e, prev, out=der)
            np.copyto(prev, e)
        if g.has_i:
            np.multiply(e, dt, out=tmp)
            integ += tmp
            np.minimum(integ, g.i_lim, out=integ)
            np.maximum(integ, g.ni_lim, out=integ)
            np.multiply(integ, g.ki, out=tmp)
            out += tmp
        if g.has_d:
            der /= dt
            der *= g.kd
            out += der
        if new and g.has_ff:
            np.multiply(sp, g.kff, out=tmp)
            out += tmp
        return out

    def _reset(self, est_pos: np.ndarray, att: np.ndarray, mask: np.ndarray | None,
               reinit: bool) -> None:
        """``_thrust_zero`` (reinit=False) or 2026 ``_reinitialize`` (reinit=True) on the
        columns of ``mask`` (None = all): PID resets, setpoint resets, filter resets."""
        def put(dst: np.ndarray, src: np.ndarray | float) -> None:
            if mask is None:
                dst[...] = src
            else:
                np.copyto(dst, src, where=mask)

        new = self.new
        if not reinit:
            put(self.ctl, 0.0)
        # attitudeControllerResetAllPID / positionControllerResetAllPID
        put(self.att_prev, att if new else 0.0)
        put(self.att_i, 0.0)
        put(self.rate_prev, 0.0)
        put(self.rate_i, 0.0)
        put(self.pos_prev, est_pos if new else 0.0)
        put(self.pos_i, 0.0)
        put(self.vel_prev, 0.0)
        put(self.vel_i, 0.0)
        if not reinit:
            put(self.spa[2], att[2])
        if new:
            # controllerPidReinitialize: filters, roll/pitch setpoint = current attitude
            for d in (self.pos_d1, self.pos_d2, self.vel_d1, self.vel_d2):
                put(d, 0.0)
            put(self.spa[0], att[0])
            put(self.spa[1], att[1])

    def _mix(self) -> np.ndarray:
        """Legacy X mixing + the variant's saturation → (4, n) PWM counts (floats)."""
        ctl = self.ctl
        t = np.floor(self.thr, out=self.b_t)      # int(thrust), thrust >= 0
        rp = np.multiply(ctl[0:2], 0.5, out=self.b_rp)
        np.trunc(rp, out=rp)                      # r = int16(roll/2), p = int16(pitch/2)
        ab = self.b_ab2
        np.subtract(t, rp[0], out=ab[0])          # a = T − r
        np.add(t, rp[0], out=ab[1])               # b = T + r
        cd = self.b_cd                            # control.yaw Y = −(yaw output)
        np.subtract(rp[1], ctl[2], out=cd[0])     # c = p + Y
        np.add(rp[1], ctl[2], out=cd[1])          # d = p − Y
        m = self.b_m
        np.add(ab[0], cd[0], out=m[0])            # m1 = a + c
        np.subtract(ab, cd, out=m[1:3])           # m2 = a − c, m3 = b − d
        np.add(ab[1], cd[1], out=m[3])            # m4 = b + d
        if self.new:
            hi = np.maximum.reduce(m, axis=0, out=self.b_hi)
            hi -= _UINT16
            np.maximum(hi, 0.0, out=hi)
            m -= hi
            np.maximum(m, self.idle, out=m)
        else:
            np.minimum(m, _UINT16, out=m)
            np.maximum(m, 0.0, out=m)
            if self.has_idle:
                np.maximum(m, self.idle, out=m)
        return m

    # ------------------------------------------------------------------ plant
    def _motors(self, pwm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``MotorModel.update`` → (total thrust (n,), body torques (3, n))."""
        u = np.multiply(pwm, self.c3, out=self.b_u)
        u += self.c2
        u *= pwm
        u += self.c1
        u *= pwm
        u += self.c0
        if not np.minimum.reduce(pwm, axis=None) > 0.0:
            np.putmask(u, pwm == 0.0, 0.0)        # PWM 0 = motor off
        r = self.R
        s = self.max_step
        d = np.subtract(u, r, out=self.b_d)
        if self.alpha < 1.0:
            # lag, then the ramp clamp: r + clamp(d) is exactly the scalar branches
            d *= self.alpha
            if s != math.inf:
                np.minimum(d, s, out=d)
                np.maximum(d, -s, out=d)
            r += d
        else:
            # no lag: the command unless the ramp clamps (then r ± s)
            if s != math.inf:
                dc = np.minimum(d, s, out=self.b_dc)
                np.maximum(dc, -s, out=dc)
                mask = np.not_equal(dc, d, out=self.b_mask)
                rc = np.add(r, dc, out=self.b_rc)
                np.putmask(u, mask, rc)
            self.R, self.b_u = u, r
            r = u
        w = np.multiply(r, r, out=self.b_w)
        thrust = np.add(w[0], w[1], out=self.b_thrust)
        thrust += w[2]
        thrust += w[3]
        thrust *= self.kf
        w1, w2, w3, w4 = w
        tq = self.b_tq
        tx, ty, tz = tq
        np.add(w3, w4, out=tx)                    # kfd·(w3 + w4 − w1 − w2)
        tx -= w1
        tx -= w2
        tx *= self.kfd
        np.add(w2, w3, out=ty)                    # kfd·(w2 + w3 − w1 − w4)
        ty -= w1
        ty -= w4
        ty *= self.kfd
        np.add(w2, w4, out=tz)                    # km·(w2 + w4 − w1 − w3)
        tz -= w1
        tz -= w3
        tz *= self.km
        return thrust, tq

    def _dq(self, q: np.ndarray, w: np.ndarray, out: np.ndarray) -> np.ndarray:
        """The bracket of q' = ½ q ⊗ (0, ω), rows (w, x, y, z), as the scalar code writes it:
        (−x p − y q − z r, w p + y r − z q, w q + z p − x r, w r + x q − y p).

        ``q`` is (6, n) w, x, y, z, x, y and ``w`` (5, n) p, q, r, p, q, so every product
        triple is one call on views."""
        kb = self.b_kb
        v = out[1:4]
        np.multiply(w[0:3], q[0], out=v)          # wp, wq, wr
        np.multiply(q[2:5], w[2:5], out=kb[0:3])  # yr, zp, xq
        v += kb[0:3]
        np.multiply(q[3:6], w[1:4], out=kb[0:3])  # zq, xr, yp
        v -= kb[0:3]
        np.multiply(q[1:4], w[0:3], out=kb[0:3])  # xp, yq, zr
        k0 = out[0]
        np.add(kb[0], kb[1], out=k0)
        k0 += kb[2]
        np.negative(k0, out=k0)
        return out

    def _dw(self, w: np.ndarray, ta: np.ndarray, out: np.ndarray) -> np.ndarray:
        """ω' rows (p, q, r): tx·inv_ixx + jx·q·r etc.; ``w`` is (5, n): p, q, r, p, q."""
        np.multiply(w[1:4], self.jj_full, out=out)  # jx·q, jy·r, jz·p
        out *= w[2:5]                             # ·r, ·p, ·q
        out += ta
        return out

    def _acc(self, q: np.ndarray, f: np.ndarray) -> np.ndarray:
        """RK4's a = f·(xz + wy, yz − wx, ½ − x² − y²); q rows (w, x, y, z, ...)."""
        a = np.empty((3, self.n))
        t = self.b_c1
        np.multiply(q[1], q[3], out=a[0])
        np.multiply(q[0], q[2], out=t)
        a[0] += t
        np.multiply(q[2], q[3], out=a[1])
        np.multiply(q[0], q[1], out=t)
        a[1] -= t
        np.multiply(q[1], q[1], out=a[2])
        np.subtract(0.5, a[2], out=a[2])
        np.multiply(q[2], q[2], out=t)
        a[2] -= t
        a *= f
        return a

    def _integrate(self, thrust: np.ndarray, tq: np.ndarray) -> None:
        X = self.X
        h = self.dt
        f = np.multiply(thrust, 2.0, out=self.b_fz)
        f *= self.inv_m
        ta = np.multiply(tq, self.inv_i_full, out=self.b_ta)
        if not self.rk4:
            # RigidBody.step_euler
            hf = np.multiply(f, h, out=self.b_hf)
            X[0:3] += np.multiply(X[3:6], h, out=self.b_dp)
            q = X[11:17]
            t = self.b_c1
            t2 = self.b_vz
            np.multiply(q[1], q[3], out=t)        # vx += h·f·(qx·qz + qw·qy)
            np.multiply(q[0], q[2], out=t2)
            t += t2
            t *= hf
            X[3] += t
            np.multiply(q[2], q[3], out=t)        # vy += h·f·(qy·qz − qw·qx)
            np.multiply(q[0], q[1], out=t2)
            t -= t2
            t *= hf
            X[4] += t
            sq = self.b_sq_true                                # x², y² of this q
            vz = np.subtract(0.5, sq[0], out=self.b_vz)
            vz -= sq[1]
            vz *= f
            vz -= self.gravity
            vz *= h
            X[5] += vz
            k = self._dq(X[11:17], X[6:11], self.b_k)
            k *= 0.5 * h
            k += X[11:15]
            dw = self._dw(X[6:11], ta, self.b_dw)
            dw *= h
            X[6:9] += dw
            X[9:11] = X[6:8]
            self._normalise(k)
            return
        # RigidBody.step_rk4
        g = self.gravity
        hh = 0.5 * h
        c = 0.5 * hh
        n = self.n
        q0 = X[11:17].copy()
        w0 = X[6:11].copy()
        qs = np.empty((6, n))
        ws = np.empty((5, n))

        def stage(q: np.ndarray, w: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            return (self._acc(q, f), self._dq(q, w, np.empty((4, n))),
                    self._dw(w, ta, np.empty((3, n))))

        def step(base_q: float, base_w: float, k: np.ndarray, p: np.ndarray) -> None:
            np.multiply(k, base_q, out=qs[0:4])
            qs[0:4] += q0[0:4]
            qs[4:6] = qs[1:3]
            np.multiply(p, base_w, out=ws[0:3])
            ws[0:3] += w0[0:3]
            ws[3:5] = ws[0:2]

        a1, k1, p1 = stage(q0, w0)
        step(c, hh, k1, p1)
        a2, k2, p2 = stage(qs, ws)
        step(c, hh, k2, p2)
        a3, k3, p3 = stage(qs, ws)
        step(hh, h, k3, p3)
        a4, k4, p4 = stage(qs, ws)
        h6 = h / 6.0
        hh6 = h * h6
        s = a1 + a2
        s += a3
        s *= hh6
        s += X[3:6] * h
        s[2] -= 0.5 * h * h * g
        X[0:3] += s
        s = a2 + a3
        s *= 2.0
        s += a1
        s += a4
        s *= h6
        X[3:6] += s
        X[5] -= h * g
        qn = k2 + k3
        qn *= 2.0
        qn += k1
        qn += k4
        qn *= 0.5 * h6
        qn += q0[0:4]
        t = p2 + p3
        t *= 2.0
        t += p1
        t += p4
        t *= h6
        t += w0[0:3]
        X[6:9] = t
        X[9:11] = X[6:8]
        self._normalise(qn)

    def _normalise(self, qn: np.ndarray) -> None:
        """``k = 1/sqrt(w² + x² + y² + z²)``, q = n·k, into the state (and its copy rows)."""
        sq = np.multiply(qn, qn, out=self.b_sq4)
        nrm = np.add(sq[0], sq[1], out=self.b_nrm)
        nrm += sq[2]
        nrm += sq[3]
        np.sqrt(nrm, out=nrm)
        np.divide(1.0, nrm, out=nrm)
        X = self.X
        np.multiply(qn, nrm, out=X[11:15])
        X[15:17] = X[12:14]

    def _rest(self, cols: np.ndarray) -> None:
        """``Plant._rest`` on a few columns (scalar maths: exact atan2/cos/sin)."""
        X = self.X
        for j in cols:
            qw, qx, qy, qz = (float(v) for v in X[11:15, j])
            yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            X[2:11, j] = 0.0   # z, velocity, body rates (and their copy rows)
            X[11, j] = math.cos(0.5 * yaw)
            X[12:14, j] = 0.0
            X[14, j] = math.sin(0.5 * yaw)
            X[15:17, j] = 0.0
            self.on_ground[j] = True
            self.any_on_ground = True

    def _plant_step(self, pwm: np.ndarray) -> np.ndarray | None:
        """``Plant.step``; returns the crash code per column (0 = none), or None if no
        flight crashed."""
        X = self.X
        thrust, tq = self._motors(pwm)
        crash = None
        rest = None
        if not np.minimum.reduce(X[2]) > 0.0:
            # the resting case (a flight at z <= 0 that cannot lift off): no integration
            rest = X[2] <= 0.0
            rest &= X[5] <= 0.0
            lift = 1.0 - 2.0 * self.b_sums_true[0]
            lift *= thrust
            rest &= lift < self.mg
            if not rest.any():
                rest = None
        og = self.on_ground
        if rest is not None and rest.all():
            fresh = np.nonzero(~og)[0]
        else:
            saved = X[:, rest] if rest is not None else None
            self._integrate(thrust, tq)
            if rest is not None:
                X[:, rest] = saved
            td = None
            if not np.minimum.reduce(X[2]) >= 0.0:
                # touchdown: z crossed 0 downward
                td = X[2] < 0.0
                xx = X[12] * X[12]
                xx += X[13] * X[13]
                tilt = td & (1.0 - 2.0 * xx < 0.0)
                if tilt.any():
                    cols = np.nonzero(tilt)[0]
                    X[2:6, cols] = 0.0
                    crash = np.zeros(self.n, dtype=np.int8)
                    crash[cols] = _TILT
                self._rest(np.nonzero(td & ~tilt)[0])
            if self.any_on_ground or td is not None:
                flying = np.ones(self.n, dtype=bool)
                if rest is not None:
                    flying &= ~rest
                if td is not None:
                    flying &= ~td
                og[flying] = False
                self.any_on_ground = bool(og.any())
            fresh = np.nonzero(rest & ~og)[0] if rest is not None else ()
        if len(fresh):
            self._rest(fresh)
        return self._check_crash(crash)

    def _check_crash(self, crash: np.ndarray | None) -> np.ndarray | None:
        """``Plant._check_crash`` on every column not crashed yet (the first reason wins).

        A cheap test first: when every |state| < 1e307 (so the scalar code's 13-term sum is
        finite), |x|, |y| <= box, |z| <= box and |qx|, |qy| <= ½ (so qx² + qy² <= ½),
        nothing can have crashed.
        """
        X = self.X
        a = np.abs(X, out=self.b_abs)
        m = np.maximum.reduce(a, axis=1).tolist()
        bb = self.bb_xy
        if (max(m) < 1e307 and m[0] <= bb and m[1] <= bb and m[2] <= self.bb_z
                and m[12] <= 0.5 and m[13] <= 0.5):
            return crash
        if crash is None:
            crash = np.zeros(self.n, dtype=np.int8)
        s = X[0] + X[1]
        for i in (2, 3, 4, 5, 11, 12, 13, 14, 6, 7, 8):  # px … vz, qw … qz, wx … wz
            s += X[i]
        s -= s
        nonfinite = s != 0.0
        xx = X[12] * X[12]
        xx += X[13] * X[13]
        tilt = xx > 0.5
        px, py, pz = X[0], X[1], X[2]
        bx = (px > bb) | (px < -bb)
        by = (py > bb) | (py < -bb)
        bz = pz > self.bb_z
        free = crash == 0
        for code, hit in ((_NONFINITE, nonfinite), (_TILT, tilt), (_BOX_X, bx), (_BOX_Y, by),
                          (_BOX_Z, bz)):
            hit = free & hit
            crash[hit] = code
            free &= ~hit
        return crash

    # ------------------------------------------------------------------ commander
    def _commander(self, k: int, est_pos: np.ndarray) -> np.ndarray:
        """``Commander.update`` on live columns; returns the columns that completed.

        The distance test runs on every column at once against the current setpoint
        (``self.sp``, the active waypoint); only flights inside their ball go through the
        per-flight hold logic, on index arrays.
        """
        live = self.live
        if k == self.k_first:
            wait = live & (self.status == _WAITING)
            self.status[wait] = _FLYING
            self.t_first[wait] = k
            self.t_start[0, wait] = k
        d = np.subtract(est_pos, self.sp, out=self.b_c3)
        d *= d
        dist = np.add(d[0], d[1], out=self.b_c1)
        dist += d[2]
        inside = np.less_equal(dist, self.tol2, out=self.b_in)
        np.putmask(self.hold_start, ~inside, -1)     # left (or not in) the ball
        inside &= live
        cols = np.nonzero(inside)[0]
        if not len(cols):
            return cols
        done_cols = []
        wp = self.wp
        idx = self.index[cols]
        moved = []
        while True:
            fresh = self.hold_start[cols] == -1
            if fresh.any():
                fc = cols[fresh]
                fi = idx[fresh]
                self.hold_start[fc] = k
                self.entries[fi, fc] += 1
                first = self.t_reached[fi, fc] == -1
                self.t_reached[fi[first], fc[first]] = k
            held = (k - self.hold_start[cols]) >= self.hold_ticks[idx]
            cols = cols[held]
            idx = idx[held]
            if not len(cols):
                break
            self.t_done[idx, cols] = k
            self.hold_start[cols] = -1
            self.overshoot[idx, cols] = self.ov_cur[cols]   # close this waypoint's window
            self.ov_cur[cols] = 0.0
            idx = idx + 1
            self.index[cols] = idx
            fin = idx >= self.n_wp
            if fin.any():
                fc = cols[fin]
                self.status[fc] = _COMPLETE
                done_cols.append(fc)
                cols = cols[~fin]
                idx = idx[~fin]
            if not len(cols):
                break
            self.t_start[idx, cols] = k
            moved.append(cols)
            # a hold-0 waypoint may be passed in the same tick as the next one starts
            d = est_pos[:, cols] - wp[:, idx]
            d *= d
            dist = d[0] + d[1]
            dist += d[2]
            inside = dist <= self.tol2
            cols = cols[inside]
            idx = idx[inside]
            if not len(cols):
                break
        if moved:
            m = np.unique(np.concatenate(moved))
            i = np.minimum(self.index[m], self.n_wp - 1)
            self.sp[:, m] = wp[:, i]
            self.sp_dir[:, m] = self.wp_dir[:, i]
        return np.concatenate(done_cols) if done_cols else np.zeros(0, dtype=np.int64)

    def _overshoot(self) -> None:
        """Largest travel past the active waypoint along the direction of travel (true
        position, position ticks while flying): a running max per flight, stored per
        waypoint when the commander moves on."""
        d = np.subtract(self.X[0:3], self.sp, out=self.b_c3)
        d *= self.sp_dir
        proj = np.add(d[0], d[1], out=self.b_c1)
        proj += d[2]
        np.maximum(self.ov_cur, proj, out=self.ov_cur)

    # ------------------------------------------------------------------ results
    def _finish(self, cols: np.ndarray, status: int, k_end: int, k_loop: int,
                crash: np.ndarray | None = None) -> None:
        """Freeze ``cols``: take their summary now (t_end = k_end, ticks = k_loop + 1)."""
        for j in cols:
            j = int(j)
            if not self.live[j]:
                continue
            self.live[j] = False
            self._dirty += 1
            self.n_done += 1
            if status == _COMPLETE:
                reason = ""
            elif status == _TIMEOUT:
                reason = f"plan not complete after timeout {self.plan.timeout:g} s"
            else:
                reason = self._crash_reason(int(crash[j]), j)
                # the state that crashed is never measured: count it in the max tilt
                qx, qy = float(self.X[12, j]), float(self.X[13, j])
                self.xy2max[j] = max(float(self.xy2max[j]), qx * qx + qy * qy)
            self.results[int(self.fid[j])] = self._summary(j, status, k_end, k_loop, reason)

    def _crash_reason(self, code: int, j: int) -> str:
        px, py, pz = (float(v) for v in self.X[0:3, j])
        return crash_reason(code, px, py, pz, self.bb_xy, self.bb_z)

    def _summary(self, j: int, status: int, k_end: int, k_loop: int, reason: str
                 ) -> dict[str, Any]:
        """``RunResult.to_dict()`` fields (Commander.summary arithmetic) + sweep metrics."""
        over_j = self.overshoot[:, j].copy()
        i = int(self.index[j])
        if i < self.n_wp:  # the waypoint still active when the flight ended
            over_j[i] = max(over_j[i], float(self.ov_cur[j]))
        fid = int(self.fid[j])
        return flight_summary(self.plan, self.dt, _STATUS[status], reason, k_end, k_loop,
                              int(self.t_first[j]), self.t_start[:, j].tolist(),
                              self.t_reached[:, j].tolist(), self.t_done[:, j].tolist(),
                              self.entries[:, j].tolist(), over_j.tolist(),
                              float(self.xy2max[j]), self.seeds[fid], self.overrides[fid])

    # ------------------------------------------------------------------ the loop
    def run(self, progress: ProgressFn | None = None, progress_every: int = 250
            ) -> list[dict[str, Any]]:
        """Fly every flight to its end; summaries in input order."""
        with np.errstate(all="ignore"):
            self._run(progress, progress_every)
        return [r for r in self.results if r is not None]

    def _run(self, progress: ProgressFn | None, progress_every: int) -> None:
        k = 0
        new = self.new
        k_first = self.k_first
        total = self.n_total
        # After the first position update the thrust is >= thrustMin (both variants), so
        # control.thrust == 0 -- the reset of every PID -- can only happen if thrustMin is 0.
        zero_possible = bool(np.any(self.thrust_min <= 0.0))
        while self.n:
            noise = self._noise_row(k)
            X = self.X
            qe = self._measure(noise)
            np.maximum(self.xy2max, self.b_sums_true[0], out=self.xy2max)
            est_pos = np.add(X[0:3], noise[0:3], out=self.b_pos)
            position_tick = is_position_tick(k)
            completed = None
            if position_tick:
                if k > k_first:
                    self._overshoot()
                completed = self._commander(k, est_pos)
            # -- OnboardController.step: the estimate in the firmware's units
            self._euler(qe, self.b_ang2, self.b_sq, self.b_sums)
            att = np.multiply(self.b_ang2, self.deg, out=self.b_att)  # roll, legacy pitch, yaw
            gyro = np.add(X[6:9], noise[9:12], out=self.b_gyro)
            gyro *= self.deg                                     # deg/s, (x, −y, z)
            gf = self._gyro_two(gyro) if self.gyro_on else gyro
            # firmware tick 2k+1
            if new and k == k_first:
                self._reset(est_pos, att, None, reinit=True)     # setpoint mode changed
            if (k <= k_first or zero_possible) and not np.minimum.reduce(self.thr) > 0.0:
                zero = self.thr == 0.0
                self._reset(est_pos, att, None if zero.all() else zero, reinit=False)
            # firmware tick 2k+2
            if k >= k_first:
                self.spa[2] = self.yaw_sp
                if position_tick:
                    self._position_stage(est_pos, self._velocity(qe, noise), att[2])
                self._attitude_rate(att, gf)
            else:
                self.thr[:] = 0.0
                self.spa[0] = 0.0
                self.spa[1] = 0.0
            if (k < k_first or zero_possible) and not np.minimum.reduce(self.thr) > 0.0:
                zero = self.thr == 0.0
                self._reset(est_pos, att, None if zero.all() else zero, reinit=False)
            pwm = self._mix()
            # -- run_fast: complete? timeout? plant step, crashed?
            if completed is not None and len(completed):
                self._finish(completed, _COMPLETE, k, k)
            if k >= self.max_tick:
                self._finish(np.nonzero(self.live)[0], _TIMEOUT, k, k)
                break
            crash = self._plant_step(pwm)
            k += 1
            if crash is not None:
                self._finish(np.nonzero((crash != 0) & self.live)[0], _CRASHED, k, k, crash)
            if self._dirty and (self._dirty * 16 >= self.n or k % 64 == 0
                                or not self.live.any()):
                self._compact()
            if progress is not None and k % progress_every == 0:
                progress(self.n_done, total, k)
        if progress is not None:
            progress(total, total, k)
