"""``crazyflie-sil fly --fast``: result printed, bag written; bad input refused before flying."""

from __future__ import annotations

import json

import pytest
import yaml

from crazyflie_sil.cli import main
from crazyflie_sil.paths import plan_path


def _plan_file(tmp_path, mutate):
    data = yaml.safe_load(plan_path("A").read_text())
    mutate(data)
    p = tmp_path / "plan.yaml"
    p.write_text(yaml.safe_dump(data))
    return str(p)


@pytest.mark.slow
def test_fly_fast_plan_b_prints_summary_and_writes_bag(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["fly", "--plan", "B", "--fast", "--seed", "2", "--out", str(out)])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "status: complete" in text and "flight time:" in text and "waypoint 5" in text
    assert f"bag: {out / 'bag'}" in text
    assert (out / "bag" / "metadata.yaml").is_file()
    assert json.loads((out / "summary.json").read_text())["status"] == "complete"


@pytest.mark.parametrize(
    ("args", "field"),
    [
        (lambda t: ["--plan", _plan_file(t, lambda d: d["waypoints"][1]["position"].__setitem__(
            0, float("nan")))], "waypoints[1].position[0]"),
        (lambda t: ["--plan", _plan_file(t, lambda d: d["waypoints"][0].pop("position"))],
         "waypoints[0].position"),
        (lambda t: ["--plan", _plan_file(t, lambda d: d["waypoints"][4].__setitem__(
            "hold", -0.5))], "waypoints[4].hold"),
        (lambda t: ["--profile", "lab9"], "profile"),
        (lambda t: ["--set", "posCtlPid.xKpp=2.0"], "posCtlPid.xKpp"),
        (lambda t: ["--set", "vehicle.mass=-0.1"], "mass"),
        (lambda t: ["--firmware", "2020.02"], "firmware_variant"),
        # one validation in every mode (issue 12, item 5): --fast refuses what the graph does
        (lambda t: ["--set", "pid_rate.roll_kp=2000000"], "pid_rate.roll_kp"),
        (lambda t: ["--set", "posCtlPid.rpLimit=1e5"], "posCtlPid.rpLimit"),
        (lambda t: ["--real-time-factor", "-1"], "--real-time-factor"),
        (lambda t: ["--real-time-factor", "nan"], "--real-time-factor"),
        (lambda t: ["--timeout", "-1"], "--timeout"),
    ],
)
def test_bad_input_fails_before_flying_naming_the_field(tmp_path, capsys, args, field):
    out = tmp_path / "run"
    code = main(["fly", "--fast", "--out", str(out), *args(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2
    assert field in err, err
    assert err.count(f"{field}:") <= 1, err  # the field named once, not twice
    assert not out.exists()  # nothing flew, nothing was written


@pytest.mark.parametrize("where", ["file", "under_a_file"])
def test_an_unusable_out_is_one_line_naming_it(tmp_path, capsys, where):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    out = blocker if where == "file" else blocker / "run"
    assert main(["fly", "--fast", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.graph
@pytest.mark.parametrize("name", ["g run #1", "a: b"])
def test_out_with_yaml_characters_records_where_it_says(tmp_path, capfd, name):
    """The bag directory reaches the recorder through the params file: a ``#`` or ``: `` in
    it no longer cuts the path or kills the node."""
    out = tmp_path / name
    code = main(["fly", "--inprocess", "--plan", "B", "--no-report", "--out", str(out)])
    text = capfd.readouterr().out  # (capfd: the EventsExecutor's faulthandler needs an fd)
    assert code == 0, text
    assert (out / "bag" / "metadata.yaml").is_file()
    assert f"bag: {out / 'bag'}" in text


def _deep_plan(t):
    nested = "x"
    for _ in range(20000):
        nested = "{a: " + nested + "}"
    path = t / "deep.yaml"
    path.write_text("name: " + nested + "\n")
    return path


@pytest.mark.parametrize(("argv", "field"), [
    (lambda t: ["fly", "--fast", "--plan", str(_write(t / "bin.yaml", b"name: \xff\xfe\n"))],
     "plan"),
    (lambda t: ["fly", "--fast", "--plan", str(_deep_plan(t))], "plan"),
    (lambda t: ["fly", "--fast", "--profile", str(_write(t / "p.yaml", b"\x00\xff"))],
     "profile"),
])
def test_unreadable_inputs_are_one_line_exit_2(tmp_path, capsys, argv, field):
    """A non-UTF-8 or absurdly nested file is a sentence naming it, not a traceback
    (issue 12, item 9)."""
    assert main(argv(tmp_path)) == 2
    err = capsys.readouterr().err
    assert f"{field}:" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) <= 3  # the YAML parser's own position lines


def _write(path, data: bytes):
    path.write_bytes(data)
    return path


@pytest.fixture(scope="module")
def small_bag(tmp_path_factory):
    from crazyflie_sil.config import load_config
    from crazyflie_sil.flight.plan import load_plan
    from crazyflie_sil.sim.fast import run_fast

    plan = load_plan("B")
    out = tmp_path_factory.mktemp("bag") / "bag"
    run_fast(load_config("lab4", None, 0, None, plan.gains), plan, out, engine="reference")
    return out


def test_binary_compare_csv_and_salvage_onto_a_bag_are_one_line(tmp_path, capsys, small_bag):
    binary = _write(tmp_path / "real.csv", b"\x00\xff\xfe\x01binary")
    assert main(["report", str(small_bag), "--compare", str(binary),
                 "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert "--compare" in err and "UTF-8" in err and "Traceback" not in err
    assert main(["salvage", str(small_bag), "--out", str(small_bag)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("crazyflie-sil: error: --out:") and "Traceback" not in err


@pytest.mark.slow  # a subprocess that imports the report's plotting
def test_a_closed_pipe_is_a_sentence_not_a_traceback(small_bag, tmp_path):
    """``crazyflie-sil report BAG | head -1``: the reader goes away after one line."""
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "crazyflie_sil.cli", "report",
                             str(small_bag), "--out", str(tmp_path / "r")],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.readline()
    proc.stdout.close()  # as head does after its line
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert "Traceback" not in err, err
    assert proc.returncode in (0, 2)  # 2 when a print met the closed pipe
    if proc.returncode == 2:
        assert "broken pipe" in err
