"""The high-level commander's firmware behaviours, checked in both implementations: the
reference planner's pieces evaluated by the reference (``firmware/pptraj.py``) and by the
kernel (``batch/kernel_traj.py``), equal with ``==`` at every time, and each showing the
firmware's behaviour: the rest-to-rest profile of takeoff and land
(p0 + Δ·(35τ⁴ − 84τ⁵ + 70τ⁶ − 20τ⁷), peak speed 2.1875 Δ/T) and a go_to from a moving plan
that continues its position, velocity and acceleration. (Priorities, the watchdog and the
trajectories' relative / reversed / timescale flights: ``test_kernel_commander.py``, tick by
tick against the reference stabilizer.)"""

from __future__ import annotations

import numpy as np
import pytest

from crazyflie_sil.firmware import pptraj as R
from crazyflie_sil.firmware.cfloat import f32
from crazyflie_sil.firmware.planner import Planner

pytest.importorskip("numba")
from crazyflie_sil.batch import kernel_traj as KT  # noqa: E402
from crazyflie_sil.batch.kernel_layout import EV_ACC, EV_POS, EV_VEL, N_EV, PIECE_FLOATS  # noqa: E402,I001

E = KT.N_TRAJ  # the evaluation's offset in the kernel's row


def _kernel_of(traj: R.PiecewiseTraj) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's prepared arrays of a reference trajectory (one flight, forward)."""
    n = traj.n_pieces
    TP = np.zeros((1, n, KT.TP_COLS))
    TP[0, :, :PIECE_FLOATS] = [p.to_floats() for p in traj.pieces[:n]]
    C = np.zeros((1, E + N_EV))
    C[0, KT.TRAJ_T_BEGIN] = traj.t_begin
    C[0, KT.TRAJ_TIMESCALE] = traj.timescale
    C[0, KT.TRAJ_SHIFT:KT.TRAJ_SHIFT + 3] = traj.shift
    C[0, KT.TRAJ_SHIFT_YAW] = traj.shift_yaw
    KT.prepare_piecewise(TP, C, 0, n, False, 0)
    return TP, C


def _both(traj: R.PiecewiseTraj, t: float) -> tuple[np.ndarray, np.ndarray]:
    """(reference, kernel) position, velocity, acceleration at ``t``: equal, or it fails.
    (``t`` as a Python float: ``f32`` of a NumPy float64 would stay float64.)"""
    t = float(t)
    ev = R.piecewise_eval(traj, f32(t))
    assert all(isinstance(v, np.float32) for v in (*ev.pos, *ev.vel, *ev.acc))
    TP, C = _kernel_of(traj)
    KT.piecewise_eval(TP, C, 0, traj.n_pieces, 0, E, float(f32(t)))
    ref = np.array([*ev.pos, *ev.vel, *ev.acc], dtype=np.float64)
    ker = np.concatenate([C[0, E + EV_POS:E + EV_POS + 3], C[0, E + EV_VEL:E + EV_VEL + 3],
                          C[0, E + EV_ACC:E + EV_ACC + 3]])
    assert ref.tobytes() == ker.tobytes(), t  # the same float32 values, bit for bit
    return ref, ker


@pytest.mark.parametrize("z0, z1, T", [(0.0, 1.0, 2.0), (1.2, 0.0, 3.0), (0.3, 0.8, 0.7)])
def test_takeoff_and_land_follow_the_rest_to_rest_profile_in_both(z0, z1, T):
    p = Planner()
    p.takeoff((0.1, -0.2, z0), 0.0, z1, 0.0, T, 5.0)
    traj = p.trajectory
    d = z1 - z0
    speeds = []
    for tau in np.linspace(0.0, 1.0, 201).tolist():
        ref, _ = _both(traj, 5.0 + tau * T)
        expect = z0 + d * (35 * tau**4 - 84 * tau**5 + 70 * tau**6 - 20 * tau**7)
        assert ref[2] == pytest.approx(expect, abs=1e-5 * (1 + abs(z0) + abs(d)))  # float32
        assert ref[0] == pytest.approx(0.1, abs=1e-7) and ref[1] == pytest.approx(-0.2, abs=1e-7)
        speeds.append(ref[5])
    assert max(abs(v) for v in speeds) == pytest.approx(2.1875 * abs(d) / T, rel=1e-4)
    start, _ = _both(traj, 5.0)
    end, _ = _both(traj, 5.0 + T)
    scale = 10.0 * abs(d) / T / T  # ~ the peak acceleration; float32 cancels at the end
    assert np.allclose(start[3:], 0.0, atol=1e-6) and np.allclose(end[3:], 0.0, atol=1e-4 * scale)


def test_go_to_from_a_moving_plan_is_continuous_in_both():
    p = Planner()
    p.takeoff((0.0, 0.0, 0.0), 0.0, 1.0, 0.0, 2.0, 0.0)
    p.go_to(False, False, (1.0, 0.5, 1.0), 0.0, 3.0, 2.0)  # from rest at the top
    before = [_both(p.trajectory, t)[0] for t in (3.19, 3.2)]
    p.go_to(False, False, (-0.5, 1.0, 1.4), 0.0, 2.5, 3.2)  # while moving
    after = _both(p.trajectory, 3.2)[0]
    moving = before[1]
    assert np.linalg.norm(moving[3:6]) > 0.2  # it was moving
    assert np.allclose(after, moving, atol=1e-5)  # position, velocity, acceleration go on
    end = _both(p.trajectory, 3.2 + 2.5)[0]
    assert np.allclose(end[:3], (-0.5, 1.0, 1.4), atol=1e-5)
    assert np.allclose(end[3:], 0.0, atol=1e-4)  # at rest at its end
