"""The working mode sampled along the stack (tm1d mode_profile) against closed forms."""
import numpy as np
import pytest

import transducer as t
from transducer.geometry import Segment
from transducer.materials import get_material
from transducer.params import Layer, Params
from transducer.transfer_matrix import build_stack, mode_profile, mode_shape, working_mode


def test_uniform_bar_first_free_free_mode_is_a_cosine():
    """Free-free uniform bar at f_1 = c / 2L: u(z) = cos(pi z / L), u' = -(pi/L) sin(pi z/L),
    T = E u', one nodal plane at L / 2 (Graff 1975 s2.1). Unequal elements: the field is
    carried across element ends."""
    steel = get_material("steel")
    L, r = 0.25, 0.01
    cuts = [0.0, 0.031, 0.1, 0.177, L]
    segs = tuple(Segment("metal", "steel", a, b, 0.0, r, r) for a, b in zip(cuts, cuts[1:]))
    # a massless ceramic sliver at the tip only provides the electrical load vector
    st = build_stack(Params(), segments=segs + (Segment("piezo", "PZT-8", L, L + 1e-12, 0.0,
                                                        1e-7, 1e-7, "uniform", 1),))
    f1 = steel.bar_velocity / (2 * L)
    prof = mode_profile(st, mode_shape(st, f1), f1)
    z, u = prof.z_m, prof.u / prof.u[0]                 # normalised to the rear end
    inside = z <= L
    assert np.max(np.abs(u[inside] - np.cos(np.pi * z[inside] / L))) < 1e-6
    eps = prof.strain_per_tip[inside] / prof.u[0]
    assert np.max(np.abs(eps + np.pi / L * np.sin(np.pi * z[inside] / L))) < 1e-6 * np.pi / L
    T = prof.stress_per_tip[inside] / prof.u[0]
    assert np.max(np.abs(T + steel.E * np.pi / L * np.sin(np.pi * z[inside] / L))) \
        < 1e-6 * steel.E * np.pi / L
    assert prof.nodes_z_m == pytest.approx([L / 2], abs=1e-9)


def test_piezo_stress_vanishes_at_free_ends_and_force_is_continuous():
    """Free 33 rod of two rings at its short-circuit resonance: T = c^D u' - h D must be 0 at
    both free ends (no external force) and the axial force A T continuous across the ring
    interface; without the -h D term the ends would carry c^D u' != 0."""
    lay = Layer(kind="piezo", material="PZT-8", length=0.02, outer_diameter=0.01, rings=2)
    m = get_material("PZT-8")
    p = Params(layers=(lay,), target_frequency=m.vD / (2 * 0.04))
    st = build_stack(p)
    fr, _, _ = working_mode(st, p.target_frequency)
    prof = mode_profile(st, mode_shape(st, fr), fr)
    Tmax = np.max(np.abs(prof.stress_per_tip))
    assert abs(prof.stress_per_tip[0]) < 1e-8 * Tmax and abs(prof.stress_per_tip[-1]) < 1e-8 * Tmax
    n = prof.z_m.size // 2                              # element 0 ends at n - 1, element 1 starts at n
    assert prof.z_m[n - 1] == pytest.approx(prof.z_m[n])
    assert prof.stress_per_tip[n - 1] == pytest.approx(prof.stress_per_tip[n], rel=1e-9)
    assert abs(prof.strain_per_tip[0]) > 1.0             # the ends do strain (D term at work)
    assert prof.nodes_z_m == pytest.approx([0.02], abs=1e-9)   # symmetric rod: node mid-length


@pytest.fixture(scope="module")
def res():
    return t.solve(t.Params(), circuit_backend="analytic")


def test_result_carries_the_mode_and_it_matches_the_driven_amplitudes(res, tmp_path):
    # the one-mode shape scaled to the driven tip reproduces the driven rear amplitude (near f_r)
    assert abs(res.mode_profile_u[0]) * res.tip_amplitude_m == pytest.approx(res.rear_amplitude_m, rel=5e-3)
    assert res.mode_profile_u[-1] == pytest.approx(1.0)
    assert res.nodal_plane_z_m in res.nodal_planes_z_m
    # sections tile the stack: rear face to tip
    sec = np.reshape(res.section_z_m, (-1, 2))
    assert sec[0, 0] == 0.0 and sec[-1, 1] == pytest.approx(res.mode_profile_z_m[-1])
    assert np.allclose(sec[1:, 0], sec[:-1, 1])
    assert res.section_labels[0] == "back mass" and res.section_labels[-1] == "horn"
    assert res.electrode_z_m.size == 5                 # 4 rings: 5 electrode faces
    assert res.summary()["peak_stress_pa"] == pytest.approx(res.peak_stress_pa)
    back = t.Result.from_npz((res.to_npz(tmp_path / "r.npz"), tmp_path / "r.npz")[1])
    assert np.array_equal(back.mode_profile_stress_pa_per_m, res.mode_profile_stress_pa_per_m)
    assert back.section_labels == res.section_labels
    files = {f.name for f in res.export(tmp_path / "out")}
    assert {"transducer_mode_shape.png", "transducer_mode_shape.csv"} <= files
    data = np.loadtxt(tmp_path / "out" / "transducer_mode_shape.csv", delimiter=",", skiprows=1)
    assert data[-1, 2] == pytest.approx(res.tip_amplitude_m)
