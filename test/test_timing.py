"""The plant step ``vehicle.dt``: 2 ms or 1 ms, with the firmware's 1 kHz ticks mapped right.

Why: ``dt`` used to be a free parameter while "two firmware ticks per plant tick" was
hard-wired, so 1 ms silently ran the firmware at 2 kHz. Now every mode asks
``sim/timing.py``: at 1 ms one firmware tick (k+1) per plant tick and a setpoint on plant
ticks 9, 19, …; any other dt is refused naming ``vehicle.dt`` before anything flies.
"""

from __future__ import annotations

import numpy as np
import pytest

from crazyflie_sil.bag.reader import read_topic_arrays
from crazyflie_sil.cli import main
from crazyflie_sil.config import load_config
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.firmware import FirmwareController
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.sim.fast import run_fast
from crazyflie_sil.sim.timing import Timing


def test_the_tick_maps_of_both_plant_steps():
    two, one = Timing(0.002), Timing(0.001)
    assert [list(two.firmware_ticks(k)) for k in range(3)] == [[1, 2], [3, 4], [5, 6]]
    assert [list(one.firmware_ticks(k)) for k in range(3)] == [[1], [2], [3]]
    assert [k for k in range(30) if two.is_position_tick(k)] == [4, 9, 14, 19, 24, 29]
    assert [k for k in range(40) if one.is_position_tick(k)] == [9, 19, 29, 39]
    assert (two.stamp_ns(3), one.stamp_ns(3)) == (6_000_000, 3_000_000)


@pytest.mark.parametrize("dt", [0.0013, 0.004, 0.0005])
def test_load_config_refuses_any_other_dt_naming_vehicle_dt(dt):
    with pytest.raises(ConfigError) as err:
        load_config("lab4", overrides={"vehicle.dt": dt})
    assert err.value.field == "vehicle.dt"
    assert load_config("lab4", overrides={"vehicle.dt": 0.001}).vehicle.dt == 0.001


@pytest.mark.parametrize("mode", [["--fast"], ["--inprocess"], []])
def test_fly_exits_2_naming_vehicle_dt_in_every_mode(tmp_path, capsys, mode):
    out = tmp_path / "run"
    code = main(["fly", *mode, "--out", str(out), "--set", "vehicle.dt=0.0013"])
    assert code == 2
    assert "vehicle.dt" in capsys.readouterr().err
    assert not out.exists()  # refused before anything flew


def test_plan_a_at_1ms_runs_one_firmware_tick_per_plant_tick(tmp_path, monkeypatch):
    ticks: list[int] = []
    step = FirmwareController.step

    def counting_step(self, tick, *args):  # the real step, with its tick noted
        ticks.append(tick)
        return step(self, tick, *args)

    monkeypatch.setattr(FirmwareController, "step", counting_step)
    plan = load_plan("A")
    cfg = load_config("lab4", None, 0, {"vehicle.dt": 0.001}, plan.gains)
    bag = tmp_path / "bag"
    result = run_fast(cfg, plan, bag, engine="reference")  # the Python core: its ticks seen
    assert result.status == "complete", result.reason
    assert ticks == list(range(1, result.ticks + 1))  # plant tick k ran firmware tick k+1
    assert result.sim_time == pytest.approx((result.ticks - 1) * 0.001)
    for topic in ("/cf1/cmd_position", "/cf1/controller/velocity_setpoint"):
        t = read_topic_arrays(bag, topic)["t"]
        assert np.array_equal(t, (np.arange(len(t)) * 10 + 9) * 1_000_000), topic
    assert len(t) == (result.ticks - 1 - 9) // 10 + 1
