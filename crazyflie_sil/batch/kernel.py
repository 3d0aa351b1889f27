"""The compiled batch kernel: ``run_fast``'s loop as numba-compiled scalar code.

Why: the numpy engine (:mod:`.engine`) spends most of its time in numpy's per-call
overhead (~400 calls per tick, whatever the number of flights); compiled scalar code has
none, and a flight-tick costs what its arithmetic and its nine C-library calls cost
(~0.25 µs, more than half of it ``atan2``/``asin``/``sincos``). :mod:`.compiled` drives this
module (threads, summaries).

**Exactness.** Each function here is the scalar core's function of the same name written
out again operation by operation, in the same order and association, on float64:
``SensorNoise.sample`` (numpy's PCG64 and ziggurat, below), ``Sensors.measure``
(``quat_to_euler``, ``euler_to_quat``, ``rotate_inverse``), ``OnboardController.step``,
``FirmwareController.step`` (gyro low-pass, the attitude and rate PIDs as it inlines
them), ``PositionController20xx.update`` with ``Pid20xx.update`` and ``Lpf2p.apply``, the
integer mixers of ``power_distribution``, ``MotorModel.update``,
``RigidBody.step_euler``/``step_rk4``, ``Plant.step`` (ground contact, crash check) and
``Commander.update``. That gives the core's bits because

* IEEE 754 rounds +, −, ×, ÷ and sqrt identically here and in CPython floats, and nothing
  is compiled with ``fastmath``: LLVM may then neither reassociate nor contract ``a·b + c``
  into an FMA (numba emits no ``fmuladd``; the target's default fusion mode fuses only
  those; the generated code has no FMA instruction);
* ``math.atan2/asin/sin/cos`` compile to calls of the C library CPython's :mod:`math`
  calls (``sqrt`` to the exact instruction). LLVM merges a sin and a cos of one argument
  into a ``sincos`` call, which in glibc gives ``sin``'s and ``cos``'s bits. Checked at
  run time, not assumed (:func:`~.compiled.kernel_trig_is_exact`);
* integer steps are the core's: ``int(v)`` truncations (int16 saturation, the mixer's
  ``int(thrust)``), mixing on int64 as the core mixes on Python ints, and no ``x ** 2``
  (``pow``) in the core's hot path;
* nothing is skipped: terms with a zero gain are computed (so signed zeros match), and the
  NaN guards of the PIDs and filters are kept;
* ``error_model="numpy"``: a float division by zero gives inf/NaN instead of raising. The
  core never divides by zero (dt > 0, a unit quaternion's norm), so this changes no
  result; it matters for speed — with Python's error model every function that divides
  and takes arrays reference-counts them (an atomic call each) on every call.

The constants are the core objects' own (their public read-outs, in :mod:`.compiled`),
never re-derived, except ``180/π`` and ``π/180``, which the core writes as those literals.

**Noise.** Each flight's normals are numpy's ``Generator(PCG64(seed)).standard_normal``
stream. With ``inline_noise`` the kernel computes it itself: the 128-bit LCG step (LLVM
``i128``), the XSL-RR output, and numpy's ziggurat with numpy's tables as numba's port of
``Generator`` has them — ~4 ns per normal, a third of numpy's own cost here; checked against
numpy at first use (:func:`~.compiled.kernel_normals_are_numpys`). Otherwise the normals
arrive in ``white``, drawn by numpy in chunks.

**Lanes.** One flight alone is latency-bound (each libm call and PID update waits for
the one before), so a call flies up to :data:`~.compiled.BLOCK` flights in lockstep and
every stage of a tick loops over them: the CPU overlaps the independent flights' chains.

**Layout.** Per-flight state lives in rows of a float64 array ``S`` (plant, rotor RPM,
gyro filter, setpoints, PID states, Gauss–Markov state, max tilt), an int64 array ``IS``
(controls, flags, commander, end of flight) and a uint64 array ``P`` (PCG64 state), so that
a flight can stop at the end of a call and go on with the next; the named offsets below
index them. Gains are ``G[flight, pid, field]``, limits ``L[flight, :]``. Helpers that
take arrays read what they need at the top and write at the end with only scalar code in
between: numba reference-counts an array argument whose last use is inside a branch.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.extending import intrinsic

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
N_FLOAT = (XY2MAX + 1 + 7) // 8 * 8             # rows padded to whole 64-byte cache lines:
# threads fly neighbouring blocks of flights at the same time (no false sharing)

# ---------------------------------------------------------------- int state IS[j, :]
C_ROLL, C_PITCH, C_YAW = 0, 1, 2                # the last non-zero controls (int16)
PREV_MODE = 3                                   # 2026.08 previous setpoint mode (0/1)
ON_GROUND = 4
STATUS = 5
INDEX = 6                                       # commander: active waypoint
HOLD_START = 7                                  # commander: tick the hold began, -1 = none
T_FIRST = 8                                     # tick of the first setpoint, -1 = none
K_END = 9                                       # commander t_end tick
K_LOOP = 10                                     # run_fast's k when the loop ended
CRASH = 11                                      # crash code
DONE = 12
N_INT = 16                                      # padded to two cache lines

# ---------------------------------------------------------------- gains G[j, pid, field]
PID_X, PID_Y, PID_Z, PID_VX, PID_VY, PID_VZ = range(6)
PID_ROLL, PID_PITCH, PID_YAW, PID_RR, PID_PR, PID_YR = range(6, 12)
KP, KI, KD, KFF, ILIM, OLIM = range(6)
N_PIDS, N_FIELDS = 12, 6
# per-flight limits L[j, :]
L_THRUST_BASE, L_THRUST_MIN, L_ROLL_LIMIT, L_PITCH_LIMIT = range(4)
N_LIMITS = 4

# status codes (as the numpy engine's)
WAITING, FLYING, COMPLETE, CRASHED, TIMEOUT = 0, 1, 2, 3, 4
# crash codes (Plant._check_crash order)
NONFINITE, TILT, BOX_X, BOX_Y, BOX_Z = 1, 2, 3, 4, 5

_INT16_MAX = 32767
_INT16_MAX_F = 32767.0
_UINT16_MAX = 65535
_INT32_MAX = 2147483647
_INT32_MIN = -2147483648
_THRUST_FAST = 1.0e9


class Constants(NamedTuple):
    """Everything shared by the flights of a batch (plant, filters, plan, variant)."""

    new: bool            # firmware 2026.08 (else 2021.06)
    rk4: bool            # integrator
    gyro_on: bool        # gyro low-pass on
    correlated: bool     # Gauss-Markov noise (else white)
    inline_noise: bool   # normals from the PCG64 rows P (else from the ``white`` chunk)
    dt: float            # plant tick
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
    mg: float            # Plant
    bb_xy: float
    bb_z: float
    gm_a: float          # SensorNoise
    tol2: float          # Commander / plan
    yaw_sp: float
    max_tick: int
    k_first: int
    deg: float           # 180/π (sim/onboard.py)
    deg2rad: float       # π/180 (firmware/position_controller.py)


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


# ================================================================ firmware pieces
@njit(cache=True, nogil=True, error_model="numpy")
def _pid_pos(S: np.ndarray, G: np.ndarray, j: int, pid: int, des: float, meas: float,
             new: bool, c: Constants) -> float:
    """``Pid2021.update`` / ``Pid2026.update`` with the D filter on, not a yaw angle."""
    b = PIDS + pid * PID_SLOTS
    prev = S[j, b + PREV]
    integ = S[j, b + INTEG]
    d1 = S[j, b + D1]
    d2 = S[j, b + D2]
    kp = G[j, pid, KP]
    ki = G[j, pid, KI]
    kd = G[j, pid, KD]
    kff = G[j, pid, KFF]
    ilim = G[j, pid, ILIM]
    olim = G[j, pid, OLIM]
    dt = c.pos_dt
    error = des - meas
    if new:
        deriv = (prev - meas) / dt
        prev = meas
    else:
        deriv = (error - prev) / dt
        prev = error
    # Lpf2p.apply
    sf = deriv - c.pf_a1 * d1 - c.pf_a2 * d2
    if sf - sf != 0.0:
        sf = deriv
    deriv = c.pf_b0 * sf + c.pf_b1 * d1 + c.pf_b2 * d2
    if deriv != deriv:
        deriv = 0.0
    integ = integ + error * dt
    if ilim != 0.0:
        if integ < -ilim:
            integ = -ilim
        elif integ > ilim:
            integ = ilim
    if new:
        output = kp * error + ki * integ + kd * deriv + kff * des
    else:
        output = kp * error + ki * integ + kd * deriv
    if olim != 0.0:
        if output < -olim:
            output = -olim
        elif output > olim:
            output = olim
    S[j, b + PREV] = prev
    S[j, b + INTEG] = integ
    S[j, b + D1] = sf
    S[j, b + D2] = d1
    return output


@njit(cache=True, nogil=True, error_model="numpy")
def _pid_att(S: np.ndarray, G: np.ndarray, j: int, pid: int, sp: float, meas: float,
             new: bool, yaw: bool, dt: float) -> float:
    """One attitude or rate PID as ``FirmwareController.step`` inlines it (no filter, no
    output limit; ``yaw``: the error, and on 2026.08 the derivative's difference, wrapped
    once into ±180)."""
    b = PIDS + pid * PID_SLOTS
    prev = S[j, b + PREV]
    integ = S[j, b + INTEG]
    kp = G[j, pid, KP]
    ki = G[j, pid, KI]
    kd = G[j, pid, KD]
    kff = G[j, pid, KFF]
    lim = G[j, pid, ILIM]
    e = sp - meas
    if yaw:
        if e > 180.0:
            e -= 360.0
        elif e < -180.0:
            e += 360.0
    if new:
        delta = prev - meas
        if yaw:
            if delta > 180.0:
                delta -= 360.0
            elif delta < -180.0:
                delta += 360.0
        deriv = delta / dt
        prev = meas
    else:
        deriv = (e - prev) / dt
        prev = e
    if deriv != deriv:
        deriv = 0.0
    i = integ + e * dt
    if i > lim:
        i = lim
    elif i < -lim:
        i = -lim
    out = kp * e + ki * i + kd * deriv
    if new:
        out += kff * sp
    S[j, b + PREV] = prev
    S[j, b + INTEG] = i
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def _saturate_int16(v: float) -> int:
    """``saturate_int16``: clamp to ±32767, truncate toward 0, NaN → 0."""
    if v > _INT16_MAX_F:
        return _INT16_MAX
    if v < -_INT16_MAX_F:
        return -_INT16_MAX
    if v == v:
        return int(v)
    return 0


@njit(cache=True, nogil=True, error_model="numpy")
def _gyro_lpf(S: np.ndarray, j: int, i1: int, g: float, c: Constants) -> float:
    """One gyro axis through the driver's low-pass (``lpf2pApply`` with b2 = b0)."""
    d1 = S[j, i1]
    d2 = S[j, i1 + 1]
    sf = g - c.gf_a1 * d1 - c.gf_a2 * d2
    if sf - sf != 0.0:
        sf = g
    S[j, i1 + 1] = d1
    S[j, i1] = sf
    return c.gf_b0 * sf + c.gf_b1 * d1 + c.gf_b0 * d2


@njit(cache=True, nogil=True, error_model="numpy")
def _reset_all(S: np.ndarray, j: int, new: bool, x: float, y: float, z: float, roll: float,
               pitch: float, yaw: float) -> None:
    """``attitudeControllerResetAllPID`` + ``positionControllerResetAllPID``: integrals to
    0; previous error to 0 (``Pid2021.reset``) or previous measurement to the current value
    (``Pid2026.reset(actual)``: attitude and position, rates and velocities to 0)."""
    for pid in range(12):
        S[j, PIDS + pid * PID_SLOTS + INTEG] = 0.0
    b = PIDS + PREV
    S[j, b + PID_ROLL * PID_SLOTS] = roll if new else 0.0
    S[j, b + PID_PITCH * PID_SLOTS] = pitch if new else 0.0
    S[j, b + PID_YAW * PID_SLOTS] = yaw if new else 0.0
    S[j, b + PID_X * PID_SLOTS] = x if new else 0.0
    S[j, b + PID_Y * PID_SLOTS] = y if new else 0.0
    S[j, b + PID_Z * PID_SLOTS] = z if new else 0.0
    for pid in (PID_RR, PID_PR, PID_YR, PID_VX, PID_VY, PID_VZ):
        S[j, b + pid * PID_SLOTS] = 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def _reinitialize(S: np.ndarray, j: int, x: float, y: float, z: float, roll: float,
                  pitch: float, yaw: float) -> None:
    """2026.08 ``controllerPidReinitialize``: all PIDs reset, D filters zeroed, roll/pitch
    setpoint = current roll/pitch."""
    _reset_all(S, j, True, x, y, z, roll, pitch, yaw)
    for pid in range(6):
        S[j, PIDS + pid * PID_SLOTS + D1] = 0.0
        S[j, PIDS + pid * PID_SLOTS + D2] = 0.0
    S[j, ROLL_SP] = roll
    S[j, PITCH_SP] = pitch


@njit(cache=True, nogil=True, error_model="numpy")
def _thrust_zero(S: np.ndarray, IS: np.ndarray, j: int, new: bool, x: float, y: float,
                 z: float, roll: float, pitch: float, yaw: float) -> None:
    """``FirmwareController._thrust_zero``: controls 0, all PIDs reset, yaw setpoint = yaw
    (and on 2026.08 ``controllerPidReinitialize``)."""
    IS[j, C_ROLL] = 0
    IS[j, C_PITCH] = 0
    IS[j, C_YAW] = 0
    _reset_all(S, j, new, x, y, z, roll, pitch, yaw)
    S[j, YAW_SP] = yaw
    if new:
        _reinitialize(S, j, x, y, z, roll, pitch, yaw)


@njit(cache=True, nogil=True, error_model="numpy")
def _position(S: np.ndarray, G: np.ndarray, L: np.ndarray, j: int, sx: float, sy: float,
              sz: float, x: float, y: float, z: float, vx: float, vy: float, vz: float,
              yaw_deg: float, c: Constants) -> tuple[float, float, float]:
    """``PositionController2021/2026.update`` (modeAbs on all axes, world-frame velocity
    setpoint 0) → (roll_sp, pitch_sp, thrust). The six PIDs run in the same order in both
    variants; only their inputs and the output rotation differ."""
    new = c.new
    roll_limit = L[j, L_ROLL_LIMIT]
    pitch_limit = L[j, L_PITCH_LIMIT]
    thrust_base = L[j, L_THRUST_BASE]
    thrust_min = L[j, L_THRUST_MIN]
    yaw = yaw_deg * c.deg2rad
    cosyaw = math.cos(yaw)
    sinyaw = math.sin(yaw)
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
    vx_sp = _pid_pos(S, G, j, PID_X, des_x, meas_x, new, c)
    vy_sp = _pid_pos(S, G, j, PID_Y, des_y, meas_y, new, c)
    vz_sp = _pid_pos(S, G, j, PID_Z, sz, z, new, c)
    ux = _pid_pos(S, G, j, PID_VX, vx_sp, meas_vx, new, c)
    uy = _pid_pos(S, G, j, PID_VY, vy_sp, meas_vy, new, c)
    u_vz = _pid_pos(S, G, j, PID_VZ, vz_sp, vz, new, c)
    if new:
        pitch = -ux
        roll = -uy
    else:
        pitch = -(ux * cosyaw) - (uy * sinyaw)
        roll = -(uy * cosyaw) + (ux * sinyaw)
    if roll < -roll_limit:
        roll = -roll_limit
    elif roll > roll_limit:
        roll = roll_limit
    if pitch < -pitch_limit:
        pitch = -pitch_limit
    elif pitch > pitch_limit:
        pitch = pitch_limit
    # PositionController._thrust
    thrust = u_vz * c.thrust_scale + thrust_base
    if thrust < thrust_min:
        thrust = thrust_min
    if new:
        if thrust < 0.0:
            thrust = 0.0
        elif thrust > _UINT16_MAX:
            thrust = float(_UINT16_MAX)
    return roll, pitch, thrust


@njit(cache=True, nogil=True, error_model="numpy")
def _to_int32(v: float) -> int:
    """``power_distribution.to_int32``: truncate toward 0, saturate, NaN → 0."""
    if v != v:
        return 0
    if v >= _INT32_MAX:
        return _INT32_MAX
    if v <= _INT32_MIN:
        return _INT32_MIN
    return int(v)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _mix(new: bool, thrust: float, roll: int, pitch: int, yaw: int, idle: int
         ) -> tuple[int, int, int, int]:
    """``power_distribution_2021`` / ``_2026``: legacy X mixing + the variant's saturation."""
    if 0.0 <= thrust < _THRUST_FAST:
        t = int(thrust)
        r = roll // 2 if roll >= 0 else -(-roll // 2)
        p = pitch // 2 if pitch >= 0 else -(-pitch // 2)
        m1 = t - r + p + yaw
        m2 = t - r - p - yaw
        m3 = t + r - p + yaw
        m4 = t + r + p - yaw
    else:  # mix_legacy's literal float path (NaN, negative or huge thrust)
        r = int(roll / 2)
        p = int(pitch / 2)
        m1 = _to_int32(thrust - r + p + yaw)
        m2 = _to_int32(thrust - r - p - yaw)
        m3 = _to_int32(thrust + r - p + yaw)
        m4 = _to_int32(thrust + r + p - yaw)
    if new:  # saturate_cap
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


# ================================================================ plant pieces (scalars)
@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _step_euler(px: float, py: float, pz: float, vx: float, vy: float, vz: float, qw: float,
                qx: float, qy: float, qz: float, p: float, q: float, r: float, thrust: float,
                tx: float, ty: float, tz: float, h: float, c: Constants) -> tuple[float, ...]:
    """``RigidBody.step_euler`` → the new 13 state values (acceleration read-out left out:
    nothing here uses it)."""
    f = 2.0 * thrust * c.inv_m
    g = c.gravity
    px += h * vx
    py += h * vy
    pz += h * vz
    nvx = vx + h * f * (qx * qz + qw * qy)
    nvy = vy + h * f * (qy * qz - qw * qx)
    nvz = vz + h * (f * (0.5 - qx * qx - qy * qy) - g)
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
               jz: float) -> tuple[float, ...]:
    """One RK4 stage of ``RigidBody.step_rk4``: the thrust acceleration (gravity apart), the
    quaternion rate (halved, as there) and Euler's equations, at (q, ω); inlined, so the
    four stages are the core's operations exactly."""
    return (f * (x * z + w * y), f * (y * z - w * x), f * (0.5 - x * x - y * y),
            -x * p - y * q - z * r, w * p + y * r - z * q, w * q + z * p - x * r,
            w * r + x * q - y * p,
            ax_ + jx * q * r, ay_ + jy * r * p, az_ + jz * p * q)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _step_rk4(px: float, py: float, pz: float, vx: float, vy: float, vz: float, w0: float,
              x0: float, y0: float, z0: float, p0: float, q0: float, r0: float, thrust: float,
              tx: float, ty: float, tz: float, h: float, c: Constants) -> tuple[float, ...]:
    """``RigidBody.step_rk4`` → the new 13 state values (acceleration read-out left out)."""
    f = 2.0 * thrust * c.inv_m
    g = c.gravity
    ax_ = tx * c.inv_ixx
    ay_ = ty * c.inv_iyy
    az_ = tz * c.inv_izz
    jx = c.jx
    jy = c.jy
    jz = c.jz
    hh = 0.5 * h
    cc = 0.5 * hh
    a1x, a1y, a1z, kw1, kx1, ky1, kz1, kp1, kq1, kr1 = _rk4_slope(
        w0, x0, y0, z0, p0, q0, r0, f, ax_, ay_, az_, jx, jy, jz)
    a2x, a2y, a2z, kw2, kx2, ky2, kz2, kp2, kq2, kr2 = _rk4_slope(
        w0 + cc * kw1, x0 + cc * kx1, y0 + cc * ky1, z0 + cc * kz1,
        p0 + hh * kp1, q0 + hh * kq1, r0 + hh * kr1, f, ax_, ay_, az_, jx, jy, jz)
    a3x, a3y, a3z, kw3, kx3, ky3, kz3, kp3, kq3, kr3 = _rk4_slope(
        w0 + cc * kw2, x0 + cc * kx2, y0 + cc * ky2, z0 + cc * kz2,
        p0 + hh * kp2, q0 + hh * kq2, r0 + hh * kr2, f, ax_, ay_, az_, jx, jy, jz)
    a4x, a4y, a4z, kw4, kx4, ky4, kz4, kp4, kq4, kr4 = _rk4_slope(
        w0 + hh * kw3, x0 + hh * kx3, y0 + hh * ky3, z0 + hh * kz3,
        p0 + h * kp3, q0 + h * kq3, r0 + h * kr3, f, ax_, ay_, az_, jx, jy, jz)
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
def _plant_step(S: np.ndarray, IS: np.ndarray, j: int, p1: int, p2: int, p3: int, p4: int,
                c: Constants) -> int:
    """``Plant.step(pwm)`` with ``MotorModel.update``; returns the crash code (0 = none)."""
    px = S[j, PX]
    py = S[j, PY]
    pz = S[j, PZ]
    vx = S[j, VX]
    vy = S[j, VY]
    vz = S[j, VZ]
    qw = S[j, QW]
    qx = S[j, QX]
    qy = S[j, QY]
    qz = S[j, QZ]
    wx = S[j, WX]
    wy = S[j, WY]
    wz = S[j, WZ]
    r1 = S[j, R1]
    r2 = S[j, R2]
    r3 = S[j, R3]
    r4 = S[j, R4]
    on_ground = IS[j, ON_GROUND]
    # ---- MotorModel.update
    c3 = c.c3
    c2 = c.c2
    c1 = c.c1
    c0 = c.c0
    a = c.alpha
    st = c.max_step
    u1 = ((c3 * p1 + c2) * p1 + c1) * p1 + c0 if p1 else 0.0
    u2 = ((c3 * p2 + c2) * p2 + c1) * p2 + c0 if p2 else 0.0
    u3 = ((c3 * p3 + c2) * p3 + c1) * p3 + c0 if p3 else 0.0
    u4 = ((c3 * p4 + c2) * p4 + c1) * p4 + c0 if p4 else 0.0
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
    # ---- Plant.step: ground contact (resting, lift-off, touchdown), crash check
    crash = 0
    rest = False
    if pz <= 0.0 and vz <= 0.0 and thrust * (1.0 - 2.0 * (qx * qx + qy * qy)) < c.mg:
        rest = not on_ground    # resting: no integration; clamped once
    else:
        if c.rk4:
            px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz = _step_rk4(
                px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, thrust, tx, ty, tz,
                c.dt, c)
        else:
            px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz = _step_euler(
                px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, thrust, tx, ty, tz,
                c.dt, c)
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
    if rest:  # Plant._rest, then _check_crash
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        pz = 0.0
        vx = 0.0
        vy = 0.0
        vz = 0.0
        wx = 0.0
        wy = 0.0
        wz = 0.0
        qw = math.cos(0.5 * yaw)
        qx = 0.0
        qy = 0.0
        qz = math.sin(0.5 * yaw)
        on_ground = 1
        crash = _check_crash(px, py, pz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, c)
    S[j, PX] = px
    S[j, PY] = py
    S[j, PZ] = pz
    S[j, VX] = vx
    S[j, VY] = vy
    S[j, VZ] = vz
    S[j, QW] = qw
    S[j, QX] = qx
    S[j, QY] = qy
    S[j, QZ] = qz
    S[j, WX] = wx
    S[j, WY] = wy
    S[j, WZ] = wz
    S[j, R1] = r1
    S[j, R2] = r2
    S[j, R3] = r3
    S[j, R4] = r4
    IS[j, ON_GROUND] = on_ground
    return crash


# ================================================================ flights in lockstep
# Per-lane scratch E[lane, :] of one tick: the estimate and its firmware-unit conversion.
_EPX, _EPY, _EPZ = 0, 1, 2            # position estimate
_ATT_R, _ATT_P, _ATT_Y = 3, 4, 5      # attitude, deg (legacy pitch)
_VELX, _VELY, _VELZ = 6, 7, 8         # world velocity of the estimate
_GYX, _GYY, _GYZ = 9, 10, 11          # gyro, deg/s (raw, then filtered)
_N_E = 12


@njit(cache=True, nogil=True, error_model="numpy")
def _fly_lanes(
    cols: np.ndarray, k0: int, nt: int, white: np.ndarray, P: np.ndarray, S: np.ndarray,
    IS: np.ndarray, G: np.ndarray, L: np.ndarray, idle: np.ndarray,
    t_start: np.ndarray, t_reached: np.ndarray, t_done: np.ndarray, entries: np.ndarray,
    over: np.ndarray, wp: np.ndarray, wdir: np.ndarray, hold: np.ndarray, sig: np.ndarray,
    gms: np.ndarray, c: Constants,
) -> None:
    """Flights ``cols`` (lanes; ``white[ln]``: the normals of ``cols[ln]``) from tick ``k0``
    for at most ``nt`` ticks, each until it ends (then ``IS[j, DONE]`` = 1): ``run_fast``'s
    loop. All lanes are at the same tick; each stage of the tick loops over the lanes, so
    the CPU overlaps the independent flights' dependency chains (one flight alone is
    latency-bound: its libm calls and PID arithmetic each wait for the previous)."""
    nl = cols.shape[0]
    E = np.empty((nl, _N_E))
    W = np.empty((nl, 12))                    # this tick's 12 standard normals per lane
    # the lanes' PCG64 states (inline noise), in registers-to-be for the whole call
    s_hi = np.empty(nl, dtype=np.uint64)
    s_lo = np.empty(nl, dtype=np.uint64)
    i_hi = np.empty(nl, dtype=np.uint64)
    i_lo = np.empty(nl, dtype=np.uint64)
    for ln in range(nl):
        s_hi[ln] = P[cols[ln], P_STATE_HI]
        s_lo[ln] = P[cols[ln], P_STATE_LO]
        i_hi[ln] = P[cols[ln], P_INC_HI]
        i_lo[ln] = P[cols[ln], P_INC_LO]
    M = np.empty((nl, 4), dtype=np.int64)
    alive = np.empty(nl, dtype=np.bool_)
    n_alive = 0
    for ln in range(nl):
        alive[ln] = IS[cols[ln], DONE] == 0
        if alive[ln]:
            n_alive += 1
    nw = wp.shape[0]
    new = c.new
    deg = c.deg
    pi = math.pi
    k_first = c.k_first
    a_gm = c.gm_a
    for r in range(nt):
        if n_alive == 0:
            break
        k = k0 + r
        position_tick = (2 * k + 2) % 10 == 0
        has_sp = k >= k_first  # run_fast: no setpoint before the first position tick
        if c.inline_noise:
            # SensorNoise's next row of 12 normals per lane, from its PCG64; consecutive
            # draws are of different lanes, so their state chains overlap in the CPU
            for i in range(12):
                for ln in range(nl):
                    if alive[ln]:
                        W[ln, i], s_hi[ln], s_lo[ln] = _normal(s_hi[ln], s_lo[ln], i_hi[ln],
                                                               i_lo[ln])
        # ---- SensorNoise.sample, Sensors.measure, OnboardController's conversions
        for ln in range(nl):
            if not alive[ln]:
                continue
            j = cols[ln]
            if not c.inline_noise:
                for i in range(12):
                    W[ln, i] = white[ln, r, i]
            if c.correlated:
                for i in range(12):
                    S[j, GM + i] = a_gm * S[j, GM + i] + gms[i] * W[ln, i]
                n0 = S[j, GM + 0]
                n1 = S[j, GM + 1]
                n2 = S[j, GM + 2]
                n3 = S[j, GM + 3]
                n4 = S[j, GM + 4]
                n5 = S[j, GM + 5]
                n6 = S[j, GM + 6]
                n7 = S[j, GM + 7]
                n8 = S[j, GM + 8]
                n9 = S[j, GM + 9]
                n10 = S[j, GM + 10]
                n11 = S[j, GM + 11]
            else:
                n0 = W[ln, 0] * sig[0]
                n1 = W[ln, 1] * sig[1]
                n2 = W[ln, 2] * sig[2]
                n3 = W[ln, 3] * sig[3]
                n4 = W[ln, 4] * sig[4]
                n5 = W[ln, 5] * sig[5]
                n6 = W[ln, 6] * sig[6]
                n7 = W[ln, 7] * sig[7]
                n8 = W[ln, 8] * sig[8]
                n9 = W[ln, 9] * sig[9]
                n10 = W[ln, 10] * sig[10]
                n11 = W[ln, 11] * sig[11]
            qw = S[j, QW]
            qx = S[j, QX]
            qy = S[j, QY]
            qz = S[j, QZ]
            xy2 = qx * qx + qy * qy  # the sweep's max tilt (true attitude)
            if xy2 > S[j, XY2MAX]:
                S[j, XY2MAX] = xy2
            sinp = 2.0 * (qw * qy - qz * qx)
            if sinp > 1.0:
                sinp = 1.0
            elif sinp < -1.0:
                sinp = -1.0
            roll = math.atan2(2.0 * (qw * qx + qy * qz), 1.0 - 2.0 * (qx * qx + qy * qy)) + n6
            pitch = math.asin(sinp) + n7
            yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz)) + n8
            if not (-pi < yaw and yaw <= pi):
                yaw = math.atan2(math.sin(yaw), math.cos(yaw))
            cr = math.cos(0.5 * roll)
            sr = math.sin(0.5 * roll)
            cp = math.cos(0.5 * pitch)
            sp = math.sin(0.5 * pitch)
            cy = math.cos(0.5 * yaw)
            sy = math.sin(0.5 * yaw)
            ew = cr * cp * cy + sr * sp * sy
            ex = sr * cp * cy - cr * sp * sy
            ey = cr * sp * cy + sr * cp * sy
            ez = cr * cp * sy - sr * sp * cy
            # Sensors.measure gets ground_truth/odom's body twist and rotates it back with
            # the true attitude (rotate_inverse, then rotate), then adds the noise
            vx = S[j, VX]
            vy = S[j, VY]
            vz = S[j, VZ]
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
            vxn = bx + qw * tx + (qy * tz - qz * ty) + n3
            vyn = by + qw * ty + (qz * tx - qx * tz) + n4
            vzn = bz + qw * tz + (qx * ty - qy * tx) + n5
            mx = -ex  # rotate_inverse = rotate with the conjugate
            my = -ey
            mz = -ez
            tx = 2.0 * (my * vzn - mz * vyn)
            ty = 2.0 * (mz * vxn - mx * vzn)
            tz = 2.0 * (mx * vyn - my * vxn)
            lx = vxn + ew * tx + (my * tz - mz * ty)
            ly = vyn + ew * ty + (mz * tx - mx * tz)
            lz = vzn + ew * tz + (mx * ty - my * tx)
            E[ln, _EPX] = S[j, PX] + n0
            E[ln, _EPY] = S[j, PY] + n1
            E[ln, _EPZ] = S[j, PZ] + n2
            # OnboardController.step: the estimate in the firmware's units
            sinp = 2.0 * (ew * ey - ez * ex)
            if sinp > 1.0:
                sinp = 1.0
            elif sinp < -1.0:
                sinp = -1.0
            E[ln, _ATT_R] = math.atan2(2.0 * (ew * ex + ey * ez),
                                       1.0 - 2.0 * (ex * ex + ey * ey)) * deg
            E[ln, _ATT_P] = -math.asin(sinp) * deg
            E[ln, _ATT_Y] = math.atan2(2.0 * (ew * ez + ex * ey),
                                       1.0 - 2.0 * (ey * ey + ez * ez)) * deg
            tx = 2.0 * (ey * lz - ez * ly)
            ty = 2.0 * (ez * lx - ex * lz)
            tz = 2.0 * (ex * ly - ey * lx)
            E[ln, _VELX] = lx + ew * tx + (ey * tz - ez * ty)
            E[ln, _VELY] = ly + ew * ty + (ez * tx - ex * tz)
            E[ln, _VELZ] = lz + ew * tz + (ex * ty - ey * tx)
            E[ln, _GYX] = (S[j, WX] + n9) * deg
            E[ln, _GYY] = (S[j, WY] + n10) * deg
            E[ln, _GYZ] = (S[j, WZ] + n11) * deg
        # ---- run_fast: the commander on position ticks (+ the sweep's overshoot)
        if position_tick:
            for ln in range(nl):
                if not alive[ln]:
                    continue
                j = cols[ln]
                idx = IS[j, INDEX]
                if k > k_first and IS[j, STATUS] == FLYING:
                    proj = ((S[j, PX] - wp[idx, 0]) * wdir[idx, 0]
                            + (S[j, PY] - wp[idx, 1]) * wdir[idx, 1])
                    proj += (S[j, PZ] - wp[idx, 2]) * wdir[idx, 2]
                    if proj > over[j, idx]:
                        over[j, idx] = proj
                # Commander.update
                if IS[j, STATUS] == WAITING:
                    IS[j, STATUS] = FLYING
                    IS[j, T_FIRST] = k
                    t_start[j, 0] = k
                while True:
                    idx = IS[j, INDEX]
                    dx = E[ln, _EPX] - wp[idx, 0]
                    dy = E[ln, _EPY] - wp[idx, 1]
                    dz = E[ln, _EPZ] - wp[idx, 2]
                    if not dx * dx + dy * dy + dz * dz <= c.tol2:
                        IS[j, HOLD_START] = -1
                        break
                    if IS[j, HOLD_START] == -1:
                        IS[j, HOLD_START] = k
                        entries[j, idx] += 1
                        if t_reached[j, idx] == -1:
                            t_reached[j, idx] = k
                    if k - IS[j, HOLD_START] < hold[idx]:
                        break
                    t_done[j, idx] = k
                    IS[j, HOLD_START] = -1
                    idx += 1
                    IS[j, INDEX] = idx
                    if idx >= nw:
                        IS[j, STATUS] = COMPLETE
                        IS[j, K_END] = k
                        break
                    t_start[j, idx] = k
        # ---- FirmwareController.step, tick 2k+1 (not an attitude tick), and the gyro
        # filter of tick 2k+2 (the same raw sample again)
        for ln in range(nl):
            if not alive[ln]:
                continue
            j = cols[ln]
            if c.gyro_on:
                gx = E[ln, _GYX]
                gy = E[ln, _GYY]
                gz = E[ln, _GYZ]
                _gyro_lpf(S, j, GX1, gx, c)
                _gyro_lpf(S, j, GY1, gy, c)
                _gyro_lpf(S, j, GZ1, gz, c)
                E[ln, _GYX] = _gyro_lpf(S, j, GX1, gx, c)
                E[ln, _GYY] = _gyro_lpf(S, j, GY1, gy, c)
                E[ln, _GYZ] = _gyro_lpf(S, j, GZ1, gz, c)
            if new and has_sp != (IS[j, PREV_MODE] == 1):
                IS[j, PREV_MODE] = 1 if has_sp else 0
                _reinitialize(S, j, E[ln, _EPX], E[ln, _EPY], E[ln, _EPZ], E[ln, _ATT_R],
                              E[ln, _ATT_P], E[ln, _ATT_Y])
            if S[j, THRUST] == 0.0:
                _thrust_zero(S, IS, j, new, E[ln, _EPX], E[ln, _EPY], E[ln, _EPZ],
                             E[ln, _ATT_R], E[ln, _ATT_P], E[ln, _ATT_Y])
            # tick 2k+2 (its mode-change test cannot fire: same setpoint as tick 2k+1)
            if has_sp:
                S[j, YAW_SP] = c.yaw_sp
        # ---- tick 2k+2: position and velocity PIDs when (2k+2) % 10 == 0 (these ticks
        # always have a setpoint: the commander gives the first one on the first of them)
        if position_tick:
            for ln in range(nl):
                if not alive[ln]:
                    continue
                j = cols[ln]
                spi = IS[j, INDEX] if IS[j, INDEX] < nw else nw - 1
                ro, pi_, th = _position(S, G, L, j, wp[spi, 0], wp[spi, 1], wp[spi, 2],
                                        E[ln, _EPX], E[ln, _EPY], E[ln, _EPZ], E[ln, _VELX],
                                        E[ln, _VELY], E[ln, _VELZ], E[ln, _ATT_Y], c)
                S[j, ROLL_SP] = ro
                S[j, PITCH_SP] = pi_
                S[j, THRUST] = th
        # ---- tick 2k+2: attitude and rate PIDs, thrust-zero reset, mixing
        dt = c.att_dt
        for ln in range(nl):
            if not alive[ln]:
                continue
            j = cols[ln]
            if has_sp:
                roll_sp = S[j, ROLL_SP]
                pitch_sp = S[j, PITCH_SP]
            else:  # manual overrides with the null setpoint
                S[j, THRUST] = 0.0
                S[j, ROLL_SP] = 0.0
                S[j, PITCH_SP] = 0.0
                roll_sp = 0.0
                pitch_sp = 0.0
            att_r = E[ln, _ATT_R]
            att_p = E[ln, _ATT_P]
            att_y = E[ln, _ATT_Y]
            rr = _pid_att(S, G, j, PID_ROLL, roll_sp, att_r, new, False, dt)
            pr = _pid_att(S, G, j, PID_PITCH, pitch_sp, att_p, new, False, dt)
            yr = _pid_att(S, G, j, PID_YAW, S[j, YAW_SP], att_y, new, True, dt)
            c_roll = _saturate_int16(_pid_att(S, G, j, PID_RR, rr, E[ln, _GYX], new, False,
                                              dt))
            c_pitch = _saturate_int16(_pid_att(S, G, j, PID_PR, pr, -E[ln, _GYY], new, False,
                                               dt))
            c_yaw = -_saturate_int16(_pid_att(S, G, j, PID_YR, yr, E[ln, _GYZ], new, False,
                                              dt))
            thrust = S[j, THRUST]
            if thrust == 0.0:
                _thrust_zero(S, IS, j, new, E[ln, _EPX], E[ln, _EPY], E[ln, _EPZ], att_r,
                             att_p, att_y)
                m = idle[j]   # the mixer's output for thrust 0
                M[ln, 0] = m
                M[ln, 1] = m
                M[ln, 2] = m
                M[ln, 3] = m
            else:
                IS[j, C_ROLL] = c_roll
                IS[j, C_PITCH] = c_pitch
                IS[j, C_YAW] = c_yaw
                m1, m2, m3, m4 = _mix(new, thrust, c_roll, c_pitch, c_yaw, idle[j])
                M[ln, 0] = m1
                M[ln, 1] = m2
                M[ln, 2] = m3
                M[ln, 3] = m4
        # ---- run_fast: complete? timeout? plant step, crashed?
        for ln in range(nl):
            if not alive[ln]:
                continue
            j = cols[ln]
            if IS[j, STATUS] == COMPLETE:
                IS[j, K_LOOP] = k
            elif k >= c.max_tick:
                IS[j, STATUS] = TIMEOUT
                IS[j, K_END] = k
                IS[j, K_LOOP] = k
            else:
                crash = _plant_step(S, IS, j, M[ln, 0], M[ln, 1], M[ln, 2], M[ln, 3], c)
                if not crash:
                    continue
                IS[j, STATUS] = CRASHED
                IS[j, CRASH] = crash
                IS[j, K_END] = k + 1
                IS[j, K_LOOP] = k + 1
                xy2 = S[j, QX] * S[j, QX] + S[j, QY] * S[j, QY]  # never measured: count it
                if xy2 > S[j, XY2MAX]:
                    S[j, XY2MAX] = xy2
            IS[j, DONE] = 1
            alive[ln] = False
            n_alive -= 1
    for ln in range(nl):
        P[cols[ln], P_STATE_HI] = s_hi[ln]
        P[cols[ln], P_STATE_LO] = s_lo[ln]


@njit(cache=True, nogil=True, error_model="numpy")
def fly_chunk(
    cols: np.ndarray, k0: int, nt: int, white: np.ndarray, P: np.ndarray, S: np.ndarray,
    IS: np.ndarray, G: np.ndarray, L: np.ndarray, idle: np.ndarray,
    t_start: np.ndarray, t_reached: np.ndarray, t_done: np.ndarray, entries: np.ndarray,
    over: np.ndarray, wp: np.ndarray, wdir: np.ndarray, hold: np.ndarray, sig: np.ndarray,
    gms: np.ndarray, c: Constants,
) -> None:
    """Flights ``cols`` (``white[i]`` for ``cols[i]``) over ticks k0 … k0+nt−1, all in
    lockstep; releases the GIL, so threads can run it on different flights."""
    _fly_lanes(cols, k0, nt, white, P, S, IS, G, L, idle, t_start, t_reached, t_done,
               entries, over, wp, wdir, hold, sig, gms, c)


@njit(cache=True, nogil=True, error_model="numpy", parallel=True)
def fly_chunk_parallel(
    cols: np.ndarray, k0: int, nt: int, white: np.ndarray, P: np.ndarray, S: np.ndarray,
    IS: np.ndarray, G: np.ndarray, L: np.ndarray, idle: np.ndarray,
    t_start: np.ndarray, t_reached: np.ndarray, t_done: np.ndarray, entries: np.ndarray,
    over: np.ndarray, wp: np.ndarray, wdir: np.ndarray, hold: np.ndarray, sig: np.ndarray,
    gms: np.ndarray, c: Constants,
) -> None:
    """:func:`fly_chunk` with blocks of 16 lanes spread over numba's threads (``prange``)."""
    nb = (cols.shape[0] + 15) // 16
    for b in prange(nb):
        lo = b * 16
        hi = min(lo + 16, cols.shape[0])
        # contiguous copies: the same argument types as fly_chunk's, one compilation
        _fly_lanes(np.ascontiguousarray(cols[lo:hi]), k0, nt,
                   np.ascontiguousarray(white[lo:hi]), P, S, IS, G, L, idle, t_start, t_reached,
                   t_done, entries, over, wp, wdir, hold, sig, gms, c)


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
    _fly_lanes(cols, k0, c.max_tick + 1, white, P, S, IS, G, L, idle, t_start, t_reached,
               t_done, entries, over, wp, wdir, hold, sig, gms, c)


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
