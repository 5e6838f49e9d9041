"""A barrier inside one numba parallel region: atomics, a short spin, then a Linux futex.

numba's `prange` ends every parallel region with OpenMP's join, and each region costs a wake-up
of the sleeping threads at its start and a barrier at its end (measured on the 2-core KVM
development machine: 4-5 us to start and 8-25 us to leave a region on 2 threads, against 3 + 3
us on one; docs/performance.md, "one parallel region per step"). A step of the sphere engine
needs a barrier between the drift (every position moved) and the force pass (which reads its
neighbours' positions); `barrier` lets both run in one region (`kernels.forces.step_forces`).

Protocol (`sync`, int32[2]: arrivals, sleepers flag; zeroed by the caller before the region):
every block adds 1 to the arrivals; the one that brings them to `nblocks` wakes the sleepers
(only if one went to sleep) and passes; the others spin `spin` times on the counter (`pause`),
then set the sleepers flag, re-read the counter and sleep on it (FUTEX_WAIT_PRIVATE with the
timeout `ts` = (s, ns)). The flag and the counter are sequentially consistent atomics, so
either the sleeper sees the last arrival or the last arrival sees the sleeper (Dekker's
argument). A block that has slept `max_waits` timeouts gives up by adding POISON to the counter
with a compare-and-swap that succeeds only while the counter is short of `nblocks`: the counter
is the one place that decides, so either every block passes or every block fails (`failed`).
Giving up happens only if the team has fewer threads than blocks (two blocks on one thread would
wait for each other); the caller then finishes the step the ordinary way. Sleeping instead of
spinning matters on a shared machine: spinning barriers (libgomp's GOMP_SPINCOUNT, or this one
without the futex) ran 3-9x slower with one other busy process on the 2 cores
(docs/performance.md).

Linux only (the futex system call; its number per architecture below); `AVAILABLE` is False
elsewhere and the engine keeps two regions per step. The futex is called through libc's
`syscall` (linked by name, so the kernels stay cacheable). References: Drepper, "Futexes Are
Tricky" (2011), the futex(2) manual; Herlihy & Shavit, The Art of Multiprocessor Programming
(2008) s2.2-2.3 (flag protocols under sequential consistency).
"""
from __future__ import annotations

import platform
import sys

import llvmlite.ir as ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from .._jit import njit_inline

#: SYS_futex by machine (Linux); None: no in-region barrier on this platform
_FUTEX_NR = {"x86_64": 202, "amd64": 202, "aarch64": 98, "arm64": 98}
FUTEX_NR = _FUTEX_NR.get(platform.machine().lower()) if sys.platform.startswith("linux") else None
AVAILABLE = FUTEX_NR is not None
_IS_X86 = platform.machine().lower() in ("x86_64", "amd64")

POISON = 1 << 20   #: added to the arrivals by a block that gives up
FUTEX_WAIT_PRIVATE = 128
FUTEX_WAKE_PRIVATE = 129
INT32_MAX = 2147483647


def _elem_ptr(context, builder, aryty, ary_val, idx):
    ary = context.make_array(aryty)(context, builder, ary_val)
    return cgutils.get_item_pointer(context, builder, aryty, ary, [idx])


@intrinsic
def atomic_add32(typingctx, arr, idx, val):
    """arr[idx] += val atomically (int32 array, sequentially consistent); returns the old
    value."""
    sig = types.int32(arr, idx, val)

    def codegen(context, builder, signature, args):
        ptr = _elem_ptr(context, builder, signature.args[0], args[0], args[1])
        v = context.cast(builder, args[2], signature.args[2], types.int32)
        return builder.atomic_rmw("add", ptr, v, "seq_cst")
    return sig, codegen


@intrinsic
def atomic_load32(typingctx, arr, idx):
    """arr[idx] read atomically (int32 array, sequentially consistent)."""
    sig = types.int32(arr, idx)

    def codegen(context, builder, signature, args):
        ptr = _elem_ptr(context, builder, signature.args[0], args[0], args[1])
        return builder.load_atomic(ptr, "seq_cst", 4)
    return sig, codegen


@intrinsic
def atomic_store32(typingctx, arr, idx, val):
    """arr[idx] = val atomically (int32 array, sequentially consistent)."""
    sig = types.void(arr, idx, val)

    def codegen(context, builder, signature, args):
        ptr = _elem_ptr(context, builder, signature.args[0], args[0], args[1])
        v = context.cast(builder, args[2], signature.args[2], types.int32)
        builder.store_atomic(v, ptr, "seq_cst", 4)
        return context.get_dummy_value()
    return sig, codegen


@intrinsic
def atomic_cas32(typingctx, arr, idx, expected, new):
    """arr[idx] = new if arr[idx] == expected, atomically (int32 array, sequentially
    consistent); returns True if it swapped."""
    sig = types.boolean(arr, idx, expected, new)

    def codegen(context, builder, signature, args):
        ptr = _elem_ptr(context, builder, signature.args[0], args[0], args[1])
        e = context.cast(builder, args[2], signature.args[2], types.int32)
        n = context.cast(builder, args[3], signature.args[3], types.int32)
        res = builder.cmpxchg(ptr, e, n, "seq_cst", "seq_cst")
        return builder.extract_value(res, 1)
    return sig, codegen


@intrinsic
def cpu_relax(typingctx):
    """The spin-wait hint (x86 `pause`; nothing elsewhere)."""
    sig = types.void()

    def codegen(context, builder, signature, args):
        if _IS_X86:
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), []),
                                                "llvm.x86.sse2.pause")
            builder.call(fn, [])
        return context.get_dummy_value()
    return sig, codegen


@intrinsic
def futex(typingctx, arr, idx, op, val, ts):
    """syscall(SYS_futex, &arr[idx], op, val, &ts, 0, 0) for an int32 array element and a
    timespec ts (int64[2]: s, ns). Returns the system call's result (-1 on timeout or when
    arr[idx] != val at the wait)."""
    sig = types.int64(arr, idx, op, val, ts)

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        ptr = _elem_ptr(context, builder, signature.args[0], args[0], args[1])
        tsa = context.make_array(signature.args[4])(context, builder, args[4])
        op_ = context.cast(builder, args[2], signature.args[2], types.int64)
        val_ = context.cast(builder, args[3], signature.args[3], types.int64)
        fnty = ir.FunctionType(i64, [i64], var_arg=True)
        fn = cgutils.get_or_insert_function(builder.module, fnty, "syscall")
        return builder.call(fn, [ir.Constant(i64, FUTEX_NR or 0), builder.ptrtoint(ptr, i64), op_,
                                 val_, builder.ptrtoint(tsa.data, i64), ir.Constant(i64, 0),
                                 ir.Constant(i64, 0)])
    return sig, codegen


@njit_inline
def barrier(sync, nblocks, ts, spin, max_waits):
    """Wait until all `nblocks` blocks of the region have arrived (module docstring). Returns
    True when they all have, False when the barrier failed (then it fails for every block)."""
    old = atomic_add32(sync, 0, 1)
    if old >= POISON:
        return False
    if old == nblocks - 1:
        if atomic_load32(sync, 1) != 0:
            futex(sync, 0, FUTEX_WAKE_PRIVATE, INT32_MAX, ts)
        return True
    spins = 0
    waits = 0
    while True:
        cur = atomic_load32(sync, 0)
        if cur >= POISON:
            return False
        if cur >= nblocks:
            return True
        if spins < spin:
            cpu_relax()
            spins += 1
            continue
        atomic_store32(sync, 1, 1)
        cur = atomic_load32(sync, 0)
        if cur >= POISON:
            return False
        if cur >= nblocks:
            return True
        futex(sync, 0, FUTEX_WAIT_PRIVATE, cur, ts)
        waits += 1
        if waits >= max_waits:
            cur = atomic_load32(sync, 0)
            if cur < nblocks and atomic_cas32(sync, 0, cur, cur + POISON):
                futex(sync, 0, FUTEX_WAKE_PRIVATE, INT32_MAX, ts)
                return False


def failed(sync) -> bool:
    """Whether the region's barrier failed (read after the region)."""
    return int(sync[0]) >= POISON
