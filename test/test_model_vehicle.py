"""VehicleParams: defaults are the report's lab4 values, validation names the bad field, and
the shipped profiles build it by field name (the config loader's contract)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest
import yaml

from crazyflie_sil.model import VehicleParams

PROFILES = Path(__file__).resolve().parents[1] / "config" / "profiles"

POSITIVE = (
    "mass", "ixx", "iyy", "izz", "gravity", "ct", "cp", "rho", "prop_diameter",
    "arm_lever", "kappa", "dt", "bbox_xy", "bbox_z",
)


def test_defaults_are_lab4_report_values() -> None:
    p = VehicleParams()
    assert p.mass == pytest.approx(0.0286)
    assert (p.ixx, p.iyy, p.izz) == pytest.approx((2.965e-5, 2.990e-5, 5.948e-5))
    assert p.rpm_poly == (1.280e-10, -1.513e-5, 0.8267, 874.0)
    assert (p.ct, p.cp, p.rho, p.prop_diameter) == (0.15, 0.10, 1.225, 0.045)
    assert p.motor_ramp_time == 0.18 and p.integrator == "euler" and p.dt == 0.002


def test_rpm_max_is_cubic_at_full_pwm() -> None:
    c3, c2, c1, c0 = VehicleParams().rpm_poly
    x = 65535.0
    assert VehicleParams().rpm_max == pytest.approx(c3 * x**3 + c2 * x**2 + c1 * x + c0)
    assert 26_000 < VehicleParams().rpm_max < 26_200


@pytest.mark.parametrize("name", POSITIVE)
@pytest.mark.parametrize("bad", [0.0, -1.0])
def test_non_positive_physical_field_names_field(name: str, bad: float) -> None:
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        VehicleParams(**{name: bad})


@pytest.mark.parametrize("name", ["motor_ramp_time", "motor_lag_tau"])
def test_time_constants_allow_zero_reject_negative(name: str) -> None:
    VehicleParams(**{name: 0.0})
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        VehicleParams(**{name: -0.01})


@pytest.mark.parametrize(
    ("name", "bad"),
    [("integrator", "rk45"), ("integrator", "Euler"), ("yaw_torque", "ct"), ("yaw_torque", 1)],
)
def test_unknown_strings_name_field(name: str, bad: object) -> None:
    with pytest.raises(ValueError, match=rf"^{name}\b"):
        VehicleParams(**{name: bad})


@pytest.mark.parametrize(
    "bad",
    [
        (1.0, 2.0, 3.0),                       # wrong length
        "abcd",                                # a string is not coefficients
        (0.0, 0.0, -1.0, 874.0),               # decreasing
        (0.0, 0.0, 1.0, -5.0),                 # negative RPM at PWM 0
        (0.0, float("nan"), 1.0, 0.0),         # non-finite
        (-1e-9, 0.0, 0.0, 0.0),                # decreasing (cubic) and RPM_max < 0
    ],
)
def test_bad_rpm_poly_names_field(bad: object) -> None:
    with pytest.raises(ValueError, match=r"^rpm_poly"):
        VehicleParams(rpm_poly=bad)  # type: ignore[arg-type]


@pytest.mark.parametrize("bad", ["0.03", None, True, float("inf"), float("nan")])
def test_non_numbers_name_field(bad: object) -> None:
    with pytest.raises(ValueError, match=r"^mass\b"):
        VehicleParams(mass=bad)  # type: ignore[arg-type]


def test_yaml_types_are_coerced_and_frozen() -> None:
    p = VehicleParams(rpm_poly=[0, 0, 1, 0], bbox_xy=5)  # type: ignore[arg-type]
    assert p.rpm_poly == (0.0, 0.0, 1.0, 0.0) and isinstance(p.rpm_poly, tuple)
    assert isinstance(p.bbox_xy, float)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.mass = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("profile", ["lab4", "sysid"])
def test_shipped_profiles_build_params_by_field_name(profile: str) -> None:
    path = PROFILES / f"{profile}.yaml"
    if not path.exists():
        pytest.skip(f"{path} not present")
    doc = yaml.safe_load(path.read_text())
    vehicle = doc["/**"]["ros__parameters"]["vehicle"]
    assert set(vehicle) == {f.name for f in dataclasses.fields(VehicleParams)}
    p = VehicleParams(**vehicle)
    assert p.integrator in ("euler", "rk4")
