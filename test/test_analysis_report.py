"""The flight report end to end on synthetic bags: summary, figures, CLI, truncation, speed."""

from __future__ import annotations

import argparse
import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from crazyflie_sil.analysis import add_report_parser, make_report
from crazyflie_sil.analysis.load import load_bag
from crazyflie_sil.analysis.synthetic import fly_synthetic, plan_a, write_synthetic_bag
from crazyflie_sil.errors import ConfigError

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def flight():
    return fly_synthetic(plan_a(), noise_std=0.002, seed=1)


@pytest.fixture(scope="module")
def bag(tmp_path_factory, flight) -> Path:
    return write_synthetic_bag(tmp_path_factory.mktemp("run") / "bag", flight)


@pytest.fixture(scope="module")
def report(bag) -> dict:
    return make_report(bag)


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="crazyflie-sil")
    add_report_parser(p.add_subparsers(dest="command", required=True))
    return p


def test_summary_and_figures(report, bag, flight):
    out = bag.parent / "report"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "complete" and summary["complete_bag"] is True
    assert summary["flight_time"] == pytest.approx(flight.summary["flight_time"])
    assert summary["waypoint_source"] == "run_record"
    assert summary["cross_check"] == {"max_t_done_diff": 0.0, "agree": True}  # replay agrees
    assert summary["config"]["profile"] == "synthetic"
    assert summary["config"]["gains"]["posCtlPid.xKp"] == 2.2
    assert set(report["figures"]) == {"trajectory_3d", "position", "waypoint_times",
                                      "attitude", "motors", "controller"}
    for path in report["figures"].values():
        data = Path(path).read_bytes()
        assert Path(path).parent == out
        assert data[:8] == PNG_SIGNATURE, path
        assert len(data) > 10_000, path


def test_per_waypoint_times_add_up_to_the_flight_time(report):
    wps = report["waypoints"]
    assert len(wps) == 5
    assert sum(w["time"] for w in wps) == pytest.approx(report["flight_time"], abs=1e-6)
    for w in wps:
        assert w["time_to_reach"] + w["time_held"] == pytest.approx(w["time"], abs=1e-6)
        assert w["time_held"] >= w["hold"] - 1e-9


def test_step_metrics_of_the_synthetic_second_order_response(report):
    # fly_synthetic: per-axis x'' = wn²(sp − x) − 2ζ·wn·x' with ζ = 0.6 → 9.48 % overshoot
    expected = 100 * np.exp(-0.6 * np.pi / np.sqrt(1 - 0.36))
    seg = report["segments"][1]  # waypoint 1 → 2: x steps by +1 m from a settled hover
    x = seg["axes"]["x"]
    assert x["step"] == pytest.approx(1.0, abs=0.03)
    assert x["overshoot_pct"] == pytest.approx(expected, abs=0.5)
    assert x["settling_time"] is not None and x["rise_time"] > 0
    assert seg["axes"]["y"]["overshoot"] is None  # no step in y


def test_other_metrics_are_present_and_plausible(report):
    assert 0 < report["tracking_error"]["rms"] < report["tracking_error"]["max"]
    est = report["estimate_error"]["rms_axis"]
    assert all(v == pytest.approx(0.002, rel=0.15) for v in est.values())  # noise_std
    assert 5 < report["peak_tilt_deg"] < 90
    for m in ("m1", "m2", "m3", "m4"):
        st = report["motors"][m]
        assert 30000 < st["mean"] < 50000 and st["peak"] <= 65535
        assert st["saturation_time"] >= 0


@pytest.mark.slow
def test_cli_subcommand_prints_table_and_figure_paths(bag, tmp_path):
    args = _parser().parse_args(["report", str(bag), "--out", str(tmp_path / "r")])
    buf = io.StringIO()
    assert args.func(args, out=buf) == 0
    text = buf.getvalue()
    assert "status: complete" in text and "flight time" in text
    assert str(tmp_path / "r" / "trajectory_3d.png") in text
    assert (tmp_path / "r" / "summary.json").is_file()


def test_missing_bag_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError) as err:
        make_report(tmp_path / "nope")
    assert err.value.field == "BAG" and "no such bag" in err.value.problem
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConfigError, match="not a bag"):
        make_report(tmp_path / "empty")


@pytest.mark.slow
def test_bag_without_end_record_is_marked_incomplete(tmp_path, flight):
    bag = write_synthetic_bag(tmp_path / "bag", flight, end_record=False)
    m = make_report(bag, out=tmp_path / "r")
    assert m["complete_bag"] is False
    assert m["waypoint_source"] == "recomputed"
    # the flight itself finished before the recording was cut: the replay finds that
    assert m["status"] == "complete"
    assert m["flight_time"] == pytest.approx(flight.summary["flight_time"], abs=1e-9)
    assert any("incomplete" in n for n in m["notes"])


@pytest.mark.slow
def test_flight_cut_short_reports_incomplete(tmp_path):
    f = fly_synthetic(plan_a(), duration=5.0)
    bag = write_synthetic_bag(tmp_path / "bag", f, end_record=False)
    m = make_report(bag, out=tmp_path / "r")
    assert m["complete_bag"] is False
    assert m["status"] == "incomplete"
    assert m["flight_time"] is None
    done = [w for w in m["waypoints"] if w["t_done"] is not None]
    assert 0 < len(done) < 5
    assert all(Path(p).stat().st_size > 10_000 for p in m["figures"].values())


@pytest.mark.slow
def test_killed_writer_truncated_mcap_still_reports(tmp_path, bag):
    """As after SIGKILL: the MCAP file has no footer/summary and there is no metadata.yaml."""
    cut = tmp_path / "killed"
    cut.mkdir()
    src = next(bag.glob("*.mcap"))
    data = src.read_bytes()
    (cut / src.name).write_bytes(data[: int(len(data) * 0.6)])
    d = load_bag(cut)
    assert d.file_complete is False and d.complete_bag is False
    assert d.run_start is not None and d.run_end is None
    m = make_report(cut, out=tmp_path / "r")
    assert m["complete_bag"] is False and m["file_complete"] is False
    assert m["status"] == "incomplete"
    assert m["data_duration"] > 1.0


def _csv_from(bag_data, path: Path, shift: float, drop: str | None = None) -> Path:
    est = bag_data.estimate
    yaw = np.degrees(np.arctan2(2 * est.orientation[:, 0] * est.orientation[:, 3],
                                1 - 2 * est.orientation[:, 3] ** 2))
    cols = {"t": est.t + shift, "x": est.position[:, 0], "y": est.position[:, 1],
            "z": est.position[:, 2], "yaw": yaw}
    if drop:
        cols.pop(drop)
    np.savetxt(path, np.column_stack(list(cols.values())), delimiter=",",
               header=",".join(cols), comments="", fmt="%.17g")
    return path


@pytest.mark.slow
def test_compare_with_the_same_flight_shifted_by_half_a_second(tmp_path, bag):
    csv = _csv_from(load_bag(bag), tmp_path / "real.csv", 0.5)
    m = make_report(bag, compare=csv, out=tmp_path / "r")
    c = m["compare"]
    assert c["kind"] == "csv" and c["series"] == "estimate"
    assert c["alignment"]["method"] == "lift-off"
    assert c["alignment"]["shift"] == pytest.approx(0.5, abs=1e-6)
    assert c["position_difference"]["rms"] == pytest.approx(0.0, abs=1e-6)
    assert c["position_difference"]["samples"] > 1000
    assert c["flight_time_difference"] == pytest.approx(0.0, abs=0.011)
    assert all(abs(w["time_difference"]) <= 0.011 for w in c["waypoints"])
    for path in m["figures"].values():
        assert Path(path).stat().st_size > 10_000


@pytest.mark.slow
def test_compare_with_a_bag(tmp_path, bag):
    other = tmp_path / "other"
    shutil.copytree(bag, other)
    m = make_report(bag, compare=other, out=tmp_path / "r")
    c = m["compare"]
    assert c["kind"] == "bag" and c["series"] == "ground_truth"
    assert c["alignment"]["shift"] == pytest.approx(0.0, abs=1e-9)
    assert c["flight_time_difference"] == 0.0
    assert c["position_difference"]["rms"] == 0.0


@pytest.mark.parametrize("drop", ["z", "t"])
def test_csv_missing_column_names_it(tmp_path, bag, drop):
    csv = _csv_from(load_bag(bag), tmp_path / "bad.csv", 0.0, drop=drop)
    with pytest.raises(ConfigError) as err:
        make_report(bag, compare=csv, out=tmp_path / "r")
    assert err.value.field == drop
    assert f"missing column '{drop}'" in str(err.value)
    assert "bad.csv" in str(err.value)


def test_csv_non_monotonic_time_names_the_row(tmp_path, bag):
    path = tmp_path / "bad.csv"
    path.write_text("t,x,y,z\n0.0,0,0,0\n0.1,0,0,0.1\n0.1,0,0,0.2\n0.3,0,0,0.3\n")
    with pytest.raises(ConfigError) as err:
        make_report(bag, compare=path, out=tmp_path / "r")
    assert err.value.field == "t"
    assert "not strictly increasing" in err.value.problem and "row 4" in err.value.problem


def test_csv_bad_cell_and_missing_file(tmp_path, bag):
    path = tmp_path / "bad.csv"
    path.write_text("t,x,y,z\n0.0,0,0,0\n0.1,0,abc,0.1\n")
    with pytest.raises(ConfigError, match="row 3: not a number: 'abc'"):
        make_report(bag, compare=path, out=tmp_path / "r")
    with pytest.raises(ConfigError) as err:
        make_report(bag, compare=tmp_path / "missing.csv", out=tmp_path / "r")
    assert err.value.field == "--compare"


@pytest.mark.slow
def test_report_of_a_60_s_flight(tmp_path):
    """A long flight reports like a short one (its wall time is bench/bench_report.py's)."""
    f = fly_synthetic(plan_a(6, hold=0.8), noise_std=0.002)
    assert f.t[-1] >= 60.0
    bag = write_synthetic_bag(tmp_path / "bag", f)
    m = make_report(bag, out=tmp_path / "r")
    assert m["status"] == "complete"
    assert len(m["waypoints"]) == len(f.summary["waypoints"])


@pytest.mark.slow
def test_report_of_thousands_of_waypoints(tmp_path):
    """Issue 12, item 10: beyond ``MAX_BARS`` the waypoint figure draws steps; the summary
    still has a row per waypoint (the 10 s budget for 10,000 is bench_report's)."""
    from crazyflie_sil.analysis.figures import MAX_BARS
    from crazyflie_sil.config import load_config
    from crazyflie_sil.flight.plan import FlightPlan, Waypoint
    from crazyflie_sil.sim.fast import run_fast

    n = MAX_BARS + 100
    wps = (Waypoint((0.0, 0.0, 0.5), 0.5),) + tuple(
        Waypoint((0.01 * (i % 3 - 1), 0.0, 0.5), 0.0) for i in range(n - 1))
    run_fast(load_config("lab4"), FlightPlan("many", wps, 0.1, 60.0), tmp_path / "bag")
    m = make_report(tmp_path / "bag", out=tmp_path / "report")
    assert m["status"] == "complete" and len(m["waypoints"]) == n
    png = Path(m["figures"]["waypoint_times"]).read_bytes()
    assert png[:8] == PNG_SIGNATURE and len(png) > 10_000
