"""Sweep/tune specs: bad input is refused before anything flies, naming the spec."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from crazyflie_sil.errors import ConfigError
from crazyflie_sil.tuning import add_sweep_parser, add_tune_parser
from crazyflie_sil.tuning.spec import (
    grid_points,
    parse_bounds,
    parse_grid,
    parse_params,
    parse_seeds,
    random_points,
)
from crazyflie_sil.tuning.tune import cflib_lines, default_bounds


def _cli(argv):
    parser = argparse.ArgumentParser(prog="crazyflie-sil")
    sub = parser.add_subparsers(dest="command", required=True)
    add_sweep_parser(sub)
    add_tune_parser(sub)
    args = parser.parse_args(argv)
    return args.func(args)


@pytest.mark.parametrize(("spec", "message"), [
    ("posCtlPid.xKq=1.5:3.5:9", "unknown parameter"),          # typo in the name
    ("posCtlPid.xKp=3.5:1.5:9", "empty range"),                # stop < start
    ("posCtlPid.xKp=2:2:4", "empty range"),                    # nothing to sweep
    ("posCtlPid.xKp=1.5:3.5:0", "count must be >= 1"),
    ("posCtlPid.xKp=1.5:3.5:-2", "count must be >= 1"),
    ("posCtlPid.xKp=a:3.5:9", "start 'a' is not a number"),
    ("posCtlPid.xKp=1.5:b:9", "stop 'b' is not a number"),
    ("posCtlPid.xKp=1.5:3.5:x", "count 'x' is not an integer"),
    ("posCtlPid.xKp=1.5:inf:9", "must be finite"),
    ("posCtlPid.xKp=1.5:3.5", "START:STOP:COUNT"),             # no count without --random
    ("posCtlPid.xKp", "START:STOP:COUNT"),
    ("=1:2:3", "missing parameter name"),
    ("posCtlPid.thrustBase=30000:40000:4", "integer"),          # 33333.3 is not a uint16
    ("posCtlPid.xVelMax=0.5:1:2", "exists only in firmware 2026.08"),
])
def test_bad_grid_spec_names_it(spec, message):
    with pytest.raises(ConfigError) as err:
        parse_grid([spec], "2021.06")
    text = str(err.value)
    assert spec in text and message in text


def test_duplicate_and_empty_grids():
    with pytest.raises(ConfigError, match="swept twice"):
        parse_grid(["posCtlPid.xKp=1:2:3", "posCtlPid.xKp=2:3:2"], "2021.06")
    with pytest.raises(ConfigError, match="--grid"):
        parse_grid([], "2021.06")


def test_bad_grid_fails_the_sweep_command_before_flying(tmp_path):
    out = tmp_path / "sw"
    with pytest.raises(ConfigError, match=r"posCtlPid\.zKq=1:2:3.*unknown parameter"):
        _cli(["sweep", "--plan", "A", "--grid", "posCtlPid.xKp=1:2:3", "posCtlPid.zKq=1:2:3",
              "--out", str(out)])
    assert not out.exists()
    with pytest.raises(ConfigError, match="--seeds"):
        _cli(["sweep", "--grid", "posCtlPid.xKp=1:2:3", "--seeds", "3-1", "--out", str(out)])
    with pytest.raises(ConfigError, match="--params posCtlPid.xKq"):
        _cli(["tune", "--params", "posCtlPid.xKp,posCtlPid.xKq", "--out", str(out)])
    with pytest.raises(ConfigError, match="empty range"):
        _cli(["tune", "--bounds", "posCtlPid.xKp=3:1", "--out", str(out)])


def test_grid_and_random_points():
    specs = parse_grid(["posCtlPid.xKp=1.5:3.5:9", "posCtlPid.zKp=2:3:3"], "2021.06")
    pts = grid_points(specs)
    assert len(pts) == 27 and pts[0] == {"posCtlPid.xKp": 1.5, "posCtlPid.zKp": 2.0}
    assert pts[-1] == {"posCtlPid.xKp": 3.5, "posCtlPid.zKp": 3.0}
    assert np.allclose(sorted({p["posCtlPid.xKp"] for p in pts}), np.linspace(1.5, 3.5, 9))
    specs = parse_grid(["posCtlPid.xKp=1.5:3.5", "posCtlPid.thrustBase=30000:40000"],
                       "2021.06", allow_no_count=True)
    pts = random_points(specs, 20, 0, "2021.06")
    assert len(pts) == 20 and all(1.5 <= p["posCtlPid.xKp"] <= 3.5 for p in pts)
    assert all(p["posCtlPid.thrustBase"] == int(p["posCtlPid.thrustBase"]) for p in pts)
    assert pts == random_points(specs, 20, 0, "2021.06")


def test_seeds_params_bounds_and_cflib():
    assert parse_seeds("0,1,5-7") == [0, 1, 5, 6, 7]
    for bad in ("a", "1,1", "", "-3"):
        with pytest.raises(ConfigError, match="--seeds"):
            parse_seeds(bad)
    assert parse_params("posCtlPid.xKp, posCtlPid.yKd", "2021.06") == ["posCtlPid.xKp",
                                                                       "posCtlPid.yKd"]
    assert parse_bounds(["posCtlPid.xKp=1:3"], "2021.06") == {"posCtlPid.xKp": (1.0, 3.0)}
    assert default_bounds("posCtlPid.xKd", -0.05) == (-0.3, 0.6)
    assert default_bounds("velCtlPid.vxKp", 25.0) == (6.25, 75.0)
    lo, hi = default_bounds("posCtlPid.zKp", 7.0)
    assert lo <= 7.0 <= hi
    assert cflib_lines({"posCtlPid.xKp": 2.71, "posCtlPid.xKd": -0.05}) == [
        "cf.param.set_value('posCtlPid.xKp', '2.71')",
        "cf.param.set_value('posCtlPid.xKd', '-0.05')"]
