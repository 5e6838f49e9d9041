"""BLAS thread control around the sparse solves of the fe2d model (threadpoolctl)."""
from __future__ import annotations

import contextlib


@contextlib.contextmanager
def single_thread_blas():
    """Run the enclosed code with BLAS on one thread, then restore (threadpoolctl).

    ARPACK's Lanczos steps are BLAS-1/2 operations on vectors of 1e4-1e5 entries: threading
    them buys nothing and, on a shared 2-core machine, OpenBLAS's spinning threads made one
    eigensolve 10x slower (5.5 s -> 0.58 s for 20k DOFs, measured).
    """
    from threadpoolctl import threadpool_limits
    with threadpool_limits(limits=1, user_api="blas"):
        yield

