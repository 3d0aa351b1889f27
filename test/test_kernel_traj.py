"""The compiled kernel's trajectory evaluation (``crazyflie_sil/batch/kernel_traj.py``) gives the
reference's bits (``crazyflie_sil/firmware/pptraj.py``): every member of every evaluation equal,
NaN where the reference gives NaN, zeros of the same sign; the scalar angle helpers likewise."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from crazyflie_sil.firmware import pptraj as R
from crazyflie_sil.yamlio import load as yaml_load

pytest.importorskip("numba")
from crazyflie_sil.batch import kernel_traj as KT  # noqa: E402
from crazyflie_sil.batch.kernel_layout import (  # noqa: E402
    EV_ACC,
    EV_JERK,
    EV_OMEGA,
    EV_POS,
    EV_VEL,
    EV_YAW,
    N_EV,
    PIECE_FLOATS,
)

pytestmark = pytest.mark.compiled

f32 = np.float32
PLANS = Path(__file__).resolve().parent.parent / "config" / "plans"
TIMESCALES = (1.0, 1.7, 0.6)
SHIFTS = (  # (x, y, z, yaw): none, positive, negative, yaw beyond ±π
    (0.0, 0.0, 0.0, 0.0),
    (0.3, -1.2, 1.0, 0.7),
    (-2.0, 0.5, 0.25, -2.5),
    (1.0, 1.0, -0.5, 4.0),
    (-0.25, 3.0, 2.0, -7.0),
)


def _same(a: float, b: float) -> bool:
    """The same float32: both NaN, or equal bit patterns (so the signs of zeros too)."""
    a32, b32 = f32(a), f32(b)
    if math.isnan(a32) or math.isnan(b32):
        return bool(math.isnan(a32) and math.isnan(b32))
    return bool(a32.view(np.uint32) == b32.view(np.uint32))


def _ref_row(ev: R.TrajPoint) -> list[np.float32]:
    """The reference's evaluation in the kernel's EV order."""
    row = [f32(0.0)] * N_EV
    for k, v in ((EV_POS, ev.pos), (EV_VEL, ev.vel), (EV_ACC, ev.acc), (EV_JERK, ev.jerk),
                 (EV_OMEGA, ev.omega)):
        row[k:k + 3] = v
    row[EV_YAW] = ev.yaw
    return row


def _assert_same_eval(EV: np.ndarray, ev: R.TrajPoint, where: str) -> None:
    want = _ref_row(ev)
    for k in range(N_EV):
        got = EV[k]
        assert isinstance(want[k], np.float32), (where, k, type(want[k]))
        assert math.isnan(got) or float(f32(got)) == got, (where, k, got)  # a float32 value
        assert _same(got, want[k]), (where, k, float(got), float(want[k]))


def _tp(rows: list[list[float]]) -> np.ndarray:
    """Pieces (memory order) as the kernel's float64 rows of float32 values."""
    tp = np.array([[float(f32(v)) for v in r] for r in rows], dtype=np.float64)
    assert tp.shape[1] == PIECE_FLOATS
    return tp


def _ref_traj(rows: list[list[float]], t_begin: float, timescale: float,
              shift: tuple[float, float, float, float]) -> R.PiecewiseTraj:
    """The reference trajectory. Its inputs as Python floats: ``cfloat.f32`` rounds those
    (a ``np.float64`` it would pass through unrounded)."""
    tb, ts, sx, sy, sz, syaw = (float(f32(v)) for v in (t_begin, timescale, *shift))
    return R.PiecewiseTraj([R.Poly4d.from_floats([float(f32(v)) for v in r]) for r in rows],
                           t_begin=tb, timescale=ts, shift=(sx, sy, sz), shift_yaw=syaw)


def _figure8_rows() -> list[list[float]]:
    """config/plans/figure8.yaml's pieces, cflib's [duration, x.., y.., z.., yaw..] order
    turned into the memory order x.. y.. z.. yaw.. duration."""
    plan = yaml_load((PLANS / "figure8.yaml").read_text())
    for step in plan["sequence"]:
        if "upload_trajectory" in step:
            pieces = step["upload_trajectory"]["pieces"]
            return [list(p[1:]) + list(p[:1]) for p in pieces]
    raise AssertionError("figure8.yaml: no upload_trajectory")


def _boundaries(rows: list[list[float]], t_begin: np.float32, ts: np.float32) -> list[float]:
    """The piece boundaries (float32 sums of the stretched durations from ``t_begin``) and
    the float32 values either side of each."""
    out = []
    t = t_begin
    for r in [None, *rows]:
        if r is not None:
            t = t + f32(r[-1]) * ts
        out += [t, np.nextafter(t, f32(-np.inf)), np.nextafter(t, f32(np.inf))]
    return [float(v) for v in out]


def _times(rows: list[list[float]], t_begin: float, ts: float, n: int,
           rng: np.random.Generator) -> list[float]:
    """Sample times: before ``t_begin``, through every piece, at and around its boundaries,
    past the end, and the non-finite ones."""
    tb, s = f32(t_begin), f32(ts)
    total = float(sum(f32(r[-1]) for r in rows) * s)
    grid = rng.uniform(float(tb) - 0.5, float(tb) + total + 0.5, n)
    special = [float(tb) - 3.0, float(tb) + total + 10.0, math.inf, -math.inf, math.nan]
    return [float(f32(v)) for v in grid] + _boundaries(rows, tb, s) + special


def _check_traj(rows: list[list[float]], t_begin: float, ts: float,
                shift: tuple[float, float, float, float], times: list[float]) -> int:
    tp = _tp(rows)
    n = len(rows)
    traj = _ref_traj(rows, t_begin, ts, shift)
    a = [float(v) for v in (traj.t_begin, traj.timescale, *traj.shift, traj.shift_yaw)]
    tb, s, sx, sy, sz, syaw = a
    EV = np.zeros(N_EV)
    for t in times:
        t32 = f32(t)
        EV[:] = 7.0  # everything written
        KT.piecewise_eval(tp, n, tb, s, sx, sy, sz, syaw, float(t32), EV)
        _assert_same_eval(EV, R.piecewise_eval(traj, t32), f"forward t={t} {ts} {shift}")
        EV[:] = 7.0
        KT.piecewise_eval_reversed(tp, n, tb, s, sx, sy, sz, float(t32), EV)
        _assert_same_eval(EV, R.piecewise_eval_reversed(traj, t32),
                          f"reversed t={t} {ts} {shift}")
        assert KT.piecewise_is_finished(tp, n, tb, s, float(t32)) is \
            R.piecewise_is_finished(traj, t32)
    assert _same(KT.piecewise_duration(tp, n, s), R.piecewise_duration(traj))
    return len(times)


def _random_rows(rng: np.random.Generator, n: int) -> list[list[float]]:
    """``n`` pieces with every axis moving (yaw too), coefficients shrinking with the order
    as a fitted trajectory's do, some exact zeros and negative zeros."""
    rows = []
    for _ in range(n):
        c = rng.normal(0.0, 1.0, (4, 8)) * (0.6 ** np.arange(8)) * rng.uniform(0.2, 2.0)
        c[rng.random((4, 8)) < 0.15] = 0.0
        c[rng.random((4, 8)) < 0.05] = -0.0
        rows.append(list(c.ravel()) + [float(rng.uniform(0.15, 1.6))])
    return rows


# ---------------------------------------------------------------- trajectories

@pytest.mark.parametrize("ts", TIMESCALES)
def test_figure8_equals_the_reference(ts: float) -> None:
    rows = _figure8_rows()
    assert len(rows) == 10
    rng = np.random.default_rng(8)
    count = 0
    for i, shift in enumerate(SHIFTS):
        t_begin = (0.0, 2.5, 13.37, -1.0, 100.01)[i]
        count += _check_traj(rows, t_begin, ts, shift, _times(rows, t_begin, ts, 60, rng))
    assert count > 300


@pytest.mark.parametrize("seed", range(4))
def test_random_pieces_equal_the_reference(seed: int) -> None:
    rng = np.random.default_rng(1000 + seed)
    rows = _random_rows(rng, int(rng.integers(1, 6)))
    for ts in (*TIMESCALES, float(rng.uniform(0.3, 3.0))):
        shift = (*rng.normal(0.0, 2.0, 3), float(rng.uniform(-10.0, 10.0)))
        t_begin = float(rng.uniform(-5.0, 50.0))
        _check_traj(rows, t_begin, ts, shift, _times(rows, t_begin, ts, 25, rng))


def test_planned_piece_equals_the_reference() -> None:
    """A go_to's single piece as the planner makes it (``piecewise_plan_7th_order_no_jerk``)."""
    traj = R.PiecewiseTraj([R.Poly4d(0.0)])
    v = lambda *x: tuple(f32(c) for c in x)  # noqa: E731
    R.piecewise_plan_7th_order_no_jerk(traj, f32(2.3), v(0.1, -0.4, 0.3), f32(0.2),
                                       v(0.5, 0.0, -0.1), f32(0.3), v(0.0, 0.2, 0.0),
                                       v(1.5, 1.0, 1.2), f32(-2.9), v(0.0, 0.0, 0.0), f32(0.0),
                                       v(0.0, 0.0, 0.0))
    rows = [traj.pieces[0].to_floats()]
    rng = np.random.default_rng(3)
    for shift in SHIFTS[:3]:
        _check_traj(rows, 4.2, 1.0, shift, _times(rows, 4.2, 1.0, 40, rng))


def test_degenerate_pieces_equal_the_reference() -> None:
    """Signed zeros (a piece all +0, one all −0), free fall (a + g = 0: the body rates NaN),
    a hover straight up (yaw only), and NaN and infinite coefficients."""
    zero = [0.0] * 32 + [1.0]
    negz = [-0.0] * 32 + [0.5]
    fall = [0.0] * 32 + [0.8]
    fall[16 + 2] = -float(R.GRAV) / 2          # z = −g t²/2: thrust exactly 0
    spin = [0.0] * 32 + [1.2]
    spin[24:28] = [0.1, 1.0, -0.5, 0.25]
    nan = _random_rows(np.random.default_rng(5), 1)[0]
    nan[9] = math.nan
    inf = _random_rows(np.random.default_rng(6), 1)[0]
    inf[20] = -math.inf
    rng = np.random.default_rng(7)
    for rows in ([zero], [negz], [fall, zero], [spin, negz], [zero, nan], [inf, spin]):
        for ts in TIMESCALES:
            for shift in SHIFTS[:2] + ((-0.0, -0.0, -0.0, -0.0),):
                _check_traj(rows, 1.0, ts, shift, _times(rows, 1.0, ts, 12, rng))


def test_sparse_pieces_signed_zeros_equal_the_reference() -> None:
    """Pieces of a few small coefficients, the rest +0 or −0, at times (±0 among them) where
    Horner's sums, the thrust and the flatness map's products come out as zeros of either
    sign: every sign as the reference's."""
    rng = np.random.default_rng(17)
    vals = np.array([0.0, -0.0, 1.0, -1.0, 0.5, -2.0])
    zeros = (0.0, -0.0)
    for _ in range(150):
        c = rng.choice(vals, size=32, p=[0.35, 0.35, 0.075, 0.075, 0.075, 0.075])
        rows = [[float(v) for v in c] + [1.0]]
        shift = (*(float(rng.choice(zeros)) for _ in range(3)),
                 float(rng.choice([0.0, -0.0, 0.7, -0.7, math.pi])))
        ts = float(rng.choice([1.0, 1.7]))
        _check_traj(rows, 0.0, ts, shift, [0.0, -0.0, 0.5, -0.5, 1.0, 2.0])


def test_invalid_is_all_nan() -> None:
    EV = np.zeros(N_EV)
    KT.traj_eval_invalid(EV)
    _assert_same_eval(EV, R.traj_eval_invalid(), "invalid")
    assert np.isnan(EV).all()


def test_duration_and_finished_over_many_pieces() -> None:
    rng = np.random.default_rng(11)
    rows = _random_rows(rng, 40)
    tp = _tp(rows)
    for n in (1, 2, 7, 40):
        for ts in (*TIMESCALES, 0.1, 3.3):
            traj = _ref_traj(rows[:n], 0.5, ts, SHIFTS[0])
            d = KT.piecewise_duration(tp, n, float(traj.timescale))
            assert _same(d, R.piecewise_duration(traj))
            end = f32(0.5) + f32(d)
            for t in (end, np.nextafter(end, f32(0.0)), np.nextafter(end, f32(np.inf)),
                      f32(0.5), f32(-1.0), f32(math.nan), f32(math.inf)):
                got = KT.piecewise_is_finished(tp, n, 0.5, float(traj.timescale), float(t))
                assert got is R.piecewise_is_finished(traj, f32(t)), (n, ts, t)


# ---------------------------------------------------------------- scalar helpers

def _angles(rng: np.random.Generator) -> np.ndarray:
    """Random float32 angles and the edge ones: ±π, ±2π and their neighbours, multiples of
    π, zeros of both signs, large, infinite and NaN."""
    pi, two_pi = f32(math.pi), f32(2 * math.pi)
    edges = []
    for v in (pi, -pi, two_pi, -two_pi, f32(3 * math.pi), f32(-3 * math.pi), f32(0.0)):
        edges += [v, np.nextafter(v, f32(np.inf)), np.nextafter(v, f32(-np.inf))]
    edges += [f32(-0.0), f32(1e7), f32(-3.4e38), f32(np.inf), f32(-np.inf), f32(np.nan)]
    rand = np.concatenate([rng.uniform(-4.0, 4.0, 600), rng.uniform(-100.0, 100.0, 300),
                           rng.normal(0.0, 1e4, 100)]).astype(np.float32)
    return np.concatenate([np.array(edges, dtype=np.float32), rand])


def test_scalar_helpers_equal_the_reference() -> None:
    rng = np.random.default_rng(42)
    xs = _angles(rng)
    for x in xs:
        assert _same(KT.normalize_radians(x), R.normalize_radians(x)), x
        assert _same(KT.radians(x), R.radians(x)), x
        assert _same(KT.degrees(x), R.degrees(x)), x
    goals = np.concatenate([xs[::-1], xs[:200]])
    starts = np.concatenate([xs, xs[:200] + f32(math.pi)]).astype(np.float32)
    for s, g in zip(starts, goals, strict=True):
        assert _same(KT.shortest_signed_angle_radians(s, g),
                     R.shortest_signed_angle_radians(s, g)), (s, g)


def test_scalar_helpers_are_float32_in_compiled_code() -> None:
    """Called from numba code on float32 they return float32 (no widening to double)."""
    import numba

    @numba.njit
    def types(x):  # noqa: ANN001, ANN202
        return (KT.normalize_radians(x), KT.shortest_signed_angle_radians(x, x),
                KT.radians(x), KT.degrees(x))

    types(f32(1.0))
    sig = types.nopython_signatures[0]
    assert all(t == numba.float32 for t in sig.return_type), sig


# ---------------------------------------------------------------- generated code

FUSED = re.compile(r"\bv?fn?m(?:add|sub)\d{3}[ps][sd]\b|fmuladd|llvm\.fma|\bcontract\b"
                   r"|\bfast\b")
DOUBLE_ARITH = re.compile(r"\bv?(?:add|sub|mul|div)[sp]d\b")
ALLOC = re.compile(r"NRT_MemInfo_alloc|NRT_Allocate")


def test_hot_functions_are_float32_without_fma_or_allocation() -> None:
    """As test_kernel_float32.py reads the kernel's stages: the evaluation's arithmetic is
    single precision (sin, cos, sqrt and fmod take doubles, no double arithmetic), no fused
    multiply-add, and no heap allocation (freshly compiled: a cached function has no code
    to read)."""
    import numba

    t = numba.types
    tp, ev = numba.typeof(np.zeros((3, PIECE_FLOATS))), numba.typeof(np.zeros(N_EV))
    d, i, f = t.float64, t.int64, t.float32
    poly = t.UniTuple(f, 8)
    sigs = {
        "piecewise_eval": (tp, i, d, d, d, d, d, d, d, ev),
        "piecewise_eval_reversed": (tp, i, d, d, d, d, d, d, ev),
        "_poly4d_eval": (poly, poly, poly, poly, f, ev),
        "_traj_eval_transform": (ev, f, f, f, f),
    }
    for name, sig in sigs.items():
        fresh = numba.njit(sig, cache=False, nogil=True, error_model="numpy")(
            getattr(KT, name).py_func)
        s = fresh.signatures[0]
        asm, llvm = fresh.inspect_asm(s), fresh.inspect_llvm(s)
        assert asm and llvm, name
        assert not FUSED.findall(asm) and not FUSED.findall(llvm), name
        assert not DOUBLE_ARITH.findall(asm), (name, DOUBLE_ARITH.findall(asm)[:5])
        assert not ALLOC.findall(llvm), name
