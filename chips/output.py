"""Output: VTU point-cloud frames with a ParaView .pvd index, time series as CSV/npz, and the
progress bar (tqdm, off when stderr is not a TTY)."""
from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np


def atomic_write_bytes(path: Path, data: bytes):
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(data)
    os.replace(tmp, path)


def write_frame_vtu(path, x, r, v, w, f, ids) -> Path:
    """One frame as a VTU point cloud (vertex cells) with radius, velocity, angular velocity,
    force and id as point data (ParaView: Glyph filter, sphere, scale by radius)."""
    import meshio
    path = Path(path)
    n = x.shape[0]
    mesh = meshio.Mesh(np.asarray(x, float), [("vertex", np.arange(n).reshape(-1, 1))],
                       point_data={"radius": np.asarray(r, float),
                                   "velocity": np.asarray(v, float),
                                   "angular_velocity": np.asarray(w, float),
                                   "force": np.asarray(f, float),
                                   "id": np.asarray(ids, np.int64)})
    tmp = path.with_name(path.stem + ".tmp" + path.suffix)
    meshio.write(tmp, mesh, file_format="vtu")
    os.replace(tmp, path)
    return path


def write_pvd(path, frames: list[tuple[float, str]]) -> Path:
    """ParaView collection file listing (time, relative file name) frames."""
    rows = "\n".join(f'    <DataSet timestep="{t:.9g}" group="" part="0" file="{name}"/>'
                     for t, name in frames)
    txt = ('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
           f"{rows}\n  </Collection>\n</VTKFile>\n")
    atomic_write_bytes(Path(path), txt.encode())
    return Path(path)


def write_series_csv(path, series: dict[str, np.ndarray]) -> Path:
    keys = list(series)
    data = (np.column_stack([np.asarray(series[k], float) for k in keys]) if keys
            else np.zeros((0, 0)))
    import io
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", header=",".join(keys), comments="", fmt="%.10g")
    atomic_write_bytes(Path(path), buf.getvalue().encode())
    return Path(path)


class FrameWriter:
    """Observer writing a VTU frame every `interval` steps and keeping the .pvd index current."""

    def __init__(self, folder, interval: int, prefix="frame"):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.interval = interval
        self.prefix = prefix
        self.frames: list[tuple[float, str]] = []

    def __call__(self, sim):
        name = f"{self.prefix}_{sim.step_count:09d}.vtu"
        write_frame_vtu(self.folder / name, sim.x, sim.r, sim.v, sim.w, sim.f, sim.ids)
        self.frames.append((sim.time, name))
        write_pvd(self.folder / f"{self.prefix}s.pvd", self.frames)


def tqdm_progress(total_label: str = "chips"):
    """A progress(fraction, message) callable backed by tqdm, or None when not on a TTY."""
    if not sys.stderr.isatty():
        return None
    from tqdm import tqdm
    bar = tqdm(total=1000, desc=total_label, unit="", bar_format="{l_bar}{bar}| {postfix} "
               "[{elapsed}<{remaining}]")

    def progress(frac, msg):
        bar.n = int(1000 * min(max(frac, 0.0), 1.0))
        bar.set_postfix_str(msg, refresh=False)
        bar.refresh()
        if frac >= 1.0:
            bar.close()
    return progress
