"""The batch's small-N path: each flight on the scalar core, with the batch's metrics.

Why: the vectorised engine pays ~250 µs of numpy call overhead per tick whatever the
number of flights, while the scalar core costs ~25 µs per flight-tick; below about a dozen
flights flying them one after the other is faster. The tuner's K-seed evaluations (baseline,
verification, Nelder–Mead steps) are such small batches.

Exact by construction: this is ``run_fast``'s loop (``sim/fast.py``) on the very same core
objects in the same order, without recording; the only additions read the true state to
compute the sweep metrics (:func:`~.engine.summary_metrics`), with the same expressions as
the vectorised engine, so both paths return equal dicts (tested).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from crazyflie_sil.config import RunConfig
from crazyflie_sil.flight.commander import COMPLETE, CRASHED, FLYING, TIMEOUT, Commander
from crazyflie_sil.flight.plan import FlightPlan
from crazyflie_sil.model import Plant
from crazyflie_sil.model.frames import rotate_inverse
from crazyflie_sil.sensing.estimator import Sensors
from crazyflie_sil.sim.onboard import OnboardController
from crazyflie_sil.sim.timing import is_position_tick

from .engine import first_position_tick, flight_params, summary_metrics, waypoint_directions

__all__ = ["run_scalar"]


def run_scalar(cfg: RunConfig, plan: FlightPlan, params: Sequence[Mapping[str, float]],
               seeds: Sequence[int]) -> list[dict[str, Any]]:
    """One summary per flight (same dicts as :class:`~.engine.BatchEngine`)."""
    return [_fly(cfg, plan, dict(p), int(s)) for p, s in zip(params, seeds, strict=True)]


def _fly(cfg: RunConfig, plan: FlightPlan, overrides: dict[str, float], seed: int
         ) -> dict[str, Any]:
    full = flight_params(cfg, plan, overrides)  # what load_config(...) would validate
    dt = cfg.vehicle.dt
    plant = Plant(cfg.vehicle)
    plant.reset()
    sensors = Sensors(cfg.sensing, seed, dt, cfg.vehicle.gravity)
    onboard = OnboardController(cfg.firmware_variant, full, cfg.gyro_lpf_hz)
    commander = Commander(plan, dt)
    max_tick = int(round(plan.timeout / dt))
    k_first = first_position_tick()
    wps = [w.position for w in plan.waypoints]
    dirs = waypoint_directions(plan)
    overshoot = [0.0] * len(wps)
    xy2max = 0.0
    setpoint = None
    reason = ""
    k = 0
    while True:  # sim/fast.py run_fast, record=False
        pos, vel, quat, omega = plant.position, plant.velocity, plant.quaternion, plant.omega
        xy2 = quat[1] * quat[1] + quat[2] * quat[2]
        if xy2 > xy2max:
            xy2max = xy2
        est = sensors.measure(pos, quat, rotate_inverse(quat, vel), omega)
        if is_position_tick(k):
            if k > k_first and commander.status == FLYING:
                i = commander.index
                (wx, wy, wz), (ux, uy, uz) = wps[i], dirs[i]
                proj = (pos[0] - wx) * ux + (pos[1] - wy) * uy
                proj += (pos[2] - wz) * uz
                if proj > overshoot[i]:
                    overshoot[i] = proj
            commander.update(k, est.position)
            setpoint = commander.setpoint()
        pwm = onboard.step(k, est, setpoint)
        if commander.status == COMPLETE:
            break
        if k >= max_tick:
            commander.end(k, TIMEOUT)
            reason = f"plan not complete after timeout {plan.timeout:g} s"
            break
        plant.step(pwm)
        k += 1
        if plant.crashed:
            commander.end(k, CRASHED)
            reason = plant.crashed
            q = plant.quaternion
            xy2max = max(xy2max, q[1] * q[1] + q[2] * q[2])
            break
    summary = commander.summary()
    return {
        "status": summary["status"],
        "reason": reason,
        "flight_time": summary["flight_time"],
        "waypoints": summary["waypoints"],
        "ticks": k + 1,
        "sim_time": round(k * dt, 6),
        "seed": seed,
        "params": dict(overrides),
        **summary_metrics(overshoot, xy2max, reason if summary["status"] == CRASHED else None),
    }
