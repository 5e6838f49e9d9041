"""Scene `box_settle` - the LIGGGHTS speed peer (../shared/bench/liggghts/in.box_settle).

N = nx ny nz spheres of radius R start at rest on a simple-cubic lattice of spacing a (sites at
(i + 1/2) a) with a uniform random jitter in [-j, j] per axis, in the closed box
[0, nx a] x [0, ny a] x [0, (nz + 2) a] of six frictional planes (same material and contact model
as the particles), gravity -g e_z, dt = dt_fraction * T_R, skin 0.1 mm. Phase 1 (n_settle steps):
fall, impact, compaction; phase 2 (n_dense steps): the dense bed - the speed figure.
The jitter comes from numpy's PCG64 with the config seed (LIGGGHTS' own generator differs, so
beds agree statistically, not particle by particle).
"""
from __future__ import annotations

import numpy as np

from ..kernels.walls import PL_COLS


def lattice(p, seed: int) -> np.ndarray:
    """Jittered simple-cubic lattice positions (N, 3), z-fastest last (x fastest)."""
    a = p.spacing
    k, j, i = np.meshgrid(np.arange(p.nz), np.arange(p.ny), np.arange(p.nx), indexing="ij")
    x = np.stack([(i.ravel() + 0.5) * a, (j.ravel() + 0.5) * a, (k.ravel() + 0.5) * a], axis=1)
    rng = np.random.Generator(np.random.PCG64(seed))
    x += rng.uniform(-p.jitter, p.jitter, size=x.shape)
    return x, rng


def box(p) -> tuple[np.ndarray, np.ndarray]:
    """Box extent (3,) and its six planes (normals inward), wall material index 0."""
    L = np.array([p.nx * p.spacing, p.ny * p.spacing, (p.nz + 2) * p.spacing])
    rows = []
    for ax in range(3):
        for side, pos in ((1.0, 0.0), (-1.0, L[ax])):
            row = np.zeros(PL_COLS)
            row[ax] = pos
            row[3 + ax] = side
            row[9] = 0.0
            rows.append(row)
    return L, np.array(rows)
