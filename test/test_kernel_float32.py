"""The compiled kernel's firmware stages are native float32 code without fused multiply-add.

The kernel equals the float32 reference (``==``, test_fast_engines.py) only if LLVM neither
contracts ``a·b + c`` into an FMA nor widens the float32 arithmetic to double. This machine's
CPU has FMA instructions, so the check reads the generated code: the stages are compiled
afresh (the cached kernel cannot be inspected) with the kernel's own options and signatures.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

pytestmark = [pytest.mark.compiled, pytest.mark.slow]

FUSED = re.compile(r"\bv?fn?m(?:add|sub)\d{3}[ps][sd]\b|fmuladd|llvm\.fma|\bcontract\b"
                   r"|\bfast\b")
"""x86 FMA mnemonics (vfmadd213ss, …), LLVM's fused intrinsics and the fast-math flags that
would allow contraction."""
SINGLE = re.compile(r"\b(?:v?mulss|v?mulps|v?addss|v?addps|v?subss|v?subps)\b")
DOUBLE = re.compile(r"\b(?:v?mulsd|v?mulpd)\b")


def _stage_code() -> dict[str, tuple[str, str]]:
    """{stage: (assembly, LLVM IR)} of the kernel's arithmetic stages, freshly compiled."""
    numba = pytest.importorskip("numba")
    from crazyflie_sil.batch import kernel as K
    from crazyflie_sil.batch.compiled import CompiledEngine
    from crazyflie_sil.config import load_config
    from crazyflie_sil.flight.plan import load_plan

    eng = CompiledEngine(load_config(), load_plan("A"), [{}], [0])
    t = numba.types
    b = numba.typeof(np.zeros(K.N_B * K.LANES))
    bi = numba.typeof(np.zeros(K.N_BI * K.LANES, dtype=np.int64))
    c = numba.typeof(eng.c)
    i, flag = t.int64, t.boolean
    sigs = {
        "_lanes_pid_pos": (b, i, i, i, i, i, flag, i, c),
        "_lanes_pid_att": (b, i, i, i, i, i, flag, flag, t.float64),
        "_lanes_gyro_lpf": (b, i, i, i, i, c),
        "_lanes_position": (b, i, c),
        "_lanes_attitude": (b, i, c),
        "_lanes_rates_and_mix": (b, bi, i, c),
        "_yaw_setpoint": (b, bi, i, c),
        "_lanes_plant": (b, bi, i, c),
    }
    out = {}
    for name, sig in sigs.items():
        fresh = numba.njit(sig, cache=False, nogil=True, error_model="numpy")(
            getattr(K, name).py_func)
        s = fresh.signatures[0]
        out[name] = (fresh.inspect_asm(s), fresh.inspect_llvm(s))
    return out


def test_kernel_stages_have_no_fused_multiply_add_and_firmware_is_float32() -> None:
    code = _stage_code()
    for name, (asm, llvm) in code.items():
        assert asm and llvm, name
        assert not FUSED.findall(asm), (name, FUSED.findall(asm)[:5])
        assert not FUSED.findall(llvm), (name, FUSED.findall(llvm)[:5])
    for name in ("_lanes_pid_pos", "_lanes_pid_att", "_lanes_gyro_lpf", "_lanes_position",
                 "_lanes_attitude", "_lanes_rates_and_mix"):
        asm = code[name][0]
        assert SINGLE.search(asm), name       # the firmware's arithmetic is float32 …
        assert not DOUBLE.search(asm), name   # … and never widened to double
    assert DOUBLE.search(code["_lanes_plant"][0])  # the plant stays double
