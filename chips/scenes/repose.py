"""Scene `repose`: chips poured onto a plate; the heap's angle of repose (lifting-cylinder test).

Pour (the lifting-cylinder method, e.g. Zhou et al. 2002, Powder Technol. 125:45): the chips
(diameters from the scene's PSD, packing seed `chips.seed`) are placed without overlap
(`chips.packing.insert_spheres`, no auger) in a vertical tube of radius `tube_radius` standing
on the plate, from `pour_height` up; they rain down under gravity and settle inside the tube
(phase 1, until the fastest chip is slower than `v_stop`). Then the tube is removed at once
(phase 2: the same chips at rest, without the tube wall; the contact history starts afresh)
and the column collapses into a heap that comes to rest (v_stop, or t_max). The plate (z = 0)
is rough: sliding friction `plate_friction`, rolling friction `plate_rolling_friction` (high:
with the borehole rock's 0.1 the bottom chips roll away on the plate, the heap's base spreads
and the heap ends flat whatever the chip-chip friction - measured below 2 deg); the tube wall
has the chip-steel pair; chip-chip contacts `chips.chip_chip`.
A free fall from a tall column onto the plate was tried first and rejected: the chips arrive at
0.5-0.6 m/s and spread as a single layer over tens of millimetres (angle < 2 deg) - the test must
build the heap slowly, as a real funnel pour does.

Angle: `chips.repose.repose_angle` in radial mode about the plate centre (x = y = 0): the
profile of the highest tops per bin of signed radius, a robust line on each flank in the 15-85 %
height band, the mean of both sides with its uncertainty (docs/chips_particles.md s6).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .. import packing as PK
from .. import psd as P
from .. import repose as RP
from ..engine import Simulation, Watchdog
from ..kernels.walls import CY_COLS, PL_COLS
from ..materials import Interaction, pair_table
from ..timestep import check_dt, rayleigh_time, time_step_limits
from .transport import PSD_KINDS, _check, _f


@dataclass(frozen=True)
class Repose:
    """Config section `chips.repose` (scene `repose`)."""

    n_chips: int = _f(800, "1", "chips drawn for the pour (those that fit in the column)",
                      ge=10, le=10 ** 7)
    psd: str = field(default="loguniform_mass", metadata={
        "choices": PSD_KINDS, "doc": "size distribution (as chips.transport.psd)"})
    d_min: float = _f(0.4e-3, "m", "smallest chip", gt=0.0, le=0.1)
    d_max: float = _f(0.6e-3, "m", "largest chip", gt=0.0, le=0.1)
    tube_radius: float = _f(2.0e-3, "m", "radius of the tube the chips settle in", gt=0.0,
                            le=1.0)
    lift_speed: float = _f(0.02, "m/s", "speed at which the tube is lifted (its lower edge "
                           "rises; 0 = removed at once: the column collapses and spreads, "
                           "angles 13-17 deg instead of 24 deg at 0.03 m/s)", ge=0.0, le=100.0)
    pour_height: float = _f(0.0, "m", "height above the plate where the insertion column "
                            "starts", ge=0.0, le=1.0)
    column_solid_fraction: float = _f(0.25, "1", "solid fraction the column is drawn at "
                                      "(sets its height)", gt=0.0, le=0.4)
    plate_friction: float = _f(0.8, "1", "chip-plate sliding friction (chip_rock's 0.8: a "
                               "rock plate)", "DESIGN.md s6", ge=0.0, le=10.0)
    plate_rolling_friction: float = _f(1.0, "1", "chip-plate rolling friction: high, a rough "
                                       "plate that stops the base chips (with chip_rock's 0.1 "
                                       "the base chips roll away on the plate and the heap "
                                       "spreads flat: measured < 2 deg)", ge=0.0, le=10.0)
    dt_fraction: float = _f(0.1, "1", "time step of the pour as a fraction of the Rayleigh "
                            "time (at the stage's 0.2 a collapsing column spreads about twice "
                            "as far: docs/chips_transport.md)", gt=0.0, le=1.0)
    gravity: float = _f(9.81, "m/s^2", "gravity of the test (cohesionless heaps: the angle "
                        "does not depend on g)", gt=0.0, le=1000.0)
    v_stop: float = _f(5e-3, "m/s", "the heap has settled when the fastest chip is slower",
                       gt=0.0, le=10.0)
    t_max: float = _f(1.0, "s", "longest pour", gt=0.0, le=100.0)

    def __post_init__(self):
        _check(self)
        if not self.d_max >= self.d_min:
            raise ValueError(f"d_max = {self.d_max} m: allowed: >= d_min = {self.d_min} m")
        if not self.tube_radius > self.d_max:
            raise ValueError(f"tube_radius = {self.tube_radius} m: allowed: > d_max = "
                             f"{self.d_max} m")


def _diameters(sec, n, rng):
    if sec.psd == "mono":
        return np.full(n, sec.d_max)
    if sec.psd == "lognormal_mass":
        psd = P.LogNormalPSD(basis="mass", d_min=sec.d_min, d_max=sec.d_max)
    else:
        psd = P.TabulatedPSD(sizes=(sec.d_min, sec.d_max), passing=(0.0, 1.0), basis="mass",
                             d_min=sec.d_min, d_max=sec.d_max)
    return P.sample_diameters(psd, n, rng)


def pour(params, sec: Repose, chip_chip: Interaction | None = None, progress=None) -> dict:
    """Pour the heap and fit its angle. `chip_chip` overrides params.chip_chip (calibration).
    Returns {"fit": ReposeFit, "x", "r", "summary"}."""
    wall0 = time.perf_counter()
    cc = chip_chip or params.chip_chip
    rng = PK.rng_for(params.seed)
    d = np.sort(_diameters(sec, sec.n_chips, rng))[::-1]
    vol = P.sphere_volume(d).sum()
    h_col = vol / (sec.column_solid_fraction * math.pi * sec.tube_radius ** 2) + sec.d_max
    placed, x = PK.insert_spheres(d, None, sec.tube_radius, h_col, rng, max_tries=200)
    x, r = x[placed], 0.5 * d[placed]
    x[:, 2] += sec.pour_height
    n = r.size
    mats = [params.chip, params.chip, params.steel]
    plate = Interaction(params.chip_rock.restitution, sec.plate_friction,
                        sec.plate_rolling_friction)
    tab = pair_table(mats, {(0, 0): cc, (0, 1): plate, (0, 2): params.chip_steel})
    mass = params.chip.density * 4.0 / 3.0 * np.pi * r ** 3
    lim = time_step_limits(r, mass, np.zeros(n, int), mats, tab, [1, 2],
                           params.impact_velocity, params.hertz_steps_per_contact)
    c = params.chip
    dt = sec.dt_fraction * rayleigh_time(float(r.min()), c.density, c.shear_modulus,
                                         c.poisson_ratio)
    warnings = check_dt(dt, lim, params.unsafe_dt)
    plane = np.zeros((1, PL_COLS))
    plane[0, 5] = 1.0
    plane[0, 9] = 1
    tube = np.zeros((1, CY_COLS))
    tube[0] = [0.0, 0.0, sec.tube_radius, 1.0, -sec.d_max, 10.0, 0.0, 2]
    top = float(x[:, 2].max())
    wd = Watchdog(params.watchdog_interval, params.watchdog_factor,
                  energy_scale=float(mass.sum() * sec.gravity * top))
    kw = dict(planes=plane, gravity=(0.0, 0.0, -sec.gravity), dt=dt, skin=params.skin,
              rolling=params.contact.rolling, threads=params.threads,
              overlap_tolerance=params.overlap_tolerance, watchdog=wd)
    sim = Simulation(x, r, np.zeros(n, int), mats, tab, cylinders=tube, **kw)
    t_fall = math.sqrt(2 * top / sec.gravity)
    chunk = max(1, int(round(5e-3 / dt)))
    n_max = int(math.ceil(sec.t_max / dt))
    steps = 0
    settled = []
    for phase in ("fill", "collapse"):
        k_phase = 0
        while k_phase < n_max:
            k = min(chunk, n_max - k_phase)
            sim.run(k)
            k_phase += k
            vmax = float(np.sqrt((sim.v ** 2).sum(axis=1).max()))
            if progress is not None:
                progress(min(1.0, (0.5 if phase == "collapse" else 0.0)
                             + 0.5 * k_phase / n_max),
                         f"repose {phase}: t = {sim.time:.3g} s, v_max = {vmax:.3g} m/s")
            if k_phase * dt > (1.5 * t_fall if phase == "fill" else 0.02) and \
                    vmax < sec.v_stop:
                break
        steps += k_phase
        settled.append(k_phase < n_max)
        if phase == "fill":
            xs, rs = sim.by_id("x"), sim.by_id("r")
            if sec.lift_speed > 0:
                # lift the tube: its lower edge rises at lift_speed (no drag on the chips:
                # the wall has no axial surface velocity) until it clears the column
                h_top = float((xs[:, 2] + rs).max())
                n_lift = int(math.ceil(h_top / sec.lift_speed / dt))
                sub = max(1, int(round(1e-3 / dt)))
                done = 0
                while done < n_lift:
                    k = min(sub, n_lift - done)
                    done += k
                    sim.cylinders[0, 4] = -sec.d_max + sec.lift_speed * done * dt
                    sim.run(k)
                steps += n_lift
                xs, rs = sim.by_id("x"), sim.by_id("r")
            # the tube is gone: the same chips, at rest, without the tube wall
            sim = Simulation(xs, rs, np.zeros(n, int), mats, tab, overlap_tolerance=0.5,
                             **{k2: v2 for k2, v2 in kw.items() if k2 != "overlap_tolerance"})
    xf, rf = sim.by_id("x"), sim.by_id("r")
    fit = RP.repose_angle(xf[:, 0], xf[:, 1], xf[:, 2], rf, mode="radial", centre=(0.0, 0.0))
    summary = {"scene": "repose", "angle_deg": fit.angle_deg, "sigma_deg": fit.sigma_deg,
               "left_deg": fit.left_deg, "right_deg": fit.right_deg,
               "heap_height_m": fit.height_m, "n_chips": int(n), "dt_s": dt,
               "simulated_time_s": sim.time, "steps": steps,
               "static_friction": cc.friction, "rolling_friction": cc.rolling_friction,
               "settled": bool(all(settled)), "wall_s": time.perf_counter() - wall0}
    return {"fit": fit, "x": xf, "r": rf, "summary": summary, "warnings": warnings}


def calibrate(params, sec: Repose, target_deg: float = 41.5, *, method: str = "rolling",
              max_iter: int = 8, tol_deg: float = 0.5, bounds=None, progress=None):
    """`chips.repose.calibrate` on DEM pours: response(mu_s, mu_r) pours a heap with those
    chip-chip frictions (same packing seed every time, so the search sees the friction and not
    the packing) and returns its angle and uncertainty."""
    cc = params.chip_chip

    def response(mu_s, mu_r):
        out = pour(params, sec, replace(cc, friction=float(mu_s),
                                        rolling_friction=float(mu_r)))
        return out["fit"].angle_deg, out["fit"].sigma_deg

    return RP.calibrate(response, target_deg, method=method, bounds=bounds,
                        static_friction=cc.friction, rolling_friction=cc.rolling_friction,
                        max_iter=max_iter, tol_deg=tol_deg, progress=progress)
