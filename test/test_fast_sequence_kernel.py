"""Sequence plans on the compiled kernel (``batch/compiled_sequence.py``): every shipped
sequence plan, on both firmware variants, gives the reference core's bag message for message
(topic, log time and CDR bytes, in file order); so do a crash, a plan at 1 ms and a hover
stream with a gap in its setpoints (the watchdog's level-out and shutdown)."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.reader import make_reader

from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.flight.sequence import SequencePlan, sequence_plan_from_dict
from crazyflie_sil.sim.fast import run_fast

ROOT = Path(__file__).resolve().parent.parent
PLANS = ROOT / "config" / "plans"
SHIPPED = ("figure8", "hover_stream", "plan_a_hlc", "velocity_stream")
VARIANTS = ("2021.06", "2026.08")


def _messages(bag: Path) -> list[tuple[str, int, bytes]]:
    (mcap,) = sorted(Path(bag).glob("*.mcap"))
    with mcap.open("rb") as f:
        return [(channel.topic, message.log_time, bytes(message.data))
                for _, channel, message in make_reader(f).iter_messages(log_time_order=False)]


def _both(tmp: Path, plan: SequencePlan, variant: str, **vehicle: float):
    cfg = load_config("lab4", variant, 3, dict(vehicle) or None, plan.gains)
    ref = run_fast(cfg, plan, tmp / "ref", engine="reference")
    fast = run_fast(cfg, plan, tmp / "kernel", engine="compiled")
    return ref, fast


def _same(ref, fast) -> None:
    assert fast.to_dict() | {"bag": None} == ref.to_dict() | {"bag": None}
    a, b = _messages(ref.bag), _messages(fast.bag)
    assert len(a) == len(b) > 1000
    assert a == b


_INNER = {("hover_stream", "2026.08"), ("plan_a_hlc", "2021.06")}  # the inner loop's two


@pytest.mark.parametrize("name, variant", [
    pytest.param(n, v, marks=() if (n, v) in _INNER else pytest.mark.slow)
    for n in SHIPPED for v in VARIANTS])
def test_shipped_sequence_plans_fly_the_kernel_as_the_reference(tmp_path, name, variant):
    plan = load_plan(PLANS / f"{name}.yaml")
    assert isinstance(plan, SequencePlan)
    ref, fast = _both(tmp_path, plan, variant)
    assert ref.status == "complete"
    _same(ref, fast)


def _plan(steps: list, gains: dict | None = None, timeout: float = 12.0) -> SequencePlan:
    return sequence_plan_from_dict({"name": "t", "timeout": timeout, "gains": gains or {},
                                    "sequence": steps})


@pytest.mark.parametrize("variant", [VARIANTS[0], pytest.param(VARIANTS[1],
                                                               marks=pytest.mark.slow)])
def test_a_hover_stream_with_a_gap_flies_the_kernel_as_the_reference(tmp_path, variant):
    # 1 s of hover setpoints, 3 s of silence (level-out at 500 ms, shutdown at 2 s), then
    # the stream again: on 2026.08 the supervisor has locked the motors by then
    plan = _plan([{"takeoff": {"height": 0.5, "duration": 1.5}}, {"wait": 1.0},
                  {"setpoints": {"type": "hover", "rate": 20, "duration": 1.0,
                                 "values": [0.1, 0.0, 10.0, 0.5]}},
                  {"wait": 3.0},
                  {"setpoints": {"type": "hover", "rate": 20, "duration": 1.0,
                                 "values": [0.0, 0.0, 0.0, 0.5]}}])
    ref, fast = _both(tmp_path, plan, variant)
    _same(ref, fast)


def test_a_crash_flies_the_kernel_as_the_reference(tmp_path):
    plan = _plan([{"takeoff": {"height": 1.0, "duration": 2.0}}, {"wait": 4.0}],
                 gains={"pid_rate.roll_kp": -250.0})
    ref, fast = _both(tmp_path, plan, "2026.08")
    assert ref.status == "crashed" and ref.reason
    _same(ref, fast)


@pytest.mark.slow
def test_a_sequence_plan_at_1ms_flies_the_kernel_as_the_reference(tmp_path):
    plan = _plan([{"takeoff": {"height": 0.6, "duration": 1.0}},
                  {"go_to": {"position": [0.3, -0.2, 0.8], "yaw": 1.0, "duration": 1.5}},
                  {"setpoints": {"type": "velocity_world", "rate": 50, "duration": 0.5,
                                 "values": [0.2, 0.0, 0.0, 30.0]}},
                  {"notify_stop": {}}, {"land": {"height": 0.0, "duration": 1.0}},
                  {"stop": {}}])
    ref, fast = _both(tmp_path, plan, "2026.08", **{"vehicle.dt": 0.001})
    assert ref.status == "complete"
    _same(ref, fast)
