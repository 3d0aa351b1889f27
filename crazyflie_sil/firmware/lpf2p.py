"""The firmware's 2nd-order low-pass filter (``filter.c``: lpf2pInit / lpf2pApply / lpf2pReset).

firmware.md §3: a Butterworth biquad from the bilinear transform, in direct form II, identical
in every firmware version examined and identical to the lab report's Eqs. 15–19. It is used
twice in the emulation:

* on the derivative of the position and velocity PIDs (20 Hz at 100 Hz, firmware.md §2, §4);
* on the raw gyro in the sensor driver (80 Hz at 1 kHz, firmware.md §1), which the
  :class:`~crazyflie_sil.firmware.controller.FirmwareController` applies before the rate loop.

Behaviour kept from the firmware (firmware.md §3, "Differences from, and additions to"):

1. The delay line starts at 0, so there is a start-up transient. :meth:`Lpf2p.reset`
   (``lpf2pReset``) pre-loads it with x/(b0+b1+b2) but the PID never calls it.
2. A non-finite intermediate s_k is replaced by the input sample, so one NaN/inf sample does
   not poison the delay line for ever.
3. A cutoff ≤ 0 makes ``lpf2pInit`` return **without touching the coefficients or the delay
   line**. We do the same: a filter constructed with cutoff ≤ 0 keeps the all-zero coefficients
   of the firmware's zero-initialised (static) struct, so :meth:`Lpf2p.apply` returns 0.0 for
   every input (it is *not* a pass-through); re-initialising an existing filter with cutoff ≤ 0
   keeps its previous coefficients and state. :attr:`Lpf2p.initialised` tells which case holds.
   Callers that want "no filter" (the ``gyro_lpf_hz=0`` option) simply do not call ``apply``.

The arithmetic is the firmware's float32 (:mod:`.cfloat`): coefficients, delay line and
output are float32, each expression evaluated in the C's order.
"""

from __future__ import annotations

import numpy as np

from .cfloat import M_PI_F, ZERO, cosf, f32, tanf

__all__ = ["Lpf2p", "lpf2p_coefficients"]

_ONE = f32(1.0)
_TWO = f32(2.0)
_FOUR = f32(4.0)


def lpf2p_coefficients(sample_freq: float, cutoff_freq: float
                       ) -> tuple[np.float32, np.float32, np.float32, np.float32, np.float32]:
    """Return (b0, b1, b2, a1, a2) for ``lpf2pInit(sample_freq, cutoff_freq)`` (firmware.md §3).

    F = fs/fc, Ω = tan(π/F), c = 1 + 2cos(π/4)·Ω + Ω²; b0 = Ω²/c, b1 = 2·b0, b2 = b0,
    a1 = 2(Ω² − 1)/c, a2 = (1 − 2cos(π/4)·Ω + Ω²)/c, in float32 and the C's order of
    evaluation (``tanf``/``cosf`` as rounded doubles, :mod:`.cfloat`). Raises ValueError
    for cutoff ≤ 0 (the firmware sets no coefficients then; :class:`Lpf2p` models that
    case itself).
    """
    if not cutoff_freq > 0.0:
        raise ValueError(f"cutoff_freq: must be > 0 to define coefficients, got {cutoff_freq!r}")
    if not sample_freq > 0.0:
        raise ValueError(f"sample_freq: must be > 0, got {sample_freq!r}")
    fr = f32(sample_freq) / f32(cutoff_freq)
    ohm = tanf(M_PI_F / fr)
    two_cos = _TWO * cosf(M_PI_F / _FOUR)
    c = _ONE + two_cos * ohm + ohm * ohm
    b0 = ohm * ohm / c
    b1 = _TWO * b0
    b2 = b0
    a1 = _TWO * (ohm * ohm - _ONE) / c
    a2 = (_ONE - two_cos * ohm + ohm * ohm) / c
    return b0, b1, b2, a1, a2


class Lpf2p:
    """One biquad: coefficients plus the two-sample delay line of direct form II.

    ``d1``/``d2`` are s_{k−1}/s_{k−2} (the firmware's ``delay_element_1/2``).
    """

    __slots__ = ("b0", "b1", "b2", "a1", "a2", "d1", "d2", "sample_freq", "cutoff_freq",
                 "initialised")

    def __init__(self, sample_freq: float, cutoff_freq: float) -> None:
        # The firmware's filter structs are static, i.e. zero-initialised before lpf2pInit.
        self.b0 = self.b1 = self.b2 = self.a1 = self.a2 = ZERO
        self.d1 = self.d2 = ZERO
        self.sample_freq = float(sample_freq)
        self.cutoff_freq = 0.0
        self.initialised = False
        self.init(sample_freq, cutoff_freq)

    def init(self, sample_freq: float, cutoff_freq: float) -> None:
        """``lpf2pInit``: set the coefficients and zero the delay line (firmware.md §3).

        With cutoff ≤ 0 nothing at all changes, like the firmware's early return.
        """
        if not cutoff_freq > 0.0:
            return
        self.d1 = self.d2 = ZERO
        if (self.initialised and sample_freq == self.sample_freq
                and cutoff_freq == self.cutoff_freq):
            return  # same coefficients as computing them again (2026.08 re-inits every tick)
        self.b0, self.b1, self.b2, self.a1, self.a2 = lpf2p_coefficients(sample_freq,
                                                                         cutoff_freq)
        self.sample_freq = float(sample_freq)
        self.cutoff_freq = float(cutoff_freq)
        self.initialised = True

    def apply(self, sample: np.float32) -> np.float32:
        """``lpf2pApply``: one float32 sample in, one filtered sample out (firmware.md §3)."""
        d1 = self.d1
        d2 = self.d2
        s = sample - d1 * self.a1 - d2 * self.a2
        if s - s != ZERO:  # not finite (inf − inf and NaN − NaN are NaN): §3 item 2
            s = sample
        self.d2 = d1
        self.d1 = s
        return s * self.b0 + d1 * self.b1 + d2 * self.b2

    def reset(self, sample: np.float32) -> np.float32:
        """``lpf2pReset``: pre-load the delay line with the DC state of ``sample``, then apply.

        After this the filter sits in steady state at ``sample`` (DC gain 1). Returns the output
        for ``sample``. If the filter has no coefficients the delay line is left at 0.
        """
        den = self.b0 + self.b1 + self.b2
        dval = sample / den if den != ZERO else ZERO
        self.d1 = self.d2 = dval
        return self.apply(sample)

    def clear(self) -> None:
        """Zero the delay line, keeping the coefficients (what re-running lpf2pInit does)."""
        self.d1 = self.d2 = ZERO

