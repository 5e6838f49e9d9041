"""Profile of box_settle by phase of the step: where a run's wall time goes (issue 18).

    python benchmarks/dem_phase_profile.py                       # N 5,000, settle 30,000 steps
    python benchmarks/dem_phase_profile.py --nx 50 --ny 40 --nz 10 --threads 1,2

Wraps (does not copy) the engine's phase methods and the kernels a rebuild calls with
wall-clock timers and prints, per thread count, the share of the run's wall time of each phase
(integrate first half, rebuild, pair + wall forces, integrate second half), the rebuild count
and mean cost, and the rebuild's parts. The timers add ~1 us per call: shares, not rates, are
the point; rates are `dem_box_settle.py`'s. The machine may be shared: record `uptime`.
"""
from __future__ import annotations

import argparse
import collections
import functools
import time

T = collections.defaultdict(float)
N = collections.Counter()


def _wrap(owner, name, key):
    fn = getattr(owner, name)

    @functools.wraps(fn)
    def timed(*a, **k):
        t0 = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            T[key] += time.perf_counter() - t0
            N[key] += 1
    setattr(owner, name, timed)


def instrument():
    from chips import engine
    from chips.kernels import neighbours as kn
    from chips.kernels import walls as kw
    S = engine.Simulation
    for name, key in (("_integrate_first", "integrate first half"), ("rebuild", "rebuild"),
                      ("_pair_and_wall_forces", "pair + wall forces"),
                      ("_integrate_second", "integrate second half"),
                      ("check_energy", "energy check")):
        _wrap(S, name, key)
    for name in ("_check_escape", "_plan_blocks"):
        _wrap(S, name, "rb " + name)
    for name in ("build_cells", "sort_by_cell", "scan_neighbours", "gather_state",
                 "remap_history", "touched_slots"):
        if hasattr(kn, name):
            _wrap(kn, name, "rb " + name)
    for name in ("count_wall_candidates", "fill_wall_candidates", "remap_wall_history"):
        _wrap(kw, name, "rb walls " + name)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nx", type=int, default=25)
    ap.add_argument("--ny", type=int, default=20)
    ap.add_argument("--nz", type=int, default=10)
    ap.add_argument("--settle", type=int, default=30000)
    ap.add_argument("--dense", type=int, default=0)
    ap.add_argument("--threads", default="1,2")
    a = ap.parse_args(argv)
    import chips
    import numba
    from chips import _jit
    from chips.params import BoxSettle
    instrument()
    for th in [0] + [int(t) for t in a.threads.split(",")]:
        warm = th == 0
        b = BoxSettle(nx=4, ny=4, nz=2, n_settle=10, n_dense=10) if warm else BoxSettle(
            nx=a.nx, ny=a.ny, nz=a.nz, n_settle=a.settle, n_dense=a.dense)
        T.clear()
        N.clear()
        w0 = time.perf_counter()
        chips.solve(chips.Params(scene="box_settle", threads=max(th, 1), box_settle=b))
        wall = time.perf_counter() - w0
        if warm:
            continue
        n = a.nx * a.ny * a.nz
        nrb = N["rebuild"]
        print(f"N {n}, {a.settle} + {a.dense} steps, threads {th} (numba {numba.get_num_threads()}"
              f" of NUMBA_NUM_THREADS {numba.config.NUMBA_NUM_THREADS}, layer "
              f"{_jit.threading_layer()}): solve {wall:.2f} s; rebuilds {nrb}, "
              f"{T['rebuild'] / max(nrb, 1) * 1e3:.2f} ms each")
        step = sum(v for k, v in T.items() if not k.startswith("rb "))
        for k, v in T.items():
            if not k.startswith("rb "):
                print(f"  {k:34s} {v:8.3f} s {100 * v / wall:5.1f} % of the solve")
        print(f"  {'(setup, output, Python between)':34s} {wall - step:8.3f} s "
              f"{100 * (wall - step) / wall:5.1f} %")
        for k, v in sorted(T.items()):
            if k.startswith("rb "):
                print(f"    {k:32s} {v:8.3f} s {100 * v / max(T['rebuild'], 1e-12):5.1f} % "
                      "of the rebuilds")


if __name__ == "__main__":
    main()
