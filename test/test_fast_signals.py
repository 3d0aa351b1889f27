"""``fly --fast`` under SIGTERM and a double Ctrl-C (issue 12, item 3): the bag is closed and
readable, ``summary.json`` says ``interrupted``, the exit code is 143 / 130."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

from crazyflie_sil.interrupts import Interrupted, catch_interrupts, check, exit_code_for

LONG_PLAN = """\
name: long_hold
tolerance: 0.05
timeout: 4000.0
waypoints:
  - {position: [0.0, 0.0, 0.5], hold: 3900.0}
"""
"""About an hour of simulated hover: long enough, on either engine, for the signal to
arrive while the drone flies."""


def test_signals_are_recorded_and_raised_at_a_check() -> None:
    with pytest.raises(Interrupted) as info:
        with catch_interrupts() as received:
            os.kill(os.getpid(), signal.SIGTERM)
            os.kill(os.getpid(), signal.SIGINT)
            assert received == ["SIGTERM", "SIGINT"]  # recorded; nothing raised yet
            check()
    assert info.value.signame == "SIGTERM" and info.value.exit_code == 143
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    assert exit_code_for("SIGINT received") == 130


def test_a_signal_no_loop_saw_is_raised_at_the_end_of_the_block() -> None:
    with pytest.raises(Interrupted, match="SIGINT"):
        with catch_interrupts():
            os.kill(os.getpid(), signal.SIGINT)
    check()  # outside the block: nothing pending


def _fly_until_recording(tmp_path: Path, engine: str) -> tuple[subprocess.Popen, Path]:
    plan = tmp_path / "long.yaml"
    plan.write_text(LONG_PLAN)
    out = tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-m", "crazyflie_sil.cli", "fly", "--fast", "--engine", engine,
         "--plan", str(plan), "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    deadline = time.monotonic() + 120.0
    while not _written(out / "bag") > 100_000:  # chunks of the flight are in the file
        assert proc.poll() is None, proc.communicate()[0]
        assert time.monotonic() < deadline
        time.sleep(0.05)
    return proc, out


def _written(bag: Path) -> int:
    return sum(p.stat().st_size for p in bag.glob("*.mcap"))


def _check_interrupted(proc: subprocess.Popen, out: Path, code: int, signame: str) -> None:
    text = proc.communicate(timeout=120)[0]
    assert proc.returncode == code, text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted", summary
    assert signame in summary["reason"]
    assert summary["ticks"] > 1
    assert (out / "bag" / "metadata.yaml").is_file()
    with AnyReader([out / "bag"]) as reader:  # a closed bag: another tool reads it
        topics = {c.topic for c in reader.connections}
        assert "/cf1/ground_truth/odom" in topics and reader.message_count > 100
    assert not (out / "report").exists()


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["auto", "reference"])
def test_sigterm_closes_the_bag_and_writes_the_summary(tmp_path: Path, engine: str) -> None:
    proc, out = _fly_until_recording(tmp_path, engine)
    proc.send_signal(signal.SIGTERM)
    _check_interrupted(proc, out, 143, "SIGTERM")


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["auto", "reference"])
def test_two_sigints_50_ms_apart_still_close_the_bag(tmp_path: Path, engine: str) -> None:
    proc, out = _fly_until_recording(tmp_path, engine)
    proc.send_signal(signal.SIGINT)
    time.sleep(0.05)  # the second Ctrl-C of the issue, while the first one closes
    proc.send_signal(signal.SIGINT)
    _check_interrupted(proc, out, 130, "SIGINT")
