"""Where the cases run: ``local`` (a process pool, the default) or ``dask`` (dask.distributed).

Both map one top-level function over picklable arguments and report every finished case to a
callback in the parent as it completes (so results are written - and a study can resume - no
matter when the parent is stopped).

Threads: a DEM case is a numba kernel loop that would otherwise start one thread per core in
*every* worker (oversubscription: W workers x C threads on C cores). Each worker therefore sets
``NUMBA_NUM_THREADS=1`` (and ``OMP_NUM_THREADS=1``, ``NUMBA_THREADING_LAYER=omp``, see
docs/architecture.md) before numba is imported - local workers are *spawned*, not forked, so
nothing from the parent's numba state leaks in; on dask the same is set per worker (the
LocalCluster's worker environment, plus a ``client.run`` of :func:`worker_init` on every worker,
which falls back to ``numba.set_num_threads(1)`` when numba is already loaded there).

``dask`` with ``--scheduler ADDR`` assumes the workers see the study folder (shared file system),
because each case's pipeline writes its run folder there.
"""
from __future__ import annotations

import os
import sys
import time
from typing import Any, Callable, Iterable

WORKER_ENV = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "NUMBA_THREADING_LAYER": "omp",
              "MPLBACKEND": "Agg"}


def _die_with_parent() -> None:
    """Linux: the kernel sends this process SIGTERM when its parent dies (prctl
    PR_SET_PDEATHSIG), so a study killed outright (SIGKILL, the session ending) leaves no worker
    running its case on alone - one that would burn a core for nothing (its parent writes the
    results) and race a restarted study in the same case folder. Elsewhere: nothing."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes
        import signal
        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, int(signal.SIGTERM))
        if os.getppid() == 1:           # the parent died before the call: go now
            os._exit(1)
    except Exception:  # noqa: BLE001 - no libc prctl: the parent's own cleanup still applies
        pass


def worker_init() -> None:
    """Per-worker setup: one numba/OpenMP thread, omp layer (before numba loads if possible);
    the worker dies with the study (`_die_with_parent`)."""
    _die_with_parent()
    for k, v in WORKER_ENV.items():
        os.environ[k] = v if k != "NUMBA_THREADING_LAYER" else os.environ.get(k, v)
    if "numba" in sys.modules:      # already loaded (e.g. an existing dask worker): cap it now
        try:
            import numba
            numba.set_num_threads(1)
        except Exception:  # noqa: BLE001 - a cap that cannot be set must not kill the worker
            pass


def default_workers() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


# --------------------------------------------------------------------------- progress
def _fmt_s(s: float) -> str:
    if not (s == s) or s == float("inf"):
        return "?"
    s = int(round(s))
    return f"{s // 3600}h{(s % 3600) // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


class CaseProgress:
    """done / running / failed over cases with an ETA; one rewritten line on a TTY, off elsewhere."""

    def __init__(self, total: int, workers: int, label: str = "study", enabled: bool | None = None,
                 stream=None):
        self.total, self.workers, self.label = total, max(1, workers), label
        self.stream = stream or sys.stderr
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.done = self.failed = 0
        self.t0 = time.perf_counter()
        self._last = 0.0

    @property
    def running(self) -> int:
        return min(self.workers, self.total - self.done - self.failed)

    def eta_s(self) -> float:
        finished = self.done + self.failed
        if finished == 0:
            return float("nan")
        return (time.perf_counter() - self.t0) / finished * (self.total - finished)

    def line(self) -> str:
        return (f"[{self.label}] {self.done}/{self.total} done, {self.running} running, "
                f"{self.failed} failed, ETA {_fmt_s(self.eta_s())}")

    def update(self, ok: bool) -> None:
        if ok:
            self.done += 1
        else:
            self.failed += 1
        self.show()

    def show(self, force: bool = False) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if not force and now - self._last < 0.2 and self.done + self.failed < self.total:
            return
        self._last = now
        self.stream.write("\r" + self.line() + "\033[K")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\r" + self.line() + "\033[K\n")
            self.stream.flush()


# --------------------------------------------------------------------------- executors
Callback = Callable[[Any, bool, Any], None]   # (key, ok, value or error dict)


def run_local(fn: Callable, items: Iterable[tuple[Any, tuple]], on_done: Callback, *,
              workers: int | None = None) -> None:
    """Map ``fn(*args)`` over ``items = [(key, args), ...]`` on a spawned process pool."""
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    items = list(items)
    if not items:
        return
    workers = workers or default_workers()
    if workers < 1:
        raise ValueError(f"--workers {workers}: must be >= 1")
    ctx = mp.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=min(workers, len(items)), mp_context=ctx,
                               initializer=worker_init)
    futures = {}
    restore = _sigterm_raises()
    try:
        for key, args in items:
            futures[pool.submit(fn, *args)] = key
        pending = set(futures)
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in finished:
                key = futures[fut]
                try:
                    ok, value = fut.result()
                except BrokenProcessPool as exc:
                    ok, value = False, {"type": "BrokenProcessPool",
                                        "error": f"the worker process died ({exc})", "traceback": ""}
                except Exception as exc:  # noqa: BLE001 - e.g. an unpicklable result
                    ok, value = False, {"type": type(exc).__name__, "error": str(exc), "traceback": ""}
                on_done(key, ok, value)
    except BaseException:
        # stopped (Ctrl-C, SIGTERM): the running cases stop too - each goes on from its last
        # checkpoint when the study is run again; a worker left running would race it
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            proc.terminate()
        for proc in procs:
            proc.join(timeout=10)
        raise
    finally:
        restore()
    pool.shutdown(wait=True)


def _sigterm_raises() -> Callable[[], None]:
    """Turn SIGTERM (kill, a batch system's stop) into SystemExit in the main thread for the
    pool's lifetime, so `run_local` stops its workers as on Ctrl-C; returns the undo."""
    import signal
    import threading
    if threading.current_thread() is not threading.main_thread():
        return lambda: None

    def _raise(signum, frame):
        raise SystemExit(128 + signum)

    old = signal.signal(signal.SIGTERM, _raise)
    return lambda: signal.signal(signal.SIGTERM, old)


def run_dask(fn: Callable, items: Iterable[tuple[Any, tuple]], on_done: Callback, *,
             workers: int | None = None, scheduler: str | None = None) -> None:
    """Same on dask.distributed: an existing scheduler, or a LocalCluster of 1-thread processes."""
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError as exc:  # pragma: no cover - dask is a declared dependency
        raise RuntimeError("--executor dask needs dask.distributed: pip install 'dask[distributed]'") from exc
    items = list(items)
    if not items:
        return
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        n = workers or default_workers()
        if n < 1:
            raise ValueError(f"--workers {n}: must be >= 1")
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None, env=dict(WORKER_ENV))
        client = Client(cluster)
    try:
        client.run(worker_init)
        futs = {}
        for key, args in items:
            # pure=False: same arguments must still run (a rerun after a corrupted file)
            futs[client.submit(fn, *args, pure=False)] = key
        for fut in as_completed(list(futs)):
            key = futs[fut]
            try:
                ok, value = fut.result()
            except Exception as exc:  # noqa: BLE001 - a lost worker, an unpicklable result
                ok, value = False, {"type": type(exc).__name__, "error": str(exc), "traceback": ""}
            on_done(key, ok, value)
    except BaseException:
        for f in futs:
            f.cancel()
        raise
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


CONNECT_TIMEOUT_S = 3.0   #: a scheduler on the network answers a TCP connect in milliseconds


def check_scheduler(address: str, timeout: float = CONNECT_TIMEOUT_S) -> None:
    """Refuse a dask scheduler address that no scheduler answers, within ``timeout`` seconds
    (dask's own ``Client`` waits 30 s and then raises OSError). Two steps: a TCP connect (a
    refused port, an unknown host, a host that does not answer), then dask's handshake on that
    address (something else listening there: the dashboard port 8787, a proxy). Only tcp/tls
    addresses (and bare HOST:PORT) are checked."""
    import socket
    from urllib.parse import urlsplit
    text = address if "://" in address else f"tcp://{address}"
    url = urlsplit(text)
    if url.scheme not in ("tcp", "tls"):
        return
    head = f"--scheduler = {address}"
    allowed = "allowed: the address of a running scheduler, tcp://HOST:PORT (`dask scheduler`)"
    try:
        host, port = url.hostname, url.port or 8786
    except ValueError as exc:
        raise ValueError(f"{head}: not an address ({exc}); {allowed}") from None
    if not host:
        raise ValueError(f"{head}: no host; {allowed}")
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as exc:
        reason = "no answer" if isinstance(exc, socket.timeout) else (exc.strerror or str(exc))
        raise ValueError(f"{head}: no dask scheduler reachable at {host}:{port} ({reason}, "
                         f"{timeout:g} s connect timeout); {allowed}") from None
    try:
        _handshake(text, timeout)
    except Exception as exc:  # noqa: BLE001 - whatever answers there, it is not a scheduler
        raise ValueError(f"{head}: {host}:{port} answers, but not as a dask scheduler (the "
                         f"dask handshake failed: {type(exc).__name__}); {allowed}") from None


def _handshake(address: str, timeout: float) -> None:
    """Open and close one dask comm (its handshake) to ``address``; skipped inside a running
    event loop (the caller's loop cannot be blocked; the Client then reports)."""
    import asyncio
    try:
        asyncio.get_running_loop()
        return
    except RuntimeError:
        pass
    from distributed.comm import connect

    async def probe():
        comm = await connect(address, timeout=timeout)
        await comm.close()
    asyncio.run(probe())


def check_executor(executor: str, workers: int | None = None,
                   scheduler: str | None = None) -> None:
    """What a study refuses before it starts: the executor name, --workers, --scheduler."""
    if executor not in ("local", "dask"):
        raise ValueError(f"--executor {executor!r}: not one of 'local', 'dask'")
    if workers is not None and workers < 1:
        raise ValueError(f"--workers {workers}: must be >= 1")
    if scheduler and executor != "dask":
        raise ValueError("--scheduler is only for --executor dask")
    if scheduler:
        check_scheduler(scheduler)


def run_items(fn: Callable, items, on_done: Callback, *, executor: str = "local",
              workers: int | None = None, scheduler: str | None = None) -> None:
    check_executor(executor, workers, scheduler)
    if executor == "local":
        run_local(fn, items, on_done, workers=workers)
    else:
        run_dask(fn, items, on_done, workers=workers, scheduler=scheduler)
