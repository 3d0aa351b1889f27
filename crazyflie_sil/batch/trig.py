"""Transcendental functions for the batch that return exactly what :mod:`math` returns.

Why this module exists: the single-drone core (``sensing/estimator.py``, ``model/frames.py``,
``firmware/position_controller.py``) calls ``math.atan2``, ``math.asin``, ``math.sin`` and
``math.cos``, i.e. the C library's functions. numpy's ufuncs of the same name may use their
own SIMD implementations instead (on this machine, with AVX-512, ``np.arctan2`` and
``np.arcsin`` come from Intel SVML and differ from glibc by an ulp in a few percent of
arguments; ``np.sin``/``np.cos`` call glibc). An ulp in an attitude is enough to change an
int16 truncation some ticks later, and with it a waypoint time, so the batch must get the
library's values bit for bit.

:func:`backend` therefore checks each ufunc once per process against :mod:`math` on a few
thousand arguments of the kinds the simulator produces (small and large angles, contiguous
and row-strided arrays). A ufunc that agrees everywhere is used directly (one C loop per
call); one that does not is replaced by ``map(math.f, ...)`` over the elements, which is
exact by construction and costs ~50-100 ns per element. The batch's worker processes start
numpy with its AVX-512 dispatch disabled (``NPY_DISABLE_CPU_FEATURES``, see
:mod:`.pool`), which makes numpy call glibc for all four, so they take the fast path.

The check is a sample, not a proof; a mismatch rate below ~1e-4 could slip through. SVML's
rate is 1e-2..1e-1, and a numpy that calls the C library agrees everywhere.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

__all__ = ["Trig", "backend"]


def _map1(f: Callable[[float], float]) -> Callable[[np.ndarray, np.ndarray], None]:
    def apply(x: np.ndarray, out: np.ndarray) -> None:
        if x.ndim == 1:
            out[:] = list(map(f, x.tolist()))
        else:
            flat = list(map(f, x.ravel().tolist()))
            out[...] = np.array(flat).reshape(x.shape)
    return apply


def _map2(f: Callable[[float, float], float]) -> Callable[[np.ndarray, np.ndarray,
                                                           np.ndarray], None]:
    def apply(y: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
        if y.ndim == 1:
            out[:] = list(map(f, y.tolist(), x.tolist()))
        else:
            flat = list(map(f, y.ravel().tolist(), x.ravel().tolist()))
            out[...] = np.array(flat).reshape(y.shape)
    return apply


def _ufunc1(f: np.ufunc) -> Callable[[np.ndarray, np.ndarray], None]:
    def apply(x: np.ndarray, out: np.ndarray) -> None:
        f(x, out=out)
    return apply


def _ufunc2(f: np.ufunc) -> Callable[[np.ndarray, np.ndarray, np.ndarray], None]:
    def apply(y: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
        f(y, x, out=out)
    return apply


@dataclass(frozen=True)
class Trig:
    """``atan2(y, x, out)``, ``asin(x, out)``, ``sin(x, out)``, ``cos(x, out)``, all exact.

    ``exact_ufuncs`` names the functions served by numpy directly (the rest go through
    :mod:`math` element by element); recorded for benchmarks and the worker handshake.
    """

    atan2: Callable[[np.ndarray, np.ndarray, np.ndarray], None]
    asin: Callable[[np.ndarray, np.ndarray], None]
    sin: Callable[[np.ndarray, np.ndarray], None]
    cos: Callable[[np.ndarray, np.ndarray], None]
    exact_ufuncs: tuple[str, ...]


def _samples() -> dict[str, tuple[np.ndarray, ...]]:
    """Arguments like the simulator's: near-level attitudes, half angles, full-range angles."""
    rng = np.random.Generator(np.random.PCG64(20260821))
    n = 6000
    small = rng.normal(0.0, 0.05, n)
    wide = rng.uniform(-math.pi, math.pi, n)
    # atan2(2(wx+yz), 1-2(x²+y²)) for near-level and for arbitrary unit quaternions
    q = rng.normal(0.0, 1.0, (4, n))
    q /= np.sqrt((q * q).sum(axis=0))
    q_lvl = np.vstack([np.ones(n), rng.normal(0.0, 0.02, (3, n))])
    q_lvl /= np.sqrt((q_lvl * q_lvl).sum(axis=0))
    ys, xs = [], []
    for w, x, y, z in (q, q_lvl):
        ys += [2.0 * (w * x + y * z), 2.0 * (w * z + x * y)]
        xs += [1.0 - 2.0 * (x * x + y * y), 1.0 - 2.0 * (y * y + z * z)]
    sinp = np.concatenate([2.0 * (q[0] * q[2] - q[3] * q[1]), small, rng.uniform(-1, 1, n)])
    angles = np.concatenate([small, 0.5 * small, wide, 0.5 * wide, rng.normal(0, 1e-4, n)])
    return {"atan2": (np.concatenate(ys), np.concatenate(xs)), "asin": (np.clip(sinp, -1, 1),),
            "sin": (angles,), "cos": (angles,)}


def _agrees(name: str, uf: np.ufunc, mf: Callable[..., float], args: tuple[np.ndarray, ...]
            ) -> bool:
    expect = np.array(list(map(mf, *(a.tolist() for a in args))))
    got = uf(*args)
    if not np.array_equal(got, expect):
        return False
    # Row-strided 2-D views and short arrays, as the batch passes them (out= into a row
    # subset of a state block), must take the same path.
    m = (len(expect) // 6) * 6
    shaped = [a[:m].reshape(3, m // 3)[::2] for a in args]
    out = np.empty((3, m // 3))
    uf(*shaped, out=out[::2])
    if not np.array_equal(out[::2], expect[:m].reshape(3, m // 3)[::2]):
        return False
    for k in (1, 3, 7, 17):
        if not np.array_equal(uf(*(a[:k] for a in args)), expect[:k]):
            return False
    return True


_BACKEND: Trig | None = None


def backend() -> Trig:
    """The exact functions for this process (checked once, then cached)."""
    global _BACKEND
    if _BACKEND is None:
        samples = _samples()
        exact = []
        with np.errstate(all="ignore"):
            ok_atan2 = _agrees("atan2", np.arctan2, math.atan2, samples["atan2"])
            ok_asin = _agrees("asin", np.arcsin, math.asin, samples["asin"])
            ok_sin = _agrees("sin", np.sin, math.sin, samples["sin"])
            ok_cos = _agrees("cos", np.cos, math.cos, samples["cos"])
        for name, ok in (("atan2", ok_atan2), ("asin", ok_asin), ("sin", ok_sin),
                         ("cos", ok_cos)):
            if ok:
                exact.append(name)
        _BACKEND = Trig(
            atan2=_ufunc2(np.arctan2) if ok_atan2 else _map2(math.atan2),
            asin=_ufunc1(np.arcsin) if ok_asin else _map1(math.asin),
            sin=_ufunc1(np.sin) if ok_sin else _map1(math.sin),
            cos=_ufunc1(np.cos) if ok_cos else _map1(math.cos),
            exact_ufuncs=tuple(exact),
        )
    return _BACKEND
