"""The compiled kernel: ``run_fast``'s loop as numba-compiled code, flights as SIMD lanes.

The project's second implementation of the per-tick maths (the first, the reference, is the
readable core the nodes run): it flies ``fly --fast`` (one flight, with its per-tick
telemetry rows) and the batch (sweeps, tuning). Why compiled: in CPython the reference's
function calls cost far more than its arithmetic; compiled, a flight-tick costs what its
arithmetic, its nine C-library calls and its 12 normals cost. :mod:`.compiled` drives this
module (threads, the recorded flight, summaries).

**Sequence plans** (``c.seq``): instead of the waypoint commander, before each firmware tick
every lane's stabilizer setpoint path (:func:`.kernel_commander.commander_tick`: commander,
supervisor, high-level commander) gives the setpoint, whose every field and mode the
controller stages handle as ``FirmwareController._controller_pid`` does (per-axis modeAbs,
the setpoint's velocity, body-frame velocity, manual thrust and roll/pitch, rate mode, yaw
rate and quaternion yaw, ``pid_attitude.yawMaxDelta``), and the supervisor may stop the
motors. Commands are handed to reference stabilizers between calls
(:mod:`.compiled_sequence`). A waypoint plan's lanes hold x, y, z and yaw modeAbs, and its
firmware tick skips the other modes' branches (``general``).

**Exactness.** Each function here is the reference core's function of the same name written
out again operation by operation, in the same order and association: the plant, noise and
estimate on float64, the firmware on float32 as the firmware computes (firmware/cfloat.py):
``SensorNoise.sample`` (numpy's PCG64 and ziggurat, below), ``Sensors.measure``
(``quat_to_euler``, ``euler_to_quat``, ``rotate_inverse``), ``OnboardController.step``,
``FirmwareController.step`` (gyro low-pass, ``AttitudeController`` with its attitude and
rate PIDs), ``PositionController20xx.update`` with ``Pid20xx.update`` and ``Lpf2p.apply``,
``mix_legacy`` with the variant's saturation, ``MotorModel.update``,
``RigidBody.step_euler``/``step_rk4`` (``rigid_body.drag_acceleration`` is the reference
function itself, compiled), ``Plant.step`` (ground contact, crash check) and
``Commander.update``; a plant tick runs ``sim/timing``'s firmware ticks in turn. That gives
the core's bits because

* IEEE 754 rounds +, −, ×, ÷ and sqrt identically here, in CPython floats and in NumPy's
  float32 scalars, and nothing is compiled with ``fastmath``: LLVM may then neither
  reassociate nor contract ``a·b + c`` into an FMA (numba emits no ``fmuladd``; the target's
  default fusion mode fuses only those). ``test_kernel_float32.py`` reads the generated code:
  no FMA instruction, and the firmware stages in single precision throughout (every
  constant they meet is a float32 one: a float64 literal would widen the expression);
* ``math.atan2/asin/sin/cos`` compile to calls of the C library CPython's :mod:`math`
  calls (``sqrt`` to the exact instruction). LLVM merges a sin and a cos of one argument
  into a ``sincos`` call, which in glibc gives ``sin``'s and ``cos``'s bits. Checked at
  run time, not assumed (:func:`~.compiled.kernel_trig_is_exact`). The firmware's
  ``sinf``/``cosf`` are those double functions of the float32 argument, rounded to float32;
* integer steps are the core's: ``int(v)`` truncations (int16 saturation, the mixer's
  float32 → int32), saturation on int64 as the core's on Python ints; the only ``x ** 2``
  of the core (``MotorModel.thrust``, recorded rotor thrust) is the C library's ``pow``
  with a run-time exponent (a literal 2.0 LLVM would turn into x·x, which differs);
* nothing is skipped: terms with a zero gain are computed (so signed zeros match), and the
  NaN guards of the PIDs and filters are kept;
* ``error_model="numpy"``: a float division by zero gives inf/NaN instead of raising. The
  core never divides by zero (dt > 0, a unit quaternion's norm), so this changes no
  result; it matters for speed — with Python's error model every function that divides
  and takes arrays reference-counts them (an atomic call each) on every call.

The constants are the core objects' own (their public read-outs, in :mod:`.compiled`),
never re-derived, except ``180/π`` (sim/onboard.py writes it as that literal) and the
firmware's float32 literals (``180.0f``, ``(float)M_PI``, …).

**Noise.** Each flight's normals are numpy's ``Generator(PCG64(seed)).standard_normal``
stream. With ``inline_noise`` the kernel computes it itself: the 128-bit LCG step (LLVM
``i128``), the XSL-RR output, and numpy's ziggurat with numpy's tables as numba's port of
``Generator`` has them — ~4 ns per normal, a third of numpy's own cost here; checked against
numpy at first use (:func:`~.compiled.kernel_normals_are_numpys`). Otherwise the normals
arrive in ``white``, drawn by numpy in chunks.

**Lanes.** A call flies up to :data:`LANES` flights in lockstep, every stage of a tick a
loop over them. Their state is copied into one block array, field-major (field f of lane
ln at ``f·LANES + ln``; see the comment at :data:`LANES`), so that the loops read and write
consecutive lanes of a field at offsets known at compile time: LLVM turns the arithmetic
stages (estimator, PIDs, filters, mixer, motors, integrator, crash checks) into SIMD
instructions. IEEE 754 rounds vector +, −, ×, ÷ and sqrt as the scalar ones and nothing is
reassociated or fused, so each lane keeps the core's bits. The firmware's float32 fields
are float32 values held in the float64 block (exact both ways). The C-library calls, the
commander, the normals and the rare branches stay scalar loops over the live lanes. The
vector stages run up to the last live lane (rounded up to 4), and a finished flight's lane
is parked (a drone at rest with zero gains) until the block ends.

**Layout.** Between calls, per-flight state lives in rows of a float64 array ``S`` (plant,
rotor RPM, gyro filter, setpoints, PID states, Gauss–Markov state, max tilt), an int64
array ``IS`` (controls, flags, commander, end of flight) and a uint64 array ``P`` (PCG64
state), so that a flight can stop at the end of a call and go on with the next; the named
offsets below index them, in the block arrays too. Gains are ``G[flight, pid, field]``,
limits ``L[flight, :]``. A lane draws its normals :data:`NZ_TICKS` ticks at a time (its
generator state in registers), never beyond the call's last tick, so ``P`` is exact
between calls; after a flight's end its row is ahead of the core's generator (unused).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.extending import intrinsic

from crazyflie_sil.batch import kernel_cache  # noqa: F401  (clears a stale numba cache)
from crazyflie_sil.batch.kernel_commander import CI_PLANNER, CI_PRIORITY, commander_tick
from crazyflie_sil.batch.kernel_layout import (
    N_SP,
    SP_ATT,
    SP_MODE,
    SP_POS,
    SP_QUAT,
    SP_RATE,
    SP_THRUST,
    SP_VBODY,
    SP_VEL,
)
from crazyflie_sil.batch.summaries import BOX_X, BOX_Y, BOX_Z, NONFINITE, TILT
from crazyflie_sil.flight.status import Status
from crazyflie_sil.model.rigid_body import drag_acceleration
from crazyflie_sil.sim.timing import ATTITUDE_DIVIDER, POSITION_DIVIDER

try:  # numpy's ziggurat tables, as numba's port of Generator.standard_normal uses them
    from numba.np.random._constants import fi_double as _FI
    from numba.np.random._constants import ki_double as _KI
    from numba.np.random._constants import wi_double as _WI
    from numba.np.random._constants import ziggurat_nor_inv_r as _ZIG_INV_R
    from numba.np.random._constants import ziggurat_nor_r as _ZIG_R
    HAVE_ZIGGURAT = True
except ImportError:  # pragma: no cover - a numba without them: numpy draws the noise
    _FI = _WI = np.zeros(256)
    _KI = np.zeros(256, dtype=np.uint64)
    _ZIG_R = _ZIG_INV_R = 0.0
    HAVE_ZIGGURAT = False

# ---------------------------------------------------------------- float state S[j, :]
PX, PY, PZ, VX, VY, VZ, QW, QX, QY, QZ, WX, WY, WZ = range(13)
R1, R2, R3, R4 = 13, 14, 15, 16                 # rotor RPM
GX1, GX2, GY1, GY2, GZ1, GZ2 = 17, 18, 19, 20, 21, 22   # gyro low-pass delay lines
ROLL_SP, PITCH_SP, YAW_SP, THRUST = 23, 24, 25, 26      # attitudeDesired, actuator thrust
PIDS = 27                                       # 12 PIDs x PID_SLOTS from here
PID_SLOTS = 4
PREV, INTEG, D1, D2 = range(4)  # PREV: previous error (2021.06) / measurement (2026.08)
GM = PIDS + 12 * PID_SLOTS                      # 12 Gauss-Markov noise states
XY2MAX = GM + 12                                # max of qx² + qy² (true attitude)
RR_SP, PR_SP, YR_SP = XY2MAX + 1, XY2MAX + 2, XY2MAX + 3  # rateDesired (last attitude tick)
TRK_SUM2, TRK_MAX2 = YR_SP + 1, YR_SP + 2       # sequence plans: Σ and max of the squared
#                                                 distance to the position setpoint tracked
N_FLOAT = (TRK_MAX2 + 1 + 7) // 8 * 8           # rows padded to whole 64-byte cache lines:
# threads fly neighbouring blocks of flights at the same time (no false sharing)

# ---------------------------------------------------------------- int state IS[j, :]
C_ROLL, C_PITCH, C_YAW = 0, 1, 2                # the last non-zero controls (int16)
PREV_MODE = 3                                   # the previous setpoint's modes (_mode_code)
ON_GROUND = 4
STATUS = 5
INDEX = 6                                       # commander: active waypoint
HOLD_START = 7                                  # commander: tick the hold began, -1 = none
T_FIRST = 8                                     # tick of the first setpoint, -1 = none
K_END = 9                                       # commander t_end tick
K_LOOP = 10                                     # run_fast's k when the loop ended
CRASH = 11                                      # crash code
DONE = 12
M1 = 13                                         # the motor commands m1 … m4 of the last tick
MC1 = 17                                        # sequence plans: the controller's own motor
#                                                 commands (M1 … holds them after the supervisor)
TRK_N = 21                                      # sequence plans: position ticks tracked
N_INT = 24                                      # padded to three cache lines

# ---------------------------------------------------------------- gains G[j, pid, field]
PID_X, PID_Y, PID_Z, PID_VX, PID_VY, PID_VZ = range(6)
PID_ROLL, PID_PITCH, PID_YAW, PID_RR, PID_PR, PID_YR = range(6, 12)
KP, KI, KD, KFF, ILIM, OLIM = range(6)
N_PIDS, N_FIELDS = 12, 6
# per-flight limits L[j, :]
L_THRUST_BASE, L_THRUST_MIN, L_ROLL_LIMIT, L_PITCH_LIMIT = range(4)
L_YAW_MAX_DELTA = 4                             # 2026.08 pid_attitude.yawMaxDelta (0 = off)
N_LIMITS = 5

# status codes: the Status enum's (flight/status.py; the numba code stores integers)
WAITING, FLYING, COMPLETE, CRASHED, TIMEOUT = (s.code for s in (
    Status.WAITING, Status.FLYING, Status.COMPLETE, Status.CRASHED, Status.TIMEOUT))
# crash codes (Plant._check_crash order): NONFINITE … BOX_Z, from .summaries

# ---------------------------------------------------------------- telemetry T[row, :]
# One row per plant tick of lane 0, when the caller records (``fly --fast``): what the
# reference loop hands its recording, in its units (sim/fast.py).
(T_K, T_PX, T_PY, T_PZ, T_LX, T_LY, T_LZ, T_QW, T_QX, T_QY, T_QZ, T_WX, T_WY, T_WZ,
 T_VWX, T_VWY, T_VWZ, T_RS1, T_RS2, T_RS3, T_RS4, T_RT1, T_RT2, T_RT3, T_RT4,
 T_EPX, T_EPY, T_EPZ, T_EQW, T_EQX, T_EQY, T_EQZ, T_ELX, T_ELY, T_ELZ, T_EWX, T_EWY, T_EWZ,
 T_M1, T_M2, T_M3, T_M4, T_ATT_R, T_ATT_P, T_ATT_Y, T_RATE_R, T_RATE_P, T_RATE_Y, T_THRUST,
 T_POS_TICK, T_SPX, T_SPY, T_SPZ, T_SPYAW, T_VSPX, T_VSPY, T_VSPZ, T_STATUS, T_INDEX
 ) = range(59)
N_TEL = 59
# Where each TELEMETRY field (crazyflie_sil/streams.py) sits in a row: a field added to
# the stream table needs its column here and its value in _record (checked at import by
# .compiled).
TELEMETRY_COLUMNS = {
    "position": T_PX, "quaternion": T_QW, "linear": T_LX, "omega": T_WX,
    "rotor_speed": T_RS1, "rotor_thrust": T_RT1, "est_position": T_EPX,
    "est_orientation": T_EQW, "est_linear": T_ELX, "est_angular": T_EWX,
    "velocity_world": T_VWX, "setpoint": T_SPX, "velocity_setpoint": T_VSPX,
    "pwm": T_M1, "attitude_setpoint": T_ATT_R, "rate_setpoint": T_RATE_R,
    "thrust": T_THRUST,
}

_INT16_MAX = 32767
_UINT16_MAX = 65535
_INT32_MAX = 2147483647
_INT32_MIN = -2147483648
# float32 constants (the firmware's ``180.0f`` …): a float64 literal would make the
# expression it meets float64
_f32 = np.float32
_F0 = _f32(0.0)
_F180 = _f32(180.0)
_F360 = _f32(360.0)
_PI_F = _f32(math.pi)                # (float)M_PI
_F_INT16_MAX = _f32(32767.0)
_F_UINT16_MAX = _f32(65535.0)
_F_INT32_MAX = _f32(2147483648.0)   # float32(INT32_MAX) rounds up to 2³¹
_F_INT32_MIN = _f32(-2147483648.0)
_F1 = _f32(1.0)
_F2 = _f32(2.0)
_F540 = _f32(540.0)
_RAD_TO_DEG = _F180 / _PI_F                 # math3d.h degrees(): (180.0f / M_PI_F) * x
_ATT_UPDATE_DT = _F1 / _f32(500.0)          # ATTITUDE_UPDATE_DT: (float)(1.0f/ATTITUDE_RATE)
_DISABLE, _ABS, _VELOCITY = 0, 1, 2         # stab_mode_t
POSITION_MODE_CODE = 1 + 3 + 9 + 243        # x, y, z and yaw modeAbs (_mode_code)


class Constants(NamedTuple):
    """Everything shared by the flights of a batch (plant, filters, plan, variant)."""

    new: bool            # firmware 2026.08 (else 2021.06)
    rk4: bool            # integrator
    gyro_on: bool        # gyro low-pass on
    correlated: bool     # Gauss-Markov noise (else white)
    inline_noise: bool   # normals from the PCG64 rows P (else from the ``white`` chunk)
    dt: float            # plant tick
    fw_n: int            # firmware ticks per plant tick (sim/timing.py)
    pos_dt: float        # position/velocity PID dt
    att_dt: float        # attitude/rate PID dt
    thrust_scale: float
    pf_b0: float         # position/velocity D filter (Lpf2p)
    pf_b1: float
    pf_b2: float
    pf_a1: float
    pf_a2: float
    gf_b0: float         # gyro low-pass (b2 = b0, as FirmwareController uses it)
    gf_b1: float
    gf_a1: float
    gf_a2: float
    c3: float            # MotorModel
    c2: float
    c1: float
    c0: float
    kf: float
    km: float
    arm: float
    alpha: float
    max_step: float
    inv_m: float         # RigidBody
    inv_ixx: float
    inv_iyy: float
    inv_izz: float
    jx: float
    jy: float
    jz: float
    gravity: float
    drag: bool           # rotor drag on (RigidBody.has_drag)
    dkx: float           # RigidBody.drag_per_mass
    dky: float
    dkz: float
    mg: float            # Plant
    bb_xy: float
    bb_z: float
    gm_a: float          # SensorNoise
    tol2: float          # Commander / plan
    yaw_sp: float        # controllerPid's attitude yaw setpoint (float32, capAngle'd)
    plan_yaw: float      # the plan's yaw as the commander sends it (deg)
    max_tick: int
    k_first: int         # the first position tick (a sequence plan's: its first command's)
    seq: bool            # a sequence plan (the stabilizer's setpoint path, no waypoints)
    k_complete: int      # a sequence plan's complete tick (SequenceClock.complete_tick)
    deg: float           # 180/π (sim/onboard.py)
    rpm_to_rad: float    # MotorModel's RPM → rad/s (telemetry)
    two: float           # 2.0 at run time: ``math.pow(r, two)`` is the C library's pow, as
    #                      ``MotorModel.thrust``'s ``r ** 2`` (a literal 2.0 LLVM makes r·r)


# ================================================================ noise: numpy's PCG64 + ziggurat
# A flight's generator state is a row of P (uint64): the 128-bit LCG state and increment
# of its numpy ``PCG64(seed)``, as ``bit_generator.state`` gives them.
P_STATE_HI, P_STATE_LO, P_INC_HI, P_INC_LO = range(4)
N_PCG = 8                                       # padded to one cache line
_PCG_MULT = (2549297995355413924 << 64) + 4865540595714422341  # PCG_DEFAULT_MULTIPLIER_128
_U0 = np.uint64(0)
_U1 = np.uint64(1)
_U8 = np.uint64(8)
_U11 = np.uint64(11)
_U58 = np.uint64(58)
_U63 = np.uint64(63)
_U64 = np.uint64(64)
_U255 = np.uint64(0xff)
_MANT52 = np.uint64(0x000fffffffffffff)
_TWO_M53 = 1.0 / 9007199254740992.0


@intrinsic
def _lcg128(typingctx: Any, s_hi: Any, s_lo: Any, i_hi: Any, i_lo: Any) -> Any:
    """PCG64's state step state·MULT + inc (mod 2^128) on LLVM's i128 → (hi, lo)."""
    u64 = types.uint64
    sig = types.UniTuple(u64, 2)(u64, u64, u64, u64)

    def codegen(context: Any, builder: ir.IRBuilder, signature: Any, args: Any) -> Any:
        shi, slo, ihi, ilo = args
        i128 = ir.IntType(128)
        sh = ir.Constant(i128, 64)

        def join(h: ir.Value, lo: ir.Value) -> ir.Value:
            return builder.or_(builder.shl(builder.zext(h, i128), sh), builder.zext(lo, i128))

        s = builder.add(builder.mul(join(shi, slo), ir.Constant(i128, _PCG_MULT)),
                        join(ihi, ilo))
        lo = builder.trunc(s, ir.IntType(64))
        hi = builder.trunc(builder.lshr(s, sh), ir.IntType(64))
        return context.make_tuple(builder, signature.return_type, (hi, lo))

    return sig, codegen


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _next64(s_hi: int, s_lo: int, i_hi: int, i_lo: int) -> tuple[int, int, int]:
    """numpy's ``pcg64_next64``: step, then the XSL-RR output of the new state."""
    s_hi, s_lo = _lcg128(s_hi, s_lo, i_hi, i_lo)
    rot = s_hi >> _U58
    x = s_hi ^ s_lo
    return (x >> rot) | (x << ((_U64 - rot) & _U63)), s_hi, s_lo


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _next_double(s_hi: int, s_lo: int, i_hi: int, i_lo: int) -> tuple[float, int, int]:
    """numpy's ``pcg64_next_double``: the top 53 bits of the next output in [0, 1)."""
    r, s_hi, s_lo = _next64(s_hi, s_lo, i_hi, i_lo)
    return float(r >> _U11) * _TWO_M53, s_hi, s_lo


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _normal(s_hi: int, s_lo: int, i_hi: int, i_lo: int) -> tuple[float, int, int]:
    """numpy's ``random_standard_normal`` (the ziggurat of ``Generator.standard_normal``,
    as numba ports it) on one PCG64 stream → (x, new state)."""
    while True:
        r, s_hi, s_lo = _next64(s_hi, s_lo, i_hi, i_lo)
        idx = r & _U255
        r >>= _U8
        sign = r & _U1
        rabs = (r >> _U1) & _MANT52
        x = rabs * _WI[idx]
        if sign & _U1:
            x = -x
        if rabs < _KI[idx]:
            return x, s_hi, s_lo
        if idx == _U0:
            while True:
                u, s_hi, s_lo = _next_double(s_hi, s_lo, i_hi, i_lo)
                xx = -_ZIG_INV_R * np.log1p(-u)
                u, s_hi, s_lo = _next_double(s_hi, s_lo, i_hi, i_lo)
                yy = -np.log1p(-u)
                if yy + yy > xx * xx:
                    if (rabs >> _U8) & _U1:
                        return -(_ZIG_R + xx), s_hi, s_lo
                    return _ZIG_R + xx, s_hi, s_lo
        else:
            u, s_hi, s_lo = _next_double(s_hi, s_lo, i_hi, i_lo)
            if (_FI[idx - _U1] - _FI[idx]) * u + _FI[idx] < np.exp(-0.5 * x * x):
                return x, s_hi, s_lo


@njit(cache=True, nogil=True, error_model="numpy")
def normals_probe(P: np.ndarray, out: np.ndarray) -> None:
    """``out[i] = `` the first normals of stream ``P[i]`` (advances ``P``): the kernel's
    generator, for the check against numpy."""
    for i in range(out.shape[0]):
        s_hi = P[i, P_STATE_HI]
        s_lo = P[i, P_STATE_LO]
        i_hi = P[i, P_INC_HI]
        i_lo = P[i, P_INC_LO]
        for q in range(out.shape[1]):
            out[i, q], s_hi, s_lo = _normal(s_hi, s_lo, i_hi, i_lo)
        P[i, P_STATE_HI] = s_hi
        P[i, P_STATE_LO] = s_lo


def pcg_rows(seeds: list[int]) -> np.ndarray:
    """The generator rows ``P`` of numpy ``PCG64(seed)`` for each seed."""
    P = np.zeros((len(seeds), N_PCG), dtype=np.uint64)
    mask = (1 << 64) - 1
    for i, seed in enumerate(seeds):
        st = np.random.PCG64(seed).state["state"]
        P[i, P_STATE_HI] = st["state"] >> 64
        P[i, P_STATE_LO] = st["state"] & mask
        P[i, P_INC_HI] = st["inc"] >> 64
        P[i, P_INC_LO] = st["inc"] & mask
    return P


# ================================================================ the block: lanes in columns
# A call flies up to LANES flights in lockstep. It copies their state into one float64
# array ``B`` and one int64 array ``BI``, field-major: field f of lane ln at
# ``f * LANES + ln``. Every stage of a tick is then a loop over the lanes of one field
# after another — the same scalar operations as the core, lane by lane, with the offsets
# known at compile time, which LLVM turns into SIMD instructions (AVX: 4 or 8 lanes per
# instruction). IEEE 754 vector +, −, ×, ÷ and sqrt round as the scalar ones, and without
# fastmath LLVM neither reassociates nor fuses, so a lane's bits are those of the scalar
# code. C-library calls, the commander and the rare branches (thrust-zero resets, ground
# contact) stay in scalar loops over the live lanes. ``B`` holds the
# mirror of ``S`` (fields 0 … N_FLOAT−1), then the lane's gains and limits, this tick's
# estimate in firmware units, its normals and temporaries; ``BI`` the mirror of ``IS``, then
# the idle thrust, the motor commands and temporaries.
LANES = 16
LN = LANES
NZ_TICKS = 16
"""Ticks of normals a lane draws at a time (inline noise): one lane's PCG64 in registers
for 192 draws in a row, instead of one draw per lane in turn through memory."""

_G0 = N_FLOAT                                   # gains: _G0 + pid·N_FIELDS + field
_L0 = _G0 + N_PIDS * N_FIELDS                   # limits: _L0 + L_*
_E0 = _L0 + N_LIMITS                            # the estimate in firmware units
_EPX, _EPY, _EPZ = _E0, _E0 + 1, _E0 + 2        # position estimate
_ATT_R, _ATT_P, _ATT_Y = _E0 + 3, _E0 + 4, _E0 + 5      # attitude, deg (legacy pitch)
_VELX, _VELY, _VELZ = _E0 + 6, _E0 + 7, _E0 + 8         # world velocity of the estimate
_GYX, _GYY, _GYZ = _E0 + 9, _E0 + 10, _E0 + 11          # gyro, deg/s (raw)
_W0 = _E0 + 12                                  # this tick's 12 normals, then 12 noise values
_GFX, _GFY, _GFZ = _W0 + 12, _W0 + 13, _W0 + 14          # gyro after the driver's low-pass
_TBX, _TBY, _TBZ = _W0 + 15, _W0 + 16, _W0 + 17          # ground_truth/odom's body twist
_VWX, _VWY, _VWZ = _W0 + 18, _W0 + 19, _W0 + 20          # the world velocity recovered
_EQW, _EQX, _EQY, _EQZ = _W0 + 21, _W0 + 22, _W0 + 23, _W0 + 24  # the estimate's quaternion
_ELX, _ELY, _ELZ = _W0 + 25, _W0 + 26, _W0 + 27          # the estimate's body twist
_T0 = _W0 + 28                                  # temporaries:
_TR_Y, _TR_X, _TP_S, _TY_Y, _TY_X = range(_T0, _T0 + 5)        # atan2/asin arguments (truth)
_HCR, _HSR, _HCP, _HSP, _HCY, _HSY = range(_T0 + 5, _T0 + 11)  # cos/sin of half angles
_ER_Y, _ER_X, _EP_S, _EY_Y, _EY_X = range(_T0 + 11, _T0 + 16)  # atan2/asin arguments (est.)
_COSYAW, _SINYAW, _SPX, _SPY, _SPZ = range(_T0 + 16, _T0 + 21)  # position stage inputs
_DES_X, _MEAS_X, _DES_Y, _MEAS_Y, _MEAS_VX, _MEAS_VY = range(_T0 + 21, _T0 + 27)
_VX_SP, _VY_SP, _VZ_SP, _UX, _UY, _UVZ = range(_T0 + 27, _T0 + 33)   # PID outputs
_NGYY, _RRO, _PRO, _YRO = range(_T0 + 33, _T0 + 37)   # rate PID input and outputs
# the setpoint the controller gets this firmware tick (position in _SPX …, above): the
# rest of its fields, float32 values (sequence plans; a waypoint plan's lanes hold zeros,
# their plan's yaw in _SATY and modeAbs flags)
_SVX, _SVY, _SVZ = range(_T0 + 37, _T0 + 40)             # velocity
_SATR, _SATP, _SATY = range(_T0 + 40, _T0 + 43)          # attitude roll, pitch, yaw (deg)
_SRTR, _SRTP, _SRTY = range(_T0 + 43, _T0 + 46)          # attitude rate (deg/s)
_SQX, _SQY, _SQZ, _SQW = range(_T0 + 46, _T0 + 50)       # attitude quaternion
_STH = _T0 + 50                                          # thrust
_ABX, _ABY, _ABZ, _VBODY = range(_T0 + 51, _T0 + 55)     # modeAbs x/y/z, velocity_body (1/0)
N_B = _T0 + 55
_RR, _PR, _YR = RR_SP, PR_SP, YR_SP

_IDLE = N_INT                                   # powerDist.idleThrust
_M0 = M1                                        # motor commands m1 … m4
_RESTF = N_INT + 1                              # plant: the lane comes to rest this tick
_CRASHV = N_INT + 2                             # plant: crash code of this tick
_MODE = N_INT + 3                               # the setpoint's 7 modes (x … quat)
_NOSP = N_INT + 10                              # 1: no setpoint (a waypoint plan's start)
_MC = MC1
N_BI = N_INT + 11


# ---------------------------------------------------------------- lanes in and out
@njit(cache=True, nogil=True, error_model="numpy")
def _load_lane(B: np.ndarray, BI: np.ndarray, ln: int, S: np.ndarray, IS: np.ndarray,
               G: np.ndarray, L: np.ndarray, idle: np.ndarray, j: int) -> None:
    """Flight ``j``'s state, gains and limits into lane ``ln``."""
    for f in range(N_FLOAT):
        B[f * LN + ln] = S[j, f]
    for pid in range(N_PIDS):
        for fl in range(N_FIELDS):
            B[(_G0 + pid * N_FIELDS + fl) * LN + ln] = G[j, pid, fl]
    for f in range(N_LIMITS):
        B[(_L0 + f) * LN + ln] = L[j, f]
    for f in range(N_INT):
        BI[f * LN + ln] = IS[j, f]
    BI[_IDLE * LN + ln] = idle[j]


@njit(cache=True, nogil=True, error_model="numpy")
def _store_lane(B: np.ndarray, BI: np.ndarray, ln: int, S: np.ndarray, IS: np.ndarray,
                j: int) -> None:
    """Lane ``ln``'s state back into flight ``j``'s rows."""
    for f in range(N_FLOAT):
        S[j, f] = B[f * LN + ln]
    for f in range(N_INT):
        IS[j, f] = BI[f * LN + ln]


@njit(cache=True, nogil=True, error_model="numpy")
def _park_lane(B: np.ndarray, BI: np.ndarray, ln: int) -> None:
    """An empty lane: a drone at rest with zero gains, limits and thrust. The vector stages
    fly every lane; a finished flight's lane flies this from then on, finite and cheap (it
    never lifts off), and nothing of it is written back."""
    for f in range(N_B):
        B[f * LN + ln] = 0.0
    B[QW * LN + ln] = 1.0
    for f in range(N_BI):
        BI[f * LN + ln] = 0
    BI[ON_GROUND * LN + ln] = 1
    BI[STATUS * LN + ln] = COMPLETE
    BI[HOLD_START * LN + ln] = -1
    BI[T_FIRST * LN + ln] = -1


@njit(cache=True, nogil=True, error_model="numpy")
def _end_lane(B: np.ndarray, BI: np.ndarray, ln: int, S: np.ndarray, IS: np.ndarray,
              j: int) -> None:
    """Flight ``j`` (lane ``ln``) has ended: marked done, written back, its lane parked."""
    BI[DONE * LN + ln] = 1
    _store_lane(B, BI, ln, S, IS, j)
    _park_lane(B, BI, ln)


# ---------------------------------------------------------------- firmware stages (lanes)
# The firmware's arithmetic is float32 (firmware/cfloat.py): its fields in B are float32
# values held in float64 (exact), loaded with ``_f32`` (exact too, or the rounding of an
# input as the firmware's structs round it), computed on in float32 — every constant a
# float32 one — and stored back.
@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _constrain(v: np.float32, lo: np.float32, hi: np.float32) -> np.float32:
    """``cfloat.constrain``: ``fminf(hi, fmaxf(lo, v))``; NaN gives ``lo``."""
    if not v >= lo:
        return lo
    if v > hi:
        return hi
    return v


@njit(cache=True, nogil=True, error_model="numpy")
def _lanes_pid_pos(B: np.ndarray, nv: int, pid: int, des_f: int, meas_f: int, out_f: int, new: bool,
                   run_f: int, c: Constants) -> None:
    """``Pid2021.update`` / ``Pid2026.update`` with the D filter on, not a yaw angle, for
    every lane: ``B[out_f] = pid(B[des_f], B[meas_f])``; with ``run_f`` ≥ 0 a lane whose
    ``B[run_f]`` is 0 keeps its state (a position PID outside modeAbs is not called; its
    output is not used)."""
    b = (PIDS + pid * PID_SLOTS) * LN
    g = (_G0 + pid * N_FIELDS) * LN
    dt = _f32(c.pos_dt)
    a1 = _f32(c.pf_a1)
    a2 = _f32(c.pf_a2)
    b0 = _f32(c.pf_b0)
    b1 = _f32(c.pf_b1)
    b2 = _f32(c.pf_b2)
    for ln in range(nv):
        prev = _f32(B[b + PREV * LN + ln])
        integ = _f32(B[b + INTEG * LN + ln])
        d1 = _f32(B[b + D1 * LN + ln])
        d2 = _f32(B[b + D2 * LN + ln])
        kp = _f32(B[g + KP * LN + ln])
        ki = _f32(B[g + KI * LN + ln])
        kd = _f32(B[g + KD * LN + ln])
        kff = _f32(B[g + KFF * LN + ln])
        ilim = _f32(B[g + ILIM * LN + ln])
        olim = _f32(B[g + OLIM * LN + ln])
        des = _f32(B[des_f * LN + ln])
        meas = _f32(B[meas_f * LN + ln])
        error = des - meas
        output = _F0 + kp * error
        if new:
            deriv = -(meas - prev) / dt
            prev = meas
        else:
            deriv = (error - prev) / dt
            prev = error
        # Lpf2p.apply
        sf = deriv - d1 * a1 - d2 * a2
        if sf - sf != _F0:
            sf = deriv
        deriv = sf * b0 + d1 * b1 + d2 * b2
        if deriv != deriv:
            deriv = _F0
        output = output + kd * deriv
        integ = integ + error * dt
        if ilim != _F0:
            integ = _constrain(integ, -ilim, ilim)
        output = output + ki * integ
        if new:
            output = output + kff * des
        if olim != _F0:
            output = _constrain(output, -olim, olim)
        # not run: the state kept (a select, so the loop stays SIMD; run_f < 0 is loop-
        # invariant, and LLVM unswitches the loop on it)
        keep = run_f >= 0 and B[run_f * LN + ln] == 0.0
        B[b + PREV * LN + ln] = B[b + PREV * LN + ln] if keep else prev
        B[b + INTEG * LN + ln] = B[b + INTEG * LN + ln] if keep else integ
        B[b + D1 * LN + ln] = B[b + D1 * LN + ln] if keep else sf
        B[b + D2 * LN + ln] = B[b + D2 * LN + ln] if keep else d1
        B[out_f * LN + ln] = output


@njit(cache=True, nogil=True, error_model="numpy")
def _lanes_pid_att(B: np.ndarray, nv: int, pid: int, sp_f: int, meas_f: int, out_f: int, new: bool,
                   yaw: bool, dt64: float) -> None:
    """``Pid2021.update`` / ``Pid2026.update`` of one attitude or rate PID (no filter, no
    output limit, an integration limit; ``yaw``: the error, and on 2026.08 the derivative's
    difference, wrapped once into ±180), for every lane: ``B[out_f] = pid(B[sp_f],
    B[meas_f])``."""
    b = (PIDS + pid * PID_SLOTS) * LN
    g = (_G0 + pid * N_FIELDS) * LN
    dt = _f32(dt64)
    for ln in range(nv):
        prev = _f32(B[b + PREV * LN + ln])
        integ = _f32(B[b + INTEG * LN + ln])
        kp = _f32(B[g + KP * LN + ln])
        ki = _f32(B[g + KI * LN + ln])
        kd = _f32(B[g + KD * LN + ln])
        kff = _f32(B[g + KFF * LN + ln])
        lim = _f32(B[g + ILIM * LN + ln])
        sp = _f32(B[sp_f * LN + ln])
        meas = _f32(B[meas_f * LN + ln])
        e = sp - meas
        if yaw:
            if e > _F180:
                e = e - _F360
            elif e < -_F180:
                e = e + _F360
        out = _F0 + kp * e
        if new:
            delta = -(meas - prev)
            if yaw:
                if delta > _F180:
                    delta = delta - _F360
                elif delta < -_F180:
                    delta = delta + _F360
            deriv = delta / dt
            prev = meas
        else:
            deriv = (e - prev) / dt
            prev = e
        if deriv != deriv:
            deriv = _F0
        out = out + kd * deriv
        i = _constrain(integ + e * dt, -lim, lim)
        out = out + ki * i
        if new:
            out = out + kff * sp
        B[b + PREV * LN + ln] = prev
        B[b + INTEG * LN + ln] = i
        B[out_f * LN + ln] = out


@njit(cache=True, nogil=True, error_model="numpy")
def _lanes_gyro_lpf(B: np.ndarray, nv: int, i1: int, raw_f: int, out_f: int, c: Constants
                    ) -> None:
    """One gyro axis into ``sensorData.gyro`` (float32) and through the driver's low-pass
    (``Lpf2p.apply`` with b2 = b0), one firmware tick, for every lane: ``B[out_f] =
    lpf(B[raw_f])``."""
    a1 = _f32(c.gf_a1)
    a2 = _f32(c.gf_a2)
    b0 = _f32(c.gf_b0)
    b1 = _f32(c.gf_b1)
    for ln in range(nv):
        g = _f32(B[raw_f * LN + ln])
        d1 = _f32(B[i1 * LN + ln])
        d2 = _f32(B[(i1 + 1) * LN + ln])
        sf = g - d1 * a1 - d2 * a2
        if sf - sf != _F0:  # not finite → the input sample
            sf = g
        B[(i1 + 1) * LN + ln] = d1
        B[i1 * LN + ln] = sf
        B[out_f * LN + ln] = sf * b0 + d1 * b1 + d2 * b0


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _saturate_int16(v: np.float32) -> int:
    """``saturate_int16``: clamp to ±32767, truncate toward 0, NaN → 0."""
    if v > _F_INT16_MAX:
        return _INT16_MAX
    if v < -_F_INT16_MAX:
        return -_INT16_MAX
    if v == v:
        return np.int64(np.int32(v))  # via int32: a packed conversion (AVX2 has no f32→i64)
    return 0


@njit(cache=True, nogil=True, error_model="numpy")
def _reset_all(B: np.ndarray, ln: int, new: bool, x: np.float32, y: np.float32,
               z: np.float32, roll: np.float32, pitch: np.float32, yaw: np.float32) -> None:
    """``attitudeControllerResetAllPID`` + ``positionControllerResetAllPID``: integrals to
    0; previous error to 0 (``Pid2021.reset``) or previous measurement to the current value
    (``Pid2026.reset(actual)``: attitude and position, rates and velocities to 0)."""
    for pid in range(12):
        B[(PIDS + pid * PID_SLOTS + INTEG) * LN + ln] = 0.0
    b = PIDS + PREV
    B[(b + PID_ROLL * PID_SLOTS) * LN + ln] = roll if new else _F0
    B[(b + PID_PITCH * PID_SLOTS) * LN + ln] = pitch if new else _F0
    B[(b + PID_YAW * PID_SLOTS) * LN + ln] = yaw if new else _F0
    B[(b + PID_X * PID_SLOTS) * LN + ln] = x if new else _F0
    B[(b + PID_Y * PID_SLOTS) * LN + ln] = y if new else _F0
    B[(b + PID_Z * PID_SLOTS) * LN + ln] = z if new else _F0
    for pid in (PID_RR, PID_PR, PID_YR, PID_VX, PID_VY, PID_VZ):
        B[(b + pid * PID_SLOTS) * LN + ln] = 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def _reinitialize(B: np.ndarray, ln: int) -> None:
    """2026.08 ``controllerPidReinitialize`` with lane ``ln``'s estimate (as the float32
    ``state_t``): all PIDs reset, D filters zeroed, roll/pitch setpoint = current
    roll/pitch."""
    roll = _f32(B[_ATT_R * LN + ln])
    pitch = _f32(B[_ATT_P * LN + ln])
    _reset_all(B, ln, True, _f32(B[_EPX * LN + ln]), _f32(B[_EPY * LN + ln]),
               _f32(B[_EPZ * LN + ln]), roll, pitch, _f32(B[_ATT_Y * LN + ln]))
    for pid in range(6):
        B[(PIDS + pid * PID_SLOTS + D1) * LN + ln] = 0.0
        B[(PIDS + pid * PID_SLOTS + D2) * LN + ln] = 0.0
    B[ROLL_SP * LN + ln] = roll
    B[PITCH_SP * LN + ln] = pitch


@njit(cache=True, nogil=True, error_model="numpy")
def _thrust_zero(B: np.ndarray, BI: np.ndarray, ln: int, new: bool) -> None:
    """``FirmwareController._thrust_zero`` with lane ``ln``'s estimate: controls 0, all
    PIDs reset, yaw setpoint = yaw (and on 2026.08 ``controllerPidReinitialize``)."""
    yaw = _f32(B[_ATT_Y * LN + ln])
    BI[C_ROLL * LN + ln] = 0
    BI[C_PITCH * LN + ln] = 0
    BI[C_YAW * LN + ln] = 0
    _reset_all(B, ln, new, _f32(B[_EPX * LN + ln]), _f32(B[_EPY * LN + ln]),
               _f32(B[_EPZ * LN + ln]), _f32(B[_ATT_R * LN + ln]),
               _f32(B[_ATT_P * LN + ln]), yaw)
    B[YAW_SP * LN + ln] = yaw
    if new:
        _reinitialize(B, ln)


@njit(cache=True, nogil=True, error_model="numpy")
def _thrust_zero_idle(B: np.ndarray, BI: np.ndarray, ln: int, new: bool) -> None:
    """Thrust 0: :func:`_thrust_zero`, and the motors at the mixer's output for thrust 0."""
    _thrust_zero(B, BI, ln, new)
    m = BI[_IDLE * LN + ln]
    BI[_M0 * LN + ln] = m
    BI[(_M0 + 1) * LN + ln] = m
    BI[(_M0 + 2) * LN + ln] = m
    BI[(_M0 + 3) * LN + ln] = m


@njit(cache=True, nogil=True, error_model="numpy")
def _cap_angle(angle: np.float32) -> np.float32:
    """``controller.cap_angle``: ``capAngle``'s float32 loops, beyond ±540 their result
    computed in double as the reference does (it refuses ±2²⁷ and beyond, which no
    setpoint it accepts reaches)."""
    result = angle
    if result > _F540 or result < -_F540:
        x = np.float64(result)
        if x > 0.0:
            x = x - 360.0 * math.ceil((x - 180.0) / 360.0)
        else:
            x = x + 360.0 * math.ceil((-180.0 - x) / 360.0)
        result = _f32(x)
    while result > _F180:
        result = result - _F360
    while result < -_F180:
        result = result + _F360
    return result


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _yaw_setpoint(B: np.ndarray, BI: np.ndarray, ln: int, c: Constants) -> np.float32:
    """``FirmwareController._yaw_setpoint``: attitudeDesired.yaw of this attitude tick from
    lane ``ln``'s setpoint (``BI[_NOSP]``: a waypoint plan's "no setpoint", which holds the
    yaw setpoint on 2021.06)."""
    yaw_sp = _f32(B[YAW_SP * LN + ln])
    mode_yaw = BI[(_MODE + 5) * LN + ln]
    if mode_yaw == _VELOCITY:  # rate-controlled yaw moves the yaw angle setpoint
        yaw_sp = yaw_sp + _f32(B[_SRTY * LN + ln]) * _ATT_UPDATE_DT
        if c.new:
            yaw_sp = _cap_angle(yaw_sp)
            max_delta = _f32(B[(_L0 + L_YAW_MAX_DELTA) * LN + ln])
            if max_delta != _F0:
                yaw = _f32(B[_ATT_Y * LN + ln])
                delta = _cap_angle(yaw_sp - yaw)
                if delta > max_delta:
                    yaw_sp = yaw + max_delta
                elif delta < -max_delta:
                    yaw_sp = yaw - max_delta
    elif not c.new:
        if BI[_NOSP * LN + ln] == 0:
            yaw_sp = _f32(B[_SATY * LN + ln])
    elif mode_yaw == _ABS:
        yaw_sp = _f32(B[_SATY * LN + ln])
    elif BI[(_MODE + 6) * LN + ln] == _ABS:
        qx = _f32(B[_SQX * LN + ln])
        qy = _f32(B[_SQY * LN + ln])
        qz = _f32(B[_SQZ * LN + ln])
        qw = _f32(B[_SQW * LN + ln])
        q_yaw = _f32(math.atan2(np.float64(_F2 * (qw * qz + qx * qy)),
                                np.float64(_F1 - _F2 * (qy * qy + qz * qz))))
        yaw_sp = _RAD_TO_DEG * q_yaw
    return _cap_angle(yaw_sp)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _mode_code(BI: np.ndarray, ln: int) -> int:
    """Lane ``ln``'s seven modes as one integer (base 3): equal codes, equal mode structs
    (the firmware's ``memcmp``)."""
    code = 0
    for i in range(6, -1, -1):
        code = code * 3 + BI[(_MODE + i) * LN + ln]
    return code


@njit(cache=True, nogil=True, error_model="numpy")
def _lanes_position(B: np.ndarray, nv: int, c: Constants) -> None:
    """``PositionController2021/2026.update`` for every lane, from the setpoint
    (``_SPX…``, ``_SVX…``, the modeAbs flags ``_ABX…`` and ``_VBODY``; a waypoint plan's
    lanes: modeAbs on all axes) and the estimate, ``_COSYAW``/``_SINYAW`` of its yaw →
    ``ROLL_SP``, ``PITCH_SP``, ``THRUST``. The PIDs run in the same order in both variants;
    only their inputs and the output rotation differ. An axis outside modeAbs skips its
    position PID and takes the setpoint's velocity (world frame, or x, y yaw-aligned with
    ``velocity_body``)."""
    new = c.new
    seq = c.seq
    for ln in range(nv):
        cosyaw = _f32(B[_COSYAW * LN + ln])
        sinyaw = _f32(B[_SINYAW * LN + ln])
        sx = _f32(B[_SPX * LN + ln])
        sy = _f32(B[_SPY * LN + ln])
        x = _f32(B[_EPX * LN + ln])
        y = _f32(B[_EPY * LN + ln])
        vx = _f32(B[_VELX * LN + ln])
        vy = _f32(B[_VELY * LN + ln])
        if new:  # into the yaw-aligned frame
            des_x = sx * cosyaw + sy * sinyaw
            meas_x = x * cosyaw + y * sinyaw
            des_y = -sx * sinyaw + sy * cosyaw
            meas_y = -x * sinyaw + y * cosyaw
            meas_vx = vx * cosyaw + vy * sinyaw
            meas_vy = -vx * sinyaw + vy * cosyaw
        else:    # world frame
            des_x = sx
            meas_x = x
            des_y = sy
            meas_y = y
            meas_vx = vx
            meas_vy = vy
        B[_DES_X * LN + ln] = des_x
        B[_MEAS_X * LN + ln] = meas_x
        B[_DES_Y * LN + ln] = des_y
        B[_MEAS_Y * LN + ln] = meas_y
        B[_MEAS_VX * LN + ln] = meas_vx
        B[_MEAS_VY * LN + ln] = meas_vy
    _lanes_pid_pos(B, nv, PID_X, _DES_X, _MEAS_X, _VX_SP, new, _ABX if seq else -1, c)
    _lanes_pid_pos(B, nv, PID_Y, _DES_Y, _MEAS_Y, _VY_SP, new, _ABY if seq else -1, c)
    _lanes_pid_pos(B, nv, PID_Z, _SPZ, _EPZ, _VZ_SP, new, _ABZ if seq else -1, c)
    if seq:  # axes outside modeAbs: the setpoint's velocity
        for ln in range(nv):
            cosyaw = _f32(B[_COSYAW * LN + ln])
            sinyaw = _f32(B[_SINYAW * LN + ln])
            gvx = _f32(B[_SVX * LN + ln])
            gvy = _f32(B[_SVY * LN + ln])
            body = B[_VBODY * LN + ln] != 0.0
            if new:
                if B[_ABX * LN + ln] == 0.0:
                    B[_VX_SP * LN + ln] = gvx if body else gvx * cosyaw + gvy * sinyaw
                if B[_ABY * LN + ln] == 0.0:
                    B[_VY_SP * LN + ln] = gvy if body else gvy * cosyaw - gvx * sinyaw
            else:
                if B[_ABX * LN + ln] == 0.0:
                    B[_VX_SP * LN + ln] = gvx * cosyaw - gvy * sinyaw if body else gvx
                if B[_ABY * LN + ln] == 0.0:
                    B[_VY_SP * LN + ln] = gvy * cosyaw + gvx * sinyaw if body else gvy
            if B[_ABZ * LN + ln] == 0.0:
                B[_VZ_SP * LN + ln] = _f32(B[_SVZ * LN + ln])
    _lanes_pid_pos(B, nv, PID_VX, _VX_SP, _MEAS_VX, _UX, new, -1, c)
    _lanes_pid_pos(B, nv, PID_VY, _VY_SP, _MEAS_VY, _UY, new, -1, c)
    _lanes_pid_pos(B, nv, PID_VZ, _VZ_SP, _VELZ, _UVZ, new, -1, c)
    scale = _f32(c.thrust_scale)
    for ln in range(nv):
        ux = _f32(B[_UX * LN + ln])
        uy = _f32(B[_UY * LN + ln])
        cosyaw = _f32(B[_COSYAW * LN + ln])
        sinyaw = _f32(B[_SINYAW * LN + ln])
        roll_limit = _f32(B[(_L0 + L_ROLL_LIMIT) * LN + ln])
        pitch_limit = _f32(B[(_L0 + L_PITCH_LIMIT) * LN + ln])
        if new:
            pitch = -ux
            roll = -uy
        else:
            pitch = -(ux * cosyaw) - (uy * sinyaw)
            roll = -(uy * cosyaw) + (ux * sinyaw)
        roll = _constrain(roll, -roll_limit, roll_limit)
        pitch = _constrain(pitch, -pitch_limit, pitch_limit)
        # PositionController._thrust
        thrust = (_f32(B[_UVZ * LN + ln]) * scale
                  + _f32(B[(_L0 + L_THRUST_BASE) * LN + ln]))
        thrust_min = _f32(B[(_L0 + L_THRUST_MIN) * LN + ln])
        if thrust < thrust_min:
            thrust = thrust_min
        if new:
            thrust = _constrain(thrust, _F0, _F_UINT16_MAX)
        B[ROLL_SP * LN + ln] = roll
        B[PITCH_SP * LN + ln] = pitch
        B[THRUST * LN + ln] = thrust


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _to_int32(v: np.float32) -> int:
    """``cfloat.to_int32``: truncate toward 0, saturate, NaN → 0."""
    if v != v:
        return 0
    if v >= _F_INT32_MAX:
        return _INT32_MAX
    if v <= _F_INT32_MIN:
        return _INT32_MIN
    return np.int64(np.int32(v))  # in range: via int32, a packed conversion


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _saturate_motors(new: bool, m1: int, m2: int, m3: int, m4: int, idle: int
                     ) -> tuple[int, int, int, int]:
    """The variant's saturation (``saturate_cap`` / ``saturate_clamp``), then the idle
    thrust floor."""
    if new:  # saturate_cap
        hi = 0
        if m1 > hi:
            hi = m1
        if m2 > hi:
            hi = m2
        if m3 > hi:
            hi = m3
        if m4 > hi:
            hi = m4
        if hi > _UINT16_MAX:
            hi -= _UINT16_MAX
            m1 -= hi
            m2 -= hi
            m3 -= hi
            m4 -= hi
    else:  # saturate_clamp
        m1 = 0 if m1 < 0 else (_UINT16_MAX if m1 > _UINT16_MAX else m1)
        m2 = 0 if m2 < 0 else (_UINT16_MAX if m2 > _UINT16_MAX else m2)
        m3 = 0 if m3 < 0 else (_UINT16_MAX if m3 > _UINT16_MAX else m3)
        m4 = 0 if m4 < 0 else (_UINT16_MAX if m4 > _UINT16_MAX else m4)
    if m1 < idle:
        m1 = idle
    if m2 < idle:
        m2 = idle
    if m3 < idle:
        m3 = idle
    if m4 < idle:
        m4 = idle
    return m1, m2, m3, m4


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _half(v: int) -> int:
    """``(int16_t)(v / 2.0f)``: the exact half of an int16, truncated toward 0."""
    return v // 2 if v >= 0 else -(-v // 2)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _mix(thrust: np.float32, roll: int, pitch: int, yaw: int) -> tuple[int, int, int, int]:
    """``mix_legacy``: the float32 sums, left to right, each converted to int32."""
    r = _f32(_half(roll))
    p = _f32(_half(pitch))
    y = _f32(yaw)
    return (_to_int32(thrust - r + p + y), _to_int32(thrust - r - p - y),
            _to_int32(thrust + r - p + y), _to_int32(thrust + r + p - y))


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _lanes_attitude(B: np.ndarray, nv: int, c: Constants) -> None:
    """The three attitude PIDs for every lane → the rate setpoint ``_RR``, ``_PR``, ``_YR``."""
    new = c.new
    dt = c.att_dt
    _lanes_pid_att(B, nv, PID_ROLL, ROLL_SP, _ATT_R, _RR, new, False, dt)
    _lanes_pid_att(B, nv, PID_PITCH, PITCH_SP, _ATT_P, _PR, new, False, dt)
    _lanes_pid_att(B, nv, PID_YAW, YAW_SP, _ATT_Y, _YR, new, True, dt)


@njit(cache=True, nogil=True, error_model="numpy")
def _lanes_rates_and_mix(B: np.ndarray, BI: np.ndarray, nv: int, c: Constants) -> None:
    """The three rate PIDs, ``saturate_int16`` and the mixer for every lane (lanes with
    thrust 0 are redone in the scalar fix-up of :func:`_fly_lanes`)."""
    new = c.new
    dt = c.att_dt
    for ln in range(nv):
        B[_NGYY * LN + ln] = -_f32(B[_GFY * LN + ln])
    _lanes_pid_att(B, nv, PID_RR, _RR, _GFX, _RRO, new, False, dt)
    _lanes_pid_att(B, nv, PID_PR, _PR, _NGYY, _PRO, new, False, dt)
    _lanes_pid_att(B, nv, PID_YR, _YR, _GFZ, _YRO, new, False, dt)
    for ln in range(nv):
        c_roll = _saturate_int16(_f32(B[_RRO * LN + ln]))
        c_pitch = _saturate_int16(_f32(B[_PRO * LN + ln]))
        c_yaw = -_saturate_int16(_f32(B[_YRO * LN + ln]))
        m1, m2, m3, m4 = _mix(_f32(B[THRUST * LN + ln]), c_roll, c_pitch, c_yaw)
        m1, m2, m3, m4 = _saturate_motors(new, m1, m2, m3, m4, BI[_IDLE * LN + ln])
        BI[C_ROLL * LN + ln] = c_roll
        BI[C_PITCH * LN + ln] = c_pitch
        BI[C_YAW * LN + ln] = c_yaw
        BI[_M0 * LN + ln] = m1
        BI[(_M0 + 1) * LN + ln] = m2
        BI[(_M0 + 2) * LN + ln] = m3
        BI[(_M0 + 3) * LN + ln] = m4


# ================================================================ plant pieces (scalars)
_drag_acc = njit(cache=True, nogil=True, error_model="numpy", inline="always")(
    drag_acceleration)
"""``rigid_body.drag_acceleration`` itself, compiled (plain float arithmetic)."""


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _step_euler(px: float, py: float, pz: float, vx: float, vy: float, vz: float, qw: float,
                qx: float, qy: float, qz: float, p: float, q: float, r: float, thrust: float,
                tx: float, ty: float, tz: float, h: float, cx: float, cy: float, cz: float,
                c: Constants) -> tuple[float, ...]:
    """``RigidBody.step_euler`` → the new 13 state values (acceleration read-out left out:
    nothing here uses it); ``cx, cy, cz``: the rotor drag's K·Σω/m when ``c.drag``."""
    f = 2.0 * thrust * c.inv_m
    g = c.gravity
    px += h * vx
    py += h * vy
    pz += h * vz
    nvx = vx + h * f * (qx * qz + qw * qy)
    nvy = vy + h * f * (qy * qz - qw * qx)
    nvz = vz + h * (f * (0.5 - qx * qx - qy * qy) - g)
    if c.drag:
        dx, dy, dz = _drag_acc(qw, qx, qy, qz, vx, vy, vz, cx, cy, cz)
        nvx += h * dx
        nvy += h * dy
        nvz += h * dz
    hh = 0.5 * h
    nw = qw + hh * (-qx * p - qy * q - qz * r)
    nx = qx + hh * (qw * p + qy * r - qz * q)
    ny = qy + hh * (qw * q + qz * p - qx * r)
    nz = qz + hh * (qw * r + qx * q - qy * p)
    np_ = p + h * (tx * c.inv_ixx + c.jx * q * r)
    nq = q + h * (ty * c.inv_iyy + c.jy * r * p)
    nr = r + h * (tz * c.inv_izz + c.jz * p * q)
    k = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    return (px, py, pz, nvx, nvy, nvz, nw * k, nx * k, ny * k, nz * k, np_, nq, nr)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _rk4_slope(w: float, x: float, y: float, z: float, p: float, q: float, r: float,
               f: float, ax_: float, ay_: float, az_: float, jx: float, jy: float,
               jz: float, vx: float, vy: float, vz: float, cx: float, cy: float, cz: float,
               drag: bool) -> tuple[float, ...]:
    """One RK4 stage of ``RigidBody.step_rk4``: the thrust acceleration (gravity apart) plus,
    with ``drag``, the rotor drag at the stage's (q, v); the quaternion rate (halved, as
    there) and Euler's equations, at (q, ω); inlined, so the four stages are the core's
    operations exactly."""
    ax = f * (x * z + w * y)
    ay = f * (y * z - w * x)
    az = f * (0.5 - x * x - y * y)
    if drag:
        dx, dy, dz = _drag_acc(w, x, y, z, vx, vy, vz, cx, cy, cz)
        ax += dx
        ay += dy
        az += dz
    return (ax, ay, az,
            -x * p - y * q - z * r, w * p + y * r - z * q, w * q + z * p - x * r,
            w * r + x * q - y * p,
            ax_ + jx * q * r, ay_ + jy * r * p, az_ + jz * p * q)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _step_rk4(px: float, py: float, pz: float, vx: float, vy: float, vz: float, w0: float,
              x0: float, y0: float, z0: float, p0: float, q0: float, r0: float, thrust: float,
              tx: float, ty: float, tz: float, h: float, cx: float, cy: float, cz: float,
              c: Constants) -> tuple[float, ...]:
    """``RigidBody.step_rk4`` → the new 13 state values (acceleration read-out left out);
    with ``c.drag`` each stage's thrust acceleration gets the rotor drag at that stage's
    (q, v)."""
    f = 2.0 * thrust * c.inv_m
    g = c.gravity
    ax_ = tx * c.inv_ixx
    ay_ = ty * c.inv_iyy
    az_ = tz * c.inv_izz
    jx = c.jx
    jy = c.jy
    jz = c.jz
    drag = c.drag
    hh = 0.5 * h
    cc = 0.5 * hh
    a1x, a1y, a1z, kw1, kx1, ky1, kz1, kp1, kq1, kr1 = _rk4_slope(
        w0, x0, y0, z0, p0, q0, r0, f, ax_, ay_, az_, jx, jy, jz, vx, vy, vz,
        cx, cy, cz, drag)
    a2x, a2y, a2z, kw2, kx2, ky2, kz2, kp2, kq2, kr2 = _rk4_slope(
        w0 + cc * kw1, x0 + cc * kx1, y0 + cc * ky1, z0 + cc * kz1,
        p0 + hh * kp1, q0 + hh * kq1, r0 + hh * kr1, f, ax_, ay_, az_, jx, jy, jz,
        vx + hh * a1x, vy + hh * a1y, vz + hh * (a1z - g), cx, cy, cz, drag)
    a3x, a3y, a3z, kw3, kx3, ky3, kz3, kp3, kq3, kr3 = _rk4_slope(
        w0 + cc * kw2, x0 + cc * kx2, y0 + cc * ky2, z0 + cc * kz2,
        p0 + hh * kp2, q0 + hh * kq2, r0 + hh * kr2, f, ax_, ay_, az_, jx, jy, jz,
        vx + hh * a2x, vy + hh * a2y, vz + hh * (a2z - g), cx, cy, cz, drag)
    a4x, a4y, a4z, kw4, kx4, ky4, kz4, kp4, kq4, kr4 = _rk4_slope(
        w0 + hh * kw3, x0 + hh * kx3, y0 + hh * ky3, z0 + hh * kz3,
        p0 + h * kp3, q0 + h * kq3, r0 + h * kr3, f, ax_, ay_, az_, jx, jy, jz,
        vx + h * a3x, vy + h * a3y, vz + h * (a3z - g), cx, cy, cz, drag)
    h6 = h / 6.0
    hh6 = h * h6
    npx = px + (h * vx + hh6 * (a1x + a2x + a3x))
    npy = py + (h * vy + hh6 * (a1y + a2y + a3y))
    npz = pz + (h * vz + hh6 * (a1z + a2z + a3z) - 0.5 * h * h * g)
    nvx = vx + h6 * (a1x + 2.0 * (a2x + a3x) + a4x)
    nvy = vy + h6 * (a1y + 2.0 * (a2y + a3y) + a4y)
    nvz = vz + h6 * (a1z + 2.0 * (a2z + a3z) + a4z) - h * g
    h12 = 0.5 * h6
    w = w0 + h12 * (kw1 + 2.0 * (kw2 + kw3) + kw4)
    x = x0 + h12 * (kx1 + 2.0 * (kx2 + kx3) + kx4)
    y = y0 + h12 * (ky1 + 2.0 * (ky2 + ky3) + ky4)
    z = z0 + h12 * (kz1 + 2.0 * (kz2 + kz3) + kz4)
    np_ = p0 + h6 * (kp1 + 2.0 * (kp2 + kp3) + kp4)
    nq = q0 + h6 * (kq1 + 2.0 * (kq2 + kq3) + kq4)
    nr = r0 + h6 * (kr1 + 2.0 * (kr2 + kr3) + kr4)
    k = 1.0 / math.sqrt(w * w + x * x + y * y + z * z)
    return (npx, npy, npz, nvx, nvy, nvz, w * k, x * k, y * k, z * k, np_, nq, nr)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _check_crash(px: float, py: float, pz: float, vx: float, vy: float, vz: float, qw: float,
                 qx: float, qy: float, qz: float, wx: float, wy: float, wz: float,
                 c: Constants) -> int:
    """``Plant._check_crash``: the crash code (0 = none)."""
    sm = px + py + pz + vx + vy + vz + qw + qx + qy + qz + wx + wy + wz
    if sm - sm != 0.0:
        return NONFINITE
    if qx * qx + qy * qy > 0.5:
        return TILT
    bb = c.bb_xy
    if px > bb or px < -bb:
        return BOX_X
    if py > bb or py < -bb:
        return BOX_Y
    if pz > c.bb_z:
        return BOX_Z
    return 0


@njit(cache=True, nogil=True, error_model="numpy")
def _lanes_plant(B: np.ndarray, BI: np.ndarray, nv: int, c: Constants) -> None:
    """``Plant.step(pwm)`` with ``MotorModel.update`` for every lane, branch-free but for
    the rest of ``Plant._rest``: ``BI[_RESTF]`` says the lane comes to rest (the scalar
    fix-up does it), ``BI[_CRASHV]`` is the crash code otherwise (0 = none)."""
    rk4 = c.rk4
    for ln in range(nv):
        px = B[PX * LN + ln]
        py = B[PY * LN + ln]
        pz = B[PZ * LN + ln]
        vx = B[VX * LN + ln]
        vy = B[VY * LN + ln]
        vz = B[VZ * LN + ln]
        qw = B[QW * LN + ln]
        qx = B[QX * LN + ln]
        qy = B[QY * LN + ln]
        qz = B[QZ * LN + ln]
        wx = B[WX * LN + ln]
        wy = B[WY * LN + ln]
        wz = B[WZ * LN + ln]
        r1 = B[R1 * LN + ln]
        r2 = B[R2 * LN + ln]
        r3 = B[R3 * LN + ln]
        r4 = B[R4 * LN + ln]
        on_ground = BI[ON_GROUND * LN + ln]
        p1 = BI[_M0 * LN + ln]
        p2 = BI[(_M0 + 1) * LN + ln]
        p3 = BI[(_M0 + 2) * LN + ln]
        p4 = BI[(_M0 + 3) * LN + ln]
        # ---- MotorModel.update
        c3 = c.c3
        c2 = c.c2
        c1 = c.c1
        c0 = c.c0
        a = c.alpha
        st = c.max_step
        u1 = ((c3 * p1 + c2) * p1 + c1) * p1 + c0 if p1 != 0 else 0.0
        u2 = ((c3 * p2 + c2) * p2 + c1) * p2 + c0 if p2 != 0 else 0.0
        u3 = ((c3 * p3 + c2) * p3 + c1) * p3 + c0 if p3 != 0 else 0.0
        u4 = ((c3 * p4 + c2) * p4 + c1) * p4 + c0 if p4 != 0 else 0.0
        if a < 1.0:
            d1 = (u1 - r1) * a
            d2 = (u2 - r2) * a
            d3 = (u3 - r3) * a
            d4 = (u4 - r4) * a
            r1 = r1 + st if d1 > st else (r1 - st if d1 < -st else r1 + d1)
            r2 = r2 + st if d2 > st else (r2 - st if d2 < -st else r2 + d2)
            r3 = r3 + st if d3 > st else (r3 - st if d3 < -st else r3 + d3)
            r4 = r4 + st if d4 > st else (r4 - st if d4 < -st else r4 + d4)
        else:
            d1 = u1 - r1
            d2 = u2 - r2
            d3 = u3 - r3
            d4 = u4 - r4
            r1 = r1 + st if d1 > st else (r1 - st if d1 < -st else u1)
            r2 = r2 + st if d2 > st else (r2 - st if d2 < -st else u2)
            r3 = r3 + st if d3 > st else (r3 - st if d3 < -st else u3)
            r4 = r4 + st if d4 > st else (r4 - st if d4 < -st else u4)
        kf = c.kf
        w1 = r1 * r1
        w2 = r2 * r2
        w3 = r3 * r3
        w4 = r4 * r4
        kfd = kf * c.arm
        tx = kfd * (w3 + w4 - w1 - w2)
        ty = kfd * (w2 + w3 - w1 - w4)
        tz = c.km * (w2 + w4 - w1 - w3)
        thrust = kf * (w1 + w2 + w3 + w4)
        spin = (r1 + r2 + r3 + r4) * c.rpm_to_rad   # MotorModel.speed_sum (rotor drag)
        cx = c.dkx * spin
        cy = c.dky * spin
        cz = c.dkz * spin
        # ---- Plant.step: ground contact (resting, lift-off, touchdown), crash check
        if rk4:
            npx, npy, npz, nvx, nvy, nvz, nqw, nqx, nqy, nqz, nwx, nwy, nwz = _step_rk4(
                px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, thrust, tx, ty, tz, c.dt,
                cx, cy, cz, c)
        else:
            npx, npy, npz, nvx, nvy, nvz, nqw, nqx, nqy, nqz, nwx, nwy, nwz = _step_euler(
                px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, thrust, tx, ty, tz, c.dt,
                cx, cy, cz, c)
        crash = 0
        rest = False
        if pz <= 0.0 and vz <= 0.0 and thrust * (1.0 - 2.0 * (qx * qx + qy * qy)) < c.mg:
            rest = on_ground == 0   # resting: no integration; clamped once
        else:
            px = npx
            py = npy
            pz = npz
            vx = nvx
            vy = nvy
            vz = nvz
            qw = nqw
            qx = nqx
            qy = nqy
            qz = nqz
            wx = nwx
            wy = nwy
            wz = nwz
            if pz < 0.0:  # touchdown
                if 1.0 - 2.0 * (qx * qx + qy * qy) < 0.0:
                    pz = 0.0
                    vx = 0.0
                    vy = 0.0
                    vz = 0.0
                    crash = TILT
                else:
                    rest = True
            else:
                on_ground = 0
                crash = _check_crash(px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, c)
        B[PX * LN + ln] = px
        B[PY * LN + ln] = py
        B[PZ * LN + ln] = pz
        B[VX * LN + ln] = vx
        B[VY * LN + ln] = vy
        B[VZ * LN + ln] = vz
        B[QW * LN + ln] = qw
        B[QX * LN + ln] = qx
        B[QY * LN + ln] = qy
        B[QZ * LN + ln] = qz
        B[WX * LN + ln] = wx
        B[WY * LN + ln] = wy
        B[WZ * LN + ln] = wz
        B[R1 * LN + ln] = r1
        B[R2 * LN + ln] = r2
        B[R3 * LN + ln] = r3
        B[R4 * LN + ln] = r4
        BI[ON_GROUND * LN + ln] = on_ground
        BI[_RESTF * LN + ln] = 1 if rest else 0
        BI[_CRASHV * LN + ln] = crash


@njit(cache=True, nogil=True, error_model="numpy")
def _rest_lane(B: np.ndarray, BI: np.ndarray, ln: int, c: Constants) -> int:
    """``Plant._rest`` (level at the current yaw, on the ground, still), then
    ``_check_crash``: the crash code."""
    qw = B[QW * LN + ln]
    qx = B[QX * LN + ln]
    qy = B[QY * LN + ln]
    qz = B[QZ * LN + ln]
    yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    for f in (PZ, VX, VY, VZ, WX, WY, WZ, QX, QY):
        B[f * LN + ln] = 0.0
    qw = math.cos(0.5 * yaw)
    qz = math.sin(0.5 * yaw)
    B[QW * LN + ln] = qw
    B[QZ * LN + ln] = qz
    BI[ON_GROUND * LN + ln] = 1
    return _check_crash(B[PX * LN + ln], B[PY * LN + ln], 0.0, 0.0, 0.0, 0.0, qw, 0.0, 0.0,
                        qz, 0.0, 0.0, 0.0, c)


# ================================================================ sensors, commander (lanes)
@njit(cache=True, nogil=True, error_model="numpy")
def _lanes_measure(B: np.ndarray, nv: int, nl: int, alive: np.ndarray, c: Constants) -> None:
    """``Sensors.measure`` and ``OnboardController.step``'s conversions for every lane,
    with this tick's noise in ``B[_W0 …]``: the estimate in firmware units in ``B[_E0 …]``.
    The C-library calls are scalar loops over the live lanes between vector loops."""
    deg = c.deg
    pi = math.pi
    # quat_to_euler of the truth: its arguments
    for ln in range(nv):
        qw = B[QW * LN + ln]
        qx = B[QX * LN + ln]
        qy = B[QY * LN + ln]
        qz = B[QZ * LN + ln]
        xy2 = qx * qx + qy * qy  # the sweep's max tilt (true attitude)
        if xy2 > B[XY2MAX * LN + ln]:
            B[XY2MAX * LN + ln] = xy2
        sinp = 2.0 * (qw * qy - qz * qx)
        if sinp > 1.0:
            sinp = 1.0
        elif sinp < -1.0:
            sinp = -1.0
        B[_TR_Y * LN + ln] = 2.0 * (qw * qx + qy * qz)
        B[_TR_X * LN + ln] = 1.0 - 2.0 * (qx * qx + qy * qy)
        B[_TP_S * LN + ln] = sinp
        B[_TY_Y * LN + ln] = 2.0 * (qw * qz + qx * qy)
        B[_TY_X * LN + ln] = 1.0 - 2.0 * (qy * qy + qz * qz)
    # the C library: noisy Euler angles, then euler_to_quat's half-angle sines/cosines
    for ln in range(nl):
        if not alive[ln]:
            continue
        roll = math.atan2(B[_TR_Y * LN + ln], B[_TR_X * LN + ln]) + B[(_W0 + 6) * LN + ln]
        pitch = math.asin(B[_TP_S * LN + ln]) + B[(_W0 + 7) * LN + ln]
        yaw = math.atan2(B[_TY_Y * LN + ln], B[_TY_X * LN + ln]) + B[(_W0 + 8) * LN + ln]
        if not (-pi < yaw and yaw <= pi):
            yaw = math.atan2(math.sin(yaw), math.cos(yaw))
        B[_HCR * LN + ln] = math.cos(0.5 * roll)
        B[_HSR * LN + ln] = math.sin(0.5 * roll)
        B[_HCP * LN + ln] = math.cos(0.5 * pitch)
        B[_HSP * LN + ln] = math.sin(0.5 * pitch)
        B[_HCY * LN + ln] = math.cos(0.5 * yaw)
        B[_HSY * LN + ln] = math.sin(0.5 * yaw)
    # euler_to_quat; the body twist of ground_truth/odom rotated back with the true
    # attitude (rotate_inverse, then rotate), plus the noise; OnboardController's
    # conversions (quat_to_euler's arguments, the world velocity, the gyro in deg/s)
    for ln in range(nv):
        cr = B[_HCR * LN + ln]
        sr = B[_HSR * LN + ln]
        cp = B[_HCP * LN + ln]
        sp = B[_HSP * LN + ln]
        cy = B[_HCY * LN + ln]
        sy = B[_HSY * LN + ln]
        ew = cr * cp * cy + sr * sp * sy
        ex = sr * cp * cy - cr * sp * sy
        ey = cr * sp * cy + sr * cp * sy
        ez = cr * cp * sy - sr * sp * cy
        qw = B[QW * LN + ln]
        qx = B[QX * LN + ln]
        qy = B[QY * LN + ln]
        qz = B[QZ * LN + ln]
        vx = B[VX * LN + ln]
        vy = B[VY * LN + ln]
        vz = B[VZ * LN + ln]
        mx = -qx
        my = -qy
        mz = -qz
        tx = 2.0 * (my * vz - mz * vy)
        ty = 2.0 * (mz * vx - mx * vz)
        tz = 2.0 * (mx * vy - my * vx)
        bx = vx + qw * tx + (my * tz - mz * ty)
        by = vy + qw * ty + (mz * tx - mx * tz)
        bz = vz + qw * tz + (mx * ty - my * tx)
        tx = 2.0 * (qy * bz - qz * by)
        ty = 2.0 * (qz * bx - qx * bz)
        tz = 2.0 * (qx * by - qy * bx)
        wvx = bx + qw * tx + (qy * tz - qz * ty)
        wvy = by + qw * ty + (qz * tx - qx * tz)
        wvz = bz + qw * tz + (qx * ty - qy * tx)
        vxn = wvx + B[(_W0 + 3) * LN + ln]
        vyn = wvy + B[(_W0 + 4) * LN + ln]
        vzn = wvz + B[(_W0 + 5) * LN + ln]
        B[_TBX * LN + ln] = bx
        B[_TBY * LN + ln] = by
        B[_TBZ * LN + ln] = bz
        B[_VWX * LN + ln] = wvx
        B[_VWY * LN + ln] = wvy
        B[_VWZ * LN + ln] = wvz
        B[_EQW * LN + ln] = ew
        B[_EQX * LN + ln] = ex
        B[_EQY * LN + ln] = ey
        B[_EQZ * LN + ln] = ez
        mx = -ex  # rotate_inverse = rotate with the conjugate
        my = -ey
        mz = -ez
        tx = 2.0 * (my * vzn - mz * vyn)
        ty = 2.0 * (mz * vxn - mx * vzn)
        tz = 2.0 * (mx * vyn - my * vxn)
        lx = vxn + ew * tx + (my * tz - mz * ty)
        ly = vyn + ew * ty + (mz * tx - mx * tz)
        lz = vzn + ew * tz + (mx * ty - my * tx)
        B[_ELX * LN + ln] = lx
        B[_ELY * LN + ln] = ly
        B[_ELZ * LN + ln] = lz
        B[_EPX * LN + ln] = B[PX * LN + ln] + B[_W0 * LN + ln]
        B[_EPY * LN + ln] = B[PY * LN + ln] + B[(_W0 + 1) * LN + ln]
        B[_EPZ * LN + ln] = B[PZ * LN + ln] + B[(_W0 + 2) * LN + ln]
        # OnboardController.step: the estimate in the firmware's units
        sinp = 2.0 * (ew * ey - ez * ex)
        if sinp > 1.0:
            sinp = 1.0
        elif sinp < -1.0:
            sinp = -1.0
        B[_ER_Y * LN + ln] = 2.0 * (ew * ex + ey * ez)
        B[_ER_X * LN + ln] = 1.0 - 2.0 * (ex * ex + ey * ey)
        B[_EP_S * LN + ln] = sinp
        B[_EY_Y * LN + ln] = 2.0 * (ew * ez + ex * ey)
        B[_EY_X * LN + ln] = 1.0 - 2.0 * (ey * ey + ez * ez)
        tx = 2.0 * (ey * lz - ez * ly)
        ty = 2.0 * (ez * lx - ex * lz)
        tz = 2.0 * (ex * ly - ey * lx)
        B[_VELX * LN + ln] = lx + ew * tx + (ey * tz - ez * ty)
        B[_VELY * LN + ln] = ly + ew * ty + (ez * tx - ex * tz)
        B[_VELZ * LN + ln] = lz + ew * tz + (ex * ty - ey * tx)
        B[_GYX * LN + ln] = (B[WX * LN + ln] + B[(_W0 + 9) * LN + ln]) * deg
        B[_GYY * LN + ln] = (B[WY * LN + ln] + B[(_W0 + 10) * LN + ln]) * deg
        B[_GYZ * LN + ln] = (B[WZ * LN + ln] + B[(_W0 + 11) * LN + ln]) * deg
    for ln in range(nl):  # the C library again: the estimate's Euler angles
        if not alive[ln]:
            continue
        B[_ATT_R * LN + ln] = math.atan2(B[_ER_Y * LN + ln], B[_ER_X * LN + ln]) * deg
        B[_ATT_P * LN + ln] = -math.asin(B[_EP_S * LN + ln]) * deg
        B[_ATT_Y * LN + ln] = math.atan2(B[_EY_Y * LN + ln], B[_EY_X * LN + ln]) * deg


@njit(cache=True, nogil=True, error_model="numpy")
def _commander(B: np.ndarray, BI: np.ndarray, nl: int, alive: np.ndarray, k: int,
               cols: np.ndarray, wp: np.ndarray, wdir: np.ndarray, hold: np.ndarray,
               t_start: np.ndarray, t_reached: np.ndarray, t_done: np.ndarray,
               entries: np.ndarray, over: np.ndarray, c: Constants) -> None:
    """``Commander.update`` on a position tick for every live lane (+ the sweep's
    overshoot, from the truth), writing the flights' waypoint times."""
    nw = wp.shape[0]
    k_first = c.k_first
    for ln in range(nl):
        if not alive[ln]:
            continue
        j = cols[ln]
        idx = BI[INDEX * LN + ln]
        if k > k_first and BI[STATUS * LN + ln] == FLYING:
            proj = ((B[PX * LN + ln] - wp[idx, 0]) * wdir[idx, 0]
                    + (B[PY * LN + ln] - wp[idx, 1]) * wdir[idx, 1])
            proj += (B[PZ * LN + ln] - wp[idx, 2]) * wdir[idx, 2]
            if proj > over[j, idx]:
                over[j, idx] = proj
        # Commander.update
        if BI[STATUS * LN + ln] == WAITING:
            BI[STATUS * LN + ln] = FLYING
            BI[T_FIRST * LN + ln] = k
            t_start[j, 0] = k
        while True:
            idx = BI[INDEX * LN + ln]
            dx = B[_EPX * LN + ln] - wp[idx, 0]
            dy = B[_EPY * LN + ln] - wp[idx, 1]
            dz = B[_EPZ * LN + ln] - wp[idx, 2]
            if not dx * dx + dy * dy + dz * dz <= c.tol2:
                BI[HOLD_START * LN + ln] = -1
                break
            if BI[HOLD_START * LN + ln] == -1:
                BI[HOLD_START * LN + ln] = k
                entries[j, idx] += 1
                if t_reached[j, idx] == -1:
                    t_reached[j, idx] = k
            if k - BI[HOLD_START * LN + ln] < hold[idx]:
                break
            t_done[j, idx] = k
            BI[HOLD_START * LN + ln] = -1
            idx += 1
            BI[INDEX * LN + ln] = idx
            if idx >= nw:
                BI[STATUS * LN + ln] = COMPLETE
                BI[K_END * LN + ln] = k
                break
            t_start[j, idx] = k


# ================================================================ one firmware tick (lanes)
@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _load_setpoint(B: np.ndarray, BI: np.ndarray, ln: int, SPO: np.ndarray) -> None:
    """Lane ``ln``'s ``setpoint_t`` row ``SPO[ln]`` (:mod:`.kernel_layout`) into its setpoint
    slots (indexed, not sliced: no view per tick)."""
    for i in range(3):
        B[(_SPX + i) * LN + ln] = SPO[ln, SP_POS + i]
        B[(_SVX + i) * LN + ln] = SPO[ln, SP_VEL + i]
        B[(_SATR + i) * LN + ln] = SPO[ln, SP_ATT + i]
        B[(_SRTR + i) * LN + ln] = SPO[ln, SP_RATE + i]
    for i in range(4):
        B[(_SQX + i) * LN + ln] = SPO[ln, SP_QUAT + i]
    B[_STH * LN + ln] = SPO[ln, SP_THRUST]
    B[_VBODY * LN + ln] = SPO[ln, SP_VBODY]
    for i in range(7):
        BI[(_MODE + i) * LN + ln] = np.int64(SPO[ln, SP_MODE + i])
    B[_ABX * LN + ln] = 1.0 if BI[_MODE * LN + ln] == _ABS else 0.0
    B[_ABY * LN + ln] = 1.0 if BI[(_MODE + 1) * LN + ln] == _ABS else 0.0
    B[_ABZ * LN + ln] = 1.0 if BI[(_MODE + 2) * LN + ln] == _ABS else 0.0
    BI[_NOSP * LN + ln] = 0


@njit(cache=True, nogil=True, error_model="numpy")
def _firmware_tick(B: np.ndarray, BI: np.ndarray, nv: int, nl: int, alive: np.ndarray,
                   tick: int, general: bool, c: Constants) -> None:
    """``FirmwareController.step`` of firmware tick ``tick`` for every lane, on this plant
    tick's estimate (``B[_E0 …]``) and each lane's setpoint (``_SPX …``, ``_SVX …``,
    ``BI[_MODE …]``): gyro low-pass, setpoint-mode change, then either the thrust-zero rule
    alone (odd ticks) or the yaw setpoint, the position stage every 10th tick, the manual
    overrides of disabled axes, the attitude PIDs, rate mode, the rate PIDs and mixing.
    ``general`` False: every lane has a waypoint plan's setpoint (x, y, z and yaw modeAbs,
    nothing else, its yaw already capAngle'd), so the branches of the other modes are known
    not to be taken."""
    new = c.new
    if c.gyro_on:
        _lanes_gyro_lpf(B, nv, GX1, _GYX, _GFX, c)
        _lanes_gyro_lpf(B, nv, GY1, _GYY, _GFY, c)
        _lanes_gyro_lpf(B, nv, GZ1, _GYZ, _GFZ, c)
    else:  # sensorData.gyro as it is (float32)
        for ln in range(nv):
            B[_GFX * LN + ln] = _f32(B[_GYX * LN + ln])
            B[_GFY * LN + ln] = _f32(B[_GYY * LN + ln])
            B[_GFZ * LN + ln] = _f32(B[_GYZ * LN + ln])
    for ln in range(nl):  # setpointModeChanged: 2026.08 re-initialises
        if alive[ln]:
            code = _mode_code(BI, ln) if general else POSITION_MODE_CODE
            if code != BI[PREV_MODE * LN + ln]:
                BI[PREV_MODE * LN + ln] = code
                if new:
                    _reinitialize(B, ln)
    if tick % ATTITUDE_DIVIDER != 0:
        # not an attitude tick: thrust, controls and motors are the last tick's, unless
        # the thrust is 0 (then reset, motors at the mixer's output for thrust 0)
        for ln in range(nl):
            if alive[ln] and B[THRUST * LN + ln] == 0.0:
                _thrust_zero_idle(B, BI, ln, new)
        return
    if general:
        for ln in range(nl):
            if alive[ln]:
                B[YAW_SP * LN + ln] = _yaw_setpoint(B, BI, ln, c)
    else:  # _yaw_setpoint in yaw modeAbs of the plan's yaw, already capAngle'd (compiled.py)
        for ln in range(nv):
            B[YAW_SP * LN + ln] = _f32(B[_SATY * LN + ln])
    # position and velocity PIDs on every 10th tick, whatever the modes
    if tick % POSITION_DIVIDER == 0:
        _lanes_position(B, nv, c)
    if general:  # manual overrides: z disabled → thrust; x or y → roll, pitch
        for ln in range(nl):
            if not alive[ln]:
                continue
            if BI[(_MODE + 2) * LN + ln] == _DISABLE:
                B[THRUST * LN + ln] = _f32(B[_STH * LN + ln])
            if BI[_MODE * LN + ln] == _DISABLE or BI[(_MODE + 1) * LN + ln] == _DISABLE:
                B[ROLL_SP * LN + ln] = _f32(B[_SATR * LN + ln])
                B[PITCH_SP * LN + ln] = _f32(B[_SATP * LN + ln])
    _lanes_attitude(B, nv, c)
    if c.seq:  # rate mode for roll/pitch: the commanded rate replaces the attitude PID's
        for ln in range(nl):
            if not alive[ln]:
                continue
            if BI[(_MODE + 3) * LN + ln] == _VELOCITY:
                B[_RR * LN + ln] = _f32(B[_SRTR * LN + ln])
                if not new:  # attitudeControllerResetRollAttitudePID (2021.06 pidReset)
                    B[(PIDS + PID_ROLL * PID_SLOTS + PREV) * LN + ln] = 0.0
                    B[(PIDS + PID_ROLL * PID_SLOTS + INTEG) * LN + ln] = 0.0
            if BI[(_MODE + 4) * LN + ln] == _VELOCITY:
                B[_PR * LN + ln] = _f32(B[_SRTP * LN + ln])
                if not new:
                    B[(PIDS + PID_PITCH * PID_SLOTS + PREV) * LN + ln] = 0.0
                    B[(PIDS + PID_PITCH * PID_SLOTS + INTEG) * LN + ln] = 0.0
    _lanes_rates_and_mix(B, BI, nv, c)
    for ln in range(nl):  # the scalar fix-up: thrust 0
        if alive[ln] and B[THRUST * LN + ln] == 0.0:
            _thrust_zero_idle(B, BI, ln, new)


@njit(cache=True, nogil=True, error_model="numpy")
def _record(B: np.ndarray, BI: np.ndarray, T: np.ndarray, row: int, k: int,
            position_tick: bool, c: Constants) -> None:
    """Lane 0's values of plant tick ``k`` into telemetry row ``row``: what the reference
    loop records, with the reference's operations for what it derives (rotor speed and
    thrust as ``MotorModel``'s read-outs, the estimate's angular rate, the 2026.08 velocity
    setpoint rotated back to the world frame as ``PositionController2026`` reports it)."""
    ln = 0
    T[row, T_K] = k
    for i in range(3):
        T[row, T_PX + i] = B[(PX + i) * LN + ln]
    T[row, T_LX] = B[_TBX * LN + ln]
    T[row, T_LY] = B[_TBY * LN + ln]
    T[row, T_LZ] = B[_TBZ * LN + ln]
    for i in range(4):
        T[row, T_QW + i] = B[(QW + i) * LN + ln]
    for i in range(3):
        T[row, T_WX + i] = B[(WX + i) * LN + ln]
        T[row, T_VWX + i] = B[(_VWX + i) * LN + ln]
    kr = c.rpm_to_rad
    kf = c.kf
    for i in range(4):
        r = B[(R1 + i) * LN + ln]
        T[row, T_RS1 + i] = r * kr
        T[row, T_RT1 + i] = kf * math.pow(r, c.two)
    T[row, T_EPX] = B[_EPX * LN + ln]
    T[row, T_EPY] = B[_EPY * LN + ln]
    T[row, T_EPZ] = B[_EPZ * LN + ln]
    for i in range(4):
        T[row, T_EQW + i] = B[(_EQW + i) * LN + ln]
    for i in range(3):
        T[row, T_ELX + i] = B[(_ELX + i) * LN + ln]
        T[row, T_EWX + i] = B[(WX + i) * LN + ln] + B[(_W0 + 9 + i) * LN + ln]
    for i in range(4):
        T[row, T_M1 + i] = BI[(_M0 + i) * LN + ln]
    T[row, T_ATT_R] = B[ROLL_SP * LN + ln]
    T[row, T_ATT_P] = B[PITCH_SP * LN + ln]
    T[row, T_ATT_Y] = B[YAW_SP * LN + ln]
    T[row, T_RATE_R] = B[_RR * LN + ln]
    T[row, T_RATE_P] = B[_PR * LN + ln]
    T[row, T_RATE_Y] = B[_YR * LN + ln]
    T[row, T_THRUST] = B[THRUST * LN + ln]
    T[row, T_STATUS] = BI[STATUS * LN + ln]
    T[row, T_INDEX] = BI[INDEX * LN + ln]
    if position_tick:
        T[row, T_POS_TICK] = 1.0
        T[row, T_SPX] = B[_SPX * LN + ln]
        T[row, T_SPY] = B[_SPY * LN + ln]
        T[row, T_SPZ] = B[_SPZ * LN + ln]
        T[row, T_SPYAW] = B[_SATY * LN + ln] if c.seq else c.plan_yaw
        vx = _f32(B[_VX_SP * LN + ln])
        vy = _f32(B[_VY_SP * LN + ln])
        if c.new:
            cosyaw = _f32(B[_COSYAW * LN + ln])
            sinyaw = _f32(B[_SINYAW * LN + ln])
            T[row, T_VSPX] = vx * cosyaw - vy * sinyaw
            T[row, T_VSPY] = vx * sinyaw + vy * cosyaw
        else:
            T[row, T_VSPX] = vx
            T[row, T_VSPY] = vy
        T[row, T_VSPZ] = B[_VZ_SP * LN + ln]
    else:
        T[row, T_POS_TICK] = 0.0
        for i in range(7):
            T[row, T_SPX + i] = 0.0


# ================================================================ flights in lockstep
@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _lanes_in_use(alive: np.ndarray, nl: int) -> int:
    """The vector stages' lane count: up to the last live lane, rounded up to whole 4-lane
    vectors (so one flight alone, or a block's last few, do not pay for 16)."""
    top = 0
    for ln in range(nl):
        if alive[ln]:
            top = ln + 1
    return min(LN, (top + 3) // 4 * 4)


@njit(cache=True, nogil=True, error_model="numpy")
def _fly_lanes(
    cols: np.ndarray, k0: int, nt: int, white: np.ndarray, P: np.ndarray, S: np.ndarray,
    IS: np.ndarray, G: np.ndarray, L: np.ndarray, idle: np.ndarray,
    t_start: np.ndarray, t_reached: np.ndarray, t_done: np.ndarray, entries: np.ndarray,
    over: np.ndarray, wp: np.ndarray, wdir: np.ndarray, hold: np.ndarray, sig: np.ndarray,
    gms: np.ndarray, c: Constants, T: np.ndarray, CC: np.ndarray, CCI: np.ndarray,
    TPS: np.ndarray, TS: np.ndarray,
) -> None:
    """Flights ``cols`` (at most :data:`LANES`; ``white[ln]``: the normals of ``cols[ln]``)
    from tick ``k0`` for at most ``nt`` ticks, each until it ends (then ``IS[j, DONE]`` =
    1): ``run_fast``'s loop, all lanes at the same tick (see the block's comment above).
    With ``T`` of ``nt`` rows (else 0 rows), lane 0's telemetry of tick ``k0 + r`` goes to
    row ``r`` (:func:`_record`).

    ``c.seq``: a sequence plan — no waypoint commander; before each firmware tick every
    lane's stabilizer setpoint path (:func:`.kernel_commander.commander_tick` on flight
    ``j``'s rows ``CC[j]``, ``CCI[j]``, ``TPS[j]``) gives the setpoint and whether the
    motors may run; the flight completes at plant tick ``c.k_complete``. The caller ends a
    call where the ground station's next command is due (it is handed to the reference
    objects between calls). With ``T``, ``TS[r]`` gets lane 0's setpoint of position tick
    ``k0 + r`` (``N_SP`` fields), its planner state and commander priority."""
    nl = cols.shape[0]
    if nl > LN:
        raise ValueError("_fly_lanes: more flights than LANES")
    B = np.empty(N_B * LN)
    BI = np.empty(N_BI * LN, dtype=np.int64)
    s_hi = np.zeros(LN, dtype=np.uint64)     # the lanes' PCG64 states (inline noise)
    s_lo = np.zeros(LN, dtype=np.uint64)
    i_hi = np.zeros(LN, dtype=np.uint64)
    i_lo = np.zeros(LN, dtype=np.uint64)
    Z = np.zeros((LN, NZ_TICKS * 12))        # the lanes' next rows of normals
    alive = np.zeros(LN, dtype=np.bool_)
    SPO = np.zeros((LN, N_SP))               # the lanes' setpoints of this firmware tick
    allowed = np.ones(LN, dtype=np.bool_)
    n_alive = 0
    seq = c.seq
    for ln in range(min(LN, (nl + 3) // 4 * 4)):  # the lanes the vector stages can reach
        _park_lane(B, BI, ln)
    for ln in range(nl):
        j = cols[ln]
        s_hi[ln] = P[j, P_STATE_HI]
        s_lo[ln] = P[j, P_STATE_LO]
        i_hi[ln] = P[j, P_INC_HI]
        i_lo[ln] = P[j, P_INC_LO]
        if IS[j, DONE] == 0:
            _load_lane(B, BI, ln, S, IS, G, L, idle, j)
            alive[ln] = True
            n_alive += 1
    nw = wp.shape[0]
    k_first = c.k_first
    a_gm = c.gm_a
    fw_n = c.fw_n
    record = T.shape[0] > 0
    for r in range(nt):
        if n_alive == 0:
            break
        nv = _lanes_in_use(alive, nl)
        k = k0 + r
        position_tick = (fw_n * k + fw_n) % POSITION_DIVIDER == 0  # Timing.is_position_tick
        has_sp = k >= k_first  # run_fast: no setpoint before the first position tick
        # ---- SensorNoise.sample: the next row of 12 normals per lane
        if c.inline_noise:
            q = r % NZ_TICKS
            if q == 0:  # the lanes' next NZ_TICKS rows (at most to the end of this call)
                nz = min(NZ_TICKS, nt - r) * 12
                for ln in range(nl):
                    if alive[ln]:
                        sh = s_hi[ln]
                        sl = s_lo[ln]
                        ih = i_hi[ln]
                        il = i_lo[ln]
                        for m in range(nz):
                            Z[ln, m], sh, sl = _normal(sh, sl, ih, il)
                        s_hi[ln] = sh
                        s_lo[ln] = sl
            for i in range(12):
                for ln in range(nv):
                    B[(_W0 + i) * LN + ln] = Z[ln, q * 12 + i]
        else:
            for ln in range(nl):
                if alive[ln]:
                    for i in range(12):
                        B[(_W0 + i) * LN + ln] = white[ln, r, i]
        if c.correlated:
            for i in range(12):
                gi = gms[i]
                for ln in range(nv):
                    v = a_gm * B[(GM + i) * LN + ln] + gi * B[(_W0 + i) * LN + ln]
                    B[(GM + i) * LN + ln] = v
                    B[(_W0 + i) * LN + ln] = v
        else:
            for i in range(12):
                si = sig[i]
                for ln in range(nv):
                    B[(_W0 + i) * LN + ln] = B[(_W0 + i) * LN + ln] * si
        # ---- Sensors.measure, OnboardController's conversions
        _lanes_measure(B, nv, nl, alive, c)
        # ---- run_fast: the commander on position ticks (+ the sweep's overshoot)
        if position_tick and not seq:
            _commander(B, BI, nl, alive, k, cols, wp, wdir, hold, t_start, t_reached, t_done,
                       entries, over, c)
        # ---- the plant tick's firmware ticks (sim/timing.py): FirmwareController.step
        if not seq and (r == 0 or k == k_first):
            # the waypoint commander's setpoint: none yet, then x, y, z, yaw modeAbs
            for ln in range(nl):
                if not alive[ln]:
                    continue
                for i in range(7):
                    BI[(_MODE + i) * LN + ln] = 0
                BI[_NOSP * LN + ln] = 0 if has_sp else 1
                if has_sp:
                    BI[_MODE * LN + ln] = _ABS
                    BI[(_MODE + 1) * LN + ln] = _ABS
                    BI[(_MODE + 2) * LN + ln] = _ABS
                    BI[(_MODE + 5) * LN + ln] = _ABS
                B[_ABX * LN + ln] = 1.0
                B[_ABY * LN + ln] = 1.0
                B[_ABZ * LN + ln] = 1.0
                B[_SATY * LN + ln] = c.yaw_sp
        if position_tick:  # the commander's setpoint, the position stage's yaw
            for ln in range(nl):
                if not alive[ln]:
                    continue
                if not seq:
                    spi = BI[INDEX * LN + ln]
                    if spi >= nw:
                        spi = nw - 1
                    B[_SPX * LN + ln] = wp[spi, 0]
                    B[_SPY * LN + ln] = wp[spi, 1]
                    B[_SPZ * LN + ln] = wp[spi, 2]
                # position_controller.yaw_cos_sin: cosf, sinf as rounded doubles
                yaw = _f32(B[_ATT_Y * LN + ln]) * _PI_F / _F180
                B[_COSYAW * LN + ln] = _f32(math.cos(np.float64(yaw)))
                B[_SINYAW * LN + ln] = _f32(math.sin(np.float64(yaw)))
        for sub in range(fw_n):
            tick = fw_n * k + sub + 1
            if seq:  # the stabilizer's setpoint path (commander, high-level, supervisor)
                for ln in range(nl):
                    if not alive[ln]:
                        continue
                    j = cols[ln]
                    allowed[ln] = commander_tick(  # with the motors set at the last tick
                        CC, CCI, TPS, j, tick, B[_EPX * LN + ln], B[_EPY * LN + ln],
                        B[_EPZ * LN + ln], B[_VELX * LN + ln], B[_VELY * LN + ln],
                        B[_VELZ * LN + ln], B[_ATT_R * LN + ln], B[_ATT_P * LN + ln],
                        B[_ATT_Y * LN + ln], BI[_M0 * LN + ln], BI[(_M0 + 1) * LN + ln],
                        BI[(_M0 + 2) * LN + ln], BI[(_M0 + 3) * LN + ln], SPO, ln)
                    _load_setpoint(B, BI, ln, SPO)
                    for i in range(4):  # the controller's own last commands
                        BI[(_M0 + i) * LN + ln] = BI[(_MC + i) * LN + ln]
            _firmware_tick(B, BI, nv, nl, alive, tick, seq or not has_sp, c)
            if seq:  # motorsStop() unless the supervisor allows them
                for ln in range(nl):
                    if alive[ln]:
                        for i in range(4):
                            m = BI[(_M0 + i) * LN + ln]
                            BI[(_MC + i) * LN + ln] = m
                            BI[(_M0 + i) * LN + ln] = m if allowed[ln] else 0
        if record and alive[0]:
            _record(B, BI, T, r, k, position_tick, c)
            if seq and position_tick:
                for i in range(N_SP):
                    TS[r, i] = SPO[0, i]
                TS[r, N_SP] = CCI[cols[0], CI_PLANNER]
                TS[r, N_SP + 1] = CCI[cols[0], CI_PRIORITY]
        if seq and position_tick and k >= c.k_first:
            # TrackingProbe.tick: the truth's distance to an absolute x, y, z setpoint,
            # from the plant tick the first command was handed over in
            for ln in range(nl):
                if not (alive[ln] and SPO[ln, SP_MODE] == _ABS
                        and SPO[ln, SP_MODE + 1] == _ABS and SPO[ln, SP_MODE + 2] == _ABS):
                    continue
                d2 = (math.pow(B[PX * LN + ln] - SPO[ln, SP_POS], c.two)
                      + math.pow(B[PY * LN + ln] - SPO[ln, SP_POS + 1], c.two)
                      + math.pow(B[PZ * LN + ln] - SPO[ln, SP_POS + 2], c.two))
                B[TRK_SUM2 * LN + ln] += d2
                BI[TRK_N * LN + ln] += 1
                if d2 > B[TRK_MAX2 * LN + ln]:
                    B[TRK_MAX2 * LN + ln] = d2
        # ---- run_fast: complete? timeout? (no plant step then)
        for ln in range(nl):
            if not alive[ln]:
                continue
            if seq and k >= c.k_complete:
                BI[STATUS * LN + ln] = COMPLETE
                BI[K_END * LN + ln] = k
            if BI[STATUS * LN + ln] == COMPLETE:
                BI[K_LOOP * LN + ln] = k
            elif k >= c.max_tick:
                BI[STATUS * LN + ln] = TIMEOUT
                BI[K_END * LN + ln] = k
                BI[K_LOOP * LN + ln] = k
            else:
                continue
            _end_lane(B, BI, ln, S, IS, cols[ln])
            alive[ln] = False
            n_alive -= 1
        # ---- the plant step, then the rest of a lane coming to rest; crashed?
        _lanes_plant(B, BI, nv, c)
        for ln in range(nl):
            if not alive[ln]:
                continue
            crash = BI[_CRASHV * LN + ln]
            if BI[_RESTF * LN + ln] != 0:
                crash = _rest_lane(B, BI, ln, c)
            if not crash:
                continue
            BI[STATUS * LN + ln] = CRASHED
            BI[CRASH * LN + ln] = crash
            BI[K_END * LN + ln] = k + 1
            BI[K_LOOP * LN + ln] = k + 1
            qx = B[QX * LN + ln]
            qy = B[QY * LN + ln]
            xy2 = qx * qx + qy * qy  # never measured: count it
            if xy2 > B[XY2MAX * LN + ln]:
                B[XY2MAX * LN + ln] = xy2
            _end_lane(B, BI, ln, S, IS, cols[ln])
            alive[ln] = False
            n_alive -= 1
    for ln in range(nl):
        j = cols[ln]
        if alive[ln]:
            _store_lane(B, BI, ln, S, IS, j)
        P[j, P_STATE_HI] = s_hi[ln]
        P[j, P_STATE_LO] = s_lo[ln]


@njit(cache=True, nogil=True, error_model="numpy")
def no_sequence() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The sequence-plan arrays of a waypoint plan's call: empty, of the right types."""
    return (np.zeros((0, 1)), np.zeros((0, 1), dtype=np.int64), np.zeros((0, 1, 1)),
            np.zeros((0, N_SP + 2)))


@njit(cache=True, nogil=True, error_model="numpy")
def fly_chunk(
    cols: np.ndarray, k0: int, nt: int, white: np.ndarray, P: np.ndarray, S: np.ndarray,
    IS: np.ndarray, G: np.ndarray, L: np.ndarray, idle: np.ndarray,
    t_start: np.ndarray, t_reached: np.ndarray, t_done: np.ndarray, entries: np.ndarray,
    over: np.ndarray, wp: np.ndarray, wdir: np.ndarray, hold: np.ndarray, sig: np.ndarray,
    gms: np.ndarray, c: Constants, T: np.ndarray, CC: np.ndarray, CCI: np.ndarray,
    TPS: np.ndarray, TS: np.ndarray,
) -> None:
    """Flights ``cols`` (``white[i]`` for ``cols[i]``) over ticks k0 … k0+nt−1, all in
    lockstep; releases the GIL, so threads can run it on different flights. ``T``: the
    telemetry rows of ``cols[0]`` (0 rows: none); ``CC`` … ``TS``: a sequence plan's
    (:func:`_fly_lanes`; :func:`no_sequence` for a waypoint plan)."""
    _fly_lanes(cols, k0, nt, white, P, S, IS, G, L, idle, t_start, t_reached, t_done,
               entries, over, wp, wdir, hold, sig, gms, c, T, CC, CCI, TPS, TS)


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def fly_chunk_parallel(
    cols: np.ndarray, k0: int, nt: int, white: np.ndarray, P: np.ndarray, S: np.ndarray,
    IS: np.ndarray, G: np.ndarray, L: np.ndarray, idle: np.ndarray,
    t_start: np.ndarray, t_reached: np.ndarray, t_done: np.ndarray, entries: np.ndarray,
    over: np.ndarray, wp: np.ndarray, wdir: np.ndarray, hold: np.ndarray, sig: np.ndarray,
    gms: np.ndarray, c: Constants,
) -> None:
    """:func:`fly_chunk` with blocks of :data:`LANES` spread over numba's threads
    (``prange``)."""
    nb = (cols.shape[0] + LN - 1) // LN
    T = np.zeros((0, N_TEL))
    CC, CCI, TPS, TS = no_sequence()
    for b in prange(nb):
        lo = b * LN
        hi = min(lo + LN, cols.shape[0])
        # contiguous copies: the same argument types as fly_chunk's, one compilation
        _fly_lanes(np.ascontiguousarray(cols[lo:hi]), k0, nt,
                   np.ascontiguousarray(white[lo:hi]), P, S, IS, G, L, idle, t_start, t_reached,
                   t_done, entries, over, wp, wdir, hold, sig, gms, c, T, CC, CCI, TPS, TS)


@njit(cache=True, nogil=True, error_model="numpy")
def fly_block(
    cols: np.ndarray, P: np.ndarray, S: np.ndarray, IS: np.ndarray, G: np.ndarray,
    L: np.ndarray, idle: np.ndarray,
    t_start: np.ndarray, t_reached: np.ndarray, t_done: np.ndarray, entries: np.ndarray,
    over: np.ndarray, wp: np.ndarray, wdir: np.ndarray, hold: np.ndarray, sig: np.ndarray,
    gms: np.ndarray, c: Constants,
) -> None:
    """Flights ``cols`` from tick 0 to their ends with the kernel's own noise
    (``c.inline_noise``): one call, no GIL, no noise buffer."""
    white = np.zeros((1, 1, 12))
    k0 = np.int64(0)  # not the literal 0: the argument types of fly_chunk, one compilation
    T = np.zeros((0, N_TEL))
    CC, CCI, TPS, TS = no_sequence()
    _fly_lanes(cols, k0, c.max_tick + 1, white, P, S, IS, G, L, idle, t_start, t_reached,
               t_done, entries, over, wp, wdir, hold, sig, gms, c, T, CC, CCI, TPS, TS)


@njit(cache=True, nogil=True, error_model="numpy")
def trig_probe(y: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """atan2, asin, sin and cos as the kernel calls them (sin and cos of the same argument
    side by side, so LLVM forms the same ``sincos`` calls), for the exactness check:
    ``out[:, i]`` = atan2(y, x), asin(clamped y), sin(0.5·y), cos(0.5·y), sin(y), cos(y)."""
    for i in range(y.shape[0]):
        v = y[i]
        sv = v
        if sv > 1.0:
            sv = 1.0
        elif sv < -1.0:
            sv = -1.0
        out[0, i] = math.atan2(v, x[i])
        out[1, i] = math.asin(sv)
        out[2, i] = math.sin(0.5 * v)
        out[3, i] = math.cos(0.5 * v)
        out[4, i] = math.sin(v)
        out[5, i] = math.cos(v)


def new_state(n: int) -> tuple[np.ndarray, np.ndarray]:
    """(S, IS) for ``n`` flights at ``Plant.reset()``'s state: at rest, level, on the
    ground, motors off; firmware and commander as freshly constructed."""
    S = np.zeros((n, N_FLOAT))
    S[:, QW] = 1.0
    IS = np.zeros((n, N_INT), dtype=np.int64)
    IS[:, ON_GROUND] = 1
    IS[:, STATUS] = WAITING
    IS[:, HOLD_START] = -1
    IS[:, T_FIRST] = -1
    return S, IS
