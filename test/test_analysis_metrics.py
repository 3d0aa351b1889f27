"""Flight-report metrics on synthetic trajectories whose answers are known analytically."""

from __future__ import annotations

import math

import numpy as np
import pytest

from crazyflie_sil.analysis import metrics as M
from crazyflie_sil.flight.commander import Commander
from crazyflie_sil.flight.plan import FlightPlan, Waypoint

DT = 0.002


def second_order_step(t: np.ndarray, zeta: float, wn: float) -> np.ndarray:
    """Unit step response of wn²/(s² + 2ζ·wn·s + wn²), underdamped (ζ < 1)."""
    wd = wn * math.sqrt(1 - zeta * zeta)
    phi = math.acos(zeta)
    return 1 - np.exp(-zeta * wn * t) / math.sqrt(1 - zeta * zeta) * np.sin(wd * t + phi)


@pytest.mark.parametrize("zeta", [0.2, 0.45, 0.7])
def test_second_order_overshoot_matches_theory(zeta):
    wn = 4.0
    t = np.arange(0, 10, 0.0005)
    y = 0.5 + 1.0 * second_order_step(t, zeta, wn)  # from 0.5 m to 1.5 m
    r = M.step_response(t, y, 0.0, t[-1], 1.5)
    expected = math.exp(-zeta * math.pi / math.sqrt(1 - zeta * zeta))
    assert r["step"] == pytest.approx(1.0)
    assert r["overshoot"] == pytest.approx(expected, abs=1e-5)
    assert r["overshoot_pct"] == pytest.approx(100 * expected, abs=1e-3)
    assert r["peak_time"] == pytest.approx(math.pi / (wn * math.sqrt(1 - zeta * zeta)),
                                           abs=1e-3)


def test_first_order_rise_and_settling_times_are_exact():
    tau = 0.4
    t = np.arange(0, 5, DT)
    y = 1.0 - np.exp(-t / tau)  # step of 1 m from 0
    r = M.step_response(t, y, 0.0, t[-1], 1.0)
    assert r["overshoot"] == 0.0
    assert r["peak_time"] is None
    assert r["rise_time"] == pytest.approx(tau * math.log(9.0), rel=1e-4)      # 10 → 90 %
    assert r["settling_time"] == pytest.approx(tau * math.log(20.0), rel=1e-4)  # 5 cm of 1 m


def test_negative_step_and_segment_start_offset():
    tau = 0.3
    t = np.arange(0, 6, DT)
    t0 = 2.0
    y = np.where(t < t0, 1.0, 0.2 + 0.8 * np.exp(-(t - t0) / tau))  # 1.0 → 0.2 at t0
    r = M.step_response(t, y, t0, t[-1], 0.2)
    assert r["step"] == pytest.approx(-0.8)
    assert r["rise_time"] == pytest.approx(tau * math.log(9.0), rel=1e-3)
    assert r["settling_time"] == pytest.approx(tau * math.log(0.8 / 0.05), rel=1e-3)


def test_small_step_has_no_step_metrics_and_unsettled_is_none():
    t = np.arange(0, 2, DT)
    flat = M.step_response(t, np.full_like(t, 0.51), 0.0, t[-1], 0.5)
    assert flat["overshoot"] is None and flat["rise_time"] is None
    never = M.step_response(t, 0.4 * t / t[-1], 0.0, t[-1], 1.0)
    assert never["settling_time"] is None and never["rise_time"] is None


def test_setpoint_segments_split_where_the_setpoint_changes():
    t = np.arange(0, 3, 0.01)
    sp = np.zeros((len(t), 4))
    sp[:, 2] = 0.5
    sp[t >= 1.0, 0] = 1.0
    sp[t >= 2.0, 1] = 1.0
    segs = M.setpoint_segments(t, sp, t_end=3.5)
    assert [s.t0 for s in segs] == pytest.approx([0.0, 1.0, 2.0])
    assert [s.t1 for s in segs] == pytest.approx([1.0, 2.0, 3.5])
    assert segs[2].target == (1.0, 1.0, 0.5)


def _ticks(duration: float) -> np.ndarray:
    return np.arange(round(duration / 0.01) + 1) * 0.01


def test_hold_of_known_duration():
    wp = (1.0, 0.0, 1.0)
    t = _ticks(5.0)
    pos = np.tile([0.0, 0.0, 1.0], (len(t), 1))
    pos[:, 0] = np.clip(t / 2.0, 0, 1)  # enters the 5 cm ball when x ≥ 0.95 → t = 1.9 s
    r = M.replay_waypoints(t, pos, [(wp, 1.5)])
    w = r["waypoints"][0]
    assert r["status"] == "complete"
    assert w["t_reached"] == pytest.approx(1.9)
    assert w["t_done"] == pytest.approx(3.4)
    assert w["time_held"] == pytest.approx(1.5)
    assert w["time_to_reach"] == pytest.approx(1.9)
    assert w["restarts"] == 0
    assert r["flight_time"] == pytest.approx(3.4)


def test_leaving_the_ball_restarts_the_hold():
    wp = (0.0, 0.0, 1.0)
    t = _ticks(6.0)
    pos = np.tile([0.0, 0.0, 1.0], (len(t), 1))
    pos[t < 1.0, 2] = 0.5                      # away until 1.0 s
    pos[(t >= 1.5) & (t < 1.8), 0] = 0.08      # out of the ball 1.5–1.8 s (8 cm > 5 cm)
    pos[(t >= 2.3) & (t < 2.4), 1] = -0.06     # and again 2.3–2.4 s
    r = M.replay_waypoints(t, pos, [(wp, 1.0)])
    w = r["waypoints"][0]
    assert w["t_reached"] == pytest.approx(1.0)   # the first entry
    assert w["restarts"] == 2
    assert w["t_done"] == pytest.approx(3.4)      # 1 s after the last re-entry at 2.4 s
    assert w["time"] == pytest.approx(w["time_to_reach"] + w["time_held"])


def test_replay_matches_the_commander_and_adds_up_to_flight_time():
    """Same rules as flight/commander.py, including hold-0 waypoints passed in one tick."""
    plan = FlightPlan("t", (Waypoint((0.0, 0.0, 0.5), 0.5), Waypoint((0.5, 0.0, 0.5), 0.0),
                            Waypoint((0.52, 0.0, 0.5), 0.0), Waypoint((0.0, 0.0, 0.5), 0.3)))
    cmd = Commander(plan, DT)
    rng = np.random.default_rng(3)
    x = np.zeros(3)
    v = np.zeros(3)
    ts, ps = [], []
    k = 0
    while not cmd.done and k < 20000:
        if (k + 1) % 5 == 0:
            est = x + rng.normal(0, 0.01, 3)
            cmd.update(k, tuple(est))
            ts.append(k * DT)
            ps.append(est)
        sp = np.array(cmd.setpoint()[:3])
        v += (9.0 * (sp - x) - 3.0 * v) * DT
        x += v * DT
        k += 1
    assert cmd.done
    ref = cmd.summary()
    r = M.replay_waypoints(np.array(ts), np.array(ps), [(w.position, w.hold)
                                                        for w in plan.waypoints])
    assert r["status"] == "complete"
    assert r["flight_time"] == pytest.approx(ref["flight_time"], abs=1e-9)
    for a, b in zip(r["waypoints"], ref["waypoints"], strict=True):
        for key in ("t_start", "t_reached", "t_done", "restarts"):
            assert a[key] == pytest.approx(b[key], abs=1e-9), key
    assert sum(w["time"] for w in r["waypoints"]) == pytest.approx(r["flight_time"])


def test_incomplete_replay():
    t = _ticks(1.0)
    r = M.replay_waypoints(t, np.zeros((len(t), 3)), [((0, 0, 0), 0.5), ((1, 0, 0), 1.0)])
    assert r["status"] == "incomplete" and r["flight_time"] is None
    assert r["waypoints"][0]["t_done"] == pytest.approx(0.5)
    assert r["waypoints"][1]["t_done"] is None and r["waypoints"][1]["t_start"] == 0.5


def test_tilt_and_euler_from_quaternions():
    roll, pitch = np.radians(20.0), np.radians(-35.0)
    cr, sr, cp, sp = math.cos(roll / 2), math.sin(roll / 2), math.cos(pitch / 2), math.sin(
        pitch / 2)
    q = np.array([[cr * cp, sr * cp, cr * sp, -sr * sp]])
    e = np.degrees(M.quat_to_euler(q))[0]
    assert e == pytest.approx([20.0, -35.0, 0.0], abs=1e-9)
    # tilt = acos(cos(roll)·cos(pitch))
    expected = math.degrees(math.acos(math.cos(roll) * math.cos(pitch)))
    assert M.tilt_deg(q)[0] == pytest.approx(expected, abs=1e-9)


def test_pwm_peak_mean_and_saturation_time():
    t = np.arange(1000) * DT  # 2 s
    pwm = np.full((1000, 4), 40000.0)
    pwm[100:150, 0] = 65535.0   # 0.1 s high on m1
    pwm[200:225, 1] = 0.0       # 0.05 s low on m2
    pwm[0:50, 2] = 0.0          # on the ground: not flying, not counted
    flying = t >= 0.1
    s = M.pwm_stats(t, pwm, flying)
    assert s["m1"]["saturation_time"] == pytest.approx(0.1)
    assert s["m1"]["saturated_high_time"] == pytest.approx(0.1)
    assert s["m2"]["saturated_low_time"] == pytest.approx(0.05)
    assert s["m3"]["saturation_time"] == 0.0
    assert s["m1"]["peak"] == 65535.0
    assert s["m4"]["mean"] == pytest.approx(40000.0)


def test_tracking_error_against_a_zero_order_hold_setpoint():
    t = np.arange(0, 2, DT)
    t_sp = np.arange(0, 2, 0.01)
    sp = np.zeros((len(t_sp), 4))
    pos = np.zeros((len(t), 3))
    pos[:, 0] = 0.03  # a constant 3 cm offset in x
    pos[:, 2] = -0.04  # and 4 cm in z → 5 cm error norm
    e = M.tracking_error(t, pos, t_sp, sp)
    assert e["rms"] == pytest.approx(0.05)
    assert e["max"] == pytest.approx(0.05)
    assert e["rms_axis"] == pytest.approx({"x": 0.03, "y": 0.0, "z": 0.04})


def test_liftoff_time_is_interpolated():
    t = np.arange(0, 3, 0.01)
    z = np.where(t < 1.0, 0.0, (t - 1.0) * 0.5)  # climbs at 0.5 m/s from t = 1 s
    assert M.liftoff_time(t, z, 0.05) == pytest.approx(1.1, abs=1e-9)


def test_replay_of_a_ten_thousand_waypoint_plan() -> None:
    """Issue 12, item 10: the replay tests each sample against the active waypoint only
    (a table of every sample against every waypoint would hold 10⁹ entries here)."""
    from crazyflie_sil.analysis.metrics import replay_waypoints

    n = 10_000
    a, b = (0.0, 0.0, 0.5), (0.3, 0.0, 0.5)
    waypoints = [((a if i % 2 == 0 else b), 0.0) for i in range(n)]
    t = np.arange(n + 5) * 0.01
    pos = np.array([a if k % 2 == 0 else b for k in range(n + 5)])
    out = replay_waypoints(t, pos, waypoints, tol=0.05)
    assert out["status"] == "complete"
    assert out["t_end"] == t[n - 1]
    assert [w["t_done"] for w in out["waypoints"][:3]] == [t[0], t[1], t[2]]
