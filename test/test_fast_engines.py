"""``fly --fast`` on the compiled kernel records the reference loop's bag, message for message.

The two implementations of the per-tick maths (design: the reference core and the compiled
kernel) must give the same streams: every topic's messages, log times and CDR bytes equal,
for both firmware variants, both profiles (Euler and RK4), plans A and B (shortened),
a crash and a timeout, and the 1 ms plant step.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
from mcap.reader import make_reader

from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import FlightPlan, Waypoint, load_plan
from crazyflie_sil.sim.fast import run_fast

pytestmark = pytest.mark.compiled


def _short(name: str) -> FlightPlan:
    plan = load_plan(name)
    n, timeout = (2, 8.0) if name == "A" else (3, 6.0)
    wps = tuple(Waypoint(w.position, min(w.hold, 0.5)) for w in plan.waypoints[:n])
    return dataclasses.replace(plan, waypoints=wps, timeout=timeout)


def _messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    out: dict[str, list[tuple[int, bytes]]] = {}
    with open(next(bag.glob("*.mcap")), "rb") as fh:
        for _, channel, msg in make_reader(fh).iter_messages(log_time_order=False):
            out.setdefault(channel.topic, []).append((msg.log_time, msg.data))
    return out


def _both(tmp_path: Path, plan: FlightPlan, profile: str, variant: str | None,
          extra: dict | None = None, seed: int = 3) -> tuple[dict, dict, dict]:
    cfg = load_config(profile, variant, seed, extra, plan.gains)
    runs = {}
    for engine in ("compiled", "reference"):
        out = tmp_path / f"{engine}_{profile}_{variant}_{plan.name}" / "bag"
        result = run_fast(cfg, plan, out, engine=engine)
        runs[engine] = (result.to_dict(), _messages(out))
    (rc, mc), (rr, mr) = runs["compiled"], runs["reference"]
    rc.pop("bag")
    rr.pop("bag")
    return rc, rr, {"compiled": mc, "reference": mr}


@pytest.mark.parametrize("name", [pytest.param("A", marks=pytest.mark.slow), "B"])
@pytest.mark.parametrize("profile", ["lab4", "sysid"])
@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_kernel_bag_equals_reference_bag(tmp_path, name, profile, variant):
    rc, rr, m = _both(tmp_path, _short(name), profile, variant)
    assert rc == rr and rc["status"] == "complete"
    assert m["compiled"].keys() == m["reference"].keys()
    assert len(m["reference"]["/cf1/odom"]) == rr["ticks"]
    for topic, msgs in m["reference"].items():
        assert m["compiled"][topic] == msgs, topic


@pytest.mark.parametrize(("extra", "status"), [
    ({"pid_rate.roll_kp": -250.0}, "crashed"),
    ({"posCtlPid.zKp": 0.3, "posCtlPid.zKi": 0.0}, "timeout"),
    pytest.param({"vehicle.dt": 0.001}, "complete", marks=pytest.mark.slow),
    pytest.param({"vehicle.dt": 0.001, "gyro_lpf_hz": 0.0, "sensing.correlation_time": 0.02},
                 "complete", marks=pytest.mark.slow),
])
def test_crash_timeout_and_1ms_bags_are_equal(tmp_path, extra, status):
    rc, rr, m = _both(tmp_path, _short("B"), "lab4", "2026.08", extra)
    assert rc == rr and rc["status"] == status
    for topic, msgs in m["reference"].items():
        assert m["compiled"][topic] == msgs, topic


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["2021.06", "2026.08"])
def test_a_plan_yaw_beyond_180_is_wrapped_alike(tmp_path, variant):
    """controllerPid capAngles the commanded yaw (a plan's 190° flies as −170°): the kernel
    takes the reference's wrapped value, and the recorded setpoint keeps the plan's 190."""
    plan = dataclasses.replace(_short("B"), yaw_deg=190.0)
    rc, rr, m = _both(tmp_path, plan, "lab4", variant)
    assert rc == rr  # (2026.08 turns 170° on the way and times out: the same in both)
    for topic, msgs in m["reference"].items():
        assert m["compiled"][topic] == msgs, topic


@pytest.mark.slow
def test_1ms_plant_runs_one_firmware_tick_per_plant_tick(tmp_path):
    """At vehicle.dt = 0.001 the setpoints come every 10 plant ticks (100 Hz), from tick 9."""
    rc, _, m = _both(tmp_path, _short("B"), "lab4", None, {"vehicle.dt": 0.001})
    stamps = [t for t, _ in m["compiled"]["/cf1/cmd_position"]]
    assert stamps[:3] == [9_000_000, 19_000_000, 29_000_000]
    assert len(m["compiled"]["/cf1/odom"]) == rc["ticks"]
