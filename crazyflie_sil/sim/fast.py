"""The in-process fast path: plant → sensing → commander → controller, tick by tick, no DDS.

Two engines fly it, with equal streams (tested with ``==``):

* ``"compiled"`` (the default when the kernel is usable, ``batch.pick_engine``): the compiled
  kernel (``batch/kernel.py``) flies the flight ``FLUSH_TICKS`` ticks per call and hands
  back each tick's telemetry rows, which :class:`TickLog` encodes as whole blocks;
* ``"reference"``: one plain loop over the same core objects the ROS nodes wrap
  (design.md §5 order: the plant publishes t_k, sensors answer with the estimate of t_k, the
  commander answers on position ticks, the controller answers with motors at t_k, the plant
  integrates to t_{k+1}) — orchestration of the reference core, for people who change the
  Python. Every published value is appended to a :class:`TickLog`.

``"auto"`` takes the kernel, or says once why not and flies the reference.

A :class:`~crazyflie_sil.flight.sequence.SequencePlan` (the ground station's commands) flies
both ways too. The reference loop, :func:`_run_sequence`, is the same plant → sensors →
firmware → plant order, with the whole firmware stabilizer
(:class:`~crazyflie_sil.sim.onboard.OnboardStabilizer`) instead of the waypoint commander and
the controller, and a ground station that sends each command of
``commands(plan, tick=0.01)`` between the firmware ticks when its time comes. The kernel,
:func:`_run_sequence_kernel`, flies the ticks and hands each command to a reference
stabilizer between two calls (``batch/compiled_sequence.py``); it records in the reference
loop's order, so the bags are byte-identical.

Sequence-plan time (the boot delay, when a command reaches the drone, when the flight
ends) is :mod:`crazyflie_sil.sim.ground`'s, shared with the node graph.

Recorded as for a waypoint plan, with the stabilizer's values: ``cmd_position`` is the
position and yaw (deg) of the setpoint the controller got at the position tick
(:attr:`Stabilizer.setpoint`, whatever its modes); ``events`` carries one JSON line per
command the drone handled (``{"t", "plan_t", "command", "args", "accepted", "reason",
"planner"}``) and ``flight_status`` the end.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from crazyflie_sil.batch import pick_engine
from crazyflie_sil.batch.summaries import MetricsProbe, TrackingProbe
from crazyflie_sil.config import RunConfig
from crazyflie_sil.flight.commander import COMPLETE, Commander
from crazyflie_sil.flight.commander import status_text as flight_status_text
from crazyflie_sil.flight.plan import FlightPlan, waypoint_plan
from crazyflie_sil.flight.sequence import SequencePlan
from crazyflie_sil.flight.status import Status, end_of_flight, last_tick, timeout_reason
from crazyflie_sil.interrupts import Interrupted, check
from crazyflie_sil.model import Plant
from crazyflie_sil.model.frames import rotate_inverse
from crazyflie_sil.sensing.estimator import Sensors
from crazyflie_sil.sim.ground import GroundStation, SequenceClock, Uplink, status_text
from crazyflie_sil.sim.onboard import (
    OnboardController,
    OnboardStabilizer,
    setpoint_of,
    setpoint_record,
)
from crazyflie_sil.sim.recording import FLUSH_TICKS, TickLog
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


def run_fast(cfg: RunConfig, plan: FlightPlan | SequencePlan, out: Path | str | None = None,
             namespace: str = "cf1", record: bool = True, engine: str = "auto") -> RunResult:
    """Fly ``plan`` with ``cfg`` on the fast path; write a bag to ``out`` if recording.
    ``engine``: ``"auto"``, ``"compiled"`` or ``"reference"`` (module docstring)."""
    log = TickLog(Path(out), cfg, plan, namespace) if (record and out is not None) else None
    try:
        if isinstance(plan, SequencePlan):
            if pick_engine(engine) == "compiled":
                return _run_sequence_kernel(cfg, plan, log)
            return _run_sequence(cfg, plan, log)
        if pick_engine(engine) == "compiled":  # the batch's choice, one warning per process
            return _run_kernel(cfg, plan, log)
        return _run_reference(cfg, plan, log)
    finally:
        if log is not None and not log.closed:
            log.close(0, {"status": "aborted"})


def fly_reference(cfg: RunConfig, plan: FlightPlan, probe: MetricsProbe | None = None
                  ) -> RunResult:
    """One unrecorded flight of a waypoint plan on the reference core (the batch's fallback;
    a sequence plan is refused naming ``plan``: :func:`fly_sequence` flies those)."""
    return _run_reference(cfg, waypoint_plan(plan, "plan"), None, probe)


def fly_sequence(cfg: RunConfig, plan: SequencePlan, probe: TrackingProbe | None = None
                 ) -> RunResult:
    """One unrecorded flight of a sequence plan on the reference core (the batch's flights
    of sequence plans: the kernel does not fly them yet)."""
    return _run_sequence(cfg, plan, None, probe)


def _result(summary: dict[str, Any], wall: float) -> RunResult:
    return RunResult(status=summary["status"], flight_time=summary["flight_time"],
                     waypoints=summary["waypoints"], ticks=summary["ticks"],
                     sim_time=summary["sim_time"], wall_time=wall, reason=summary["reason"])


def _run_kernel(cfg: RunConfig, plan: FlightPlan, log: TickLog | None) -> RunResult:
    """The flight on the compiled kernel; its telemetry rows into ``log``."""
    from crazyflie_sil.batch import kernel as K
    from crazyflie_sil.batch.compiled import CompiledEngine, telemetry_records

    tm = timing(cfg.vehicle.dt)
    wall0 = time.perf_counter()
    try:
        eng = CompiledEngine(cfg, plan, [{}], [cfg.seed], threads=1)
    except KeyboardInterrupt as exc:  # while the kernel loads: nothing flown yet
        _interrupted_at(exc, log, 0, 0, tm.dt, wall0)
        raise
    last = [K.WAITING, 0, 0]  # status, waypoint index, tick of the last row recorded

    n_wp = len(plan.waypoints)

    def status_text(code: int, index: int, k: int) -> str:
        return flight_status_text(Status.of_code(code), index, n_wp, k * tm.dt)

    def sink(T: np.ndarray) -> None:
        assert log is not None
        check()  # between two kernel calls: a safe point for a signal to stop the run
        if not len(T):
            return
        rec = telemetry_records(T)
        pos = rec["position_tick"]
        code = T[:, K.T_STATUS].astype(np.int64)
        index = T[:, K.T_INDEX].astype(np.int64)
        lo = 0
        for i in np.flatnonzero(pos).tolist():  # a flight_status message follows row i
            if code[i] != last[0] or index[i] != last[1]:
                last[0], last[1] = int(code[i]), int(index[i])
                log.write_rows(rec[lo:i + 1])
                k = int(rec["k"][i])
                log.status(k, status_text(last[0], last[1], k))
                lo = i + 1
        log.write_rows(rec[lo:])
        last[2] = int(rec["k"][-1])

    wall0 = time.perf_counter()
    try:  # unrecorded: the whole flight in one kernel call, as the batch flies it
        summary = eng.fly_recorded(FLUSH_TICKS, sink) if log is not None else eng.run()[0]
    except KeyboardInterrupt as exc:  # Ctrl-C / SIGTERM between two kernel calls
        _interrupted_at(exc, log, last[2], last[2] + 1, tm.dt, wall0)
        raise
    except BaseException:
        if log is not None:  # the bag is closed, whatever went wrong
            log.close(last[2], {"status": "aborted"})
        raise
    wall = time.perf_counter() - wall0
    result = _result(summary, wall)
    if log is not None:
        k = result.ticks - 1
        if result.status != COMPLETE:
            log.status(k, status_text(Status(result.status).code, int(eng.IS[0, K.INDEX]), k))
        result.bag = log.close(k, result.to_dict())
    return result


def _run_reference(cfg: RunConfig, plan: FlightPlan, log: TickLog | None,
                   probe: MetricsProbe | None = None) -> RunResult:
    """The flight as one loop over the reference core's objects (``probe``: the batch's
    metrics, read from the truth)."""
    dt = cfg.vehicle.dt
    tm = timing(dt)
    plant = Plant(cfg.vehicle)
    plant.reset()
    sensors = Sensors(cfg.sensing, cfg.seed, dt, cfg.vehicle.gravity)
    onboard = OnboardController(cfg.firmware_variant, cfg.firmware_params, cfg.gyro_lpf_hz,
                                dt)
    commander = Commander(plan, dt)
    max_tick = last_tick(plan.timeout, dt)
    fc = onboard.fc
    setpoint = None
    reason = ""
    wall0 = time.perf_counter()
    k = 0
    measure, control, integrate = sensors.measure, onboard.step, plant.step  # hot loop
    is_position_tick = tm.is_position_tick
    timeout_s = plan.timeout
    interrupted: KeyboardInterrupt | None = None
    try:
        while True:
            check()  # a signal stops the run here, between two ticks
            pos, quat, omega = plant.position, plant.quaternion, plant.omega
            position_tick = is_position_tick(k)
            if probe is not None:
                probe.tick(k, pos, quat, commander.status == Status.FLYING, commander.index,
                           position_tick)
            linear = rotate_inverse(quat, plant.velocity)  # ground_truth/odom's body twist
            est = measure(pos, quat, linear, omega)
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
            end = end_of_flight(k, max_tick, commander.status == COMPLETE, "", timeout_s)
            if end is not None:
                commander.end(k, end.status)
                reason = end.reason
                break
            integrate(pwm)
            crashed = plant.crashed
            end = end_of_flight(k, max_tick, False, crashed, timeout_s) if crashed else None
            k += 1
            if end is not None:
                commander.end(k, end.status)
                reason = end.reason
                if probe is not None and end.status == Status.CRASHED:
                    probe.crashed(plant.quaternion)
                break
        if log is not None and commander.status != COMPLETE:
            log.status(k, commander.status_text(k * dt))
    except KeyboardInterrupt as exc:  # Ctrl-C / SIGTERM: closed below, then re-raised
        interrupted = exc
        raise
    finally:
        wall = time.perf_counter() - wall0
        summary = commander.summary()
        status = (summary["status"] if commander.done else
                  Status.INTERRUPTED.value if interrupted is not None else Status.ABORTED.value)
        if interrupted is not None:
            reason = _interrupt_reason(interrupted)
        result = RunResult(status=status, flight_time=summary["flight_time"],
                           waypoints=summary["waypoints"], ticks=k + 1, sim_time=k * dt,
                           wall_time=wall, reason=reason)
        if interrupted is not None:
            _interrupted(interrupted, result, log, k)
        elif log is not None:
            result.bag = log.close(k, result.to_dict())
    return result


def _run_sequence_kernel(cfg: RunConfig, plan: SequencePlan, log: TickLog | None
                         ) -> RunResult:
    """A sequence plan on the compiled kernel (``batch/compiled_sequence.py``), recorded in
    the reference loop's order: each tick's record, then on position ticks its
    ``controller/setpoint``, then the ``events`` of the commands handed over in it."""
    from crazyflie_sil.batch import kernel as K
    from crazyflie_sil.batch.compiled import crash_reason, telemetry_records
    from crazyflie_sil.batch.compiled_sequence import SequenceEngine

    dt = cfg.vehicle.dt
    wall0 = time.perf_counter()
    last_k = [0]  # the last tick recorded

    try:
        eng = SequenceEngine(cfg, plan, [{}], [cfg.seed], threads=1)
    except KeyboardInterrupt as exc:  # while the kernel loads: nothing flown yet
        _interrupted_at(exc, log, 0, 0, dt, wall0)
        raise
    wall0 = time.perf_counter()  # the flight's loop, as for a waypoint plan

    def sink(T: np.ndarray, TS: np.ndarray, events: list[tuple[int, str]]) -> None:
        check()  # between two kernel calls: a safe point for a signal to stop the run
        if log is None or not len(T):
            return
        rec = telemetry_records(T)
        lo = 0
        while lo < len(rec):
            # the reference loop: tick k's record (which may complete the block, written
            # at once), then its controller/setpoint and events; so rows up to the one that
            # completes the block, what was said of the ones before it, then that row
            hi = min(len(rec), lo + log.free_rows)
            last = hi - 1 if hi - lo == log.free_rows else hi
            log.write_rows(rec[lo:last])
            _said(rec, TS, events, lo, last)
            if last < hi:
                log.write_rows(rec[last:hi])
                _said(rec, TS, events, last, hi)
            lo = hi
        last_k[0] = int(rec["k"][-1])

    def _said(rec: np.ndarray, TS: np.ndarray, events: list[tuple[int, str]], lo: int,
              hi: int) -> None:
        """What the reference loop says after the records of rows ``lo … hi − 1``: their
        position ticks' ``controller/setpoint``, and the ``events`` of the call's first row
        (the commands were handed over in it)."""
        assert log is not None
        i = np.flatnonzero(rec["position_tick"][lo:hi]) + lo
        if len(i):
            log.setpoints(rec["k"][i].astype(np.int64), TS[i])
        if events and lo == 0 < hi:
            for k, text in events:
                log.event(k, text)

    try:
        k = eng.fly_recorded_sequence(FLUSH_TICKS, sink, record=log is not None)
    except KeyboardInterrupt as exc:  # Ctrl-C / SIGTERM between two kernel calls
        _interrupted_at(exc, log, last_k[0], last_k[0] + 1, dt, wall0)
        raise
    except BaseException:
        if log is not None:  # the bag is closed, whatever went wrong
            log.close(last_k[0], {"status": "aborted"})
        raise
    wall = time.perf_counter() - wall0
    iv = eng.IS[0]
    status = Status.of_code(int(iv[K.STATUS]))
    reason = ""
    if status == Status.TIMEOUT:
        reason = timeout_reason(plan.timeout)
    elif status == Status.CRASHED:
        px, py, pz = (float(v) for v in eng.S[0, K.PX:K.PZ + 1])
        reason = crash_reason(int(iv[K.CRASH]), px, py, pz, eng.c.bb_xy, eng.c.bb_z)
    result = RunResult(status=status.value, flight_time=eng.clock.flight_time_at(status.value, k),
                       waypoints=[], ticks=k + 1, sim_time=k * dt, wall_time=wall,
                       reason=reason)
    if log is not None:
        log.status(k, status_text(status, k * dt))
        result.bag = log.close(k, result.to_dict())
    return result


def _run_sequence(cfg: RunConfig, plan: SequencePlan, log: TickLog | None,
                  probe: TrackingProbe | None = None) -> RunResult:
    """A sequence plan on the reference core (module docstring, "Sequence-plan time"): plant,
    sensors, the firmware's stabilizer fed by the ground station, recorded into ``log``
    (``probe``: the batch's tracking metrics)."""
    dt = cfg.vehicle.dt
    tm = timing(dt)
    plant = Plant(cfg.vehicle)
    plant.reset()
    sensors = Sensors(cfg.sensing, cfg.seed, dt, cfg.vehicle.gravity)
    onboard = OnboardStabilizer(cfg.firmware_variant, cfg.firmware_params, cfg.gyro_lpf_hz,
                                dt)
    stab, fc = onboard.stabilizer, onboard.fc
    ground = GroundStation(plan, dt)
    uplink = Uplink(stab)
    clock = SequenceClock.of(plan, dt)
    complete_tick, max_tick = clock.complete_tick, clock.max_tick
    timeout_s = plan.timeout
    status = Status.WAITING
    reason = ""
    wall0 = time.perf_counter()
    k = 0
    measure, control, integrate = sensors.measure, onboard.step, plant.step
    is_position_tick = tm.is_position_tick
    interrupted: KeyboardInterrupt | None = None
    done = False
    try:
        while True:
            check()  # a signal stops the run here, between two ticks
            pos, quat, omega = plant.position, plant.quaternion, plant.omega
            position_tick = is_position_tick(k)
            linear = rotate_inverse(quat, plant.velocity)
            est = measure(pos, quat, linear, omega)
            pwm = control(k, est, uplink)
            if position_tick:  # what the ground station sends now, handed over in k + 1
                uplink.receive(ground.due(k))
            flying = uplink.handed > 0
            if flying:
                status = Status.FLYING
            if probe is not None:
                probe.tick(pos, quat, stab.setpoint, flying, position_tick)
            if log is not None:
                setpoint = None
                if position_tick:
                    setpoint = setpoint_of(stab)
                log.tick(k, position_tick, position=pos, quaternion=quat, linear=linear,
                         omega=omega, rotor_speed=plant.rotor_speed,
                         rotor_thrust=plant.rotor_thrust, est_position=est.position,
                         est_orientation=est.orientation, est_linear=est.linear,
                         est_angular=est.angular, velocity_world=sensors.velocity_world,
                         setpoint=setpoint, velocity_setpoint=fc.velocity_setpoint,
                         pwm=pwm, attitude_setpoint=fc.attitude_setpoint,
                         rate_setpoint=fc.rate_setpoint, thrust=fc.thrust)
                if position_tick:
                    log.setpoint(k, setpoint_record(stab))
                for text in uplink.drain():
                    log.event(k, text)
            else:
                uplink.drain()
            end = end_of_flight(k, max_tick, k >= complete_tick, "", timeout_s)
            if end is not None:
                status, reason = end.status, end.reason
                break
            integrate(pwm)
            crashed = plant.crashed
            end = end_of_flight(k, max_tick, False, crashed, timeout_s) if crashed else None
            k += 1
            if end is not None:
                status, reason = end.status, end.reason
                if probe is not None:
                    probe.crashed(plant.quaternion)
                break
        done = True
        if log is not None:
            log.status(k, status_text(status, k * dt))
    except KeyboardInterrupt as exc:  # Ctrl-C / SIGTERM: closed below, then re-raised
        interrupted = exc
        raise
    finally:
        wall = time.perf_counter() - wall0
        if done:
            final = status.value
        else:
            final = (Status.INTERRUPTED.value if interrupted is not None
                     else Status.ABORTED.value)
        if interrupted is not None:
            reason = _interrupt_reason(interrupted)
        result = RunResult(status=final, flight_time=clock.flight_time_at(final, k),
                           waypoints=[], ticks=k + 1,
                           sim_time=k * dt, wall_time=wall, reason=reason)
        if interrupted is not None:
            _interrupted(interrupted, result, log, k)
        elif log is not None:
            result.bag = log.close(k, result.to_dict())
    return result


def _interrupted_at(exc: KeyboardInterrupt, log: TickLog | None, k: int, ticks: int,
                    dt: float, wall0: float) -> None:
    """A kernel flight stopped by a signal after tick ``k`` (``ticks`` flown): its result,
    its bag closed (:func:`_interrupted`)."""
    _interrupted(exc, RunResult(status=Status.INTERRUPTED.value, flight_time=None,
                                waypoints=[], ticks=ticks, sim_time=k * dt,
                                wall_time=time.perf_counter() - wall0,
                                reason=_interrupt_reason(exc)), log, k)


def _interrupt_reason(exc: KeyboardInterrupt) -> str:
    return f"{exc.signame} received" if isinstance(exc, Interrupted) else "SIGINT received"


def _interrupted(exc: KeyboardInterrupt, result: RunResult, log: TickLog | None,
                 k: int) -> None:
    """A run stopped by a signal: its bag closed with the ``interrupted`` result, which the
    exception carries on to the caller (:mod:`crazyflie_sil.interrupts`)."""
    if log is not None and not log.closed:  # the run record's end says "interrupted"
        result.bag = log.close(k, result.to_dict())
    if isinstance(exc, Interrupted):
        exc.result = result
