"""The compiled kernel's trajectory evaluation: :mod:`crazyflie_sil.firmware.pptraj`'s per-tick
functions (``piecewise_eval``, ``piecewise_eval_reversed``, ``piecewise_duration``,
``piecewise_is_finished``, ``traj_eval_invalid`` and the scalar angle helpers) as numba code,
split into what depends on the trajectory alone (prepared once, when it is set) and what
depends on the time (per tick).

Why: the kernel (:mod:`.kernel`) flies the high-level commander's trajectories itself, once
per 10 ms on every flight (2021.06's watchdog: every 1 ms), and must give the reference's bits
(``==``, NaN where it gives NaN, the same signed zeros). So each function is the reference's
written out again in float32, operation by operation in the same order and association (no
``fastmath``, every constant a float32 one, ``sinf``/``cosf`` the double functions of the
float32 argument rounded once, ``sqrtf`` the double square root rounded once). Nothing is
skipped that can change a bit: ``+ 0`` terms, ``0·t`` in Horner's first steps (a derivative's
top coefficients are the +0 ``polyder`` writes) and the zero entries of the rotation are all
computed. What is skipped changes none: the yaw polynomial's second and third derivatives
(unused) and, in the end hold, everything but position and yaw (overwritten with zeros).

Prepared (:func:`prepare_piecewise`, after every change of the trajectory): what the reference
computes on every evaluation from the trajectory alone, by the same float32 operations in the
same order, so the same bits — each piece's copy shifted (reversed: the constant terms plus
``shift``), stretched by ``timescale`` (forward: skipped at 1, as the reference does),
reflected (reversed) and differentiated three times (``polyder``); each piece's
``duration·timescale``; the trajectory's ``piecewise_duration``; and the rotation of
``traj_eval_transform``, ``mrotz(normalize_radians(shift_yaw))`` and that angle. Per tick
(:func:`piecewise_eval`, :func:`piecewise_eval_reversed`): find the piece with the reference's
float32 time arithmetic, Horner on the prepared coefficients, the flatness map, the rotation's
products and the shift. The end holds evaluate the pieces as stored (unstretched), as the
reference does.

Arrays: ``TP[j, row, :]`` (float64, float32 values) is flight ``j``'s trajectory, a piece a row
of :data:`TP_COLS`: the firmware's memory order x[8] y[8] z[8] yaw[8] duration
(``kernel_layout.PIECE_FLOATS`` = 33), then :data:`PIECE_SDUR` (``duration·timescale``) and
the prepared coefficients from :data:`PIECE_PREP`: per axis x, y, z (:data:`PREP_X`,
:data:`PREP_Y`, :data:`PREP_Z`) the position's 8 coefficients, the velocity's 7, the
acceleration's 6 and the jerk's 5 (:data:`PREP_POS`, :data:`PREP_VEL`, :data:`PREP_ACC`,
:data:`PREP_JERK`; the top ones left out are the +0 ``polyder`` writes), and for yaw
(:data:`PREP_YAW`) its 8 and its rate's 7. ``C[j, h:h + N_TRAJ]`` (float64) is the
trajectory's header (:data:`TRAJ_T_BEGIN` … :data:`TRAJ_ROT`: the inputs t_begin, timescale,
shift, shift_yaw, and the prepared duration, angle and 3×3 rotation, row-major);
an evaluation goes to ``C[j, e:e + N_EV]`` (:mod:`.kernel_layout`'s EV order). Arguments that
are float32 in the C are float64 holding float32 values, converted with ``np.float32`` on
entry. The per-tick functions allocate nothing and make no array views: they index the
flights' arrays with ``j`` and offsets.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from crazyflie_sil.batch import kernel_cache  # noqa: F401  (clears a stale numba cache)
from crazyflie_sil.batch.kernel_layout import (
    EV_ACC,
    EV_JERK,
    EV_OMEGA,
    EV_POS,
    EV_VEL,
    EV_YAW,
    N_EV,
    PIECE_DURATION,
    PIECE_FLOATS,
)
from crazyflie_sil.firmware import pptraj as _ref

__all__ = ["N_TRAJ", "PIECE_PREP", "PIECE_SDUR", "PREP_ACC", "PREP_JERK", "PREP_POS",
           "PREP_VEL", "PREP_X", "PREP_Y", "PREP_YAW", "PREP_Z", "TP_COLS", "TRAJ_ANGLE",
           "TRAJ_DURATION", "TRAJ_ROT", "TRAJ_SHIFT", "TRAJ_SHIFT_YAW", "TRAJ_TIMESCALE",
           "TRAJ_T_BEGIN", "degrees", "normalize_radians", "piecewise_duration",
           "piecewise_eval", "piecewise_eval_reversed", "piecewise_is_finished",
           "prepare_piecewise", "radians", "shortest_signed_angle_radians",
           "traj_eval_invalid"]

# ---------------------------------------------------------------- a piece's row TP[j, row, :]
PIECE_SDUR = PIECE_FLOATS       # 33: duration·timescale (float32), the piece's length in t
PIECE_PREP = PIECE_SDUR + 1     # 34: the prepared coefficients (ascending, float32 values)
PREP_POS = 0                    # in an axis' block: the position's 8 coefficients,
PREP_VEL = PREP_POS + 8         #   the velocity's 7 (its 8th: +0),
PREP_ACC = PREP_VEL + 7         #   the acceleration's 6 (+0, +0),
PREP_JERK = PREP_ACC + 6        #   the jerk's 5 (+0, +0, +0)
_AXIS_PREP = PREP_JERK + 5      # 26 per axis x, y, z
PREP_X = PIECE_PREP             # 34
PREP_Y = PREP_X + _AXIS_PREP    # 60
PREP_Z = PREP_Y + _AXIS_PREP    # 86
PREP_YAW = PREP_Z + _AXIS_PREP  # 112: yaw's 8, its rate's 7
TP_COLS = (PREP_YAW + 15 + 7) // 8 * 8   # 128 (127 used): whole cache lines

# ---------------------------------------------------------------- the header C[j, h:h + N_TRAJ]
TRAJ_T_BEGIN = 0                # t_begin (s, float32)
TRAJ_TIMESCALE = 1              # timescale (float32)
TRAJ_SHIFT = 2                  # shift x, y, z (m, float32)
TRAJ_SHIFT_YAW = 5              # shift_yaw (rad, float32)
TRAJ_DURATION = 6               # prepared: piecewise_duration (s, float32)
TRAJ_ANGLE = 7                  # prepared: normalize_radians(shift_yaw) (rad, float32)
TRAJ_ROT = 8                    # prepared: mrotz(that angle), 9 entries row-major (float32)
N_TRAJ = TRAJ_ROT + 9           # 17

_f32 = np.float32
_PP = _ref.PP_SIZE          # coefficients per axis (8)

# float32 constants, the reference's own values (a float64 literal would widen the expression)
_ZERO = _f32(0.0)
_ONE = _f32(1.0)
_NAN = _f32(math.nan)
_GRAV = _f32(_ref.GRAV)
_PI_F = _f32(_ref.M_PI_F)
_TWO_PI = _f32(_ref._TWO_PI)
_DEG_PER_RAD = _f32(_ref._DEG_PER_RAD)
_RAD_PER_DEG = _f32(_ref._RAD_PER_DEG)
_I1, _I2, _I3, _I4, _I5, _I6, _I7 = (_f32(v) for v in _ref._INDEX[1:])   # polyder's i
# mrotz's K = mcrossmat(ẑ) and K·K, as the reference computes them (signed zeros included)
(_K00, _K01, _K02), (_K10, _K11, _K12), (_K20, _K21, _K22) = (
    tuple(_f32(v) for v in row) for row in _ref._K_Z)
(_Q00, _Q01, _Q02), (_Q10, _Q11, _Q12), (_Q20, _Q21, _Q22) = (
    tuple(_f32(v) for v in row) for row in _ref._KK_Z)

_OPTS = {"cache": True, "nogil": True, "error_model": "numpy"}
_INLINE = {**_OPTS, "inline": "always"}
"""The per-tick functions: inlined by numba into their callers, so that the kernel's per-tick
path (:func:`.kernel_commander.commander_tick`) is one function, with no calls passing the
arrays' structs (nor, there, reference counts: its arrays are borrowed ones)."""


# ---------------------------------------------------------------- math3d.h scalars
@njit(**_OPTS)
def radians(deg: np.float32) -> np.float32:
    """``radians``: ``(M_PI_F / 180.0f) * degrees``."""
    return _RAD_PER_DEG * _f32(deg)


@njit(**_OPTS)
def degrees(rad: np.float32) -> np.float32:
    """``degrees``: ``(180.0f / M_PI_F) * radians``."""
    return _DEG_PER_RAD * _f32(rad)


@njit(**_OPTS)
def _fmodf(x: np.float32, y: np.float32) -> np.float32:
    """``fmodf``: exact, so the double ``fmod`` of the two floats rounded is the same; NaN
    for an infinite ``x`` or ``y == 0``."""
    return _f32(np.fmod(np.float64(x), np.float64(y)))


@njit(**_OPTS)
def normalize_radians(rad: np.float32) -> np.float32:
    """``normalize_radians``: ``fmodf(r + copysignf(π, r), 2π) − copysignf(π, r)``."""
    r = _f32(rad)
    signed_pi = _f32(math.copysign(np.float64(_PI_F), np.float64(r)))
    return _fmodf(r + signed_pi, _TWO_PI) - signed_pi


@njit(**_OPTS)
def shortest_signed_angle_radians(start: np.float32, goal: np.float32) -> np.float32:
    """``shortest_signed_angle_radians``: ``fmodf_floored(goal − start + π, 2π) − π`` with
    ``fmodf_floored(x, n) = x − floorf(x / n) · n``."""
    x = (_f32(goal) - _f32(start)) + _PI_F
    q = _f32(np.floor(np.float64(x / _TWO_PI)))   # floorf: exact
    return (x - q * _TWO_PI) - _PI_F


@njit(**_OPTS)
def _sinf(x: np.float32) -> np.float32:
    return _f32(math.sin(np.float64(x)))


@njit(**_OPTS)
def _cosf(x: np.float32) -> np.float32:
    return _f32(math.cos(np.float64(x)))


@njit(**_OPTS)
def _sqrtf(x: np.float32) -> np.float32:
    """``sqrtf``: correctly rounded (the double root rounded once); NaN below 0."""
    if x < _ZERO:
        return _NAN
    return _f32(math.sqrt(np.float64(x)))


# ---------------------------------------------------------------- preparing (per trajectory)
@njit(**_OPTS)
def _stretch_scales(s: np.float32) -> tuple:
    """``polystretchtime``'s factors: ``(1/s)^i`` by repeated multiplication (index 0 unused)."""
    recip = _ONE / s
    s2 = recip * recip
    s3 = s2 * recip
    s4 = s3 * recip
    s5 = s4 * recip
    s6 = s5 * recip
    s7 = s6 * recip
    return (_ONE, recip, s2, s3, s4, s5, s6, s7)


@njit(**_OPTS)
def _piece_poly(TP: np.ndarray, j: int, row: int, axis: int, add_shift: bool,
                shift: np.float32, stretch: bool, sc: tuple, reflect: bool) -> tuple:
    """One axis of piece ``row`` as the reference's copy becomes: ``poly4d_shift`` (the
    constant term plus ``shift``), then ``polystretchtime`` by the factors ``sc``, then
    ``polyreflect`` (the odd coefficients negated), each only if asked."""
    b = axis * _PP
    c0 = _f32(TP[j, row, b])
    c1 = _f32(TP[j, row, b + 1])
    c2 = _f32(TP[j, row, b + 2])
    c3 = _f32(TP[j, row, b + 3])
    c4 = _f32(TP[j, row, b + 4])
    c5 = _f32(TP[j, row, b + 5])
    c6 = _f32(TP[j, row, b + 6])
    c7 = _f32(TP[j, row, b + 7])
    if add_shift:
        c0 = c0 + shift
    if stretch:
        c1 = c1 * sc[1]
        c2 = c2 * sc[2]
        c3 = c3 * sc[3]
        c4 = c4 * sc[4]
        c5 = c5 * sc[5]
        c6 = c6 * sc[6]
        c7 = c7 * sc[7]
    if reflect:
        c1 = -c1
        c3 = -c3
        c5 = -c5
        c7 = -c7
    return (c0, c1, c2, c3, c4, c5, c6, c7)


@njit(**_OPTS)
def _polyder(p: tuple) -> tuple:
    """``polyder``: ``p[i−1] = i·p[i]``, ``p[7] = 0``."""
    return (_I1 * p[1], _I2 * p[2], _I3 * p[3], _I4 * p[4], _I5 * p[5], _I6 * p[6],
            _I7 * p[7], _ZERO)


@njit(**_OPTS)
def _put(TP: np.ndarray, j: int, row: int, b: int, p: tuple, n: int) -> None:
    """The first ``n`` coefficients of ``p`` into ``TP[j, row, b:b + n]``."""
    for i in range(n):
        TP[j, row, b + i] = p[i]


@njit(**_OPTS)
def _prepare_axis(TP: np.ndarray, j: int, row: int, b: int, p: tuple, full: bool) -> None:
    """An axis' polynomial and its derivatives (``polyder`` repeated, as ``poly4d_eval``
    takes them) from ``b``: position and velocity, and if ``full`` acceleration and jerk."""
    _put(TP, j, row, b + PREP_POS, p, 8)
    p = _polyder(p)
    _put(TP, j, row, b + PREP_VEL, p, 7)
    if full:
        p = _polyder(p)
        _put(TP, j, row, b + PREP_ACC, p, 6)
        p = _polyder(p)
        _put(TP, j, row, b + PREP_JERK, p, 5)


@njit(**_OPTS)
def prepare_piecewise(TP: np.ndarray, C: np.ndarray, j: int, n_pieces: int,
                      is_reversed: bool, h: int) -> None:
    """Prepare flight ``j``'s trajectory (``TP[j, :n_pieces]`` as stored, the inputs of the
    header ``C[j, h:]``) for :func:`piecewise_eval` (``is_reversed`` false) or
    :func:`piecewise_eval_reversed` (true): each piece's ``duration·timescale`` and its
    coefficients as the reference's evaluation makes them on its copy (forward: stretched
    unless the timescale is 1; reversed: plus ``shift`` (yaw plus 0), stretched, reflected),
    with their derivatives; the header's ``piecewise_duration`` and the transform's angle
    and rotation. ``n_pieces`` >= 0."""
    ts = _f32(C[j, h + TRAJ_TIMESCALE])
    sx = _f32(C[j, h + TRAJ_SHIFT])
    sy = _f32(C[j, h + TRAJ_SHIFT + 1])
    sz = _f32(C[j, h + TRAJ_SHIFT + 2])
    # piecewise_duration: the durations summed in order, then times timescale
    total = _ZERO
    for row in range(n_pieces):
        total = total + _f32(TP[j, row, PIECE_DURATION])
    C[j, h + TRAJ_DURATION] = total * ts
    # traj_eval_transform's rotator = mrotz(normalize_radians(rotation)) (element by element:
    # (I + s·K) + (1 − cos)·K·K)
    angle = normalize_radians(_f32(C[j, h + TRAJ_SHIFT_YAW]))
    s = _sinf(angle)
    c = _ONE - _cosf(angle)
    r = h + TRAJ_ROT
    C[j, h + TRAJ_ANGLE] = angle
    C[j, r] = (_ONE + s * _K00) + c * _Q00
    C[j, r + 1] = (_ZERO + s * _K01) + c * _Q01
    C[j, r + 2] = (_ZERO + s * _K02) + c * _Q02
    C[j, r + 3] = (_ZERO + s * _K10) + c * _Q10
    C[j, r + 4] = (_ONE + s * _K11) + c * _Q11
    C[j, r + 5] = (_ZERO + s * _K12) + c * _Q12
    C[j, r + 6] = (_ZERO + s * _K20) + c * _Q20
    C[j, r + 7] = (_ZERO + s * _K21) + c * _Q21
    C[j, r + 8] = (_ONE + s * _K22) + c * _Q22
    sc = _stretch_scales(ts)
    stretch = ts != _ONE   # forward: stretching by exactly 1 is skipped (reversed: not)
    for row in range(n_pieces):
        TP[j, row, PIECE_SDUR] = _f32(TP[j, row, PIECE_DURATION]) * ts
        if is_reversed:
            px = _piece_poly(TP, j, row, 0, True, sx, True, sc, True)
            py = _piece_poly(TP, j, row, 1, True, sy, True, sc, True)
            pz = _piece_poly(TP, j, row, 2, True, sz, True, sc, True)
            pw = _piece_poly(TP, j, row, 3, True, _ZERO, True, sc, True)
        else:
            px = _piece_poly(TP, j, row, 0, False, _ZERO, stretch, sc, False)
            py = _piece_poly(TP, j, row, 1, False, _ZERO, stretch, sc, False)
            pz = _piece_poly(TP, j, row, 2, False, _ZERO, stretch, sc, False)
            pw = _piece_poly(TP, j, row, 3, False, _ZERO, stretch, sc, False)
        _prepare_axis(TP, j, row, PREP_X, px, True)
        _prepare_axis(TP, j, row, PREP_Y, py, True)
        _prepare_axis(TP, j, row, PREP_Z, pz, True)
        _prepare_axis(TP, j, row, PREP_YAW, pw, False)


# ---------------------------------------------------------------- Horner (per tick)
@njit(**_INLINE)
def _horner(TP: np.ndarray, j: int, row: int, b: int, n: int, t: np.float32) -> np.float32:
    """``polyval`` of a polynomial whose ``n`` lowest coefficients are ``TP[j, row, b:b + n]``
    and the rest the +0 that ``polyder`` leaves (``n`` = 8, 7, 6, 5: a position and its
    three derivatives): Horner's rule from ``p[7]`` down, ``x = x·t + p[i]`` from ``x = 0``,
    every step done as the reference does it (the constant ``n`` of each call site unrolls
    it)."""
    x = _ZERO
    for i in range(_PP - 1, -1, -1):
        c = _f32(TP[j, row, b + i]) if i < n else _ZERO
        x = x * t + c
    return x


# ---------------------------------------------------------------- struct traj_eval
@njit(**_INLINE)
def traj_eval_invalid(C: np.ndarray, j: int, e: int) -> None:
    """``traj_eval_invalid`` into ``C[j, e:e + N_EV]``: every member NaN (the C sets the
    position; here all, as the reference)."""
    for i in range(N_EV):
        C[j, e + i] = np.nan


@njit(**_INLINE)
def _poly4d_eval(TP: np.ndarray, j: int, row: int, t: np.float32, C: np.ndarray,
                 e: int) -> None:
    """``poly4d_eval`` of prepared piece ``row`` into ``C[j, e:]``: position, velocity,
    acceleration, jerk, yaw and the body rates of differential flatness, each vector helper
    written out as ``math3d.h`` has it."""
    pos0 = _horner(TP, j, row, PREP_X + PREP_POS, 8, t)
    pos1 = _horner(TP, j, row, PREP_Y + PREP_POS, 8, t)
    pos2 = _horner(TP, j, row, PREP_Z + PREP_POS, 8, t)
    yaw = _horner(TP, j, row, PREP_YAW + PREP_POS, 8, t)
    vel0 = _horner(TP, j, row, PREP_X + PREP_VEL, 7, t)
    vel1 = _horner(TP, j, row, PREP_Y + PREP_VEL, 7, t)
    vel2 = _horner(TP, j, row, PREP_Z + PREP_VEL, 7, t)
    dyaw = _horner(TP, j, row, PREP_YAW + PREP_VEL, 7, t)
    acc0 = _horner(TP, j, row, PREP_X + PREP_ACC, 6, t)
    acc1 = _horner(TP, j, row, PREP_Y + PREP_ACC, 6, t)
    acc2 = _horner(TP, j, row, PREP_Z + PREP_ACC, 6, t)
    jerk0 = _horner(TP, j, row, PREP_X + PREP_JERK, 5, t)
    jerk1 = _horner(TP, j, row, PREP_Y + PREP_JERK, 5, t)
    jerk2 = _horner(TP, j, row, PREP_Z + PREP_JERK, 5, t)

    # thrust = vadd(acc, (0, 0, g)); z_body = vnormalize(thrust) = vscl(1 / vmag, thrust)
    th0 = acc0 + _ZERO
    th1 = acc1 + _ZERO
    th2 = acc2 + _GRAV
    mag = _sqrtf(th0 * th0 + th1 * th1 + th2 * th2)
    inv = _ONE / mag
    zb0 = inv * th0
    zb1 = inv * th1
    zb2 = inv * th2
    # x_world = (cos ψ, sin ψ, 0); y_body = vnormalize(vcross(z_body, x_world))
    xw0 = _cosf(yaw)
    xw1 = _sinf(yaw)
    xw2 = _ZERO
    c0 = zb1 * xw2 - zb2 * xw1
    c1 = zb2 * xw0 - zb0 * xw2
    c2 = zb0 * xw1 - zb1 * xw0
    inv_c = _ONE / _sqrtf(c0 * c0 + c1 * c1 + c2 * c2)
    yb0 = inv_c * c0
    yb1 = inv_c * c1
    yb2 = inv_c * c2
    # x_body = vcross(y_body, z_body)
    xb0 = yb1 * zb2 - yb2 * zb1
    xb1 = yb2 * zb0 - yb0 * zb2
    xb2 = yb0 * zb1 - yb1 * zb0
    # vorthunit(jerk, z_body) = jerk − (jerk·z_body) z_body; h_w = vscl(1 / vmag(thrust), ·)
    d = jerk0 * zb0 + jerk1 * zb1 + jerk2 * zb2
    jo0 = jerk0 - d * zb0
    jo1 = jerk1 - d * zb1
    jo2 = jerk2 - d * zb2
    h0 = inv * jo0
    h1 = inv * jo1
    h2 = inv * jo2

    C[j, e + EV_POS] = pos0
    C[j, e + EV_POS + 1] = pos1
    C[j, e + EV_POS + 2] = pos2
    C[j, e + EV_VEL] = vel0
    C[j, e + EV_VEL + 1] = vel1
    C[j, e + EV_VEL + 2] = vel2
    C[j, e + EV_ACC] = acc0
    C[j, e + EV_ACC + 1] = acc1
    C[j, e + EV_ACC + 2] = acc2
    C[j, e + EV_JERK] = jerk0
    C[j, e + EV_JERK + 1] = jerk1
    C[j, e + EV_JERK + 2] = jerk2
    C[j, e + EV_OMEGA] = -(h0 * yb0 + h1 * yb1 + h2 * yb2)
    C[j, e + EV_OMEGA + 1] = h0 * xb0 + h1 * xb1 + h2 * xb2
    C[j, e + EV_OMEGA + 2] = zb2 * dyaw
    C[j, e + EV_YAW] = yaw


@njit(**_INLINE)
def _rotz3(C: np.ndarray, j: int, k: int, r: int) -> None:
    """``mvmul(rotator, v)`` on ``C[j, k:k+3]``, in place, the rotator at ``C[j, r:r+9]``."""
    v0 = _f32(C[j, k])
    v1 = _f32(C[j, k + 1])
    v2 = _f32(C[j, k + 2])
    C[j, k] = _f32(C[j, r]) * v0 + _f32(C[j, r + 1]) * v1 + _f32(C[j, r + 2]) * v2
    C[j, k + 1] = _f32(C[j, r + 3]) * v0 + _f32(C[j, r + 4]) * v1 + _f32(C[j, r + 5]) * v2
    C[j, k + 2] = _f32(C[j, r + 6]) * v0 + _f32(C[j, r + 7]) * v1 + _f32(C[j, r + 8]) * v2


@njit(**_INLINE)
def _traj_eval_transform(C: np.ndarray, j: int, h: int, e: int) -> None:
    """``traj_eval_transform`` of ``C[j, e:]`` by the header's prepared rotation: position,
    velocity and acceleration rotated about z by ``normalize_radians(shift_yaw)``, that angle
    added to the yaw, then ``shift`` added to the position."""
    r = h + TRAJ_ROT
    _rotz3(C, j, e + EV_POS, r)
    _rotz3(C, j, e + EV_VEL, r)
    _rotz3(C, j, e + EV_ACC, r)
    C[j, e + EV_YAW] = _f32(C[j, e + EV_YAW]) + _f32(C[j, h + TRAJ_ANGLE])
    for i in range(3):
        C[j, e + EV_POS + i] = _f32(C[j, e + EV_POS + i]) + _f32(C[j, h + TRAJ_SHIFT + i])


@njit(**_INLINE)
def _zero_derivatives(C: np.ndarray, j: int, e: int) -> None:
    """The end hold: velocity, acceleration, jerk and ω set to 0."""
    for i in range(3):
        C[j, e + EV_VEL + i] = 0.0
        C[j, e + EV_ACC + i] = 0.0
        C[j, e + EV_JERK + i] = 0.0
        C[j, e + EV_OMEGA + i] = 0.0


@njit(**_INLINE)
def _end_point(TP: np.ndarray, j: int, row: int, t: np.float32, C: np.ndarray,
               e: int) -> None:
    """The end hold's point: piece ``row`` as stored (unstretched) at ``t``, position and yaw
    (what ``poly4d_eval`` gives for them), with zero derivatives."""
    C[j, e + EV_POS] = _horner(TP, j, row, 0, 8, t)
    C[j, e + EV_POS + 1] = _horner(TP, j, row, _PP, 8, t)
    C[j, e + EV_POS + 2] = _horner(TP, j, row, 2 * _PP, 8, t)
    C[j, e + EV_YAW] = _horner(TP, j, row, 3 * _PP, 8, t)
    _zero_derivatives(C, j, e)


# ---------------------------------------------------------------- piecewise trajectories
@njit(**_OPTS)
def piecewise_duration(C: np.ndarray, j: int, h: int) -> float:
    """``piecewise_duration`` (prepared): the durations summed in order, then times
    ``timescale``."""
    return C[j, h + TRAJ_DURATION]


@njit(**_INLINE)
def piecewise_is_finished(C: np.ndarray, j: int, h: int, t: float) -> bool:
    """``piecewise_is_finished``: ``(t − t_begin) >= piecewise_duration`` (prepared)."""
    return (_f32(t) - _f32(C[j, h + TRAJ_T_BEGIN])) >= _f32(C[j, h + TRAJ_DURATION])


@njit(**_INLINE)
def piecewise_eval(TP: np.ndarray, C: np.ndarray, j: int, n_pieces: int, h: int, e: int,
                   t: float) -> None:
    """``piecewise_eval`` of flight ``j``'s trajectory (prepared forward) at ``t`` into
    ``C[j, e:]``: the first piece with ``t' <= duration·timescale``, its stretched
    polynomials evaluated at ``t'``, then ``traj_eval_transform`` (``shift_yaw``, then the
    shift). Past the end (or at a NaN time): the last piece as stored at its duration,
    transformed, zero derivatives. ``n_pieces`` >= 1."""
    tt = _f32(t) - _f32(C[j, h + TRAJ_T_BEGIN])
    for row in range(n_pieces):
        sdur = _f32(TP[j, row, PIECE_SDUR])
        if tt <= sdur:
            _poly4d_eval(TP, j, row, tt, C, e)
            _traj_eval_transform(C, j, h, e)
            return
        tt = tt - sdur
    last = n_pieces - 1
    _end_point(TP, j, last, _f32(TP[j, last, PIECE_DURATION]), C, e)
    _traj_eval_transform(C, j, h, e)
    _zero_derivatives(C, j, e)


@njit(**_INLINE)
def piecewise_eval_reversed(TP: np.ndarray, C: np.ndarray, j: int, n_pieces: int, h: int,
                            e: int, t: float) -> None:
    """``piecewise_eval_reversed`` of flight ``j``'s trajectory (prepared reversed) at ``t``
    into ``C[j, e:]``: pieces from the last; the piece's constant terms plus the shift (yaw
    plus 0), stretched, reflected, evaluated at ``t' − duration·timescale``; no
    ``shift_yaw``. Past the end: the first piece as stored at 0, plus the shift, zero
    derivatives. ``n_pieces`` >= 1."""
    tt = _f32(t) - _f32(C[j, h + TRAJ_T_BEGIN])
    for row in range(n_pieces - 1, -1, -1):
        sdur = _f32(TP[j, row, PIECE_SDUR])
        if tt <= sdur:
            tt = tt - sdur
            _poly4d_eval(TP, j, row, tt, C, e)
            return
        tt = tt - sdur
    _end_point(TP, j, 0, _ZERO, C, e)
    for i in range(3):
        C[j, e + EV_POS + i] = _f32(C[j, e + EV_POS + i]) + _f32(C[j, h + TRAJ_SHIFT + i])
