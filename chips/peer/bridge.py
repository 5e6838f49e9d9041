"""The peer export's only contact with the rest of chips (every chips import is inside these
functions, so a move of the chips modules touches this file alone):

- `scene_from_params(params, motion=None)`: a `PeerScene` from a `chips.Params`, built by the
  transport scene's own code (chips.scenes.transport: `build_world` for the geometry, the
  materials and the pair table, the flute bottom z_b and the exit height; chips.motion's
  `WorldMotion` for the rotation sense and the sampled history as the run repeats it; `Spheres.pack_bed` for the packed charge; `time_step`
  for dt) - the same numbers
  `chips.solve` would start from;
- `auger_mesh(geom, n_theta, n_r, shaft_above)`: the auger's surface triangles
  (`chips.auger.auger_surface_mesh`) with their surface ids;
- `patch_distance(points, feature, geom)`: the distance of points from one patch of the
  analytic auger (`chips.kernels.auger.closest_on_feature`);
- `analytic_overlaps(x, r, geom)`: the spheres' overlaps with the analytic auger
  (`chips.kernels.auger.auger_distance`);
- `surface_features`, `tip_surface_id`, `shaft_surface_id`: chips.kernels.auger's patch
  numbering.
"""
from __future__ import annotations

import numpy as np

from .scene import PeerMaterial, PeerPair, PeerScene


def scene_from_params(params, motion=None) -> PeerScene:
    """The transport scene of `params` (chips.Params) as a PeerScene. `motion`: the coupled
    tool motion (chips.ToolMotion) the pipeline would pass; None = the prescribed chips.tool
    values, as a stand-alone `rpud chips` run uses. Packs the charge (chips.packing, seeded by
    chips.seed) exactly as the transport run does."""
    import math

    from chips.motion import WorldMotion
    from chips.scenes import transport as T
    from chips.transport_stage import tool_motion

    sec = params.transport
    if sec.fidelity != "spheres":
        raise ValueError(f"chips.transport.fidelity = {sec.fidelity!r}: LIGGGHTS-PUBLIC has no "
                         "model of rigid clumps or bonded chips; allowed: 'spheres'")
    import dataclasses

    m, source = tool_motion(params, motion)
    world = T.build_world(params, sec, params.auger, m)
    wm = WorldMotion(m, world.geom.lifting_sense, sec.t_end)
    z0 = float(wm.z(0.0))
    # the auger at its t = 0 pose: rpud's wall sits at z_bottom + z_tool(t) (0 for the sinusoid)
    geom0 = dataclasses.replace(world.geom, z_bottom=world.geom.z_bottom + z0)
    bed = T.Spheres(params, sec, world).pack_bed(z0, params.gravity)
    chip, steel, rock = (world.materials[k] for k in (T.MAT_CHIP, T.MAT_STEEL, T.MAT_ROCK))
    rho = np.full(bed.r.size, chip.density)
    mass = rho * 4.0 / 3.0 * math.pi * bed.r ** 3
    dt, _, warnings = T.time_step(params, world, bed.r, mass)
    n = bed.r.size
    ntr = min(sec.n_tracked, n)
    tracked = (np.unique(np.linspace(0, n - 1, ntr).round().astype(np.int64)) if ntr
               else np.zeros(0, np.int64))

    def mat(mt):
        return PeerMaterial(mt.shear_modulus, mt.poisson_ratio, mt.density)

    def pair(it):
        return PeerPair(it.restitution, it.friction, it.rolling_friction)

    notes = [f"tool motion: {source} (chips.tool.source = {params.tool.source!r}; speed "
             f"{m.speed_rpm:g} r/min in the drilling sense, lifting sense "
             f"{world.geom.lifting_sense:+d} about +z)"]
    if params.tool.source != "prescribed" and motion is None:
        notes.append(f"chips.tool.source = {params.tool.source!r} but no upstream motion was "
                     "given: the "
                     "prescribed chips.tool values are exported (as a stand-alone `rpud chips` "
                     "run uses them)")
    if params.crushing.rule != "off":
        notes.append(f"chips.crushing.rule = {params.crushing.rule!r}: LIGGGHTS-PUBLIC has no "
                     "crushing, so the deck's chips never break; compare it with an rpud run "
                     "at chips.crushing.rule = \"off\" (benchmarks/chips_peer.py does)")
    notes += list(warnings)
    return PeerScene(
        x=bed.x, radius=bed.r, density=rho, chip=mat(chip), steel=mat(steel), rock=mat(rock),
        chip_chip=pair(params.chip_chip), chip_steel=pair(params.chip_steel),
        chip_rock=pair(params.chip_rock), gravity=float(params.gravity), dt=float(dt),
        skin=float(params.skin), r_hole=float(world.r_hole), auger=geom0,
        omega_rad_s=float(wm.omega_rad_s), amplitude_m=float(m.amplitude_m),
        frequency_hz=float(m.frequency_hz), t_end=float(sec.t_end),
        sample_dt=float(sec.sample_dt), z_exit=float(world.z_exit),
        z_d=float(sec.z_d if sec.z_d > 0 else sec.h_bed), z_top=float(world.z_top),
        tracked=tracked, rolling=params.contact.rolling, normal=params.contact.normal,
        tangential=params.contact.tangential, seed=int(params.seed), notes=tuple(notes),
        axial_t=wm.t_s, axial_z=wm.z_m, axial_period=wm.period)


def auger_mesh(geom, n_theta: int, n_r: int, shaft_above: float):
    """(points (N, 3), triangles (M, 3), surface ids (M,)) of the auger surface in the tool
    frame (chips.auger.auger_surface_mesh; ids chips.auger.SURF_*)."""
    from chips.auger import auger_surface_mesh
    return auger_surface_mesh(geom, n_theta=n_theta, n_r=n_r, shaft_above=shaft_above,
                              return_ids=True)


#: surface ids of the mesh (chips.auger.SURF_*) -> the analytic patch (chips.auger.FEATURE_*)
def surface_features() -> dict:
    from chips.kernels import auger as A
    return {A.SURF_SHAFT: A.FEATURE_SHAFT, A.SURF_UPPER: A.FEATURE_UPPER,
            A.SURF_LOWER: A.FEATURE_LOWER, A.SURF_RIM: A.FEATURE_RIM, A.SURF_CAP: A.FEATURE_CAPS,
            A.SURF_TIP: A.FEATURE_TIP}


def tip_surface_id() -> int:
    from chips.kernels.auger import SURF_TIP
    return SURF_TIP


def shaft_surface_id() -> int:
    from chips.kernels.auger import SURF_SHAFT
    return SURF_SHAFT


def patch_distance(points, feature: int, geom) -> np.ndarray:
    """Unsigned distance (m) of each tool-frame point (k, 3) from the analytic patch `feature`
    of the auger (chips.auger.closest_on_feature: the patch with its edges)."""
    from chips.auger import pack_auger
    from chips.kernels.auger import closest_on_feature
    g = pack_auger(geom)
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return np.array([closest_on_feature(float(a), float(b), float(c), g, int(feature))[0]
                     for a, b, c in p])


def analytic_overlaps(x, r, geom) -> np.ndarray:
    """Overlap r - distance of each sphere with the analytic auger in its t = 0 pose
    (chips.auger.auger_distance; <= 0: no contact)."""
    from chips.auger import pack_auger
    from chips.kernels.auger import auger_distance
    g = pack_auger(geom)
    return np.array([float(ri) - auger_distance(float(a), float(b), float(c), g)[0]
                     for (a, b, c), ri in zip(np.asarray(x, float), np.asarray(r, float))])
