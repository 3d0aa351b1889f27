"""The 2nd-order low-pass of firmware.md §3 against the lab report's Eqs. 15–19."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crazyflie_sil.firmware.lpf2p import Lpf2p, lpf2p_coefficients


def test_coefficients_at_100_hz_20_hz_to_seven_decimals() -> None:
    # firmware.md §3 quotes the compiled (float32) values to 7 decimals.
    b0, b1, b2, a1, a2 = lpf2p_coefficients(100.0, 20.0)
    assert all(type(v) is np.float32 for v in (b0, b1, b2, a1, a2))
    assert abs(b0 - 0.2065721) < 1e-7
    assert abs(b1 - 0.4131442) < 1e-7
    assert abs(b2 - 0.2065721) < 1e-7
    assert abs(a1 - -0.3695273) < 1e-7
    assert abs(a2 - 0.1958157) < 1e-7
    assert b1 == 2.0 * b0 and b2 == b0
    f = Lpf2p(100.0, 20.0)
    assert (f.b0, f.b1, f.b2, f.a1, f.a2) == (b0, b1, b2, a1, a2)
    assert f.initialised


def test_coefficients_are_the_float32_firmwares_with_rounded_double_tan() -> None:
    """The vectors' README ("libm") gives the firmware's float32 coefficients at 100/20 Hz
    with tanf/cosf as rounded doubles; glibc's tanf(float32(π)/5) is one ulp away, which
    moves each by an ulp or two (0.20657211542129517, 0.41314423084259033, …)."""
    assert [float(v) for v in lpf2p_coefficients(100.0, 20.0)] == [
        0.20657208561897278, 0.41314417123794556, 0.20657208561897278, -0.3695273995399475,
        0.19581569731235504]


def _report_step_response(n: int, fs: float, fc: float) -> list[float]:
    """The lab report's recurrence, Eqs. 15–19, written from the report (√2, not 2cos(π/4))."""
    big_f = fs / fc
    om = math.tan(math.pi / big_f)
    c = 1.0 + math.sqrt(2.0) * om + om ** 2
    a1 = 2.0 * (om ** 2 - 1.0) / c
    a2 = (1.0 - math.sqrt(2.0) * om + om ** 2) / c
    b0 = om ** 2 / c
    b1 = 2.0 * om ** 2 / c
    b2 = om ** 2 / c
    s_1 = s_2 = 0.0
    out = []
    for _ in range(n):
        s_i = 1.0 - a1 * s_1 - a2 * s_2          # Eq. 16 with a unit step input I_i = 1
        out.append(b0 * s_i + b1 * s_1 + b2 * s_2)  # Eq. 15
        s_1, s_2 = s_i, s_1
    return out


@pytest.mark.parametrize(("fs", "fc"), [(100.0, 20.0), (1000.0, 80.0), (500.0, 15.0)])
def test_step_response_equals_report_recurrence(fs: float, fc: float) -> None:
    f = Lpf2p(fs, fc)
    ours = [float(f.apply(1.0)) for _ in range(400)]
    report = _report_step_response(400, fs, fc)
    assert ours == pytest.approx(report, rel=2e-6)  # float32 against double
    assert ours[0] == pytest.approx(f.b0)  # start-up transient: the delay line starts at 0
    assert ours[-1] == pytest.approx(1.0, abs=2e-6)  # unity DC gain (to float32 rounding)


def test_step_response_values_at_100_20() -> None:
    f = Lpf2p(100.0, 20.0)
    y = [f.apply(1.0) for _ in range(4)]
    assert y[0] == pytest.approx(0.2065721, abs=1e-7)
    # s1 = 1 − a1·s0, y1 = b0·s1 + b1·s0 with s0 = 1
    s1 = 1.0 + 0.3695273
    assert y[1] == pytest.approx(0.2065721 * s1 + 0.4131442, abs=1e-6)


def test_non_finite_intermediate_replaced_by_input() -> None:
    f = Lpf2p(100.0, 20.0)
    out = [f.apply(x) for x in (float("nan"), 1.0, 1.0, 1.0, 1.0)]
    assert math.isnan(out[0])
    # the NaN leaves the delay line after two samples instead of poisoning it for ever
    assert all(math.isfinite(v) for v in out[3:])
    g = Lpf2p(100.0, 20.0)
    g.apply(float("inf"))
    assert g.d1 == float("inf")  # s = inf is not finite → replaced by the input (inf)
    out = [g.apply(2.0) for _ in range(40)]
    assert out[-1] == pytest.approx(2.0, abs=1e-3)


def test_cutoff_zero_leaves_coefficients_unset_like_the_firmware() -> None:
    f = Lpf2p(100.0, 0.0)
    assert not f.initialised
    assert (f.b0, f.b1, f.b2, f.a1, f.a2) == (0.0, 0.0, 0.0, 0.0, 0.0)
    assert [f.apply(5.0) for _ in range(3)] == [0.0, 0.0, 0.0]  # zero struct: output 0
    g = Lpf2p(100.0, 20.0)
    g.apply(3.0)
    state = (g.b0, g.a1, g.d1, g.d2)
    g.init(100.0, -1.0)  # early return: nothing changes
    assert (g.b0, g.a1, g.d1, g.d2) == state


def test_init_clears_delay_line_keeps_coefficients() -> None:
    g = Lpf2p(100.0, 20.0)
    first = g.apply(1.0)
    g.apply(1.0)
    g.init(100.0, 20.0)
    assert g.d1 == 0.0 and g.d2 == 0.0
    assert g.apply(1.0) == first
    g.init(100.0, 10.0)
    assert g.b0 == pytest.approx(lpf2p_coefficients(100.0, 10.0)[0])


def test_reset_preloads_steady_state() -> None:
    f = Lpf2p(100.0, 20.0)
    assert f.reset(3.0) == pytest.approx(3.0, abs=1e-6)
    assert f.d1 == pytest.approx(3.0 / (f.b0 + f.b1 + f.b2))
    assert [f.apply(3.0) for _ in range(5)] == pytest.approx([3.0] * 5, abs=1e-6)
    f.clear()
    assert f.apply(3.0) == pytest.approx(3.0 * f.b0)


def test_coefficients_reject_bad_frequencies() -> None:
    with pytest.raises(ValueError, match="cutoff_freq"):
        lpf2p_coefficients(100.0, 0.0)
    with pytest.raises(ValueError, match="sample_freq"):
        lpf2p_coefficients(0.0, 20.0)
