"""Piecewise polynomial trajectories (``pptraj.c``, ``pptraj.h``), commander.md §4.

The high-level commander flies degree-7 polynomials in x, y, z and yaw. This module is the
firmware's polynomial library, float32 operation for operation (:mod:`.cfloat`):

* 1-d polynomials of ``PP_SIZE`` = 8 coefficients in **ascending** order (``p[0]`` is the
  constant term): :func:`polyval` (Horner's rule from the top coefficient, no fused
  multiply-add), :func:`polyder`, :func:`polystretchtime` (multiply ``p[i]`` by ``(1/s)^i``,
  the reciprocal computed once and powered by repeated multiplication), :func:`polyreflect`
  (``p(−t)``: the odd coefficients negated), :func:`polyscale`, :func:`polylinear`;
* :func:`poly7_nojerk` (static in the C): the one degree-7 polynomial matching position,
  velocity and acceleration at 0 and at T with zero jerk at both ends; T ≤ 0 gives the goal's
  own position/velocity/acceleration polynomial. Rest to rest it is
  ``x0 + Δ·(35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷)``;
* :class:`Poly4d` (``struct poly4d``): duration + x, y, z, yaw polynomials; its wire/memory
  layout is 33 floats, x[8] y[8] z[8] yaw[8] duration (:meth:`Poly4d.from_floats`);
* :func:`poly4d_eval`: position, velocity, acceleration and jerk of one piece, yaw and its
  rate, and the body rates by differential flatness (g = 9.81f): z_b = normalize(a + g ẑ),
  x_w = (cos ψ, sin ψ, 0), y_b = normalize(z_b × x_w), x_b = y_b × z_b,
  h = (jerk − (jerk·z_b) z_b) / ‖a + g ẑ‖, ω = (−h·y_b, h·x_b, z_b.z · ψ̇) (ω_z is Mellinger's
  expression: in curved flight it differs slightly from the z rate of that attitude);
* :class:`PiecewiseTraj` (``struct piecewise_traj``) and :func:`piecewise_eval` /
  :func:`piecewise_eval_reversed`: the piece containing ``t − t_begin`` (each piece lasting
  ``duration·timescale``), stretched by ``timescale``; forward, the result is rotated about z by
  ``shift_yaw`` (position, velocity, acceleration and yaw, **not** jerk or ω) and then shifted by
  ``shift`` (:func:`traj_eval_transform`, the newest firmware's ``relative_yaw``); reversed, the
  shift is added to the piece's constant terms before the stretch and reflection, and
  ``shift_yaw`` is not applied. Past the end both hold the end point (the last piece at its
  duration forward, the first piece at 0 reversed) with zero velocity, acceleration, jerk and ω;
* :func:`piecewise_plan_7th_order_no_jerk`: the planner's single-piece plan (timescale 1,
  shift 0).

The C keeps these as structs passed by pointer and changed in place; the Python keeps that
shape (lists of float32 coefficients changed in place, small slotted classes) so a compiled
kernel can mirror it. ``math3d.h``'s vector helpers are private functions here, each written
as its C expression: ``vdiv`` multiplies by the reciprocal, ``vdot`` sums left to right,
``mrotz`` is Rodrigues' formula with its 3×3 products. The scalar angle helpers
(:func:`normalize_radians`, :func:`shortest_signed_angle_radians`, :func:`radians`,
:func:`degrees`) are public: the planner and the commander use them too.

Followed: bitcraze/crazyflie-firmware ``src/modules/src/pptraj.c`` and
``src/modules/interface/pptraj.h`` as of the ``shift_yaw`` change (2025), cmath3d's
``math3d.h``. Not emulated: ``poly5``/``piecewise_plan_5th_order``, Bézier pieces,
``poly4d_max_accel_approx`` and the compressed trajectories (``pptraj_compressed.c``), none of
which the high-level commander's commands here reach.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from .cfloat import M_PI_F, ZERO, cosf, f32, sinf

__all__ = ["GRAV", "PP_DEGREE", "PP_SIZE", "POLY4D_FLOATS", "POLY4D_BYTES", "PiecewiseTraj",
           "Poly4d", "TrajPoint", "degrees", "is_traj_eval_valid", "normalize_radians",
           "piecewise_duration", "piecewise_eval", "piecewise_eval_reversed",
           "piecewise_is_finished", "piecewise_plan_7th_order_no_jerk", "poly4d_eval",
           "poly4d_shift", "poly4d_stretchtime", "poly7_nojerk", "polyder", "polyder4d",
           "polylinear", "polyreflect", "polyscale", "polystretchtime", "polyval", "radians",
           "shortest_signed_angle_radians", "traj_eval_invalid", "traj_eval_transform",
           "traj_eval_zero"]

PP_DEGREE = 7
PP_SIZE = PP_DEGREE + 1
POLY4D_FLOATS = 4 * PP_SIZE + 1
"""Floats in one ``struct poly4d``: x[8], y[8], z[8], yaw[8], duration."""
POLY4D_BYTES = 4 * POLY4D_FLOATS
"""``sizeof(struct poly4d)`` = 132."""

GRAV = f32(9.81)
"""``GRAV`` (``9.81f``), the gravity of the flatness map."""

Vec = tuple[np.float32, np.float32, np.float32]
Poly = list[np.float32]

_NAN = f32(math.nan)
_ONE = f32(1.0)
_TWO = f32(2.0)
_TWO_PI = _TWO * M_PI_F          # 2 * M_PI_F, exact
_DEG_PER_RAD = f32(180.0) / M_PI_F   # (180.0f / M_PI_F), folded in float by the compiler
_RAD_PER_DEG = M_PI_F / f32(180.0)   # (M_PI_F / 180.0f)
_VZERO: Vec = (ZERO, ZERO, ZERO)
# poly7_nojerk's integer literals, converted to float as the C does
_C5, _C6, _C7, _C8, _C10, _C13, _C14, _C15 = (f32(v) for v in (5, 6, 7, 8, 10, 13, 14, 15))
_C39, _C45, _C68, _C72, _C84, _C140 = (f32(v) for v in (39, 45, 68, 72, 84, 140))
_INDEX = tuple(f32(i) for i in range(PP_SIZE))   # polyder's `i * p[i]`, i as float


# ---------------------------------------------------------------- math3d.h scalars

def radians(deg: np.float32) -> np.float32:
    """``radians``: ``(M_PI_F / 180.0f) * degrees``."""
    return _RAD_PER_DEG * deg


def degrees(rad: np.float32) -> np.float32:
    """``degrees``: ``(180.0f / M_PI_F) * radians``."""
    return _DEG_PER_RAD * rad


def _fmodf(x: np.float32, y: np.float32) -> np.float32:
    """``fmodf``: exact (the remainder of two floats is representable), NaN for inf or y = 0."""
    return np.fmod(x, y)


def normalize_radians(rad: np.float32) -> np.float32:
    """``normalize_radians``: ``fmodf(r + copysignf(π, r), 2π) − copysignf(π, r)``, i.e. into
    [−π, π] (both ends reachable, as in the C)."""
    signed_pi = np.copysign(M_PI_F, rad)
    return _fmodf(rad + signed_pi, _TWO_PI) - signed_pi


def _fmodf_floored(x: np.float32, n: np.float32) -> np.float32:
    """``fmodf_floored``: ``x − floorf(x / n) · n``."""
    return x - np.floor(x / n) * n


def shortest_signed_angle_radians(start: np.float32, goal: np.float32) -> np.float32:
    """``shortest_signed_angle_radians``: ``fmodf_floored(goal − start + π, 2π) − π``, the
    signed turn from ``start`` to ``goal`` in [−π, π) (float32 rounding aside)."""
    diff = goal - start
    return _fmodf_floored(diff + M_PI_F, _TWO_PI) - M_PI_F


def _sqrtf(x: np.float32) -> np.float32:
    """``sqrtf``: correctly rounded, so the double square root rounded once is the same."""
    if x < ZERO:
        return _NAN
    return f32(math.sqrt(x))  # NaN stays NaN


# ---------------------------------------------------------------- math3d.h vectors

def _vadd(a: Vec, b: Vec) -> Vec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def _vsub(a: Vec, b: Vec) -> Vec:
    """``vsub`` is ``vadd(a, vneg(b))``; IEEE defines ``x − y`` as ``x + (−y)``, so equal."""
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def _vscl(s: np.float32, v: Vec) -> Vec:
    return (s * v[0], s * v[1], s * v[2])


def _vdiv(v: Vec, s: np.float32) -> Vec:
    """``vdiv``: ``vscl(1.0f / s, v)`` — a reciprocal and three products, not three quotients."""
    return _vscl(_ONE / s, v)


def _vdot(a: Vec, b: Vec) -> np.float32:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _vmag(v: Vec) -> np.float32:
    return _sqrtf(_vdot(v, v))


def _vnormalize(v: Vec) -> Vec:
    return _vdiv(v, _vmag(v))


def _vcross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _vorthunit(a: Vec, b_unit: Vec) -> Vec:
    """``vorthunit``: ``a − (a·b) b``, the part of ``a`` orthogonal to the unit vector ``b``."""
    return _vsub(a, _vscl(_vdot(a, b_unit), b_unit))


def _visnan(v: Vec) -> bool:
    return v[0] != v[0] or v[1] != v[1] or v[2] != v[2]


Mat33 = list[list[np.float32]]


def _crossmat_z() -> tuple[Mat33, Mat33]:
    """K = ``mcrossmat((0, 0, 1))`` and K·K, each product summed element by element as the C's
    ``mmul`` does (so the signed zeros of ``-v.x`` etc. come out as the firmware's). They do
    not depend on the angle: computed once, the same floats as on every call in the C."""
    ax, ay, az = ZERO, ZERO, _ONE
    k = [[ZERO, -az, ay], [az, ZERO, -ax], [-ay, ax, ZERO]]
    kk = [[ZERO] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(3):
            accum = ZERO
            for m in range(3):
                accum = accum + k[i][m] * k[m][j]
            kk[i][j] = accum
    return k, kk


_K_Z, _KK_Z = _crossmat_z()


def _mrotz(angle: np.float32) -> Mat33:
    """``mrotz`` = ``maxisangle((0, 0, 1), angle)``: Rodrigues' I + sin·K + (1 − cos)·K·K with
    K = ``mcrossmat`` of the axis (:func:`_crossmat_z`), element by element as in the C."""
    k, kk = _K_Z, _KK_Z
    s = sinf(angle)
    c = _ONE - cosf(angle)
    out = [[ZERO] * 3 for _ in range(3)]
    for i in range(3):
        for j in range(3):
            eye = _ONE if i == j else ZERO
            out[i][j] = (eye + s * k[i][j]) + c * kk[i][j]
    return out


def _mvmul(a: Mat33, v: Vec) -> Vec:
    return (a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
            a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
            a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2])


def _vec(v: Sequence[float], name: str) -> Vec:
    if len(v) != 3:
        raise ValueError(f"{name}: expected 3 values, got {len(v)}")
    return (f32(v[0]), f32(v[1]), f32(v[2]))


# ---------------------------------------------------------------- 1-d polynomials

def polylinear(p: Poly, duration: np.float32, x0: np.float32, x1: np.float32) -> None:
    """``polylinear``: p(0) = x0, p(duration) = x1, in place."""
    p[0] = x0
    p[1] = (x1 - x0) / duration
    for i in range(2, PP_SIZE):
        p[i] = ZERO


def polyscale(p: Poly, s: np.float32) -> None:
    """``polyscale``: every coefficient times ``s``, in place."""
    for i in range(PP_SIZE):
        p[i] = p[i] * s


def polystretchtime(p: Poly, s: np.float32) -> None:
    """``polystretchtime``: the polynomial made to last ``s`` times longer, in place:
    ``p[i] *= (1/s)^i`` with the power built by repeated multiplication of ``1.0f / s``."""
    recip = _ONE / s
    scale = recip
    for i in range(1, PP_SIZE):
        p[i] = p[i] * scale
        scale = scale * recip


def polyreflect(p: Poly) -> None:
    """``polyreflect``: ``p_after(−t) == p_before(t)`` (odd coefficients negated), in place."""
    for i in range(1, PP_SIZE, 2):
        p[i] = -p[i]


def polyval(p: Sequence[np.float32], t: np.float32) -> np.float32:
    """``polyval``: Horner's rule from ``p[7]`` down, ``x = x·t + p[i]`` rounded per operation."""
    x = ZERO
    for i in range(PP_DEGREE, -1, -1):
        x = x * t + p[i]
    return x


def polyder(p: Poly) -> None:
    """``polyder``: the derivative in place (``p[i−1] = i·p[i]``, ``p[7] = 0``)."""
    for i in range(1, PP_SIZE):
        p[i - 1] = _INDEX[i] * p[i]
    p[PP_DEGREE] = ZERO


def poly7_nojerk(poly: Poly, T: np.float32, x0: np.float32, dx0: np.float32,
                 ddx0: np.float32, xf: np.float32, dxf: np.float32, ddxf: np.float32) -> None:
    """``poly7_nojerk`` (static in ``pptraj.c``): the degree-7 polynomial with the given
    position, velocity and acceleration at 0 and ``T`` and zero jerk at both ends, in place.

    ``T <= 0`` gives ``xf + dxf·t + ddxf/2·t²`` (the goal's own state). Each coefficient is the
    C's expression in its order of evaluation: left-to-right sums of products such as
    ``8*T*dx0`` = ``(8·T)·dx0``, integer literals as float, then the negation and the division
    by ``2·T⁴`` (or ``T⁵``, ``2·T⁶``, ``T⁷``).
    """
    if T <= ZERO:
        poly[0] = xf
        poly[1] = dxf
        poly[2] = ddxf / _TWO
        for i in range(3, PP_SIZE):
            poly[i] = ZERO
        return
    T2 = T * T
    T3 = T2 * T
    T4 = T3 * T
    T5 = T4 * T
    T6 = T5 * T
    T7 = T6 * T
    poly[0] = x0
    poly[1] = dx0
    poly[2] = ddx0 / _TWO
    poly[3] = ZERO
    s4 = (_C14 * x0 - _C14 * xf + _C8 * T * dx0 + _C6 * T * dxf + _TWO * T2 * ddx0
          - T2 * ddxf)
    poly[4] = -(_C5 * s4) / (_TWO * T4)
    s5 = (_C84 * x0 - _C84 * xf + _C45 * T * dx0 + _C39 * T * dxf + _C10 * T2 * ddx0
          - _C7 * T2 * ddxf)
    poly[5] = s5 / T5
    s6 = (_C140 * x0 - _C140 * xf + _C72 * T * dx0 + _C68 * T * dxf + _C15 * T2 * ddx0
          - _C13 * T2 * ddxf)
    poly[6] = -s6 / (_TWO * T6)
    s7 = _C10 * x0 - _C10 * xf + _C5 * T * dx0 + _C5 * T * dxf + T2 * ddx0 - T2 * ddxf
    poly[7] = (_TWO * s7) / T7
    # (PP_SIZE is 8: the C's loop zeroing coefficients 8.. does nothing)


# ---------------------------------------------------------------- 4-d pieces

class Poly4d:
    """``struct poly4d``: one piece, ``p[0..3]`` = x, y, z, yaw coefficients (8 each,
    ascending, float32) and its ``duration`` (s). Yaw is in radians."""

    __slots__ = ("p", "duration")

    def __init__(self, duration: float, x: Sequence[float] | None = None,
                 y: Sequence[float] | None = None, z: Sequence[float] | None = None,
                 yaw: Sequence[float] | None = None) -> None:
        self.duration = f32(duration)
        self.p: list[Poly] = [self._poly(c, n) for c, n in ((x, "x"), (y, "y"), (z, "z"),
                                                             (yaw, "yaw"))]

    @staticmethod
    def _poly(c: Sequence[float] | None, name: str) -> Poly:
        if c is None:
            return [ZERO] * PP_SIZE
        if len(c) != PP_SIZE:
            raise ValueError(f"{name}: expected {PP_SIZE} coefficients, got {len(c)}")
        return [f32(v) for v in c]

    @classmethod
    def from_floats(cls, values: Sequence[float]) -> Poly4d:
        """A piece from its 33 floats as laid out in memory (what cflib uploads):
        x[8], y[8], z[8], yaw[8], duration."""
        if len(values) != POLY4D_FLOATS:
            raise ValueError(f"piece: expected {POLY4D_FLOATS} floats "
                             f"(x[8] y[8] z[8] yaw[8] duration), got {len(values)}")
        v = list(values)
        return cls(v[32], v[0:8], v[8:16], v[16:24], v[24:32])

    def to_floats(self) -> list[float]:
        """The 33 floats of the memory layout (inverse of :meth:`from_floats`)."""
        out = [float(c) for poly in self.p for c in poly]
        out.append(float(self.duration))
        return out

    def copy(self) -> Poly4d:
        """``poly4d_tmp = *piece``: a value copy."""
        q = Poly4d.__new__(Poly4d)
        q.duration = self.duration
        q.p = [list(poly) for poly in self.p]
        return q

    def __repr__(self) -> str:
        return f"Poly4d(duration={float(self.duration)})"


def poly4d_shift(p: Poly4d, x: np.float32, y: np.float32, z: np.float32,
                 yaw: np.float32) -> None:
    """``poly4d_shift``: add the offsets to the constant terms, in place."""
    p.p[0][0] = p.p[0][0] + x
    p.p[1][0] = p.p[1][0] + y
    p.p[2][0] = p.p[2][0] + z
    p.p[3][0] = p.p[3][0] + yaw


def poly4d_stretchtime(p: Poly4d, s: np.float32) -> None:
    """``poly4d_stretchtime``: every axis stretched by ``s`` and the duration times ``s``."""
    for i in range(4):
        polystretchtime(p.p[i], s)
    p.duration = p.duration * s


def polyder4d(p: Poly4d) -> None:
    """``polyder4d``: every axis differentiated in place."""
    for i in range(4):
        polyder(p.p[i])


class TrajPoint:
    """``struct traj_eval``: one evaluation of a trajectory — position (m), velocity (m/s),
    acceleration (m/s²), jerk (m/s³), yaw (rad) and the body rates ω (rad/s), float32.

    Mutable like the C struct (the evaluation functions adjust it in place)."""

    __slots__ = ("pos", "vel", "acc", "jerk", "omega", "yaw")

    def __init__(self, pos: Vec = _VZERO, vel: Vec = _VZERO, acc: Vec = _VZERO,
                 jerk: Vec = _VZERO, omega: Vec = _VZERO, yaw: np.float32 = ZERO) -> None:
        self.pos = pos
        self.vel = vel
        self.acc = acc
        self.jerk = jerk
        self.omega = omega
        self.yaw = yaw

    def copy(self) -> TrajPoint:
        return TrajPoint(self.pos, self.vel, self.acc, self.jerk, self.omega, self.yaw)

    def __repr__(self) -> str:
        def fmt(v: Vec) -> str:
            return "(" + ", ".join(f"{float(c):.6g}" for c in v) + ")"
        return (f"TrajPoint(pos={fmt(self.pos)}, vel={fmt(self.vel)}, acc={fmt(self.acc)}, "
                f"jerk={fmt(self.jerk)}, yaw={float(self.yaw):.6g}, omega={fmt(self.omega)})")


def traj_eval_zero() -> TrajPoint:
    """``traj_eval_zero``: every member 0."""
    return TrajPoint()


def traj_eval_invalid() -> TrajPoint:
    """``traj_eval_invalid``: position NaN marks the result invalid. The C leaves the other
    members uninitialised; here they are NaN too."""
    nan3 = (_NAN, _NAN, _NAN)
    return TrajPoint(nan3, nan3, nan3, nan3, nan3, _NAN)


def is_traj_eval_valid(ev: TrajPoint) -> bool:
    """``is_traj_eval_valid``: no NaN in the position."""
    return not _visnan(ev.pos)


def _polyval_xyz(p: Poly4d, t: np.float32) -> Vec:
    return (polyval(p.p[0], t), polyval(p.p[1], t), polyval(p.p[2], t))


def poly4d_eval(p: Poly4d, t: np.float32) -> TrajPoint:
    """``poly4d_eval``: one piece at its local time ``t``, with the body rates by
    differential flatness (module docstring). Derivatives are taken on a copy of the piece,
    once per order, as the C does on its static ``poly4d_tmp``."""
    pos = _polyval_xyz(p, t)
    yaw = polyval(p.p[3], t)
    deriv = p.copy()
    polyder4d(deriv)
    vel = _polyval_xyz(deriv, t)
    dyaw = polyval(deriv.p[3], t)
    polyder4d(deriv)
    acc = _polyval_xyz(deriv, t)
    polyder4d(deriv)
    jerk = _polyval_xyz(deriv, t)

    thrust = _vadd(acc, (ZERO, ZERO, GRAV))
    z_body = _vnormalize(thrust)
    x_world = (cosf(yaw), sinf(yaw), ZERO)
    y_body = _vnormalize(_vcross(z_body, x_world))
    x_body = _vcross(y_body, z_body)
    jerk_orth_zbody = _vorthunit(jerk, z_body)
    h_w = _vscl(_ONE / _vmag(thrust), jerk_orth_zbody)
    omega = (-_vdot(h_w, y_body), _vdot(h_w, x_body), z_body[2] * dyaw)
    return TrajPoint(pos, vel, acc, jerk, omega, yaw)


def traj_eval_transform(ev: TrajPoint, shift: Vec, rotation: np.float32) -> None:
    """``traj_eval_transform``: rotate position, velocity and acceleration about z by
    ``normalize_radians(rotation)``, add that angle to the yaw, then add ``shift`` to the
    position, in place. Jerk and ω are left as they are (as in the firmware)."""
    rotator = _mrotz(normalize_radians(rotation))
    ev.pos = _mvmul(rotator, ev.pos)
    ev.vel = _mvmul(rotator, ev.vel)
    ev.acc = _mvmul(rotator, ev.acc)
    ev.yaw = ev.yaw + normalize_radians(rotation)
    ev.pos = _vadd(ev.pos, shift)


# ---------------------------------------------------------------- piecewise trajectories

class PiecewiseTraj:
    """``struct piecewise_traj``: ``pieces`` flown one after the other from ``t_begin`` (s),
    time stretched by ``timescale`` (> 1 slower), rotated about z by ``shift_yaw`` (rad, forward
    evaluation only) and translated by ``shift`` (m). ``n_pieces`` is the C's ``unsigned char``
    count (at most 255); the list may hold more pieces than that but only the first
    ``n_pieces`` are flown."""

    __slots__ = ("t_begin", "timescale", "shift", "shift_yaw", "n_pieces", "pieces")

    def __init__(self, pieces: Sequence[Poly4d], t_begin: float = 0.0,
                 timescale: float = 1.0, shift: Sequence[float] = (0.0, 0.0, 0.0),
                 shift_yaw: float = 0.0, n_pieces: int | None = None) -> None:
        self.pieces = list(pieces)
        n = len(self.pieces) if n_pieces is None else int(n_pieces)
        if not 1 <= n <= min(255, len(self.pieces)):
            raise ValueError(f"n_pieces: must be in [1, {min(255, len(self.pieces))}] "
                             f"(the pieces given, at most 255), got {n}")
        self.n_pieces = n
        self.t_begin = f32(t_begin)
        self.timescale = f32(timescale)
        self.shift: Vec = _vec(shift, "shift")
        self.shift_yaw = f32(shift_yaw)


def piecewise_duration(traj: PiecewiseTraj) -> np.float32:
    """``piecewise_duration``: the pieces' durations summed, then times ``timescale``."""
    total = ZERO
    for i in range(traj.n_pieces):
        total = total + traj.pieces[i].duration
    return total * traj.timescale


def piecewise_is_finished(traj: PiecewiseTraj, t: np.float32) -> bool:
    """``piecewise_is_finished``: ``(t − t_begin) >= piecewise_duration``."""
    return bool((t - traj.t_begin) >= piecewise_duration(traj))


def _hold(ev: TrajPoint) -> TrajPoint:
    """The end of a trajectory: its point with zero velocity, acceleration, jerk and ω."""
    ev.vel = _VZERO
    ev.acc = _VZERO
    ev.jerk = _VZERO
    ev.omega = _VZERO
    return ev


def piecewise_eval(traj: PiecewiseTraj, t: np.float32) -> TrajPoint:
    """``piecewise_eval``: the trajectory at absolute time ``t`` (s, float32).

    The first piece with ``t' <= duration·timescale`` (``t'`` the time into it) is copied,
    stretched by ``timescale`` and evaluated at ``t'``; the result goes through
    :func:`traj_eval_transform` (``shift_yaw``, then ``shift``). A time before ``t_begin``
    evaluates the first piece at a negative time, as the C does. Past the end: the last piece
    (unstretched) at its duration, transformed, with zero derivatives (the end hold)."""
    t = t - traj.t_begin
    for cursor in range(traj.n_pieces):
        piece = traj.pieces[cursor]
        if t <= piece.duration * traj.timescale:
            if traj.timescale == _ONE:  # stretching by exactly 1 changes no float: skipped
                ev = poly4d_eval(piece, t)  # (it does not write to the piece)
            else:
                tmp = piece.copy()
                poly4d_stretchtime(tmp, traj.timescale)
                ev = poly4d_eval(tmp, t)
            traj_eval_transform(ev, traj.shift, traj.shift_yaw)
            return ev
        t = t - piece.duration * traj.timescale
    end_piece = traj.pieces[traj.n_pieces - 1]
    ev = poly4d_eval(end_piece, end_piece.duration)
    traj_eval_transform(ev, traj.shift, traj.shift_yaw)
    return _hold(ev)


def piecewise_eval_reversed(traj: PiecewiseTraj, t: np.float32) -> TrajPoint:
    """``piecewise_eval_reversed``: the trajectory flown backwards from its end.

    Pieces are taken from the last; the piece is copied, ``shift`` added to its x/y/z constant
    terms, stretched, reflected (``p(−t)``) and evaluated at ``t' − duration·timescale``, i.e.
    from its end back to its start, velocities negated by the reflection. ``shift_yaw`` is not
    applied (the firmware does not). Past the end: the first piece at 0, plus ``shift``, with
    zero derivatives."""
    t = t - traj.t_begin
    for cursor in range(traj.n_pieces - 1, -1, -1):
        piece = traj.pieces[cursor]
        if t <= piece.duration * traj.timescale:
            tmp = piece.copy()
            poly4d_shift(tmp, traj.shift[0], traj.shift[1], traj.shift[2], ZERO)
            poly4d_stretchtime(tmp, traj.timescale)
            for i in range(4):
                polyreflect(tmp.p[i])
            t = t - piece.duration * traj.timescale
            return poly4d_eval(tmp, t)
        t = t - piece.duration * traj.timescale
    end_piece = traj.pieces[0]
    ev = poly4d_eval(end_piece, ZERO)
    ev.pos = _vadd(ev.pos, traj.shift)
    return _hold(ev)


def piecewise_plan_7th_order_no_jerk(pp: PiecewiseTraj, duration: np.float32,
                                     p0: Vec, y0: np.float32, v0: Vec, dy0: np.float32,
                                     a0: Vec, p1: Vec, y1: np.float32, v1: Vec,
                                     dy1: np.float32, a1: Vec) -> None:
    """``piecewise_plan_7th_order_no_jerk``: ``pp`` becomes one :func:`poly7_nojerk` piece of
    ``duration`` from (p0, v0, a0, yaw y0, yaw rate dy0) to (p1, v1, a1, y1, dy1); yaw has zero
    acceleration at both ends. Sets timescale 1 and shift 0; ``t_begin`` and ``shift_yaw`` are
    left as they were (the C does not touch them)."""
    p = pp.pieces[0]
    p.duration = duration
    pp.timescale = _ONE
    pp.shift = _VZERO
    pp.n_pieces = 1
    poly7_nojerk(p.p[0], duration, p0[0], v0[0], a0[0], p1[0], v1[0], a1[0])
    poly7_nojerk(p.p[1], duration, p0[1], v0[1], a0[1], p1[1], v1[1], a1[1])
    poly7_nojerk(p.p[2], duration, p0[2], v0[2], a0[2], p1[2], v1[2], a1[2])
    poly7_nojerk(p.p[3], duration, y0, dy0, ZERO, y1, dy1, ZERO)
