"""The stream table: what derives from it (names, the telemetry dtype, the fast path's block
encoding) and the two ways into a TickLog giving the same bag.

Why: every recorded stream is declared once in ``crazyflie_sil/streams.py``; these tests pin
that the derived pieces agree with it, so a new row cannot be half-wired.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.sim.recording import FLUSH_TICKS, BlockEncoder, TickLog
from crazyflie_sil.sim.timing import Timing
from crazyflie_sil.streams import (
    POSITION_TICK,
    ROLES,
    STREAMS,
    TELEMETRY,
    TICK,
    cdr_layout,
    telemetry_fields,
)
from crazyflie_sil.topics import Topics

_POS = Timing().is_position_tick  # the 2 ms plant's position ticks


def test_topics_are_the_table_in_a_namespace():
    t = Topics("cf2")
    for s in STREAMS:
        assert getattr(t, s.key) == (s.topic if s.topic.startswith("/") else f"/cf2/{s.topic}")
    assert t.clock == "/clock" and t.odom == "/cf2/odom" and t.base_frame == "cf2/base_link"
    assert list(t.all()) == [s.absolute("cf2") for s in STREAMS if s.recorded
                             and not s.graph_only and not s.plans]
    assert list(t.all(sequence=True)) == [s.absolute("cf2") for s in STREAMS if s.recorded
                                          and not s.graph_only]
    assert "/cf2/events" in t.all(sequence=True) and "/cf2/events" not in t.all()
    assert "/cf2/plant/status" not in t.all() and "/cf2/graph/ready" not in t.all()
    with pytest.raises(AttributeError, match="no stream 'odometry'"):
        _ = t.odometry


def test_every_row_is_consistent():
    for s in STREAMS:
        assert s.producer in ROLES and set(s.consumers) <= set(ROLES), s.key
        if s.telemetry:
            assert bool(s.fields) == (s.per_tick and s.key != "clock"), s.key
        if s.per_tick:
            layout = cdr_layout(s, "cf1/base_link")
            for f in s.fields:  # every slot exists; a plain copy has the slot's width
                assert f.slot in layout.offsets, (s.key, f.slot)
                if not f.convert:
                    assert layout.dtype[f.slot].shape == (f.width,), (s.key, f.slot)


def test_telemetry_dtype_holds_every_per_tick_field():
    widths = dict(telemetry_fields())
    assert TELEMETRY.names[:2] == ("k", "position_tick")
    assert TELEMETRY["k"] == np.dtype("<i8") and TELEMETRY["position_tick"] == np.dtype("?")
    assert widths == {f.name: f.width for s in STREAMS.per_tick() for f in s.fields}
    expected = {"position": 3, "quaternion": 4, "linear": 3, "omega": 3, "rotor_speed": 4,
                "rotor_thrust": 4, "est_position": 3, "est_orientation": 4, "est_linear": 3,
                "est_angular": 3, "velocity_world": 3, "setpoint": 4, "velocity_setpoint": 3,
                "pwm": 4, "attitude_setpoint": 3, "rate_setpoint": 3, "thrust": 1}
    assert {k: widths[k] for k in expected} == expected
    assert TELEMETRY.isalignedstruct
    assert {s.rate for s in STREAMS.per_tick()} == {TICK, POSITION_TICK}


def _rows(n: int) -> np.ndarray:
    rng = np.random.default_rng(3)
    rows = np.zeros(n, TELEMETRY)
    rows["k"] = np.arange(n)
    rows["position_tick"] = [_POS(k) for k in range(n)]
    for name, width in telemetry_fields():
        rows[name] = rng.normal(size=(n, width) if width > 1 else n)
    rows["setpoint"][:, 3] = rng.uniform(-180, 180, n)
    return rows


def _values(row: np.void) -> dict:
    return {name: (float(row[name]) if width == 1 else tuple(row[name].tolist()))
            for name, width in telemetry_fields()}


def test_write_rows_and_tick_write_the_same_file(tmp_path: Path):
    """The kernel's way in (blocks) and the Python loop's (records) give identical bytes,
    whatever the blocks' lengths, with a status change in the middle."""
    plan = load_plan("A")
    cfg = load_config("lab4", None, 0, None, plan.gains)
    n, status_k = 2 * FLUSH_TICKS + 123, 700
    rows = _rows(n)
    by_tick = TickLog(tmp_path / "tick" / "bag", cfg, plan)
    for row in rows:
        by_tick.tick(int(row["k"]), bool(row["position_tick"]), **_values(row))
        if row["k"] == status_k:
            by_tick.status(status_k, '{"status":"flying"}')
    by_tick.close(n - 1, {"status": "complete"})
    by_block = TickLog(tmp_path / "block" / "bag", cfg, plan)
    by_block.write_rows(rows[:333])
    by_block.write_rows(rows[333:status_k + 1])
    by_block.status(status_k, '{"status":"flying"}')
    by_block.write_rows(rows[status_k + 1:])
    by_block.close(n - 1, {"status": "complete"})
    a = next((tmp_path / "tick" / "bag").glob("*.mcap")).read_bytes()
    b = next((tmp_path / "block" / "bag").glob("*.mcap")).read_bytes()
    assert len(a) > 100_000 and a == b
    with pytest.raises(TypeError, match="TELEMETRY"):
        by_block.write_rows(np.zeros(3))


def test_tick_refuses_a_missing_field(tmp_path: Path):
    plan = load_plan("A")
    log = TickLog(tmp_path / "bag", load_config("lab4", None, 0, None, plan.gains), plan)
    values = _values(_rows(1)[0])
    del values["pwm"]
    with pytest.raises(TypeError, match="pwm"):
        log.tick(0, False, **values)
    log.close(0, {"status": "aborted"})


def _decode(stream_key: str, out, slot: str) -> np.ndarray:
    for stream, _t, data in out:
        if stream.key == stream_key:
            layout = cdr_layout(stream, "cf1/base_link")
            return data.reshape(-1).view(layout.dtype)[slot]
    raise KeyError(stream_key)


def test_block_encoder_conversions():
    rows = _rows(20)
    out = BlockEncoder("cf1", 0.002, 9.81).encode(rows)
    assert [s.key for s, _, _ in out] == [s.key for s in STREAMS.recorded(graph=False)
                                          if s.per_tick]
    np.testing.assert_array_equal(_decode("ground_truth_odom", out, "orientation"),
                                  rows["quaternion"][:, [1, 2, 3, 0]])
    att = rows["attitude_setpoint"] * (math.pi / 180.0)
    att[:, 1] *= -1.0
    np.testing.assert_array_equal(_decode("attitude_setpoint", out, "vector"), att)
    pos = rows[rows["position_tick"]]
    np.testing.assert_array_equal(_decode("cmd_position", out, "position"),
                                  pos["setpoint"][:, :3])
    q = _decode("cmd_position", out, "orientation")
    yaw = np.degrees(np.arctan2(2 * q[:, 3] * q[:, 2], 1 - 2 * q[:, 2] ** 2))
    np.testing.assert_allclose(yaw, pos["setpoint"][:, 3], atol=1e-9)
    for s, t, _ in out:
        expect = pos["k"] if s.rate == POSITION_TICK else rows["k"]
        np.testing.assert_array_equal(t, expect * 2_000_000)


def test_thrust_is_recorded_and_loaded(tmp_path: Path):
    """controller/thrust (control.thrust before mixing) from the fast path to the loader:
    the legacy and the current mixers add ±roll/2, ±pitch/2, ±yaw in pairs that cancel, so
    on an unsaturated tick the four PWM counts average to exactly the truncated thrust."""
    from crazyflie_sil.analysis.load import load_bag
    from crazyflie_sil.flight.plan import plan_from_dict
    from crazyflie_sil.sim.fast import run_fast

    plan = plan_from_dict({"name": "short", "timeout": 10.0, "gains": dict(load_plan("A").gains),
                           "waypoints": [{"position": [0.0, 0.0, 0.3], "hold": 0.2}]})
    for profile in ("lab4", "sysid"):
        bag = tmp_path / profile
        result = run_fast(load_config(profile, None, 0, None, plan.gains), plan, bag)
        data = load_bag(bag)
        thrust = data.series["thrust"]
        assert thrust.v.shape == (result.ticks, 1)
        np.testing.assert_array_equal(thrust.t, data.motors.t)
        pwm = data.motors.v
        flying = (pwm > 0).all(axis=1) & (pwm < 65535).all(axis=1)
        assert flying.sum() > result.ticks // 2
        np.testing.assert_array_equal(pwm[flying].mean(axis=1), np.floor(thrust.v[flying, 0]))


def test_the_setpoint_joints_are_the_stabilizers_fields():
    from crazyflie_sil.firmware.setpoint import Setpoint
    from crazyflie_sil.firmware.stabilizer import setpoint_fields
    from crazyflie_sil.streams import SETPOINT_JOINTS

    assert SETPOINT_JOINTS == (*setpoint_fields(Setpoint()), "planner.state",
                               "commander.priority")
    assert STREAMS.setpoint.joints == SETPOINT_JOINTS and not STREAMS.setpoint.per_tick
