"""The floating-point environment of the time loop: subnormal numbers flushed to zero.

Ahead of the stress wave, central differences spread a numerical precursor one cell per
step whose size falls by orders of magnitude from cell to cell (the discrete scheme's
reach, not the physical wave). Its tail passes through the subnormal range, |x| < 2.2e-308,
where every x86 operation on such a number takes a microcode assist of about a hundred
cycles. On the 200,000-cell scene with every cell computed, 2.5 % of the displacement
components were subnormal by 0.2 us, and the passes ran at about half the speed they have
on the same data without them (docs/performance.md).

Inside :func:`flushed_subnormals` the SSE control register (MXCSR) has FTZ (bit 15: a
subnormal result is written as zero) and DAZ (bit 6: a subnormal input reads as zero) set;
it is restored on exit. This is the arithmetic every x86 compiler's fast-math start-up
selects. It changes only quantities below 2.2e-308 (m, m/s, N, ...): each becomes zero,
which lies within 2.2e-308 of the exact value; anything of physical size sums the same to the
last bit, on any number of ranks. Cells whose precursor has underflowed stay exactly at rest,
so the active set (pfdem.solver.active) skips them too.

On processors other than x86-64 the register does not exist; the loop then runs with
IEEE gradual underflow and ``applied`` is False (summary.json "flush_subnormals").
"""

from __future__ import annotations

import contextlib
import platform
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Iterator

X86 = platform.machine().lower() in ("x86_64", "amd64")
FTZ_DAZ = 0x8040

if X86:
    from llvmlite import ir
    from numba import njit, types
    from numba.extending import intrinsic

    def _mxcsr_call(builder, name, slot):
        fnty = ir.FunctionType(ir.VoidType(), [ir.IntType(8).as_pointer()])
        fn = builder.module.declare_intrinsic(name, fnty=fnty)
        builder.call(fn, [builder.bitcast(slot, ir.IntType(8).as_pointer())])

    @intrinsic
    def _stmxcsr(typingctx):
        def codegen(context, builder, signature, args):
            slot = builder.alloca(ir.IntType(32))
            _mxcsr_call(builder, "llvm.x86.sse.stmxcsr", slot)
            return builder.load(slot)

        return types.uint32(), codegen

    @intrinsic
    def _ldmxcsr(typingctx, value):
        def codegen(context, builder, signature, args):
            slot = builder.alloca(ir.IntType(32))
            builder.store(args[0], slot)
            _mxcsr_call(builder, "llvm.x86.sse.ldmxcsr", slot)
            return context.get_dummy_value()

        return types.void(types.uint32), codegen

    @njit(cache=True)
    def get_mxcsr():
        """The calling thread's MXCSR."""
        return _stmxcsr()

    @njit(cache=True)
    def set_mxcsr(value):
        """Load ``value`` into the calling thread's MXCSR."""
        _ldmxcsr(value)


def flushing() -> bool:
    """Whether subnormal results are flushed to zero now (in this thread)."""
    return X86 and (int(get_mxcsr()) & FTZ_DAZ) == FTZ_DAZ


@contextlib.contextmanager
def flushed_subnormals(enabled: bool = True) -> Iterator[bool]:
    """Run the block with FTZ and DAZ set (x86-64), restoring the register after; yields
    whether the flush applies."""
    if not (enabled and X86):
        yield False
        return
    saved = int(get_mxcsr())
    set_mxcsr(saved | FTZ_DAZ)
    try:
        yield True
    finally:
        set_mxcsr(saved)
