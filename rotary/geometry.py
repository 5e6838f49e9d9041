"""Geometry of the V-coupled oscillator (shared by the beam and fe3d fidelities).

Plane of the V: coordinates (t, n). ``n`` is the transducer axis, pointing from the
transducer's rear face toward the rotor; ``t`` is the rotor's tangential (drive) direction at the
contact. Leg 1 runs from the tip down to its root on the +t side,
leg 2 on the -t side, each at the half-angle alpha from the axis:

    root_i = -L_i (s_i sin(alpha), cos(alpha)),   s_1 = +1, s_2 = -1

(unit vector from root to tip e_i = (s_i sin(alpha), cos(alpha))). The roots sit on the base
block, which moves with the transducer's rear face along +n. The third coordinate (``z`` in the
3D model) is the leg thickness direction, normal to the plane of the V.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class VGeometry:
    """Legs of the V (SI): lengths measured along each leg's centre line from root to tip."""

    leg_length_1: float
    leg_length_2: float
    half_angle_rad: float
    width: float        # in-plane leg width (perpendicular to the leg, in the plane of the V)
    thickness: float    # out-of-plane leg thickness

    def unit(self, leg: int) -> np.ndarray:
        """Unit vector from the root of leg ``leg`` (1 or 2) to the tip, (t, n)."""
        s = 1.0 if leg == 1 else -1.0
        return np.array([s * math.sin(self.half_angle_rad), math.cos(self.half_angle_rad)])

    def root(self, leg: int) -> np.ndarray:
        """Root point (centre line) of leg ``leg``, (t, n); the tip is at the origin."""
        L = self.leg_length_1 if leg == 1 else self.leg_length_2
        return -L * self.unit(leg)

    @property
    def contact_offset(self) -> float:
        """Distance along +n from the centre-line joint to the outer tip corner (the contact):
        w / (2 sin alpha)."""
        return self.width / (2.0 * math.sin(self.half_angle_rad))

    @property
    def area(self) -> float:
        return self.width * self.thickness

    @property
    def second_moment_in_plane(self) -> float:
        """I for bending in the plane of the V (width is the bending depth): t w^3 / 12."""
        return self.thickness * self.width ** 3 / 12.0
