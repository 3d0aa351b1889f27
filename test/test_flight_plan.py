"""Flight plan loading and validation: every bad input names its field before flying."""

from __future__ import annotations

import copy

import pytest
import yaml

from crazyflie_sil.errors import ConfigError
from crazyflie_sil.flight.plan import load_plan, plan_from_dict
from crazyflie_sil.paths import plan_path


def _plan_a() -> dict:
    return yaml.safe_load(plan_path("A").read_text())


def test_builtin_plans_match_report_tables_4_and_5():
    a, b = load_plan("A"), load_plan("b")
    assert [w.position for w in a.waypoints] == [
        (0.0, 0.0, 0.5), (1.0, 0.0, 1.0), (1.0, 1.0, 0.5), (0.0, 1.0, 1.0), (0.0, 0.0, 0.5)]
    assert [w.hold for w in a.waypoints] == [1.0] * 5
    assert [w.hold for w in b.waypoints] == [1.0, 0.0, 0.0, 0.0, 1.0]
    assert a.gains["posCtlPid.xKd"] == -0.05 and a.gains["posCtlPid.zKi"] == 0.4
    assert b.gains["posCtlPid.yKp"] == 3.6 and b.gains["posCtlPid.zKp"] == 1.9
    assert a.tolerance == b.tolerance == 0.05


@pytest.mark.parametrize(
    ("mutate", "field"),
    [
        (lambda d: d["waypoints"][2]["position"].__setitem__(1, float("nan")),
         "waypoints[2].position[1]"),
        (lambda d: d["waypoints"][1].pop("hold"), "waypoints[1].hold"),
        (lambda d: d["waypoints"][3].__setitem__("hold", -1.0), "waypoints[3].hold"),
        (lambda d: d.pop("waypoints"), "waypoints"),
        (lambda d: d.__setitem__("tolerance", 0.0), "tolerance"),
        (lambda d: d["waypoints"][0].__setitem__("position", [0, 0]), "waypoints[0].position"),
        (lambda d: d["waypoints"][0].__setitem__("position", [50.0, 0, 1]),
         "waypoints[0].position"),
        (lambda d: d["waypoints"][0].__setitem__("position", [0, 0, -0.2]),
         "waypoints[0].position"),
        (lambda d: d["gains"].__setitem__("posCtlPid.xKp", "fast"), "gains.posCtlPid.xKp"),
        (lambda d: d.__setitem__("speed", 3), "speed"),
        (lambda d: d["waypoints"][0].__setitem__("holdtime", 1), "waypoints[0].holdtime"),
    ],
)
def test_bad_plan_names_the_field(mutate, field):
    data = copy.deepcopy(_plan_a())
    mutate(data)
    with pytest.raises(ConfigError) as err:
        plan_from_dict(data, "plan.yaml")
    assert err.value.field == field
    assert field in str(err.value)


def test_malformed_yaml_and_missing_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("waypoints: [ {position: [0, 0, 1], hold: 1}\n")
    with pytest.raises(ConfigError, match="malformed YAML"):
        load_plan(bad)
    with pytest.raises(ConfigError, match="no such plan file"):
        load_plan(tmp_path / "nope.yaml")


def test_user_plan_round_trips(tmp_path):
    p = tmp_path / "mine.yaml"
    p.write_text(yaml.safe_dump({"name": "mine", "waypoints": [
        {"position": [0, 0, 1], "hold": 2}]}))
    plan = load_plan(p)
    assert plan.name == "mine" and plan.waypoints[0].hold == 2.0
    assert plan_from_dict(plan.to_dict()).waypoints == plan.waypoints
