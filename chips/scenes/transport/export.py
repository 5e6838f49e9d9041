"""Output of the transport scene: VTU frames during the run (points = the chip spheres; point
data chip_id, axial_velocity, velocity, radius, id; a .pvd index ParaView reads), and the
export of a finished run: K_re(t) CSV + PNG, tool load CSV, trajectories PNG, the final chips
as VTU coloured by axial velocity, the auger surface VTU."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np

from ... import auger as A
from ...output import write_pvd, write_series_csv


class Frames:
    """Observer: every `interval` steps one VTU frame of the chips in the domain (points = the
    spheres; point data chip_id, axial_velocity, velocity, radius, id) and the .pvd index.
    `live(sim)` masks the spheres to write (current order), `chip_of` maps a sphere (input id)
    to its chip."""

    def __init__(self, folder, interval, live, chip_of, frames=()):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.interval = interval
        self.live = live
        self.chip_of = np.asarray(chip_of, dtype=np.int64)
        self.frames = [(float(t), str(n)) for t, n in frames]

    def __call__(self, sim):
        name = f"transport_{sim.step_count:09d}.vtu"
        live = self.live(sim)
        ids = sim.ids[live]
        write_chips_vtu(self.folder / name, sim.x[live], sim.r[live], sim.v[live], ids,
                        self.chip_of[ids])
        self.frames.append((sim.time, name))
        write_pvd(self.folder / "transport.pvd", self.frames)


def write_chips_vtu(path, x, r, v, ids, chip_id=None):
    """VTU point cloud of chip spheres with radius, velocity, the axial velocity v_z (colour),
    the sphere id and the id of the chip it belongs to (= the sphere id for plain spheres)."""
    import meshio
    n = x.shape[0]
    ids = np.asarray(ids, np.int64)
    mesh = meshio.Mesh(np.asarray(x, float).reshape(n, 3),
                       [("vertex", np.arange(n).reshape(-1, 1))],
                       point_data={"radius": np.asarray(r, float),
                                   "velocity": np.asarray(v, float).reshape(n, 3),
                                   "axial_velocity":
                                   np.asarray(v, float).reshape(n, 3)[:, 2].copy(),
                                   "id": ids,
                                   "chip_id": ids if chip_id is None
                                   else np.asarray(chip_id, np.int64)})
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    meshio.write(tmp, mesh, file_format="vtu")
    os.replace(tmp, path)
    return path


def restore_frames(run, meta, live):
    """The frame writer of a resumed run; frames written before the checkpoint into another
    folder are copied into this run's frames folder, so its .pvd index is complete."""
    if not run.output_dir or not meta["frame_interval"]:
        return None
    folder = Path(run.output_dir) / "frames"
    folder.mkdir(parents=True, exist_ok=True)
    old = Path(meta["frames_dir"]) if meta["frames_dir"] else None
    step = int(meta["step"])
    kept = []
    for t, name in meta["frames"]:
        if int(name.rsplit("_", 1)[1].split(".")[0]) > step:
            continue                    # written after the checkpoint: the resumed run rewrites it
        if old is not None and old.resolve() != folder.resolve() and (old / name).is_file():
            shutil.copy2(old / name, folder / name)
        kept.append((t, name))
    write_pvd(folder / "transport.pvd", kept)
    return Frames(folder, int(meta["frame_interval"]), live, run.chip_of, kept)



def export(folder, *, t, k_re, torque, axial_force, traj, tracked, x, v, r, parked, geom,
           r_hole, z_d, n_in=None, broken=None, chip_of=None) -> list:
    """K_re(t) CSV + PNG, tool load CSV, trajectories PNG (x, y, z vs t and 3-D), the final
    chips as VTU coloured by axial velocity, the auger surface VTU (world frame at t = 0)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    out = []
    cols = {"t_s": t, "K_re": k_re, "load_torque_nm": torque, "axial_force_n": axial_force}
    if n_in is not None and len(n_in) == len(t):
        cols["chips_in_domain"] = n_in
    if broken is not None and len(broken) == len(t):
        cols["broken_bonds"] = broken
    out.append(write_series_csv(folder / "chips_K_re.csv", cols))
    fig, ax = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True)
    ax[0].plot(t, k_re, "C0-")
    ax[0].set_ylabel("K_re (mass fraction above z_d)")
    ax[0].set_title(f"chip removal, z_d = {z_d * 1e3:g} mm")
    ax[0].set_ylim(-0.02, 1.02)
    ax[0].grid(alpha=0.3)
    ax[1].plot(t[1:], np.asarray(torque)[1:] * 1e6, "C1-", lw=0.8)
    ax[1].set_ylabel("load torque (uN m)")
    ax[1].set_xlabel("t (s)")
    ax[1].grid(alpha=0.3)
    fig.tight_layout()
    p = folder / "chips_K_re.png"
    fig.savefig(p, dpi=110)
    plt.close(fig)
    out.append(p)
    traj = np.asarray(traj)
    if traj.size:
        fig = plt.figure(figsize=(10, 4.8))
        axs = [fig.add_subplot(1, 2, 1)]
        a3 = fig.add_subplot(1, 2, 2, projection="3d")
        for j in range(traj.shape[1]):
            c = f"C{j % 10}"
            axs[0].plot(t, traj[:, j, 2] * 1e3, c + "-", lw=1.0, label=f"chip {tracked[j]}")
            axs[0].plot(t, traj[:, j, 0] * 1e3, c + ":", lw=0.6)
            axs[0].plot(t, traj[:, j, 1] * 1e3, c + "--", lw=0.6)
            a3.plot(traj[:, j, 0] * 1e3, traj[:, j, 1] * 1e3, traj[:, j, 2] * 1e3, c, lw=0.8)
        axs[0].set_xlabel("t (s)")
        axs[0].set_ylabel("z (solid), x (dotted), y (dashed)  (mm)")
        axs[0].grid(alpha=0.3)
        axs[0].legend(fontsize=7, loc="upper left")
        a3.set_xlabel("x (mm)")
        a3.set_ylabel("y (mm)")
        a3.set_zlabel("z (mm)")
        fig.tight_layout()
        p = folder / "chips_trajectories.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        out.append(p)
    live = ~np.asarray(parked, bool)
    ids = np.flatnonzero(live)
    out.append(write_chips_vtu(folder / "chips_final.vtu", np.asarray(x)[live],
                               np.asarray(r)[live], np.asarray(v)[live], ids,
                               None if chip_of is None else np.asarray(chip_of)[live]))
    p = folder / "auger_surface.vtu"
    A.write_auger_vtu(geom, p)
    out.append(p)
    return out
