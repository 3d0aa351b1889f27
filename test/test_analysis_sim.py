"""The flight report on real simulator bags (plan A on the fast path)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from crazyflie_sil.analysis import make_report
from crazyflie_sil.analysis.load import load_bag


def _fly(out: Path, plan_name: str = "A") -> dict:
    try:
        from crazyflie_sil.config import load_config
        from crazyflie_sil.flight.plan import load_plan
        from crazyflie_sil.sim.fast import run_fast

        plan = load_plan(plan_name)
        cfg = load_config("lab4", None, 0, None, plan.gains)
        result = run_fast(cfg, plan, out)
    except (ImportError, AttributeError, NotImplementedError) as exc:  # fast path not wired
        pytest.skip(f"sim.fast.run_fast not available: {exc}")
    return result.to_dict()


@pytest.fixture(scope="module")
def plan_a(tmp_path_factory) -> tuple[Path, dict]:
    run = tmp_path_factory.mktemp("plan_a")
    result = _fly(run / "bag")
    return run / "bag", result


def test_plan_a_report_matches_the_commander(plan_a):
    bag, result = plan_a
    m = make_report(bag)
    assert m["complete_bag"] is True
    assert m["status"] == result["status"] == "complete"
    assert m["flight_time"] == pytest.approx(result["flight_time"])
    # the commander's rules replayed on the recorded estimate give the recorded times exactly
    assert m["cross_check"] == {"max_t_done_diff": 0.0, "agree": True}
    assert sum(w["time"] for w in m["waypoints"]) == pytest.approx(m["flight_time"], abs=1e-6)
    assert [w["restarts"] for w in m["waypoints"]] == [w["restarts"]
                                                       for w in result["waypoints"]]
    cfg = m["config"]
    assert cfg["profile"] == "lab4" and cfg["plan"] == "A" and cfg["seed"] == 0
    assert cfg["gains"]["posCtlPid.xKp"] == 2.2
    # design.md §3: lab4 estimate noise is report Table 3 (5 mm, 0.2°)
    assert all(v == pytest.approx(0.005, rel=0.2) for v in m["estimate_error"]["rms_axis"]
               .values())
    assert 2.0 < m["peak_tilt_deg"] < 60.0
    assert all(35000 < st["mean"] < 48000 for st in m["motors"].values())
    for path in m["figures"].values():
        data = Path(path).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000


def test_plan_a_recomputed_without_end_record_equals_the_record(plan_a, tmp_path):
    bag, result = plan_a
    d = load_bag(bag)
    d.run_end = None  # as if salvaged: the waypoint times come from the streams
    from crazyflie_sil.analysis.summary import flight_metrics

    m = flight_metrics(d)
    assert m["complete_bag"] is False and m["waypoint_source"] == "recomputed"
    assert m["flight_time"] == pytest.approx(result["flight_time"], abs=1e-9)
    for a, b in zip(m["waypoints"], result["waypoints"], strict=True):
        assert a["t_done"] == pytest.approx(b["t_done"], abs=1e-9)


@pytest.mark.slow
def test_plan_a_compare_with_itself_shifted(plan_a, tmp_path):
    bag, _ = plan_a
    est = load_bag(bag).estimate
    csv = tmp_path / "shifted.csv"
    np.savetxt(csv, np.column_stack([est.t + 0.5, est.position]), delimiter=",",
               header="t,x,y,z", comments="", fmt="%.17g")
    c = make_report(bag, compare=csv, out=tmp_path / "r")["compare"]
    assert c["alignment"]["shift"] == pytest.approx(0.5, abs=1e-6)
    assert c["position_difference"]["rms"] == pytest.approx(0.0, abs=1e-6)
    assert c["flight_time_difference"] == pytest.approx(0.0, abs=0.011)


@pytest.mark.slow
def test_plan_a_truncated_bag_reports_incomplete(plan_a, tmp_path):
    bag, _ = plan_a
    src = next(bag.glob("*.mcap"))
    cut = tmp_path / "killed"
    cut.mkdir()
    data = src.read_bytes()
    (cut / src.name).write_bytes(data[: len(data) // 2])
    m = make_report(cut, out=tmp_path / "r")
    assert m["complete_bag"] is False and m["file_complete"] is False
    assert m["status"] == "incomplete"
    assert len(m["figures"]) == 6


@pytest.mark.slow
def test_crashed_flight_report_and_exit_code(tmp_path):
    import argparse
    import io

    from crazyflie_sil.analysis import add_report_parser

    try:
        from crazyflie_sil.config import load_config
        from crazyflie_sil.flight.plan import load_plan
        from crazyflie_sil.sim.fast import run_fast

        plan = load_plan("A")
        cfg = load_config("lab4", None, 0, {"pid_rate.roll_kp": -250.0,
                                            "pid_rate.pitch_kp": -250.0}, plan.gains)
        result = run_fast(cfg, plan, tmp_path / "bag")
    except (ImportError, AttributeError, NotImplementedError) as exc:
        pytest.skip(f"sim.fast.run_fast not available: {exc}")
    assert result.status == "crashed"
    p = argparse.ArgumentParser()
    add_report_parser(p.add_subparsers(dest="command", required=True))
    args = p.parse_args(["report", str(tmp_path / "bag")])
    buf = io.StringIO()
    assert args.func(args, out=buf) == 1  # like `fly`: 1 when the flight crashed
    assert "status: crashed" in buf.getvalue()
    m = load_bag(tmp_path / "bag")
    assert m.run_end is not None
    summary = (tmp_path / "report" / "summary.json").read_text()
    assert '"status": "crashed"' in summary and "NaN" not in summary
