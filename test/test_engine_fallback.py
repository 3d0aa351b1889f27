"""Where the compiled kernel is not usable, ``fly --fast`` and the batch say so once and fly
the reference core — never a third engine."""

from __future__ import annotations

import dataclasses

import pytest

import crazyflie_sil.batch as batch
import crazyflie_sil.sim.fast as fast
from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import Waypoint, load_plan


@pytest.fixture
def no_kernel(monkeypatch):
    monkeypatch.setattr(batch, "_COMPILED", (False, "numba not importable (test)"))
    monkeypatch.setattr(batch, "_WARNED", False)


def _plan():
    plan = load_plan("B")
    wps = tuple(Waypoint(w.position, 0.0) for w in plan.waypoints[:2])
    return dataclasses.replace(plan, waypoints=wps, timeout=4.0)


def test_fast_path_falls_back_to_the_reference_core_saying_why_once(no_kernel, capsys):
    plan = _plan()
    cfg = load_config("lab4", None, 1, None, plan.gains)
    first = fast.run_fast(cfg, plan, None, record=False)
    second = fast.run_fast(cfg, plan, None, record=False)
    ref = fast.run_fast(cfg, plan, None, record=False, engine="reference")
    assert first.to_dict() == second.to_dict() == ref.to_dict()
    err = capsys.readouterr().err
    assert err.count("not usable") == 1 and "numba not importable (test)" in err
    with pytest.raises(RuntimeError, match="not available"):
        fast.run_fast(cfg, plan, None, record=False, engine="compiled")


def test_batch_falls_back_to_the_reference_core(no_kernel, capsys):
    plan = _plan()
    cfg = load_config("lab4", None, 0, None, plan.gains)
    params = [{}, {"posCtlPid.xKp": 2.5}]
    got = batch.run_batch(cfg, plan, params, [3, 4])
    assert got == batch.run_batch(cfg, plan, params, [3, 4], engine="reference")
    assert "reference core" in capsys.readouterr().err  # said once: not again below
    for r, p, s in zip(got, params, [3, 4], strict=True):
        one = fast.run_fast(load_config("lab4", None, s, p, plan.gains), plan, None,
                            record=False, engine="reference").to_dict()
        assert {k: r[k] for k in ("status", "flight_time", "waypoints", "ticks")} == {
            k: one[k] for k in ("status", "flight_time", "waypoints", "ticks")}
    with pytest.raises(RuntimeError, match="not available"):
        batch.run_batch(cfg, plan, params, [3, 4], engine="compiled")
