"""The compiled kernel's trajectory evaluation (``crazyflie_sil/batch/kernel_traj.py``) gives the
reference's bits (``crazyflie_sil/firmware/pptraj.py``): every member of every evaluation equal,
NaN where the reference gives NaN, zeros of the same sign; the scalar angle helpers likewise.
The kernel evaluates trajectories prepared once (``prepare_piecewise``: the stretched, shifted,
reflected and differentiated coefficients, the rotation of ``shift_yaw``): every evaluation here
goes through that preparation, and the prepared values themselves are compared with the
reference's own copies of them."""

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


E = KT.N_TRAJ
"""Where the tests' ``C`` rows hold the evaluation (the header at 0)."""


def _prepared(rows: list[list[float]], traj: R.PiecewiseTraj, is_reversed: bool,
              j: int = 0, flights: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's arrays for flight ``j`` of ``flights``: ``TP`` (``flights``, pieces,
    ``TP_COLS``) with the pieces as stored and ``C`` (``flights``, header + EV) with the
    header's inputs (``traj``'s), everything else 7.0, then prepared."""
    n = len(rows)
    TP = np.full((flights, n, KT.TP_COLS), 7.0)
    TP[j, :, :PIECE_FLOATS] = _tp(rows)
    C = np.full((flights, E + N_EV), 7.0)
    C[j, KT.TRAJ_T_BEGIN] = traj.t_begin
    C[j, KT.TRAJ_TIMESCALE] = traj.timescale
    C[j, KT.TRAJ_SHIFT:KT.TRAJ_SHIFT + 3] = traj.shift
    C[j, KT.TRAJ_SHIFT_YAW] = traj.shift_yaw
    KT.prepare_piecewise(TP, C, j, n, is_reversed, 0)
    return TP, C


def _check_traj(rows: list[list[float]], t_begin: float, ts: float,
                shift: tuple[float, float, float, float], times: list[float]) -> int:
    n = len(rows)
    traj = _ref_traj(rows, t_begin, ts, shift)
    TPf, Cf = _prepared(rows, traj, False)
    TPr, Cr = _prepared(rows, traj, True)
    for t in times:
        t32 = f32(t)
        Cf[0, E:] = 7.0  # everything written
        KT.piecewise_eval(TPf, Cf, 0, n, 0, E, float(t32))
        _assert_same_eval(Cf[0, E:], R.piecewise_eval(traj, t32), f"forward t={t} {ts} {shift}")
        Cr[0, E:] = 7.0
        KT.piecewise_eval_reversed(TPr, Cr, 0, n, 0, E, float(t32))
        _assert_same_eval(Cr[0, E:], R.piecewise_eval_reversed(traj, t32),
                          f"reversed t={t} {ts} {shift}")
        assert KT.piecewise_is_finished(Cf, 0, 0, float(t32)) is \
            R.piecewise_is_finished(traj, t32)
        assert KT.piecewise_is_finished(Cr, 0, 0, float(t32)) is \
            R.piecewise_is_finished(traj, t32)
    assert _same(KT.piecewise_duration(Cf, 0, 0), R.piecewise_duration(traj))
    assert _same(KT.piecewise_duration(Cr, 0, 0), R.piecewise_duration(traj))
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


# ---------------------------------------------------------------- the prepared values

def _ref_copy(traj: R.PiecewiseTraj, row: int, is_reversed: bool) -> R.Poly4d:
    """The piece as the reference's evaluation makes its copy, with pptraj's own functions:
    forward stretched (unless the timescale is 1); reversed shifted, stretched, reflected."""
    tmp = traj.pieces[row].copy()
    if is_reversed:
        R.poly4d_shift(tmp, traj.shift[0], traj.shift[1], traj.shift[2], f32(0.0))
        R.poly4d_stretchtime(tmp, traj.timescale)
        for i in range(4):
            R.polyreflect(tmp.p[i])
    elif traj.timescale != f32(1.0):
        R.poly4d_stretchtime(tmp, traj.timescale)
    return tmp


def _assert_prepared(TP: np.ndarray, C: np.ndarray, j: int, traj: R.PiecewiseTraj,
                     is_reversed: bool) -> None:
    """Flight ``j``'s prepared row values == the reference's: every coefficient of every
    derivative ``poly4d_eval`` takes (the left-out top ones are the reference's +0), each
    piece's ``duration·timescale``, the duration, the angle and the rotator."""
    where = (is_reversed, float(traj.timescale), traj.shift, float(traj.shift_yaw))
    for row in range(traj.n_pieces):
        tmp = _ref_copy(traj, row, is_reversed)
        assert _same(TP[j, row, KT.PIECE_SDUR],
                     traj.pieces[row].duration * traj.timescale), (row, where)
        blocks = ((KT.PREP_X, 4), (KT.PREP_Y, 4), (KT.PREP_Z, 4), (KT.PREP_YAW, 2))
        for axis, (base, orders) in enumerate(blocks):
            p = list(tmp.p[axis])
            offsets = (KT.PREP_POS, KT.PREP_VEL, KT.PREP_ACC, KT.PREP_JERK)
            for order in range(orders):
                kept = 8 - order
                for k in range(8):
                    if k < kept:
                        got = TP[j, row, base + offsets[order] + k]
                        assert _same(got, p[k]), (row, axis, order, k, where)
                    else:
                        assert _same(0.0, p[k]), (row, axis, order, k, where)  # +0
                R.polyder(p)
    assert _same(C[j, KT.TRAJ_DURATION], R.piecewise_duration(traj)), where
    angle = R.normalize_radians(traj.shift_yaw)
    assert _same(C[j, KT.TRAJ_ANGLE], angle), where
    rot = R._mrotz(angle)
    for k in range(9):
        assert _same(C[j, KT.TRAJ_ROT + k], rot[k // 3][k % 3]), (k, where)


@pytest.mark.parametrize("seed", range(3))
def test_prepared_values_equal_the_reference(seed: int) -> None:
    """Random pieces, timescales 1 and others, both directions, shifts and shift_yaw beyond
    ±π: the prepared values are the reference's own; the other flights' rows (and the
    unused columns) are not touched."""
    rng = np.random.default_rng(500 + seed)
    rows = _random_rows(rng, int(rng.integers(1, 32)))
    for ts in (1.0, *TIMESCALES[1:], float(rng.uniform(0.2, 4.0))):
        for shift in (*SHIFTS, (*rng.normal(0.0, 2.0, 3), float(rng.uniform(-20.0, 20.0)))):
            traj = _ref_traj(rows, 3.0, ts, shift)
            for is_reversed in (False, True):
                TP, C = _prepared(rows, traj, is_reversed, j=1, flights=3)
                _assert_prepared(TP, C, 1, traj, is_reversed)
                assert (TP[(0, 2), :, :] == 7.0).all() and (C[(0, 2), :] == 7.0).all()
                assert (TP[1, :, KT.PREP_YAW + 15:] == 7.0).all()
                assert (C[1, E:] == 7.0).all()


def test_preparing_again_gives_the_same() -> None:
    """Prepared reversed over a forward preparation (and back), or after the inputs
    changed: the values of a fresh preparation (it reads only the stored pieces and the
    header's inputs)."""
    rng = np.random.default_rng(77)
    rows = _random_rows(rng, 5)
    a = _ref_traj(rows, 1.0, 1.7, SHIFTS[1])
    b = _ref_traj(rows, 2.0, 0.6, SHIFTS[3])
    TP, C = _prepared(rows, a, False)
    for traj, is_reversed in ((a, True), (b, False), (a, False), (b, True)):
        C[0, KT.TRAJ_T_BEGIN] = traj.t_begin
        C[0, KT.TRAJ_TIMESCALE] = traj.timescale
        C[0, KT.TRAJ_SHIFT:KT.TRAJ_SHIFT + 3] = traj.shift
        C[0, KT.TRAJ_SHIFT_YAW] = traj.shift_yaw
        KT.prepare_piecewise(TP, C, 0, len(rows), is_reversed, 0)
        TP2, C2 = _prepared(rows, traj, is_reversed)
        assert TP.tobytes() == TP2.tobytes() and C[0, :E].tobytes() == C2[0, :E].tobytes()
        _assert_prepared(TP, C, 0, traj, is_reversed)


def test_many_pieces_at_many_times_equal_the_reference() -> None:
    """31 pieces (an uploaded trajectory's most), timescales 1, < 1 and > 1, shift_yaw: both
    directions at 300 times each, through every piece and its end hold."""
    rng = np.random.default_rng(31)
    rows = _random_rows(rng, 31)
    for ts, shift in ((1.0, SHIFTS[2]), (0.37, SHIFTS[3]), (2.9, SHIFTS[4])):
        _check_traj(rows, 7.5, ts, shift, _times(rows, 7.5, ts, 300, rng))


def test_end_holds_use_the_stored_pieces() -> None:
    """Past the end the reference evaluates the pieces as stored, not as prepared (forward:
    the last at its duration, unstretched; reversed: the first at 0, plus the shift): at
    timescales far from 1, where the two differ."""
    rng = np.random.default_rng(12)
    rows = _random_rows(rng, 3)
    for ts in (0.5, 2.5):
        for shift in SHIFTS[1:]:
            traj = _ref_traj(rows, 0.0, ts, shift)
            end = float(R.piecewise_duration(traj))
            times = [float(np.nextafter(f32(end), f32(np.inf))), end + 1.0, end + 100.0,
                     math.inf, -math.inf, math.nan]
            _check_traj(rows, 0.0, ts, shift, times)


def test_invalid_is_all_nan() -> None:
    C = np.zeros((2, 3 + N_EV))
    KT.traj_eval_invalid(C, 1, 3)
    _assert_same_eval(C[1, 3:], R.traj_eval_invalid(), "invalid")
    assert np.isnan(C[1, 3:]).all()
    assert not C[0].any() and not C[1, :3].any()


def test_duration_and_finished_over_many_pieces() -> None:
    rng = np.random.default_rng(11)
    rows = _random_rows(rng, 40)
    for n in (1, 2, 7, 40):
        for ts in (*TIMESCALES, 0.1, 3.3):
            traj = _ref_traj(rows[:n], 0.5, ts, SHIFTS[0])
            _, C = _prepared(rows[:n], traj, bool(n % 2))
            d = KT.piecewise_duration(C, 0, 0)
            assert _same(d, R.piecewise_duration(traj))
            end = f32(0.5) + f32(d)
            for t in (end, np.nextafter(end, f32(0.0)), np.nextafter(end, f32(np.inf)),
                      f32(0.5), f32(-1.0), f32(math.nan), f32(math.inf)):
                got = KT.piecewise_is_finished(C, 0, 0, float(t))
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


@pytest.mark.slow  # compiles the code afresh to read it: a minute or two
def test_hot_functions_are_float32_without_fma_or_allocation() -> None:
    """As test_kernel_float32.py reads the kernel's stages: the evaluation's arithmetic is
    single precision (sin, cos, sqrt and fmod take doubles, no double arithmetic), no fused
    multiply-add, and no heap allocation (freshly compiled: a cached function has no code
    to read)."""
    import numba

    t = numba.types
    tp = numba.typeof(np.zeros((2, 3, KT.TP_COLS)))
    c = numba.typeof(np.zeros((2, E + N_EV)))
    d, i, f, b = t.float64, t.int64, t.float32, t.boolean
    sigs = {
        "piecewise_eval": (tp, c, i, i, i, i, d),
        "piecewise_eval_reversed": (tp, c, i, i, i, i, d),
        "_poly4d_eval": (tp, i, i, f, c, i),
        "_traj_eval_transform": (c, i, i, i),
        "prepare_piecewise": (tp, c, i, i, b, i),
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
