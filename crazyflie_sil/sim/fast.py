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
from crazyflie_sil.flight.commander import COMPLETE, Commander
from crazyflie_sil.flight.plan import FlightPlan
from crazyflie_sil.flight.status import Status, end_of_flight, last_tick
from crazyflie_sil.model import Plant
from crazyflie_sil.model.frames import rotate_inverse
from crazyflie_sil.sensing.estimator import Sensors
from crazyflie_sil.sim.onboard import OnboardController
from crazyflie_sil.sim.recording import TickLog
from crazyflie_sil.sim.timing import timing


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
            "status": str(self.status),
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
    onboard = OnboardController(cfg.firmware_variant, cfg.firmware_params, cfg.gyro_lpf_hz,
                                dt=dt)
    commander = Commander(plan, dt)
    log = TickLog(Path(out), cfg, plan, namespace) if (record and out is not None) else None
    max_tick = last_tick(plan.timeout, dt)
    fc = onboard.fc
    setpoint = None
    reason = ""
    wall0 = time.perf_counter()
    k = 0
    measure, control, integrate = sensors.measure, onboard.step, plant.step  # hot loop
    is_position_tick = timing(dt).is_position_tick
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
                log.tick(k, pos, linear, quat, omega, sensors.velocity_world, plant.rotor_speed,
                         plant.rotor_thrust, est, pwm,
                         setpoint if position_tick else None,
                         fc.velocity_setpoint if position_tick else None,
                         fc.attitude_setpoint, fc.rate_setpoint)
                if status_changed:
                    log.status(k, commander.status_text(k * dt))
            end = end_of_flight(k, max_tick, commander.status == COMPLETE, "", plan.timeout)
            if end is not None:
                commander.end(k, end.status)
                reason = end.reason
                break
            integrate(pwm)
            end = end_of_flight(k, max_tick, False, plant.crashed, plan.timeout)
            k += 1
            if end is not None:
                commander.end(k, end.status)
                reason = end.reason
                break
        if log is not None and commander.status != COMPLETE:
            log.status(k, commander.status_text(k * dt))
    finally:
        wall = time.perf_counter() - wall0
        summary = commander.summary()
        result = RunResult(status=summary["status"] if commander.done else Status.ABORTED.value,
                           flight_time=summary["flight_time"], waypoints=summary["waypoints"],
                           ticks=k + 1, sim_time=k * dt, wall_time=wall, reason=reason)
        if log is not None:
            result.bag = log.close(k, result.to_dict())
    return result
