"""OnboardController: the firmware boundary (units, frames) and firmware ticks per plant tick."""

from __future__ import annotations

import math

import pytest

from crazyflie_sil.errors import ConfigError
from crazyflie_sil.firmware import FirmwareController
from crazyflie_sil.model.frames import euler_to_quat, quat_to_euler, rotate
from crazyflie_sil.sensing.estimator import OdomFields
from crazyflie_sil.sim.onboard import OnboardController

SP = (0.2, -0.1, 1.0, 30.0)
DEG = 180.0 / math.pi


def _estimate(k: int) -> OdomFields:
    q = euler_to_quat(0.05 * math.sin(k / 7), -0.04 * math.cos(k / 5), 0.3 + 0.001 * k)
    return OdomFields((0.01 * k, -0.02, 0.9), q, (0.1, -0.05, 0.02 * math.sin(k)),
                      (0.3 * math.sin(k / 3), -0.2, 0.1))


@pytest.mark.parametrize(("dt", "per_plant"), [(0.002, 2), (0.001, 1)])
def test_firmware_ticks_per_plant_tick_and_boundary_conversion(dt: float, per_plant: int) -> None:
    """Plant tick k runs firmware ticks per_plant·k + 1 … per_plant·k + per_plant on the estimate
    in firmware units: degrees, legacy pitch (+ = nose up), world velocity, deg/s gyro."""
    onboard = OnboardController("2021.06", {"posCtlPid.xKd": 0.1}, 80.0, dt=dt)
    fc = FirmwareController("2021.06", {"posCtlPid.xKd": 0.1}, 80.0)
    tick = 0
    for k in range(60):
        est = _estimate(k)
        roll, pitch, yaw = quat_to_euler(*est.orientation)
        attitude = (roll * DEG, -pitch * DEG, yaw * DEG)
        velocity = rotate(est.orientation, est.linear)
        gyro = tuple(w * DEG for w in est.angular)
        for _ in range(per_plant):
            tick += 1
            want = fc.step(tick, SP, est.position, velocity, attitude, gyro)
        assert onboard.step(k, est, SP) == want, k
        assert onboard.fc.rate_setpoint == fc.rate_setpoint
    assert onboard.fc.motors != (0, 0, 0, 0)
    # the first position tick (firmware tick 10) is plant tick 4 at 2 ms, 9 at 1 ms
    first = OnboardController("2021.06", dt=dt)
    thrust_up = [k for k in range(12) if first.step(k, _estimate(k), SP) != (0, 0, 0, 0)]
    assert thrust_up[0] == 10 // per_plant - 1


def test_other_plant_step_refused_naming_vehicle_dt() -> None:
    with pytest.raises(ConfigError, match="vehicle.dt"):
        OnboardController("2026.08", dt=0.0013)
