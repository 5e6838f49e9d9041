"""Checkpoints: the whole engine state (positions, velocities, angular velocities, forces,
contact and wall history, neighbour list and its reference positions, time, step) plus the
runner state (params, phase, time series, RNG state), written atomically as one .npz
(temp file + os.replace: an interrupted write never leaves a broken checkpoint)."""
from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np


def save(path, sim_state: dict, meta: dict) -> Path:
    path = Path(path)
    arrays = {f"sim__{k}": np.asarray(v) for k, v in sim_state.items()}
    for k, v in meta.pop("arrays", {}).items():
        arrays[f"run__{k}"] = np.asarray(v)
    arrays["meta_json"] = np.array(json.dumps(meta))
    tmp = path.with_name(path.name + ".tmp.npz")
    np.savez(tmp, **arrays)
    os.replace(tmp, path)
    return path


def load(path) -> tuple[dict, dict]:
    with np.load(Path(path), allow_pickle=False) as z:
        sim_state = {k[5:]: z[k] for k in z.files if k.startswith("sim__")}
        arrays = {k[5:]: z[k] for k in z.files if k.startswith("run__")}
        meta = json.loads(str(z["meta_json"]))
    for k in ("rolling",):
        sim_state[k] = str(sim_state[k])
    meta["arrays"] = arrays
    return sim_state, meta
