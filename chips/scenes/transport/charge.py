"""Packing of the transport charge, shared by every fidelity (`chips.packing` steps 1-2):
the insertion of each chip's bounding sphere into the insertion column (`World.h_fill`) around
the auger at rest, and the settle loop: rain and settle under `settle_gravity`, a quasi-static
gravity ramp to the run's gravity (releases the extra elastic overlap through the contact
damping, so the charge starts near equilibrium), a rest at the run's gravity."""
from __future__ import annotations

import math

import numpy as np

from ... import auger as A
from ... import packing as PK
from ... import psd as P

#: solid fraction of the random sequential insertion (near its jamming limit, 0.3-0.38)
INSERT_SOLID_FRACTION = 0.36


def insert_chips(params, sec, world, z0, bound_unit: float, rng, what: str = "chip"):
    """Chip diameters d (the section's PSD) and centres of the chips whose bounding spheres
    (diameter 2 bound_unit d; 1/2 for a sphere) were inserted without overlap into the
    insertion column around the auger at rest at z_tool = z0. The count drawn fills the
    column's annulus at INSERT_SOLID_FRACTION."""
    vmean = P.chip_mean_volume(sec)
    n = max(1, int(math.ceil(PK.annulus_volume(world.geom.shaft_radius, world.r_hole,
                                               world.h_fill)
                             * INSERT_SOLID_FRACTION / (vmean * (2 * bound_unit) ** 3))))
    d = P.chip_diameters(sec, n, rng)
    g = A.pack_auger(world.geom)
    placed, x = PK.insert_spheres(2 * bound_unit * d, g, world.r_hole, world.h_fill, rng,
                                  ztool=z0, max_tries=sec.insert_tries)
    d, x = d[placed], x[placed]
    if d.size == 0:
        raise ValueError(f"transport packing: no {what} fits between the shaft and the borehole")
    return d, x


def ramp_gravity(sim, sec, dt, gravity) -> int:
    """Ramp -z gravity from `sec.settle_gravity` to `gravity` over `sec.settle_ramp` in 20
    linear steps; returns the steps run."""
    n_ramp = max(1, int(round(sec.settle_ramp / dt)))
    sub = max(1, n_ramp // 20)
    done = 0
    while done < n_ramp:
        k = min(sub, n_ramp - done)
        done += k
        sim.gravity[2] = -(sec.settle_gravity + (gravity - sec.settle_gravity) * done / n_ramp)
        sim.run(k)
    return n_ramp


def settle(sim, sec, dt, gravity, speeds, progress=None, label="packing") -> int:
    """Rain and settle, gravity ramp, rest (module docstring); `speeds(sim)` the velocities
    whose largest norm ends the settling (spheres, or clump centres of mass). Returns the steps."""
    chunk = max(1, int(round(2e-3 / dt)))
    n_max = int(math.ceil(sec.settle_time_max / dt))
    steps = 0
    while steps < n_max:
        k = min(chunk, n_max - steps)
        sim.run(k)
        steps += k
        v = float(np.sqrt((speeds(sim) ** 2).sum(axis=1).max()))
        if progress is not None:
            progress(min(1.0, steps / n_max), f"{label}: t = {sim.time:.3g} s, "
                     f"v_max = {v:.3g} m/s")
        if v < sec.settle_v_stop and steps * dt > 0.02:
            break
    n_ramp = ramp_gravity(sim, sec, dt, gravity)
    steps += n_ramp
    n_hold = max(1, int(round(sec.settle_ramp / dt)))
    sim.run(n_hold)
    steps += n_hold
    return steps


def settle_scale(mass_total: float, sec, world) -> float:
    """Watchdog energy scale of the packing: the charge falling through the column under
    settle_gravity."""
    return float(mass_total * sec.settle_gravity * world.h_fill)
