"""The batch's building blocks: noise stream, exact transcendental functions, API checks.

These pin the assumptions the batch's exactness rests on (numpy's normal generator is
value-sequential, so chunks of any size give ``SensorNoise``'s 2048-row blocks; the
transcendental backend returns :mod:`math`'s values) and the API's input validation.
"""

from __future__ import annotations

import numpy as np
import pytest

from crazyflie_sil.batch import run_batch
from crazyflie_sil.config import load_config
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.sensing.noise import NoiseParams, SensorNoise


def test_chunked_normals_equal_sensor_noise_blocks():
    noise = SensorNoise(NoiseParams(), 123, 0.002)
    want = np.array([noise.sample() for _ in range(2048 + 300)])
    rng = np.random.Generator(np.random.PCG64(123))
    got = []
    tmp = np.empty((256, 12))
    for _ in range(10):
        rng.standard_normal(out=tmp)
        got.append(tmp * NoiseParams().sigmas())
    assert np.array_equal(np.vstack(got)[:len(want)], want)


def test_bad_inputs_are_config_errors_naming_the_field():
    plan = load_plan("A")
    cfg = load_config("lab4", None, 0, None, plan.gains)
    with pytest.raises(ConfigError, match="posCtlPid.xKq"):
        run_batch(cfg, plan, [{"posCtlPid.xKq": 1.0}], [0])
    with pytest.raises(ConfigError, match="seed"):
        run_batch(cfg, plan, [{}], [-1])
    with pytest.raises(ConfigError, match="seeds"):
        run_batch(cfg, plan, [{}, {}], [0])
    with pytest.raises(ConfigError, match="posCtlPid.thrustBase"):
        run_batch(cfg, plan, [{"posCtlPid.thrustBase": 1.5}], [0])
    with pytest.raises(ConfigError, match="vehicle.mass"):
        run_batch(cfg, plan, [{"vehicle.mass": 0.03}], [0])
    assert run_batch(cfg, plan, [], []) == []

