"""The status enum and the one end-of-flight rule (``flight/status.py``).

Why: every path names a flight's end with these values (bags, summary.json, messages, the
kernel's integer codes) and ends it by this rule, so the names must stay today's strings and
the rule must say the same thing the fast path, the nodes and the kernel do.
"""

from __future__ import annotations

import json

import yaml

from crazyflie_sil.batch import kernel as K
from crazyflie_sil.batch.compiled import _STATUS
from crazyflie_sil.flight.commander import Commander
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.flight.status import (
    FLIGHT_ENDS,
    FlightEnd,
    Status,
    end_of_flight,
    last_tick,
    run_status,
    status_of_cause,
)


def test_a_status_is_its_string_everywhere():
    assert Status.COMPLETE == "complete" and Status("timeout") is Status.TIMEOUT
    assert f"{Status.CRASHED}" == str(Status.CRASHED) == "crashed"
    assert json.dumps({"status": Status.INTERRUPTED}) == '{"status": "interrupted"}'
    assert {s.value for s in Status} >= {"waiting", "flying", "complete", "crashed", "timeout",
                                        "interrupted", "stalled", "aborted"}


def test_the_kernel_codes_are_the_enums():
    assert (K.WAITING, K.FLYING, K.COMPLETE, K.CRASHED, K.TIMEOUT) == (0, 1, 2, 3, 4)
    for code in (K.WAITING, K.FLYING, K.COMPLETE, K.CRASHED, K.TIMEOUT):
        assert Status.of_code(code).code == code
    assert Status.of_code(K.TIMEOUT) is Status.TIMEOUT
    assert _STATUS == {K.COMPLETE: "complete", K.CRASHED: "crashed", K.TIMEOUT: "timeout"}


def test_the_end_of_flight_rule():
    # after the controller: flying on, complete, or the plan's timeout on its last tick
    assert end_of_flight(29_999, 30_000, False, "", 60.0) is None
    assert end_of_flight(100, 30_000, True, "", 60.0) == FlightEnd(Status.COMPLETE, "")
    assert end_of_flight(30_000, 30_000, False, "", 60.0) == FlightEnd(
        Status.TIMEOUT, "plan not complete after timeout 60 s")
    # after the plant's step: only a crash ends it, with the plant's reason
    assert end_of_flight(29_999, 30_000, False, "tilt past 90 deg", 60.0) == FlightEnd(
        Status.CRASHED, "tilt past 90 deg")
    assert last_tick(60.0, 0.002) == 30_000 and last_tick(17.5, 0.001) == 17_500
    assert end_of_flight(1500, last_tick(3.0, 0.002), False, "", 3.0).reason == \
        "plan not complete after timeout 3 s"


def test_causes_and_run_statuses():
    assert status_of_cause("stalled") == "timeout"
    assert [status_of_cause(c) for c in FLIGHT_ENDS] == list(FLIGHT_ENDS)
    assert status_of_cause("interrupted") == "interrupted"
    assert status_of_cause("melted") == "melted"
    assert status_of_cause("melted", Status.TIMEOUT) == "timeout"
    assert run_status({"status": "complete"}, {"cause": "complete"}) == "complete"
    assert run_status(None, {"cause": "stalled"}) == "timeout"
    assert run_status(None, None) == "aborted"
    assert run_status({}, {}, Status.INTERRUPTED) == "interrupted"


def test_the_commanders_summary_holds_plain_strings():
    """A summary goes into YAML run records, which take plain strings only."""
    cmd = Commander(load_plan("A"), 0.002)
    cmd.end(10, "crashed")
    assert cmd.status is Status.CRASHED and cmd.done
    summary = cmd.summary()
    assert type(summary["status"]) is str
    assert yaml.safe_load(yaml.safe_dump(summary))["status"] == "crashed"
    assert json.loads(cmd.status_text(0.02))["status"] == "crashed"
