"""The ``plant`` node: owns simulated time and wraps :class:`crazyflie_sil.model.Plant`.

Lockstep (design.md §5): for tick k it publishes ``/clock`` = t_k, ``ground_truth/odom`` and
``ground_truth/rotors``, all stamped t_k, then waits for ``motors``
stamped t_k — and, on position ticks with a commander, for ``cmd_position`` stamped t_k,
which guarantees that a ``flight_status`` the commander sent for that tick has arrived —
before it integrates to t_{k+1}. The order of the checks after the controller is the fast
path's (``sim/fast.py``): complete → stop; plan timeout → stop; step; crashed → stop — the
end-of-flight rule of ``flight/status.py``.

Start: it publishes t_0 only when both ends of its own topics are matched and every node
of the run (sensors, controller, commander unless ``with_commander`` is false, recorder
unless ``record`` is false — the recorder-ready handshake) has announced itself on
``graph/ready``. It refuses to run (exit 3) if a peer's ``graph/ready`` says it is already in
a run (sensors and controller say so on their first tick, and the latched history hands that
to every later plant together with the ready messages it must wait for), or if another plant
already publishes ``ground_truth/odom`` in this namespace. t_0 is re-sent every
``resend_period_s`` until the first command arrives (discovery race); duplicates are ignored
downstream by stamp. A plant that never started publishes no ``ended`` status (it would end
another plant's run).

End: it publishes the latched ``plant/status`` ``ended`` with the cause and a reason; a
missing input for ``timeout_s`` wall seconds ends the run as ``stalled`` with a reason that
names the topic. ``real_time_factor`` 0 runs as fast as possible, r > 0 paces to r × wall.
"""

import json
import sys
import time
from typing import Any

from std_msgs.msg import String

from crazyflie_sil.bag.cdr import decode_string
from crazyflie_sil.flight.sequence import SequencePlan
from crazyflie_sil.flight.status import (
    FLIGHT_ENDS,
    FlightEnd,
    Status,
    end_of_flight,
    last_tick,
    timeout_reason,
)
from crazyflie_sil.model import Plant
from crazyflie_sil.nodes import wire
from crazyflie_sil.nodes.base import (
    EXIT_REFUSED,
    HOUSEKEEPING_PERIOD_S,
    SimClock,
    SimNode,
    main_for,
)
from crazyflie_sil.nodes.params import declare, declare_common, declare_plan, declare_vehicle
from crazyflie_sil.sensing.estimator import truth_fields
from crazyflie_sil.sim.ground import SequenceClock
from crazyflie_sil.sim.timing import timing
from crazyflie_sil.streams import STREAMS

WAITING, RUNNING, ENDED, REFUSED = "waiting", "running", "ended", "refused"
READY_LINE = "plant ready"
"""Logged once the plant's DDS participant and endpoints exist (the launcher waits for it)."""


class PlantNode(SimNode):
    """Plant node: physics and simulated time (``/clock``)."""

    NODE_NAME = "plant"

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(**node_kwargs)
        self.record, self.with_commander, self.timeout_s = declare_common(self)
        vehicle = declare_vehicle(self)
        self.plan = declare_plan(self, vehicle)
        self.rtf = declare(self, "real_time_factor", 0.0,
                           "0 = as fast as possible, r > 0 = r × real time", lo=0.0, hi=1e4)
        self.resend_period_s = declare(self, "resend_period_s", 0.5,
                                       "wall s between re-sends of t_0 until the first command",
                                       lo=0.001, hi=60.0)
        self.settle_s = declare(self, "settle_s", 1.0,
                                "wall s of discovery before t_0 (to see another plant)",
                                lo=0.0, hi=60.0)
        self.startup_timeout_s = declare(self, "startup_timeout_s", 60.0,
                                         "wall s to wait for the other nodes to be ready",
                                         lo=0.01, hi=1e5)
        self.sim_clock = SimClock()
        """Sets this node's clock, and those of the nodes in its process, to each tick's t."""
        self.sim_clock.drive(self)
        self.plant = Plant(vehicle)
        self.plant.reset()
        self.timing = timing(vehicle.dt)
        self.dt = vehicle.dt
        self.dt_ns = self.timing.dt_ns
        self.max_ticks = last_tick(self.plan.timeout, vehicle.dt)
        self.pub_clock = self.publisher_for(STREAMS.clock)
        self.pub_odom = self.publisher_for(STREAMS.ground_truth_odom)
        self.pub_rotors = self.publisher_for(STREAMS.ground_truth_rotors)
        self.pub_status = self.publisher_for(STREAMS.plant_status)
        self.subscription_for(STREAMS.motors, self._on_motors)
        # The commander's status first, then its setpoints: the plant needs the status
        # of tick K before it would step past it (module docstring).
        self.subscription_for(STREAMS.flight_status, self._on_flight_status, raw=False)
        self.sequence = isinstance(self.plan, SequencePlan)
        self._wait_ticks: frozenset[int] = frozenset()
        if self.sequence:
            # the ground station's message of each position tick, and of the plan's end tick
            # (not a position tick): the commander's status of that tick is in before it
            clock = SequenceClock.of(self.plan, vehicle.dt)
            self.max_ticks = clock.max_tick
            self._wait_ticks = frozenset((clock.complete_tick,))
            self.subscription_for(STREAMS.commands, self._on_commands)
            # the controller's record of its setpoint: matched (it waits for a reader),
            # not needed
            self.subscription_for(STREAMS.cmd_position, lambda data: None)
        else:
            self.subscription_for(STREAMS.cmd_position, self._on_cmd_position)
        self.expected_roles = {"sensors", "controller"} | (
            {"commander"} if self.with_commander else set()) | (
            {"recorder"} if self.record else set())
        self.ready_roles: set[str] = set()
        self.busy: dict[str, str] = {}  # role → node of peers already in another run
        self.strays: dict[str, str] = {}  # role → node of peers with another run_id
        self.create_subscription(String, wire.READY, self._on_ready, wire.LATCHED_QOS)
        self.motors_topic = self.resolve_topic_name(wire.MOTORS)
        self.cmd_topic = self.resolve_topic_name(wire.CMD_POSITION)
        self.odom_topic = self.pub_odom.topic
        self.state = WAITING
        self.k = 0
        self._pwm: tuple[float, ...] | None = None
        self._sp_tick = -1
        self._done: tuple[str, int] | None = None  # (status, tick) from flight_status
        self._got_first_command = False
        self._last_send = 0.0
        self._last_progress = 0.0
        self._wall0 = 0.0
        self.wall_time = 0.0
        self.resends = 0
        self.end_status: dict[str, Any] | None = None
        self.steady_timer(HOUSEKEEPING_PERIOD_S, self._housekeeping)
        self.get_logger().info(f"{READY_LINE}: waiting for "
                               f"{', '.join(sorted(self.expected_roles))}")

    # -- inputs ---------------------------------------------------------------------------
    def _on_motors(self, data: bytes) -> None:
        if self.state != RUNNING:
            return
        try:
            t, effort = wire.decode_joint_effort(data)
        except Exception as exc:  # noqa: BLE001 - a malformed message must not kill the run
            self.get_logger().warning(f"ignoring malformed {self.motors_topic}: {exc}")
            return
        k, rem = divmod(t, self.dt_ns)
        if rem or k != self.k or self._pwm is not None:
            return  # not this tick (a duplicate, an old stamp or off the tick grid)
        if len(effort) != 4:
            self.get_logger().warning(f"{self.motors_topic}: expected 4 efforts, got "
                                      f"{len(effort)}; ignored")
            return
        self._pwm = effort
        self._got_first_command = True
        self._advance()

    def _on_cmd_position(self, data: bytes) -> None:
        k, rem = divmod(wire.stamp_of(data), self.dt_ns)
        if not rem:
            self._commander_at(k)

    def _on_commands(self, data: bytes) -> None:
        try:
            k = json.loads(decode_string(data))["tick"]
        except (ValueError, KeyError, TypeError):
            return  # not the ground station's lockstep message (a user's command)
        if isinstance(k, int):
            self._commander_at(k)

    def _commander_at(self, k: int) -> None:
        """The commander's message of tick ``k`` arrived (its status of that tick before)."""
        if k > self._sp_tick:
            self._sp_tick = k
            if self.state == RUNNING and self._pwm is not None:
                self._advance()

    def _on_ready(self, msg: String) -> None:
        data = _parse(msg.data)
        role = data.get("role")
        if not isinstance(role, str):
            return
        if data.get("state") == "running" and self.state == WAITING:
            # a node already in a run, of this run id or another: a simulation flies here
            self.busy[role] = str(data.get("node", role))
            self._try_start(time.monotonic())
            return
        run = str(data.get("run", ""))
        if self.run_id and run != self.run_id:
            # a node of another run on this graph: not counted as ready, never waited for;
            # it refuses to join when it sees this plant's status (SimNode.check_run)
            if role not in self.strays:
                self.strays[role] = str(data.get("node", role))
                self.get_logger().warning(f"ignoring {self.strays[role]}: it belongs to run "
                                          f"{run or '(no run id)'!r}, not {self.run_id!r}")
            return
        self.ready_roles.add(role)

    def _on_flight_status(self, msg: String) -> None:
        status = _parse(msg.data)
        if status.get("status") in FLIGHT_ENDS and self._done is None:
            t = status.get("t", 0.0)
            tick = int(round(t / self.dt)) if isinstance(t, (int, float)) else self.k
            self._done = (str(status["status"]), tick)
            if self.state == RUNNING and self._pwm is not None:
                self._advance()

    # -- the tick -------------------------------------------------------------------------
    def _advance(self) -> None:
        """Step when tick k's inputs are complete (the fast path's order after control)."""
        k = self.k
        if (self.with_commander and self._sp_tick < k
                and (self.timing.is_position_tick(k) or k in self._wait_ticks)):
            return
        end = self._flight_end(k)
        if end is not None:
            self._end(end.status, end.reason)
            return
        pwm = self._pwm
        self._pwm = None
        try:
            self.plant.step(pwm)
        except ValueError as exc:
            self._end(Status.STALLED, f"bad motor command on {self.motors_topic} at "
                      f"t={k * self.dt:.3f} s: {exc}")
            return
        end = end_of_flight(k, self.max_ticks, False, self.plant.crashed, self.plan.timeout)
        self.k = k + 1
        if end is not None:
            self._end(end.status, end.reason)
            return
        if self.rtf > 0.0:
            delay = self._wall0 + self.k * self.dt / self.rtf - time.perf_counter()
            if delay > 0.0002:
                time.sleep(delay)
        self._publish_tick()

    def _flight_end(self, k: int) -> FlightEnd | None:
        """The end-of-flight rule after the controller answered tick ``k``: the commander's
        status of tick ``k`` or before (complete, or its own timeout), else the plan timeout
        (a run without a commander)."""
        if self._done is not None and self._done[1] <= k:
            status = Status(self._done[0])
            return FlightEnd(status, timeout_reason(self.plan.timeout)
                             if status == Status.TIMEOUT else "")
        return end_of_flight(k, self.max_ticks, False, "", self.plan.timeout)

    def _publish_tick(self) -> None:
        t = self.k * self.dt_ns
        p = self.plant
        pos, vel, quat, omega = p.position, p.velocity, p.quaternion, p.omega
        truth = truth_fields(pos, vel, quat, omega)
        enc = self.enc
        self.pub_odom.send(enc.odometry(t, truth.position, truth.orientation,
                                              truth.linear, truth.angular))
        self.pub_rotors.send(enc.rotors(t, p.rotor_speed, p.rotor_thrust))
        self.pub_clock.send(enc.clock(t))
        self.sim_clock.set(t)
        now = time.monotonic()
        self._last_send = now
        self._last_progress = now

    # -- start, house-keeping, end --------------------------------------------------------
    def _housekeeping(self) -> None:
        now = time.monotonic()
        if self.state == WAITING:
            self._try_start(now)
        elif self.state == RUNNING:
            if (self.k == 0 and not self._got_first_command
                    and now - self._last_send >= self.resend_period_s):
                self.resends += 1
                self._publish_tick()
            elif now - self._last_progress > self.timeout_s:
                self._end(Status.STALLED, self._missing())

    def _try_start(self, now: float) -> None:
        if self.state != WAITING:
            return
        why = ""
        if self.busy:
            why = "the nodes here are in its run already (" + ", ".join(
                f"{node} is running" for node in sorted(self.busy.values())) + ")"
        elif self.count_publishers(wire.GT_ODOM) > 1:
            why = f"it publishes {self.odom_topic}"
        if why:
            self.state = REFUSED
            self.fail(f"another plant flies in namespace {self.get_namespace()}: {why}; "
                      f"refusing to start a second simulation (use -r __ns:=/cf2 for a "
                      f"second vehicle)", EXIT_REFUSED)
            return
        if now - self._created < self.settle_s:
            return
        missing = self.expected_roles - self.ready_roles
        if not self.gate_open() or missing:
            if now - self._created > self.startup_timeout_s:
                # Nothing ran, so no "ended" status: it would end another plant's run.
                what = [f"not ready: {', '.join(sorted(missing))}"] if missing else []
                self.state = ENDED
                self.fail(f"no start within {self.startup_timeout_s:g} s: "
                          f"{'; '.join(what + self.unmatched())}")
            return
        self.state = RUNNING
        self.get_logger().info(f"starting the run {now - self._created:.2f} s after start-up "
                               f"(plan {self.plan.name}, real-time factor "
                               f"{self.rtf:g}{' = as fast as possible' if not self.rtf else ''})")
        self.send_json(self.pub_status, {"state": "running", "run": self.run_id, "tick": 0,
                                         "t": 0.0})
        self._wall0 = time.perf_counter()
        self._publish_tick()

    def _missing(self) -> str:
        t = self.k * self.dt
        if self._pwm is None:
            topic = self.motors_topic
            n = self.count_publishers(wire.MOTORS)
            who = f"{n} publisher(s)" if n else "no publisher: the controller is gone"
            hint = (f"; the controller waits for {self.cmd_topic} on this tick"
                    if self.with_commander and self.timing.is_position_tick(self.k) else "")
        else:
            topic = self.cmd_topic
            n = self.count_publishers(wire.CMD_POSITION)
            who = f"{n} publisher(s)" if n else "no publisher: the commander is gone"
            hint = ""
        return (f"wall-clock timeout: no {topic} stamped t={t:.3f} s within "
                f"{self.timeout_s:g} s ({who}{hint})")

    def _end(self, cause: Status, reason: str = "") -> None:
        if self.state == ENDED:
            return
        was_running = self.state == RUNNING
        self.state = ENDED
        self.wall_time = time.perf_counter() - self._wall0 if was_running else 0.0
        status = {"state": "ended", "run": self.run_id, "cause": cause.value,
                  "reason": reason, "tick": self.k,
                  "t": round(self.k * self.dt, 9), "wall_time": self.wall_time,
                  "resends": self.resends, "published": dict(self.published)}
        self.end_status = status
        self.send_json(self.pub_status, status)
        if cause == Status.STALLED:
            self.get_logger().error(reason)
            self.exit_code = 1
        else:
            rtf = self.k * self.dt / self.wall_time if self.wall_time > 0 else 0.0
            self.get_logger().info(f"run ended: {cause}{f' ({reason})' if reason else ''} at "
                                   f"t={self.k * self.dt:.3f} s, {rtf:.2f}x real time")
        self.finished = True

    def on_blocked(self, exc: Exception) -> None:
        self._end(Status.STALLED, str(exc))

    def request_stop(self, reason: str) -> None:
        if self.state == RUNNING:
            self._end(Status.INTERRUPTED, f"{reason} received")
        self.state = ENDED
        self.finished = True

    def report(self) -> dict[str, Any]:
        out = super().report()
        out["end"] = self.end_status
        return out


def _parse(text: str) -> dict[str, Any]:
    import json

    try:
        data = json.loads(text)
    except ValueError:
        return {}
    return data if isinstance(data, dict) else {}


def main(argv: list[str] | None = None) -> int:
    """Entry point ``plant = crazyflie_sil.nodes.plant:main``."""
    return main_for(PlantNode, argv)


if __name__ == "__main__":
    sys.exit(main())
