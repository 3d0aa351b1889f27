"""Closed loop on the fast path: plans A and B, both profiles, both firmware variants."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.sim.fast import run_fast


def _fly(plan_name: str, profile: str, variant: str, seed: int = 0, out=None, **over):
    plan = load_plan(plan_name)
    cfg = load_config(profile, variant, seed, over, plan.gains)
    return run_fast(cfg, plan, out, record=out is not None)


@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
@pytest.mark.parametrize("profile", ["lab4", "sysid"])
@pytest.mark.parametrize("plan_name", ["A", "B"])
def test_plans_complete(plan_name, profile, variant):
    result = _fly(plan_name, profile, variant)
    print(f"plan {plan_name} {profile} {variant}: {result.status} "
          f"flight time {result.flight_time} s "
          f"({[w['time'] for w in result.waypoints]})")
    assert result.status == "complete", result.reason
    assert all(w["t_done"] is not None for w in result.waypoints)
    assert math.isclose(sum(w["time"] for w in result.waypoints), result.flight_time,
                        abs_tol=1e-6)
    assert 3.0 < result.flight_time < 60.0


def test_unstable_gains_end_crashed_without_nan_in_bag(tmp_path):
    from crazyflie_sil.bag.reader import read_topic_arrays

    result = _fly("A", "lab4", "2021.06", out=tmp_path / "bag",
                  **{"pid_rate.roll_kp": -250.0, "pid_rate.pitch_kp": -250.0})
    assert result.status == "crashed", result
    assert result.reason
    odom = read_topic_arrays(tmp_path / "bag", "/cf1/ground_truth/odom")
    for key, arr in odom.items():
        if isinstance(arr, np.ndarray) and arr.dtype.kind == "f":
            assert np.all(np.isfinite(arr)), key
