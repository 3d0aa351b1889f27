"""Sequence plans in the node graph (issue 11, item 3): the commander node is the ground
station, the controller node the drone; the bags equal the fast path's, and a user's own
rclpy node can command the drone on ``/cf1/commands`` when no commander is in the run."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from nav_msgs.msg import Odometry
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from std_msgs.msg import String

from crazyflie_sil import streams
from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import load_plan
from crazyflie_sil.flight.sequence import commands
from crazyflie_sil.launch import run_graph
from crazyflie_sil.nodes import wire
from crazyflie_sil.nodes.controller import ControllerNode
from crazyflie_sil.nodes.plant import PlantNode
from crazyflie_sil.nodes.sensors import SensorsNode
from crazyflie_sil.nodes.testing import private_domain, ros_context, spin_until, stream_differences
from crazyflie_sil.sim.fast import run_fast

pytestmark = [pytest.mark.graph,
              pytest.mark.filterwarnings("ignore:module 'sre_:DeprecationWarning")]

SHORT = {"name": "short_step", "timeout": 10.0, "gains": {}, "sequence": [
    {"takeoff": {"height": 0.5, "duration": 1.0}},
    {"go_to": {"position": [0.3, 0.0, 0.5], "yaw": 0.0, "duration": 1.0}},
    {"wait": 0.5},
    {"land": {"height": 0.0, "duration": 1.0}},
    {"stop": {}}]}
#: every stream a sequence plan's fast-path bag holds (but the run record)
STREAMS = [s.absolute("cf1") for s in streams.STREAMS.recorded(graph=False, sequence=True)
           if s.key != "run_record"]


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    """(plan, its file, the fast path's bag and result)."""
    tmp = tmp_path_factory.mktemp("short")
    path = tmp / "short_step.yaml"
    path.write_text(yaml.safe_dump(SHORT, sort_keys=False))
    plan = load_plan(str(path))
    ref = run_fast(load_config("lab4", None, 0, None, plan.gains), plan, tmp / "bag")
    assert ref.status == "complete" and ref.flight_time == 3.5
    return plan, path, tmp / "bag", ref


def _counts(bag: Path) -> dict[str, int]:
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {t["topic_metadata"]["name"]: t["message_count"]
            for t in info["topics_with_message_count"]}


@pytest.mark.parametrize("mode", ["inprocess", pytest.param("multiprocess",
                                                            marks=pytest.mark.slow)])
def test_a_sequence_plan_in_the_graph_is_the_fast_path(short, tmp_path, mode):
    plan, _, ref_bag, ref = short
    bag = tmp_path / "bag"
    with private_domain() as domain:
        result = run_graph(load_config("lab4", None, 0, None, plan.gains), plan, bag,
                           mode=mode, domain_id=domain)
    assert result.status == "complete", result.reason
    assert (result.flight_time, result.ticks, result.waypoints) == \
        (ref.flight_time, ref.ticks, ref.waypoints)
    assert stream_differences(ref_bag, bag, STREAMS) == {}
    counts = _counts(bag)
    assert counts["/cf1/events"] == len(commands(plan, 0.01)) == 4
    assert counts["/cf1/motors"] == result.ticks and counts["/cf1/flight_status"] == 1
    assert "/cf1/commands" not in counts  # the lockstep's plumbing is not recorded


class User(Node):
    """A user's own rclpy node: sends the drone a command, watches the ground truth."""

    def __init__(self, context) -> None:
        super().__init__("my_script", namespace="cf1", context=context)
        self.pub = self.create_publisher(String, "commands", wire.STREAM_QOS)
        self.top = 0.0
        self.events: list[dict] = []
        self.create_subscription(Odometry, "ground_truth/odom", self._on_truth,
                                 wire.STREAM_QOS)
        self.create_subscription(String, "events", lambda m: self.events.append(
            json.loads(m.data)), wire.STREAM_QOS)

    def _on_truth(self, msg: Odometry) -> None:
        self.top = max(self.top, msg.pose.pose.position.z)

    def send(self, name: str, **args: float) -> None:
        self.pub.publish(String(data=json.dumps({"commands": [{"name": name,
                                                               "args": args}]})))


def test_a_users_rclpy_node_commands_the_drone_without_a_commander(short, tmp_path):
    """The README's example: no commander in the run, a takeoff sent on /cf1/commands; the
    drone rises to the commanded height and the plant ends the run at the plan's timeout."""
    _, path, _, _ = short
    args = {"use_global_arguments": False, "cli_args": [
        "--ros-args", "-p", "record:=false", "-p", "with_commander:=false",
        "-p", f"plan:={path}", "-p", "settle_s:=0.0"]}
    with private_domain() as domain, ros_context(domain) as ctx:
        ex = EventsExecutor(context=ctx)
        user = User(ctx)
        nodes = [SensorsNode(context=ctx, **args), ControllerNode(context=ctx, **args),
                 PlantNode(context=ctx, **args)]
        plant = nodes[-1]
        for n in (user, *nodes):
            ex.add_node(n)
        try:
            spin_until(ex, lambda: plant.k > 1600, timeout_s=60.0,
                       what="the drone to boot (3.2 s simulated)")
            user.send("takeoff", height=0.4)  # not cflib's argument names: refused
            user.pub.publish(String(data="not json"))  # ignored, with a warning
            user.send("takeoff", absolute_height_m=0.4, duration_s=1.0)
            spin_until(ex, lambda: plant.finished, timeout_s=120.0, what="the plan's timeout")
        finally:
            ex.shutdown(timeout_sec=1.0)
    assert plant.end_status["cause"] == "timeout"
    assert 0.35 < user.top < 0.45
    controller = nodes[1]
    assert controller.uplink.handed == 2
    assert [(e["command"], e["accepted"]) for e in user.events] == [
        ("takeoff", False), ("takeoff", True)]
    assert "height" in user.events[0]["reason"]
