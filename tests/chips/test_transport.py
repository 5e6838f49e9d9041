"""Transport scene (chips/scenes/transport/) and its packing (chips/packing.py): physics
sanity on tiny beds (a few dozen chips, 1.5 mm bed, tens of milliseconds)."""
import math

import numpy as np
import pytest

import chips
from chips import auger as A
from chips.kernels import auger as KA
from chips import packing as PK
from chips.motion import WorldMotion
from chips.scenes import transport as T

P = chips.Params(threads=1, seed=7)
# a tiny bed; the tool end 0.05 mm above the bottom at its lowest point (the default d_max
# clearance would leave a 1.5 mm bed mostly under the tool end)
SEC = T.Transport(h_bed=1.5e-3, psd="mono", d_min=0.6e-3, d_max=0.6e-3, t_end=0.04,
                  sample_dt=1e-3, n_tracked=3, clearance=0.05e-3)
AUG = T.Auger()
REST = chips.ToolMotion(0.0, 0.0, 0.0)


@pytest.fixture(scope="module")
def bed():
    return T.prepare(P, SEC, AUG, REST, 1.63)


@pytest.fixture(scope="module")
def bed0():
    return T.prepare(P, SEC, AUG, REST, 0.0)


def _overlaps(bed, geom, r_hole):
    x, r = bed.x, bed.r
    d = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    np.fill_diagonal(d, np.inf)
    pair = (r[:, None] + r[None, :] - d) / np.minimum(r[:, None], r[None, :])
    g = A.pack_auger(geom)
    aug = np.array([(r[i] - KA.auger_distance(*x[i], g)[0]) / r[i] for i in range(r.size)])
    wall = (np.hypot(x[:, 0], x[:, 1]) + r - r_hole) / r
    bottom = (r - x[:, 2]) / r
    return pair.max(), aug.max(), wall.max(), bottom.max()


def test_packing_no_overlap_height_and_reproducible(bed):
    world = T.build_world(P, SEC, AUG, REST)
    assert bed.r.size >= 10
    tol = P.overlap_tolerance
    for q in _overlaps(bed, world.geom, world.r_hole):
        assert q <= tol
    top = bed.x[:, 2] + bed.r
    assert top.max() <= SEC.h_bed
    assert top.max() >= SEC.h_bed - SEC.d_max          # the bed reaches the asked height
    again = T.prepare(P, SEC, AUG, REST, 1.63)
    np.testing.assert_array_equal(again.x, bed.x)
    other = T.prepare(chips.Params(threads=1, seed=8), SEC, AUG, REST, 1.63)
    assert other.x.shape != bed.x.shape or not np.array_equal(other.x, bed.x)


def test_at_rest_under_gravity_nothing_is_removed(bed):
    out = T.run(P, SEC, AUG, 1.63, REST, bed=bed)
    assert np.all(out["K_re"] == 0.0)
    assert out["summary"]["K_re_final"] == 0.0
    assert out["summary"]["discharged"] == 0 and out["summary"]["leaked"] == 0
    # at rest the tool feels no torque about its axis beyond the chips' friction noise
    assert np.max(np.abs(out["x"][:, 2] - bed.x[:, 2])) < 0.05 * bed.r.min()


def test_no_gravity_no_motion_chips_stay(bed0):
    # a charge with gaps everywhere (the insertion step alone): no force acts, nothing moves
    world = T.build_world(P, SEC, AUG, REST)
    rng = PK.rng_for(3)
    placed, x = PK.insert_spheres(np.full(30, SEC.d_max), A.pack_auger(world.geom),
                                  world.r_hole, SEC.h_bed, rng, gap=0.02)
    loose = PK.Bed(x[placed], np.full(placed.sum(), 0.5 * SEC.d_max), int(placed.sum()), 0.0,
                   0, world.geom.z_bottom)
    assert loose.r.size >= 5
    out = T.run(P, SEC, AUG, 0.0, REST, bed=loose)
    np.testing.assert_array_equal(out["x"], loose.x)
    assert np.all(out["K_re"] == 0.0)
    # the settled charge (gravity ramped to 0 in the packing) stays put within a fraction of
    # a radius (the residual elastic overlaps of the packing relax; nothing drives it)
    out = T.run(P, SEC, AUG, 0.0, REST, bed=bed0)
    disp = np.linalg.norm(out["x"] - bed0.x, axis=1)
    assert disp.max() < 0.2 * bed0.r.min()
    assert np.median(disp) < 0.01 * bed0.r.min()
    assert np.all(out["K_re"] == 0.0)


def _mean_lift(out, parked="parked", x="x"):
    """Mass-mean lift of the intact chips (crushed chips - fines, recorded 1 m below z_d by
    the crushing rule - left out); clumps: parked="parked_chips", x="com"."""
    intact = ~(out[parked] & (out["z_left"] < out["summary"]["z_d_m"] - 0.5))
    m = out["mass"][intact]
    z = np.where(out[parked], out["z_left"], out[x][:, 2])[intact]
    return float(np.sum(m * (z - out["x0"][intact, 2])) / m.sum())


def test_drilling_sense_lifts_and_reverse_does_not(bed):
    sec = T.Transport(**{**SEC.__dict__, "t_end": 0.12})
    fwd = T.run(P, sec, AUG, 1.63, chips.ToolMotion(0.0, 0.0, 300.0), bed=bed)
    rev = T.run(P, sec, AUG, 1.63, chips.ToolMotion(0.0, 0.0, -300.0), bed=bed)
    assert fwd["summary"]["omega_rad_s"] < 0      # right-handed flight: clockwise from above
    lf, lr = _mean_lift(fwd), _mean_lift(rev)
    # forward: the flight advances its face upward at b Omega (ideal lift over the run
    # 300/60 * 0.12 * pitch = 2 mm); chips rise by a good fraction of a chip radius
    assert lf > 0.2 * bed.r.min()
    assert lf > lr + 0.2 * bed.r.min()
    # K_re is the charge's mass fraction above z_d = h_bed (equal chips: a count / n). The
    # forward flight lifts a good part of the bed past z_d (measured at seed 7: 11 of 26 chips,
    # the reverse run 3); the bound asks for half the measured difference, 4 chips more than
    # the reverse run - two runs that move nothing (both K_re 0) fail it
    n = fwd["summary"]["n_chips"]
    assert fwd["summary"]["K_re_final"] >= rev["summary"]["K_re_final"] + 4.0 / n - 1e-12
    # the chips resist the rotation: positive load torque on average
    assert fwd["summary"]["mean_torque_nm"] > 0


def test_discharge_counted_mass_conserved():
    sec = T.Transport(**{**SEC.__dict__, "t_end": 0.15, "exit_height": 3.4e-3})
    motion = chips.ToolMotion(0.3e-3, 50.0, 900.0)
    out = T.run(P, sec, AUG, 1.63, motion)
    s = out["summary"]
    n = s["n_chips"]
    assert 1 <= s["discharged"] <= n
    left = np.isfinite(out["t_left"])
    assert left.sum() == s["discharged"] + s["leaked"] + s["crushed"]   # crushed: fines
    assert s["crushed_mass_kg"] == pytest.approx(
        sum(v["mass_kg"] for v in s["crushed_by_cause"].values()), rel=1e-12)
    assert np.all(out["parked"] == left)
    bal = s["mass_balance"]
    assert math.isclose(bal["in_domain_kg"] + bal["left_above_kg"] + bal["left_below_kg"],
                        out["mass"].sum(), rel_tol=1e-12)
    # the discharged mass is removed: K_re can only be at least its fraction
    assert s["K_re_final"] >= bal["left_above_kg"] / bal["total_kg"] - 1e-15
    assert np.all((out["K_re"] >= 0) & (out["K_re"] <= 1))
    assert np.all(np.diff(out["n_in"]) <= 0)        # chips leave, none comes back


def test_history_motion_sets_flute_clearance():
    t = np.linspace(0.0, 0.1, 101)
    m = chips.ToolMotion(0.0, 0.0, 120.0, t_s=t, z_m=-0.2e-3 + 0.1e-3 * np.sin(60 * t))
    world = T.build_world(P, SEC, AUG, m)
    # the tool's lowest point (z_b + min z_tool) clears the hole bottom by `clearance`
    assert math.isclose(world.geom.z_bottom + m.z_m.min(), SEC.clearance, rel_tol=1e-12)
    # default clearance: the largest chip (no chip is ever pinched under the tool end)
    w2 = T.build_world(P, T.Transport(**{**SEC.__dict__, "clearance": 0.0}), AUG, m)
    assert math.isclose(w2.geom.z_bottom + m.z_m.min(), SEC.d_max, rel_tol=1e-12)
    assert world.geom.z_bottom > 0.3e-3


def test_bad_input_names_the_key():
    with pytest.raises(ValueError, match="d_max"):
        T.Transport(d_min=0.5e-3, d_max=0.4e-3)
    with pytest.raises(ValueError, match="d_max"):
        T.build_world(P, T.Transport(d_max=2.5e-3, d_min=0.5e-3), AUG, REST)
    with pytest.raises(ValueError, match="borehole_diameter"):
        T.build_world(P, T.Transport(borehole_diameter=2.9e-3), AUG, REST)
    with pytest.raises(ValueError, match="gravity"):
        T.run(P, SEC, AUG, -1.0, REST)
    with pytest.raises(ValueError, match="h_bed"):
        T.Transport(h_bed=-1.0)


def test_short_history_is_repeated_periodically():
    # two strokes of a 50 Hz stroke on a drift of 5 mm/s (the impact history drifts)
    A0, v = 0.3e-3, 5e-3
    t = np.linspace(0.0, 0.04, 801)
    z = A0 * np.sin(2 * np.pi * 50 * t) + v * t
    hist = chips.ToolMotion(A0, 50.0, 120.0, t_s=t, z_m=z)
    m = WorldMotion(hist, -1, t_end=0.4)
    assert m.periodic
    tt = np.linspace(0.0, 0.4, 4001)
    zz = np.array([m.z(x) for x in tt])
    # the drift is removed: ten repetitions stay within the stroke (no ratchet, no big jump)
    assert np.ptp(zz) < 2 * A0 * 1.2
    assert m.jump_m < 1e-12                        # continuous at the wrap
    # and the repetition is periodic with the stretch's length
    np.testing.assert_allclose([m.z(x) for x in tt[:400]], [m.z(x + 0.04) for x in tt[:400]],
                               atol=1e-12)
    assert not WorldMotion(chips.ToolMotion(0.3e-3, 50.0, 120.0), -1, 1.0).periodic
    # within its span a history is used as given
    h2 = chips.ToolMotion(A0, 50.0, 120.0, t_s=t, z_m=z)
    m2 = WorldMotion(h2, -1, t_end=0.03)
    assert not m2.periodic and m2.z(0.013) == h2.z(0.013)


def test_clump_charge_packed_and_conserved():
    """Clumps: packed without overlap up to h_bed; at rest under gravity nothing is removed;
    with a fast turning tool the discharge is counted and the mass balance closes."""
    sec = T.Transport(**{**SEC.__dict__, "fidelity": "clumps", "psd": "mono",
                         "d_min": 0.7e-3, "d_max": 0.7e-3, "t_end": 0.03})
    out = T.run(P, sec, AUG, 1.63, REST)
    s = out["summary"]
    assert s["n_chips"] >= 5 and s["n_spheres"] == 3 * s["n_chips"]
    assert s["bed_top_m"] <= SEC.h_bed + 1e-12
    assert np.all(out["K_re"] == 0.0) and s["discharged"] == 0 and s["leaked"] == 0
    # the clumps barely move at rest (centre of mass)
    assert np.max(np.abs(out["com"][:, 2] - out["x0"][:, 2])) < 0.05 * 0.35e-3
    sec2 = T.Transport(**{**sec.__dict__, "t_end": 0.12, "exit_height": 3.4e-3})
    out = T.run(P, sec2, AUG, 1.63, chips.ToolMotion(0.3e-3, 50.0, 900.0))
    s = out["summary"]
    assert 1 <= s["discharged"] <= s["n_chips"]
    bal = s["mass_balance"]
    assert math.isclose(bal["in_domain_kg"] + bal["left_above_kg"] + bal["left_below_kg"],
                        out["mass"].sum(), rel_tol=1e-12)
    assert np.all(out["parked_chips"] == np.isfinite(out["t_left"]))


def test_clumps_drilling_sense_lifts():
    """The mean over three packings (12 clumps each): one packing's forward lift ranged 0.31-1.14
    mm over seeds 7-10 (main a1dee8c; reverse -0.03 to -0.20 mm), so a single seed sat near the
    bound and a last-bit change could flip it."""
    sec = T.Transport(**{**SEC.__dict__, "fidelity": "clumps", "psd": "mono",
                         "d_min": 0.7e-3, "d_max": 0.7e-3, "t_end": 0.12})
    lift = []
    for rpm in (300.0, -300.0):
        lift.append(np.mean([_mean_lift(T.run(chips.Params(threads=1, seed=seed), sec, AUG, 1.63,
                                              chips.ToolMotion(0.0, 0.0, rpm)),
                                        parked="parked_chips", x="com") for seed in (7, 8, 9)]))
    assert lift[0] > 0.2e-3                     # about a quarter of the ideal 2 mm
    assert lift[0] > lift[1] + 0.2e-3


def test_bonded_chips_hold_at_rest_and_bonds_never_reform():
    sec = T.Transport(**{**SEC.__dict__, "fidelity": "bonded", "psd": "mono",
                         "d_min": 0.7e-3, "d_max": 0.7e-3, "t_end": 0.03})
    out = T.run(P, sec, AUG, 1.63, REST)
    s = out["summary"]
    assert s["n_chips"] >= 4 and s["n_spheres"] == 3 * s["n_chips"]
    assert s["n_bonds"] == 3 * s["n_chips"]                # triangle: three bonds per chip
    assert s["broken_bonds"] == 0 and np.all(out["broken"] == 0)
    assert np.all(out["K_re"] == 0.0)
    sec2 = T.Transport(**{**sec.__dict__, "t_end": 0.1, "exit_height": 3.4e-3})
    out = T.run(P, sec2, AUG, 1.63, chips.ToolMotion(0.3e-3, 50.0, 900.0))
    s = out["summary"]
    assert np.all(np.diff(out["broken"]) >= 0)              # a broken bond never re-forms
    assert s["broken_bonds"] <= s["n_bonds"]
    bal = s["mass_balance"]
    assert math.isclose(bal["in_domain_kg"] + bal["left_above_kg"] + bal["left_below_kg"],
                        out["mass"].sum(), rel_tol=1e-12)
    # discharged spheres lose their bonds (parking breaks them)
    assert s["discharged"] >= 1 and s["broken_bonds"] >= 1


def test_rotary_only_scene_on_a_long_flute_packs():
    # chips.tool.amplitude = 0 puts the flute bottom at d_max: on a 15 mm flute with an 8 mm bed
    # the exit height (flute top) is below the insertion column, fill_factor h_bed = 16 mm. The
    # scene is physical (the bed stands well below the flute top) and must not be refused for
    # the packing: the packing's borehole wall reaches up to the column's top instead.
    sec = T.Transport(h_bed=8e-3, d_min=0.9e-3, d_max=0.9e-3, psd="mono")
    world = T.build_world(P, sec, T.Auger(flute_length=15e-3),
                          chips.ToolMotion(0.0, 50.0, 120.0))
    assert math.isclose(world.z_exit, 0.9e-3 + 15e-3)
    assert world.h_fill == sec.fill_factor * sec.h_bed > world.z_exit
    assert world.packing_cylinders()[0, 5] >= world.h_fill
    # a shorter flute in a test's size: a 5 mm flute, a 4 mm bed of 0.6 mm chips (exit height
    # 5.6 mm, the insertion column 8 mm even above the run's borehole wall, 6.8 mm)
    small = T.Transport(**{**SEC.__dict__, "h_bed": 4e-3, "clearance": 0.0,
                           "settle_time_max": 0.05})
    aug = T.Auger(flute_length=5e-3)
    motion = chips.ToolMotion(0.0, 0.0, 120.0)
    world = T.build_world(P, small, aug, motion)
    assert world.cylinders[0, 5] < world.h_fill < world.packing_cylinders()[0, 5]
    bed = T.prepare(P, small, aug, motion, 1.63)
    # the whole column (at the insertion's ~0.36 solid fraction, ~0.6 settled) overfills the
    # bed: trimmed to h_bed, it reaches within one chip diameter of it, and no chip overlaps
    # the borehole wall by more than the settled contacts' tolerance (the bounds the packing
    # test above asks of a default scene)
    assert bed.r.size >= 10
    assert small.h_bed - small.d_max <= bed.top <= small.h_bed
    wall = (np.hypot(bed.x[:, 0], bed.x[:, 1]) + bed.r - world.r_hole) / bed.r
    assert wall.max() <= P.overlap_tolerance
