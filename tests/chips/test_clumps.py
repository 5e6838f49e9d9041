"""Clump volume moments against closed-form limits and Monte-Carlo volume integrals.

Monte-Carlo oracle: N points uniform in the bounding box B of the union; for any integrand f,
int_U f dV = |B| E[1_U f] with standard error |B| std(1_U f) / sqrt(N). Every moment (V, the
3 first and 6 second moments) must agree within 4.5 standard errors (a fixed seed keeps the
test deterministic; 4.5 sigma keeps the chance that a correct code fails with another seed
below 1e-4 over the ten components).
"""
import math

import numpy as np
import pytest

from chips import clumps as C

N_MC = 1_500_000


def mc_moments(centres, radii, n=N_MC, seed=0):
    c = np.asarray(centres, float)
    r = np.asarray(radii, float)
    lo = (c - r[:, None]).min(0)
    hi = (c + r[:, None]).max(0)
    vb = np.prod(hi - lo)
    x = lo + (hi - lo) * np.random.default_rng(seed).random((n, 3))
    inside = np.zeros(n, bool)
    for ci, ri in zip(c, r):
        inside |= ((x - ci) ** 2).sum(1) <= ri * ri
    f = [inside.astype(float)]
    f += [inside * x[:, k] for k in range(3)]
    f += [inside * x[:, a] * x[:, b] for a in range(3) for b in range(a, 3)]
    f = np.array(f)
    return vb * f.mean(1), vb * f.std(1) / math.sqrt(n)


def flat(m: C.Moments):
    q = [m.second[a, b] for a in range(3) for b in range(a, 3)]
    return np.array([m.volume, *m.first, *q])


@pytest.mark.parametrize("shape, spacing", [("line", 1.0), ("line", 0.6), ("line", 1.9),
                                            ("triangle", 1.9),   # no triple region
                                            ("triangle", 1.2),   # triple region, quadrature
                                            ("triangle", 0.4)])  # triple = contained lens
def test_union_moments_against_monte_carlo(shape, spacing):
    c = C.shape_centres(shape, 1.0, spacing) + np.array([0.3, -0.2, 0.1])  # off-origin
    r = np.ones(3)
    exact = flat(C.union_moments(c, r))
    mc, se = mc_moments(c, r)
    z = np.abs(exact - mc) / np.maximum(se, 1e-300)
    assert np.all(z < 4.5), (z, exact, mc)


def test_unequal_radii_lens_against_monte_carlo():
    c = np.array([[0.0, 0.0, 0.0], [1.1, 0.2, 0.0], [0.4, 1.2, 0.3]])
    r = np.array([1.0, 0.6, 0.8])
    exact = flat(C.union_moments(c, r))
    mc, se = mc_moments(c, r)
    assert np.all(np.abs(exact - mc) < 4.5 * se)


def test_sphere_limits_closed_form():
    """Coincident spheres -> one ball: V = 4/3 pi R^3, I = 2/5 m R^2 (exact paths:
    contained lens and inclusion-exclusion)."""
    c = np.zeros((3, 3))
    c[1, 0] = 1e-9
    c[2, 1] = 1e-9
    p = C.clump_properties(c, np.ones(3), 1.0)
    assert p.volume == pytest.approx(4 / 3 * math.pi, rel=1e-8)
    assert np.allclose(p.principal_moments, 0.4 * p.mass, rtol=1e-7)


def test_triple_quadrature_continuity_at_contained_limit():
    """The quadrature branch and the exact branch meet: the triple region of a triangle clump
    is a proper lens intersection for spacing just above the containment limit; the clump
    volume must be continuous across it and against the touching limit (spacing -> sqrt(3):
    triple region vanishes)."""
    v = [C.union_moments(C.shape_centres("triangle", 1.0, s), np.ones(3)).volume
         for s in (math.sqrt(3) - 1e-6, math.sqrt(3) + 1e-6)]
    assert abs(v[0] - v[1]) < 1e-6 * v[0]
    # exact two-sphere lens volume: pi (4R + d)(2R - d)^2 / 12
    d = 1.8
    lens = C.lens_moments([0, 0, 0], 1.0, [d, 0, 0], 1.0).volume
    assert lens == pytest.approx(math.pi * (4 + d) * (2 - d) ** 2 / 12, rel=1e-13)


@pytest.mark.parametrize("shape", ["line", "triangle"])
def test_three_sphere_clump_equivalent_volume_and_frame(shape):
    d_eq = 0.5e-3
    p = C.three_sphere_clump(d_eq, shape, spacing=1.0, density=2900.0)
    assert p.volume == pytest.approx(math.pi * d_eq ** 3 / 6, rel=1e-9)
    assert p.mass == pytest.approx(2900.0 * math.pi * d_eq ** 3 / 6, rel=1e-9)
    # body frame: inertia diagonal, offsets reproduce the sphere positions, com at the origin
    i_body = p.axes.T @ p.inertia @ p.axes
    assert np.allclose(i_body, np.diag(p.principal_moments), atol=1e-12 * p.principal_moments.max())
    assert np.allclose(p.offsets.mean(0), 0.0, atol=1e-15)  # symmetric shapes: com at centroid
    assert np.linalg.det(p.axes) == pytest.approx(1.0)
    # naive sum-of-spheres overestimates the mass (overlap counted twice)
    assert p.naive_error["mass"] > 0.0
    if shape == "line":  # axisymmetric about x: two equal principal moments
        assert p.principal_moments[1] == pytest.approx(p.principal_moments[2], rel=1e-10)
    else:  # planar symmetric: I3 = I1 + I2 (perpendicular-axis theorem does NOT hold for 3-D
        # bodies; instead the two in-plane moments are equal for the equilateral triangle)
        assert p.principal_moments[0] == pytest.approx(p.principal_moments[1], rel=1e-8)


def test_scaled_equals_direct():
    a = C.three_sphere_clump(0.3e-3, "triangle", 1.5)
    b = C.three_sphere_clump(0.8e-3, "triangle", 1.5)
    s = a.scaled(0.8e-3)
    assert s.mass == pytest.approx(b.mass, rel=1e-12)
    assert np.allclose(s.principal_moments, b.principal_moments, rtol=1e-9)
    assert np.allclose(np.abs(s.offsets), np.abs(b.offsets), rtol=1e-9, atol=1e-15)
    assert s.d_eq == pytest.approx(0.8e-3, rel=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="spacing"):
        C.shape_centres("line", 1.0, 2.5)
    with pytest.raises(ValueError, match="shape"):
        C.shape_centres("star", 1.0, 1.0)
    with pytest.raises(ValueError, match="d_eq"):
        C.three_sphere_clump(-1.0)
