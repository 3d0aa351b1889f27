"""Profiles and overrides: every value traced to a file, every bad value refused by name."""

from __future__ import annotations

import pytest

from crazyflie_sil.config import load_config, parse_overrides
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.paths import profile_path


def test_lab4_profile_is_the_report():
    cfg = load_config("lab4")
    v = cfg.vehicle
    assert cfg.firmware_variant == "2021.06"
    assert (v.mass, v.ixx, v.iyy, v.izz) == (0.0286, 2.965e-5, 2.990e-5, 5.948e-5)
    assert (v.ct, v.cp, v.rho, v.prop_diameter, v.arm_lever) == (0.15, 0.10, 1.225, 0.045, 0.046)
    assert v.integrator == "euler" and v.motor_ramp_time == 0.18
    assert cfg.sensing.rate_std_deg_s == 3.0


def test_sysid_profile_and_every_value_has_a_source_comment():
    cfg = load_config("sysid")
    assert cfg.firmware_variant == "2026.08" and cfg.vehicle.integrator == "rk4"
    assert cfg.vehicle.arm_lever == 0.0325 and cfg.vehicle.ixx == 1.657e-5
    for name in ("lab4", "sysid"):
        for line in profile_path(name).read_text().splitlines():
            s = line.strip()
            if ":" in s and not s.startswith("#") and not s.endswith(":"):
                assert "#" in s, f"{name}: no source comment on {line!r}"


def test_precedence_plan_gains_then_overrides():
    cfg = load_config("lab4", seed=3, plan_gains={"posCtlPid.xKp": 2.2},
                      overrides=parse_overrides(["posCtlPid.xKp=2.9", "vehicle.mass=0.03",
                                                 "sensing.rate_std_deg_s=0"]))
    assert cfg.firmware_params["posCtlPid.xKp"] == 2.9
    assert cfg.vehicle.mass == 0.03 and cfg.sensing.rate_std_deg_s == 0.0 and cfg.seed == 3


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"profile": "lab5"}, "profile"),
        ({"firmware_variant": "2019.01"}, "firmware_variant"),
        ({"overrides": {"vehicle.mas": 0.03}}, "vehicle.mas"),
        ({"overrides": {"vehicle.mass": -1.0}}, "mass"),
        ({"overrides": {"vehicle.integrator": "verlet"}}, "integrator"),
        ({"overrides": {"sensing.position_std": "big"}}, "sensing.position_std"),
        ({"overrides": {"posCtlPid.xKq": 1.0}}, "posCtlPid.xKq"),
        ({"overrides": {"posCtlPid.xKp": float("nan")}}, "posCtlPid.xKp"),
        ({"seed": -4}, "seed"),
    ],
)
def test_bad_config_names_the_field(kwargs, field):
    with pytest.raises((ConfigError, ValueError)) as err:
        load_config(**kwargs)
    assert field in str(err.value)


def test_malformed_override_and_profile_file(tmp_path):
    with pytest.raises(ConfigError, match="name=value"):
        parse_overrides(["posCtlPid.xKp"])
    bad = tmp_path / "p.yaml"
    bad.write_text("vehicle: {mass: 1}\n")
    with pytest.raises(ConfigError, match="ros__parameters"):
        load_config(str(bad))


def test_a_mistyped_profile_section_or_name_is_refused(tmp_path) -> None:
    """A section spelled ``sensng:`` flew with the default noise; now it names itself."""
    for body, field, hint in (("sensng:\n      position_std: 0.0", "sensng.position_std",
                               "sensing.position_std"),
                              ("vehicle:\n      mas: 0.03", "vehicle.mas", "vehicle.mass"),
                              ("posCtlPid:\n      xKpp: 2.0", "posCtlPid.xKpp",
                               "posCtlPid.xKp")):
        path = tmp_path / "p.yaml"
        path.write_text(f"/**:\n  ros__parameters:\n    {body}\n")
        with pytest.raises(ConfigError, match=f"did you mean {hint}") as info:
            load_config(str(path))
        assert info.value.field == field


def test_firmware_parameters_in_a_profile_apply_in_every_mode(tmp_path) -> None:
    """ROS hands a profile's posCtlPid.* to the nodes; the fast path takes them too."""
    path = tmp_path / "p.yaml"
    path.write_text(profile_path("lab4").read_text()
                    + "    posCtlPid:\n      xKp: 2.5\n")
    assert load_config(str(path)).firmware_params["posCtlPid.xKp"] == 2.5
    assert load_config(str(path), overrides={"posCtlPid.xKp": 3.0}).firmware_params[
        "posCtlPid.xKp"] == 3.0
