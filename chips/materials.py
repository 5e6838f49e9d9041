"""Contact-pair properties and their mixing - one rule for particle-particle and particle-wall.

Effective moduli (LIGGGHTS `Yeff`, `Geff`; Hertz 1882, Mindlin 1949; Di Renzo & Di Maio 2004,
Chem. Eng. Sci. 59:525, eqs. 3-4):

    1/E* = (1 - nu_1^2)/E_1 + (1 - nu_2^2)/E_2
    1/G* = 2 (2 - nu_1)(1 + nu_1)/E_1 + 2 (2 - nu_2)(1 + nu_2)/E_2

Damping constant from the restitution coefficient e (LIGGGHTS `betaeff`, Tsuji et al. 1992,
Powder Technol. 71:239 in the form of the Hertz-Mindlin model of EDEM/LIGGGHTS):

    beta = ln(e) / sqrt(ln(e)^2 + pi^2)

With the dashpot gamma_n = -2 sqrt(5/6) beta sqrt(S_n m*), S_n = 2 E* sqrt(R* delta) (see
`kernels.contact.hertz`) a Hertz collision restitutes exactly e, independently of the impact
velocity (the dimensionless equation x'' = -x^1.5 - sqrt(5)|beta| x^0.25 x' has one parameter);
tests/chips/test_contact.py checks this.

Friction (`mu`, Coulomb cap of the `history` model) and rolling friction (`mu_r`, `epsd2`/`cdt`)
are properties of the pair, given per pair in the config (LIGGGHTS `peratomtypepair`).

The pair table is a (n_materials, n_materials, N_PAIR) float64 array; walls carry a material
index into the same table, so a wall contact mixes exactly as a particle contact does.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rpud.fields import check, param

# columns of the pair table
P_ESTAR = 0  #: effective Young's modulus E* (Pa)
P_GSTAR = 1  #: effective shear modulus G* (Pa)
P_BETA = 2  #: damping constant beta (negative; 0 for e = 1)
P_MU = 3  #: sliding friction coefficient
P_MUR = 4  #: rolling friction coefficient
N_PAIR = 5


@dataclass(frozen=True)
class Material:
    """Elastic solid of a particle or a wall."""

    density: float = param(2900.0, "kg/m^3", "density", "DESIGN.md s6", gt=0.0, le=30000.0)
    youngs_modulus: float = param(2.6e7, "Pa", "Young's modulus E (chips: E = 2 G (1 + nu) with "
                                  "the reduced G = 1e7 Pa)", "DESIGN.md s6", gt=0.0, le=1e13)
    poisson_ratio: float = param(0.3, "1", "Poisson ratio", "DESIGN.md s6", gt=-1.0, lt=0.5)

    def __post_init__(self):
        check(self)

    @property
    def shear_modulus(self) -> float:
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))


@dataclass(frozen=True)
class Interaction:
    """Properties of a contact pair (restitution, friction, rolling friction)."""

    restitution: float = param(0.5, "1", "normal coefficient of restitution e", "DESIGN.md s6",
                               gt=0.0, le=1.0)
    friction: float = param(0.6, "1", "sliding (static) friction coefficient mu_s",
                            "DESIGN.md s6", ge=0.0, le=10.0)
    rolling_friction: float = param(0.1, "1", "rolling friction coefficient mu_r",
                                    "DESIGN.md s6", ge=0.0, le=10.0)

    def __post_init__(self):
        check(self)


def effective_youngs_modulus(m1: Material, m2: Material) -> float:
    """E* of a Hertz contact (module docstring)."""
    return 1.0 / ((1.0 - m1.poisson_ratio ** 2) / m1.youngs_modulus
                  + (1.0 - m2.poisson_ratio ** 2) / m2.youngs_modulus)


def effective_shear_modulus(m1: Material, m2: Material) -> float:
    """G* of a Mindlin contact (module docstring)."""
    def c(m):
        return 2.0 * (2.0 - m.poisson_ratio) * (1.0 + m.poisson_ratio) / m.youngs_modulus
    return 1.0 / (c(m1) + c(m2))


def damping_beta(restitution: float) -> float:
    """beta = ln e / sqrt(ln^2 e + pi^2) (module docstring); 0 for e = 1."""
    le = np.log(restitution)
    return float(le / np.sqrt(le * le + np.pi ** 2))


def pair_table(materials: list[Material], interactions: dict[tuple[int, int], Interaction]
               ) -> np.ndarray:
    """Build the (n, n, N_PAIR) table. `interactions[(a, b)]` for a <= b; every pair that can
    meet must be given (a missing pair is an error, not a silent default)."""
    n = len(materials)
    tab = np.full((n, n, N_PAIR), np.nan)
    for (a, b), it in interactions.items():
        for i, j in ((a, b), (b, a)):
            tab[i, j, P_ESTAR] = effective_youngs_modulus(materials[i], materials[j])
            tab[i, j, P_GSTAR] = effective_shear_modulus(materials[i], materials[j])
            tab[i, j, P_BETA] = damping_beta(it.restitution)
            tab[i, j, P_MU] = it.friction
            tab[i, j, P_MUR] = it.rolling_friction
    return tab
