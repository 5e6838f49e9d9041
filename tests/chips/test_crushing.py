"""The crushing rule (chips/crushing.py) against its closed forms, each at two stiffness
reductions of the chip (G = 1e7 Pa, the reference, and 1e8 Pa) with the same outcome: a sphere
between two rigid plates closing slowly breaks at the real crushing overlap; a sphere under a
slowly rising dead load at the crushing force; a sphere hitting a wall above, and only above,
the breakage speed; a bed resting under lunar gravity never breaks."""
import math

import numpy as np
import pytest

from chips.crushing import (CAUSES, CrushRule, breakage_speed, crushing_force,
                            crushing_overlap, real_materials)
from chips.engine import Watchdog
from chips.materials import Material, effective_youngs_modulus
from chips.params import Crushing
from chips.timestep import hertz_contact_time

from chips_helpers import make_sim, plane

R = 0.25e-3
#: the reference chip's shear modulus and one ten times stiffer
G_RED = [1e7, 1e8]


def chip(g):
    return Material(density=2900.0, youngs_modulus=2 * g * 1.3, poisson_ratio=0.3)


class Recorder:
    """on_crush of the tests: the first crush (time, cause, the sphere's state)."""

    def __init__(self):
        self.events = []

    def __call__(self, sim, idx, cause):
        self.events.append((sim.time, cause, idx.copy()))


def attach(sim, mat, sec, tool=None):
    rec = Recorder()
    rule = CrushRule(sec, sim.by_id("r"), real_materials([mat], mat, sec.youngs_modulus), rec,
                     tool=tool)
    sim.sinks.insert(0, rule)
    return rule, rec


def run_until(sim, rule, rec, nmax, chunk=200):
    done = 0
    while done < nmax and not rec.events:
        sim.run(chunk, observers=[rule])
        done += chunk
    return rec.events[0] if rec.events else None


class Plate:
    """A tool that moves plane 1 down at speed v (its velocity column says so)."""

    def __init__(self, sim, z0, v):
        self.planes, self.z0, self.v = sim.planes, z0, v
        self.planes[1, 8] = -v

    def advance(self, t):
        self.planes[1, 2] = self.z0 - self.v * t

    def rebuild(self, sim, perm):
        pass

    def add_forces(self, sim):
        pass

    def memory_bytes(self):
        return 0


class DeadLoad:
    """A hook adding the force -rate t e_z to sphere 0."""

    def __init__(self, rate):
        self.rate = rate

    def rebuild(self, sim, perm):
        pass

    def add_forces(self, sim):
        sim.f[0, 2] -= self.rate * sim.time

    def memory_bytes(self):
        return 0


@pytest.mark.parametrize("g", G_RED)
def test_pinch_between_plates_breaks_at_real_crushing_overlap(g):
    sec = Crushing(rule="strength", interval=1)
    mat = chip(g)
    e_real = effective_youngs_modulus(*real_materials([mat, mat], mat, sec.youngs_modulus))
    fc = float(crushing_force(2 * R, sec))
    dc = crushing_overlap(fc, R, e_real)
    v = 0.01
    sim = make_sim([[0, 0, R]], material=mat, dt=5e-7, e=0.5,
                   planes=[plane((0, 0, 0), (0, 0, 1)), plane((0, 0, 2 * R), (0, 0, -1))])
    sim.tool = Plate(sim, 2 * R, v)
    rule, rec = attach(sim, mat, sec)
    ev = run_until(sim, rule, rec, int(4 * dc / v / sim.dt))
    assert ev is not None and ev[1] == "pinch"
    closure = v * ev[0]                  # both contacts alike: each overlaps closure / 2
    assert closure / 2 == pytest.approx(dc, rel=0.02)
    # the simulated force there is far below the crushing force: a force rule never fires
    f_sim = 4 / 3 * effective_youngs_modulus(mat, mat) * \
        math.sqrt(R) * (closure / 2) ** 1.5
    assert f_sim < 0.01 * fc


@pytest.mark.parametrize("g", G_RED)
def test_dead_load_breaks_at_crushing_force(g):
    sec = Crushing(rule="strength", strength=1e4, interval=1)   # F_c within Hertz range
    mat = chip(g)
    fc = float(crushing_force(2 * R, sec))
    T = 5e-3                                                   # the load reaches 2 F_c at T
    sim = make_sim([[0, 0, R]], material=mat, dt=5e-7, e=0.5,
                   planes=[plane((0, 0, 0), (0, 0, 1))], watchdog=Watchdog(energy_scale=1.0))
    sim.bonds = [DeadLoad(2 * fc / T)]
    rule, rec = attach(sim, mat, sec)
    ev = run_until(sim, rule, rec, int(T / sim.dt))
    assert ev is not None and ev[1] == "load"
    assert 2 * fc * ev[0] / T == pytest.approx(fc, rel=0.02)


@pytest.mark.parametrize("g", G_RED)
@pytest.mark.parametrize("ratio", [0.9, 1.1])
@pytest.mark.parametrize("full", [False, True])
def test_collision_breaks_above_breakage_speed_only(g, ratio, full):
    # on the half list the collision scan runs inside the force pass from the rule's second
    # step on; on the full list the rule scans on its own: the same verdicts
    sec = Crushing(rule="strength", strength=1e5)              # v_b ~ 1 m/s
    mat = chip(g)
    e_real = effective_youngs_modulus(*real_materials([mat, mat], mat, sec.youngs_modulus))
    fc = float(crushing_force(2 * R, sec))
    m = mat.density * 4 / 3 * math.pi * R ** 3
    vb = breakage_speed(fc, R, e_real, m)
    v0 = ratio * vb
    tc = hertz_contact_time(m, R, effective_youngs_modulus(mat, mat), v0)
    sim = make_sim([[0, 0, R + 1e-7]], material=mat, dt=tc / 100, v=[[0, 0, -v0]], watchdog=Watchdog(energy_scale=1.0),
                   planes=[plane((0, 0, 0), (0, 0, 1))], full_list=full)
    rule, rec = attach(sim, mat, sec)
    ev = run_until(sim, rule, rec, 300, chunk=50)
    assert (sim.collision_hook is rule) == (not full)
    if ratio > 1:
        assert ev is not None and ev[1] == "collision"
    else:
        assert ev is None
        assert sim.by_id("v")[0, 2] > 0                        # it bounced off
        assert 0.8 < rule.peak["collision"] < 1.0               # (0.9)^2 = 0.81


@pytest.mark.parametrize("g", G_RED)
def test_bed_under_lunar_gravity_never_breaks(g):
    sec = Crushing(rule="strength")
    mat = chip(g)
    n = 3
    x = np.array([[(2 * i + 1) * R * 1.001, (2 * j + 1) * R * 1.001, (2 * k + 1) * R * 1.001]
                  for i in range(n) for j in range(n) for k in range(n)])   # k inner
    x[:, :2] += 0.05 * R * (np.arange(len(x)) % n % 2)[:, None]  # alternate layers shifted
    L = 2 * n * R * 1.1
    planes = [plane((0, 0, 0), (0, 0, 1)), plane((0, 0, 0), (1, 0, 0)),
              plane((0, 0, 0), (0, 1, 0)), plane((L, 0, 0), (-1, 0, 0)),
              plane((0, L, 0), (0, -1, 0))]
    tc = hertz_contact_time(mat.density * 4 / 3 * math.pi * R ** 3 / 2, R / 2,
                            effective_youngs_modulus(mat, mat), 0.1)
    sim = make_sim(x, material=mat, dt=tc / 20, planes=planes, gravity=(0, 0, -1.63), e=0.5)
    rule, rec = attach(sim, mat, sec)
    run_until(sim, rule, rec, int(0.03 / sim.dt), chunk=2000)
    assert not rec.events
    q = rule.ratios(sim)
    # even judged as a pinch, the overlaps of the bed's weight stay far below delta_c
    assert q["pinch"].max() < 0.01           # measured 0.0018 (G 1e7), 0.00036 (G 1e8)
    assert q["load"].max() < 1e-6
    assert set(rule.peak) == set(CAUSES)


@pytest.mark.parametrize("fidelity", ["spheres", "bonded"])
def test_transport_pinch_under_tool_end_is_crushed_into_fines(fidelity):
    # the tool end comes down to 0.05 mm above the bottom onto 0.6 mm chips (the closed-form
    # pinch of test_transport_resume's geometric rule): with the strength rule the chips under
    # it break by pinch (spheres) at the real crushing overlap (5 % of the radius, plus at most one
    # check's tool travel), become fines (left below z_d, by cause), the mass balance closes
    import chips
    from chips.scenes import transport as T
    d, c = 0.6e-3, 0.05e-3
    motion = chips.ToolMotion(0.6e-3, 100.0, 0.0)
    p = chips.Params(threads=1, seed=7, crushing=Crushing(rule="strength"))
    sec = T.Transport(h_bed=1.5e-3, psd="mono", d_min=d, d_max=d, t_end=0.01, sample_dt=1e-3,
                      n_tracked=0, clearance=c, frame_dt=0.0, fidelity=fidelity)
    o = T.run(p, sec, T.Auger(), 1.63, motion)
    s = o["summary"]
    by = s["crushed_by_cause"]
    if fidelity == "spheres":      # (the bonded agglomerates of this bed settle beside it)
        assert s["crushed"] >= 1 and by["pinch"]["chips"] >= 1
    assert sum(v["chips"] for v in by.values()) == s["crushed"]
    assert sum(v["mass_kg"] for v in by.values()) == pytest.approx(s["crushed_mass_kg"])
    r = (d / 2) if fidelity == "spheres" else (d / 2) * 0.69
    e_real = effective_youngs_modulus(*real_materials([p.chip] * 2, p.chip,
                                                      p.crushing.youngs_modulus))
    dc = crushing_overlap(float(crushing_force(2 * r, p.crushing)), r / 2, e_real)
    travel = 0.6e-3 * 2 * np.pi * 100.0 * p.crushing.interval * s["dt_s"]
    assert s["max_overlap_ratio"] <= (dc + travel) / r * 1.5
    assert s["max_overlap_ratio"] < 0.25
    bal = s["mass_balance"]
    assert bal["left_below_kg"] == pytest.approx(s["crushed_mass_kg"], rel=1e-12)
    assert s["K_re_intact_final"] >= s["K_re_final"]


def test_preflight_refuses_a_real_chip_softer_than_the_simulated_one():
    import chips
    from chips.preflight import preflight
    p = chips.Params(crushing=Crushing(youngs_modulus=1e6))
    with pytest.raises(ValueError, match=r"crushing.youngs_modulus = 1e\+06 Pa.*allowed: >= "):
        preflight(p)
    preflight(chips.Params(crushing=Crushing(rule="off", youngs_modulus=1e6)))
    preflight(chips.Params())


def test_a_clump_carries_the_pinch_between_its_spheres():
    # spheres 0 and 1 of one clump (no pair contact: the engine removes it) touch a moving
    # and a static surface; sphere 2 is free and touches only the static one
    from chips.kernels import crush as kcr
    touch = np.array([kcr.TOUCH_MOVING, kcr.TOUCH_STATIC, kcr.TOUCH_STATIC], np.uint8)
    for body, expect in ((None, [0, 0, 0]), (np.array([0, 0, -1]), [1, 1, 0])):
        parent = np.arange(3, dtype=np.int64)
        if body is not None:
            kcr.union_bodies(parent, body)
        out = np.zeros(3, np.uint8)
        kcr.pinched(parent, touch, out)
        assert out.tolist() == expect


def test_classify_gives_the_rules_first_cause_and_the_live_peaks():
    # the observer's verdict kernel against the rule written as array expressions: per sphere
    # the first of collision, pinch (only where pinched), load that is >= 1; non-live spheres
    # never break and do not enter the peaks
    from chips.kernels import crush as kcr
    rng = np.random.default_rng(3)
    n = 400
    hit, pinch, load = (rng.uniform(0, 1.6, n) * (rng.random(n) < 0.3) for _ in range(3))
    pin = (rng.random(n) < 0.5).astype(np.uint8).view(bool)
    live = rng.random(n) < 0.8
    peak0 = np.array([0.2, 5.0, 0.0])
    peak, cause = peak0.copy(), np.empty(n, dtype=np.int64)
    nb = kcr.classify(hit, pinch, load, pin, live, peak, cause)
    ratios = [np.where(live, r, 0.0) for r in (hit, np.where(pin, pinch, 0.0), load)]
    want = np.full(n, -1)
    for code, r in enumerate(ratios):
        want[(want < 0) & (r >= 1.0)] = code
    want[~live] = -1
    assert np.array_equal(cause, want) and nb == np.count_nonzero(want >= 0) > 0
    assert {0, 1, 2} <= set(cause[live].tolist())           # every cause occurs
    assert np.array_equal(peak, np.maximum(peak0, [r.max() for r in ratios]))


def test_tool_scan_passes_over_only_candidates_that_cannot_touch():
    # the observer's auger scan with the tool's free-candidate rows (kernels.auger_walls) gives
    # the pinch and load ratios and touch bits of the full scan: spheres on straight lines
    # through the flute - some into the flight, shaft or tip - while the tool turns and
    # vibrates, the rows set by the force pass 5 steps before each scan (stale on purpose: a
    # skip that ignored the distance moved since would miss the spheres that came in); and the
    # short path was taken
    from chips.auger import AugerGeometry, pack_auger
    from chips.kernels import auger as KA
    from chips.kernels import auger_walls as kaw
    from chips.kernels import crush as kcr
    from chips.kernels.contact import N_HIST, ROLLING_CODES
    from chips.materials import Interaction, pair_table
    from chips.tool import new_skip
    mat, steel = chip(1e7), Material(density=7800.0, youngs_modulus=2.0e11, poisson_ratio=0.29)
    tab = pair_table([mat, steel], {(0, 0): Interaction(), (0, 1): Interaction(0.5, 0.3, 0.0),
                                    (1, 1): Interaction()})
    ereal = np.array([[effective_youngs_modulus(a, b) for b in (mat, steel)]
                      for a in (mat, steel)])
    rng = np.random.default_rng(11)
    geom = AugerGeometry()
    g = pack_auger(geom)
    n, steps, dt = 60, 400, 2e-6
    rad = rng.uniform(0.1e-3, 0.4e-3, n)
    rho = rng.uniform(geom.shaft_radius, geom.outer_radius + 0.2e-3, n)
    th = rng.uniform(-math.pi, math.pi, n)
    x0 = np.stack([rho * np.cos(th), rho * np.sin(th),
                   rng.uniform(geom.z_bottom - 0.5e-3, geom.z_bottom + 4e-3, n)], 1)
    vel = rng.normal(scale=0.5, size=(n, 3))
    m = mat.density * 4 / 3 * math.pi * rad ** 3
    fc = crushing_force(2 * rad, Crushing())
    cand, matid, zero = np.arange(n, dtype=np.int64), np.zeros(n, np.int32), np.zeros((n, 3))
    skip, hist = new_skip(n), np.zeros((n * kaw.N_COMP, N_HIST))
    passed = touched = 0
    for k in range(steps):
        phi, zt = 12.0 * k * dt, 0.3e-3 * math.sin(2 * math.pi * 50.0 * k * dt)
        x = x0 + vel * k * dt
        if k % 10 == 5:
            kaw.auger_forces(x, vel, zero, rad, m, matid, cand, hist,
                             np.zeros((n, KA.MAX_AUGER_CONTACTS, KA.AUGER_CONTACT_COLS)), skip,
                             g, phi, zt, 12.0, 12.0, 0.0, 1, tab, ROLLING_CODES["off"], dt,
                             np.zeros((n, 3)), np.zeros((n, 3)))
        if k % 10:
            continue
        p = np.array([KA.world_to_tool(*xi, phi, zt) for xi in x])
        passed += int(np.sum((skip[:, 3] > 0) & (np.sum((p - skip[:, :3]) ** 2, 1)
                                                  < skip[:, 3] ** 2)))
        out = []
        for rows in (skip, np.zeros((0, kaw.SKIP_COLS))):
            pinch, load, touch = np.zeros(n), np.zeros(n), np.zeros(n, np.uint8)
            kcr.scan_tool(x, rad, matid, cand, g, phi, zt, 1, tab, ereal, fc, np.zeros((3, 8)),
                          pinch, load, touch, rows)
            out.append((pinch, load, touch))
        for a, b in zip(*out):
            np.testing.assert_array_equal(a, b)
        touched += int(np.count_nonzero(out[1][2]))
    assert touched > 20 and passed > 0.25 * n * steps / 10     # measured: ~1,100 of 2,400


@pytest.mark.parametrize("nblocks", [1, 3])
def test_collision_scan_in_the_force_pass_equals_the_standalone_scan(nblocks):
    # the rule's per-step collision scan run inside the half-list force pass
    # (kernels.forces.contact_forces_scan) gives the hit ratios of the standalone scan
    # (kernels.crush.scan_contacts) bit for bit - on one block and on three (the ratios of
    # partners in other blocks go through the ghost maxima) - while a falling lattice lands:
    # the floor and the pairs give new contacts at many steps
    import chips
    from chips.kernels import crush as kcr
    from chips.kernels import forces as kf
    from chips.params import BoxSettle
    from chips.scenes import box_settle as bs
    sim = bs.simulation(chips.Params(scene="box_settle", threads=1, box_settle=BoxSettle(
        nx=8, ny=8, nz=4, n_settle=1, n_dense=0)))[0]
    sim.run(5900)
    n = sim.n
    fc = np.linspace(0.5, 2.0, n)
    ereal = 10.0 * sim.ptab[:, :, 0]
    hits = 0
    for _ in range(1500):
        sim.run(1)
        bounds, goff = kf.plan_blocks(sim.rowptr, sim.nbr, nblocks)
        ng = int(goff[-1])
        fused, alone = np.zeros(n), np.zeros(n)
        forces = []
        for kern, scan in ((kf.contact_forces, ()),
                           (kf.contact_forces_scan, (fc, ereal, fused, np.zeros(ng)))):
            f, t = np.zeros((n, 3)), np.zeros((n, 3))
            kern(sim.x, sim.v, sim.w, sim.r, sim.m, sim.mat, sim.rowptr, sim.nbr,
                 sim.hist.copy(), sim.touch.copy(), sim.planes, sim.cylinders, sim.wrowptr,
                 sim.wnbr, sim.whist.copy(), sim.ptab, sim._rolling_code, sim.dt, bounds, goff,
                 np.zeros((ng, 3)), np.zeros((ng, 3)), f, t, *scan)
            forces.append((f, t))
        np.testing.assert_array_equal(forces[0][0], forces[1][0])     # the scan changes no
        np.testing.assert_array_equal(forces[0][1], forces[1][1])     # force
        kcr.scan_contacts(sim.x, sim.v, sim.r, sim.m, sim.mat, sim.rowptr, sim.nbr, sim.planes,
                          sim.cylinders, sim.wrowptr, sim.wnbr, sim.ptab, ereal, fc, sim.dt,
                          alone, alone, alone, np.zeros(0, np.uint8), np.zeros(0, np.int64))
        np.testing.assert_array_equal(fused, alone)
        hits += np.count_nonzero(alone)
    assert hits > 100, hits
