"""Sequence plans: the shipped examples, the command lists (times hand-computed on the 10 ms
command tick), validation naming every bad field, and the round trip through YAML."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest

from crazyflie_sil import yamlio
from crazyflie_sil.errors import ConfigError
from crazyflie_sil.flight.plan import FlightPlan, load_plan
from crazyflie_sil.flight.sequence import (
    Command,
    GoTo,
    SequencePlan,
    Setpoints,
    StartTrajectory,
    Takeoff,
    UploadTrajectory,
    Wait,
    commands,
    end_time,
    flight_time,
    sequence_plan_from_dict,
    step_times,
)
from crazyflie_sil.paths import config_dir

EXAMPLES = ("plan_a_hlc", "figure8", "hover_stream", "velocity_stream")


def _example(name: str) -> SequencePlan:
    plan = load_plan(config_dir() / "plans" / f"{name}.yaml")
    assert isinstance(plan, SequencePlan)
    return plan


def _piece(duration: float, x1: float = 0.0) -> list[float]:
    """A poly4d piece: constant except x = x1 · t (so pieces are distinguishable)."""
    return [duration, 0.0, x1] + [0.0] * 30


def _brief_plan() -> dict:
    """The plan of the task brief (every step kind but set_group_mask)."""
    return {
        "name": "step_x", "timeout": 30.0, "gains": {},
        "sequence": [
            {"takeoff": {"height": 1.0, "duration": 2.0}},
            {"wait": 3.0},
            {"go_to": {"position": [0.5, 0.0, 1.0], "yaw": 0.0, "duration": 2.0}},
            {"wait": 4.0},
            {"setpoints": {"type": "hover", "rate": 10, "duration": 2.0,
                           "values": [0.2, 0.0, 0.0, 1.0]}},
            {"notify_stop": {}},
            {"upload_trajectory": {"id": 1, "pieces": [_piece(1.05), _piece(0.5, 0.1)]}},
            {"start_trajectory": {"id": 1, "timescale": 1.0, "relative": True}},
            {"land": {"height": 0.0, "duration": 2.0}},
            {"stop": {}},
        ],
    }


# ----------------------------------------------------------------------------- examples


@pytest.mark.parametrize("name", EXAMPLES)
def test_every_example_loads_says_what_it_shows_and_ends_before_its_timeout(name):
    path = config_dir() / "plans" / f"{name}.yaml"
    header = path.read_text().splitlines()[:3]
    assert all(line.startswith("# ") for line in header)
    plan = _example(name)
    cmds = commands(plan)
    assert cmds and cmds[0].t == 0.0
    assert [c.t for c in cmds] == sorted(c.t for c in cmds)
    assert 0.0 < end_time(plan) < plan.timeout
    assert plan.source == str(path)


def test_plan_a_by_the_high_level_commander_flies_plan_a_waypoints():
    a, hlc = load_plan("A"), _example("plan_a_hlc")
    assert isinstance(a, FlightPlan)
    assert hlc.gains == a.gains
    first = a.waypoints[0].position
    takeoff = hlc.steps[0]
    assert isinstance(takeoff, Takeoff) and takeoff.height == first[2]
    assert [s.position for s in hlc.steps if isinstance(s, GoTo)] == [
        w.position for w in a.waypoints[1:]]
    assert [s.seconds for s in hlc.steps if isinstance(s, Wait)] == [
        w.hold for w in a.waypoints]
    cmds = commands(hlc)
    assert [(c.t, c.name) for c in cmds] == [
        (0.0, "takeoff"), (3.0, "go_to"), (7.0, "go_to"), (11.0, "go_to"), (15.0, "go_to"),
        (19.0, "land"), (21.0, "stop")]
    assert end_time(hlc) == flight_time(hlc) == 21.0


def _poly(coeffs, t: float) -> float:
    return sum(c * t ** i for i, c in enumerate(coeffs))


def test_figure8_is_cflibs_continuous_ten_piece_trajectory():
    plan = _example("figure8")
    upload = plan.steps[0]
    assert isinstance(upload, UploadTrajectory) and len(upload.pieces) == 10
    assert upload.pieces[0][:9] == (1.05, 0, 0, 0, 0, 0.830443, -0.27614, -0.384219, 0.180493)
    assert upload.pieces[-1][0] == 1.053185
    # each piece ends where the next begins (x and y; z and yaw are zero), the last at (0, 0)
    ends = []
    for p in upload.pieces:
        ends.append((_poly(p[1:9], p[0]), _poly(p[9:17], p[0])))
        assert p[17:] == (0.0,) * 16
    starts = [(p[1], p[9]) for p in upload.pieces[1:]] + [(0.0, 0.0)]
    for end, start in zip(ends, starts, strict=True):
        assert end == pytest.approx(start, abs=1e-3)
    start = plan.steps[3]
    assert isinstance(start, StartTrajectory) and start.relative and start.id == 1
    # 7.283185 s of trajectory end on the next 10 ms tick
    assert [(c.t, c.name) for c in commands(plan)] == [
        (0.0, "upload_trajectory"), (0.0, "takeoff"), (2.0, "go_to"), (4.0, "start_trajectory"),
        (11.29, "land"), (13.29, "stop")]


def test_stream_examples_send_at_10_hz():
    hover = commands(_example("hover_stream"))
    assert {c.name for c in hover} == {"send_hover_setpoint", "send_stop_setpoint"}
    assert [c.t for c in hover[:3]] == [0.0, 0.1, 0.2]
    assert [c.kwargs["zdistance"] for c in hover[:10]] == pytest.approx(
        [0.05 * i for i in range(1, 11)])
    assert hover[-1] == Command(7.9, "send_stop_setpoint", {})
    vel = commands(_example("velocity_stream"))
    streamed = [c for c in vel if c.name == "send_velocity_world_setpoint"]
    assert len(streamed) == 110 and streamed[0].t == 3.0 and streamed[-1].t == 13.9
    assert streamed[0].kwargs == {"vx": 0.5, "vy": 0.0, "vz": 0.0, "yawrate": 0.0}
    # control goes back to the high-level commander and the landing on the same tick
    assert [(c.t, c.name) for c in vel[-3:]] == [
        (14.0, "send_notify_setpoint_stop"), (14.0, "land"), (16.0, "stop")]


# ----------------------------------------------------------------------------- the player


def test_brief_plan_commands_hand_computed():
    plan = sequence_plan_from_dict(_brief_plan())
    cmds = commands(plan)
    hover = {"vx": 0.2, "vy": 0.0, "yawrate": 0.0, "zdistance": 1.0}
    expected = [
        Command(0.0, "takeoff", {"absolute_height_m": 1.0, "duration_s": 2.0, "group_mask": 0,
                                 "yaw": None}),
        Command(5.0, "go_to", {"x": 0.5, "y": 0.0, "z": 1.0, "yaw": 0.0, "duration_s": 2.0,
                               "relative": False, "linear": False, "group_mask": 0}),
        *[Command(t, "send_hover_setpoint", hover) for t in
          (11.0, 11.1, 11.2, 11.3, 11.4, 11.5, 11.6, 11.7, 11.8, 11.9,
           12.0, 12.1, 12.2, 12.3, 12.4, 12.5, 12.6, 12.7, 12.8, 12.9)],
        Command(13.0, "send_notify_setpoint_stop", {"remain_valid_milliseconds": 0}),
        Command(13.0, "upload_trajectory", {"trajectory_id": 1,
                                            "pieces": [_piece(1.05), _piece(0.5, 0.1)]}),
        Command(13.0, "start_trajectory", {"trajectory_id": 1, "time_scale": 1.0,
                                           "relative": True, "reversed": False,
                                           "relative_yaw": False, "group_mask": 0}),
        Command(14.55, "land", {"absolute_height_m": 0.0, "duration_s": 2.0, "group_mask": 0,
                                "yaw": None}),
        Command(16.55, "stop", {"group_mask": 0}),
    ]
    assert cmds == expected
    assert end_time(plan) == 16.55
    # each time is tick k's decimal k/100, the same float as the 1 kHz clock's 10k/1000
    for c in cmds:
        k = round(c.t / 0.01)
        assert c.t == k / 100 == (10 * k) / 1000
    assert step_times(plan) == [(0.0, 2.0), (2.0, 5.0), (5.0, 7.0), (7.0, 11.0),
                                (11.0, 13.0), (13.0, 13.0), (13.0, 13.0), (13.0, 14.55),
                                (14.55, 16.55), (16.55, 16.55)]


def _plan(*steps: dict, timeout: float = 60.0) -> SequencePlan:
    return sequence_plan_from_dict({"name": "t", "timeout": timeout, "sequence": list(steps)})


def test_durations_round_up_to_the_tick_from_the_decimal_written():
    plan = _plan({"takeoff": {"height": 1.0, "duration": 0.07}},   # binary 0.07000000000000001
                 {"go_to": {"position": [0, 0, 1], "duration": 0.123}},
                 {"land": {"height": 0.0, "duration": 0.29}},      # binary 0.28999999999999998
                 {"stop": {}})
    assert [c.t for c in commands(plan)] == [0.0, 0.07, 0.2, 0.49]
    # at a 1 ms tick nothing rounds
    assert [c.t for c in commands(plan, tick=0.001)] == [0.0, 0.07, 0.193, 0.483]
    # a tick time is the float nearest k × tick: the same float as the 1 kHz clock's
    assert all(c.t == round(c.t * 1000) / 1000 for c in commands(plan, tick=0.001))


def test_stream_at_a_rate_that_does_not_divide_the_tick_sends_on_the_next_tick():
    plan = _plan({"setpoints": {"type": "position", "rate": 30, "duration": 0.1,
                                "values": [0.0, 0.0, 0.5, 90.0]}},
                 {"stop": {}})
    cmds = commands(plan)
    assert [c.t for c in cmds] == [0.0, 0.04, 0.07, 0.1]    # 1/30 s → tick 4, 2/30 → tick 7
    assert cmds[0].kwargs == {"x": 0.0, "y": 0.0, "z": 0.5, "yaw": 90.0}
    assert [c.t for c in commands(plan, tick=0.001)] == [0.0, 0.034, 0.067, 0.1]
    with pytest.raises(ConfigError) as err:                 # 30 Hz > a 20 Hz tick
        commands(plan, tick=0.05)
    assert err.value.field == "sequence[0].setpoints.rate"


def test_timescale_stretches_the_trajectory_wait_and_flight_time_starts_at_first_command():
    plan = _plan({"wait": 1.0},
                 {"upload_trajectory": {"id": 30, "pieces": [_piece(0.5), _piece(0.25)]}},
                 {"start_trajectory": {"id": 30, "timescale": 2.0, "reversed": True}},
                 {"stop": {"group_mask": 3}})
    assert [(c.t, c.name) for c in commands(plan)] == [
        (1.0, "upload_trajectory"), (1.0, "start_trajectory"), (2.5, "stop")]
    assert commands(plan)[1].kwargs["reversed"] is True
    assert commands(plan)[2].kwargs == {"group_mask": 3}
    assert end_time(plan) == 2.5 and flight_time(plan) == 1.5


def test_rows_stream_one_row_per_send_and_full_state_keeps_its_lists():
    plan = _plan({"setpoints": {"type": "rpyt", "rate": 20,
                                "values": [[0, 0, 0, 0], [1.5, -2, 10, 3.0e4], [0, 0, 0, 0]]}},
                 {"setpoints": {"type": "full_state", "rate": 100, "duration": 0.02,
                                "values": [[0, 0, 1], [0.1, 0, 0], [0, 0, 0], [0, 0, 0, 1],
                                           0, 0, 5]}},
                 {"set_group_mask": {"group_mask": 2}},
                 {"notify_stop": {"remain_valid_ms": 100}})
    step = plan.steps[0]
    assert isinstance(step, Setpoints) and step.type == "legacy" and not step.repeat
    assert step.duration == 0.15
    cmds = commands(plan)
    assert [(c.t, c.name) for c in cmds] == [
        (0.0, "send_setpoint"), (0.05, "send_setpoint"), (0.1, "send_setpoint"),
        (0.15, "send_full_state_setpoint"), (0.16, "send_full_state_setpoint"),
        (0.17, "set_group_mask"), (0.17, "send_notify_setpoint_stop")]
    assert cmds[1].kwargs == {"roll": 1.5, "pitch": -2.0, "yawrate": 10.0, "thrust": 30000}
    assert isinstance(cmds[1].kwargs["thrust"], int)
    assert cmds[3].kwargs == {"pos": [0.0, 0.0, 1.0], "vel": [0.1, 0.0, 0.0],
                              "acc": [0.0, 0.0, 0.0], "orientation": [0.0, 0.0, 0.0, 1.0],
                              "rollrate": 0.0, "pitchrate": 0.0, "yawrate": 5.0}
    assert cmds[5].kwargs == {"group_mask": 2}
    assert cmds[6].kwargs == {"remain_valid_milliseconds": 100}
    # the kwargs are fresh lists: a consumer changing them does not change the plan
    cmds[3].kwargs["pos"][2] = 9.0
    assert commands(plan)[3].kwargs["pos"] == [0.0, 0.0, 1.0]


def test_every_setpoint_type_sends_its_cflib_method():
    values = {"legacy": [0, 0, 0, 0], "velocity_world": [0, 0, 0, 0],
              "zdistance": [0, 0, 0, 0.5], "hover": [0, 0, 0, 0.5],
              "full_state": [[0, 0, 1], [0, 0, 0], [0, 0, 0], [0, 0, 0, 1], 0, 0, 0],
              "position": [0, 0, 1, 0], "stop": []}
    names = {"legacy": "send_setpoint", "velocity_world": "send_velocity_world_setpoint",
             "zdistance": "send_zdistance_setpoint", "hover": "send_hover_setpoint",
             "full_state": "send_full_state_setpoint", "position": "send_position_setpoint",
             "stop": "send_stop_setpoint"}
    plan = _plan(*[{"setpoints": {"type": k, "rate": 10, "duration": 0.1, "values": v}}
                   for k, v in values.items()])
    assert [c.name for c in commands(plan)] == list(names.values())
    assert commands(plan)[0].kwargs == {"roll": 0.0, "pitch": 0.0, "yawrate": 0.0, "thrust": 0}


def test_a_reupload_replaces_the_memory_a_start_reads():
    one, two = [_piece(1.0, 0.1)] * 2, [_piece(0.5, 0.2)]
    ok = _plan({"upload_trajectory": {"id": 1, "pieces": one}},
               {"upload_trajectory": {"id": 2, "pieces": two}},
               {"start_trajectory": {"id": 2}},
               {"upload_trajectory": {"id": 1, "pieces": one}},
               {"start_trajectory": {"id": 1}})
    assert [c.t for c in commands(ok)] == [0.0, 0.0, 0.0, 0.5, 0.5]
    assert end_time(ok) == 2.5
    with pytest.raises(ConfigError) as err:
        _plan({"upload_trajectory": {"id": 1, "pieces": one}},
              {"upload_trajectory": {"id": 2, "pieces": two}},
              {"start_trajectory": {"id": 1}})
    assert err.value.field == "sequence[2].start_trajectory.id"
    assert "overwritten" in err.value.problem and "sequence[0]" in err.value.problem


def test_numbers_in_any_yaml_form():
    text = """
    timeout: 6e1
    sequence:
      - takeoff: {height: 1e0, duration: 2.0e+0, group_mask: 0b11}
      - wait: {seconds: 5e-1}
      - upload_trajectory: {id: 0x7, pieces: [[1e0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                            0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]]}
      - start_trajectory: {id: 7.0}
      - notify_stop: {remain_valid_ms: 1_000}
    """
    plan = sequence_plan_from_dict(yamlio.load(text))
    assert plan.timeout == 60.0 and isinstance(plan.steps[0], Takeoff)
    assert plan.steps[0].height == 1.0 and plan.steps[0].group_mask == 3
    assert plan.steps[2].id == 7 and plan.steps[3].id == 7
    assert [c.t for c in commands(plan)] == [0.0, 2.5, 2.5, 3.5]
    assert commands(plan)[-1].kwargs == {"remain_valid_milliseconds": 1000}


def test_a_plan_of_waits_alone_is_refused_and_has_no_flight_time():
    with pytest.raises(ConfigError) as err:
        _plan({"wait": 1.0})
    assert err.value.field == "sequence"
    with pytest.raises(ConfigError):
        flight_time(SequencePlan(name="w", steps=(Wait(1.0),)))


def test_tick_must_be_positive():
    plan = _plan({"stop": {}})
    for tick in (0, -0.01, float("nan"), "0.01"):
        with pytest.raises(ConfigError) as err:
            commands(plan, tick=tick)  # type: ignore[arg-type]
        assert err.value.field == "tick"


def test_a_coarser_tick_can_push_the_end_past_the_timeout():
    plan = _plan({"takeoff": {"height": 1.0, "duration": 0.97}}, {"stop": {}}, timeout=1.0)
    assert end_time(plan) == 0.97
    with pytest.raises(ConfigError) as err:
        commands(plan, tick=0.25)                           # 0.97 s → 4 ticks = 1.0 s
    assert err.value.field == "timeout"


# ----------------------------------------------------------------------------- validation


def _set(path: list, value):
    def mutate(d):
        node = d
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
    return mutate


def _pop(path: list):
    def mutate(d):
        node = d
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]
    return mutate


def _steps(mutate_list):
    return lambda d: mutate_list(d["sequence"])


S = "sequence"
BAD = [
    # (mutation, field, words the message must contain)
    (_set([S, 1, "wait"], -1.0), "sequence[1].wait", "> 0"),
    (_set([S, 2, "go_to", "duration"], 0), "sequence[2].go_to.duration", "> 0"),
    (_pop([S, 0, "takeoff", "height"]), "sequence[0].takeoff.height", "missing"),
    (_set([S, 0, "takeoff", "height"], 0.0), "sequence[0].takeoff.height", "> 0"),
    (_set([S, 0, "takeoff", "height"], 12.0), "sequence[0].takeoff.height", "flight box"),
    (_set([S, 8, "land", "height"], -0.5), "sequence[8].land.height", ">= 0"),
    (_set([S, 2], {"goto": {"position": [0, 0, 1], "duration": 1}}), "sequence[2].goto",
     "did you mean go_to"),
    (_set([S, 2, "go_to", "durration"], 1.0), "sequence[2].go_to.durration",
     "did you mean duration"),
    (_set([S, 2, "go_to", "position"], [0.5, 0.0]), "sequence[2].go_to.position", "[x, y, z]"),
    (_set([S, 2, "go_to", "position"], [0.5, float("nan"), 1.0]),
     "sequence[2].go_to.position[1]", "finite"),
    (_set([S, 2, "go_to", "position"], [50.0, 0.0, 1.0]), "sequence[2].go_to.position",
     "flight box"),
    (_set([S, 2, "go_to", "position"], [0.5, 0.0, -0.1]), "sequence[2].go_to.position",
     "ground"),
    (_set([S, 2, "go_to", "relative"], "yes"), "sequence[2].go_to.relative", "true or false"),
    (_set([S, 0, "takeoff", "group_mask"], 256), "sequence[0].takeoff.group_mask", "uint8"),
    (_set([S, 0, "takeoff", "group_mask"], 1.5), "sequence[0].takeoff.group_mask", "integer"),
    (_set([S, 0, "takeoff", "yaw"], "north"), "sequence[0].takeoff.yaw", "number"),
    (_set([S, 4, "setpoints", "type"], "hovr"), "sequence[4].setpoints.type",
     "did you mean hover"),
    (_set([S, 4, "setpoints", "type"], ["hover"]), "sequence[4].setpoints.type",
     "unknown setpoint type"),
    (_set([S, 4, "setpoints", "rate"], 0), "sequence[4].setpoints.rate", "> 0"),
    (_set([S, 4, "setpoints", "rate"], 150), "sequence[4].setpoints.rate", "command tick"),
    (_set([S, 4, "setpoints", "values"], [0.2, 0.0, 1.0]), "sequence[4].setpoints.values",
     "vx, vy, yawrate, zdistance"),
    (_set([S, 4, "setpoints", "values"], [0.2, "x", 0.0, 1.0]),
     "sequence[4].setpoints.values[1]", "number"),
    (_set([S, 4, "setpoints", "values"], [[0.2, 0.0, 0.0, 1.0]] * 3),
     "sequence[4].setpoints.values", "3 rows for 20 sends"),
    (_set([S, 4, "setpoints", "values"], [0.2, 0.0, 0.0, -1.0]),
     "sequence[4].setpoints.values[3]", "ground"),
    (_pop([S, 4, "setpoints", "duration"]), "sequence[4].setpoints.duration", "missing"),
    (_set([S, 4, "setpoints"], {"type": "legacy", "rate": 10, "duration": 1,
                                "values": [0, 0, 0, 70000]}),
     "sequence[4].setpoints.values[3]", "uint16"),
    (_set([S, 4, "setpoints"], {"type": "full_state", "rate": 10, "duration": 1,
                                "values": [[0, 0, 1], [0, 0, 0], [0, 0, 0], [0, 0, 0, 0],
                                           0, 0, 0]}),
     "sequence[4].setpoints.values[3]", "quaternion"),
    (_set([S, 5, "notify_stop", "remain_valid_ms"], -1),
     "sequence[5].notify_stop.remain_valid_ms", "uint32"),
    (_set([S, 6, "upload_trajectory", "id"], 31), "sequence[6].upload_trajectory.id",
     "[0, 30]"),
    (_set([S, 6, "upload_trajectory", "pieces", 0], [1.0] * 32),
     "sequence[6].upload_trajectory.pieces[0]", "33 numbers"),
    (_set([S, 6, "upload_trajectory", "pieces"], [_piece(0.1)] * 32),
     "sequence[6].upload_trajectory.pieces", "4096-byte"),
    (_set([S, 6, "upload_trajectory", "pieces"], []),
     "sequence[6].upload_trajectory.pieces", "non-empty"),
    (_set([S, 6, "upload_trajectory", "pieces", 0, 0], 0.0),
     "sequence[6].upload_trajectory.pieces[0][0]", "> 0"),
    (_set([S, 7, "start_trajectory", "id"], 2), "sequence[7].start_trajectory.id",
     "not uploaded"),
    (_set([S, 7, "start_trajectory", "timescale"], 0.0),
     "sequence[7].start_trajectory.timescale", "> 0"),
    (_set([S, 7, "start_trajectory"], {"id": 1, "relative_yaw": True}),
     "sequence[7].start_trajectory.relative_yaw", "relative: true"),
    (_set([S, 9], {"set_group_mask": {}}), "sequence[9].set_group_mask.group_mask", "missing"),
    (_set([S, 9], {"takeoff": None, "height": 1.0}), "sequence[9]", "indent"),
    (_set([S, 9], "land"), "sequence[9]", "one key"),
    (_set(["timeout"], 16.0), "timeout", "16.55"),
    (_set(["timout"], 16.0), "timout", "did you mean timeout"),
    (_set(["waypoints"], []), "waypoints", "waypoint-plan field"),
    (_set([S], []), "sequence", "non-empty"),
    (_set([S], [{"wait": 1.0}]), "sequence", "only waits"),
    (_set(["gains"], {"posCtlPid.xKp": "fast"}), "gains.posCtlPid.xKp", "number"),
]


@pytest.mark.parametrize(("mutate", "field", "words"), BAD,
                         ids=[f"{i}:{b[1]}" for i, b in enumerate(BAD)])
def test_bad_sequence_plan_names_the_field(mutate, field, words):
    data = copy.deepcopy(_brief_plan())
    sequence_plan_from_dict(copy.deepcopy(data))              # the base plan is good
    mutate(data)
    with pytest.raises(ConfigError) as err:
        sequence_plan_from_dict(data, "plan.yaml")
    assert err.value.field == field
    assert str(err.value).startswith(f"plan.yaml: {field}: ")
    assert words in err.value.problem


# ----------------------------------------------------------------------------- round trips


def _every_kind() -> SequencePlan:
    data = _brief_plan()
    data["sequence"][1:1] = [
        {"set_group_mask": {"group_mask": 5}},
        {"go_to": {"position": [0.1, -0.2, 0.3], "yaw": -1.5, "duration": 1.0,
                   "relative": True, "linear": True, "group_mask": 4}},
        {"setpoints": {"type": "full_state", "rate": 50,
                       "values": [[[0, 0, 1], [0, 0, 0], [0, 0, 0], [0, 0, 0.6, 0.8], 1, 2, 3],
                                  [[0, 0, 1.1], [0, 0, 0.5], [0, 0, 0], [0, 0, 0, 1], 0, 0, 0]]}},
        {"setpoints": {"type": "stop", "rate": 10, "duration": 0.1}},
        # 5 rows at 7 Hz: duration 5/7 s, whose float 0.7142857142857143 is just above 5/7,
        # still counts 5 sends when loaded back
        {"setpoints": {"type": "zdistance", "rate": 7,
                       "values": [[0, 0, 0, 0.1 * i] for i in range(1, 6)]}},
        {"start_trajectory": {"id": 1, "timescale": 0.5, "relative": True, "reversed": True,
                              "relative_yaw": True, "group_mask": 1}},
    ]
    data["sequence"].insert(1, data["sequence"].pop(-4))     # the upload first
    data["sequence"][0]["takeoff"]["yaw"] = 0.25
    data["gains"] = {"posCtlPid.zKp": 2.5}
    return sequence_plan_from_dict(data, "every.yaml")


@pytest.mark.parametrize("name", [*EXAMPLES, "every_kind"])
def test_to_dict_round_trips_through_yaml_to_an_equal_plan(name):
    plan = _every_kind() if name == "every_kind" else _example(name)
    again = sequence_plan_from_dict(yamlio.load(yamlio.dump(plan.to_dict())), "again.yaml")
    assert again == plan
    assert again.source == "again.yaml"
    assert again.to_dict() == plan.to_dict()
    assert commands(again) == commands(plan)


def test_every_kind_plan_has_every_step_kind():
    kinds = {s.KIND for s in _every_kind().steps}
    assert kinds == {"takeoff", "land", "go_to", "wait", "stop", "set_group_mask",
                     "notify_stop", "upload_trajectory", "start_trajectory", "setpoints"}


def test_load_plan_tells_sequence_plans_from_waypoint_plans(tmp_path: Path):
    seq = tmp_path / "seq.yaml"
    seq.write_text(yamlio.dump(_brief_plan()))
    wp = tmp_path / "wp.yaml"
    wp.write_text("name: mine\nwaypoints:\n  - {position: [0, 0, 1], hold: 2}\n")
    loaded = load_plan(seq)
    assert isinstance(loaded, SequencePlan) and loaded.name == "step_x"
    assert loaded == sequence_plan_from_dict(_brief_plan())
    assert isinstance(load_plan(wp), FlightPlan)
    for name in ("A", "b"):
        assert isinstance(load_plan(name), FlightPlan)
    # the flight box given to load_plan reaches the sequence validation
    with pytest.raises(ConfigError) as err:
        load_plan(seq, bbox_xy=0.4)
    assert err.value.field == "sequence[2].go_to.position"
    both = tmp_path / "both.yaml"
    both.write_text(yamlio.dump({**_brief_plan(), "waypoints": []}))
    with pytest.raises(ConfigError) as err:
        load_plan(both)
    assert err.value.field == "waypoints" and err.value.source == str(both)
