"""Run an exported LIGGGHTS deck and write what it gave: K_re(t) / mean height CSV and chart.

`run_liggghts(folder, ranks)`: `liggghts -in in.transport` in the folder (1 rank) or
`mpirun -np N liggghts -in in.transport` (N > 1; `--allow-run-as-root` when run as root), with
`-var NAME VALUE` overrides; the log goes to folder/log.liggghts, the screen to
folder/liggghts.out. The rate is read from the log's "Loop time of T on P procs for S steps
with N atoms" lines: particle-steps per second = sum N S / sum T.
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np

from .liggghts import DECK, DUMP_DIR

LOG = "log.liggghts"
SCREEN = "liggghts.out"
CSV = "peer_K_re.csv"
PNG = "peer_K_re.png"
TRAJ = "peer_trajectories.csv"
_LOOP = re.compile(r"Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms")


def command(ranks: int, variables: dict | None = None, executable: str = "liggghts") -> list:
    """The command line that runs the deck (module docstring)."""
    if ranks < 1:
        raise ValueError(f"--ranks = {ranks}: allowed: >= 1")
    cmd = [executable, "-in", DECK, "-log", LOG]
    for k, v in (variables or {}).items():
        cmd += ["-var", str(k), str(v)]
    if ranks > 1:
        mpi = ["mpirun", "-np", str(ranks)]
        if hasattr(os, "geteuid") and os.geteuid() == 0:
            mpi.append("--allow-run-as-root")
        cmd = mpi + cmd
    return cmd


def loop_rate(log_text: str) -> dict:
    """Steps, particle-steps and loop seconds summed over the log's runs, and their rate."""
    steps = psteps = 0
    secs = 0.0
    procs = 0
    for m in _LOOP.finditer(log_text):
        t, p, s, n = float(m.group(1)), int(m.group(2)), int(m.group(3)), int(m.group(4))
        steps += s
        psteps += s * n
        secs += t
        procs = p
    return {"steps": steps, "particle_steps": psteps, "loop_s": secs, "procs": procs,
            "particle_steps_per_s": psteps / secs if secs > 0 else 0.0}


def run_liggghts(folder, ranks: int = 1, variables: dict | None = None,
                 executable: str = "liggghts") -> dict:
    """Run the deck in `folder`; raises RuntimeError with the log's ERROR line on failure."""
    folder = Path(folder)
    if not (folder / DECK).is_file():
        raise FileNotFoundError(f"{folder / DECK}: no exported deck (rpud export liggghts "
                                "--out DIR first)")
    exe = shutil.which(executable)
    if exe is None:
        raise FileNotFoundError(f"{executable}: not on PATH (Debian package liggghts; "
                                "openmpi-bin for --ranks > 1)")
    (folder / DUMP_DIR).mkdir(exist_ok=True)
    for old in (folder / DUMP_DIR).glob("chips_*.dump"):
        old.unlink()
    cmd = command(ranks, variables, executable)
    t0 = time.perf_counter()
    with open(folder / SCREEN, "w") as out:
        proc = subprocess.run(cmd, cwd=folder, stdout=out, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - t0
    log = (folder / LOG).read_text(errors="replace") if (folder / LOG).is_file() else ""
    screen = (folder / SCREEN).read_text(errors="replace")
    err = [s for s in (log + screen).splitlines() if "ERROR" in s]
    if proc.returncode != 0 or err:
        raise RuntimeError(f"{' '.join(cmd)} (in {folder}) failed, exit {proc.returncode}: "
                           f"{err[0] if err else screen[-500:]}")
    return {"command": cmd, "wall_s": wall, **loop_rate(log)}


def write_outputs(folder, series: dict, compare=None) -> list[Path]:
    """peer_K_re.csv (t, K_re, mean height, chips in the borehole, leaks), peer_K_re.png
    (K_re and mean height vs t; with `compare`, an rpud chips_K_re.csv drawn beside) and
    peer_trajectories.csv (t, chip index, x, y, z of the tracked chips; NaN once left)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    folder = Path(folder)
    cols = {"t_s": series["t"], "K_re": series["k_re"], "mean_height_m": series["mean_z"],
            "chips_in_domain": series["n_in"], "leaks": series["leaks"]}
    csv = folder / CSV
    np.savetxt(csv, np.column_stack([np.asarray(v, float) for v in cols.values()]),
               delimiter=",", header=",".join(cols), comments="", fmt="%.10g")
    traj, tracked = np.asarray(series["traj"], float), np.asarray(series["tracked"])
    nt, nk = traj.shape[:2]
    rows = np.column_stack([np.repeat(np.asarray(series["t"], float), nk),
                            np.tile(tracked, nt), traj.reshape(-1, 3)]) if nk else \
        np.zeros((0, 5))
    tpath = folder / TRAJ
    np.savetxt(tpath, rows, delimiter=",", header="t_s,chip,x_m,y_m,z_m", comments="",
               fmt="%.10g")
    fig, ax = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True)
    ax[0].plot(series["t"], series["k_re"], "C1-", label="LIGGGHTS")
    if compare is not None:
        ref = np.genfromtxt(compare, delimiter=",", names=True)
        ax[0].plot(ref["t_s"], ref["K_re"], "C0-", label="rpud")
    ax[0].set_ylabel("K_re (mass fraction above z_d)")
    ax[0].set_ylim(-0.02, 1.02)
    ax[0].legend(fontsize=8)
    ax[0].grid(alpha=0.3)
    ax[1].plot(series["t"], np.asarray(series["mean_z"]) * 1e3, "C1-")
    ax[1].set_ylabel("mean chip height (mm)")
    ax[1].set_xlabel("t (s)")
    ax[1].grid(alpha=0.3)
    fig.tight_layout()
    png = folder / PNG
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return [csv, png, tpath]
