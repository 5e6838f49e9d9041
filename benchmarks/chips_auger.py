"""Speed of the analytic auger: ns per auger_contacts / auger_distance call (one thread), and
the wall-force kernel `auger_forces` on 600 candidates (us per call, every candidate tested).

Sphere centres are drawn uniformly in the flute annulus between the shaft and the borehole wall
of the reference tool (R_s < r < 1.65 mm, z_b - 0.3 mm < z < z_b + L_f + 0.3 mm), those inside
the solid rejected; radii uniform in [0.05, 0.6] mm (the chip range). Also timed: centres that
do touch the auger (the wall-force kernel's hard case), and far centres (the early-out path).

    python benchmarks/chips_auger.py [n_points]
"""
import sys
import time

import numpy as np

import numba

from chips import auger as A
from chips import tool as T
from chips.kernels import auger as KA
from chips.kernels import auger_walls as ka
from chips.kernels.contact import N_HIST

# the timing loops are compiled here without the disk cache: numba's cache does not notice a
# change in chips/auger.py when the caller's own file is unchanged (stale machine code)
njit = numba.njit(fastmath=True)


@njit
def _contacts_loop(P, rad, g, out):
    n_tot = 0
    for i in range(P.shape[0]):
        n_tot += KA.auger_contacts(P[i, 0], P[i, 1], P[i, 2], rad[i], g, out)
    return n_tot


@njit
def _distance_loop(P, g):
    s = 0.0
    for i in range(P.shape[0]):
        s += KA.auger_distance(P[i, 0], P[i, 1], P[i, 2], g)[0]
    return s


@njit
def _sd(P, g):
    d = np.empty(P.shape[0])
    for i in range(P.shape[0]):
        d[i] = KA.auger_distance(P[i, 0], P[i, 1], P[i, 2], g)[0]
    return d


def points(geom, n, seed=0):
    rng = np.random.default_rng(seed)
    g = A.pack_auger(geom)
    m = 3 * n
    r = np.sqrt(rng.uniform(geom.shaft_radius ** 2, 1.65e-3 ** 2, m))
    th = rng.uniform(-np.pi, np.pi, m)
    z = rng.uniform(geom.z_bottom - 0.3e-3, geom.z_bottom + geom.flute_length + 0.3e-3, m)
    P = np.stack([r * np.cos(th), r * np.sin(th), z], 1)
    rad = rng.uniform(0.05e-3, 0.6e-3, m)
    d = _sd(P, g)
    ok = d > 0
    return P[ok][:n].copy(), rad[ok][:n].copy(), d[ok][:n]


def timeit(fn, *args, repeat=5):
    """Best of `repeat` runs, in CPU seconds of this process (the machine is shared: the CPU
    time excludes the time the process waited for a core) and in wall seconds."""
    fn(*args)  # compile / warm
    best_cpu = best_wall = np.inf
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn(*args)
        best_cpu = min(best_cpu, time.process_time() - c0)
        best_wall = min(best_wall, time.perf_counter() - t0)
    return best_cpu, best_wall


def main(n=200_000):
    numba.set_num_threads(1)
    geom = A.AugerGeometry()
    g = A.pack_auger(geom)
    P, rad, d = points(geom, n)
    out = np.zeros((KA.MAX_AUGER_CONTACTS, KA.AUGER_CONTACT_COLS))
    touch = d < rad
    cases = {"flute annulus (all)": (P, rad), "touching only": (P[touch], rad[touch]),
             "not touching": (P[~touch], rad[~touch])}
    print(f"auger: D = {geom.outer_diameter*1e3} mm, d = {geom.shaft_diameter*1e3} mm, "
          f"t = {geom.flight_thickness*1e3} mm, alpha = {geom.lift_angle_deg} deg, "
          f"pitch = {geom.pitch*1e3:.4f} mm, {geom.turns:.2f} turns")
    for name, (Pc, rc) in cases.items():
        cpu, wall = timeit(_contacts_loop, Pc, rc, g, out)
        rows = _contacts_loop(Pc, rc, g, out)
        print(f"auger_contacts  {name:22s}: {1e9 * cpu / len(Pc):7.1f} ns/call CPU "
              f"({1e9 * wall / len(Pc):7.1f} wall; {len(Pc)} calls, "
              f"{rows / len(Pc):.3f} rows/call)")
    cpu, wall = timeit(_distance_loop, P, g)
    print(f"auger_distance  {'flute annulus (all)':22s}: {1e9 * cpu / len(P):7.1f} ns/call CPU "
          f"({1e9 * wall / len(P):7.1f} wall)")
    forces_kernel(geom, g)


def forces_kernel(geom, g, n=600, calls=300):
    """`auger_forces` on n candidates drawn as above (random velocities and spins), chips and
    auger of the default chips config's materials (chip 0, steel 1), every candidate tested
    (fresh skip rows each call): best of 9."""
    from chips import Params
    from chips.materials import pair_table
    p = Params()
    ptab = pair_table([p.chip, p.steel], {(0, 0): p.chip_chip, (0, 1): p.chip_steel})
    P, rad, d = points(geom, n, seed=3)
    n = len(P)
    rng = np.random.default_rng(5)
    v, w = rng.normal(0.0, 0.01, (n, 3)), rng.normal(0.0, 10.0, (n, 3))
    m = p.chip.density * 4.0 / 3.0 * np.pi * rad ** 3
    mat = np.zeros(n, dtype=np.int64)
    cand = np.arange(n, dtype=np.int64)
    ahist = np.zeros((n * ka.N_COMP, N_HIST))
    scratch = np.zeros((n, KA.MAX_AUGER_CONTACTS, KA.AUGER_CONTACT_COLS))
    f, t = np.zeros((n, 3)), np.zeros((n, 3))

    def calls_of():
        for _ in range(calls):
            ka.auger_forces(P, v, w, rad, m, mat, cand, ahist, scratch, T.new_skip(n), g, 0.3,
                            0.0, 12.0, 12.0, 0.01, 1, ptab, 1, 1e-6, f, t)
    cpu, wall = timeit(calls_of, repeat=9)
    print(f"auger_forces    {n} candidates ({int((d < rad).sum())} touching): "
          f"{1e6 * cpu / calls:7.1f} us/call CPU ({1e6 * wall / calls:7.1f} wall)")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200_000)
