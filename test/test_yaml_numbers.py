"""Numbers in scientific notation without a dot (``1e6``, ``5e-2``) are numbers wherever a
user writes them: ``--set`` values, plan files and profiles (YAML 1.2's float syntax)."""

from __future__ import annotations

import pytest

from crazyflie_sil import yamlio
from crazyflie_sil.config import load_config, parse_overrides
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.paths import profile_path


@pytest.mark.parametrize(("text", "value"), [
    ("1e6", 1e6), ("5e-2", 0.05), ("-1e-7", -1e-7), ("+3E5", 3e5), ("1.0e+6", 1e6),
    (".5e1", 5.0), ("12", 12), ("0.5", 0.5), ("1_000", 1000)])
def test_numbers_are_numbers(text, value):
    got = yamlio.load(text)
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize("text", ["1e", "e5", "1e6x", "abc"])
def test_words_stay_words(text):
    assert yamlio.load(text) == text


def test_set_value_in_scientific_notation_is_used():
    cfg = load_config("lab4", None, 0, parse_overrides(["pid_rate.roll_kp=1e3",
                                                        "vehicle.mass=3e-2"]))
    assert cfg.firmware_params["pid_rate.roll_kp"] == 1000.0 and cfg.vehicle.mass == 0.03
    with pytest.raises(ConfigError, match="vehicle.mass"):  # still checked: a word is not
        load_config("lab4", None, 0, parse_overrides(["vehicle.mass=3e"]))


def test_plan_and_profile_values_in_scientific_notation(tmp_path):
    plan = tmp_path / "p.yaml"
    plan.write_text("name: p\ntolerance: 5e-2\ntimeout: 3e1\n"
                    "waypoints:\n  - {position: [0, 0, 5e-1], hold: 1e0}\n")
    p = load_plan(plan)
    assert (p.tolerance, p.timeout, p.waypoints[0].position[2]) == (0.05, 30.0, 0.5)
    profile = tmp_path / "prof.yaml"
    profile.write_text(profile_path("lab4").read_text().replace("ixx: 2.965e-5", "ixx: 3e-5"))
    assert load_config(str(profile)).vehicle.ixx == 3e-5


def test_run_records_are_json_that_yaml_readers_read_alike():
    """A bag's run record is written as JSON (fast to load back) that PyYAML (YAML 1.1) and
    YAML 1.2 readers parse to the same values: exponent floats keep a dot."""
    import json

    import yaml

    data = {"run": {"rotor_drag": [-9.1785e-07, -1.0311e-06], "big": 1e20, "n": 3,
                    "ok": True, "none": None, "text": "a: b # c\nd é"},
            "plan": {"waypoints": [{"position": [0.0, 1.0, 0.5], "hold": 0.5}] * 3},
            "empty": {}, "nested": [[]]}
    text = yamlio.dump_record(data)
    assert json.loads(text) == data
    assert yaml.safe_load(text) == data and yamlio.load(text) == data
    assert "1.0e+20" in text and "\n" in text  # readable: a key a line near the top
    assert yamlio.load_record(text) == data
    block = yamlio.dump({"status": "complete", "t": 1.5})
    assert yamlio.load_record(block) == {"status": "complete", "t": 1.5}  # older bags


def test_run_records_with_values_json_lacks_fall_back_to_yaml():
    text = yamlio.dump_record({"x": float("inf"), "y": [float("nan")]})
    back = yamlio.load_record(text)
    assert back["x"] == float("inf") and back["y"][0] != back["y"][0]
