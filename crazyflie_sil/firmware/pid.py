"""The firmware's generic PID (``pid.c``), in its two behaviours (firmware.md §2).

One :meth:`update` per controller tick does, in this order (firmware.md §2 steps 1–7):

1. error e = desired − measured (2021.06: only when ``update_error``; otherwise the error set
   earlier by :meth:`Pid2021.set_error`, which is how the old attitude loop injects the wrapped
   yaw error. 2026.08: always, wrapped once into [−180, 180] if ``is_yaw_angle``);
2. P = kp·e;
3. D = kd·derivative, where the raw derivative is (e_k − e_{k−1})/dt **on the error** (2021.06,
   so a setpoint step or a reset gives a derivative kick) or −(y_k − y_{k−1})/dt **on the
   measurement** (2026.08; the difference wrapped once into ±180 for yaw). If the D filter is
   enabled the raw derivative goes through :class:`~.lpf2p.Lpf2p`; a NaN result becomes 0;
4. integral state ∫e dt += e·dt, clamped to ±i_limit unless i_limit is 0 — the clamp bounds
   the **state**, not ki·∫e dt — and the current error is included before the output is formed;
   I = ki·∫e dt;
5. (2026.08 only) FF = kff·desired;
6. output = P + D + I (+ FF), clamped to ±output_limit unless output_limit is 0;
7. the previous error (2021.06) or previous measurement (2026.08) is stored.

Clamps are C's ``constrain`` (``fminf(max, fmaxf(min, v))``: a NaN becomes the lower bound).
Arithmetic is float32 in the C's order (:mod:`.cfloat`): ``output`` starts at 0.0f and gets
P, then D, then I (then FF) added, each term rounded on its own.

The two classes share their fields; :func:`make_pid` picks the class from the variant name.
This is the only PID in the Python core: all twelve PIDs of the controller, 500 Hz attitude
and rate included, are these objects, called once per tick of their stage. The simulator runs
them in its hot loop, so :meth:`update` keeps only the state that later outputs depend on
(integral, previous error or measurement, D-filter delay line) and reads each field once; the
firmware's pure logging fields (outP, outI, deriv, output, …) are not kept.
"""

from __future__ import annotations

import numpy as np

from .cfloat import ZERO, constrain, f32
from .lpf2p import Lpf2p

__all__ = ["DEFAULT_PID_INTEGRATION_LIMIT", "DEFAULT_PID_OUTPUT_LIMIT", "Pid", "Pid2021",
           "Pid2026", "make_pid"]

_180 = f32(180.0)
_360 = f32(360.0)

DEFAULT_PID_INTEGRATION_LIMIT = 5000.0
"""``DEFAULT_PID_INTEGRATION_LIMIT`` (firmware.md §2): the library default, acts as "no limit"."""

DEFAULT_PID_OUTPUT_LIMIT = 0.0
"""``DEFAULT_PID_OUTPUT_LIMIT`` (firmware.md §2): 0 means no output limit."""


class Pid:
    """State and gains common to both PID behaviours (the firmware's ``PidObject``).

    Not used directly: :class:`Pid2021` and :class:`Pid2026` implement :meth:`update` and
    :meth:`reset`. ``dt`` is the compile-time loop period of the stage (firmware.md §1),
    ``sampling_rate``/``cutoff_freq`` parameterise the optional D-term filter. Gains, limits
    and dt are stored as the float32 the firmware's struct holds (2.2 → 2.2000000476837158).
    """

    __slots__ = ("kp", "ki", "kd", "kff", "dt", "i_limit", "output_limit", "error",
                 "prev_error", "prev_measured", "integ", "is_yaw_angle", "enable_d_filter",
                 "sampling_rate", "cutoff_freq", "d_filter")

    def __init__(self, kp: float, ki: float, kd: float, dt: float, *, kff: float = 0.0,
                 sampling_rate: float | None = None, cutoff_freq: float = 0.0,
                 enable_d_filter: bool = False, i_limit: float = DEFAULT_PID_INTEGRATION_LIMIT,
                 output_limit: float = DEFAULT_PID_OUTPUT_LIMIT,
                 is_yaw_angle: bool = False) -> None:
        """``pidInit``: gains, dt, limits and filter set up, state zeroed (firmware.md §2)."""
        if not dt > 0.0:
            raise ValueError(f"dt: must be > 0, got {dt!r}")
        self.kp = f32(kp)
        self.ki = f32(ki)
        self.kd = f32(kd)
        self.kff = f32(kff)
        self.dt = f32(dt)
        self.i_limit = f32(i_limit)
        self.output_limit = f32(output_limit)
        self.is_yaw_angle = bool(is_yaw_angle)
        self.enable_d_filter = bool(enable_d_filter)
        self.sampling_rate = float(sampling_rate) if sampling_rate is not None else 1.0 / dt
        self.cutoff_freq = float(cutoff_freq)
        self.d_filter = Lpf2p(self.sampling_rate, self.cutoff_freq)
        self.error = ZERO
        self.prev_error = ZERO
        self.prev_measured = ZERO
        self.integ = ZERO

    def update(self, desired: np.float32, measured: np.float32,
               update_error: bool = True) -> np.float32:
        raise NotImplementedError  # pragma: no cover

    def reset(self, actual: np.float32 = ZERO) -> None:
        raise NotImplementedError  # pragma: no cover

    def filter_reset(self) -> None:
        """``filterReset`` (2026.08): re-initialise the D filter, i.e. zero its delay line."""
        self.d_filter.init(self.sampling_rate, self.cutoff_freq)


class Pid2021(Pid):
    """``pid.c`` up to 2023.11 (the 2021.06 tag): D on the error, no kff (firmware.md §2)."""

    __slots__ = ()

    def set_error(self, error: np.float32) -> None:
        """``pidSetError``: the error used by the next ``update(..., update_error=False)``."""
        self.error = error

    def update(self, desired: np.float32, measured: np.float32,
               update_error: bool = True) -> np.float32:
        """``pidUpdate``: one step with ``desired``/``measured``; returns the output."""
        if update_error:
            error = desired - measured
            self.error = error
        else:
            error = self.error
        dt = self.dt
        output = ZERO + self.kp * error
        deriv = (error - self.prev_error) / dt
        if self.enable_d_filter:
            deriv = self.d_filter.apply(deriv)
        if deriv != deriv:  # NaN → 0 (firmware.md §2 step 3)
            deriv = ZERO
        output = output + self.kd * deriv
        integ = self.integ + error * dt
        lim = self.i_limit
        if lim != ZERO:
            integ = constrain(integ, -lim, lim)
        self.integ = integ
        output = output + self.ki * integ
        lim = self.output_limit
        if lim != ZERO:
            output = constrain(output, -lim, lim)
        self.prev_error = error
        return output

    def reset(self, actual: np.float32 = ZERO) -> None:
        """``pidReset(pid)``: error, previous error, integral and derivative to 0.

        ``actual`` is ignored (the old signature has none). The D-filter state is **not**
        cleared, and with prev_error = 0 the next update sees a derivative jump of e/dt if
        kd ≠ 0 — the derivative kick of firmware.md §2 and §12.
        """
        self.error = ZERO
        self.prev_error = ZERO
        self.integ = ZERO


class Pid2026(Pid):
    """``pid.c`` from 2024.10 on (the 2026.08 tag): D on the measurement, kff (firmware.md §2)."""

    __slots__ = ()

    def update(self, desired: np.float32, measured: np.float32,
               update_error: bool = True) -> np.float32:
        """``pidUpdate``: one step; the error is always recomputed (``update_error`` ignored)."""
        error = desired - measured
        if self.is_yaw_angle:
            if error > _180:
                error = error - _360
            elif error < -_180:
                error = error + _360
        output = ZERO + self.kp * error
        delta = -(measured - self.prev_measured)
        if self.is_yaw_angle:
            if delta > _180:
                delta = delta - _360
            elif delta < -_180:
                delta = delta + _360
        dt = self.dt
        deriv = delta / dt
        if self.enable_d_filter:
            deriv = self.d_filter.apply(deriv)
        if deriv != deriv:
            deriv = ZERO
        output = output + self.kd * deriv
        integ = self.integ + error * dt
        lim = self.i_limit
        if lim != ZERO:
            integ = constrain(integ, -lim, lim)
        self.integ = integ
        output = output + self.ki * integ
        output = output + self.kff * desired
        lim = self.output_limit
        if lim != ZERO:
            output = constrain(output, -lim, lim)
        self.prev_measured = measured
        return output

    def reset(self, actual: np.float32 = ZERO) -> None:
        """``pidReset(pid, actual)``: error, integral, derivative to 0, prev measurement = actual.

        Starting the derivative from the current measurement means no kick (firmware.md §2).
        The D filter is re-initialised separately by :meth:`filter_reset`.
        """
        self.error = ZERO
        self.integ = ZERO
        self.prev_measured = actual


def make_pid(variant: str, kp: float, ki: float, kd: float, dt: float, **kwargs: object) -> Pid:
    """A PID with the behaviour of firmware ``variant`` ("2021.06" or "2026.08")."""
    if variant == "2021.06":
        if kwargs.get("kff", 0.0):
            raise ValueError("kff: the 2021.06 PID has no feed-forward term (firmware.md §2)")
        return Pid2021(kp, ki, kd, dt, **kwargs)  # type: ignore[arg-type]
    if variant == "2026.08":
        return Pid2026(kp, ki, kd, dt, **kwargs)  # type: ignore[arg-type]
    raise ValueError(f"variant: unknown firmware variant {variant!r} "
                     "(known: 2021.06, 2026.08)")
