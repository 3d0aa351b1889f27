"""The compiled engine gives, flight for flight, exactly the reference core's summaries.

The acceptance test of the compiled batch kernel (``crazyflie_sil/batch/kernel.py``): for
plan A and plan B, both firmware variants and both integrators (``lab4`` flies Euler,
``sysid`` RK4), 64 flights each — jittered gains plus the corner cases (tilt and box crashes,
time-outs, D terms, feed-forward, idle thrust, thrust-zero resets in flight) — the compiled
engine's dicts equal the reference engine's (``run_fast``'s loop on the core objects, with the
same metrics), compared with ``==``; a subset is also compared with ``run_fast`` itself.
The plans are shortened (fewer waypoints, shorter holds) so that the reference runs stay
cheap; they still complete, crash and time out. Also: both noise sources, the parallel
modes, correlated noise, gyro filter off, yaw near ±180°, and the engine's own checks.
"""

from __future__ import annotations

import dataclasses
import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

from crazyflie_sil.batch import compiled_available, run_batch
from crazyflie_sil.batch import kernel as K
from crazyflie_sil.batch.compiled import (
    CompiledEngine,
    kernel_normals_are_numpys,
    kernel_trig_is_exact,
)
from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import FlightPlan, Waypoint, load_plan
from crazyflie_sil.sim.fast import run_fast

pytestmark = pytest.mark.compiled

KEYS = ("status", "reason", "flight_time", "waypoints", "ticks", "sim_time")
EXTRA = {"vehicle.bbox_xy": 1.5}  # a run-away flight crashes soon (box), not at 10 m


def _short(name: str) -> FlightPlan:
    """Plan A's first two / plan B's first three waypoints, holds ≤ 0.5 s: ~7 s / ~5 s."""
    plan = load_plan(name)
    n, timeout = (2, 8.0) if name == "A" else (3, 6.0)
    wps = tuple(Waypoint(w.position, min(w.hold, 0.5)) for w in plan.waypoints[:n])
    return dataclasses.replace(plan, waypoints=wps, timeout=timeout)


def _corner_cases(variant: str) -> list[dict[str, float]]:
    return [
        {"pid_rate.roll_kp": -250.0},                                 # flips: tilt crash
        {"velCtlPid.vxKp": -25.0},                                    # runs off: box crash
        {"posCtlPid.zKp": 0.3, "posCtlPid.zKi": 0.0},                 # too slow: timeout
        {"velCtlPid.vxKd": 0.5, "velCtlPid.vyKd": -0.3, "velCtlPid.vzKd": 0.2},
        {"powerDist.idleThrust": 3000},
        {"posCtlPid.thrustMin": 0, "posCtlPid.thrustBase": 1000},     # thrust-zero resets
        {"pid_attitude.yaw_kd": 0.0, "pid_rate.pitch_kd": 4.0, "pid_rate.yaw_ki": 0.0},
        {"posCtlPid.xKd": 0.4, "posCtlPid.yKd": 0.4, "posCtlPid.xKi": 0.8},
        {"posCtlPid.xKff": 0.3, "pid_rate.roll_kff": 0.05, "velCtlPid.vzKff": 0.2}
        if variant == "2026.08" else {"posCtlPid.rpLimit": 12.0},
        {"pid_rate.yaw_kp": 400.0, "pid_attitude.yaw_kp": 12.0},
        {"posCtlPid.zVelMax": 0.2},
        {"velCtlPid.vzKp": 60.0, "velCtlPid.vzKi": 40.0},
        {"pid_attitude.roll_ki": 0.0, "pid_attitude.pitch_ki": 0.0},
        {"posCtlPid.xKp": 6.0, "posCtlPid.yKp": 6.0},
        {"pid_rate.roll_kp": 60.0, "pid_rate.pitch_kp": 60.0},
        {},
    ]


def _flights(plan: FlightPlan, variant: str, seed: int) -> list[dict[str, float]]:
    """48 jittered plan gains (±35 %, kd also through zero) + the 16 corner cases."""
    rng = np.random.Generator(np.random.PCG64(seed))
    out = []
    for _ in range(48):
        p = {}
        for k, v in plan.gains.items():
            if k.endswith("Kd"):
                p[k] = round(float(rng.uniform(-0.1, 0.25)), 4)
            elif v:
                p[k] = round(float(v * rng.uniform(0.65, 1.35)), 4)
        out.append(p)
    return out + _corner_cases(variant)


def _reference(profile: str, variant: str, name: str, params: list[dict[str, float]],
            seeds: list[int]) -> list[dict]:
    plan = _short(name)
    cfg = load_config(profile, variant, 0, EXTRA, plan.gains)
    return run_batch(cfg, plan, params, seeds, engine="reference")


def _run_fast(profile: str, variant: str, name: str, params: dict[str, float], seed: int
              ) -> dict:
    plan = _short(name)
    cfg = load_config(profile, variant, seed, {**EXTRA, **params}, plan.gains)
    return run_fast(cfg, plan, None, record=False).to_dict()


CONFIGS = [(prof, var, name) for name in ("A", "B") for prof in ("lab4", "sysid")
           for var in ("2021.06", "2026.08")]


@pytest.fixture(scope="module")
def references():
    """Reference-core dicts of every configuration's 64 flights (+ run_fast for flights 0,
    24, 48, 49, 56, 63), computed on 2 processes: the single-drone references dominate."""
    jobs = {}
    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as ex:
        for i, (prof, var, name) in enumerate(CONFIGS):
            params = _flights(_short(name), var, 100 + i)
            seeds = [1000 * i + s for s in range(64)]
            halves = [ex.submit(_reference, prof, var, name, params[lo:lo + 32], seeds[lo:lo + 32])
                      for lo in (0, 32)]
            fast = {j: ex.submit(_run_fast, prof, var, name, params[j], seeds[j])
                    for j in (0, 24, 48, 49, 56, 63)}
            jobs[(prof, var, name)] = (params, seeds, halves, fast)
        return {key: (params, seeds, halves[0].result() + halves[1].result(),
                      {j: f.result() for j, f in fast.items()})
                for key, (params, seeds, halves, fast) in jobs.items()}


def test_the_compiled_engine_is_available_here():
    assert compiled_available() == (True, "")
    assert kernel_trig_is_exact() and kernel_normals_are_numpys()


@pytest.mark.slow
@pytest.mark.parametrize(("profile", "variant", "name"), CONFIGS)
def test_n64_equals_the_reference_core(references, profile, variant, name):
    params, seeds, want, fast = references[(profile, variant, name)]
    plan = _short(name)
    cfg = load_config(profile, variant, 0, EXTRA, plan.gains)
    got = run_batch(cfg, plan, params, seeds, engine="compiled", workers=2)
    assert got == want  # every key: summary, metrics, seed, params
    for j, ref in fast.items():
        assert {k: got[j][k] for k in KEYS} == {k: ref[k] for k in KEYS}, j
    statuses = {r["status"] for r in got}
    assert statuses >= {"complete", "crashed", "timeout"}, statuses
    reasons = {r["reason"] for r in got if r["status"] == "crashed"}
    assert "tilt past 90 deg" in reasons and any(r.startswith("left bounding box")
                                                   for r in reasons)


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_noise_sources_and_parallel_modes_agree(variant):
    """Kernel vs numpy noise; 1 thread, 2 threads, prange; the reference core: one answer."""
    plan = _short("B")
    cfg = load_config("sysid", variant, 0, EXTRA, plan.gains)
    params = _flights(plan, variant, 7)[40:]
    seeds = list(range(500, 500 + len(params)))
    base = CompiledEngine(cfg, plan, params, seeds, threads=1, noise="kernel").run()
    for kw in ({"noise": "numpy", "chunk": 97}, {"threads": 2}, {"mode": "prange"},
               {"mode": "prange", "noise": "numpy"}):
        assert CompiledEngine(cfg, plan, params, seeds, **kw).run() == base, kw
    assert run_batch(cfg, plan, params, seeds, engine="reference") == base


def test_kernel_noise_in_chunks_of_ticks_resumes_exactly():
    """The kernel's own noise over calls of 37 ticks (not a multiple of its 16-tick normals
    buffer): state, generator and commander carry over between calls — the same answer
    as one call per flight, lanes dying in the middle of a call included."""
    plan = _short("A")
    cfg = load_config("lab4", "2026.08", 0, EXTRA, plan.gains)
    params = _flights(plan, "2026.08", 3)[40:52] + [{"pid_rate.roll_kp": -250.0}]
    seeds = list(range(900, 900 + len(params)))
    base = CompiledEngine(cfg, plan, params, seeds, threads=1, noise="kernel").run()
    eng = CompiledEngine(cfg, plan, params, seeds, threads=1, noise="kernel")
    eng._setup_block(0, eng.n)
    cols = np.arange(eng.n, dtype=np.int64)
    white = np.zeros((1, 1, 12))
    k0 = 0
    while not eng.IS[:, K.DONE].all():
        K.fly_chunk(cols, np.int64(k0), 37, white, eng.P, *eng._kernel_args(),
                    np.zeros((0, K.N_TEL)), *K.no_sequence())
        k0 += 37
    assert [eng._summary(j) for j in range(eng.n)] == base
    assert {r["status"] for r in base} >= {"complete", "crashed"}


@pytest.mark.slow
def test_correlated_noise_gyro_filter_off_and_yaw_near_180():
    plan = dataclasses.replace(_short("B"), yaw_deg=179.5)
    for variant in ("2021.06", "2026.08"):
        for extra in ({"gyro_lpf_hz": 0.0, "sensing.correlation_time": 0.015},
                      {"sensing.correlation_time": 0.05}):
            cfg = load_config("lab4", variant, 0, extra, plan.gains)
            params = _flights(plan, variant, 11)[:3] + [{}]
            for noise in ("kernel", "numpy"):
                got = CompiledEngine(cfg, plan, params, [1, 2, 3, 4], noise=noise).run()
                assert got == run_batch(cfg, plan, params, [1, 2, 3, 4], engine="reference")


def test_run_batch_engines_and_progress():
    plan = _short("B")
    cfg = load_config("lab4", None, 0, None, plan.gains)
    calls = []
    auto = run_batch(cfg, plan, [{}, {}], [3, 4], progress=lambda *a: calls.append(a))
    assert auto == run_batch(cfg, plan, [{}, {}], [3, 4], engine="reference")
    assert calls and calls[-1][:2] == (2, 2) and calls[-1][2] == max(r["ticks"] for r in auto) - 1
    with pytest.raises(ValueError, match="engine"):
        run_batch(cfg, plan, [{}], [0], engine="numba")
