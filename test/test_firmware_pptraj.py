"""Piecewise polynomial trajectories of ``pptraj.c`` (crazyflie_sil.firmware.pptraj)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crazyflie_sil.firmware.cfloat import ZERO, f32
from crazyflie_sil.firmware.pptraj import (
    GRAV,
    POLY4D_BYTES,
    PiecewiseTraj,
    Poly4d,
    TrajPoint,
    degrees,
    is_traj_eval_valid,
    normalize_radians,
    piecewise_duration,
    piecewise_eval,
    piecewise_eval_reversed,
    piecewise_is_finished,
    piecewise_plan_7th_order_no_jerk,
    poly4d_eval,
    poly7_nojerk,
    polyder,
    polyreflect,
    polystretchtime,
    polyval,
    radians,
    shortest_signed_angle_radians,
    traj_eval_invalid,
)

Z3 = (ZERO, ZERO, ZERO)


def v3(x: float, y: float, z: float) -> tuple[np.float32, np.float32, np.float32]:
    return (f32(x), f32(y), f32(z))


def s_rest(tau: float) -> float:
    """The rest-to-rest profile 35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷."""
    return 35 * tau**4 - 84 * tau**5 + 70 * tau**6 - 20 * tau**7


def planned(duration: float, p0, y0, v0, dy0, a0, p1, y1, v1, dy1, a1) -> PiecewiseTraj:
    traj = PiecewiseTraj([Poly4d(0.0)])
    piecewise_plan_7th_order_no_jerk(traj, f32(duration), v3(*p0), f32(y0), v3(*v0), f32(dy0),
                                     v3(*a0), v3(*p1), f32(y1), v3(*v1), f32(dy1), v3(*a1))
    return traj


def float_tol(p: list[np.float32], T: float, order: int = 0) -> float:
    """Rounding bound of a float32 evaluation of the ``order``-th derivative on [0, T]: a few
    units of 2⁻²⁴ of the sum of the magnitudes of its terms (they cancel in the sum)."""
    c = [float(x) for x in p]
    for _ in range(order):
        c = [i * c[i] for i in range(1, len(c))]
    return 16 * 2.0**-24 * sum(abs(ci) * T**i for i, ci in enumerate(c))


def deriv_values(p: list[np.float32], t: float) -> list[float]:
    """p, p', p'', p''' at t (float32 evaluation)."""
    q = list(p)
    out = []
    for _ in range(4):
        out.append(float(polyval(q, f32(t))))
        polyder(q)
    return out


# ---------------------------------------------------------------- poly7_nojerk

def test_rest_to_rest_profile_and_coefficients() -> None:
    p0, delta, T = 0.3, 1.7, 2.5
    p = [ZERO] * 8
    poly7_nojerk(p, f32(T), f32(p0), ZERO, ZERO, f32(p0 + delta), ZERO, ZERO)
    assert all(isinstance(c, np.float32) for c in p)
    want = [p0, 0, 0, 0, 35 * delta / T**4, -84 * delta / T**5, 70 * delta / T**6,
            -20 * delta / T**7]
    assert [float(c) for c in p] == pytest.approx(want, rel=1e-6, abs=1e-7)
    # to float32 precision: the terms (35 + 84 + 70 + 20)Δ = 209Δ in magnitude cancel down to
    # ≤ Δ, so the rounded coefficients and Horner's sums are good to ~209Δ·2⁻²⁴ (twice that
    # allowed; a wrong coefficient is off by 10⁻² or more)
    tol = 2 * 209 * delta * 2.0**-24
    worst = 0.0
    for k in range(101):
        t = T * k / 100
        err = abs(float(polyval(p, f32(t))) - (p0 + delta * s_rest(t / T)))
        worst = max(worst, err)
    assert worst <= tol


def test_rest_to_rest_peak_speed_at_half_time() -> None:
    delta, T = 2.0, 4.0
    traj = planned(T, (1.0, -1.0, 0.5), 0.0, Z3, 0.0, Z3, (1.0, -1.0 + delta, 0.5), 0.0, Z3,
                   0.0, Z3)
    mid = piecewise_eval(traj, f32(T / 2))
    assert float(mid.vel[1]) == pytest.approx(2.1875 * delta / T, rel=1e-6)
    assert float(mid.vel[0]) == 0.0 and float(mid.vel[2]) == 0.0
    speeds = [float(piecewise_eval(traj, f32(T * k / 200)).vel[1]) for k in range(201)]
    assert max(speeds) == speeds[100]
    # peak acceleration ≈ 7.51·Δ/T² near τ ≈ 0.276 (commander.md §4)
    accs = [float(piecewise_eval(traj, f32(T * k / 1000)).acc[1]) for k in range(1001)]
    k_max = int(np.argmax(accs))
    assert k_max / 1000 == pytest.approx(0.2764, abs=2e-3)
    assert accs[k_max] == pytest.approx(7.5132 * delta / T**2, rel=1e-3)


@pytest.mark.parametrize("case", [
    (1.3, 0.2, -0.7, 0.4, -1.0, 0.5, 0.25),
    (-2.0, 1.5, 3.0, 1.0, 0.0, 0.0, 3.0),
    (0.0, 0.0, 0.0, 0.0, 2.0, -1.0, 0.8),
])
def test_boundary_conditions_position_velocity_acceleration_zero_jerk(case: tuple) -> None:
    x0, dx0, ddx0, xf, dxf, ddxf, T = case
    p = [ZERO] * 8
    poly7_nojerk(p, f32(T), f32(x0), f32(dx0), f32(ddx0), f32(xf), f32(dxf), f32(ddxf))
    assert deriv_values(p, 0.0) == [float(f32(x0)), float(f32(dx0)), float(f32(ddx0)), 0.0]
    end = deriv_values(p, T)
    for k, want in enumerate((xf, dxf, ddxf, 0.0)):
        assert end[k] == pytest.approx(want, rel=1e-5, abs=float_tol(p, T, k))
    scale = max(1.0, abs(xf), abs(x0))
    # the same polynomial as the exact solution of the 8 conditions (float64)
    A = np.zeros((8, 8))
    for row, (tt, d) in enumerate([(0, 0), (0, 1), (0, 2), (0, 3), (T, 0), (T, 1), (T, 2),
                                   (T, 3)]):
        for i in range(d, 8):
            A[row, i] = math.factorial(i) / math.factorial(i - d) * tt ** (i - d)
    exact = np.linalg.solve(A, [x0, dx0, ddx0, 0, xf, dxf, ddxf, 0])
    for i in range(8):
        assert float(p[i]) == pytest.approx(exact[i], rel=2e-5, abs=2e-5 * scale / T**i)


def test_nonpositive_duration_gives_the_goal_state() -> None:
    for T in (0.0, -1.0):
        p = [f32(9.0)] * 8
        poly7_nojerk(p, f32(T), f32(1.0), f32(2.0), f32(3.0), f32(4.0), f32(5.0), f32(6.0))
        assert [float(c) for c in p] == [4.0, 5.0, 3.0, 0, 0, 0, 0, 0]


# ---------------------------------------------------------------- 1-d helpers

def test_polyval_is_horner_in_float32() -> None:
    c = [0.1, -0.3, 0.7, 1.1, -0.5, 0.25, 0.01, -0.002]
    p = [f32(x) for x in c]
    t = f32(1.37)
    want = ZERO
    for i in range(7, -1, -1):
        want = want * t + p[i]
    got = polyval(p, t)
    assert isinstance(got, np.float32) and got == want
    assert float(got) == pytest.approx(np.polyval(c[::-1], 1.37), rel=1e-6)


def test_reflect_is_exactly_p_of_minus_t_and_stretch_rescales_time() -> None:
    p = [f32(x) for x in (0.1, -0.3, 0.7, 1.1, -0.5, 0.25, 0.01, -0.002)]
    q = list(p)
    polyreflect(q)
    for t in (0.0, 0.3, 1.9, -2.5):
        assert polyval(q, f32(-t)) == polyval(p, f32(t))
    r = list(p)
    polystretchtime(r, f32(2.0))
    for t in (0.3, 1.9):
        assert float(polyval(r, f32(2 * t))) == pytest.approx(float(polyval(p, f32(t))),
                                                              rel=1e-6)


def test_angle_helpers() -> None:
    assert float(normalize_radians(f32(4.0))) == pytest.approx(4.0 - 2 * math.pi, abs=1e-6)
    assert float(normalize_radians(f32(-4.0))) == pytest.approx(2 * math.pi - 4.0, abs=1e-6)
    assert normalize_radians(f32(0.5)) == f32(0.5)
    # 3 → −3 rad: the short way is +0.283 through ±π, not −6
    d = shortest_signed_angle_radians(f32(3.0), f32(-3.0))
    assert float(d) == pytest.approx(2 * math.pi - 6.0, abs=1e-6)
    assert float(shortest_signed_angle_radians(f32(-3.0), f32(3.0))) == pytest.approx(
        6.0 - 2 * math.pi, abs=1e-6)
    assert float(degrees(radians(f32(90.0)))) == pytest.approx(90.0, rel=1e-7)
    assert radians(f32(180.0)) == np.float32(math.pi)


# ---------------------------------------------------------------- pieces

def test_poly4d_memory_layout() -> None:
    vals = [float(i) for i in range(33)]
    piece = Poly4d.from_floats(vals)
    assert float(piece.duration) == 32.0
    assert [float(c) for c in piece.p[3]] == vals[24:32]
    assert piece.to_floats() == vals
    assert POLY4D_BYTES == 132
    with pytest.raises(ValueError, match=r"^piece: expected 33"):
        Poly4d.from_floats(vals[:32])


def two_pieces() -> PiecewiseTraj:
    """x: 0 → 1 in 1 s then 1 → 3 in 2 s, rest to rest; yaw 0 → 0.5 → 0.5."""
    pieces = []
    for d, x0, x1, y0, y1 in ((1.0, 0.0, 1.0, 0.0, 0.5), (2.0, 1.0, 3.0, 0.5, 0.5)):
        traj = planned(d, (x0, 0.0, 1.0), y0, Z3, 0.0, Z3, (x1, 0.0, 1.0), y1, Z3, 0.0, Z3)
        pieces.append(traj.pieces[0])
    return PiecewiseTraj(pieces, t_begin=10.0)


def test_piecewise_pieces_in_order_and_continuous() -> None:
    traj = two_pieces()
    assert float(piecewise_duration(traj)) == 3.0
    assert float(piecewise_eval(traj, f32(10.0)).pos[0]) == 0.0
    at_1 = piecewise_eval(traj, f32(11.0))
    assert float(at_1.pos[0]) == pytest.approx(1.0, abs=1e-6)
    after_1 = piecewise_eval(traj, f32(11.001))
    assert float(after_1.pos[0]) == pytest.approx(1.0, abs=1e-6)
    assert float(piecewise_eval(traj, f32(12.0)).pos[0]) == pytest.approx(2.0, abs=1e-6)
    assert not piecewise_is_finished(traj, f32(12.99))
    assert piecewise_is_finished(traj, f32(13.0))


def test_end_hold_keeps_final_point_with_zero_derivatives() -> None:
    traj = two_pieces()
    end = piecewise_eval(traj, f32(13.0))
    for t in (13.5, 100.0):
        ev = piecewise_eval(traj, f32(t))
        assert float(ev.pos[0]) == pytest.approx(3.0, abs=1e-6)
        assert ev.pos == end.pos and ev.yaw == end.yaw
        assert float(ev.yaw) == pytest.approx(0.5, abs=1e-6)
        for v in (ev.vel, ev.acc, ev.jerk, ev.omega):
            assert all(float(c) == 0.0 for c in v)


def test_timescale_stretches_time() -> None:
    slow = two_pieces()
    slow.timescale = f32(2.0)
    fast = two_pieces()
    assert float(piecewise_duration(slow)) == 6.0
    for tau in (0.3, 1.4, 2.7):
        a = piecewise_eval(fast, f32(10.0 + tau))
        b = piecewise_eval(slow, f32(10.0 + 2 * tau))
        assert float(b.pos[0]) == pytest.approx(float(a.pos[0]), abs=2e-6)
        assert float(b.vel[0]) == pytest.approx(float(a.vel[0]) / 2, abs=2e-6)
        assert float(b.acc[0]) == pytest.approx(float(a.acc[0]) / 4, abs=2e-5)
    assert piecewise_is_finished(slow, f32(16.0)) and not piecewise_is_finished(slow,
                                                                                f32(15.9))


def test_reversed_flies_backwards_and_holds_the_start() -> None:
    fwd = two_pieces()
    rev = two_pieces()
    rev.shift = v3(0.5, -1.0, 0.25)
    for tau in (0.0, 0.4, 1.0, 2.2, 3.0):
        f = piecewise_eval(fwd, f32(13.0 - tau))
        r = piecewise_eval_reversed(rev, f32(10.0 + tau))
        assert float(r.pos[0]) == pytest.approx(float(f.pos[0]) + 0.5, abs=2e-6)
        assert float(r.pos[1]) == pytest.approx(-1.0, abs=1e-6)
        assert float(r.pos[2]) == pytest.approx(1.25, abs=1e-6)
        assert float(r.vel[0]) == pytest.approx(-float(f.vel[0]), abs=2e-5)
        assert float(r.acc[0]) == pytest.approx(float(f.acc[0]), abs=2e-4)
        assert float(r.yaw) == pytest.approx(float(f.yaw), abs=1e-6)
    end = piecewise_eval_reversed(rev, f32(20.0))
    assert tuple(map(float, end.pos)) == (0.5, -1.0, 1.25)
    assert all(float(c) == 0.0 for v in (end.vel, end.acc, end.jerk, end.omega) for c in v)


def test_shift_and_shift_yaw_rotate_then_translate() -> None:
    base = two_pieces()
    moved = two_pieces()
    moved.shift = v3(1.0, 2.0, -0.5)
    moved.shift_yaw = f32(math.pi / 2)
    for t in (10.3, 11.5):
        a = piecewise_eval(base, f32(t))
        b = piecewise_eval(moved, f32(t))
        # a quarter turn about z: (x, y) → (−y, x), then the shift
        assert float(b.pos[0]) == pytest.approx(-float(a.pos[1]) + 1.0, abs=1e-6)
        assert float(b.pos[1]) == pytest.approx(float(a.pos[0]) + 2.0, abs=1e-6)
        assert float(b.pos[2]) == pytest.approx(float(a.pos[2]) - 0.5, abs=1e-6)
        assert float(b.vel[1]) == pytest.approx(float(a.vel[0]), abs=1e-6)
        assert float(b.acc[1]) == pytest.approx(float(a.acc[0]), abs=1e-5)
        assert float(b.yaw) == pytest.approx(float(a.yaw) + math.pi / 2, abs=1e-6)
        # the firmware rotates neither the jerk nor the body rates
        assert b.jerk == a.jerk and b.omega == a.omega
    # shift_yaw 0 leaves everything as it was
    plain = two_pieces()
    plain.shift_yaw = ZERO
    assert piecewise_eval(plain, f32(11.5)).pos == piecewise_eval(base, f32(11.5)).pos


def test_invalid_eval() -> None:
    assert not is_traj_eval_valid(traj_eval_invalid())
    assert is_traj_eval_valid(TrajPoint())


# ---------------------------------------------------------------- flatness

def test_constant_yaw_rate_hover_gives_omega_z_equal_yaw_rate() -> None:
    rate = 0.7
    piece = Poly4d(3.0, x=[0.5] + [0] * 7, y=[-0.2] + [0] * 7, z=[1.0] + [0] * 7,
                   yaw=[0.1, rate] + [0] * 6)
    for t in (0.0, 1.2, 2.9):
        ev = poly4d_eval(piece, f32(t))
        assert float(ev.omega[2]) == pytest.approx(rate, rel=1e-6)
        assert float(ev.omega[0]) == 0.0 and float(ev.omega[1]) == 0.0
        assert float(ev.yaw) == pytest.approx(0.1 + rate * t, rel=1e-6)


CX = [0, 0.5, 0.3, -0.2, 0.05, 0, 0, 0]
CY = [0, -0.2, 0.4, 0.1, -0.05, 0.01, 0, 0]
CZ = [1, 0.1, 0.2, -0.1, 0, 0, 0, 0]
CYAW = [0.3, 0.8, -0.4, 0.1, 0, 0, 0, 0]


def attitude(t: float) -> np.ndarray:
    """The flat-output attitude [x_b y_b z_b] in float64, from the exact derivatives."""
    P = [np.polynomial.Polynomial(np.array(c, dtype=float)) for c in (CX, CY, CZ, CYAW)]
    zb = np.array([P[i].deriv(2)(t) for i in range(3)]) + [0.0, 0.0, float(GRAV)]
    zb /= np.linalg.norm(zb)
    psi = P[3](t)
    yb = np.cross(zb, [math.cos(psi), math.sin(psi), 0.0])
    yb /= np.linalg.norm(yb)
    return np.column_stack([np.cross(yb, zb), yb, zb])


@pytest.mark.parametrize("t", [0.2, 0.7, 1.3, 1.9])
def test_curved_trajectory_body_rates_match_attitude_finite_differences(t: float) -> None:
    piece = Poly4d(2.0, CX, CY, CZ, CYAW)
    ev = poly4d_eval(piece, f32(t))
    h = 1e-5
    R = attitude(t)
    W = R.T @ (attitude(t + h) - attitude(t - h)) / (2 * h)   # skew(ω_body)
    assert float(ev.omega[0]) == pytest.approx(W[2, 1], abs=2e-6)
    assert float(ev.omega[1]) == pytest.approx(W[0, 2], abs=2e-6)
    # z: the firmware's ω_z = z_b.z · ψ̇ (Mellinger's expression; not exactly the attitude's
    # body z rate, which also has a part from the tilt changing)
    dyaw = np.polynomial.Polynomial(CYAW).deriv()(t)
    assert float(ev.omega[2]) == pytest.approx(R[2, 2] * dyaw, rel=1e-5)
