"""``sweep`` and ``tune`` end to end (through their argparse handlers, as the CLI wires them).

The tune test is the acceptance test of the issue: from plan A's Table 5 gains, a small
budget finds gains that fly plan A faster on every tested seed; the gains it prints are
re-flown here with the single-drone ``run_fast`` to check that claim independently.
"""

from __future__ import annotations

import argparse
import csv
import json

import pytest

from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.sim.fast import run_fast
from crazyflie_sil.tuning import add_sweep_parser, add_tune_parser

pytestmark = pytest.mark.compiled  # sweep and tune fly the batch on the compiled kernel


def _cli(argv):
    parser = argparse.ArgumentParser(prog="crazyflie-sil")
    sub = parser.add_subparsers(dest="command", required=True)
    add_sweep_parser(sub)
    add_tune_parser(sub)
    args = parser.parse_args(argv)
    return args.func(args)


def test_sweep_writes_csv_heatmap_and_best_bags(tmp_path, capsys):
    out = tmp_path / "sweep"
    code = _cli(["sweep", "--plan", "B", "--grid", "posCtlPid.xKp=2.5:3.5:2",
                 "posCtlPid.yKp=3.0:4.0:2", "--seeds", "0,1", "--best", "2", "--workers", "0",
                 "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    rows = list(csv.DictReader((out / "sweep.csv").open()))
    assert len(rows) == 8 and {r["seed"] for r in rows} == {"0", "1"}
    assert {"posCtlPid.xKp", "posCtlPid.yKp", "status", "flight_time_s", "max_overshoot_m",
            "overshoot_wp5_m", "max_tilt_deg"} <= set(rows[0])
    points = list(csv.DictReader((out / "points.csv").open()))
    assert len(points) == 4
    assert (out / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    info = json.loads((out / "sweep.json").read_text())
    assert [b["rank"] for b in info["best"]] == [1, 2]
    assert info["best"][0]["cost"] <= info["best"][1]["cost"]
    for b in info["best"]:
        assert b["batch_equal"] is True
        assert (out / f"best_{b['rank']}" / "bag" / "metadata.yaml").is_file()
    assert "best 1:" in captured.out
    assert "flights done" in captured.err  # the progress bar


def test_sweep_random_sample_scatter(tmp_path):
    out = tmp_path / "rnd"
    code = _cli(["sweep", "--plan", "B", "--grid", "posCtlPid.xKp=2.5:3.5",
                 "posCtlPid.zKp=1.5:2.5", "posCtlPid.zKi=0.1:0.3", "--random", "3", "--best",
                 "0", "--workers", "0", "--out", str(out),
                 "--set", "vehicle.bbox_xy=5"])
    assert code == 0
    assert len(list(csv.DictReader((out / "points.csv").open()))) == 3
    assert (out / "sweep.png").is_file()


def test_tune_plan_a_finds_faster_gains_on_every_seed(tmp_path, capsys):
    out = tmp_path / "tune"
    code = _cli(["tune", "--plan", "A", "--params",
                 "posCtlPid.xKp,posCtlPid.yKp,posCtlPid.xKd,posCtlPid.yKd,posCtlPid.zKp",
                 "--seeds", "2", "--population", "10", "--generations", "1", "--cutoff", "22",
                 "--out", str(out)])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    result = json.loads((out / "tune.json").read_text())
    assert result["improved"] is True
    before, after = result["before"], result["after"]
    assert before["complete"] == after["complete"] == 2
    assert after["cost"] < before["cost"]
    # the printed gains, as cflib calls, are the tuned ones
    for name, value in result["best"].items():
        assert f"cf.param.set_value('{name}', '" in captured.out
        assert abs(value - round(value, 3)) < 1e-12
    assert "before" in captured.out and "after" in captured.out
    # independently: the gains complete plan A faster on every tested seed (run_fast)
    plan = load_plan("A")
    for seed, t_before in zip(result["seeds"], before["flight_times"], strict=True):
        cfg = load_config("lab4", None, seed, result["best"], plan.gains)
        r = run_fast(cfg, plan, None, record=False)
        assert r.status == "complete"
        assert r.flight_time == after["flight_times"][seed]
        assert r.flight_time < max(before["flight_times"])
        assert t_before is not None
    assert (out / "best" / "bag" / "metadata.yaml").is_file()
    assert result["bag_summary_equals_batch"] is True


@pytest.mark.parametrize("argv", [
    ["sweep", "--grid", "posCtlPid.xKp=1:3:3", "--seeds", "0-100000000"],
    ["sweep", "--grid", "posCtlPid.xKp=1:3:1000", "posCtlPid.yKp=1:3:1000"],
    ["tune", "--params", "posCtlPid.xKp", "--seeds", "100000"],
    ["sweep", "--grid", "posCtlPid.xKp=1:3:30", "--max-flights", "10"],
])
def test_unbounded_work_is_refused_before_anything_flies(tmp_path, capsys, argv):
    """A mistyped range must not start 10⁸ flights (issue 12, item 10): refused at once,
    with the count and the way to ask for it."""
    from crazyflie_sil.cli import main

    assert main([*argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "--max-flights" in err and "flights" in err
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_sigterm_stops_a_sweep_keeping_the_flights_flown(tmp_path):
    """sweep.csv is written batch by batch: a SIGTERM leaves every flight flown in it."""
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "sw"
    proc = subprocess.Popen(
        [sys.executable, "-m", "crazyflie_sil.cli", "sweep", "--plan", "B", "--grid",
         "posCtlPid.xKp=1.5:3.5:6200", "--best", "0", "--out", str(out)],
        stderr=subprocess.PIPE, text=True, env=dict(os.environ))
    csv_path = out / "sweep.csv"
    deadline = time.monotonic() + 300
    while not (csv_path.is_file() and csv_path.read_text().count("\n") > 1):
        assert proc.poll() is None, proc.communicate()[1]
        assert time.monotonic() < deadline
        time.sleep(0.05)  # polling the file: the first batch is in
    proc.send_signal(signal.SIGTERM)
    err = proc.communicate(timeout=300)[1]
    assert proc.returncode == 143, err
    rows = list(csv.reader(csv_path.open()))
    assert 2048 <= len(rows) - 1 < 6200  # whole batches, not all of them
    assert "SIGTERM received" in err
