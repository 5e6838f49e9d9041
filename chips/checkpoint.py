"""Checkpoints: the whole engine state (positions, velocities, angular velocities, forces,
contact and wall history, neighbour list and its reference positions, time, step) plus the
runner state (params, phase, time series, RNG state; for the transport scene also the auger's
contact history and load accumulator, the parking sink, the bonds, the discharge ledger, the
samplers' series and the frame index - chips/scenes/transport/run.py), as one .npz.

Atomic: the file is written under a temporary name in the same folder, flushed and fsync'ed,
then renamed over the old checkpoint (`os.replace`, atomic on POSIX and Windows). A run killed
while writing leaves the previous checkpoint intact (and a stray `*.tmp.npz`, overwritten by the
next write). A truncated archive cannot be opened (the zip directory is written last): `load`
refuses it, and any file of another format, with a ValueError.

Resume (`restore_simulation`, the one resume of an engine for every scene): the engine is
rebuilt from its state, the rigid-body arrays of a clump engine (`CLUMP_STATE`) are put back,
and the stored neighbour list is checked once, independently of the engine's cell search
(`missing_touching_pairs`, a kd-tree; owner-aware, since a clump's list leaves out the pairs
inside a clump): a list that misses a touching pair is rebuilt (the continuation is then
correct but no longer bit-identical, said in the warnings). `Checkpointer` is the observer that
writes a run's checkpoint every `interval` steps."""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

FORMAT = "rpud-chips-checkpoint/2"
#: the checkpoint's file name in a run's output folder
CHECKPOINT_NAME = "chips_checkpoint.npz"
#: the rigid-body arrays of a ClumpSimulation beyond the engine's own state
CLUMP_STATE = ("com", "quat", "bmass", "binv", "binertia", "vel", "lw", "frozen", "owner_id",
               "offsets_id", "omega", "bforce", "btorque", "_own", "_off")


def save(path, sim_state: dict, meta: dict) -> Path:
    """Write `sim_state` (engine arrays and scalars) and `meta` (JSON-ready; its "arrays" dict
    of numpy arrays is stored beside) atomically to `path`."""
    path = Path(path)
    arrays = {f"sim__{k}": np.asarray(v) for k, v in sim_state.items()}
    meta = dict(meta)
    for k, v in meta.pop("arrays", {}).items():
        arrays[f"run__{k}"] = np.asarray(v)
    arrays["meta_json"] = np.array(json.dumps(meta))
    arrays["format"] = np.array(FORMAT)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npz")
    with open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)
    return path


def load(path) -> tuple[dict, dict]:
    """(engine state, meta with meta["arrays"]) of a checkpoint written by `save`."""
    path = Path(path)
    try:
        z = np.load(path, allow_pickle=False)
    except Exception as exc:  # noqa: BLE001 - any unreadable archive is refused the same way
        raise ValueError(f"checkpoint {path}: not a readable checkpoint ({exc}); allowed: a "
                         "chips_checkpoint.npz written by a chips run") from exc
    with z:
        if "format" not in z.files:
            fmt = None
        else:
            fmt = str(z["format"])
        if fmt is not None and fmt != FORMAT:
            raise ValueError(f"checkpoint {path}: format {fmt!r}; allowed: {FORMAT!r}")
        sim_state = {k[5:]: z[k] for k in z.files if k.startswith("sim__")}
        arrays = {k[5:]: z[k] for k in z.files if k.startswith("run__")}
        meta = json.loads(str(z["meta_json"]))
    for k in ("rolling",):
        sim_state[k] = str(sim_state[k])
    meta["arrays"] = arrays
    return sim_state, meta


def missing_touching_pairs(x, r, rowptr, nbr, half: bool, owner=None) -> int:
    """How many touching sphere pairs (|x_i - x_j| < r_i + r_j) are absent from the stored
    neighbour list (CSR rowptr/nbr; a half list keeps a pair in the row of its smaller index).
    Pairs of spheres with the same `owner` (one rigid clump) are not expected in the list.
    The independent check of a resumed run's list (a kd-tree, not the engine's cell search)."""
    from scipy.spatial import cKDTree
    x = np.asarray(x, float)
    r = np.asarray(r, float)
    n = x.shape[0]
    if n < 2:
        return 0
    pairs = cKDTree(x).query_pairs(2.0 * float(r.max()), output_type="ndarray")
    if pairs.size == 0:
        return 0
    i, j = pairs[:, 0], pairs[:, 1]
    touch = np.sum((x[i] - x[j]) ** 2, axis=1) < (r[i] + r[j]) ** 2
    if owner is not None:
        own = np.asarray(owner)
        touch &= own[i] != own[j]
    i, j = i[touch], j[touch]
    if i.size == 0:
        return 0
    rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(np.asarray(rowptr)))
    cols = np.asarray(nbr, dtype=np.int64)
    if half:
        lo, hi = np.minimum(i, j), np.maximum(i, j)
        have = np.minimum(rows, cols) * n + np.maximum(rows, cols)
        want = lo * n + hi
    else:
        have = rows * n + cols
        want = np.concatenate([i * n + j, j * n + i])
    return int(np.count_nonzero(~np.isin(want, have)))


class Checkpointer:
    """Observer: `write()` every `interval` steps (chips.checkpoint_interval)."""

    def __init__(self, write, interval: int):
        self.write = write
        self.interval = interval

    def __call__(self, sim):
        self.write()


def clump_arrays(sim) -> dict:
    """The rigid-body arrays of a ClumpSimulation for a checkpoint (`CLUMP_STATE`)."""
    return {"clump" + k: getattr(sim, k) for k in CLUMP_STATE}


_UNCHECKED: dict = {}


def _unchecked(cls):
    """`cls` whose `from_state` keeps the stored list as it is (the one check is ours)."""
    if cls not in _UNCHECKED:
        _UNCHECKED[cls] = type("Resumed" + cls.__name__, (cls,),
                               {"_verify_list": lambda self: None,
                                "__doc__": f"A {cls.__name__} resumed from a checkpoint "
                                           "(chips.checkpoint.restore_simulation)."})
    return _UNCHECKED[cls]


def restore_simulation(cls, sim_state: dict, materials, *, threads=None, tool=None, bonds=(),
                       sinks=(), arrays=None, warnings=None):
    """The engine of class `cls` (Simulation or ClumpSimulation) as `sim_state` (and, for a
    clump engine, the `clump_arrays` in `arrays`) stored it, with the engine hooks (`tool`,
    `bonds`, `sinks`: chips.engine), its
    neighbour list checked once (module docstring). A rebuilt list is reported in `warnings`."""
    sim = _unchecked(cls).from_state(sim_state, materials, threads=threads, tool=tool,
                                      bonds=bonds, sinks=sinks)
    owner = None
    if arrays is not None and "clumpcom" in arrays:
        for k in CLUMP_STATE:
            a = arrays["clump" + k]
            setattr(sim, k, np.ascontiguousarray(a, dtype=np.bool_ if k == "frozen"
                                                 else a.dtype))
        sim.nb = int(sim.com.shape[0])
        owner = sim.owner_id[sim.ids]
    miss = missing_touching_pairs(sim.x, sim.r, sim.rowptr, sim.nbr, sim._list_half, owner)
    if miss:
        sim.rebuild()
        if warnings is not None:
            warnings.append(f"resume: the stored neighbour list missed {miss} touching pairs; "
                            "rebuilt (the continuation is correct but not bit-identical)")
    return sim
