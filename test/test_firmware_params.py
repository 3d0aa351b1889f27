"""The firmware parameter tree (firmware.md §4): names, defaults, validation messages."""

from __future__ import annotations

import math

import pytest

from crazyflie_sil.firmware import VARIANTS, FirmwareController, default_params, validate_params


def test_variants() -> None:
    assert VARIANTS == ("2021.06", "2026.08")


def test_defaults_match_firmware_table() -> None:
    for v in VARIANTS:
        p = default_params(v)
        assert (p["posCtlPid.xKp"], p["posCtlPid.xKi"], p["posCtlPid.xKd"]) == (2.0, 0.0, 0.0)
        assert (p["posCtlPid.zKp"], p["posCtlPid.zKi"], p["posCtlPid.zKd"]) == (2.0, 0.5, 0.0)
        assert (p["velCtlPid.vxKp"], p["velCtlPid.vxKi"], p["velCtlPid.vxKd"]) == (25, 1, 0)
        assert (p["velCtlPid.vzKp"], p["velCtlPid.vzKi"], p["velCtlPid.vzKd"]) == (25, 15, 0)
        assert (p["pid_attitude.roll_kp"], p["pid_attitude.roll_ki"]) == (6.0, 3.0)
        assert (p["pid_attitude.yaw_kp"], p["pid_attitude.yaw_ki"],
                p["pid_attitude.yaw_kd"]) == (6.0, 1.0, 0.35)
        assert (p["pid_rate.pitch_kp"], p["pid_rate.pitch_ki"],
                p["pid_rate.pitch_kd"]) == (250.0, 500.0, 2.5)
        assert (p["pid_rate.yaw_kp"], p["pid_rate.yaw_ki"], p["pid_rate.yaw_kd"]) == \
            (120.0, 16.7, 0.0)
        assert p["posCtlPid.thrustBase"] == 36000 and p["posCtlPid.thrustMin"] == 20000
        assert p["posCtlPid.zVelMax"] == 1.0
        assert p["powerDist.idleThrust"] == 0
        assert all(isinstance(x, float) for x in p.values())


def test_variant_specific_names() -> None:
    old = default_params("2021.06")
    new = default_params("2026.08")
    assert old["posCtlPid.rpLimit"] == 20.0 and old["posCtlPid.xyVelMax"] == 1.0
    assert "posCtlPid.rLimit" not in old and "posCtlPid.xKff" not in old
    assert new["posCtlPid.rLimit"] == new["posCtlPid.pLimit"] == 20.0
    assert new["posCtlPid.xVelMax"] == new["posCtlPid.yVelMax"] == 1.0
    assert "posCtlPid.rpLimit" not in new and "posCtlPid.xyVelMax" not in new
    for name in ("posCtlPid.xKff", "posCtlPid.zKff", "velCtlPid.vxKff", "velCtlPid.vzKff",
                 "pid_attitude.roll_kff", "pid_attitude.yaw_kff", "pid_rate.pitch_kff"):
        assert new[name] == 0.0
    assert new["pid_attitude.yawMaxDelta"] == 0.0 and "pid_attitude.yawMaxDelta" not in old
    # 12 kff, rLimit/pLimit/x/yVelMax vs rp/xy, yawMaxDelta
    assert len(new) == len(old) + 12 + 2 + 1


def test_default_params_returns_a_copy() -> None:
    p = default_params("2026.08")
    p["posCtlPid.xKp"] = 99.0
    assert default_params("2026.08")["posCtlPid.xKp"] == 2.0


def test_validate_returns_only_given_names_as_float() -> None:
    out = validate_params("2021.06", {"posCtlPid.xKp": 2, "posCtlPid.xKd": -0.05})
    assert out == {"posCtlPid.xKp": 2.0, "posCtlPid.xKd": -0.05}
    assert isinstance(out["posCtlPid.xKp"], float)
    assert validate_params("2026.08", None) == {}
    assert validate_params("2026.08", {"posCtlPid.thrustBase": 38000.0}) == \
        {"posCtlPid.thrustBase": 38000.0}


def _field(exc: pytest.ExceptionInfo[ValueError]) -> str:
    # The convention crazyflie_sil.config relies on: "<name>: <problem>".
    return str(exc.value).split(":")[0].strip("'\" ")


def test_unknown_name_names_it_and_suggests_closest() -> None:
    with pytest.raises(ValueError) as exc:
        validate_params("2026.08", {"posCtlPid.xKq": 1.0})
    assert _field(exc) == "posCtlPid.xKq"
    assert "'posCtlPid.xKp'" in str(exc.value)
    with pytest.raises(ValueError) as exc:
        validate_params("2021.06", {"pid_rate.rol_kd": 1.0})
    assert "'pid_rate.roll_kd'" in str(exc.value)


def test_name_of_the_other_variant_is_explained() -> None:
    with pytest.raises(ValueError) as exc:
        validate_params("2026.08", {"posCtlPid.rpLimit": 20.0})
    assert _field(exc) == "posCtlPid.rpLimit"
    assert "2021.06" in str(exc.value)
    with pytest.raises(ValueError) as exc:
        validate_params("2021.06", {"pid_rate.roll_kff": 0.1})
    assert "2026.08" in str(exc.value)


@pytest.mark.parametrize("value", ["2.2", None, True, [1.0], float("nan"), float("inf"),
                                   -math.inf])
def test_non_numeric_or_non_finite_value(value: object) -> None:
    with pytest.raises(ValueError) as exc:
        validate_params("2026.08", {"velCtlPid.vzKi": value})
    assert _field(exc) == "velCtlPid.vzKi"


@pytest.mark.parametrize(("name", "value"), [
    ("posCtlPid.thrustBase", 70000), ("posCtlPid.thrustBase", -1),
    ("posCtlPid.thrustBase", 36000.5), ("posCtlPid.thrustMin", 65536),
    ("posCtlPid.rLimit", 0.0), ("posCtlPid.pLimit", -5.0), ("posCtlPid.xVelMax", 0.0),
    ("posCtlPid.zVelMax", -1.0), ("powerDist.idleThrust", 70000),
])
def test_out_of_range(name: str, value: float) -> None:
    with pytest.raises(ValueError) as exc:
        validate_params("2026.08", {name: value})
    assert _field(exc) == name


def test_out_of_range_2021_limits() -> None:
    for name in ("posCtlPid.rpLimit", "posCtlPid.xyVelMax"):
        with pytest.raises(ValueError) as exc:
            validate_params("2021.06", {name: 0})
        assert _field(exc) == name


def test_negative_gains_are_allowed() -> None:
    # plan A (report Table 5) uses kd = −0.05 on x/y
    assert validate_params("2021.06", {"posCtlPid.xKd": -0.05}) == {"posCtlPid.xKd": -0.05}


def test_unknown_variant_names_it() -> None:
    for call in (lambda: default_params("2022.01"), lambda: validate_params("2022.01", {}),
                 lambda: FirmwareController(variant="2022.01")):
        with pytest.raises(ValueError, match="2022.01"):
            call()


def test_controller_params_full_tree_and_read_only() -> None:
    fc = FirmwareController(variant="2026.08", params={"posCtlPid.xKp": 2.2})
    p = fc.params
    assert p["posCtlPid.xKp"] == 2.2
    assert set(p) == set(default_params("2026.08"))
    p["posCtlPid.xKp"] = 5.0
    assert fc.params["posCtlPid.xKp"] == 2.2
    with pytest.raises(AttributeError):
        fc.params = {}  # type: ignore[misc]
    with pytest.raises(ValueError, match="posCtlPid.yKq"):
        FirmwareController(variant="2021.06", params={"posCtlPid.yKq": 1.0})


def test_gyro_lpf_option_validated() -> None:
    with pytest.raises(ValueError, match="gyro_lpf_hz"):
        FirmwareController(gyro_lpf_hz=-1.0)
    with pytest.raises(ValueError, match="gyro_lpf_hz"):
        FirmwareController(gyro_lpf_hz=600.0)
    assert FirmwareController(gyro_lpf_hz=0).gyro_lpf_hz == 0.0
