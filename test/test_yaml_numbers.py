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
