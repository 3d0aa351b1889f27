"""The whole graph flies: in one process (both executors) and as five processes.

Why: design.md §6's contracts hold for the graph as a whole — the same config and seed give
the same recorded streams as the fast path (decoded values, tick for tick), every run is
recorded with counts in the bag equal to counts published, the bag opens with rosbags and
with mcap + mcap_ros2, and DDS stays on loopback. Plans A and B run multi-process once each
(the slow part); the rest uses a ~1 s plan.
"""

import collections
import os
import threading
import time
from pathlib import Path

import pytest
import yaml

from crazyflie_sil import streams
from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import FlightPlan, load_plan, plan_from_dict
from crazyflie_sil.launch import node_command, run_graph
from crazyflie_sil.nodes.testing import non_loopback, private_domain, stream_differences
from crazyflie_sil.sim.fast import run_fast

pytestmark = [pytest.mark.graph,
              pytest.mark.filterwarnings("ignore:module 'sre_:DeprecationWarning")]

#: every stream the fast path records (but its run record), from the stream table
STREAMS = [s.absolute("cf1") for s in streams.STREAMS.recorded(graph=False)
           if s.key != "run_record"]
GROUND_TRUTH = ["/cf1/ground_truth/odom", "/cf1/ground_truth/rotors", "/clock"]


def short_plan() -> FlightPlan:
    """One waypoint at 0.3 m held 0.2 s: ~1.1 s of flight (535 ticks)."""
    return plan_from_dict({"name": "short", "timeout": 10.0, "gains": dict(load_plan("A").gains),
                           "waypoints": [{"position": [0.0, 0.0, 0.3], "hold": 0.2}]})


def config(plan: FlightPlan, seed: int = 0):
    return load_config("lab4", None, seed, None, plan.gains)


@pytest.fixture(scope="module")
def fast(tmp_path_factory):
    """Fast-path reference runs (bag and result) by plan name."""
    cache = {}

    def get(plan: FlightPlan):
        if plan.name not in cache:
            out = tmp_path_factory.mktemp("fast") / "bag"
            cache[plan.name] = (out, run_fast(config(plan), plan, out))
        return cache[plan.name]

    return get


def bag_counts(bag: Path) -> dict[str, int]:
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t["message_count"]
            for t in info["topics_with_message_count"]}


def published(result) -> dict[str, int]:
    merged: dict[str, int] = {}
    for counts in result.extra["published"].values():
        merged.update(counts)
    return merged


def check_bag(bag: Path, result) -> None:
    """Opens with rosbags and mcap+mcap_ros2; metadata = MCAP counts = published counts."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    from crazyflie_sil.bag.types import typestore

    meta = bag_counts(bag)
    pub = published(result)
    assert {k: v for k, v in meta.items() if k != "/cf1/run_record"} == pub
    assert meta["/cf1/run_record"] == 2
    seen: collections.Counter = collections.Counter()
    with AnyReader([bag], default_typestore=typestore()) as reader:
        for conn, _t, raw in reader.messages():
            seen[conn.topic] += 1
            if conn.topic.endswith("run_record"):
                rec = reader.deserialize(raw, conn.msgtype)
                assert rec.plan == result.extra.get("plan", rec.plan)
    assert dict(seen) == meta
    decoded: collections.Counter = collections.Counter()
    with open(next(bag.glob("*.mcap")), "rb") as f:
        for _s, channel, _m, _msg in make_reader(
                f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            decoded[channel.topic] += 1
    assert dict(decoded) == meta


# -- in one process ---------------------------------------------------------------------
def test_inprocess_short_plan_is_the_fast_path_and_stays_on_loopback(fast, tmp_path):
    plan = short_plan()
    bag = tmp_path / "bag"
    with private_domain() as domain:
        result = run_graph(config(plan), plan, bag, mode="inprocess", domain_id=domain)
        assert non_loopback([os.getpid()]) == []
    ref_bag, ref = fast(plan)
    assert result.status == "complete", result.reason
    assert (result.flight_time, result.ticks, result.waypoints) == \
        (ref.flight_time, ref.ticks, ref.waypoints)
    assert stream_differences(ref_bag, bag, STREAMS) == {}
    check_bag(bag, result)


def test_a_yaw_that_does_not_survive_the_quaternion_exactly(fast, tmp_path):
    """-179.75 deg comes back from the PoseStamped quaternion one ulp off; the flight must
    still equal the fast path's."""
    from crazyflie_sil.model.frames import euler_to_quat
    from crazyflie_sil.nodes.wire import yaw_deg_of

    yaw = -179.75
    w, x, y, z = euler_to_quat(0.0, 0.0, yaw * 3.141592653589793 / 180.0)
    assert yaw_deg_of(x, y, z, w) != yaw
    plan = plan_from_dict({"name": "yawed", "timeout": 10.0, "yaw_deg": yaw,
                           "gains": dict(load_plan("A").gains),
                           "waypoints": [{"position": [0.0, 0.0, 0.3], "hold": 0.2}]})
    bag = tmp_path / "bag"
    with private_domain() as domain:
        result = run_graph(config(plan), plan, bag, mode="inprocess", domain_id=domain)
    assert result.status == "complete"
    assert stream_differences(fast(plan)[0], bag, STREAMS) == {}


def test_inprocess_at_1ms_is_the_fast_path(tmp_path):
    """vehicle.dt = 1 ms: the nodes run one firmware tick per plant tick and the commander
    answers on plant ticks 9, 19, … — the fast path's streams, value for value."""
    plan = short_plan()
    cfg = load_config("lab4", None, 0, {"vehicle.dt": 0.001}, plan.gains)
    ref_bag = tmp_path / "fast"
    ref = run_fast(cfg, plan, ref_bag)
    bag = tmp_path / "bag"
    with private_domain() as domain:
        result = run_graph(cfg, plan, bag, mode="inprocess", domain_id=domain)
    assert result.status == ref.status == "complete", result.reason
    assert (result.flight_time, result.ticks) == (ref.flight_time, ref.ticks)
    assert stream_differences(ref_bag, bag, STREAMS) == {}
    check_bag(bag, result)


def test_inprocess_single_threaded_executor(fast, tmp_path):
    """SingleThreadedExecutor is slower but must give the very same streams."""
    plan = short_plan()
    bag = tmp_path / "bag"
    with private_domain() as domain:
        result = run_graph(config(plan), plan, bag, mode="inprocess", executor="single",
                           domain_id=domain)
    assert result.status == "complete"
    assert stream_differences(fast(plan)[0], bag, GROUND_TRUTH) == {}


def test_inprocess_other_namespace_and_no_recording(tmp_path):
    plan = short_plan()
    with private_domain() as domain:
        unrecorded = run_graph(config(plan), plan, None, mode="inprocess", domain_id=domain)
        bag = tmp_path / "bag"
        cf2 = run_graph(config(plan), plan, bag, mode="inprocess", namespace="cf2",
                        domain_id=domain)
    assert unrecorded.status == cf2.status == "complete"
    assert unrecorded.bag is None and "recorder" not in unrecorded.extra["published"]
    topics = set(bag_counts(bag))
    assert "/cf2/ground_truth/odom" in topics and not any(t.startswith("/cf1") for t in topics)


@pytest.fixture(scope="module")
def plan_a_runs(fast, tmp_path_factory):
    """Plan A in process and as five processes (with the children's sockets sampled)."""
    plan = load_plan("A")
    root = tmp_path_factory.mktemp("plan_a")
    sockets: dict[str, list] = {}

    def watch(procs):
        def sample():
            log = root / "logs" / "plant.log"
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and "starting the run" not in _read(log):
                time.sleep(0.05)
            from crazyflie_sil.nodes.testing import bound_addresses

            pids = [p.pid for p in procs.values()]
            sockets["bad"] = non_loopback(pids)
            sockets["all"] = [a for pid in pids for a in bound_addresses(pid)]
        threading.Thread(target=sample, daemon=True).start()

    with private_domain() as domain:
        inproc = run_graph(config(plan), plan, root / "inprocess", mode="inprocess",
                           domain_id=domain)
        multi = run_graph(config(plan), plan, root / "multiprocess", mode="multiprocess",
                          domain_id=domain, log_dir=root / "logs", on_started=watch)
    return {"fast": fast(plan), "inprocess": (root / "inprocess", inproc),
            "multiprocess": (root / "multiprocess", multi), "sockets": sockets}


def _read(path: Path) -> str:
    try:
        return path.read_text()
    except OSError:
        return ""


def test_plan_a_completes_in_process_and_multi_process(plan_a_runs):
    ref = plan_a_runs["fast"][1]
    for mode in ("inprocess", "multiprocess"):
        bag, result = plan_a_runs[mode]
        assert result.status == "complete", (mode, result.reason)
        assert (result.flight_time, result.ticks) == (ref.flight_time, ref.ticks)
        assert result.waypoints == ref.waypoints
        check_bag(bag, result)
        assert set(result.extra["exit_codes"].values()) == {0}


def test_plan_a_streams_are_equal_tick_for_tick(plan_a_runs):
    fast_bag = plan_a_runs["fast"][0]
    inproc_bag = plan_a_runs["inprocess"][0]
    multi_bag = plan_a_runs["multiprocess"][0]
    assert stream_differences(fast_bag, multi_bag, STREAMS) == {}
    assert stream_differences(fast_bag, inproc_bag, GROUND_TRUTH) == {}
    # (every stream of an in-process run against the fast path: the short-plan test above)
    assert stream_differences(inproc_bag, multi_bag, STREAMS) == {}


def test_plan_a_children_bind_loopback_only(plan_a_runs):
    sockets = plan_a_runs["sockets"]
    assert sockets["all"], "no socket seen: the check would be vacuous"
    assert sockets["bad"] == []


@pytest.mark.parametrize("with_second_plant", [False, True])
def test_plan_b_multiprocess_and_a_second_plant_is_refused(fast, tmp_path, with_second_plant):
    """Plan B as five processes; meanwhile a sixth process, a second plant in /cf1, is
    started and must refuse to run (exit 3) without disturbing the flight."""
    import subprocess

    plan = load_plan("B")
    logs = tmp_path / "logs"
    second: dict[str, object] = {}

    def start_second(procs):
        def run():
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline and "starting the run" not in \
                    _read(logs / "plant.log"):
                time.sleep(0.05)
            args = procs["plant"].args
            params = Path(args[args.index("--params-file") + 1])
            env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
            cmd = node_command("plant", params, "cf1", "events",
                               ["-p", "startup_timeout_s:=20.0"])
            p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=60)
            second["code"], second["err"] = p.returncode, p.stderr
        t = threading.Thread(target=run, daemon=True)
        t.start()
        second["thread"] = t

    with private_domain() as domain:
        result = run_graph(config(plan), plan, tmp_path / "bag", domain_id=domain,
                           log_dir=logs, on_started=start_second if with_second_plant else None)
        if with_second_plant:
            second["thread"].join(60)
    ref = fast(plan)[1]
    assert result.status == "complete", result.reason
    assert (result.flight_time, result.ticks) == (ref.flight_time, ref.ticks)
    check_bag(tmp_path / "bag", result)
    if not with_second_plant:
        return
    assert second["code"] == 3, (second.get("err"), {
        n: _read(logs / f"{n}.log")[-2000:] for n in ("plant", "recorder", "sensors")})
    assert "another plant" in second["err"]


def test_multiprocess_single_threaded_executor(fast, tmp_path):
    """The children on SingleThreadedExecutor: the same ground truth as the fast path."""
    plan = short_plan()
    bag = tmp_path / "bag"
    with private_domain() as domain:
        result = run_graph(config(plan), plan, bag, executor="single", domain_id=domain)
    assert result.status == "complete", result.reason
    assert result.extra["executor"] == "single"
    assert stream_differences(fast(plan)[0], bag, STREAMS) == {}
    check_bag(bag, result)
