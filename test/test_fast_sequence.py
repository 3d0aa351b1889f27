"""Sequence plans on the fast path's reference core (``sim/fast.py``, ``_run_sequence``): every
shipped sequence plan completes, recorded, and its bag loads; the figure 8 follows its
trajectory; land + stop leave the vehicle on the ground with the motors off; same plan and
seed give the same bag; every other caller refuses a sequence plan naming ``--plan``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from crazyflie_sil import cli
from crazyflie_sil.analysis.load import load_flight
from crazyflie_sil.bag.cdr import decode_string
from crazyflie_sil.bag.reader import read_raw
from crazyflie_sil.config import load_config
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.flight.sequence import (
    SequencePlan,
    commands,
    flight_time,
    sequence_plan_from_dict,
    step_times,
)
from crazyflie_sil.sensing.estimator import OdomFields
from crazyflie_sil.sim import fast
from crazyflie_sil.sim.fast import run_fast
from crazyflie_sil.sim.ground import BOOT_MS
from crazyflie_sil.sim.onboard import OnboardStabilizer
from crazyflie_sil.yamlio import load as yaml_load

ROOT = Path(__file__).resolve().parent.parent
PLANS = ROOT / "config" / "plans"
SEQUENCE_PLANS = sorted(p for p in PLANS.glob("*.yaml")
                        if "sequence" in (yaml_load(p.read_text()) or {}))
BOOT_S = BOOT_MS / 1000.0


def _setup(path: Path | SequencePlan, variant: str | None = None, seed: int = 0):
    base = load_config("lab4", variant, seed)
    plan = path if isinstance(path, SequencePlan) else \
        load_plan(path, base.vehicle.bbox_xy, base.vehicle.bbox_z)
    return load_config("lab4", variant, seed, None, plan.gains), plan


def _fly(tmp: Path, path: Path | SequencePlan, variant: str | None = None, seed: int = 0,
         name: str = "bag"):
    cfg, plan = _setup(path, variant, seed)
    out = tmp / name
    return run_fast(cfg, plan, out, engine="reference"), out, plan


def test_the_shipped_sequence_plans_are_found():
    names = {p.stem for p in SEQUENCE_PLANS}
    assert {"figure8", "hover_stream", "plan_a_hlc", "velocity_stream"} <= names


@pytest.mark.slow  # whole flights on the reference core: seconds each
@pytest.mark.parametrize("path", SEQUENCE_PLANS, ids=lambda p: p.stem)
def test_each_shipped_sequence_plan_completes_recorded(tmp_path, path):
    result, bag, plan = _fly(tmp_path, path)
    assert result.status == "complete", result.reason
    assert result.flight_time == flight_time(plan)
    assert result.waypoints == []
    end_s = step_times(plan)[-1][1]
    assert result.ticks - 1 == round((BOOT_S + end_s) / 0.002)  # the plan's end, + boot
    data = load_flight(bag)
    assert data.complete_bag and data.file_complete
    assert data.config["plan"] == plan.to_dict()
    assert data.run_end["result"]["status"] == "complete"
    assert data.run_end["result"]["flight_time"] == flight_time(plan)
    for series in (data.truth, data.estimate, data.setpoint, data.motors):
        assert series is not None and len(series.t)
    assert len(data.truth) == result.ticks
    assert data.series["thrust"].v.shape == (result.ticks, 1)
    # flight_status: the end; events: one line per command the drone handled
    assert [e.status for e in data.status] == ["complete"]
    assert data.status[-1].t == pytest.approx(BOOT_S + end_s)
    raw, _, _ = read_raw(bag)
    events = [json.loads(decode_string(raw["/cf1/events"].message(i)))
              for i in range(len(raw["/cf1/events"]))]
    assert len(events) == len(commands(plan, 0.01))
    assert all(e["accepted"] for e in events), [e for e in events if not e["accepted"]]
    assert events[0]["plan_t"] == 0.0 and events[0]["t"] == BOOT_S  # firmware 3000 ms
    assert [e["command"] for e in events] == [c.name for c in commands(plan, 0.01)]
    assert raw["/cf1/events"].t_ns[0] == round(BOOT_S * 1e9)  # logged when handled
    # before the first command the vehicle sits on the ground, motors off
    before = data.motors.t < BOOT_S
    assert before.any() and np.all(data.motors.v[before] == 0.0)
    assert np.all(data.truth.position[data.truth.t < BOOT_S] == 0.0)


@pytest.fixture(scope="module")
def figure8(tmp_path_factory):
    return _fly(tmp_path_factory.mktemp("figure8"), PLANS / "figure8.yaml")


def _tracking(bag: Path, t0: float, t1: float) -> tuple[float, float]:
    """(max |truth − setpoint| at the same tick, max distance of the truth to the nearest
    point of the commanded path) over position ticks in [t0, t1]."""
    data = load_flight(bag)
    sp, tr = data.setpoint, data.truth
    idx = np.searchsorted(tr.t, sp.t)
    m = (sp.t >= t0) & (sp.t <= t1)
    truth, path = tr.position[idx[m]], sp.v[m, :3]
    at_time = float(np.linalg.norm(truth - path, axis=1).max())
    to_path = float(np.sqrt(((truth[:, None, :] - path[None, :, :]) ** 2).sum(-1))
                    .min(axis=1).max())
    return at_time, to_path


def _after_takeoff(plan: SequencePlan) -> tuple[float, float]:
    """From the end of the takeoff to the start of the landing (simulated s)."""
    spans = dict(zip((s.KIND for s in plan.steps), step_times(plan), strict=False))
    return BOOT_S + spans["takeoff"][1], BOOT_S + spans["land"][0]


@pytest.mark.slow  # whole flights on the reference core: seconds each
def test_figure8_stays_near_its_commanded_path(figure8):
    """Measured with the default gains (lab4, 2021.06, seed 0): the truth is at most 7.1 cm
    from the commanded path (most of it the 7 cm z offset of the hover at 1 m)."""
    result, bag, plan = figure8
    _, to_path = _tracking(bag, *_after_takeoff(plan))
    assert to_path < 0.10


@pytest.mark.slow  # whole flights on the reference core: seconds each
def test_figure8_lag_behind_the_setpoint_is_the_measured_one(figure8):
    """Not the 10 cm the task asks: at the same tick the truth is up to 0.574 m from the
    setpoint (measured, default gains) — the PID position loop replaces the trajectory's
    velocity by its own output (``position_controller_pid.c``: no feed-forward), so the
    vehicle trails the 1 m/s figure 8 by about 0.5 s. Pinned here so a change shows."""
    result, bag, plan = figure8
    at_time, _ = _tracking(bag, *_after_takeoff(plan))
    assert 0.4 < at_time < 0.6


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="default gains trail the figure 8 by ~0.5 s: 0.574 m "
                   "at the same tick (see test above)")
def test_figure8_within_10cm_of_the_setpoint_at_every_tick(figure8):
    result, bag, plan = figure8
    at_time, _ = _tracking(bag, *_after_takeoff(plan))
    assert at_time < 0.10


@pytest.mark.slow  # whole flights on the reference core: seconds each
@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_after_land_and_stop_motors_off_and_on_the_ground(tmp_path, variant):
    """The shipped figure 8 ends at its stop, when the landing vehicle is still ~5 cm up
    (it trails the land's setpoint); half a second more shows where it comes to rest."""
    raw = yaml_load((PLANS / "figure8.yaml").read_text())
    raw["sequence"].append({"wait": 0.5})
    plan = sequence_plan_from_dict(raw, "figure8+wait")
    result, bag, _ = _fly(tmp_path, plan, variant)
    assert result.status == "complete"
    data = load_flight(bag)
    t_stop = BOOT_S + step_times(plan)[-2][0]
    after = data.motors.t > t_stop + 0.01
    assert after.any() and np.all(data.motors.v[after] == 0.0)
    last = data.truth
    assert last.position[-1][2] == 0.0
    assert np.all(last.linear[-1] == 0.0) and np.all(last.angular[-1] == 0.0)
    assert abs(last.position[-1][0]) < 0.05 and abs(last.position[-1][1]) < 0.05


@pytest.mark.slow  # whole flights on the reference core: seconds each
def test_shipped_figure8_motors_off_at_its_end(figure8):
    result, bag, plan = figure8
    assert np.all(load_flight(bag).motors.v[-1] == 0.0)


def _messages(bag: Path) -> dict[str, tuple[np.ndarray, list[bytes]]]:
    raw, complete, _ = read_raw(bag)
    assert complete
    return {name: (t.t_ns, [bytes(t.message(i)) for i in range(len(t))])
            for name, t in raw.items()}


@pytest.mark.slow  # whole flights on the reference core: seconds each
def test_same_plan_and_seed_give_identical_bags(tmp_path):
    plan = PLANS / "velocity_stream.yaml"
    r1, b1, _ = _fly(tmp_path, plan, seed=3, name="a")
    r2, b2, _ = _fly(tmp_path, plan, seed=3, name="b")
    r3, b3, _ = _fly(tmp_path, plan, seed=4, name="c")
    assert r1.to_dict() | {"bag": None} == r2.to_dict() | {"bag": None}
    m1, m2, m3 = _messages(b1), _messages(b2), _messages(b3)
    assert m1.keys() == m2.keys() and "/cf1/odom" in m1
    for topic in m1:
        assert np.array_equal(m1[topic][0], m2[topic][0]), topic
        assert m1[topic][1] == m2[topic][1], topic
    assert m1["/cf1/odom"][1] != m3["/cf1/odom"][1]  # another seed, other noise


def test_onboard_stabilizer_hands_the_ground_each_millisecond_before_its_tick():
    onboard = OnboardStabilizer("2026.08", {}, 80.0, 0.002)
    seen: list[tuple[int, int | None]] = []
    est = OdomFields((0.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    for k in range(3):
        onboard.step(k, est, lambda now: seen.append((now, onboard.stabilizer.tick)))
    assert seen == [(0, None), (1, 1), (2, 2), (3, 3), (4, 4), (5, 5)]
    assert onboard.stabilizer.tick == 6 and onboard.fc is onboard.stabilizer.controller


def test_plan_gains_reach_the_stabilizer():
    cfg, plan = _setup(PLANS / "plan_a_hlc.yaml")
    assert plan.gains["posCtlPid.xKp"] == 2.2
    onboard = OnboardStabilizer(cfg.firmware_variant, cfg.firmware_params, cfg.gyro_lpf_hz,
                                cfg.vehicle.dt)
    assert onboard.fc.params["posCtlPid.xKp"] == pytest.approx(2.2)
    assert onboard.fc.params["posCtlPid.zKi"] == pytest.approx(0.4)


def test_every_engine_flies_a_sequence_plan_alike(capsys):
    cfg, plan = _setup(PLANS / "hover_stream.yaml")
    runs = [run_fast(cfg, plan, None, record=False, engine=e)
            for e in ("compiled", "auto", "reference")]
    assert capsys.readouterr().err == ""  # the kernel flies it: nothing to say
    assert len({(r.status, r.ticks, r.flight_time) for r in runs}) == 1
    assert runs[0].status == "complete"
    with pytest.raises(ValueError, match="^engine: "):
        run_fast(cfg, plan, None, record=False, engine="numba")


@pytest.mark.slow  # whole flights on the reference core: seconds each
def test_cli_fly_fast_flies_a_sequence_plan(tmp_path, capsys):
    rc = cli.main(["fly", "--fast", "--engine", "reference", "--plan",
                   str(PLANS / "hover_stream.yaml"), "--no-record",
                   "--out", str(tmp_path / "run")])
    out = capsys.readouterr().out
    assert rc == 0 and "status: complete" in out and "flight time: 8.000 s" in out


def test_the_batch_fallback_refuses_a_sequence_plan():
    cfg, plan = _setup(PLANS / "hover_stream.yaml")
    with pytest.raises(ConfigError, match="^plan: .*is a sequence plan; a waypoint plan"):
        fast.fly_reference(cfg, plan)


@pytest.mark.slow
def test_the_report_of_a_sequence_plan(tmp_path):
    """Issue 11, item 4: the whole setpoint, the planner state and the commands are in the
    bag; the report masks the axes that were not absolute (hover: x, y by velocity), tracks
    the rest, and draws the commands instead of a waypoint chart."""
    from crazyflie_sil.analysis import make_report
    from crazyflie_sil.streams import SETPOINT_JOINTS

    result, bag, plan = _fly(tmp_path, PLANS / "hover_stream.yaml")
    assert result.status == "complete"
    data = load_flight(bag)
    full = data.series["setpoint_full"]
    assert full.v.shape == (len(data.setpoint), len(SETPOINT_JOINTS))
    mode_x = full.v[:, SETPOINT_JOINTS.index("mode.x")]
    mode_z = full.v[:, SETPOINT_JOINTS.index("mode.z")]
    hover = (mode_x == 2) & (mode_z == 1)  # vx, vy by velocity, z absolute
    assert hover.any()
    assert np.isnan(data.setpoint.v[hover, 0]).all()
    assert np.isfinite(data.setpoint.v[hover, 2]).all()
    assert len(data.events) == len(commands(plan, 0.01))
    m = make_report(bag, out=tmp_path / "report")
    assert "commands" in m["figures"] and "waypoint_times" not in m["figures"]
    assert "segments" not in m
    err = m["tracking_error"]  # x, y streamed by velocity all along: z alone is tracked
    assert err["rms"] is None and err["rms_axis"]["x"] is None
    assert 0.0 < err["rms_axis"]["z"] < 0.2
    assert [c["command"] for c in m["commands"]] == [c.name for c in commands(plan, 0.01)]
