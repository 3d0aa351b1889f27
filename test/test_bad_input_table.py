"""A hundred bad inputs, one line each (issue 12): every mistake a user can make in a plan,
a profile, ``--set``, the command line, ``sweep``/``tune``, ``report`` and ``salvage`` ends
before anything flies with exit 2 and a one-line message naming the field or file — never a
traceback. Each case runs the command line in this process (milliseconds each)."""

from __future__ import annotations

from pathlib import Path

import pytest

from crazyflie_sil.cli import main
from crazyflie_sil.paths import profile_path

PLAN_OK = """name: t
tolerance: 0.05
timeout: 10.0
waypoints:
  - {position: [0.0, 0.0, 0.5], hold: 0.5}
"""


def _waypoint_plan(**replace: str) -> str:
    """PLAN_OK with one line replaced (key → new text of that line, "" drops it)."""
    lines = PLAN_OK.splitlines()
    for key, text in replace.items():
        lines = [text if ln.split(":")[0].strip() == key else ln for ln in lines]
    return "\n".join(ln for ln in lines if ln) + "\n"


def _wp(text: str) -> str:
    return PLAN_OK.replace("  - {position: [0.0, 0.0, 0.5], hold: 0.5}", text)


SEQ_OK = "name: s\ntimeout: 20.0\nsequence:\n  - takeoff: {height: 1.0, duration: 2.0}\n"


def _seq(steps: str) -> str:
    return "name: s\ntimeout: 20.0\nsequence:\n" + steps


PLANS: list[tuple[str, str | bytes, str]] = [  # id, plan file content, field named
    ("yaml", "waypoints: [", "plan"),
    ("binary", b"name: \xff\xfe\n", "plan"),
    ("deep", "name: " + "[" * 5000 + "]" * 5000 + "\n", "plan"),
    ("list", "- 1\n- 2\n", "plan"),
    ("no_waypoints", _waypoint_plan(waypoints=""), "waypoints"),
    ("empty_waypoints", PLAN_OK.replace("waypoints:\n  - {position: [0.0, 0.0, 0.5], "
                                        "hold: 0.5}\n", "waypoints: []\n"), "waypoints"),
    ("wp_not_mapping", _wp("  - 3"), "waypoints[0]"),
    ("wp_no_position", _wp("  - {hold: 0.5}"), "waypoints[0].position"),
    ("wp_position_len", _wp("  - {position: [0.0, 0.5], hold: 0.5}"), "waypoints[0].position"),
    ("wp_position_str", _wp("  - {position: [a, 0.0, 0.5], hold: 0.5}"),
     "waypoints[0].position"),
    ("wp_position_nan", _wp("  - {position: [.nan, 0.0, 0.5], hold: 0.5}"),
     "waypoints[0].position"),
    ("wp_hold_negative", _wp("  - {position: [0.0, 0.0, 0.5], hold: -1.0}"),
     "waypoints[0].hold"),
    ("wp_hold_str", _wp("  - {position: [0.0, 0.0, 0.5], hold: long}"), "waypoints[0].hold"),
    ("wp_unknown_key", _wp("  - {position: [0.0, 0.0, 0.5], hold: 0.5, speed: 1}"),
     "waypoints[0]"),
    ("unknown_key", PLAN_OK + "colour: red\n", "colour"),
    ("tolerance_zero", _waypoint_plan(tolerance="tolerance: 0.0"), "tolerance"),
    ("tolerance_str", _waypoint_plan(tolerance="tolerance: small"), "tolerance"),
    ("timeout_zero", _waypoint_plan(timeout="timeout: 0"), "timeout"),
    ("timeout_inf", _waypoint_plan(timeout="timeout: .inf"), "timeout"),
    ("yaw_str", PLAN_OK + "yaw_deg: north\n", "yaw_deg"),
    ("gains_unknown", PLAN_OK + "gains: {posCtlPid.xKpp: 2.0}\n", "posCtlPid.xKpp"),
    ("gains_range", PLAN_OK + "gains: {posCtlPid.xKp: 1.0e9}\n", "posCtlPid.xKp"),
    ("gains_str", PLAN_OK + "gains: {posCtlPid.xKp: fast}\n", "posCtlPid.xKp"),
    ("gains_not_mapping", PLAN_OK + "gains: [1, 2]\n", "gains"),
    ("wp_outside_box", _wp("  - {position: [50.0, 0.0, 0.5], hold: 0.5}"),
     "waypoints[0].position"),
    ("seq_unknown_step", _seq("  - hover: {height: 1.0}\n"), "sequence[0]"),
    ("seq_takeoff_duration", _seq("  - takeoff: {height: 1.0, duration: 0.0}\n"),
     "sequence[0].takeoff.duration"),
    ("seq_takeoff_height_str", _seq("  - takeoff: {height: high, duration: 2.0}\n"),
     "sequence[0].takeoff.height"),
    ("seq_takeoff_unknown_key", _seq("  - takeoff: {height: 1.0, duration: 2.0, speed: 1}\n"),
     "sequence[0].takeoff"),
    ("seq_go_to_len", SEQ_OK + "  - go_to: {position: [0.5, 0.0], duration: 2.0}\n",
     "sequence[1].go_to.position"),
    ("seq_wait_negative", SEQ_OK + "  - wait: -1.0\n", "sequence[1].wait"),
    ("seq_setpoints_type", SEQ_OK + "  - setpoints: {type: warp, rate: 10, duration: 1.0, "
     "values: [0, 0, 0, 1]}\n", "sequence[1].setpoints.type"),
    ("seq_setpoints_rate", SEQ_OK + "  - setpoints: {type: hover, rate: 0, duration: 1.0, "
     "values: [0, 0, 0, 1]}\n", "sequence[1].setpoints.rate"),
    ("seq_setpoints_values", SEQ_OK + "  - setpoints: {type: hover, rate: 10, duration: 1.0, "
     "values: [0, 0]}\n", "sequence[1].setpoints.values"),
    ("seq_piece_len", SEQ_OK + "  - upload_trajectory: {id: 1, pieces: [[1.0, 0, 0]]}\n",
     "sequence[1].upload_trajectory.pieces"),
    ("seq_start_unknown_id", SEQ_OK + "  - start_trajectory: {id: 4}\n",
     "sequence[1].start_trajectory.id"),
    ("seq_not_list", "name: s\ntimeout: 20.0\nsequence: {takeoff: 1}\n", "sequence"),
    ("seq_step_two_kinds", _seq("  - {wait: 1.0, stop: {}}\n"), "sequence[0]"),
    ("seq_step_not_mapping", _seq("  - 7\n"), "sequence[0]"),
    ("seq_too_long", SEQ_OK + "  - wait: 30.0\n", "timeout"),
]

PROFILE = profile_path("lab4").read_text()

PROFILES: list[tuple[str, str | bytes, str]] = [  # id, profile file content, field named
    ("unknown_section", PROFILE + "    sensng:\n      position_std: 0.0\n",
     "sensng.position_std"),
    ("vehicle_unknown", PROFILE.replace("      mass: 0.0286", "      mas: 0.0286"),
     "vehicle.mas"),
    ("mass_negative", PROFILE.replace("      mass: 0.0286", "      mass: -0.02"), "mass"),
    ("mass_str", PROFILE.replace("      mass: 0.0286", "      mass: heavy"), "vehicle.mass"),
    ("not_params_file", "vehicle: {mass: 0.03}\n", "ros__parameters"),
    ("not_yaml", "/**: {ros__parameters: [\n", "profile"),
    ("binary", b"\x00\xff\xfe", "profile"),
    ("dt", PROFILE.replace("      dt: 0.002", "      dt: 0.0013"), "vehicle.dt"),
    ("integrator", PROFILE.replace("integrator: euler", "integrator: magic"), "integrator"),
    ("variant", PROFILE.replace('firmware_variant: "2021.06"', 'firmware_variant: "1999.1"'),
     "firmware_variant"),
    ("rotor_drag_len", PROFILE.replace("rotor_drag: [0.0, 0.0, 0.0]", "rotor_drag: [0.0]"),
     "vehicle.rotor_drag"),
    ("firmware_name", PROFILE + "    posCtlPid:\n      xKpp: 2.0\n", "posCtlPid.xKpp"),
]

SETS: list[tuple[str, str, str]] = [  # id, --set item, field named
    ("unknown", "posCtlPid.xKpp=2.0", "posCtlPid.xKpp"),
    ("range", "pid_rate.roll_kp=2000000", "pid_rate.roll_kp"),
    ("limit_range", "posCtlPid.rpLimit=1e5", "posCtlPid.rpLimit"),
    ("limit_zero", "posCtlPid.rpLimit=0", "posCtlPid.rpLimit"),
    ("string", "posCtlPid.xKp=fast", "posCtlPid.xKp"),
    ("no_equals", "posCtlPid.xKp", "posCtlPid.xKp"),
    ("vehicle_unknown", "vehicle.mas=0.03", "vehicle.mas"),
    ("sensing_unknown", "sensing.noise=0", "sensing.noise"),
    ("other_variant", "posCtlPid.rLimit=15", "posCtlPid.rLimit"),
    ("thrust_base_fraction", "posCtlPid.thrustBase=36000.5", "posCtlPid.thrustBase"),
    ("idle_thrust_range", "powerDist.idleThrust=70000", "powerDist.idleThrust"),
    ("dt", "vehicle.dt=0.0015", "vehicle.dt"),
    ("mass_negative", "vehicle.mass=-1", "mass"),
    ("gyro_negative", "gyro_lpf_hz=-5", "gyro_lpf_hz"),
    ("gyro_nyquist", "gyro_lpf_hz=600", "gyro_lpf_hz"),
    ("std_negative", "sensing.position_std=-0.1", "sensing"),
    ("nan", "posCtlPid.xKp=.nan", "posCtlPid.xKp"),
    ("bool", "posCtlPid.xKp=true", "posCtlPid.xKp"),
]

FLY_ARGS: list[tuple[str, list[str], str]] = [  # id, fly arguments, field named
    ("rtf_negative", ["--fast", "--real-time-factor", "-1"], "--real-time-factor"),
    ("rtf_nan", ["--fast", "--real-time-factor", "nan"], "--real-time-factor"),
    ("timeout_negative", ["--fast", "--timeout", "-1"], "--timeout"),
    ("timeout_zero", ["--fast", "--timeout", "0"], "--timeout"),
    ("timeout_inf", ["--fast", "--timeout", "inf"], "--timeout"),
    ("domain_high", ["--domain", "300"], "--domain"),
    ("domain_negative", ["--domain", "-1"], "--domain"),
    ("seed_negative", ["--fast", "--seed", "-1"], "seed"),
    ("seed_huge", ["--fast", "--seed", str(2**32)], "seed"),
    ("firmware", ["--fast", "--firmware", "2020.02"], "firmware_variant"),
    ("profile_missing", ["--fast", "--profile", "lab9"], "profile"),
    ("plan_missing", ["--fast", "--plan", "no_such_plan.yaml"], "plan"),
    ("executor", ["--fast", "--executor", "single", "--dds", "local",
                  "--real-time-factor", "-2"], "--real-time-factor"),
]

SWEEP_TUNE: list[tuple[str, list[str], str]] = [  # id, arguments, field named
    ("grid_format", ["sweep", "--grid", "posCtlPid.xKp"], "--grid"),
    ("grid_unknown", ["sweep", "--grid", "posCtlPid.xKpp=1:2:3"], "posCtlPid.xKpp"),
    ("grid_empty", ["sweep", "--grid", "posCtlPid.xKp=2:1:3"], "--grid"),
    ("grid_count", ["sweep", "--grid", "posCtlPid.xKp=1:2:0"], "--grid"),
    ("grid_number", ["sweep", "--grid", "posCtlPid.xKp=a:2:3"], "--grid"),
    ("grid_twice", ["sweep", "--grid", "posCtlPid.xKp=1:2:2", "posCtlPid.xKp=1:2:2"],
     "--grid"),
    ("seeds_bad", ["sweep", "--grid", "posCtlPid.xKp=1:2:2", "--seeds", "x"], "--seeds"),
    ("seeds_twice", ["sweep", "--grid", "posCtlPid.xKp=1:2:2", "--seeds", "1,1"], "--seeds"),
    ("seeds_range", ["sweep", "--grid", "posCtlPid.xKp=1:2:2", "--seeds", "5-1"], "--seeds"),
    ("seeds_huge", ["sweep", "--grid", "posCtlPid.xKp=1:2:2", "--seeds", "0-100000000"],
     "--max-flights"),
    ("grid_huge", ["sweep", "--grid", "posCtlPid.xKp=1:2:1000", "posCtlPid.yKp=1:2:1000"],
     "--max-flights"),
    ("best_negative", ["sweep", "--grid", "posCtlPid.xKp=1:2:2", "--best", "-1"], "--best"),
    ("max_flights_zero", ["sweep", "--grid", "posCtlPid.xKp=1:2:2", "--max-flights", "0"],
     "--max-flights"),
    ("sweep_plan", ["sweep", "--grid", "posCtlPid.xKp=1:2:2", "--plan", "nope.yaml"], "plan"),
    ("tune_seeds", ["tune", "--params", "posCtlPid.xKp", "--seeds", "0"], "--seeds"),
    ("tune_params", ["tune", "--params", "posCtlPid.xKpp"], "posCtlPid.xKpp"),
    ("tune_bounds", ["tune", "--params", "posCtlPid.xKp", "--bounds", "posCtlPid.xKp=3"],
     "--bounds"),
    ("tune_bounds_empty", ["tune", "--params", "posCtlPid.xKp", "--bounds",
                           "posCtlPid.xKp=3:1"], "--bounds"),
    ("tune_bounds_other", ["tune", "--params", "posCtlPid.xKp", "--bounds",
                           "posCtlPid.yKp=1:3"], "--bounds"),
    ("tune_population", ["tune", "--params", "posCtlPid.xKp", "--population", "1"],
     "--population"),
    ("tune_population_4", ["tune", "--params", "posCtlPid.xKp,posCtlPid.yKp",
                           "--population", "4"], "--population"),
    ("tune_generations", ["tune", "--params", "posCtlPid.xKp", "--generations", "-1"],
     "--generations"),
    ("tune_cutoff", ["tune", "--params", "posCtlPid.xKp", "--cutoff", "0"], "--cutoff"),
    ("tune_huge", ["tune", "--params", "posCtlPid.xKp", "--seeds", "100000"],
     "--max-flights"),
]


def _check(argv: list[str], field: str, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(argv)
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err, err
    assert err.startswith("crazyflie-sil: error:"), err
    assert field in err, err
    assert err.count(f"{field}: {field}:") == 0, err  # the field named once


@pytest.mark.parametrize(("content", "field"), [c[1:] for c in PLANS],
                         ids=[c[0] for c in PLANS])
def test_bad_plan(tmp_path: Path, capsys: pytest.CaptureFixture[str], content: str | bytes,
                  field: str) -> None:
    plan = tmp_path / "plan.yaml"
    plan.write_bytes(content if isinstance(content, bytes) else content.encode())
    _check(["fly", "--fast", "--no-record", "--plan", str(plan)], field, capsys)


@pytest.mark.parametrize(("content", "field"), [c[1:] for c in PROFILES],
                         ids=[c[0] for c in PROFILES])
def test_bad_profile(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                     content: str | bytes, field: str) -> None:
    profile = tmp_path / "profile.yaml"
    profile.write_bytes(content if isinstance(content, bytes) else content.encode())
    _check(["fly", "--fast", "--no-record", "--profile", str(profile)], field, capsys)


@pytest.mark.parametrize(("item", "field"), [c[1:] for c in SETS], ids=[c[0] for c in SETS])
def test_bad_set(capsys: pytest.CaptureFixture[str], item: str, field: str) -> None:
    _check(["fly", "--fast", "--no-record", "--set", item], field, capsys)


@pytest.mark.parametrize(("args", "field"), [c[1:] for c in FLY_ARGS],
                         ids=[c[0] for c in FLY_ARGS])
def test_bad_fly_argument(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                          args: list[str], field: str) -> None:
    _check(["fly", "--no-record", *args], field, capsys)


@pytest.mark.parametrize(("args", "field"), [c[1:] for c in SWEEP_TUNE],
                         ids=[c[0] for c in SWEEP_TUNE])
def test_bad_sweep_or_tune(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                           args: list[str], field: str) -> None:
    _check([*args, "--out", str(tmp_path / "o")], field, capsys)
    assert not (tmp_path / "o").exists()  # refused before a run directory was made


def _files(tmp_path: Path) -> dict[str, Path]:
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    csv_binary = tmp_path / "binary.csv"
    csv_binary.write_bytes(b"\x00\xff\xfe\x01")
    csv_columns = tmp_path / "columns.csv"
    csv_columns.write_text("time,x,y\n0,0,0\n")
    csv_text = tmp_path / "text.csv"
    csv_text.write_text("t,x,y,z\n0,0,0,zero\n")
    return {"file": blocker, "binary": csv_binary, "columns": csv_columns, "text": csv_text}


OTHERS: list[tuple[str, list[str], str]] = [  # id, arguments ({name} = a file above)
    ("out_file", ["fly", "--fast", "--out", "{file}"], "--out"),
    ("out_under_file", ["fly", "--fast", "--out", "{file}/run"], "--out"),
    ("report_missing", ["report", "no_such_bag"], "BAG"),
    ("report_compare_missing", ["report", "{bag}", "--compare", "none.csv"], "--compare"),
    ("report_compare_binary", ["report", "{bag}", "--compare", "{binary}"], "--compare"),
    ("report_compare_columns", ["report", "{bag}", "--compare", "{columns}"], "z"),
    ("report_compare_text", ["report", "{bag}", "--compare", "{text}"], "z"),
    ("salvage_missing", ["salvage", "no_such_bag"], "BAG"),
    ("salvage_onto_bag", ["salvage", "{bag}", "--out", "{bag}"], "--out"),
]


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    from crazyflie_sil.config import load_config
    from crazyflie_sil.flight.plan import load_plan
    from crazyflie_sil.sim.fast import run_fast

    plan = load_plan("B")
    out = tmp_path_factory.mktemp("bag") / "bag"
    run_fast(load_config("lab4", None, 0, None, plan.gains), plan, out, engine="reference")
    return out


@pytest.mark.parametrize(("args", "field"), [c[1:] for c in OTHERS],
                         ids=[c[0] for c in OTHERS])
def test_bad_path_or_file(tmp_path: Path, capsys: pytest.CaptureFixture[str], bag: Path,
                          args: list[str], field: str) -> None:
    names = {**{k: str(v) for k, v in _files(tmp_path).items()}, "bag": str(bag)}
    argv = [a.format(**names) for a in args]
    if argv[0] == "report":
        argv += ["--out", str(tmp_path / "r")]
    _check(argv, field, capsys)


def test_the_table_has_a_hundred_cases() -> None:
    assert len(PLANS) + len(PROFILES) + len(SETS) + len(FLY_ARGS) + len(SWEEP_TUNE) \
        + len(OTHERS) >= 100
