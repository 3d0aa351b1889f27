"""The ``commander`` node: the waypoint state machine, wrapping
:class:`crazyflie_sil.flight.commander.Commander` — or, for a sequence plan, the ground
station (:class:`crazyflie_sil.sim.ground.GroundStation`), which sends the drone on every
position tick the plan's commands that are due on ``commands`` (JSON; the controller node,
the drone, hands them to the firmware) and ends the flight at the plan's end.

It reads every ``odom`` stamp (cheap: the stamp only) and, on a position tick, the estimated
position; it answers with ``cmd_position`` stamped t_k, published *after* a status change of
that tick on ``flight_status`` (latched), so the plant, which waits for the setpoint, has the
status by then. On the plan's timeout tick it ends the flight as ``timeout``; when the plant
ends the run (crash, stall, interrupt) it ends the flight with that status. Its summary
(status, flight time, time per waypoint, reason) goes out once on the latched
``flight_result``.
"""

import sys
from typing import Any

from crazyflie_sil.flight.commander import COMPLETE, Commander
from crazyflie_sil.flight.sequence import SequencePlan
from crazyflie_sil.flight.status import Status, end_of_flight, last_tick, status_of_cause
from crazyflie_sil.nodes import wire
from crazyflie_sil.nodes.base import HOUSEKEEPING_PERIOD_S, SimNode, main_for
from crazyflie_sil.nodes.params import declare_common, declare_plan, declare_timing
from crazyflie_sil.sim.ground import GroundStation, SequenceClock
from crazyflie_sil.sim.ground import status_text as ground_status_text
from crazyflie_sil.streams import STREAMS


class CommanderNode(SimNode):
    """Commander node: flight plan, hold/pass rules, flight time."""

    NODE_NAME = "commander"

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(**node_kwargs)
        self.record, _, self.timeout_s = declare_common(self)
        self.timing = declare_timing(self)
        self.dt = self.timing.dt
        self.plan = declare_plan(self)
        self.dt_ns = self.timing.dt_ns
        self.sequence = isinstance(self.plan, SequencePlan)
        self.result: dict[str, Any] | None = None
        self.pub_status = self.publisher_for(STREAMS.flight_status)
        self.pub_result = self.publisher_for(STREAMS.flight_result)
        if self.sequence:
            self.ground = GroundStation(self.plan, self.dt)
            self.clock = SequenceClock.of(self.plan, self.dt)
            self.max_tick = self.clock.max_tick
            self.pub_commands = self.publisher_for(STREAMS.commands)
        else:
            self.commander = Commander(self.plan, self.dt)
            self.max_tick = last_tick(self.plan.timeout, self.dt)
            self.pub_sp = self.publisher_for(STREAMS.cmd_position)
        self.subscription_for(STREAMS.odom, self._on_odom)
        self.subscribe_plant_status()
        self.announce_ready()
        self.odom_topic = self.resolve_topic_name(wire.ODOM)
        self.last = -1
        self._pending: tuple[int, bytes] | None = None
        self.steady_timer(HOUSEKEEPING_PERIOD_S * 5, self._housekeeping)

    def _on_odom(self, data: bytes) -> None:
        k, rem = divmod(wire.stamp_of(data), self.dt_ns)
        if rem or k <= self.last:
            return
        self.note_input(announce=False)
        if self.result is not None if self.sequence else self.commander.done:
            self.last = k
            return
        if self.timing.is_position_tick(k) and not self.may_run():
            self._pending = (k, data)  # hold until matched and this run's plant has started
            return
        self._tick(k, data)

    def _tick(self, k: int, data: bytes) -> None:
        if self.sequence:
            self._ground_tick(k)
            return
        self.last = k
        c = self.commander
        if self.timing.is_position_tick(k):
            _, pose, _ = wire.decode_odometry(data)
            if c.update(k, (pose[0], pose[1], pose[2])):
                self._status(k)
            self.pub_sp.send(self.enc.pose_setpoint(k * self.dt_ns, c.setpoint()))
        end = end_of_flight(k, self.max_tick, c.status == COMPLETE, "", self.plan.timeout)
        if end is None:
            return
        if not c.done:  # the timeout ends the flight here; complete was sent by update
            c.end(k, end.status)
            self._status(k)
        self._result(end.reason)

    def _ground_tick(self, k: int) -> None:
        """A sequence plan's tick ``k``: its end (status first), then on a position tick, or
        on the plan's end tick, the lockstep's ``commands`` message with what is due."""
        self.last = k
        clock = self.clock
        end = end_of_flight(k, self.max_tick, k >= clock.complete_tick, "", self.plan.timeout)
        if end is not None:
            self._ground_end(k, end.status, end.reason)
        position_tick = self.timing.is_position_tick(k)
        if position_tick or k == clock.complete_tick:
            due = self.ground.due(k) if position_tick and end is None else []
            self.pub_commands.send_text(wire.dumps(
                {"tick": k, "t": round(k * self.dt, 9),
                 "commands": [c.to_dict() for c in due]}))

    def _ground_end(self, k: int, status: Status, reason: str) -> None:
        if self.result is None:
            self.pub_status.send_text(ground_status_text(status, k * self.dt))
            self.result = {"status": status.value,
                           "flight_time": self.clock.flight_time_at(status, k),
                           "waypoints": [], "reason": reason, "commands": self.ground.sent}
            self.send_json(self.pub_result, self.result)

    def _status(self, k: int) -> None:
        # exactly the fast path's text (sim/fast.py records status_text unchanged)
        self.pub_status.send_text(self.commander.status_text(k * self.dt))

    def _result(self, reason: str) -> None:
        if self.result is None:
            self.result = {**self.commander.summary(), "reason": reason}
            self.send_json(self.pub_result, self.result)

    def on_run_end(self, status: dict[str, Any]) -> None:
        if self.sequence:
            self._ground_end(int(status.get("tick", self.last)),
                             status_of_cause(str(status.get("cause")), Status.TIMEOUT),
                             str(status.get("reason", "")))
            self.finished = True
            return
        c = self.commander
        if not c.done:
            tick = int(status.get("tick", self.last))
            c.end(tick, status_of_cause(str(status.get("cause")), Status.TIMEOUT))
            self._status(tick)
            self._result(str(status.get("reason", "")))
        self.finished = True

    def on_run_seen(self) -> None:
        self._housekeeping()

    def _housekeeping(self) -> None:
        if self._pending is not None and self.may_run():
            k, data = self._pending
            self._pending = None
            self._tick(k, data)
        limit = self.input_overdue()
        if limit is not None:
            self.fail(f"no {self.odom_topic} after t={self.last * self.dt:.3f} s for "
                      f"{limit:g} s (wall clock): is the plant or the sensors node gone?")

    def report(self) -> dict[str, Any]:
        """The node's report; if the run was stopped before the flight ended (a signal, the
        launcher stopping the graph), the waypoints flown so far (``partial``), so that an
        interrupted run still prints and records its table."""
        out = super().report()
        if self.sequence:
            out["result"] = self.result
            if self.result is None and self.last >= 0:  # the flight time so far, as --fast
                out["result"] = {"status": Status.FLYING.value, "flight_time":
                                 self.clock.flight_time_at(Status.INTERRUPTED, self.last),
                                 "waypoints": [], "reason": "", "partial": True,
                                 "commands": self.ground.sent}
        elif self.result is None and self.commander.records:
            out["result"] = {**self.commander.summary(), "reason": "", "partial": True}
        else:
            out["result"] = self.result
        return out


def main(argv: list[str] | None = None) -> int:
    """Entry point ``commander = crazyflie_sil.nodes.commander:main``."""
    return main_for(CommanderNode, argv)


if __name__ == "__main__":
    sys.exit(main())
