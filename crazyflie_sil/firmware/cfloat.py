"""C ``float`` arithmetic for the firmware emulation: IEEE float32 values and the C
constructs the firmware applies to them.

The firmware computes in float32 (SSE or the Cortex-M4 FPU: round to nearest, no fused
multiply-add), so every stage here holds its state and intermediate values as
:class:`numpy.float32` scalars: each ``+ − × ÷`` of two of them is the float32 operation
itself, rounded once, exactly as the C expression is evaluated operand pair by operand
pair. A Python ``float`` meeting a ``float32`` is converted to float32 first (NumPy's
weak-scalar rule), which is what C does with a ``float`` variable; but two Python floats
would meet in double precision, so values enter the firmware through :func:`f32` and
constants are the ``float32`` ones below (C's ``180.0f``).

What else the C does, reproduced here:

* ``sinf``/``cosf``/``tanf``: the double-precision result rounded once to float32
  (:func:`sinf`); glibc's and newlib's float versions differ from that in the last bit at
  a few arguments, so the emulation picks the well-defined one (the recorded vectors carry
  its reference, ``libm='f64round'``);
* ``constrain`` is ``fminf(max, fmaxf(min, v))`` (``num.c``), so a NaN becomes ``min``;
* float → integer conversions truncate toward 0 (:func:`to_int16_saturated`,
  :func:`to_int32`); integers taking part in float expressions are converted to float32
  first (:func:`f32` of an ``int``, exact below 2²⁴).

Overflow to inf and NaN are silent, as in C: NumPy's warnings for them are ignored in the
firmware modules (and only there).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

__all__ = ["F32", "INT16_MAX", "M_PI_F", "ZERO", "constrain", "cosf", "f32", "sinf", "tanf",
           "to_int16_saturated", "to_int32"]

F32 = np.float32
ZERO = F32(0.0)
_NEG_ZERO = F32(-0.0)  # −0.0 + x = x for every x, signed zeros included
M_PI_F = F32(math.pi)
"""``(float)M_PI``."""
INT16_MAX = 32767
_INT16_MAX_F = F32(32767.0)
_NEG_INT16_MAX_F = F32(-32767.0)
_INT32_MAX = 2147483647
_INT32_MIN = -2147483648
_INT32_MAX_F = F32(2147483648.0)   # float32(INT32_MAX) rounds up to 2³¹
_INT32_MIN_F = F32(-2147483648.0)

warnings.filterwarnings("ignore", category=RuntimeWarning,
                        module=r"crazyflie_sil\.firmware(\.|$)")


def f32(x: float) -> np.float32:
    """``(float)x``: a Python number rounded to the nearest float32 (faster than
    ``np.float32(x)``, which costs a type call)."""
    return _NEG_ZERO + x


def sinf(x: np.float32) -> np.float32:
    """``sinf`` as the double-precision sine of the float32 argument, rounded once."""
    return _NEG_ZERO + math.sin(x)


def cosf(x: np.float32) -> np.float32:
    """``cosf`` as the double-precision cosine of the float32 argument, rounded once."""
    return _NEG_ZERO + math.cos(x)


def tanf(x: np.float32) -> np.float32:
    """``tanf`` as the double-precision tangent of the float32 argument, rounded once."""
    return _NEG_ZERO + math.tan(x)


def constrain(value: np.float32, lo: np.float32, hi: np.float32) -> np.float32:
    """``constrain`` (``num.c``): ``fminf(hi, fmaxf(lo, value))``; NaN gives ``lo``."""
    if not value >= lo:  # below, or NaN (fmaxf returns the other operand)
        return lo
    if value > hi:
        return hi
    return value


def to_int16_saturated(value: np.float32) -> int:
    """``saturateSignedInt16``: clamp to ±32767 (symmetric, so it can be negated), then the
    ``(int16_t)`` cast, which truncates toward 0. NaN passes the clamp and converts to 0
    (the Cortex-M4's VCVT; x86's conversion gives 0x80000000, whose low 16 bits are 0)."""
    if value > _INT16_MAX_F:
        return INT16_MAX
    if value < _NEG_INT16_MAX_F:
        return -INT16_MAX
    if value != value:
        return 0
    return int(value)


def to_int32(value: np.float32) -> int:
    """A float32 assigned to an ``int32_t``: truncation toward 0; out of range saturates and
    NaN gives 0, as the Cortex-M4's VCVT does."""
    if value != value:
        return 0
    if value >= _INT32_MAX_F:
        return _INT32_MAX
    if value <= _INT32_MIN_F:
        return _INT32_MIN
    return int(value)
