"""The in-process fast path: plant → sensing → commander → controller, tick by tick.

One plain loop over the same core objects the ROS nodes wrap (design.md §5 order: the plant
publishes t_k, sensors answer with the estimate of t_k, the commander answers on position
ticks, the controller answers with motors at t_k, the plant integrates to t_{k+1}). No DDS,
no serialisation in the loop: every published value is appended to a :class:`TickLog`, which
encodes and writes whole blocks vectorised (``bag/``), so recording costs little per tick.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from crazyflie_sil.config import RunConfig
from crazyflie_sil.flight.commander import COMPLETE, CRASHED, TIMEOUT, Commander
from crazyflie_sil.flight.plan import FlightPlan
from crazyflie_sil.model import Plant
from crazyflie_sil.model.frames import rotate_inverse
from crazyflie_sil.sensing.estimator import Sensors
from crazyflie_sil.sim.onboard import OnboardController
from crazyflie_sil.sim.recording import TickLog
from crazyflie_sil.sim.timing import is_position_tick


@dataclass
class RunResult:
    """What a flight produced: the commander's summary plus run bookkeeping."""

    status: str
    flight_time: float | None
    waypoints: list[dict[str, Any]]
    ticks: int
    sim_time: float
    wall_time: float
    reason: str = ""
    bag: Path | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def real_time_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf

    def to_dict(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "reason": self.reason,
            "flight_time": self.flight_time,
            "waypoints": self.waypoints,
            "ticks": self.ticks,
            "sim_time": round(self.sim_time, 6),
            "bag": str(self.bag) if self.bag else None,
        }


def run_fast(cfg: RunConfig, plan: FlightPlan, out: Path | str | None = None,
             namespace: str = "cf1", record: bool = True) -> RunResult:
    """Fly ``plan`` with ``cfg`` on the fast path; write a bag to ``out`` if recording."""
    dt = cfg.vehicle.dt
    plant = Plant(cfg.vehicle)
    plant.reset()
    sensors = Sensors(cfg.sensing, cfg.seed, dt, cfg.vehicle.gravity)
    onboard = OnboardController(cfg.firmware_variant, cfg.firmware_params, cfg.gyro_lpf_hz)
    commander = Commander(plan, dt)
    log = TickLog(Path(out), cfg, plan, namespace) if (record and out is not None) else None
    max_tick = int(round(plan.timeout / dt))
    fc = onboard.fc
    setpoint = None
    reason = ""
    wall0 = time.perf_counter()
    k = 0
    measure, control, integrate = sensors.measure, onboard.step, plant.step  # hot loop
    try:
        while True:
            pos, quat, omega = plant.position, plant.quaternion, plant.omega
            linear = rotate_inverse(quat, plant.velocity)  # ground_truth/odom's body twist
            est = measure(pos, quat, linear, omega)
            position_tick = is_position_tick(k)
            status_changed = False
            if position_tick:
                status_changed = commander.update(k, est.position)
                setpoint = commander.setpoint()
            pwm = control(k, est, setpoint)
            if log is not None:
                log.tick(k, position_tick, position=pos, quaternion=quat, linear=linear,
                         omega=omega, rotor_speed=plant.rotor_speed,
                         rotor_thrust=plant.rotor_thrust, est_position=est.position,
                         est_orientation=est.orientation, est_linear=est.linear,
                         est_angular=est.angular, velocity_world=sensors.velocity_world,
                         setpoint=setpoint, velocity_setpoint=fc.velocity_setpoint,
                         pwm=pwm, attitude_setpoint=fc.attitude_setpoint,
                         rate_setpoint=fc.rate_setpoint, thrust=fc.thrust)
                if status_changed:
                    log.status(k, commander.status_text(k * dt))
            if commander.status == COMPLETE:
                break
            if k >= max_tick:
                commander.end(k, TIMEOUT)
                reason = f"plan not complete after timeout {plan.timeout:g} s"
                break
            integrate(pwm)
            k += 1
            if plant.crashed:
                commander.end(k, CRASHED)
                reason = plant.crashed
                break
        if log is not None and commander.status != COMPLETE:
            log.status(k, commander.status_text(k * dt))
    finally:
        wall = time.perf_counter() - wall0
        summary = commander.summary()
        result = RunResult(status=summary["status"] if commander.done else "aborted",
                           flight_time=summary["flight_time"], waypoints=summary["waypoints"],
                           ticks=k + 1, sim_time=k * dt, wall_time=wall, reason=reason)
        if log is not None:
            result.bag = log.close(k, result.to_dict())
    return result
