"""Packing of the initial chip charge in the lower flute of the auger (transport scene).

Two steps, both reproducible from the packing seed alone (`chips.seed`; the generator is
numpy's PCG64 seeded with it and used for nothing else, so a study can repeat a case with a
different packing and nothing else changed):

1. Sequential random insertion (random sequential adsorption, RSA; Widom 1966, J. Chem. Phys.
   44:3888): chip diameters are drawn from the PSD (`chips.psd.sample_diameters`, by number),
   sorted large to small, and each chip is tried at uniformly random positions of the annulus
   R_s + r <= rho <= R_h - r, r <= z <= h_fill - r between the shaft and the borehole wall,
   rejected if it overlaps the auger at rest (`chips.kernels.auger.auger_distance` >= r), the hole
   bottom or a chip already placed. A chip that finds no room in `max_tries` tries is dropped
   (RSA jams near a solid fraction of 0.3-0.38). The insertion column h_fill is taller than the
   bed (default 2 h_bed) so that the settled bed overfills h_bed.
2. Rain and settle: the inserted chips fall under `settle_gravity` onto the hole bottom and the
   flight with the tool at rest (the engine, same contact law and walls as the run), until the
   fastest chip is slower than `v_stop` (or `settle_time_max` passed). Then every chip whose
   top z + r is above h_bed is removed: the charge is the settled bed up to exactly h_bed
   (max top <= h_bed; chips touch one another with the small gravity overlaps of a settled
   bed, checked against the overlap tolerance).

The result is a `Bed` (positions, radii) in the world frame (hole bottom z = 0, axis x = y = 0).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .kernels import auger as KA
from . import psd as P


@dataclass(frozen=True)
class Bed:
    """A packed charge: centres x (N, 3) and radii r (N,) in the world frame."""

    x: np.ndarray
    r: np.ndarray
    n_inserted: int          # chips placed by the insertion (before the trim)
    settle_time_s: float     # simulated settling time
    settle_steps: int
    z_bottom: float = 0.0    # flute bottom (tool frame) of the auger the bed was packed around
    seed: int = -1

    @property
    def top(self) -> float:
        return float(np.max(self.x[:, 2] + self.r)) if self.r.size else 0.0


def rng_for(seed: int) -> np.random.Generator:
    """The packing generator (PCG64 seeded with the packing seed, used for nothing else)."""
    if not (isinstance(seed, (int, np.integer)) and 0 <= seed < 2 ** 63):
        raise ValueError(f"seed = {seed!r}: allowed: integer in [0, 2^63)")
    return np.random.Generator(np.random.PCG64(int(seed)))


def annulus_volume(r_in: float, r_out: float, h: float) -> float:
    return math.pi * (r_out ** 2 - r_in ** 2) * h


def insert_spheres(diameters, g, r_hole: float, h_fill: float, rng: np.random.Generator, *,
                   ztool: float = 0.0, phi: float = 0.0, max_tries: int = 400,
                   gap: float = 1e-3, sector: float | None = None) -> np.ndarray:
    """Sequential random insertion (module docstring, step 1). `g`: packed auger
    (`auger.pack_auger`) at rest at (phi, ztool), or None (no auger: a plain cylinder of radius
    r_hole). Returns a boolean mask of the placed chips
    and their positions (N, 3) (NaN where not placed). `gap`: extra clearance as a fraction of
    the radius (the insertion never creates an overlap). `sector` (rad, in (0, pi], no auger
    only): the chips are placed in the wedge 0 <= theta <= sector between the two planes
    through the axis at theta = 0 and theta = sector, clear of both (a symmetry domain: the
    repose scene's half and quarter heaps)."""
    d = np.asarray(diameters, dtype=float)
    n = d.size
    rs = 0.0 if g is None else g[KA.G_RS]
    if not (r_hole > rs):
        raise ValueError(f"borehole radius = {r_hole} m: allowed: > shaft radius {rs} m")
    if not (h_fill > 0):
        raise ValueError(f"h_fill = {h_fill} m: allowed: > 0")
    if max_tries < 1:
        raise ValueError(f"max_tries = {max_tries}: allowed: >= 1")
    if sector is not None and not (g is None and 0.0 < sector <= math.pi):
        raise ValueError(f"sector = {sector} rad: allowed: in (0, pi], and only without an "
                         "auger")
    x = np.full((n, 3), np.nan)
    placed = np.zeros(n, dtype=bool)
    order = np.argsort(-d, kind="stable")
    pos = np.empty((n, 3))
    rad = np.empty(n)
    m = 0
    batch = 16
    for k in order:
        ri = 0.5 * d[k]
        rmin, rmax = rs + ri * (1 + gap), r_hole - ri * (1 + gap)
        if rmax <= rmin or h_fill < 2 * ri * (1 + gap):
            continue
        # tries in batches drawn at once; the first acceptable candidate is taken
        u = rng.random((max_tries, 3))
        rho = np.sqrt(rmin ** 2 + u[:, 0] * (rmax ** 2 - rmin ** 2))
        th = (2 * math.pi if sector is None else sector) * u[:, 1]
        z = ri * (1 + gap) + u[:, 2] * (h_fill - 2 * ri * (1 + gap))
        cand = np.stack([rho * np.cos(th), rho * np.sin(th), z], axis=1)
        if sector is not None:
            # clear of both planes: distances rho sin(theta) and rho sin(sector - theta)
            clear = (rho * np.sin(th) >= ri * (1 + gap)) & \
                (rho * np.sin(sector - th) >= ri * (1 + gap))
            cand = cand[clear]
        done = False
        for b0 in range(0, max_tries, batch):
            cb = cand[b0:b0 + batch]
            if not cb.shape[0]:
                break
            if m:
                near = np.abs(pos[:m, 2] - 0.5 * (cb[:, 2].min() + cb[:, 2].max())) <= \
                    0.5 * np.ptp(cb[:, 2]) + (ri + rad[:m].max()) * (1 + gap)
                pn, rn = pos[:m][near], rad[:m][near]
                d2 = ((cb[:, None, :] - pn[None, :, :]) ** 2).sum(axis=2)
                ok = np.all(d2 >= ((rn[None, :] + ri) * (1 + gap)) ** 2, axis=1)
            else:
                ok = np.ones(cb.shape[0], dtype=bool)
            for j in np.flatnonzero(ok):
                if g is not None:
                    xt, yt, zt = KA.world_to_tool(cb[j, 0], cb[j, 1], cb[j, 2], phi, ztool)
                    if KA.auger_distance(xt, yt, zt, g)[0] < ri * (1 + gap):
                        continue
                x[k] = cb[j]
                placed[k] = True
                pos[m] = cb[j]
                rad[m] = ri
                m += 1
                done = True
                break
            if done:
                break
    return placed, x


def charge_count(psd, r_in: float, r_hole: float, h_fill: float,
                 solid_fraction: float = 0.36) -> int:
    """Number of chips to draw for the insertion: the annulus volume of the insertion column
    times `solid_fraction` (near the RSA jamming limit) over the PSD's number-mean volume."""
    return max(1, int(math.ceil(annulus_volume(r_in, r_hole, h_fill) * solid_fraction
                                / P.mean_volume(psd))))


def trim_to_height(x, r, h_bed: float) -> np.ndarray:
    """Mask of the chips whose top z + r is at or below h_bed."""
    return (np.asarray(x)[:, 2] + np.asarray(r)) <= h_bed
