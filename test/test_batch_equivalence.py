"""The batch fast path gives, flight for flight, exactly the summaries of ``run_fast``.

Acceptance test of the batch (the issue "Tuning in simulation"): every flight of a batch
with its own gains and seed must have the summary of the single-drone run with
``load_config(profile, variant, seed, overrides=params, plan_gains=plan.gains)`` —
status, reason, flight time, per-waypoint times and restarts, ticks — compared with ``==``,
not approximately. One N = 64 batch (plan A, lab4, 2021.06, on two threads)
and smaller batches for the other profile/variant/plan combinations and the corner cases
(crashes, time-outs, feed-forward, idle thrust, thrust-zero resets, correlated noise, gyro
filter off, yaw near ±180°).
"""

from __future__ import annotations

import dataclasses
import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from crazyflie_sil.batch import run_batch
from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.sim.fast import run_fast

pytestmark = [pytest.mark.slow, pytest.mark.compiled]  # N = 64 flights of plan A

KEYS = ("status", "reason", "flight_time", "waypoints", "ticks", "sim_time")


def _gains(plan, n: int, seed: int, spread: float = 0.25) -> list[dict[str, float]]:
    """Plan gains jittered per flight (kd also through zero), rounded like a user's."""
    rng = np.random.Generator(np.random.PCG64(seed))
    out = []
    for _ in range(n):
        p = {}
        for k, v in plan.gains.items():
            if k.endswith("Kd"):
                p[k] = round(float(rng.uniform(-0.1, 0.25)), 4)
            elif v:
                p[k] = round(float(v * rng.uniform(1 - spread, 1 + spread)), 4)
        out.append(p)
    return out


def _reference(profile, variant, plan, params, seed, extra):
    cfg = load_config(profile, variant, seed, {**(extra or {}), **params}, plan.gains)
    return run_fast(cfg, plan, None, record=False, engine="reference").to_dict()


def _assert_equal(profile, variant, plan, params, seeds, workers, extra=None,
                  parallel_reference=False):
    base = load_config(profile, variant, 0, extra, plan.gains)
    batch = run_batch(base, plan, params, seeds, workers=workers, engine="compiled")
    assert len(batch) == len(params)
    args = [(profile, variant, plan, p, s, extra) for p, s in zip(params, seeds, strict=True)]
    if parallel_reference:  # the single-drone runs dominate this test's time: use 2 cores
        with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as ex:
            refs = list(ex.map(_reference, *zip(*args, strict=True)))
    else:
        refs = [_reference(*a) for a in args]
    statuses = {}
    for i, (p, s) in enumerate(zip(params, seeds, strict=True)):
        ref = refs[i]
        got = {k: batch[i][k] for k in KEYS}
        assert got == {k: ref[k] for k in KEYS}, (i, p, s)
        assert batch[i]["seed"] == s and batch[i]["params"] == p
        statuses[ref["status"]] = statuses.get(ref["status"], 0) + 1
    return batch, statuses


def test_n64_plan_a_lab4_2021_on_two_threads():
    plan = load_plan("A")
    params = _gains(plan, 64, 1)
    seeds = [int(s) for s in np.random.Generator(np.random.PCG64(2)).integers(0, 2**32, 64)]
    batch, statuses = _assert_equal("lab4", "2021.06", plan, params, seeds, workers=2,
                                    parallel_reference=True)
    assert statuses.get("complete", 0) >= 48  # mostly real flights, not trivial failures
    for r in batch:
        assert len(r["overshoot"]) == 5 and min(r["overshoot"]) >= 0.0
        assert r["max_overshoot"] == max(r["overshoot"])
        assert 0.0 < r["max_tilt_deg"] < 90.0


def test_plan_b_sysid_2026_in_process():
    plan = load_plan("B")
    _assert_equal("sysid", "2026.08", plan, _gains(plan, 6, 3), list(range(40, 46)), 0)


@pytest.mark.parametrize(("profile", "variant", "name"),
                         [("sysid", "2021.06", "A"), ("lab4", "2026.08", "B")])
def test_cross_profile_variant(profile, variant, name):
    plan = load_plan(name)
    _assert_equal(profile, variant, plan, _gains(plan, 3, 5), [7, 8, 9], 0)


@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
@pytest.mark.parametrize("profile", ["lab4", "sysid"])
def test_corner_cases(profile, variant):
    """Crashes (tilt, box), time-outs, D on velocity, idle thrust, thrustMin = 0 (thrust-zero
    resets in flight), rate-loop gains, feed-forward (2026), in one short batch."""
    plan = dataclasses.replace(load_plan("A"), timeout=5.0)
    params = [
        {"pid_rate.roll_kp": -250.0},                                 # flips: tilt crash
        {"velCtlPid.vxKp": -25.0},                                    # runs off: box crash
        {"posCtlPid.zKp": 0.3, "posCtlPid.zKi": 0.0},                 # too slow: timeout
        {"velCtlPid.vxKd": 0.5, "velCtlPid.vyKd": -0.3, "velCtlPid.vzKd": 0.2},
        {"powerDist.idleThrust": 3000},
        {"posCtlPid.thrustMin": 0, "posCtlPid.thrustBase": 1000},
        {"pid_attitude.yaw_kd": 0.0, "pid_rate.pitch_kd": 4.0, "pid_rate.yaw_ki": 0.0},
        {"posCtlPid.xKd": 0.4, "posCtlPid.yKd": 0.4, "posCtlPid.xKi": 0.8},
        {"posCtlPid.xKff": 0.3, "pid_rate.roll_kff": 0.05, "velCtlPid.vzKff": 0.2}
        if variant == "2026.08" else {"posCtlPid.rpLimit": 12.0},
        {},
    ]
    _, statuses = _assert_equal(profile, variant, plan, params, list(range(100, 110)), 0,
                                {"vehicle.bbox_xy": 1.5})
    assert statuses.get("crashed", 0) >= 2 and statuses.get("timeout", 0) >= 1


def test_crash_reason_and_metrics():
    plan = dataclasses.replace(load_plan("A"), timeout=4.0)
    base = load_config("lab4", None, 0, None, plan.gains)
    r = run_batch(base, plan, [{"pid_rate.roll_kp": -250.0}, {}], [0, 0], workers=1,
                  engine="compiled")
    assert r[0]["status"] == "crashed" and r[0]["crash_reason"] == r[0]["reason"]
    assert r[0]["reason"] == "tilt past 90 deg" and r[0]["max_tilt_deg"] > 90.0
    assert r[1]["crash_reason"] is None and r[1]["status"] == "timeout"


@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_reference_batch_gives_the_kernels_dicts(variant):
    """A batch on the reference core gives the kernel's dicts, metrics and crashes included."""
    plan = dataclasses.replace(load_plan("B"), timeout=9.0)
    base = load_config("lab4", variant, 0, {"vehicle.bbox_xy": 1.5}, plan.gains)
    params = [*_gains(plan, 3, 4), {"pid_rate.roll_kp": -250.0}, {"velCtlPid.vxKp": -25.0}]
    seeds = [3, 4, 5, 6, 7]
    kernel = run_batch(base, plan, params, seeds, workers=1, engine="compiled")
    reference = run_batch(base, plan, params, seeds, engine="reference")
    assert reference == kernel
    assert {r["status"] for r in reference} >= {"crashed"}
