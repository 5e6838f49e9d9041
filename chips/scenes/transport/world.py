"""The world of the transport scene: materials and pair table, the auger placed over the hole
bottom, the borehole wall and bottom, the exit height; the time step and the watchdog's energy
scale (the scene docstring, `chips.scenes.transport`)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ... import auger as A
from ...kernels.walls import CY_COLS, PL_COLS
from ...materials import pair_table
from ...mesh_wall import peer_auger_mesh, shaft_above, stl_auger_mesh
from ...motion import tool_speed, z_tool_min
from ...params import Auger, Transport
from ...timestep import check_dt, rayleigh_time, time_step_limits

#: pair table indices: chip, auger steel, borehole rock (the chip material, its own pair)
MAT_CHIP, MAT_STEEL, MAT_ROCK = 0, 1, 2


@dataclass
class World:
    geom: A.AugerGeometry
    materials: list
    ptab: np.ndarray
    planes: np.ndarray
    cylinders: np.ndarray
    r_hole: float
    z_exit: float
    z_top: float
    h_fill: float = 0.0   #: height of the packing's insertion column, fill_factor h_bed
    mesh: object = None   #: chips.mesh_wall.AugerMesh when transport.auger_surface = "mesh"
    roll_wall_spin: bool = True   #: transport.wall_rolling == "relative" (chips.tool.AugerWall)
    mesh_reset_deg: float = 0.0   #: transport.mesh_history_reset_deg (chips.mesh_wall)

    def packing_cylinders(self) -> np.ndarray:
        """The borehole wall of the packing: the run's, extended up to the insertion column's
        top where the column reaches above the run's wall (a rotary-only tool, amplitude 0,
        sits low: its flute top can be below fill_factor h_bed). The chips inserted above the
        flight rain down along the shaft into the flute and settle; the trim to h_bed keeps
        none of them above the flute. A packing detail never refuses a physical scene."""
        cyl = self.cylinders
        top = self.h_fill + (cyl[0, 5] - self.z_exit)
        if top <= cyl[0, 5]:
            return cyl
        cyl = cyl.copy()
        cyl[0, 5] = top
        return cyl


def build_world(params, sec: Transport, auger: Auger, motion) -> World:
    chip = params.chip
    mats = [chip, params.steel, chip]
    ptab = pair_table(mats, {(0, 0): params.chip_chip, (0, 1): params.chip_steel,
                             (0, 2): params.chip_rock})
    zb = (sec.clearance if sec.clearance > 0 else sec.d_max) - z_tool_min(motion, sec.t_end)
    geom = A.AugerGeometry.of(auger, zb)
    r_hole = 0.5 * sec.borehole_diameter
    if not r_hole > geom.outer_radius:
        raise ValueError(f"borehole_diameter = {sec.borehole_diameter} m: allowed: > auger "
                         f"outer_diameter = {geom.outer_diameter} m")
    if sec.d_max > 2 * geom.max_sphere_radius:
        raise ValueError(f"d_max = {sec.d_max} m: larger than the auger resolves with one "
                         f"flight contact; allowed: <= {2 * geom.max_sphere_radius:.4g} m")
    if sec.d_max >= 2 * (r_hole - geom.shaft_radius):
        raise ValueError(f"d_max = {sec.d_max} m: does not fit between shaft and borehole; "
                         f"allowed: < {2 * (r_hole - geom.shaft_radius):.4g} m")
    z_exit = sec.exit_height if sec.exit_height > 0 else zb + geom.flute_length
    if not z_exit > sec.h_bed:
        raise ValueError(f"h_bed = {sec.h_bed} m: the bed reaches the exit height {z_exit:.4g} "
                         f"m (the top of the flight, or transport.exit_height); allowed: < "
                         f"{z_exit:.4g} m")
    z_top = z_exit + 2 * sec.d_max
    planes = np.zeros((1, PL_COLS))
    planes[0, 5] = 1.0
    planes[0, 9] = MAT_ROCK
    cyl = np.zeros((1, CY_COLS))
    cyl[0] = [0.0, 0.0, r_hole, 1.0, -sec.d_max, z_top, 0.0, MAT_ROCK]
    return World(geom, mats, ptab, planes, cyl, r_hole, z_exit, z_top,
                 sec.fill_factor * sec.h_bed, auger_mesh(sec, geom, z_top, motion),
                 sec.wall_rolling == "relative", sec.mesh_history_reset_deg)


def auger_mesh(sec: Transport, geom, z_top: float, motion):
    """The mesh auger of `transport.auger_surface = "mesh"` (None: the analytic one): the STL
    `mesh_file`, or the peer export's mesh within mesh_fraction of d_min/2
    (chips.mesh_wall)."""
    if sec.auger_surface != "mesh":
        return None
    if sec.mesh_file:
        from pathlib import Path
        if not Path(sec.mesh_file).is_file():
            raise ValueError(f"chips.transport.mesh_file = {sec.mesh_file!r}: no such file; "
                             "allowed: an ASCII STL of the auger (rpud export liggghts writes "
                             "one) or \"\"")
        return stl_auger_mesh(sec.mesh_file, geom)
    above = shaft_above(geom, z_top, sec.d_max, z_tool_min(motion, sec.t_end))
    return peer_auger_mesh(geom, 0.5 * sec.d_min, above, sec.mesh_fraction)


def time_step(params, world: World, r, mass):
    """dt = dt_fraction x Rayleigh time of the smallest chip, checked against the Rayleigh and
    Hertz limits of every pair that can meet (chips.timestep); `mass` the contact mass of each
    sphere (a clump sphere: its share of the body's mass)."""
    lim = time_step_limits(r, mass, np.zeros(r.size, int), world.materials, world.ptab,
                           [MAT_STEEL, MAT_ROCK], params.impact_velocity,
                           params.hertz_steps_per_contact)
    c = world.materials[MAT_CHIP]
    dt = params.dt_fraction * rayleigh_time(float(r.min()), c.density, c.shear_modulus,
                                            c.poisson_ratio)
    warnings = check_dt(dt, lim, params.unsafe_dt)
    return dt, lim, warnings


def scene_speed(world, wmotion, motion, gravity) -> float:
    """The scene's own speed: the largest of the flight rim speed |Omega| R_o, the peak tool
    speed and the free-fall speed sqrt(2 g z_top) over the domain."""
    return max(abs(wmotion.omega_rad_s) * world.geom.outer_radius, tool_speed(motion),
               math.sqrt(2.0 * gravity * world.z_top))


def watchdog_energy_scale(params, world, wmotion, motion, gravity, mass_total,
                          mass_chip_max) -> float:
    """Energy scale E_s of the transport watchdog (chips.engine.Watchdog stops a run when its
    kinetic energy grows past watchdog_factor x (previous value + E_s) within one check):

        E_s = M (max(g, 1e-3) z_top + (Omega R_o)^2 + v_tool^2) + 1/2 m_max v_imp^2

    M the charge mass, m_max the largest chip, v_imp = chips.impact_velocity (the impact speed
    the time step's Hertz limit is sized for). The first term is the energy of the scene's own
    motions; the second admits one chip at the design impact speed, as when the tool releases
    chips it had wedged against the borehole wall (docs/chips_checkpoint.md, "Watchdog case":
    without it a run at g = 0 and f = 0 was stopped by a physical event). A chip faster than
    sqrt(factor) v_imp within one check is beyond what the time step resolves: stopped."""
    return float(mass_total * (max(gravity, 1e-3) * world.z_top
                               + (abs(wmotion.omega_rad_s) * world.geom.outer_radius) ** 2
                               + tool_speed(motion) ** 2)
                 + 0.5 * mass_chip_max * params.impact_velocity ** 2)
