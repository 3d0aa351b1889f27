"""Pin the scalar per-step maths to a straightforward numpy reference of the same formulas.

The plant is written in scalar Python for speed (design.md §9); this test is what keeps the
hand-expanded expressions honest: the right-hand side (report Eq. 4 in ENU, q' = ½ q⊗(0, ω),
Eq. 10), the Euler step (Eq. 11), generic RK4 on the 13-vector, and the motor mixing written
as Σ rᵢ × Fᵢ plus the spin reactions (firmware.md §11).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from crazyflie_sil.model import MotorModel, RigidBody, VehicleParams
from crazyflie_sil.model.motors import MOTOR_POSITIONS_UNIT, SPIN_DIRECTIONS

MASS, IXX, IYY, IZZ, G = 0.031, 1.4e-5, 2.1e-5, 3.3e-5, 9.81
INERTIA = np.diag([IXX, IYY, IZZ])


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b, (w, x, y, z)."""
    w1, v1 = a[0], a[1:]
    w2, v2 = b[0], b[1:]
    return np.concatenate(([w1 * w2 - v1 @ v2], w1 * v2 + w2 * v1 + np.cross(v1, v2)))


def rot(q: np.ndarray) -> np.ndarray:
    """Body → world rotation matrix of a (unit) quaternion, textbook form."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def f_ref(x: np.ndarray, thrust: float, torque: np.ndarray) -> np.ndarray:
    v, q, w = x[3:6], x[6:10], x[10:13]
    vdot = rot(q) @ np.array([0.0, 0.0, thrust]) / MASS - np.array([0.0, 0.0, G])
    qdot = 0.5 * quat_mul(q, np.concatenate(([0.0], w)))
    wdot = np.linalg.solve(INERTIA, torque - np.cross(w, INERTIA @ w))
    return np.concatenate((v, vdot, qdot, wdot))


def normalise(x: np.ndarray) -> np.ndarray:
    x = x.copy()
    x[6:10] /= np.linalg.norm(x[6:10])
    return x


def euler_ref(x: np.ndarray, thrust: float, torque: np.ndarray, h: float) -> np.ndarray:
    return normalise(x + h * f_ref(x, thrust, torque))


def rk4_ref(x: np.ndarray, thrust: float, torque: np.ndarray, h: float) -> np.ndarray:
    k1 = f_ref(x, thrust, torque)
    k2 = f_ref(x + 0.5 * h * k1, thrust, torque)
    k3 = f_ref(x + 0.5 * h * k2, thrust, torque)
    k4 = f_ref(x + h * k3, thrust, torque)
    return normalise(x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4))


def random_case(rng: np.random.Generator) -> tuple[np.ndarray, float, np.ndarray]:
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    x = np.concatenate((rng.normal(size=3), rng.normal(size=3) * 2, q, rng.normal(size=3) * 8))
    return x, float(rng.uniform(0, 0.6)), rng.normal(size=3) * 1e-3


def body_at(x: np.ndarray) -> RigidBody:
    b = RigidBody(MASS, IXX, IYY, IZZ, G)
    b.set_state(x[0:3], x[3:6], x[6:10], x[10:13])
    return b


def test_scalar_derivative_matches_numpy() -> None:
    rng = np.random.default_rng(1)
    for _ in range(200):
        x, thrust, tau = random_case(rng)
        got = np.array(body_at(x).derivative(tuple(x), thrust, *tau))
        np.testing.assert_allclose(got, f_ref(x, thrust, tau), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(("method", "ref"), [("step_euler", euler_ref), ("step_rk4", rk4_ref)])
def test_scalar_steps_match_numpy(method: str, ref: object) -> None:
    rng = np.random.default_rng(2)
    h = 0.002
    for _ in range(200):
        x, thrust, tau = random_case(rng)
        b = body_at(x)
        getattr(b, method)(thrust, *tau, h)
        want = ref(x, thrust, tau, h)  # type: ignore[operator]
        np.testing.assert_allclose(np.array(b.state), want, rtol=1e-12, atol=1e-13)
        # the stored acceleration is v' at the new state
        np.testing.assert_allclose(
            (b.ax, b.ay, b.az), f_ref(want, thrust, tau)[3:6], rtol=1e-12, atol=1e-12
        )


@pytest.mark.parametrize("yaw_torque", ["cp", "kappa"])
def test_motor_mixing_matches_lever_cross_product(yaw_torque: str) -> None:
    """τ = Σ rᵢ × (0, 0, Fᵢ) + Σ (−sᵢ τᵢ) ẑ, with sᵢ = +1 for CCW rotors (reaction torque)."""
    p = dataclasses.replace(
        VehicleParams(), motor_ramp_time=0.0, yaw_torque=yaw_torque, arm_lever=0.0325
    )
    rng = np.random.default_rng(3)
    for _ in range(100):
        pwm = tuple(int(v) for v in rng.integers(0, 65536, size=4))
        m = MotorModel(p)
        thrust, tx, ty, tz = m.update(pwm)
        forces = np.array(m.thrust)
        spins = np.array(m.spin_torque)
        torque = np.zeros(3)
        rows = zip(MOTOR_POSITIONS_UNIT, forces, spins, SPIN_DIRECTIONS, strict=True)
        for (ux, uy), fi, ti, s in rows:
            r = np.array([ux, uy, 0.0]) * p.arm_lever
            torque += np.cross(r, [0.0, 0.0, fi]) + np.array([0.0, 0.0, -s * ti])
        np.testing.assert_allclose((tx, ty, tz), torque, rtol=1e-10, atol=1e-15)
        assert thrust == pytest.approx(forces.sum(), rel=1e-12)
