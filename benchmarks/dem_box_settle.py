"""Benchmark: scene `box_settle`, our engine against LIGGGHTS 3.8 side by side.

    python benchmarks/dem_box_settle.py                      # N = 20,000, 30,000 + 20,000 steps
    python benchmarks/dem_box_settle.py --nx 25 --ny 20 --nz 10 --repeat 3
    python benchmarks/dem_box_settle.py --nx 10 --ny 10 --nz 5 --settle 3000 --dense 2000  # quick

For each thread count (1 and 2 by default) it runs our solver (numba threads) and the LIGGGHTS
deck (MPI ranks, when `liggghts` is installed; $RPUD_LIGGGHTS_DECK, else
../shared/bench/liggghts/in.box_settle beside the repository) one after the other, `--repeat`
times alternating, and prints the particle-steps/s of both per phase
(medians), their ratio, and the physics cross-check: final zmax (highest centre) and kinetic
energy (translational + rotational) of both. The machine may be shared: only the ratios of runs
taken side by side mean something.
"""
from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np
from pathlib import Path

HERE = Path(__file__).resolve().parent
#: the LIGGGHTS deck beside the repository: ../shared/bench/liggghts/in.box_settle from the
#: repository root (override with the environment variable RPUD_LIGGGHTS_DECK)
DECK_ENV = "RPUD_LIGGGHTS_DECK"
DECK_DEFAULT = HERE.parent.parent / "shared" / "bench" / "liggghts" / "in.box_settle"


def liggghts_deck() -> Path:
    """The deck: $RPUD_LIGGGHTS_DECK if set, else the path beside the repository; a clear
    error naming both when the one in use does not exist."""
    env = os.environ.get(DECK_ENV)
    deck = Path(env) if env else DECK_DEFAULT
    if not deck.is_file():
        where = "missing" if env else "unset"
        beside = "exists" if DECK_DEFAULT.is_file() else "missing"
        raise SystemExit(f"LIGGGHTS deck not found: {DECK_ENV} = {env or ''!r} ({where}); "
                         f"beside the repository: {DECK_DEFAULT} ({beside}); set {DECK_ENV} "
                         "to the deck in.box_settle, or run with --no-liggghts")
    return deck


def run_ours(nx, ny, nz, settle, dense, threads, rolling):
    import chips
    from chips.params import BoxSettle, Contact
    p = chips.Params(scene="box_settle", threads=threads, contact=Contact(rolling=rolling),
                     box_settle=BoxSettle(nx=nx, ny=ny, nz=nz, n_settle=settle, n_dense=dense))
    s = chips.solve(p).summary()
    return {"settle": s.get("particle_steps_per_s_settle", float("nan")),
            "dense": s.get("particle_steps_per_s_dense", float("nan")),
            "cpu_settle": s.get("particle_steps_per_cpu_s_settle", float("nan")),
            "cpu_dense": s.get("particle_steps_per_cpu_s_dense", float("nan")),
            "zmax": s["bed_height_m"], "ke": s["kinetic_energy_j"],
            "zmean": s["mean_height_m"], "z95": s["height_p95_m"],
            "mem": s["memory_bytes_per_particle"], "layer": s["threading_layer"],
            "contacts": s["contacts"]}


def run_liggghts(nx, ny, nz, settle, dense, ranks, rolling):
    exe = shutil.which("liggghts")
    mpirun = shutil.which("mpirun")
    if exe is None or mpirun is None:
        return None
    n = nx * ny * nz
    ru0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [mpirun, "--bind-to", "core", "-np", str(ranks)]
        if os.geteuid() == 0:
            cmd.append("--allow-run-as-root")
        # the deck itself plus one line at the end: dump the final positions (bed profile)
        deck = Path(tmp) / "in.box_settle"
        deck.write_text(liggghts_deck().read_text()
                        + "\nwrite_dump all custom final.dump id x y z\n")
        cmd += [exe, "-in", str(deck), "-log", f"{tmp}/log", "-screen", "none",
                "-var", "nx", str(nx), "-var", "ny", str(ny), "-var", "nz", str(nz),
                "-var", "nsettle", str(settle), "-var", "ndense", str(dense),
                "-var", "roll", rolling]
        # idle MPI ranks yield the core (like our OMP_WAIT_POLICY=passive): on a shared machine
        # busy-polling ranks collapse the same way spinning OpenMP threads do
        env = {**os.environ, "OMPI_MCA_mpi_yield_when_idle": os.environ.get(
            "OMPI_MCA_mpi_yield_when_idle", "1")}
        subprocess.run(cmd, check=True, cwd=tmp, stdout=subprocess.DEVNULL,
                       stderr=subprocess.DEVNULL, env=env)
        log = Path(f"{tmp}/log").read_text(errors="replace")
        z = _dump_z(Path(tmp) / "final.dump")
    ru1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu_frac = ((ru1.ru_utime + ru1.ru_stime - ru0.ru_utime - ru0.ru_stime)
                / (time.perf_counter() - w0) / ranks)
    loops = [float(m) for m in re.findall(r"Loop time of ([0-9.eE+-]+)", log)]
    rows = re.findall(r"^\s*(\d+)\s+([0-9.eE+-]+)\s+(\d+)\s+([0-9.eE+-]+)\s+([0-9.eE+-]+)"
                      r"\s+([0-9.eE+-]+)\s+([0-9.eE+-]+)\s*$", log, flags=re.M)
    last = rows[-1]
    return {"settle": n * settle / loops[0] if settle else float("nan"),
            "dense": n * dense / loops[-1] if dense else float("nan"),
            # CPU-time based (the run's CPU share spread evenly over its phases)
            "cpu_settle": n * settle / (loops[0] * cpu_frac) if settle else float("nan"),
            "cpu_dense": n * dense / (loops[-1] * cpu_frac) if dense else float("nan"),
            "zmax": float(last[5]), "ke": float(last[3]) + float(last[4]),
            "zmean": float(z.mean()) if z.size else float("nan"),
            "z95": float(np.percentile(z, 95)) if z.size else float("nan")}


def _dump_z(path: Path) -> np.ndarray:
    """z column of a LAMMPS/LIGGGHTS custom dump (id x y z)."""
    if not path.exists():
        return np.zeros(0)
    lines = path.read_text().splitlines()
    k = next(i for i, l in enumerate(lines) if l.startswith("ITEM: ATOMS"))
    return np.array([float(l.split()[3]) for l in lines[k + 1:] if l.strip()])


def median(rows, key):
    vals = [r[key] for r in rows if r is not None]
    return statistics.median(vals) if vals else float("nan")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nx", type=int, default=50)
    ap.add_argument("--ny", type=int, default=40)
    ap.add_argument("--nz", type=int, default=10)
    ap.add_argument("--settle", type=int, default=30000)
    ap.add_argument("--dense", type=int, default=20000)
    ap.add_argument("--threads", default="1,2", help="comma-separated thread/rank counts")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--rolling", default="epsd2", choices=["epsd2", "cdt", "off"])
    ap.add_argument("--no-liggghts", action="store_true")
    a = ap.parse_args(argv)
    n = a.nx * a.ny * a.nz
    cpu = "?"
    try:
        cpu = next(l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo")
                   if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    print(f"box_settle N = {n}, steps {a.settle} + {a.dense}, rolling {a.rolling}; "
          f"nproc {os.cpu_count()}, CPU {cpu}; {time.strftime('%Y-%m-%d %H:%M:%S')}")
    # JIT warm-up at every thread count asked: kernels used only on two threads (the
    # one-region step; the parallel builds where one thread runs serial twins) would otherwise
    # compile inside the first timed settle phase on a fresh cache (2-thread settle 0.33x
    # LIGGGHTS in such a run, 2026-12-25 12:50, against 1.5-1.9x warm)
    for th in sorted({int(t) for t in a.threads.split(",")}):
        run_ours(4, 4, 2, 10, 10, th, a.rolling)
    table = []
    for th in [int(t) for t in a.threads.split(",")]:
        ours, lig = [], []
        for rep in range(a.repeat):
            ours.append(run_ours(a.nx, a.ny, a.nz, a.settle, a.dense, th, a.rolling))
            if not a.no_liggghts:
                lig.append(run_liggghts(a.nx, a.ny, a.nz, a.settle, a.dense, th, a.rolling))
            print(f"  threads {th} rep {rep}: ours dense {ours[-1]['dense']:.3e}"
                  + (f", LIGGGHTS dense {lig[-1]['dense']:.3e}" if lig and lig[-1] else ""),
                  flush=True)
        table.append((th, ours, lig))
    print()
    print(f"{'thr':>3} {'phase':>6} {'ours ps/s':>11} {'LIGGGHTS':>11} {'ratio':>6}")
    for th, ours, lig in table:
        for ph in ("settle", "dense"):
            o = median(ours, ph)
            l_ = median(lig, ph) if lig and lig[0] else float("nan")
            print(f"{th:>3} {ph:>6} {o:11.3e} {l_:11.3e} {o / l_:6.2f}")
    print()
    print("per CPU second (our process time; LIGGGHTS: loop time x its CPU share) - robust "
          "against a busy machine at 1 thread, not a speed figure at 2:")
    for th, ours, lig in table:
        for ph in ("settle", "dense"):
            o = median(ours, "cpu_" + ph)
            l_ = median(lig, "cpu_" + ph) if lig and lig[0] else float("nan")
            print(f"{th:>3} {ph:>6} {o:11.3e} {l_:11.3e} {o / l_:6.2f}")
    print()
    print("final bed (centre heights, m) and kinetic energy (J), ours / LIGGGHTS:")
    print(f"{'thr':>3} {'zmax':>21} {'z 95th pct':>21} {'z mean':>21} {'KE':>21} "
          f"{'B/particle':>10}")
    for th, ours, lig in table:
        def both(key, fmt):
            lv = median(lig, key) if lig and lig[0] else float("nan")
            return f"{median(ours, key):{fmt}}/{lv:{fmt}}"
        print(f"{th:>3} {both('zmax', '10.4e')} {both('z95', '10.4e')} {both('zmean', '10.4e')} "
              f"{both('ke', '10.3e')} {median(ours, 'mem'):10.1f}")
    print(f"threading layer: {table[0][1][0]['layer']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
