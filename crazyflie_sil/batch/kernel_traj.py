"""The compiled kernel's trajectory evaluation: :mod:`crazyflie_sil.firmware.pptraj`'s per-tick
functions (``piecewise_eval``, ``piecewise_eval_reversed``, ``piecewise_duration``,
``piecewise_is_finished``, ``traj_eval_invalid`` and the scalar angle helpers) as numba code.

Why: the kernel (:mod:`.kernel`) flies the high-level commander's trajectories itself, once
per 10 ms on every flight, and must give the reference's bits (``==``, NaN where it gives
NaN, the same signed zeros). So each function is the reference's written out again in float32,
operation by operation in the same order and association (no ``fastmath``, every constant a
float32 one, ``sinf``/``cosf`` the double functions of the float32 argument rounded once,
``sqrtf`` the double square root rounded once). Nothing is skipped that can change a bit:
``+ 0`` terms, ``0·t`` in Horner's first step and the zero entries of the rotation are all
computed. What is skipped changes none: the yaw polynomial's second and third derivatives
(unused) and, in the end hold, everything but position and yaw (overwritten with zeros).

Rows (:mod:`.kernel_layout`): a trajectory is ``TP[0:n_pieces, 0:PIECE_FLOATS]``, one piece a
row in the firmware's memory order x[8] y[8] z[8] yaw[8] duration; an evaluation is a row
``EV[0:N_EV]``. Both hold float32 values in float64; arguments that are float32 in the C are
float64 holding float32 values, converted with ``np.float32`` on entry. The hot functions
allocate nothing: coefficients travel as tuples of scalars, results go into ``EV``.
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
)
from crazyflie_sil.firmware import pptraj as _ref

__all__ = ["degrees", "normalize_radians", "piecewise_duration", "piecewise_eval",
           "piecewise_eval_reversed", "piecewise_is_finished", "radians",
           "shortest_signed_angle_radians", "traj_eval_invalid"]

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


# ---------------------------------------------------------------- 1-d polynomials (tuples)
@njit(**_OPTS)
def _polyval(p: tuple, t: np.float32) -> np.float32:
    """``polyval``: Horner's rule from ``p[7]`` down, starting from ``0·t + p[7]``."""
    x = _ZERO * t + p[7]
    x = x * t + p[6]
    x = x * t + p[5]
    x = x * t + p[4]
    x = x * t + p[3]
    x = x * t + p[2]
    x = x * t + p[1]
    return x * t + p[0]


@njit(**_OPTS)
def _polyder(p: tuple) -> tuple:
    """``polyder``: ``p[i−1] = i·p[i]``, ``p[7] = 0``."""
    return (_I1 * p[1], _I2 * p[2], _I3 * p[3], _I4 * p[4], _I5 * p[5], _I6 * p[6],
            _I7 * p[7], _ZERO)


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
def _piece_poly(TP: np.ndarray, row: int, axis: int, add_shift: bool, shift: np.float32,
                stretch: bool, sc: tuple, reflect: bool) -> tuple:
    """One axis of piece ``row`` as the reference's copy becomes: ``poly4d_shift`` (the
    constant term plus ``shift``), then ``polystretchtime`` by the factors ``sc``, then
    ``polyreflect`` (the odd coefficients negated), each only if asked."""
    b = axis * _PP
    c0 = _f32(TP[row, b])
    c1 = _f32(TP[row, b + 1])
    c2 = _f32(TP[row, b + 2])
    c3 = _f32(TP[row, b + 3])
    c4 = _f32(TP[row, b + 4])
    c5 = _f32(TP[row, b + 5])
    c6 = _f32(TP[row, b + 6])
    c7 = _f32(TP[row, b + 7])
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


# ---------------------------------------------------------------- struct traj_eval
@njit(**_OPTS)
def traj_eval_invalid(EV: np.ndarray) -> None:
    """``traj_eval_invalid``: every member NaN (the C sets the position; here all, as the
    reference)."""
    for i in range(N_EV):
        EV[i] = np.nan


@njit(**_OPTS)
def _poly4d_eval(px: tuple, py: tuple, pz: tuple, pw: tuple, t: np.float32,
                 EV: np.ndarray) -> None:
    """``poly4d_eval``: position, velocity, acceleration, jerk, yaw and the body rates of
    differential flatness, each vector helper written out as ``math3d.h`` has it."""
    pos0 = _polyval(px, t)
    pos1 = _polyval(py, t)
    pos2 = _polyval(pz, t)
    yaw = _polyval(pw, t)
    px = _polyder(px)
    py = _polyder(py)
    pz = _polyder(pz)
    pw = _polyder(pw)
    vel0 = _polyval(px, t)
    vel1 = _polyval(py, t)
    vel2 = _polyval(pz, t)
    dyaw = _polyval(pw, t)
    px = _polyder(px)
    py = _polyder(py)
    pz = _polyder(pz)
    acc0 = _polyval(px, t)
    acc1 = _polyval(py, t)
    acc2 = _polyval(pz, t)
    px = _polyder(px)
    py = _polyder(py)
    pz = _polyder(pz)
    jerk0 = _polyval(px, t)
    jerk1 = _polyval(py, t)
    jerk2 = _polyval(pz, t)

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

    EV[EV_POS] = pos0
    EV[EV_POS + 1] = pos1
    EV[EV_POS + 2] = pos2
    EV[EV_VEL] = vel0
    EV[EV_VEL + 1] = vel1
    EV[EV_VEL + 2] = vel2
    EV[EV_ACC] = acc0
    EV[EV_ACC + 1] = acc1
    EV[EV_ACC + 2] = acc2
    EV[EV_JERK] = jerk0
    EV[EV_JERK + 1] = jerk1
    EV[EV_JERK + 2] = jerk2
    EV[EV_OMEGA] = -(h0 * yb0 + h1 * yb1 + h2 * yb2)
    EV[EV_OMEGA + 1] = h0 * xb0 + h1 * xb1 + h2 * xb2
    EV[EV_OMEGA + 2] = zb2 * dyaw
    EV[EV_YAW] = yaw


@njit(**_OPTS)
def _rotz3(EV: np.ndarray, k: int, r00: np.float32, r01: np.float32, r02: np.float32,
           r10: np.float32, r11: np.float32, r12: np.float32, r20: np.float32,
           r21: np.float32, r22: np.float32) -> None:
    """``mvmul(rotator, v)`` on ``EV[k:k+3]``, in place."""
    v0 = _f32(EV[k])
    v1 = _f32(EV[k + 1])
    v2 = _f32(EV[k + 2])
    EV[k] = r00 * v0 + r01 * v1 + r02 * v2
    EV[k + 1] = r10 * v0 + r11 * v1 + r12 * v2
    EV[k + 2] = r20 * v0 + r21 * v1 + r22 * v2


@njit(**_OPTS)
def _traj_eval_transform(EV: np.ndarray, sx: np.float32, sy: np.float32, sz: np.float32,
                         rotation: np.float32) -> None:
    """``traj_eval_transform``: position, velocity and acceleration rotated about z by
    ``normalize_radians(rotation)`` (``mrotz``: ``(I + s·K) + (1 − cos)·K·K`` element by
    element), that angle added to the yaw, then ``shift`` added to the position."""
    angle = normalize_radians(rotation)
    s = _sinf(angle)
    c = _ONE - _cosf(angle)
    r00 = (_ONE + s * _K00) + c * _Q00
    r01 = (_ZERO + s * _K01) + c * _Q01
    r02 = (_ZERO + s * _K02) + c * _Q02
    r10 = (_ZERO + s * _K10) + c * _Q10
    r11 = (_ONE + s * _K11) + c * _Q11
    r12 = (_ZERO + s * _K12) + c * _Q12
    r20 = (_ZERO + s * _K20) + c * _Q20
    r21 = (_ZERO + s * _K21) + c * _Q21
    r22 = (_ONE + s * _K22) + c * _Q22
    _rotz3(EV, EV_POS, r00, r01, r02, r10, r11, r12, r20, r21, r22)
    _rotz3(EV, EV_VEL, r00, r01, r02, r10, r11, r12, r20, r21, r22)
    _rotz3(EV, EV_ACC, r00, r01, r02, r10, r11, r12, r20, r21, r22)
    EV[EV_YAW] = _f32(EV[EV_YAW]) + angle
    EV[EV_POS] = _f32(EV[EV_POS]) + sx
    EV[EV_POS + 1] = _f32(EV[EV_POS + 1]) + sy
    EV[EV_POS + 2] = _f32(EV[EV_POS + 2]) + sz


@njit(**_OPTS)
def _zero_derivatives(EV: np.ndarray) -> None:
    """The end hold: velocity, acceleration, jerk and ω set to 0."""
    for i in range(3):
        EV[EV_VEL + i] = 0.0
        EV[EV_ACC + i] = 0.0
        EV[EV_JERK + i] = 0.0
        EV[EV_OMEGA + i] = 0.0


@njit(**_OPTS)
def _end_point(TP: np.ndarray, row: int, t: np.float32, EV: np.ndarray) -> None:
    """The end hold's point: piece ``row`` (as stored) at ``t``, position and yaw (what
    ``poly4d_eval`` gives for them), with zero derivatives."""
    sc = (_ONE, _ONE, _ONE, _ONE, _ONE, _ONE, _ONE, _ONE)
    EV[EV_POS] = _polyval(_piece_poly(TP, row, 0, False, _ZERO, False, sc, False), t)
    EV[EV_POS + 1] = _polyval(_piece_poly(TP, row, 1, False, _ZERO, False, sc, False), t)
    EV[EV_POS + 2] = _polyval(_piece_poly(TP, row, 2, False, _ZERO, False, sc, False), t)
    EV[EV_YAW] = _polyval(_piece_poly(TP, row, 3, False, _ZERO, False, sc, False), t)
    _zero_derivatives(EV)


# ---------------------------------------------------------------- piecewise trajectories
@njit(**_OPTS)
def _duration32(TP: np.ndarray, n_pieces: int, timescale: np.float32) -> np.float32:
    total = _ZERO
    for i in range(n_pieces):
        total = total + _f32(TP[i, PIECE_DURATION])
    return total * timescale


@njit(**_OPTS)
def piecewise_duration(TP: np.ndarray, n_pieces: int, timescale: float) -> float:
    """``piecewise_duration``: the durations summed in order, then times ``timescale``."""
    return np.float64(_duration32(TP, n_pieces, _f32(timescale)))


@njit(**_OPTS)
def piecewise_is_finished(TP: np.ndarray, n_pieces: int, t_begin: float, timescale: float,
                          t: float) -> bool:
    """``piecewise_is_finished``: ``(t − t_begin) >= piecewise_duration``."""
    return (_f32(t) - _f32(t_begin)) >= _duration32(TP, n_pieces, _f32(timescale))


@njit(**_OPTS)
def piecewise_eval(TP: np.ndarray, n_pieces: int, t_begin: float, timescale: float,
                   shift_x: float, shift_y: float, shift_z: float, shift_yaw: float,
                   t: float, EV: np.ndarray) -> None:
    """``piecewise_eval`` into ``EV``: the first piece with ``t' <= duration·timescale``
    stretched by ``timescale`` (by 1: the same bits, skipped) and evaluated at ``t'``, then
    ``traj_eval_transform`` (``shift_yaw``, then the shift). Past the end (or at a NaN
    time): the last piece as stored at its duration, transformed, zero derivatives.
    ``n_pieces`` >= 1."""
    ts = _f32(timescale)
    sx = _f32(shift_x)
    sy = _f32(shift_y)
    sz = _f32(shift_z)
    syaw = _f32(shift_yaw)
    tt = _f32(t) - _f32(t_begin)
    for row in range(n_pieces):
        dur = _f32(TP[row, PIECE_DURATION])
        if tt <= dur * ts:
            stretch = ts != _ONE
            sc = _stretch_scales(ts)
            _poly4d_eval(_piece_poly(TP, row, 0, False, _ZERO, stretch, sc, False),
                         _piece_poly(TP, row, 1, False, _ZERO, stretch, sc, False),
                         _piece_poly(TP, row, 2, False, _ZERO, stretch, sc, False),
                         _piece_poly(TP, row, 3, False, _ZERO, stretch, sc, False), tt, EV)
            _traj_eval_transform(EV, sx, sy, sz, syaw)
            return
        tt = tt - dur * ts
    last = n_pieces - 1
    _end_point(TP, last, _f32(TP[last, PIECE_DURATION]), EV)
    _traj_eval_transform(EV, sx, sy, sz, syaw)
    _zero_derivatives(EV)


@njit(**_OPTS)
def piecewise_eval_reversed(TP: np.ndarray, n_pieces: int, t_begin: float,
                            timescale: float, shift_x: float, shift_y: float,
                            shift_z: float, t: float, EV: np.ndarray) -> None:
    """``piecewise_eval_reversed`` into ``EV``: pieces from the last; the piece's constant
    terms plus the shift (yaw plus 0), stretched, reflected, evaluated at
    ``t' − duration·timescale``; no ``shift_yaw``. Past the end: the first piece as stored at
    0, plus the shift, zero derivatives. ``n_pieces`` >= 1."""
    ts = _f32(timescale)
    sx = _f32(shift_x)
    sy = _f32(shift_y)
    sz = _f32(shift_z)
    tt = _f32(t) - _f32(t_begin)
    for row in range(n_pieces - 1, -1, -1):
        dur = _f32(TP[row, PIECE_DURATION])
        if tt <= dur * ts:
            sc = _stretch_scales(ts)
            tt = tt - dur * ts
            _poly4d_eval(_piece_poly(TP, row, 0, True, sx, True, sc, True),
                         _piece_poly(TP, row, 1, True, sy, True, sc, True),
                         _piece_poly(TP, row, 2, True, sz, True, sc, True),
                         _piece_poly(TP, row, 3, True, _ZERO, True, sc, True), tt, EV)
            return
        tt = tt - dur * ts
    _end_point(TP, 0, _ZERO, EV)
    EV[EV_POS] = _f32(EV[EV_POS]) + sx
    EV[EV_POS + 1] = _f32(EV[EV_POS + 1]) + sy
    EV[EV_POS + 2] = _f32(EV[EV_POS + 2]) + sz
