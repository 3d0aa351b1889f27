"""Seeded noise: reproducible, seed-dependent, Table 3 standard deviations."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crazyflie_sil.errors import ConfigError
from crazyflie_sil.model.frames import (
    euler_to_quat,
    quat_to_euler,
    rotate,
    rotate_inverse,
    rotate_many,
)
from crazyflie_sil.sensing import NoiseParams, SensorNoise, Sensors, truth_fields
from crazyflie_sil.sensing.estimator import imu_specific_force_many


def _draw(seed, n=5000, **kw):
    s = SensorNoise(NoiseParams(**kw), seed, 0.002)
    return np.array([s.sample() for _ in range(n)])


def test_same_seed_same_noise_different_seed_different_noise():
    a, b, c = _draw(1), _draw(1), _draw(2)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_standard_deviations_are_table_3():
    x = _draw(3, 20000)
    want = [0.005] * 3 + [0.02] * 3 + [math.radians(0.2)] * 3 + [math.radians(3.0)] * 3
    np.testing.assert_allclose(x.std(axis=0), want, rtol=0.05)
    assert np.all(np.abs(x.mean(axis=0)) < 0.05 * np.array(want))


def test_correlated_noise_keeps_sigma_and_is_correlated():
    x = _draw(4, 20000, correlation_time=0.02)
    np.testing.assert_allclose(x[:, 0].std(), 0.005, rtol=0.15)
    lag1 = np.corrcoef(x[:-1, 0], x[1:, 0])[0, 1]
    assert abs(lag1 - math.exp(-0.002 / 0.02)) < 0.03
    white = _draw(4, 20000)
    assert abs(np.corrcoef(white[:-1, 0], white[1:, 0])[0, 1]) < 0.05


def test_negative_sigma_is_refused_by_name():
    with pytest.raises(ConfigError, match=r"sensing\.velocity_std"):
        NoiseParams(velocity_std=-1.0)


def test_sensors_reset_reproduces_and_imu_reads_gravity_at_rest():
    s = Sensors(NoiseParams(), 9, 0.002)
    q = (1.0, 0.0, 0.0, 0.0)
    first = s.measure((0, 0, 0), q, (0, 0, 0), (0, 0, 0))
    s.reset()
    assert s.measure((0, 0, 0), q, (0, 0, 0), (0, 0, 0)) == first
    quiet = Sensors(NoiseParams(0, 0, 0, 0), 0, 0.002)
    est = quiet.measure((1, 2, 3), q, (0.5, 0, 0), (0, 0, 0))
    imu = quiet.imu(est, q)
    assert est.position == (1, 2, 3) and est.linear == (0.5, 0.0, 0.0)
    assert imu.linear_acceleration == (0.0, 0.0, 9.81)  # first tick: no Δv yet
    # then the mean acceleration over the tick: +0.2 m/s in x over 2 ms = 100 m/s²
    est = quiet.measure((1, 2, 3), q, (0.7, 0, 0), (0, 0, 0))
    ax, ay, az = quiet.imu(est, q).linear_acceleration
    assert ax == pytest.approx(100.0) and ay == 0.0 and az == 9.81


def test_imu_needs_a_measure_first():
    with pytest.raises(RuntimeError, match="before Sensors.measure"):
        Sensors(NoiseParams(), 0, 0.002).imu(None, (1.0, 0.0, 0.0, 0.0))


def test_vectorised_conversions_equal_the_scalar_ones_bit_for_bit():
    """The fast path derives message fields in numpy; nodes compute them per message."""
    rng = np.random.default_rng(1)
    quats = rng.normal(size=(500, 4))
    quats /= np.linalg.norm(quats, axis=1, keepdims=True)
    vecs = rng.normal(size=(500, 3)) * 3.0
    s = Sensors(NoiseParams(), 0, 0.002)
    many_r = rotate_many(quats, vecs)
    world = []
    imu = []
    for i in range(500):
        q, v = tuple(quats[i]), tuple(vecs[i])
        truth = truth_fields((0, 0, 0), v, q, (0, 0, 0))
        assert rotate(q, v) == tuple(many_r[i])
        est = s.measure(truth.position, q, truth.linear, truth.angular)
        world.append(s.velocity_world)
        imu.append(s.imu(est, q).linear_acceleration)
    world = np.array(world)
    # one block, and the same ticks split in two blocks (the fast path flushes in blocks)
    many_f = imu_specific_force_many(quats, world, None, 0.002, 9.81)
    split = np.vstack([imu_specific_force_many(quats[:200], world[:200], None, 0.002, 9.81),
                       imu_specific_force_many(quats[200:], world[200:], world[199],
                                               0.002, 9.81)])
    for i in range(500):
        assert imu[i] == tuple(many_f[i]) == tuple(split[i])


def test_frames_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(200):
        r, p, y = rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
        q = euler_to_quat(r, p, y)
        np.testing.assert_allclose(quat_to_euler(*q), (r, p, y), atol=1e-9)
        v = tuple(rng.normal(size=3))
        np.testing.assert_allclose(rotate_inverse(q, rotate(q, v)), v, atol=1e-12)
    # yaw 90 deg maps body x to world y
    np.testing.assert_allclose(rotate(euler_to_quat(0, 0, math.pi / 2), (1, 0, 0)),
                               (0, 1, 0), atol=1e-12)
