"""Benchmark: the rigid-body and bond kernels of the chips stage on their own.

    python benchmarks/chips_particles.py [--n 100000] [--bonds 60000] [--repeat 20]

Prints body-steps/s of `chips.kernels.rigid.rotate_bodies` (NO_SQUISH drift, 5 sub-rotations)
and bond-steps/s of `chips.kernels.bonds.bond_forces` (incremental update + stress check +
force scatter), each the median of --repeat timed calls after one compiling call
(docs/chips_particles.md, "Speed").
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np

from chips import bonds as B
from chips.kernels import bonds as KB
from chips.kernels import rigid as R
from rpud.pipeline import cpu_model


def _median_rate(fn, items: int, repeat: int) -> float:
    fn()                                   # compile
    rates = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        rates.append(items / (time.perf_counter() - t))
    return statistics.median(rates)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=100_000, help="bodies")
    ap.add_argument("--bonds", type=int, default=60_000, help="bonds")
    ap.add_argument("--repeat", type=int, default=20)
    a = ap.parse_args(argv)
    print(f"machine: nproc {os.cpu_count()}, CPU {cpu_model()}")
    rng = np.random.default_rng(0)
    q = rng.normal(size=(a.n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    lw = rng.normal(size=(a.n, 3))
    ine = 1.0 + rng.random((a.n, 3))
    rb = _median_rate(lambda: R.rotate_bodies(q, lw, ine, 1e-3), a.n, a.repeat)
    print(f"rigid.rotate_bodies: {rb:.3g} body-steps/s (N = {a.n})")
    nc = a.bonds // 2
    ns = 3 * nc
    x = np.zeros((ns, 3))
    x[:, 0] = np.arange(ns) * 0.5e-3
    bi = np.r_[np.arange(nc) * 3, np.arange(nc) * 3 + 1]
    bj = bi + 1
    rad = np.full(ns, 0.25e-3)
    tab = B.bond_table(bi, bj, rad, B.BondParams(normal_strength=1e10, shear_strength=1e10))
    st, br = B.new_state(bi.size)
    v = rng.normal(size=(ns, 3)) * 1e-3
    w = rng.normal(size=(ns, 3))
    f = np.zeros((ns, 3))
    tq = np.zeros((ns, 3))
    bf = _median_rate(lambda: KB.bond_forces(x, v, w, rad, bi, bj, tab, st, br, 1e-7, f, tq),
                      bi.size, a.repeat)
    print(f"bonds.bond_forces: {bf:.3g} bond-steps/s ({bi.size} bonds)")


if __name__ == "__main__":
    main()
