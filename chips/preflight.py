"""`chips.preflight(params)`: the cross-field checks of a chips config that need no run.

DESIGN.md s10: geometry that does not fit and unstable time steps are refused before work
starts. Each check reads `chips.Params` alone (no upstream result, no packing, no kernel) and
raises ``ValueError("<key> = <value> <unit>: <why>; allowed: <range>")``, keys relative to the
`chips` section (the rpud floor prefixes it). Only the selected scene is checked.

Scene `transport` (the auger in its borehole; geometry `chips.auger.AugerGeometry`):

- borehole: D_h > D (the flight's outer diameter) - the flight must turn inside the hole.
- largest chip d_max: a sphere stands between shaft and borehole wall only if
  d_max < R_h - R_s (the radial gap of the flute; a larger one finds no place in the insertion
  annulus R_s + r <= rho <= R_h - r of `chips.packing` and is dropped without a word: today a
  1.5 mm d_max on the reference auger packs chips of at most 1.04 mm), and the flight contact
  resolves it only if d_max <= 2 r_max, r_max = min((R_s^2 + b^2) / b, (p - t) / 2)
  (`AugerGeometry.max_sphere_radius`: the helicoid's least radius of curvature and half the
  axial gap between turns, pitch p minus flight thickness t). Clumps and bonded chips are
  built of spheres smaller than their equivalent diameter d_max: for them only 2 r_max and
  d_max < 2 (R_h - R_s) apply (the limits `chips.scenes.transport.build_world` refuses).
- bed: the charge must stand in the flute, h_bed < z_exit, the exit height above which a chip
  counts as discharged: `exit_height`, or (0) the top of the flight at rest z_b + L_f with the
  flute bottom z_b = clearance (0: d_max) + A (the tool's lowest point is -A). With
  `tool.source = "coupled"` A comes from the impact stage after this check; it only lifts the
  flute, and is taken as 0 here (the run checks the coupled motion again).

Crushing (scene transport, `chips.crushing.rule` not "off"): the real chip's Young's modulus
`crushing.youngs_modulus` >= the simulated `chip.youngs_modulus` (chips/crushing.py).

Time step (scenes transport with spheres or bonded chips, box_settle, repose with spheres):
dt = dt_fraction T_R(r_min) must not exceed min(T_R, t_c / n) (`chips.timestep`). For spheres
of one density T_R and t_c are both proportional to the radius (T_R ~ r sqrt(rho / G),
t_c ~ (m*^2 / (R* E*^2 v))^(1/5) ~ r), so the allowed dt_fraction is a number of the materials
alone: limit_dt / T_R. Clump runs lower their step to the limit by themselves (the share mass
of a clump sphere), so nothing is refused for them; `unsafe_dt = true` lifts the check.
"""
from __future__ import annotations

import math

import numpy as np

from rpud.fields import allowed_range

from .auger import AugerGeometry
from .materials import pair_table
from .timestep import rayleigh_time, time_step_limits


def preflight(params) -> None:
    """Raise ValueError naming key, value and allowed range for the first check that fails."""
    if params.scene == "transport":
        _transport_geometry(params)
        _crushing(params)
    _time_step(params)


def _crushing(params) -> None:
    """The crushing rule judges pinches by the real chip's crushing overlap (chips/crushing.py):
    the real chip must be at least as stiff as the simulated one, or the rule would let a pinched
    chip carry more than its crushing force."""
    c = params.crushing
    if c.rule != "off" and c.youngs_modulus < params.chip.youngs_modulus:
        raise ValueError(f"crushing.youngs_modulus = {c.youngs_modulus:g} Pa: the real chip is "
                         f"softer than the simulated one; "
                         + _allowed("Pa", ge=params.chip.youngs_modulus)
                         + " (chip.youngs_modulus)")


def _allowed(unit: str = "", **bound: float) -> str:
    """'allowed: < 0.00115 m' in the wording of rpud.fields, each limit to 4 significant digits
    rounded toward the allowed side (down for lt/le, up for gt/ge): what it quotes passes."""
    return ("allowed: " + allowed_range({k: _quote(v, k in ("lt", "le")) for k, v in bound.items()})
            + f" {unit}").rstrip()


def _quote(v: float, down: bool) -> float:
    q = 10.0 ** (math.floor(math.log10(abs(v))) - 3)
    k = (math.floor if down else math.ceil)(v / q * (1.0 + (1e-12 if down else -1e-12)))
    return float(f"{k * q:.4g}")


def _geometry(auger, z_bottom: float) -> AugerGeometry:
    return AugerGeometry(shaft_diameter=auger.shaft_diameter, outer_diameter=auger.outer_diameter,
                         flight_thickness=auger.flight_thickness,
                         lift_angle_deg=auger.lift_angle_deg, flute_length=auger.flute_length,
                         z_bottom=z_bottom, handedness=int(auger.handedness),
                         tip_length=auger.tip_length)


def _transport_geometry(params) -> None:
    sec, tool = params.transport, params.tool
    amplitude = abs(tool.amplitude) if tool.source == "prescribed" else 0.0
    z_b = (sec.clearance if sec.clearance > 0 else sec.d_max) + amplitude
    geom = _geometry(params.auger, z_b)
    r_hole = 0.5 * sec.borehole_diameter
    if not sec.borehole_diameter > geom.outer_diameter:
        raise ValueError(f"transport.borehole_diameter = {sec.borehole_diameter} m: smaller than "
                         f"the auger; allowed: > auger.outer_diameter = {geom.outer_diameter} m")
    flight = 2.0 * geom.max_sphere_radius
    gap = r_hole - geom.shaft_radius
    if sec.fidelity == "spheres" and not sec.d_max < gap:
        raise ValueError(f"transport.d_max = {sec.d_max} m: no such chip fits between the shaft "
                         f"and the borehole wall (radial gap borehole_diameter/2 - "
                         f"shaft_diameter/2 = {gap:.4g} m); {_allowed('m', lt=gap)}")
    if sec.d_max > flight or not sec.d_max < 2.0 * gap:
        lim = min(flight, 2.0 * gap)
        raise ValueError(f"transport.d_max = {sec.d_max} m: larger than the flute resolves (one "
                         f"flight contact per sphere: 2 min((R_s^2 + b^2)/b, (pitch - "
                         f"flight_thickness)/2) = {flight:.4g} m; twice the radial gap "
                         f"{2.0 * gap:.4g} m); {_allowed('m', lt=lim)}")
    z_exit = sec.exit_height if sec.exit_height > 0 else z_b + geom.flute_length
    if not sec.h_bed < z_exit:
        if sec.exit_height > 0:
            where = f"transport.exit_height = {z_exit} m"
        else:
            coupled = " (coupled: taken as 0 before the impact stage)" if \
                tool.source != "prescribed" else ""
            where = (f"clearance {z_b - amplitude:.4g} m + tool amplitude {amplitude:.4g} m"
                     f"{coupled} + auger.flute_length {geom.flute_length:.4g} m")
        raise ValueError(f"transport.h_bed = {sec.h_bed} m: the bed stands above the flute, "
                         f"whose top (where chips count as discharged) is at {where}; "
                         + _allowed("m", lt=z_exit))


def _dt_scene(params):
    """(key, dt_fraction, smallest radius, materials, pairs) of the selected scene's step check,
    materials[0] the particles and the rest walls; None when the scene checks nothing."""
    sc = params.scene
    if sc == "box_settle":
        b = params.box_settle
        return "dt_fraction", params.dt_fraction, b.radius, [b.material], {(0, 0): b.interaction}
    if sc == "transport" and params.transport.fidelity != "clumps":
        sec = params.transport
        key, frac = "dt_fraction", params.dt_fraction
        mats = [params.chip, params.steel, params.chip]
        pairs = {(0, 0): params.chip_chip, (0, 1): params.chip_steel, (0, 2): params.chip_rock}
    elif sc == "repose" and params.repose.shape == "spheres":
        sec = params.repose
        key, frac = "repose.dt_fraction", sec.dt_fraction
        # only E* of each pair enters the limit: the plate is chip material, the tube steel
        mats = [params.chip, params.chip, params.steel]
        pairs = {(0, 0): params.chip_chip, (0, 1): params.chip_rock, (0, 2): params.chip_steel}
    else:
        return None
    r_min = 0.5 * (sec.d_max if sec.psd == "mono" else sec.d_min)
    return key, frac, r_min, mats, pairs


def _time_step(params) -> None:
    scene = None if params.unsafe_dt else _dt_scene(params)
    if scene is None:
        return
    key, frac, r, mats, pairs = scene
    c = mats[0]
    mass = c.density * 4.0 / 3.0 * np.pi * r ** 3
    walls = list(range(1, len(mats))) or [0]
    lim = time_step_limits(np.array([r]), np.array([mass]), np.zeros(1, int), mats,
                           pair_table(mats, pairs), walls, params.impact_velocity,
                           params.hertz_steps_per_contact)
    t_r = rayleigh_time(r, c.density, c.shear_modulus, c.poisson_ratio)
    allowed = lim["limit_dt_s"] / t_r
    if frac > allowed * (1.0 + 1e-12):       # the tolerance of chips.timestep.check_dt
        raise ValueError(f"{key} = {frac}: dt = {frac} T_R = {frac * t_r:.4g} s exceeds the "
                         f"stable limit {lim['limit_dt_s']:.4g} s = min(Rayleigh "
                         f"{lim['rayleigh_dt_s']:.4g} s, Hertz t_c/n {lim['hertz_dt_s']:.4g} s)"
                         f"; {_allowed(le=allowed)} (or unsafe_dt = true)")
