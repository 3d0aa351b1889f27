"""The ``controller`` node: the estimate and the setpoint → motor PWM, wrapping
:class:`crazyflie_sil.sim.onboard.OnboardController` (the firmware's cascaded PID).

Tick k runs when the ``odom`` estimate stamped t_k is here and — on a position tick
(``is_position_tick(k)``) with a commander in the run — the ``cmd_position`` stamped t_k;
between position ticks the last setpoint is held, as on the drone. It then publishes the
``controller/*`` stage outputs (attitude and rate setpoints and the thrust command before
mixing every tick, the velocity setpoint on position ticks, converted like the fast path
records them: deg → rad, legacy pitch → standard) and last ``motors`` stamped t_k, which
releases the plant.

Parameters are the firmware's own names (``posCtlPid.xKp``, ``pid_rate.roll_kd``,
``posCtlPid.thrustBase`` …, every one of ``firmware.default_params(variant)``).
Without a commander (``with_commander: false``) any ``cmd_position`` stamped at or before
t_k is used, so a scripted or hand-typed setpoint works.

For a sequence plan the node is the drone: the firmware's stabilizer
(:class:`~crazyflie_sil.sim.onboard.OnboardStabilizer`: commander arbitration, high-level
commander, controller) fed by :class:`~crazyflie_sil.sim.ground.Uplink`. On a position tick
it waits for the ground station's ``commands`` message of that tick (as for ``cmd_position``)
and hands its commands to the firmware in the next tick, at their millisecond, exactly as
the fast loop does; it publishes ``cmd_position`` itself (the position and yaw of the
setpoint the firmware's commander chose) and one ``events`` line per command handled.
Without a commander, a ``commands`` message without a ``tick`` (a user's node,
``{"commands": [{"name": "takeoff", "args": {...}}]}``) is handed over at the next tick.
"""

import json
import sys
from typing import Any

from crazyflie_sil.bag.cdr import decode_string
from crazyflie_sil.flight.sequence import SequencePlan
from crazyflie_sil.nodes import wire
from crazyflie_sil.nodes.base import HOUSEKEEPING_PERIOD_S, SimNode, main_for
from crazyflie_sil.nodes.params import (
    declare_common,
    declare_firmware,
    declare_plan,
    declare_timing,
)
from crazyflie_sil.sensing.estimator import OdomFields
from crazyflie_sil.sim.ground import Sent, Uplink
from crazyflie_sil.sim.onboard import (
    OnboardController,
    OnboardStabilizer,
    setpoint_of,
    setpoint_record,
)
from crazyflie_sil.streams import STREAMS as S


class ControllerNode(SimNode):
    """Controller node: the Crazyflie firmware's PID controller and power distribution."""

    NODE_NAME = "controller"

    def __init__(self, **node_kwargs: Any) -> None:
        super().__init__(**node_kwargs)
        self.record, self.with_commander, self.timeout_s = declare_common(self)
        plan = declare_plan(self)
        self.sequence = isinstance(plan, SequencePlan)
        self.variant, self.firmware_params, gyro = declare_firmware(self, plan)
        self.timing = declare_timing(self)
        self.dt_ns = self.timing.dt_ns
        self.pub_att = self.publisher_for(S.attitude_setpoint)
        self.pub_rate = self.publisher_for(S.rate_setpoint)
        self.pub_vel = self.publisher_for(S.velocity_setpoint)
        self.pub_thrust = self.publisher_for(S.thrust)
        self._thrust_msg = self.enc.packer(S.thrust, "effort")
        self.pub_motors = self.publisher_for(S.motors)
        self.subscription_for(S.odom, self._on_odom)
        if self.sequence:  # the drone's commander stage, fed by the ground station
            self.onboard: OnboardController | OnboardStabilizer = OnboardStabilizer(
                self.variant, self.firmware_params, gyro, dt=self.timing.dt)
            self.uplink = Uplink(self.onboard.stabilizer)
            self.pub_sp = self.publisher_for(S.cmd_position)
            self.pub_full = self.publisher_for(S.setpoint)
            self.pub_events = self.publisher_for(S.events)
            self._batches: dict[int, list[Sent]] = {}
            self._asap: list[dict[str, Any]] = []
            self.subscription_for(S.commands, self._on_commands)
        else:
            self.plan_yaw_deg = plan.yaw_deg
            self.onboard = OnboardController(self.variant, self.firmware_params, gyro,
                                             dt=self.timing.dt)
            self.subscription_for(S.cmd_position, self._on_setpoint)
        self.subscribe_plant_status()
        self.announce_ready()
        self.odom_topic = self.resolve_topic_name(wire.ODOM)
        self.cmd_topic = self.resolve_topic_name(wire.CMD_POSITION)
        self.commands_topic = self.resolve_topic_name(S.commands.topic)
        self.last = -1
        self._est: tuple[int, OdomFields] | None = None
        self._setpoints: dict[int, tuple[float, float, float, float]] = {}
        self.setpoint: tuple[float, float, float, float] | None = None
        self.steady_timer(HOUSEKEEPING_PERIOD_S * 5, self._housekeeping)

    def _on_odom(self, data: bytes) -> None:
        t, pose, twist = wire.decode_odometry(data)
        k, rem = divmod(t, self.dt_ns)
        if rem or k <= self.last:
            return
        self._est = (k, OdomFields((pose[0], pose[1], pose[2]),
                                   (pose[6], pose[3], pose[4], pose[5]),
                                   (twist[0], twist[1], twist[2]),
                                   (twist[3], twist[4], twist[5])))
        self._try()

    def _on_setpoint(self, data: bytes) -> None:
        t, p = wire.decode_pose_stamped(data)
        k, rem = divmod(t, self.dt_ns)
        if rem or k <= self.last:
            return
        yaw = wire.yaw_deg_of(p[3], p[4], p[5], p[6])
        if abs(yaw - self.plan_yaw_deg) < 1e-9:
            # The yaw travels as a quaternion; about a third of all yaws come back one ulp
            # off. The plan's yaw is restored exactly, so the flight equals the fast path's,
            # which hands the commander's number to the controller directly.
            yaw = self.plan_yaw_deg
        self._setpoints[k] = (p[0], p[1], p[2], yaw)
        if self._est is not None:
            self._try()

    def _on_commands(self, data: bytes) -> None:
        """A ``commands`` message: the ground station's batch of a tick (lockstep), or, without
        a commander in the run, commands to hand the firmware at the next tick."""
        try:
            msg = json.loads(decode_string(data))
            entries = msg["commands"]
            if not isinstance(entries, list) or not all(isinstance(c, dict) for c in entries):
                raise TypeError("commands: must be a list of mappings")
            tick = msg.get("tick")
            lockstep = self.with_commander and isinstance(tick, int)
            batch = [Sent.from_dict(c) for c in entries] if lockstep else []
        except (ValueError, KeyError, TypeError) as exc:
            self.get_logger().warning(f"ignoring a malformed {self.commands_topic}: {exc!r}")
            return
        if not lockstep:
            self._asap.extend(entries)
            return
        if tick > self.last:
            self._batches[tick] = batch
            if self._est is not None:
                self._try()

    def _try(self) -> None:
        if self.sequence:
            self._try_sequence()
            return
        if self._est is None:
            return
        k, est = self._est
        position_tick = self.timing.is_position_tick(k)
        if self._setpoints:
            if self.with_commander:
                if position_tick:
                    if k not in self._setpoints:
                        return  # wait for the commander's answer to this estimate
                    self.setpoint = self._setpoints.pop(k)
            else:
                due = [j for j in self._setpoints if j <= k]
                if due:
                    self.setpoint = self._setpoints[max(due)]
                    for j in due:
                        del self._setpoints[j]
        elif self.with_commander and position_tick:
            return
        if not self.may_run():
            return  # readers not matched, or the run not seen yet: the plant re-sends t_0
        pwm = self.onboard.step(k, est, self.setpoint)
        t = k * self.dt_ns
        if position_tick:
            self.pub_vel.send(self.enc.vector_world(t, self.onboard.fc.velocity_setpoint))
        self._publish_tick(k, pwm)

    def _publish_tick(self, k: int, pwm: tuple[int, int, int, int]) -> None:
        """Every tick's stage outputs, then ``motors`` (which releases the plant)."""
        fc = self.onboard.fc
        t = k * self.dt_ns
        enc = self.enc
        self.pub_att.send(enc.vector_world(t, wire.firmware_angles_to_ros(
            fc.attitude_setpoint)))
        self.pub_rate.send(enc.vector_body(t, wire.firmware_angles_to_ros(
            fc.rate_setpoint)))
        self.pub_thrust.send(self._thrust_msg(t, fc.thrust))
        self.pub_motors.send(enc.motors(t, pwm))
        self.last = k
        self._est = None
        self.note_input()  # the first: a plant started after this one refuses to run

    def on_run_seen(self) -> None:
        self._try()

    def _try_sequence(self) -> None:
        """Tick k of a sequence plan's drone: the firmware's stabilizer, handed the commands
        at their millisecond (:class:`~crazyflie_sil.sim.ground.Uplink`), as the fast loop."""
        if self._est is None:
            return
        k, est = self._est
        position_tick = self.timing.is_position_tick(k)
        batch: list[Sent] = []
        if self.with_commander and position_tick:
            if k not in self._batches:
                return  # wait for the ground station's message of this tick
            batch = self._batches[k]
        if not self.may_run():
            return  # readers not matched, or the run not seen yet: the plant re-sends t_0
        self._batches.pop(k, None)
        if self._asap:  # a user's commands (no commander): at this tick's first millisecond
            now_ms = self.timing.firmware_per_plant * k
            self.uplink.receive([Sent(now_ms, None, str(c.get("name")), c.get("args") or {})
                                 for c in self._asap])
            self._asap = []
        onboard = self.onboard
        assert isinstance(onboard, OnboardStabilizer)
        pwm = onboard.step(k, est, self.uplink)
        if batch:  # handed over in tick k + 1, as on the fast path
            self.uplink.receive(batch)
        t = k * self.dt_ns
        enc = self.enc
        if position_tick:
            stab = onboard.stabilizer
            self.pub_vel.send(enc.vector_world(t, onboard.fc.velocity_setpoint))
            self.pub_sp.send(enc.pose_setpoint(t, setpoint_of(stab)))
            self.pub_full.send(enc.encode(S.setpoint, t, position=setpoint_record(stab)))
        for text in self.uplink.drain():
            self.pub_events.send_text(text)
        self._publish_tick(k, pwm)

    def _housekeeping(self) -> None:
        if not self._started and self._est is not None:
            self._try()  # inputs held back by the start gate
        limit = self.input_overdue()
        if limit is not None:
            k = self.last + 1
            commander_topic = self.commands_topic if self.sequence else self.cmd_topic
            waiting = (commander_topic if self._est is not None and self.with_commander
                       and self.timing.is_position_tick(k) else self.odom_topic)
            self.fail(f"no {waiting} stamped t={k * self.dt_ns * 1e-9:.3f} s for {limit:g} s "
                      "(wall clock)")


def main(argv: list[str] | None = None) -> int:
    """Entry point ``controller = crazyflie_sil.nodes.controller:main``."""
    return main_for(ControllerNode, argv)


if __name__ == "__main__":
    sys.exit(main())
