"""fe2d failure points: too coarse a mesh is flagged, a far target and a singular electrode
set-up are refused with errors that name the key, bad FE options are refused."""
import pytest

from transducer.fe_params import FEOptions
from transducer.fe2d import solve_fe2d
from transducer.geometry import Segment
from transducer.mesh import build_mesh, electrode_faces
from transducer.params import Layer, Params, reference_layers


def test_default_mesh_not_flagged():
    assert solve_fe2d(Params(fidelity="fe2d", fe=FEOptions(mesh_size=5e-3))).warnings == ()


def test_coarse_mesh_flagged_not_silent():
    out = solve_fe2d(Params(fidelity="fe2d", fe=FEOptions(mesh_size=0.05, element_order=1,
                                                          grading=1.0)))
    assert any("mesh too coarse" in w for w in out.warnings)


def test_far_target_refused():
    with pytest.raises(ValueError, match=r"target_frequency = 3000 Hz: no longitudinal mode"):
        solve_fe2d(Params(fidelity="fe2d", target_frequency=3000.0,
                          fe=FEOptions(mesh_size=5e-3)))


@pytest.mark.parametrize("rings", [1, 3])
def test_odd_ring_count_between_metal_is_shorted(rings):
    lay = list(reference_layers())
    lay[1] = Layer(kind="piezo", material="PZT-8", length=0.005, outer_diameter=0.025,
                   inner_diameter=0.010, rings=rings, poling=1)
    with pytest.raises(ValueError, match="shorted"):
        solve_fe2d(Params(layers=tuple(lay), fidelity="fe2d", fe=FEOptions(mesh_size=5e-3)))


def test_no_ceramic_refused():
    segs = [Segment("metal", "steel", 0.0, 0.1, 0.0, 0.01, 0.01)]
    with pytest.raises(ValueError, match="no piezo ring"):
        electrode_faces(segs)
    with pytest.raises(ValueError, match="no piezo ring"):
        build_mesh(segs, 5e-3)


def test_gapped_segments_refused():
    segs = [Segment("piezo", "PZT-8", 0.0, 0.01, 0.0, 0.01, 0.01, poling=1),
            Segment("piezo", "PZT-8", 0.02, 0.03, 0.0, 0.01, 0.01, poling=-1)]
    with pytest.raises(ValueError, match=r"segments\[1\]\.z0"):
        build_mesh(segs, 5e-3)


@pytest.mark.parametrize("kw, key", [({"element_order": 3}, "element_order"),
                                     ({"mesh_size": 0.0}, "mesh_size"),
                                     ({"grading": 1.5}, "grading"),
                                     ({"harmonic_method": "fast"}, "harmonic_method")])
def test_bad_fe_options_refused(kw, key):
    with pytest.raises(ValueError, match=key):
        FEOptions(**kw)
