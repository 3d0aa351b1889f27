"""Rotor drag, ``vehicle.rotor_drag`` (Förster 2015): F_body = K·(Σω_i)·v_body.

What is pinned: the force (value, body-frame axes, sign), that both integrators carry it and
RK4 keeps its order with it, that the Plant feeds it Σω in rad/s, that hovering at rest has
none, that (0, 0, 0) is skipped rather than added as zero, and the parameter's validation.
"""

from __future__ import annotations

import dataclasses
import math
import re
import struct

import numpy as np
import pytest

from crazyflie_sil.config import load_config, parse_overrides
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.model import Plant, RigidBody, VehicleParams, hover_pwm
from crazyflie_sil.model.frames import euler_to_quat
from crazyflie_sil.model.rigid_body import drag_acceleration

FOERSTER = (-9.1785e-7, -9.1785e-7, -10.311e-7)  # K_aero, kg/rad
ANISO = (-6.0e-7, -9.0e-7, -12.0e-7)              # three different axes, to see each one
I_CF = (1.657e-5, 1.666e-5, 2.926e-5)


def rot(q: tuple[float, float, float, float]) -> np.ndarray:
    """Body → world rotation matrix of a unit quaternion (w, x, y, z), textbook form."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def bits(values: tuple[float, ...]) -> bytes:
    """The exact IEEE 754 bytes (== would call −0.0 and +0.0 equal)."""
    return struct.pack(f"<{len(values)}d", *values)


def body_bits(b: RigidBody) -> bytes:
    return bits((*b.state, b.ax, b.ay, b.az))


# ------------------------------------------------------------------ the force
@pytest.mark.parametrize(("euler", "velocity"), [
    ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0)),
    ((0.0, 0.0, 0.7), (0.8, -0.4, 0.0)),       # yawed: body axes are not world axes
    ((0.4, -0.3, 2.0), (0.5, 1.2, -0.7)),      # tilted, climbing/sinking
])
def test_drag_is_k_times_rotor_speed_sum_times_body_velocity(euler, velocity) -> None:
    """a_D = R·(K·Σω·Rᵀv)/m, with Σω from the motors in rad/s; it opposes the motion."""
    params = VehicleParams(rotor_drag=ANISO)
    plant = Plant(params)
    q = euler_to_quat(*euler)
    plant.reset((0.0, 0.0, 2.0), quaternion=q, velocity=velocity,
                pwm=(40000, 43000, 41000, 42000))
    free = Plant(dataclasses.replace(params, rotor_drag=(0.0, 0.0, 0.0)))
    free.reset((0.0, 0.0, 2.0), quaternion=q, velocity=velocity,
               pwm=(40000, 43000, 41000, 42000))
    spin = sum(plant.rotor_speed)            # Σω_i in rad/s, from the public read-out
    assert 7000.0 < spin < 9000.0            # ~2000 rad/s per rotor near hover: rad/s, not RPM
    assert plant.motors.speed_sum == pytest.approx(spin, rel=1e-14)
    r = rot(plant.quaternion)
    v = np.array(velocity)
    f_body = np.array(ANISO) * spin * (r.T @ v)
    expected = r @ f_body / params.mass
    b = plant.body
    thrust = sum(plant.rotor_thrust)
    got = (np.array(b.derivative(b.state, thrust, 0.0, 0.0, 0.0, plant.motors.speed_sum)[3:6])
           - np.array(free.body.derivative(free.body.state, thrust, 0.0, 0.0, 0.0)[3:6]))
    np.testing.assert_allclose(got, expected, rtol=1e-9, atol=1e-15)
    # the function alone, and the Plant's reported acceleration (reset stores v' with drag)
    c = tuple(k / params.mass * spin for k in ANISO)
    np.testing.assert_allclose(drag_acceleration(*plant.quaternion, *velocity, *c), expected,
                               rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(np.array(plant.acceleration) - np.array(free.acceleration),
                               expected, rtol=1e-9, atol=1e-15)
    assert float(expected @ v) < 0.0         # it takes energy out: opposes the motion
    assert np.linalg.norm(expected) > 1e-3   # and is not negligible at these speeds


def test_hover_at_rest_has_no_drag() -> None:
    params = load_config("sysid").vehicle
    assert params.rotor_drag == FOERSTER
    pwm = (hover_pwm(params),) * 4
    plant = Plant(params)
    plant.reset((0.0, 0.0, 1.0), pwm=pwm)
    free = Plant(dataclasses.replace(params, rotor_drag=(0.0, 0.0, 0.0)))
    free.reset((0.0, 0.0, 1.0), pwm=pwm)
    b = plant.body
    thrust = sum(plant.rotor_thrust)
    assert plant.motors.speed_sum > 7000.0
    assert drag_acceleration(*plant.quaternion, 0.0, 0.0, 0.0, -1.0, -1.0, -1.0) == (0.0,) * 3
    assert (b.derivative(b.state, thrust, 0.0, 0.0, 0.0, plant.motors.speed_sum)
            == free.body.derivative(free.body.state, thrust, 0.0, 0.0, 0.0))


# ------------------------------------------------------------------ integrators
@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_both_integrators_carry_the_drag(integrator: str) -> None:
    """One tick: the velocity change differs from the drag-free one by h·a_D(start)."""
    params = VehicleParams(integrator=integrator, rotor_drag=FOERSTER)
    pwm = (hover_pwm(params),) * 4
    v0 = (1.5, -0.8, 0.4)
    q0 = euler_to_quat(0.1, 0.2, 0.3)
    plant = Plant(params)
    free = Plant(dataclasses.replace(params, rotor_drag=(0.0, 0.0, 0.0)))
    for p in (plant, free):
        p.reset((0.0, 0.0, 2.0), quaternion=q0, velocity=v0, pwm=pwm)
    a0 = np.array(plant.acceleration) - np.array(free.acceleration)   # a_D at the start
    plant.step(pwm)
    free.step(pwm)
    dv = np.array(plant.velocity) - np.array(free.velocity)
    np.testing.assert_allclose(dv, params.dt * a0, rtol=2e-3)
    for _ in range(499):
        plant.step(pwm)
        free.step(pwm)
    # after 1 s the drag has slowed the vehicle down; the rotors are the same
    assert np.linalg.norm(plant.velocity) < np.linalg.norm(free.velocity) - 0.01
    assert plant.rotor_speed == free.rotor_speed and plant.rotor_thrust == free.rotor_thrust


@pytest.mark.parametrize(("method", "order"), [("step_euler", 1), ("step_rk4", 4)])
def test_drag_alone_converges_to_the_exact_exponential(method: str, order: int) -> None:
    """With ω = 0, no thrust and no gravity, v' = R·diag(c)·Rᵀ·v exactly: v decays as
    e^(c·t) along each body axis. RK4 must stay fourth order with the drag evaluated at its
    stages' velocities (the drag frozen at the start of the step would make it first order)."""
    q = euler_to_quat(0.5, -0.4, 1.1)
    r = rot(q)
    v0 = np.array([0.9, -0.6, 0.4])
    spin = 3.0e5                                # large, so that c·h is not tiny
    mass = 0.0286
    c = np.array(ANISO) * spin / mass           # ≈ −6 … −13 1/s
    t_end = 0.4

    def exact() -> np.ndarray:
        vb = r.T @ v0
        v = r @ (np.exp(c * t_end) * vb)
        pos = np.array([0.0, 0.0, 1.0]) + r @ ((np.exp(c * t_end) - 1.0) / c * vb)
        return np.concatenate((pos, v))

    def run(h: float) -> np.ndarray:
        b = RigidBody(mass, *I_CF, 0.0, ANISO)
        b.set_state((0.0, 0.0, 1.0), v0, q, (0.0, 0.0, 0.0))
        for _ in range(round(t_end / h)):
            getattr(b, method)(0.0, 0.0, 0.0, 0.0, h, spin)
        return np.array(b.state[:6])

    ref = exact()
    e1 = np.linalg.norm(run(0.02) - ref)
    e2 = np.linalg.norm(run(0.01) - ref)
    assert e1 / e2 == pytest.approx(2**order, rel=0.15)
    assert np.linalg.norm(run(0.002) - ref) < (1e-9 if order == 4 else 1e-2)


# ------------------------------------------------------------------ zero drag
@pytest.mark.parametrize("method", ["step_euler", "step_rk4"])
@pytest.mark.parametrize("zero", [(0.0, 0.0, 0.0), (-0.0, -0.0, -0.0)])
def test_zero_drag_is_skipped_not_added(method: str, zero: tuple[float, float, float]) -> None:
    """A NaN rotor-speed sum must leave no trace with K = 0: proof that the term is not
    computed at all (0·NaN would be NaN), so the drag-free operations are untouched."""
    start = ((0.1, -0.2, 1.0), (0.7, -0.3, 0.2), euler_to_quat(0.3, -0.2, 0.9), (1.0, -2.0, 0.5))
    a = RigidBody(0.0286, *I_CF, 9.81)                 # no drag argument at all
    b = RigidBody(0.0286, *I_CF, 9.81, zero)
    a.set_state(*start)
    b.set_state(*start)
    assert not b.has_drag
    for _ in range(50):
        getattr(a, method)(0.3, 1e-5, -2e-5, 3e-6, 0.002)
        getattr(b, method)(0.3, 1e-5, -2e-5, 3e-6, 0.002, math.nan)
    assert body_bits(a) == body_bits(b)
    assert bits(a.derivative(a.state, 0.3, 0.0, 0.0, 0.0)) == bits(
        b.derivative(b.state, 0.3, 0.0, 0.0, 0.0, math.nan))
    a.set_acceleration(0.3)
    b.set_acceleration(0.3, math.nan)
    assert body_bits(a) == body_bits(b)


@pytest.mark.parametrize("integrator", ["euler", "rk4"])
def test_zero_drag_plant_makes_exactly_the_drag_free_integrator_calls(integrator: str) -> None:
    """The Plant with rotor_drag (0, 0, 0) flies bit for bit what motors + rigid body
    without any drag argument fly (airborne, varying commands, 400 ticks)."""
    params = VehicleParams(integrator=integrator)
    assert params.rotor_drag == (0.0, 0.0, 0.0)
    plant = Plant(params)
    plant.reset((0.0, 0.0, 3.0), velocity=(0.5, 0.2, 0.0), pwm=(42000,) * 4)
    ref = Plant(params)  # its motors and body, driven by hand
    ref.reset((0.0, 0.0, 3.0), velocity=(0.5, 0.2, 0.0), pwm=(42000,) * 4)
    step = ref.body.step_rk4 if integrator == "rk4" else ref.body.step_euler
    rng = np.random.default_rng(3)
    for _ in range(400):
        pwm = tuple(float(p) for p in rng.integers(38000, 46000, 4))
        plant.step(pwm)
        step(*ref.motors.update(pwm), params.dt)
        assert plant.crashed is None and plant.position[2] > 0.0
    assert body_bits(plant.body) == body_bits(ref.body)


# ------------------------------------------------------------------ parameter
def test_profiles_and_overrides() -> None:
    assert load_config("lab4").vehicle.rotor_drag == (0.0, 0.0, 0.0)
    assert not Plant(load_config("lab4").vehicle).body.has_drag
    sysid = load_config("sysid")
    assert sysid.vehicle.rotor_drag == FOERSTER and Plant(sysid.vehicle).body.has_drag
    off = load_config("sysid", overrides=parse_overrides(["vehicle.rotor_drag=[0,0,0]"]))
    assert off.vehicle == dataclasses.replace(sysid.vehicle, rotor_drag=(0.0, 0.0, 0.0))
    assert not Plant(off.vehicle).body.has_drag
    on = load_config("lab4", overrides=parse_overrides(
        ["vehicle.rotor_drag=[-9.1785e-7, -9.1785e-7, -10.311e-7]"]))
    assert on.vehicle.rotor_drag == FOERSTER
    assert on.to_dict()["vehicle"]["rotor_drag"] == list(FOERSTER)   # as the bag records it


@pytest.mark.parametrize(("value", "field"), [
    ((1e-7, 0.0, 0.0), "rotor_drag[0]"),          # positive: Förster's sign typed away
    ((0.0, 0.0, math.nan), "rotor_drag[2]"),
    ((0.0, math.inf, 0.0), "rotor_drag[1]"),
    ((0.0, 0.0), "rotor_drag"),
    ("0 0 0", "rotor_drag"),
    ((0.0, True, 0.0), "rotor_drag[1]"),
])
def test_bad_rotor_drag_is_refused_naming_it(value: object, field: str) -> None:
    with pytest.raises(ValueError, match=rf"^{re.escape(field)}:"):
        VehicleParams(rotor_drag=value)  # type: ignore[arg-type]


def test_bad_rotor_drag_override_names_the_field() -> None:
    with pytest.raises(ConfigError, match=r"vehicle\.rotor_drag"):
        load_config("sysid", overrides={"vehicle.rotor_drag": [0.0, 0.0]})
    with pytest.raises(ConfigError, match=r"rotor_drag\[0\]"):
        load_config("sysid", overrides={"vehicle.rotor_drag": [2e-7, 0.0, 0.0]})
