"""Faults of a multi-process run: a node killed, the launcher stopped, the recorder killed.

Why: design.md §5.6/§6 — a run that cannot go on ends within the timeout with a reason that
names the missing input and leaves a closed, readable bag; SIGTERM to the launcher stops
every node and closes the bag; after a SIGKILLed recorder at most about a second is lost and
``crazyflie_sil.bag.salvage`` recovers the rest. No sleeps synchronise anything here: the
tests wait for log lines and files, with deadlines only as failure bounds.
"""

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from crazyflie_sil.bag.reader import read_run_records, read_topic_arrays
from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.launch import run_graph
from crazyflie_sil.nodes.testing import private_domain, remove_stale_shm

pytestmark = [pytest.mark.graph,
              pytest.mark.filterwarnings("ignore:module 'sre_:DeprecationWarning")]
ROOT = Path(__file__).resolve().parent.parent


def _wait_for_data(bag: Path, nbytes: int = 300_000, timeout_s: float = 120.0) -> None:
    """Until the recorder has flushed ``nbytes`` of the flight: the run is really going (a
    wall-clock guess would not survive a loaded machine)."""
    deadline = time.monotonic() + timeout_s
    while True:
        files = list(bag.glob("*.mcap"))
        if files and files[0].stat().st_size >= nbytes:
            return
        if time.monotonic() > deadline:
            raise AssertionError(f"no {nbytes} bytes of flight in {bag} after {timeout_s} s")
        time.sleep(0.02)


@pytest.fixture(autouse=True)
def _no_stale_shared_memory():
    """Killed processes leave Fast DDS shared-memory files in /dev/shm: remove them."""
    yield
    remove_stale_shm(older_than_s=0.5)


@pytest.mark.parametrize("victim", ["controller", "sensors", "plant"])
def test_a_killed_node_is_named_as_the_cause_at_once(tmp_path, victim):
    """kill -9 of a node mid-flight: the run stops within about a second naming that node,
    its fate and its log (not the topic it stopped feeding), and the bag is closed
    (issue 12, item 7)."""
    plan = load_plan("A")
    logs, bag = tmp_path / "logs", tmp_path / "bag"
    killed: dict[str, float] = {}

    def kill(procs):
        def run():
            _wait_for_data(bag)
            killed["at"] = time.monotonic()
            procs[victim].send_signal(signal.SIGKILL)
        threading.Thread(target=run, daemon=True).start()

    with private_domain() as domain:
        result = run_graph(load_config("lab4", None, 0, None, plan.gains), plan, bag,
                           real_time_factor=1.0, timeout_s=10.0, domain_id=domain,
                           log_dir=logs, on_started=kill)
    assert "at" in killed  # killed mid-flight
    assert result.status == "aborted", result.reason
    assert f"node {victim} was killed by signal 9 (SIGKILL)" in result.reason
    assert str(logs / f"{victim}.log") in result.reason
    assert result.sim_time < 10.0  # stopped at once, not after the 10 s input timeout
    records = read_run_records(bag)  # closed: summary, metadata, end record
    assert records[0].phase == "start"
    assert (bag / "metadata.yaml").exists() or victim == "plant"


_LAUNCHER = """
import sys
from pathlib import Path
from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.launch import run_graph
plan = load_plan("A")
r = run_graph(load_config("lab4", None, 0, None, plan.gains), plan, Path(sys.argv[1]),
              real_time_factor=1.0, domain_id=int(sys.argv[2]), log_dir=Path(sys.argv[3]))
print("RESULT", r.status, r.reason, flush=True)
print("WAYPOINTS", len(r.waypoints), flush=True)
"""


def test_sigterm_to_the_launcher_closes_the_bag(tmp_path):
    bag, logs = tmp_path / "bag", tmp_path / "logs"
    with private_domain() as domain:
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        launcher = subprocess.Popen([sys.executable, "-c", _LAUNCHER, str(bag), str(domain),
                                     str(logs)], env=env, stdout=subprocess.PIPE, text=True)
        try:
            _wait_for_data(bag)
            launcher.send_signal(signal.SIGTERM)
            out, _ = launcher.communicate(timeout=30)
        finally:
            if launcher.poll() is None:
                launcher.kill()
    assert launcher.returncode == 0
    assert "RESULT interrupted SIGTERM received" in out
    assert "WAYPOINTS 5" in out  # the table of what was flown survives (issue 12, item 8)
    records = read_run_records(bag)
    assert [r.phase for r in records] == ["start", "end"]
    assert yaml.safe_load(records[1].result_yaml)["status"] == "interrupted"
    n = len(read_topic_arrays(bag, "/cf1/ground_truth/odom")["t"])
    assert 100 < n < 8665  # stopped in flight, not at the end of the plan


def test_sigkilled_recorder_bag_is_salvaged_losing_at_most_a_second(tmp_path):
    """The sim time at the kill comes from /clock, read by this test (a sixth participant,
    created after the five so that discovery with the shipped profile still works)."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data
    from rosgraph_msgs.msg import Clock

    from crazyflie_sil.bag.salvage import salvage
    from crazyflie_sil.nodes.testing import ros_context

    plan = load_plan("A")
    logs, bag = tmp_path / "logs", tmp_path / "bag"
    mark: dict[str, float] = {}

    def kill_recorder(procs):
        def run():
            _wait_for_data(bag)
            with ros_context(domain) as ctx:
                node = Node("clock_probe", context=ctx)
                clock: list[float] = []
                node.create_subscription(Clock, "/clock", lambda m: clock.append(
                    m.clock.sec + m.clock.nanosec * 1e-9), qos_profile_sensor_data)
                ex = SingleThreadedExecutor(context=ctx)
                ex.add_node(node)
                deadline = time.monotonic() + 30
                while len(clock) < 20 and time.monotonic() < deadline:
                    ex.spin_once(timeout_sec=0.05)
                procs["recorder"].send_signal(signal.SIGKILL)
                procs["recorder"].wait()
                mark["sim_at_kill"] = clock[-1] if clock else float("nan")
                ex.shutdown()
            procs["plant"].send_signal(signal.SIGTERM)  # end the rest of the run
        threading.Thread(target=run, daemon=True).start()

    with private_domain() as domain:
        run_graph(load_config("lab4", None, 0, None, plan.gains), plan, bag,
                  real_time_factor=1.0, timeout_s=2.0, domain_id=domain, log_dir=logs,
                  on_started=kill_recorder)
    assert not (bag / "metadata.yaml").exists()  # killed: the writer never closed it
    report = salvage(bag)
    assert not report.intact and report.messages > 0
    t = read_topic_arrays(bag, "/cf1/ground_truth/odom")["t"]
    last = t[-1] * 1e-9
    # at most about a second lost (the recorder flushes every 0.25 s wall / 0.5 s sim)
    assert mark["sim_at_kill"] - 1.0 <= last <= mark["sim_at_kill"] + 0.5
    assert [r.phase for r in read_run_records(bag)] == ["start"]


_INPROCESS = """
import sys
from pathlib import Path
from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.launch import run_graph
plan = load_plan("A")
r = run_graph(load_config("lab4", None, 0, None, plan.gains), plan, Path(sys.argv[1]),
              mode="inprocess", real_time_factor=1.0, domain_id=int(sys.argv[2]))
print("RESULT", r.status, r.reason, flush=True)
"""


def test_ctrl_c_stops_an_in_process_graph_with_a_closed_bag(tmp_path):
    bag = tmp_path / "bag"
    with private_domain() as domain:
        env = dict(os.environ, PYTHONPATH=str(ROOT))
        proc = subprocess.Popen([sys.executable, "-c", _INPROCESS, str(bag), str(domain)],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
        try:
            deadline = time.monotonic() + 60
            while not list(bag.glob("*.mcap")) or \
                    next(bag.glob("*.mcap")).stat().st_size < 200_000:
                assert time.monotonic() < deadline, "the in-process graph did not fly"
                time.sleep(0.02)
            proc.send_signal(signal.SIGINT)
            out, err = proc.communicate(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
    assert "RESULT interrupted SIGINT received" in out, err
    records = read_run_records(bag)
    assert [r.phase for r in records] == ["start", "end"]
    n = len(read_topic_arrays(bag, "/cf1/ground_truth/odom")["t"])
    assert n < 5000  # stopped at once, not at the end of the 17 s plan


def test_child_environment_keeps_dds_on_loopback_unless_asked():
    from crazyflie_sil.launch import child_env
    from crazyflie_sil.paths import dds_profile_path

    local = child_env("local", 42)
    assert local["FASTDDS_DEFAULT_PROFILES_FILE"] == str(dds_profile_path())
    assert local["ROS_DOMAIN_ID"] == "42" and local["RMW_IMPLEMENTATION"] == "rmw_fastrtps_cpp"
    system = child_env("system", None)
    assert system.get("FASTDDS_DEFAULT_PROFILES_FILE") == \
        os.environ.get("FASTDDS_DEFAULT_PROFILES_FILE")
    assert system.get("ROS_DOMAIN_ID") == os.environ.get("ROS_DOMAIN_ID")


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupted_fly_keeps_its_results_and_exit_code(tmp_path, sig, code):
    """fly on the graph, stopped by a signal: exit 130/143 as documented, the waypoint table
    printed and in summary.json (issue 12, item 8)."""
    import json

    out = tmp_path / "run"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "crazyflie_sil.cli", "fly", "--plan", "A",
                             "--inprocess", "--real-time-factor", "1", "--no-report",
                             "--out", str(out)], env=env, stdout=subprocess.PIPE, text=True)
    try:
        _wait_for_data(out / "bag")
        proc.send_signal(sig)
        text, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == code, text
    assert "status: interrupted" in text and "waypoint 5" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted" and len(summary["waypoints"]) == 5
