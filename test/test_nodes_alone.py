"""Each node alone, in one process, against scripted peers (plain rclpy nodes, typed messages).

Why: the lockstep contract of design.md §5–§6 is per node — answer each stamp once, ignore
stamps already processed, wait for the right inputs, say which input is missing — and a
scripted peer can hold back, repeat or drop messages that the real graph never would.
The values each node computes are checked against its core object called directly.
"""

import json
from pathlib import Path

import pytest
import yaml
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String

from crazyflie_sil.config import load_config
from crazyflie_sil.flight.plan import load_plan, plan_from_dict
from crazyflie_sil.model import Plant
from crazyflie_sil.nodes import wire
from crazyflie_sil.nodes.commander import CommanderNode
from crazyflie_sil.nodes.controller import ControllerNode
from crazyflie_sil.nodes.plant import EXIT_REFUSED, PlantNode
from crazyflie_sil.nodes.recorder import RecorderNode
from crazyflie_sil.nodes.sensors import SensorsNode
from crazyflie_sil.nodes.testing import private_domain, ros_context, spin_until
from crazyflie_sil.sensing.estimator import OdomFields, Sensors, truth_fields
from crazyflie_sil.sim.onboard import OnboardController
from crazyflie_sil.sim.timing import Timing

_POS = Timing().is_position_tick  # the 2 ms plant's position ticks

pytestmark = [pytest.mark.graph,
              pytest.mark.filterwarnings("ignore:module 'sre_:DeprecationWarning")]
DT_NS = 2_000_000


@pytest.fixture
def ros():
    """(context, executor) on a domain of this test's own."""
    with private_domain() as domain, ros_context(domain) as ctx:
        ex = EventsExecutor(context=ctx)
        try:
            yield ctx, ex
        finally:
            ex.shutdown(timeout_sec=1.0)


def _args(*more: str) -> dict:
    return {"use_global_arguments": False,
            "cli_args": ["--ros-args", "-p", "record:=false", *more]}


def _plan_file(tmp_path: Path, timeout: float = 10.0, hold: float = 0.2) -> str:
    plan = {"name": "short", "timeout": timeout, "gains": dict(load_plan("A").gains),
            "waypoints": [{"position": [0.0, 0.0, 0.3], "hold": hold}]}
    path = tmp_path / "plan.yaml"
    path.write_text(yaml.safe_dump(plan))
    return str(path)


def _stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _set_stamp(msg, t: int):
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t, 1_000_000_000)
    return msg


class Peer(Node):
    """A scripted peer: records what it receives by topic, publishes typed messages."""

    def __init__(self, context, subs: dict, pubs: dict) -> None:
        super().__init__("peer", namespace="cf1", context=context)
        self.got: dict[str, list] = {t: [] for t in subs}
        for topic, cls in subs.items():
            qos = wire.LATCHED_QOS if cls is String else wire.STREAM_QOS
            self.create_subscription(cls, topic, self.got[topic].append, qos)
        self.pub = {t: self.create_publisher(cls, t, wire.LATCHED_QOS if cls is String
                                             else wire.STREAM_QOS) for t, cls in pubs.items()}
        self._ready = self.create_publisher(String, wire.READY, wire.LATCHED_QOS)

    def announce(self, *roles: str, running: bool = False, run: str | None = None) -> None:
        """Stand in for those nodes in the plant's start handshake (``running``: as nodes
        that are in a run already; ``run``: as nodes of that run_id)."""
        for role in roles:
            self._ready.publish(String(data=json.dumps(
                {"role": role} if run is None else {"role": role, "run": run})))
            if running:
                self._ready.publish(String(data=json.dumps(
                    {"role": role, "node": f"/cf1/{role}", "state": "running"})))


def _ended(peer: Peer) -> dict | None:
    for msg in peer.got.get(wire.PLANT_STATUS, []):
        status = json.loads(msg.data)
        if status["state"] == "ended":
            return status
    return None


# -- plant ------------------------------------------------------------------------------
class MotorScript:
    """Answers each new ground-truth stamp with a fixed PWM (after ``ignore_first`` t_0s)."""

    def __init__(self, peer: Peer, pwm: float, ignore_first: int = 0, stop_after: int = 10**9):
        self.peer, self.pwm, self.ignore, self.stop_after = peer, pwm, ignore_first, stop_after
        self.answered: set[int] = set()
        peer.create_subscription(Odometry, wire.GT_ODOM, self.on_truth, wire.STREAM_QOS)

    def on_truth(self, msg: Odometry) -> None:
        t = _stamp(msg)
        if self.ignore > 0:
            self.ignore -= 1
            return
        if t in self.answered or len(self.answered) >= self.stop_after:
            return
        self.answered.add(t)
        js = JointState(name=["m1", "m2", "m3", "m4"], effort=[self.pwm] * 4)
        self.peer.pub[wire.MOTORS].publish(_set_stamp(js, t))


def _plant_peer(ctx):
    peer = Peer(ctx, {wire.CLOCK: Clock, wire.GT_ODOM: Odometry, wire.PLANT_STATUS: String,
                      wire.GT_ROTORS: JointState}, {wire.MOTORS: JointState})
    peer.announce("sensors", "controller")
    return peer


def test_plant_resends_t0_then_steps_to_the_plan_timeout(ros, tmp_path):
    ctx, ex = ros
    peer = _plant_peer(ctx)
    MotorScript(peer, 50000.0, ignore_first=2)
    plant = PlantNode(context=ctx, **_args("-p", "with_commander:=false",
                                           "-p", f"plan:={_plan_file(tmp_path, timeout=0.1)}",
                                           "-p", "resend_period_s:=0.05", "-p", "settle_s:=0.0"))
    for n in (peer, plant):
        ex.add_node(n)
    spin_until(ex, lambda: _ended(peer) is not None, what="the plant's end")
    end = _ended(peer)
    assert end["cause"] == "timeout" and end["tick"] == 50
    assert plant.resends >= 2
    clocks = [m.clock.sec * 10**9 + m.clock.nanosec for m in peer.got[wire.CLOCK]]
    distinct = sorted(set(clocks))
    assert distinct == [k * DT_NS for k in range(51)]
    assert len(clocks) == 51 + plant.resends == end["published"]["/clock"]
    # the physics equals the core plant stepped with the same commands
    ref = Plant(plant.plant.params)
    for _ in range(50):
        ref.step((50000.0,) * 4)
    assert plant.plant.position == ref.position and plant.plant.velocity == ref.velocity
    last = peer.got[wire.GT_ODOM][-1]
    assert _stamp(last) == 50 * DT_NS
    truth = truth_fields(ref.position, ref.velocity, ref.quaternion, ref.omega)
    p, o, tw = last.pose.pose.position, last.pose.pose.orientation, last.twist.twist
    assert (p.x, p.y, p.z) == truth.position
    assert (o.w, o.x, o.y, o.z) == truth.orientation
    assert (tw.linear.x, tw.linear.y, tw.linear.z) == truth.linear  # body frame
    assert (tw.angular.x, tw.angular.y, tw.angular.z) == truth.angular


def test_plant_stalls_naming_the_missing_topic(ros, tmp_path):
    ctx, ex = ros
    peer = _plant_peer(ctx)
    MotorScript(peer, 0.0, stop_after=5)
    plant = PlantNode(context=ctx, **_args("-p", "with_commander:=false", "-p", "timeout_s:=0.3",
                                           "-p", f"plan:={_plan_file(tmp_path)}",
                                           "-p", "settle_s:=0.0"))
    for n in (peer, plant):
        ex.add_node(n)
    spin_until(ex, lambda: _ended(peer) is not None, what="the plant's end")
    end = _ended(peer)
    assert end["cause"] == "stalled" and end["tick"] == 5, end
    assert "/cf1/motors" in end["reason"] and "t=0.010" in end["reason"]
    assert "within 0.3 s" in end["reason"] and plant.exit_code == 1


def test_plant_reports_a_crash_and_paces_at_real_time(ros, tmp_path):
    ctx, ex = ros
    peer = _plant_peer(ctx)
    MotorScript(peer, 65535.0)
    plan = tmp_path / "low.yaml"
    plan.write_text(yaml.safe_dump({"name": "low", "waypoints": [{"position": [0.0, 0.0, 0.1],
                                                                  "hold": 1.0}]}))
    plant = PlantNode(context=ctx, **_args("-p", "with_commander:=false",
                                           "-p", "vehicle.bbox_z:=0.2",
                                           "-p", "real_time_factor:=1.0",
                                           "-p", f"plan:={plan}", "-p", "settle_s:=0.0"))
    for n in (peer, plant):
        ex.add_node(n)
    spin_until(ex, lambda: _ended(peer) is not None, what="the plant's end")
    end = _ended(peer)
    assert end["cause"] == "crashed" and "bounding box" in end["reason"]
    sim = end["tick"] * 0.002
    # paced: not faster than real time (a lower bound, which a loaded machine only helps)
    assert end["wall_time"] >= 0.95 * sim
    # the crashed state is not published: ground truth stops at the tick before
    assert _stamp(peer.got[wire.GT_ODOM][-1]) == (end["tick"] - 1) * DT_NS


def test_a_second_plant_in_the_namespace_is_refused(ros, tmp_path):
    ctx, ex = ros
    peer = _plant_peer(ctx)
    MotorScript(peer, 0.0)
    plan = _plan_file(tmp_path)
    first = PlantNode(context=ctx, **_args("-p", "with_commander:=false", "-p", f"plan:={plan}",
                                           "-p", "real_time_factor:=1.0"))
    for n in (peer, first):
        ex.add_node(n)
    spin_until(ex, lambda: first.k > 10, what="the first plant to run")
    second = PlantNode(context=ctx, **_args("-p", "with_commander:=false",
                                            "-p", f"plan:={plan}"))
    ex.add_node(second)
    spin_until(ex, lambda: second.finished, what="the second plant to give up")
    assert second.exit_code == EXIT_REFUSED and "another plant" in second.error
    assert second.published["/cf1/ground_truth/odom"] == 0
    k = first.k
    spin_until(ex, lambda: first.k > k + 10, what="the first plant to go on")
    first.request_stop("test")
    assert _ended(peer) is None or _ended(peer)["cause"] == "interrupted"


def test_a_plant_refuses_peers_that_are_in_a_run_already(ros, tmp_path):
    """No other plant is visible (it may not be discovered yet): the peers' latched
    graph/ready says they are running, and that alone makes the plant refuse."""
    ctx, ex = ros
    peer = _plant_peer(ctx)
    peer.announce("controller")
    peer.announce("sensors", running=True)
    MotorScript(peer, 0.0)
    plant = PlantNode(context=ctx, **_args("-p", "with_commander:=false",
                                           "-p", f"plan:={_plan_file(tmp_path)}"))
    for n in (peer, plant):
        ex.add_node(n)
    spin_until(ex, lambda: plant.finished, what="the plant to refuse")
    assert plant.exit_code == EXIT_REFUSED and "another plant" in plant.error
    assert "/cf1/sensors is running" in plant.error
    assert plant.published["/cf1/ground_truth/odom"] == 0 and _ended(peer) is None


def test_a_node_of_another_run_is_ignored_then_refused_not_obeyed(ros, tmp_path):
    """Two runs on one graph on purpose (same domain and namespace): the plant of run A does
    not count run B's ready controller, and run B's sensors, seeing run A's plant, refuse
    (exit 3) without publishing anything into run A."""
    ctx, ex = ros
    peer = Peer(ctx, {wire.CLOCK: Clock, wire.GT_ODOM: Odometry, wire.PLANT_STATUS: String,
                      wire.GT_ROTORS: JointState}, {wire.MOTORS: JointState})
    peer.announce("sensors", "controller", run="B")
    MotorScript(peer, 0.0)
    plant = PlantNode(context=ctx, **_args("-p", "with_commander:=false", "-p", "run_id:=A",
                                           "-p", f"plan:={_plan_file(tmp_path)}",
                                           "-p", "settle_s:=0.0"))
    for n in (peer, plant):
        ex.add_node(n)
    spin_until(ex, lambda: set(plant.strays) == {"sensors", "controller"},
               what="the plant to see run B's nodes")
    assert plant.state == "waiting" and not plant.ready_roles
    peer.announce("sensors", "controller", run="A")
    spin_until(ex, lambda: plant.k > 10, what="run A to fly")
    stray = SensorsNode(context=ctx, **_args("-p", "with_commander:=false", "-p", "run_id:=B"))
    ex.add_node(stray)
    spin_until(ex, lambda: stray.finished, what="run B's sensors to refuse")
    assert stray.exit_code == EXIT_REFUSED and "'A'" in stray.error and "'B'" in stray.error
    assert sum(stray.published.values()) == 0
    k = plant.k
    spin_until(ex, lambda: plant.k > k + 10, what="run A to go on")
    plant.request_stop("test")
    stray.destroy_node()


def test_every_node_runs_on_sim_time_set_by_the_plant(ros, tmp_path):
    """use_sim_time is on by default; the plant sets its clock to each tick's t."""
    ctx, ex = ros
    peer = _plant_peer(ctx)
    MotorScript(peer, 0.0, stop_after=7)
    plant = PlantNode(context=ctx, **_args("-p", "with_commander:=false", "-p", "timeout_s:=0.3",
                                           "-p", f"plan:={_plan_file(tmp_path)}",
                                           "-p", "settle_s:=0.0"))
    sensors = SensorsNode(context=ctx, **_args("-p", "use_sim_time:=false"))
    assert plant.get_parameter("use_sim_time").value is True
    assert sensors.get_parameter("use_sim_time").value is False  # the user's word stands
    assert "/clock" not in [s.topic_name for s in plant.subscriptions]  # no self-echo
    for n in (peer, plant):
        ex.add_node(n)
    spin_until(ex, lambda: _ended(peer) is not None, what="the plant's end")
    assert plant.get_clock().now().nanoseconds == 7 * DT_NS  # the last tick published
    sensors.destroy_node()


def test_plant_does_not_start_without_its_recorder(ros, tmp_path):
    """record: true and nobody records /clock and the rotors: no t_0, a message, no 'ended'
    (a plant that never ran must not end anyone else's run)."""
    ctx, ex = ros
    peer = Peer(ctx, {wire.GT_ODOM: Odometry, wire.PLANT_STATUS: String}, {})
    peer.announce("sensors", "controller", "commander")
    plant = PlantNode(context=ctx, use_global_arguments=False, cli_args=[
        "--ros-args", "-p", f"plan:={_plan_file(tmp_path)}", "-p", "startup_timeout_s:=0.3"])
    for n in (peer, plant):
        ex.add_node(n)
    spin_until(ex, lambda: plant.finished, what="the plant to give up")
    assert plant.exit_code == 1 and "/clock" in plant.error and "rotors" in plant.error
    assert "not ready: recorder" in plant.error
    assert plant.published["/cf1/ground_truth/odom"] == 0 and _ended(peer) is None


# -- sensors ----------------------------------------------------------------------------
def test_sensors_answer_each_stamp_once_with_the_core_values(ros):
    ctx, ex = ros
    cfg = load_config("lab4", seed=3)
    peer = Peer(ctx, {wire.ODOM: Odometry, wire.IMU: Imu},
                {wire.GT_ODOM: Odometry})
    sensors = SensorsNode(context=ctx, **_args("-p", "with_commander:=false", "-p", "seed:=3"))
    for n in (peer, sensors):
        ex.add_node(n)
    spin_until(ex, sensors.gate_open, what="sensors to match the scripted reader")
    states = []
    for k in (0, 0, 1, 2, 1, 3):  # t_0 re-sent, tick 1 repeated late
        pos, lin = (0.1 * k, 0.0, 0.5), (0.2, -0.1 * k, 0.01 * k * k)
        quat = (0.99, 0.0, 0.1, 0.0)
        states.append((k, pos, lin, quat, (0.01, 0.02, 0.03 * k)))
        gt = Odometry()
        gt.header.frame_id, gt.child_frame_id = "map", "body"  # any frame ids decode
        p, o = gt.pose.pose.position, gt.pose.pose.orientation
        v, w = gt.twist.twist.linear, gt.twist.twist.angular
        p.x, p.y, p.z = pos
        o.w, o.x, o.y, o.z = quat
        v.x, v.y, v.z = lin
        w.x, w.y, w.z = states[-1][4]
        peer.pub[wire.GT_ODOM].publish(_set_stamp(gt, k * DT_NS))
        spin_until(ex, lambda k=k: sensors.last >= k, what=f"tick {k}")
    spin_until(ex, lambda: len(peer.got[wire.ODOM]) >= 4 and len(peer.got[wire.IMU]) >= 4,
               what="four estimates")
    assert [_stamp(m) for m in peer.got[wire.ODOM]] == [k * DT_NS for k in range(4)]
    ref = Sensors(cfg.sensing, 3, cfg.vehicle.dt, cfg.vehicle.gravity)
    seen = set()
    for (k, pos, lin, quat, omega) in states:
        if k in seen:
            continue
        seen.add(k)
        est = ref.measure(pos, quat, lin, omega)
        imu = ref.imu(est, quat)
        odom, im = peer.got[wire.ODOM][k], peer.got[wire.IMU][k]
        p, o = odom.pose.pose.position, odom.pose.pose.orientation
        assert (p.x, p.y, p.z) == est.position and (o.w, o.x, o.y, o.z) == est.orientation
        v = odom.twist.twist.linear
        assert (v.x, v.y, v.z) == est.linear
        a = im.linear_acceleration
        assert (a.x, a.y, a.z) == imu.linear_acceleration


# -- controller -------------------------------------------------------------------------
def _odom_msg(k: int, z: float) -> Odometry:
    m = Odometry()
    m.header.frame_id = "world"
    m.pose.pose.position.z = z
    m.pose.pose.orientation.w = 1.0
    return _set_stamp(m, k * DT_NS)


def test_controller_waits_for_the_setpoint_on_position_ticks(ros):
    ctx, ex = ros
    peer = Peer(ctx, {wire.MOTORS: JointState}, {wire.ODOM: Odometry,
                                                 wire.CMD_POSITION: PoseStamped})
    ctrl = ControllerNode(context=ctx, **_args())
    for n in (peer, ctrl):
        ex.add_node(n)
    spin_until(ex, ctrl.gate_open, what="the controller to match the scripted plant")
    ref = OnboardController(ctrl.variant, ctrl.firmware_params, 80.0)
    sp = (0.0, 0.0, 0.5, 0.0)
    expected = []
    for k in range(6):
        peer.pub[wire.ODOM].publish(_odom_msg(k, 0.01 * k))
        if _POS(k):
            spin_until(ex, lambda: ctrl._est is not None, what=f"odom {k}")
            for _ in range(20):  # no motors for a position tick without its setpoint
                ex.spin_once(timeout_sec=0.01)
            assert len(peer.got[wire.MOTORS]) == k
            cmd = PoseStamped()
            cmd.pose.position.z, cmd.pose.orientation.w = 0.5, 1.0
            peer.pub[wire.CMD_POSITION].publish(_set_stamp(cmd, k * DT_NS))
        est = OdomFields((0.0, 0.0, 0.01 * k), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0),
                         (0.0, 0.0, 0.0))
        expected.append(ref.step(k, est, sp if k >= 4 else None))
        spin_until(ex, lambda k=k: len(peer.got[wire.MOTORS]) > k, what=f"motors {k}")
    peer.pub[wire.ODOM].publish(_odom_msg(2, 0.0))  # an old stamp: ignored
    for _ in range(10):
        ex.spin_once(timeout_sec=0.01)
    got = [tuple(int(e) for e in m.effort) for m in peer.got[wire.MOTORS]]
    assert got == expected and len(got) == 6
    assert [_stamp(m) for m in peer.got[wire.MOTORS]] == [k * DT_NS for k in range(6)]


# -- commander --------------------------------------------------------------------------
def test_commander_setpoints_status_and_end_on_a_crash(ros, tmp_path):
    ctx, ex = ros
    peer = Peer(ctx, {wire.CMD_POSITION: PoseStamped, wire.FLIGHT_STATUS: String,
                      wire.FLIGHT_RESULT: String},
                {wire.ODOM: Odometry, wire.PLANT_STATUS: String})
    peer.create_subscription(PoseStamped, wire.CMD_POSITION, lambda m: None, wire.STREAM_QOS)
    cmd = CommanderNode(context=ctx, **_args("-p", f"plan:={_plan_file(tmp_path)}"))
    for n in (peer, cmd):
        ex.add_node(n)
    spin_until(ex, cmd.gate_open, what="the commander to match two setpoint readers")
    for k in range(12):
        peer.pub[wire.ODOM].publish(_odom_msg(k, 0.0))
    spin_until(ex, lambda: cmd.last == 11 and len(peer.got[wire.CMD_POSITION]) == 2
               and peer.got[wire.FLIGHT_STATUS], what="12 estimates answered")
    stamps = [_stamp(m) for m in peer.got[wire.CMD_POSITION]]
    assert stamps == [k * DT_NS for k in range(12) if _POS(k)]
    assert peer.got[wire.CMD_POSITION][0].pose.position.z == 0.3
    end = {"state": "ended", "cause": "crashed", "reason": "tilt past 90 deg", "tick": 12,
           "t": 0.024}
    peer.pub[wire.PLANT_STATUS].publish(String(data=json.dumps(end)))
    spin_until(ex, lambda: cmd.finished and peer.got[wire.FLIGHT_RESULT],
               what="the commander's result")
    status = [json.loads(m.data) for m in peer.got[wire.FLIGHT_STATUS]]
    assert [s["status"] for s in status] == ["flying", "crashed"]
    assert status[0]["t"] == 0.008 and status[1]["t"] == 0.024
    result = json.loads(peer.got[wire.FLIGHT_RESULT][0].data)
    assert result["status"] == "crashed" and result["reason"] == "tilt past 90 deg"


def test_commander_ends_the_flight_at_the_plan_timeout(ros, tmp_path):
    ctx, ex = ros
    peer = Peer(ctx, {wire.FLIGHT_STATUS: String, wire.FLIGHT_RESULT: String,
                      wire.CMD_POSITION: PoseStamped}, {wire.ODOM: Odometry})
    peer.create_subscription(PoseStamped, wire.CMD_POSITION, lambda m: None, wire.STREAM_QOS)
    cmd = CommanderNode(context=ctx, **_args("-p", f"plan:={_plan_file(tmp_path, timeout=0.02)}"))
    for n in (peer, cmd):
        ex.add_node(n)
    spin_until(ex, cmd.gate_open, what="setpoint readers")
    for k in range(11):
        peer.pub[wire.ODOM].publish(_odom_msg(k, 0.0))
    spin_until(ex, lambda: peer.got[wire.FLIGHT_RESULT], what="the result")
    status = [json.loads(m.data) for m in peer.got[wire.FLIGHT_STATUS]]
    assert status[-1]["status"] == "timeout" and status[-1]["t"] == 0.02
    assert "timeout" in json.loads(peer.got[wire.FLIGHT_RESULT][0].data)["reason"]


# -- recorder ---------------------------------------------------------------------------
def test_recorder_writes_what_it_receives_and_closes_at_the_end(ros, tmp_path):
    from crazyflie_sil.bag.reader import read_run_records, read_topic_arrays

    ctx, ex = ros
    bag = tmp_path / "bag"
    peer = Peer(ctx, {}, {wire.CLOCK: Clock, wire.GT_ODOM: Odometry, wire.ODOM: Odometry,
                          wire.FLIGHT_STATUS: String, wire.PLANT_STATUS: String,
                          wire.FLIGHT_RESULT: String})
    rec = RecorderNode(context=ctx, **_args("-p", f"out:={bag}", "-p", "quiet_s:=0.2"))
    for n in (peer, rec):
        ex.add_node(n)
    spin_until(ex, lambda: all(p.get_subscription_count() for p in peer.pub.values()),
               what="the recorder's readers")
    for k in range(3):
        c = Clock()
        c.clock.sec, c.clock.nanosec = divmod(k * DT_NS, 10**9)
        peer.pub[wire.CLOCK].publish(c)
        peer.pub[wire.GT_ODOM].publish(_odom_msg(k, 0.1 * k))
        peer.pub[wire.ODOM].publish(_odom_msg(k, 0.2 * k))
    peer.pub[wire.FLIGHT_STATUS].publish(String(data='{"status": "flying", "t": 0.004}'))
    peer.pub[wire.FLIGHT_RESULT].publish(String(data=json.dumps(
        {"status": "complete", "flight_time": 0.004, "waypoints": [], "reason": ""})))
    peer.pub[wire.PLANT_STATUS].publish(String(data=json.dumps(
        {"state": "ended", "cause": "complete", "tick": 2, "t": 0.004, "resends": 0,
         "published": {"/clock": 3, "/cf1/ground_truth/odom": 3}})))
    spin_until(ex, lambda: rec.finished, what="the recorder to finish")
    rec.close()
    odom = read_topic_arrays(bag, "/cf1/odom")
    assert list(odom["t"]) == [0, DT_NS, 2 * DT_NS] and odom["position"][2][2] == 0.4
    status = read_topic_arrays(bag, "/cf1/flight_status")
    assert list(status["t"]) == [2 * DT_NS]  # log time from the JSON's t
    records = read_run_records(bag)
    assert [r.phase for r in records] == ["start", "end"]
    assert yaml.safe_load(records[1].result_yaml)["status"] == "complete"
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in meta["topics_with_message_count"]}
    assert counts["/clock"] == 3 and counts["/cf1/ground_truth/odom"] == 3
    assert counts["/cf1/run_record"] == 2


def test_short_plan_helper_is_valid():
    plan = plan_from_dict(yaml.safe_load(Path(_plan_file(Path("/tmp"))).read_text()))
    assert plan.waypoints[0].position == (0.0, 0.0, 0.3)
