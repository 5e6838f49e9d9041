"""Elastic systems conserve energy to the integrator's order (velocity Verlet: error ~ dt^2)."""
import math

import numpy as np

from chips.materials import effective_youngs_modulus

from chips_helpers import MAT, R, make_sim, plane

G = 9.81


def _max_energy_error(dt):
    """Sphere bouncing elastically (e = 1, mu = 0, no gravity) between two planes 0.1 mm
    apart, three impacts: max |E(t) - E(0)| / E(0), E = m v^2/2 + 8/15 E* sqrt(R) delta^2.5
    per wall contact (Hertz elastic energy, R* = R)."""
    es = effective_youngs_modulus(MAT, MAT)
    gap = 0.05e-3
    sim = make_sim([[0, 0, 0]], e=1.0, mu=0.0, dt=dt, v=[[0.1, 0.02, 0]],
                   planes=[plane((-R - gap, 0, 0), (1, 0, 0)), plane((R + gap, 0, 0), (-1, 0, 0))])
    m = sim.m[0]

    def energy():
        x = sim.x[0, 0]
        d = max(R - (x + R + gap), 0.0) + max(R - (R + gap - x), 0.0)
        return 0.5 * m * float(sim.v[0] @ sim.v[0]) + 8 / 15 * es * math.sqrt(R) * d ** 2.5

    e0 = energy()
    worst = 0.0
    while sim.time < 3.2e-3:
        sim.step()
        worst = max(worst, abs(energy() - e0))
    return worst / e0


def test_elastic_energy_second_order():
    e1 = _max_energy_error(4e-7)
    e2 = _max_energy_error(2e-7)
    assert e1 < 1e-2
    order = math.log2(e1 / e2)
    assert 1.8 < order < 2.3, (e1, e2, order)
