"""Engine-level behaviour: time-step limits and refusal, watchdog, restart equivalence,
determinism, memory report, bad input."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

import chips
from chips.engine import BlowUpError
from chips.materials import Interaction, Material, pair_table
from chips.params import BoxSettle
from chips.timestep import rayleigh_time, time_step_limits

from chips_helpers import MAT, R, make_sim, plane

TINY = BoxSettle(nx=6, ny=5, nz=4, n_settle=400, n_dense=200)


def tiny(**kw):
    return chips.Params(scene=kw.pop("scene", "box_settle"),
                        box_settle=kw.pop("box_settle", TINY), **kw)


def _rayleigh_root(nu):
    """alpha = c_R / c_S, the root in (0, 1) of the Rayleigh equation (2 - a^2)^2 =
    4 sqrt(1 - a^2) sqrt(1 - kappa a^2), kappa = c_S^2 / c_P^2 = (1 - 2 nu) / (2 (1 - nu))
    (Achenbach 1973, Wave Propagation in Elastic Solids, s5.11)."""
    kappa = (1 - 2 * nu) / (2 * (1 - nu))
    return brentq(lambda a: (2 - a * a) ** 2 - 4 * math.sqrt(1 - a * a)
                  * math.sqrt(1 - kappa * a * a), 0.5, 1 - 1e-12)


@pytest.mark.parametrize("nu", [0.0, 0.15, 0.3, 0.45, 0.5])
def test_rayleigh_time_is_the_wave_crossing_time(nu):
    """T_R = pi R / c_R, c_R = alpha sqrt(G / rho) from the exact Rayleigh root; the fit
    0.1631 nu + 0.8766 (Li, Xu & Thornton 2005) is within 0.30 % of alpha on nu in [0, 0.5]
    (largest at the ends, tabulated on a 0.05 grid), so 0.35 % bounds it."""
    G = MAT.shear_modulus
    exact = math.pi * R / (_rayleigh_root(nu) * math.sqrt(G / MAT.density))
    assert rayleigh_time(R, MAT.density, G, nu) == pytest.approx(exact, rel=3.5e-3)
    # T_R grows linearly with R and with sqrt(rho / G)
    assert rayleigh_time(2 * R, 4 * MAT.density, G, nu) == pytest.approx(
        4 * rayleigh_time(R, MAT.density, G, nu), rel=1e-14)


def test_rayleigh_time_min_over_particles():
    G = MAT.shear_modulus
    soft = Material(density=2700.0, youngs_modulus=1e6, poisson_ratio=0.3)
    mats = [MAT, soft]
    tab = pair_table(mats, {(0, 0): Interaction(), (0, 1): Interaction(), (1, 1): Interaction()})
    r = np.array([R, 0.1 * R, R])
    mat = np.array([0, 1, 1])
    m = np.array([mats[k].density for k in mat]) * 4 / 3 * np.pi * r ** 3
    lim = time_step_limits(r, m, mat, mats, tab, [0], 1.0, 10.0)
    # the stiff material's large sphere vs the soft material's SMALL sphere: the min wins
    expect = min(rayleigh_time(R, MAT.density, G, 0.3),
                 rayleigh_time(0.1 * R, soft.density, soft.shear_modulus, 0.3))
    assert lim["rayleigh_dt_s"] == pytest.approx(expect, rel=1e-14)
    assert lim["limit_dt_s"] == min(lim["rayleigh_dt_s"], lim["hertz_dt_s"])


def test_dt_beyond_limit_refused_with_limit_printed():
    with pytest.raises(ValueError, match=r"exceeds the stable limit [0-9.e-]+ s"):
        chips.solve(tiny(dt_fraction=3.0))


def test_unsafe_dt_blow_up_caught_by_watchdog():
    with pytest.raises(BlowUpError) as ei:
        chips.solve(tiny(dt_fraction=6.0, unsafe_dt=True,
                         box_settle=BoxSettle(nx=5, ny=5, nz=4, n_settle=5000, n_dense=0)))
    assert 0 < ei.value.step < 5000
    assert "step" in str(ei.value) and ei.value.reason


def test_watchdog_catches_nan():
    sim = make_sim([[0, 0, 0]], dt=1e-7)
    sim.v[0, 0] = np.nan
    with pytest.raises(BlowUpError, match="not finite"):
        sim.run(200)


# two threads: long enough for the bed to touch (the floor from ~8,000 steps, pairs from ~9,000;
# checkpoint at 10,000), where the steps run as one parallel region with forces
# (chips.kernels.forces.step_forces)
TOUCHING = BoxSettle(nx=6, ny=5, nz=4, n_settle=10000, n_dense=2000)


@pytest.mark.parametrize("threads, box, every", [(1, TINY, 300), (2, TOUCHING, 10000)])
def test_restart_equals_continuous(tmp_path, threads, box, every):
    """Bitwise, on one thread and on two."""
    cont = chips.solve(tiny(threads=threads, box_settle=box))
    part = chips.solve(tiny(threads=threads, box_settle=box, output_dir=str(tmp_path),
                            checkpoint_interval=every))
    res = chips.resume(tmp_path / "chips_checkpoint.npz")
    for a in ("x_m", "v_m_s", "w_rad_s", "series_ke_j", "series_t_s"):
        np.testing.assert_array_equal(getattr(res, a), getattr(cont, a))
    steps = box.n_settle + box.n_dense
    assert res.summary()["steps"] == cont.summary()["steps"] == steps
    if threads == 2:
        assert cont.summary()["contacts"] > 0
    np.testing.assert_array_equal(part.x_m, cont.x_m)


@pytest.mark.parametrize("threads", [1, 2])
def test_determinism(threads):
    a = chips.solve(tiny(threads=threads))
    b = chips.solve(tiny(threads=threads))
    np.testing.assert_array_equal(a.x_m, b.x_m)
    np.testing.assert_array_equal(a.w_rad_s, b.w_rad_s)


def test_one_and_two_threads_same_physics():
    """Half list (1 thread) and full list (2 threads) differ only by summation order."""
    a = chips.solve(tiny(threads=1))
    b = chips.solve(tiny(threads=2))
    np.testing.assert_allclose(a.x_m, b.x_m, rtol=0, atol=1e-9)


def test_memory_per_particle_reported():
    s = chips.solve(chips.Params(scene="box_settle", box_settle=BoxSettle(nx=20, ny=16, nz=8, n_settle=200,
                                                      n_dense=0))).summary()
    # at least positions, velocities, spins, forces, torques (15 float64); at most 1 KiB
    assert 15 * 8 <= s["memory_bytes_per_particle"] <= 1024
    for k in ("n_particles", "steps", "dt_s", "rayleigh_dt_s", "hertz_dt_s",
              "particle_steps_per_s", "bed_height_m", "kinetic_energy_j", "threads",
              "threading_layer"):
        assert k in s


def test_result_roundtrip(tmp_path):
    r = chips.solve(tiny(box_settle=BoxSettle(nx=3, ny=3, nz=2, n_settle=50, n_dense=50)))
    r.to_npz(tmp_path / "r.npz")
    q = chips.Result.from_npz(tmp_path / "r.npz")
    np.testing.assert_array_equal(q.x_m, r.x_m)
    assert q.summary() == r.summary()
    files = r.export(tmp_path / "exp")
    assert all(f.exists() for f in files)


# ------------------------------------------------------------------ bad input
def test_bad_overlap():
    with pytest.raises(ValueError, match="overlap"):
        make_sim([[0, 0, 0], [1.9 * R, 0, 0]])


def test_bad_outside_domain():
    with pytest.raises(ValueError, match="outside the domain"):
        make_sim([[0, 0, 0], [5 * R, 0, 0]], domain=(np.full(3, -2 * R), np.full(3, 2 * R)))
    with pytest.raises(ValueError, match="plane"):
        make_sim([[0, 0, 0.5 * R]], planes=[plane((0, 0, 0), (0, 0, 1))])


def test_bad_negative_radius():
    with pytest.raises(ValueError, match=r"radius\[1\] = -"):
        make_sim([[0, 0, 0], [5 * R, 0, 0]], radius=[R, -R])


@pytest.mark.parametrize("kw, key", [
    ({"dt_fraction": -0.1}, "dt_fraction"),
    ({"contact": None}, "rolling"),
    ({"skin": 0.0}, "skin"),
])
def test_bad_params(kw, key):
    if "contact" in kw:
        with pytest.raises(ValueError, match=key):
            chips.params.Contact(rolling="spin")
        return
    with pytest.raises(ValueError, match=key):
        chips.Params(**kw)


def test_bad_lattice_and_material():
    with pytest.raises(ValueError, match="spacing"):
        BoxSettle(spacing=0.5e-3)
    with pytest.raises(ValueError, match="poisson_ratio"):
        Material(poisson_ratio=0.5)
    with pytest.raises(ValueError, match="restitution"):
        Interaction(restitution=0.0)


def test_fused_and_split_integration_identical():
    """Observers force a synchronised (split) step; elsewhere the kicks are fused: the
    trajectory must not depend on where the observers sit."""
    a = chips.solve(tiny())
    b = chips.solve(tiny(series_interval=7, watchdog_interval=13))
    np.testing.assert_array_equal(a.x_m, b.x_m)
    np.testing.assert_array_equal(a.v_m_s, b.v_m_s)


def test_frames_and_pvd_written(tmp_path):
    import meshio
    chips.solve(tiny(output_dir=str(tmp_path), frame_interval=200,
                     box_settle=BoxSettle(nx=3, ny=3, nz=2, n_settle=200, n_dense=200)))
    pvd = (tmp_path / "frames" / "frames.pvd").read_text()
    assert pvd.count("<DataSet") == 2
    m = meshio.read(tmp_path / "frames" / "frame_000000400.vtu")
    assert m.points.shape == (18, 3)
    np.testing.assert_allclose(m.point_data["radius"], TINY.radius)
    for k in ("velocity", "angular_velocity", "force", "id"):
        assert k in m.point_data


def test_progress_callback_called():
    calls = []
    chips.solve(tiny(box_settle=BoxSettle(nx=3, ny=3, nz=2, n_settle=100, n_dense=100)),
                progress=lambda f, msg: calls.append((f, msg)))
    assert calls and calls[-1][0] == pytest.approx(1.0)
    assert "particle-steps/s" in calls[-1][1]
    assert all(0.0 <= f <= 1.0 for f, _ in calls)
