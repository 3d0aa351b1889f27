"""``sweep`` and ``tune`` on sequence plans (issue 11, item 3): their flights fly the
reference core, and their cost is how closely the drone tracked its position setpoint (the
flight time of a sequence plan is its steps', whatever the gains)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from crazyflie_sil import cli
from crazyflie_sil.batch import run_batch
from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.sim.fast import run_fast
from crazyflie_sil.tuning.common import SUMMARY_KEYS
from crazyflie_sil.tuning.objective import FAIL_COST, cost_name, flight_cost, score

SHORT = """name: short_step
timeout: 10.0
gains: {}
sequence:
  - takeoff: {height: 0.5, duration: 1.0}
  - go_to: {position: [0.3, 0.0, 0.5], yaw: 0.0, duration: 1.0}
  - wait: 0.5
  - land: {height: 0.0, duration: 1.0}
  - stop: {}
"""


@pytest.fixture(scope="module")
def short_plan(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("plans") / "short_step.yaml"
    path.write_text(SHORT)
    return path


def test_a_sequence_plans_cost_is_its_tracking_rms():
    ok = {"status": "complete", "flight_time": 3.5, "waypoints": [], "tracking_rms": 0.04}
    assert flight_cost(ok) == 0.04
    assert flight_cost({**ok, "status": "crashed"}) == FAIL_COST
    assert flight_cost({**ok, "tracking_rms": None}) == FAIL_COST  # nothing tracked
    assert score([ok, {**ok, "tracking_rms": 0.06}]).cost == 0.06  # the worst seed
    assert score([ok, {**ok, "tracking_rms": 0.06}], "mean").cost == pytest.approx(0.05)


def test_cost_names(short_plan):
    assert cost_name(load_plan(str(short_plan))) == ("tracking RMS", "m")
    assert cost_name(load_plan("A")) == ("flight time", "s")


@pytest.mark.slow
def test_batch_flights_of_a_sequence_plan_equal_run_fast(short_plan):
    plan = load_plan(str(short_plan))
    cfg = load_config("lab4", None, 0, None, plan.gains)
    soft = {"posCtlPid.xKp": 1.0}
    out = run_batch(cfg, plan, [{}, soft], [0, 1])
    for summary, params, seed in zip(out, ({}, soft), (0, 1), strict=True):
        alone = run_fast(load_config("lab4", None, seed, params, plan.gains), plan, None,
                         record=False).to_dict()
        assert {k: summary[k] for k in SUMMARY_KEYS} == {k: alone[k] for k in SUMMARY_KEYS}
        assert summary["status"] == "complete" and summary["flight_time"] == 3.5
        assert summary["waypoints"] == [] and summary["overshoot"] == []
        assert 0.0 < summary["tracking_rms"] <= summary["tracking_max"] < 0.5
        assert summary["tracked_ticks"] > 300  # 100 Hz over the 3.5 s flown
    assert out[1]["tracking_rms"] > out[0]["tracking_rms"]  # a softer x gain lags more


@pytest.mark.slow
def test_a_sequence_plans_batch_on_the_kernel_equals_the_reference_core(short_plan):
    plan = load_plan(str(short_plan))
    cfg = load_config("lab4", "2026.08", 0, None, plan.gains)
    params = [{}, {"posCtlPid.xKp": 1.0}, {"pid_rate.roll_kp": -250.0}]  # the last crashes
    seeds = [0, 1, 2]
    kernel = run_batch(cfg, plan, params, seeds, engine="compiled", workers=2)
    assert kernel == run_batch(cfg, plan, params, seeds, engine="reference", workers=1)
    assert [r["status"] for r in kernel] == ["complete", "complete", "crashed"]


@pytest.mark.slow
def test_sweep_of_a_sequence_plan_ranks_by_tracking(short_plan, tmp_path, capsys):
    out = tmp_path / "sweep"
    code = cli.main(["sweep", "--plan", str(short_plan), "--grid", "posCtlPid.xKp=1:2:2",
                 "--best", "1", "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    assert "cost = max tracking RMS (m)" in captured.err
    rows = list(csv.DictReader((out / "sweep.csv").open()))
    assert len(rows) == 2 and {"tracking_rms_m", "tracking_max_m"} <= set(rows[0])
    points = list(csv.DictReader((out / "points.csv").open()))
    assert [float(p["cost"]) for p in points] == [float(r["tracking_rms_m"]) for r in rows]
    info = json.loads((out / "sweep.json").read_text())
    assert info["best"][0]["params"] == {"posCtlPid.xKp": 2.0}  # the stiffer gain tracks
    assert info["best"][0]["batch_equal"] is True
    assert " m  (bag " in captured.out


@pytest.mark.slow
def test_tune_of_a_sequence_plan_never_gets_worse(short_plan, tmp_path, capsys):
    out = tmp_path / "tune"
    code = cli.main(["tune", "--plan", str(short_plan), "--params", "posCtlPid.xKp",
                 "--seeds", "1", "--population", "5", "--generations", "0",
                 "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    result = json.loads((out / "tune.json").read_text())
    assert result["cutoff_s"] == 10.0  # not cut: a sequence plan lasts as long as its steps
    assert result["after"]["cost"] <= result["before"]["cost"] < 0.5
    assert result["bag_summary_equals_batch"] is True
    assert "cost" in captured.out and " m" in captured.out


@pytest.mark.slow
def test_sequence_flights_on_two_processes_equal_one_process(short_plan):
    plan = load_plan(str(short_plan))
    cfg = load_config("lab4", None, 0, None, plan.gains)
    params = [{}, {"posCtlPid.xKp": 1.0}, {"posCtlPid.yKp": 1.5}]
    seeds = [0, 1, 2]
    assert run_batch(cfg, plan, params, seeds, engine="reference", workers=2) == \
        run_batch(cfg, plan, params, seeds, engine="reference", workers=1)
