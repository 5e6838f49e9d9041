"""Scene `repose` (chips/scenes/repose.py): small DEM heaps of spheres and of rigid clumps give
sane fitted angles, every chip is accounted for, bad input names the key."""
import math

import numpy as np
import pytest

import chips
from chips.params import Repose
from chips.scenes import repose as R


def _heap_checks(out, n_per_chip):
    s, fit = out["summary"], out["fit"]
    assert s["settled"]
    # every inserted chip is in the heap (none lost, none duplicated)
    assert out["r"].size == n_per_chip * s["n_chips"] == s["n_spheres"]
    assert out["com"].shape == (s["n_chips"], 3)
    assert np.all(out["x"][:, 2] >= 0.9 * out["r"])       # nothing fell through the plate
    # a heap, not a layer: several chip diameters high, both flanks fitted
    d_chip = 2 * out["r"].mean() * (1.0 if n_per_chip == 1 else 1.3)
    assert fit.height_m > 2.5 * d_chip
    assert fit.n_left >= 4 and fit.n_right >= 4
    # the heap's overall slope (height over the radius holding 90 % of the chips) is at least
    # the fitted flank angle's order: a heap, not a flat spread with a bump
    rho = np.hypot(out["com"][:, 0], out["com"][:, 1])
    cone = math.degrees(math.atan(fit.height_m / np.quantile(rho, 0.9)))
    assert cone > 0.5 * fit.angle_deg
    return s, fit


def test_dem_heap_angle_is_sane():
    p = chips.Params(threads=1, seed=5)
    sec = Repose(n_chips=300, tube_radius=1.5e-3, lift_speed=0.03)
    out = R.pour(p, sec)
    s, fit = _heap_checks(out, 1)
    assert s["n_chips"] >= 200
    # The band is the measured scatter of this heap: the same pour with the packing seeds 1-10
    # gave 19.1 +- 1.9 deg (mean +- sample standard deviation; 16.9-23.0, seed 5: 17.06; issue
    # 14), and the band is mean +- 3 standard deviations - another packing, or a reordered
    # floating-point sum that changes the heap's chaotic history, stays inside it. Physics
    # bounds are looser here: the sliding limit atan(mu_s 0.6) = 31 deg lies above the band,
    # and the single-contact rolling limit atan(mu_r / 2) = 2.9 deg (mu_r 0.1, docs/
    # chips_transport.md s5.3) far below it (the heap stands on interlocked pockets).
    assert 13.4 < fit.angle_deg < 24.8
    assert fit.sigma_deg < 6.0


TINY = dict(n_chips=120, tube_radius=1.25e-3, lift_speed=0.04, gravity=39.24, v_stop=1e-2)


@pytest.fixture(scope="module")
def clump_tiny():
    """The tiny clump heap (one pour shared by two tests)."""
    p = chips.Params(threads=1, seed=7)
    sec = Repose(shape="clumps", **TINY)
    return p, sec, R.pour(p, sec)


def test_clump_heap_tiny(clump_tiny):
    """Rigid three-sphere clumps: a tiny heap (Froude-scaled: gravity x4, lift speed x2, the
    same lift Froude number as the defaults) settles with all chips on the plate, the
    mass of the bodies is the drawn chips' volume x density (union volume, not the sum of
    the spheres), and the angle lies in the band of this heap's measured scatter."""
    p, sec, out = clump_tiny
    s, fit = _heap_checks(out, 3)
    assert s["n_chips"] >= 100 and s["shape"] == "clumps"
    sim = out["sim"]
    d_eq = (6 * sim.bmass / (p.chip.density * math.pi)) ** (1 / 3)
    assert d_eq.min() >= sec.d_min * (1 - 1e-9) and d_eq.max() <= sec.d_max * (1 + 1e-9)
    # the three spheres of each clump overlap: their summed volume exceeds the chip's
    v_s = np.zeros(sim.nb)
    np.add.at(v_s, sim.owner_id, 4 / 3 * math.pi * sim.by_id("r") ** 3)
    assert np.all(v_s > 1.2 * math.pi / 6 * d_eq ** 3)
    # The band is the measured scatter of this heap on two machines (the kernels are fastmath
    # for the host CPU, so each machine pours its own chaotic history; issue 14, issue 18):
    # the machine of sessions 1-4 (AMD EPYC, CPU flags not recorded), packing seeds 1-4 and
    # 6-12: 18.6 +- 2.3 deg (mean +- sample sd, 13.2-21.1; seed 7: 19.9); an AMD EPYC with
    # AVX2 + FMA and no AVX-512 (session 6), seeds 1-12: 19.4 +- 6.1 deg (9.5-32.3, median
    # 19.8; seed 7: 32.3 with the fewest profile points, 4 per flank) - the same code
    # (06d18c5 and today's kernels give the same twelve angles there), the same centre, a
    # heavier tail from flanks fitted on 4-5 points. Pooled, 23 pours: 19.0 +- 4.6 deg, and
    # the band is mean +- 3 sd. The sliding limit of the test's largest friction, atan(0.8) =
    # 38.7 deg (plate), lies above it.
    assert 5.2 < fit.angle_deg < 32.8
    assert fit.left_deg > 0 and fit.right_deg > 0 and fit.sigma_deg < 8.0


def test_rough_base_is_fixed_and_covers_the_plate():
    """The glued layer: non-overlapping spheres resting on the plate, covering the asked area
    fraction of the base disk, clear of the tube wall; held fixed through the whole pour."""
    p = chips.Params(threads=1, seed=3)
    sec = Repose(n_chips=120, tube_radius=1.25e-3, lift_speed=0.04, gravity=39.24,
                 v_stop=1e-2, base_cover=0.35)
    out = R.pour(p, sec)
    xb, rb = out["x_base"], out["r_base"]
    rho = np.hypot(xb[:, 0], xb[:, 1])
    assert np.all(rho + rb <= 3 * sec.tube_radius * (1 + 1e-12))       # inside the disk
    assert np.all(np.abs(rho - sec.tube_radius) > rb)                 # clear of the tube
    assert np.allclose(xb[:, 2], rb)                                  # on the plate
    dd = np.linalg.norm(xb[:, None, :] - xb[None, :, :], axis=2) + np.eye(rb.size)
    assert np.all(dd > rb[:, None] + rb[None, :])                     # no overlap
    cover = np.sum(np.pi * rb ** 2) / (np.pi * (3 * sec.tube_radius) ** 2)
    assert 0.35 <= cover <= 0.35 + np.pi * rb.max() ** 2 / (np.pi * (3 * sec.tube_radius) ** 2)
    sim = out["sim"]
    assert np.array_equal(sim.by_id("x")[out["r"].size:], xb)          # never moved
    s = out["summary"]
    assert s["settled"] and s["n_base"] == rb.size and out["r"].size == s["n_chips"]
    assert s["base_top_m"] == pytest.approx(2 * rb.mean())
    assert out["fit"].n_left >= 4 and out["fit"].n_right >= 4


class _Kill(Exception):
    pass


@pytest.mark.parametrize("shape", ["spheres", "clumps"])
def test_pour_resumes_from_its_checkpoint_bit_for_bit(tmp_path, shape, request):
    """A pour killed in its collapse phase continues from its last checkpoint and ends bit for
    bit where the uninterrupted pour ends (restart equals continuous); the checkpoint of another
    pour (other friction) is not used; the checkpoint is gone when the pour is done."""
    from dataclasses import replace
    if shape == "clumps":
        p, sec, ref = request.getfixturevalue("clump_tiny")
    else:
        p = chips.Params(threads=1, seed=3)
        sec = Repose(base_cover=0.35, **TINY)
        ref = R.pour(p, sec)
    ck = tmp_path / "pour.npz"
    seen = []

    def kill(frac, msg):
        seen.append(msg)
        if msg.startswith("repose collapse") and sum(m.startswith("repose collapse")
                                                     for m in seen) == 2:
            raise _Kill

    with pytest.raises(_Kill):
        R.pour(p, sec, progress=kill, checkpoint=ck, checkpoint_interval=5000)
    assert ck.exists()
    # another pour (other rolling friction) does not take this checkpoint
    other = replace(p.chip_chip, rolling_friction=0.2)
    with pytest.raises(_Kill):
        R.pour(p, sec, other, progress=lambda f, m: (_ for _ in ()).throw(_Kill()),
               checkpoint=ck, checkpoint_interval=10 ** 9)
    res = R.pour(p, sec, checkpoint=ck, checkpoint_interval=5000)
    assert res["summary"]["resumed"] and not ref["summary"]["resumed"]
    assert np.array_equal(res["x"], ref["x"]) and np.array_equal(res["com"], ref["com"])
    assert res["summary"]["steps"] == ref["summary"]["steps"]
    assert res["fit"].angle_deg == ref["fit"].angle_deg
    assert not ck.exists()


def test_bad_input_names_the_key():
    with pytest.raises(ValueError, match="tube_radius"):
        Repose(tube_radius=0.3e-3)
    with pytest.raises(ValueError, match="d_max"):
        Repose(d_min=0.6e-3, d_max=0.5e-3)
    with pytest.raises(ValueError, match="shape = 'cubes'"):
        Repose(shape="cubes")
    with pytest.raises(ValueError, match="clump_shape"):
        Repose(clump_shape="tetrahedron")
    with pytest.raises(ValueError, match="clump_spacing"):
        Repose(clump_spacing=2.5)
    # a line clump of touching spheres is 1.04 d_eq from its centre to its far end: its
    # bounding sphere does not fit a tube of radius 1.02 d_max (> d_max, so the section
    # accepts it) - refused, naming the key
    sec = Repose(shape="clumps", clump_shape="line", clump_spacing=2.0, psd="mono",
                 d_max=0.6e-3, tube_radius=0.612e-3, n_chips=20)
    with pytest.raises(ValueError, match="tube_radius"):
        R.pour(chips.Params(threads=1), sec)


def test_stage_passes_a_checkpoint_in_its_output_folder(tmp_path, monkeypatch):
    """`rpud chips --scene repose` (chips.solve) checkpoints the pour into the run folder when
    checkpoint_interval > 0, and not at all without an output folder (the pour itself is
    tested bit for bit above)."""
    from chips import transport_stage as TS
    seen = []

    def fake_pour(params, sec, progress=None, checkpoint=None, checkpoint_interval=0):
        seen.append((checkpoint, checkpoint_interval))
        raise RuntimeError("stop here")

    monkeypatch.setattr(TS.RS, "pour", fake_pour)
    p = chips.Params(scene="repose", checkpoint_interval=777, output_dir=str(tmp_path))
    with pytest.raises(RuntimeError, match="stop here"):
        chips.solve(p)
    with pytest.raises(RuntimeError, match="stop here"):
        chips.solve(chips.Params(scene="repose", checkpoint_interval=777))
    assert seen == [(tmp_path / "chips_repose_checkpoint.npz", 777), (None, 0)]
