"""Rigid-body integration: conservation laws, large angles, and the integrators' orders."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crazyflie_sil.model import RigidBody
from crazyflie_sil.model.frames import euler_to_quat, quat_to_euler

I_ASYM = (1.2e-5, 2.3e-5, 3.1e-5)


def world_momentum(b: RigidBody) -> np.ndarray:
    w, x, y, z = b.qw, b.qx, b.qy, b.qz
    r = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])
    return r @ (np.array(I_ASYM) * np.array([b.wx, b.wy, b.wz]))


def energy(b: RigidBody) -> float:
    return 0.5 * (I_ASYM[0] * b.wx**2 + I_ASYM[1] * b.wy**2 + I_ASYM[2] * b.wz**2)


def test_torque_free_rotation_conserves_world_momentum_and_energy_rk4() -> None:
    b = RigidBody(0.03, *I_ASYM, 9.81)
    b.set_state((0, 0, 0), (0, 0, 0), euler_to_quat(0.3, -0.2, 1.0), (4.0, 6.0, -5.0))
    l0 = world_momentum(b)
    e0 = energy(b)
    for _ in range(1000):  # 2 s at 2 ms
        b.step_rk4(0.0, 0.0, 0.0, 0.0, 0.002)
    # the body really tumbles (rates change a lot), yet L_world and E are kept
    assert abs(b.wy - 6.0) > 0.5
    np.testing.assert_allclose(world_momentum(b), l0, rtol=0, atol=1e-8 * np.linalg.norm(l0))
    assert energy(b) == pytest.approx(e0, rel=1e-8)


def test_euler_drifts_more_than_rk4() -> None:
    """Sanity: forward Euler (report Eq. 11) is first order; its energy error is much larger."""
    errs = {}
    for method in ("step_euler", "step_rk4"):
        b = RigidBody(0.03, *I_ASYM, 9.81)
        b.set_state((0, 0, 0), (0, 0, 0), (1, 0, 0, 0), (4.0, 6.0, -5.0))
        e0 = energy(b)
        for _ in range(1000):
            getattr(b, method)(0.0, 0.0, 0.0, 0.0, 0.002)
        errs[method] = abs(energy(b) - e0) / e0
    assert errs["step_euler"] > 1e3 * errs["step_rk4"]


@pytest.mark.parametrize(("method", "order"), [("step_euler", 1), ("step_rk4", 4)])
def test_convergence_order(method: str, order: int) -> None:
    def run(h: float) -> np.ndarray:
        b = RigidBody(0.03, *I_ASYM, 9.81)
        b.set_state((0, 0, 1), (0.5, 0, 0), euler_to_quat(0.4, 0.1, 0), (3, -2, 1))
        for _ in range(round(0.2 / h)):
            getattr(b, method)(0.35, 1e-5, -2e-5, 3e-6, h)
        return np.array(b.state)

    # halving h divides the global error by 2^order (reference: a much finer step)
    exact = run(0.0001)
    e1 = np.linalg.norm(run(0.02) - exact)
    e2 = np.linalg.norm(run(0.01) - exact)
    assert e1 / e2 == pytest.approx(2**order, rel=0.1)


@pytest.mark.parametrize(("method", "tol"), [("step_euler", 2e-5), ("step_rk4", 1e-9)])
def test_flip_through_large_angles_stays_finite_and_unit(method: str, tol: float) -> None:
    """Roll at π rad/s about the principal x axis for 1 s: through 90° and 170° to 180°.

    (Normalised forward Euler advances the angle by 2·atan(hω/2) per step, hence its
    looser tolerance.)
    """
    b = RigidBody(0.03, *I_ASYM, 9.81)
    b.set_state((0, 0, 0), (0, 0, 0), (1, 0, 0, 0), (math.pi, 0.0, 0.0))
    h = 0.002
    seen_170 = False
    for k in range(1, 501):
        getattr(b, method)(0.0, 0.0, 0.0, 0.0, h)
        q = (b.qw, b.qx, b.qy, b.qz)
        assert all(math.isfinite(v) for v in q)
        assert math.fsum(v * v for v in q) == pytest.approx(1.0, abs=1e-14)
        angle = math.pi * k * h
        assert b.qw == pytest.approx(math.cos(angle / 2), abs=tol)
        assert b.qx == pytest.approx(math.sin(angle / 2), abs=tol)
        roll, pitch, yaw = quat_to_euler(*q)
        if angle < math.pi - 0.01:
            assert roll == pytest.approx(angle, abs=2 * tol)
            assert pitch == pytest.approx(0.0, abs=1e-12) and yaw == pytest.approx(0.0, abs=1e-12)
        seen_170 = seen_170 or 169.5 < math.degrees(roll) < 170.5
    assert seen_170
    assert abs(b.qx) == pytest.approx(1.0, abs=tol)  # 180° roll at the end


def test_pitch_through_gimbal_lock_rk4() -> None:
    """Pitch at 2 rad/s through ±90° (where ZYX angles are singular): q stays exact."""
    b = RigidBody(0.03, *I_ASYM, 9.81)
    b.set_state((0, 0, 0), (0, 0, 0), (1, 0, 0, 0), (0.0, 2.0, 0.0))
    for _ in range(1000):
        b.step_rk4(0.0, 0.0, 0.0, 0.0, 0.002)
    assert (b.qw, b.qy) == pytest.approx((math.cos(2.0), math.sin(2.0)), abs=1e-10)
    assert (b.qx, b.qz) == (0.0, 0.0)


def test_euler_angle_round_trip() -> None:
    rng = np.random.default_rng(5)
    for _ in range(100):
        r, p, y = rng.uniform(-3.1, 3.1), rng.uniform(-1.5, 1.5), rng.uniform(-3.1, 3.1)
        assert quat_to_euler(*euler_to_quat(r, p, y)) == pytest.approx((r, p, y))
    # + pitch is nose down in FLU: body x axis gets a negative world z component
    w, x, y, z = euler_to_quat(0.0, 0.3, 0.0)
    assert 2 * (x * z - w * y) < 0
