"""Material table of the transducer (and the elastic solids ``rotary`` shares).

Two kinds of material:

* :class:`IsotropicMaterial` - linear isotropic elastic solid (rho, E, nu) with a structural
  loss factor eta (complex modulus E (1 + j eta)).
* :class:`PiezoMaterial` - a poled ceramic, 6 mm symmetry, poling along axis 3 (= z).
  Stored as the *stiffness* form c^E (6x6 Voigt, order 11, 22, 33, 23, 13, 12), e (3x6),
  eps^S (3x3), used by the FE, but **derived** from one consistent data sheet set
  (s^E, d, eps^T) so that the constants agree to round-off (DESIGN.md s3):

      c^E   = (s^E)^-1
      e     = d c^E
      eps^S = eps^T - d c^E d^T

  Losses follow DESIGN.md s3: c^E (1 + j/Qm), eps^S (1 - j tan d).

Built-in materials (``get_material(name)``):

* ``PZT-8`` - s^E, d, eps^T of DESIGN.md s3 (Berlincourt, Curran & Jaffe, "Piezoelectric and
  piezomagnetic materials", Physical Acoustics I-A, 1964; Morgan/Vernitron PZT-8 data sheet
  values as tabulated by Krueger and in Near, "Piezoelectric actuator technology", 1996).
* ``steel`` - rho 7850 kg/m^3, E 210 GPa, nu 0.29 (DESIGN.md s3).
* ``Ti-6Al-4V`` - rho 4430 kg/m^3, E 114 GPa, nu 0.34 (DESIGN.md s3; ASM Handbook vol. 2,
  "Properties and Selection: Nonferrous Alloys", Ti-6Al-4V annealed).
* ``Al-7075`` - rho 2810 kg/m^3, E 71.7 GPa, nu 0.33 (ASM Handbook vol. 2, 7075-T6).
* ``copper`` - rho 8940 kg/m^3, E 115 GPa, nu 0.31 (ASM Handbook vol. 2, C10100 OFE
  copper, annealed), used for the optional electrode shims.

The structural loss factor of the metals (1e-4 steel/titanium/aluminium, 2e-4 copper, i.e. a
material Q of 5000-10000) is a project assumption: the assembly Q is dominated by the ceramic's
Qm = 1000 and by joints that a 1D model does not see.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np

EPS0 = 8.8541878128e-12
"""Vacuum permittivity in F/m (CODATA 2018)."""

# Voigt index pairs (0-based) in the order 11, 22, 33, 23, 13, 12.
_VOIGT = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))
# Axisymmetric (r, theta, z, rz) picks Voigt components 11, 22, 33, 13 (r = 1, theta = 2, z = 3).
_AXISYM = (0, 1, 2, 4)


def _check_positive_definite(name: str, what: str, m: np.ndarray) -> None:
    """Refuse a matrix that is not symmetric positive definite (energy must be positive)."""
    m = np.asarray(m, dtype=float)
    if not np.all(np.isfinite(m)):
        raise ValueError(f"material {name!r}: {what} has non-finite entries; allowed: finite values")
    if not np.allclose(m, m.T, rtol=1e-9, atol=1e-12 * np.max(np.abs(m))):
        raise ValueError(f"material {name!r}: {what} is not symmetric; allowed: a symmetric matrix")
    w = np.linalg.eigvalsh(0.5 * (m + m.T))
    if w.min() <= 0.0:
        raise ValueError(
            f"material {name!r}: {what} is not positive definite (smallest eigenvalue "
            f"{w.min():.4g}); allowed: all eigenvalues > 0 (positive strain energy)")


@dataclass(frozen=True)
class IsotropicMaterial:
    """Isotropic linear elastic solid. SI: rho kg/m^3, E Pa; nu and loss_factor dimensionless."""

    name: str
    rho: float
    E: float
    nu: float
    loss_factor: float = 1e-4

    def __post_init__(self):
        for key, val in (("rho", self.rho), ("E", self.E), ("nu", self.nu),
                         ("loss_factor", self.loss_factor)):
            if not np.isfinite(val):
                raise ValueError(f"material {self.name!r}: {key} = {val}; allowed: a finite number")
        if self.rho <= 0:
            raise ValueError(f"material {self.name!r}: rho = {self.rho} kg/m^3: density must be "
                             f"positive; allowed: > 0")
        if self.E <= 0:
            raise ValueError(f"material {self.name!r}: E = {self.E} Pa: stiffness not positive "
                             f"definite; allowed: > 0")
        if not -1.0 < self.nu < 0.5:
            raise ValueError(f"material {self.name!r}: nu = {self.nu}: stiffness not positive "
                             f"definite; allowed: -1 < nu < 0.5")
        if not 0.0 <= self.loss_factor < 1.0:
            raise ValueError(f"material {self.name!r}: loss_factor = {self.loss_factor}; "
                             f"allowed: 0 <= loss_factor < 1")

    @property
    def G(self) -> float:
        """Shear modulus G = E / (2 (1 + nu)) in Pa."""
        return self.E / (2.0 * (1.0 + self.nu))

    def lame(self) -> tuple[float, float]:
        """Lame constants (lambda, mu) in Pa: lambda = E nu / ((1 + nu)(1 - 2 nu)), mu = G."""
        lam = self.E * self.nu / ((1.0 + self.nu) * (1.0 - 2.0 * self.nu))
        return lam, self.G

    @property
    def bar_velocity(self) -> float:
        """Thin-bar (Young's modulus) wave speed c = sqrt(E / rho) in m/s."""
        return float(np.sqrt(self.E / self.rho))

    def c_voigt(self) -> np.ndarray:
        """6x6 Voigt stiffness (order 11, 22, 33, 23, 13, 12; engineering shear strains), Pa."""
        lam, mu = self.lame()
        c = np.zeros((6, 6))
        c[:3, :3] = lam
        c[np.arange(3), np.arange(3)] = lam + 2 * mu
        c[3, 3] = c[4, 4] = c[5, 5] = mu
        return c

    def c_voigt_axisym(self) -> np.ndarray:
        """4x4 axisymmetric stiffness for strains (S_rr, S_thth, S_zz, 2 S_rz), Pa."""
        return self.c_voigt()[np.ix_(_AXISYM, _AXISYM)]


@dataclass(frozen=True)
class PiezoMaterial:
    """Poled piezoceramic (6 mm, poling along 3 = z) in the stiffness form used by the FE.

    cE: 6x6 Voigt c^E (Pa), e: 3x6 (C/m^2), epsS: 3x3 (F/m). Build it with
    :meth:`from_compliance` from a data-sheet set so the constants stay consistent.
    """

    name: str
    rho: float
    cE: np.ndarray = field(repr=False)
    e: np.ndarray = field(repr=False)
    epsS: np.ndarray = field(repr=False)
    Qm: float = 1000.0
    tan_delta: float = 0.004

    def __post_init__(self):
        if not (np.isfinite(self.rho) and self.rho > 0):
            raise ValueError(f"material {self.name!r}: rho = {self.rho} kg/m^3: density must be "
                             f"positive; allowed: > 0")
        cE = np.array(self.cE, dtype=float)
        e = np.array(self.e, dtype=float)
        epsS = np.array(self.epsS, dtype=float)
        if cE.shape != (6, 6) or e.shape != (3, 6) or epsS.shape != (3, 3):
            raise ValueError(f"material {self.name!r}: shapes cE {cE.shape}, e {e.shape}, "
                             f"epsS {epsS.shape}; allowed: (6, 6), (3, 6), (3, 3)")
        _check_positive_definite(self.name, "stiffness c^E", cE)
        _check_positive_definite(self.name, "permittivity eps^S", epsS)
        if not np.all(np.isfinite(e)):
            raise ValueError(f"material {self.name!r}: e has non-finite entries; allowed: finite")
        if not (np.isfinite(self.Qm) and self.Qm > 0):
            raise ValueError(f"material {self.name!r}: Qm = {self.Qm}; allowed: > 0")
        if not (np.isfinite(self.tan_delta) and 0 <= self.tan_delta < 1):
            raise ValueError(f"material {self.name!r}: tan_delta = {self.tan_delta}; "
                             f"allowed: 0 <= tan_delta < 1")
        for k, v in (("cE", cE), ("e", e), ("epsS", epsS)):
            v.setflags(write=False)
            object.__setattr__(self, k, v)

    # ---- construction from the data-sheet (compliance) set -------------------------------
    @classmethod
    def from_compliance(cls, name: str, *, rho: float, s11E: float, s12E: float, s13E: float,
                        s33E: float, s44E: float, d31: float, d33: float, d15: float,
                        eps11T: float, eps33T: float, Qm: float = 1000.0,
                        tan_delta: float = 0.004, s66E: float | None = None) -> "PiezoMaterial":
        """Derive (c^E, e, eps^S) from s^E (m^2/N), d (C/N), eps^T (F/m).

        c^E = (s^E)^-1, e = d c^E, eps^S = eps^T - d c^E d^T (IEEE Std 176-1987, eqs. 12-16).
        s66E defaults to 2 (s11E - s12E) (transverse isotropy).
        """
        if s66E is None:
            s66E = 2.0 * (s11E - s12E)
        sE = np.zeros((6, 6))
        sE[0, 0] = sE[1, 1] = s11E
        sE[0, 1] = sE[1, 0] = s12E
        sE[0, 2] = sE[2, 0] = sE[1, 2] = sE[2, 1] = s13E
        sE[2, 2] = s33E
        sE[3, 3] = sE[4, 4] = s44E
        sE[5, 5] = s66E
        _check_positive_definite(name, "compliance s^E", sE)
        d = np.zeros((3, 6))
        d[2, 0] = d[2, 1] = d31
        d[2, 2] = d33
        d[0, 4] = d[1, 3] = d15
        epsT = np.diag([eps11T, eps11T, eps33T])
        _check_positive_definite(name, "permittivity eps^T", epsT)
        cE = np.linalg.inv(sE)
        cE = 0.5 * (cE + cE.T)
        e = d @ cE
        epsS = epsT - d @ cE @ d.T
        return cls(name=name, rho=rho, cE=cE, e=e, epsS=epsS, Qm=Qm, tan_delta=tan_delta)

    # ---- derived data-sheet constants ----------------------------------------------------
    @property
    def sE(self) -> np.ndarray:
        """Compliance s^E = (c^E)^-1 (m^2/N)."""
        return np.linalg.inv(self.cE)

    @property
    def d(self) -> np.ndarray:
        """Charge constants d = e s^E (C/N)."""
        return self.e @ self.sE

    @property
    def epsT(self) -> np.ndarray:
        """Free permittivity eps^T = eps^S + d c^E d^T = eps^S + e s^E e^T (F/m)."""
        return self.epsS + self.e @ self.sE @ self.e.T

    @property
    def s33E(self) -> float:
        return float(self.sE[2, 2])

    @property
    def d33(self) -> float:
        return float(self.d[2, 2])

    @property
    def d31(self) -> float:
        return float(self.d[2, 0])

    @property
    def epsT33(self) -> float:
        return float(self.epsT[2, 2])

    @property
    def epsS33(self) -> float:
        return float(self.epsS[2, 2])

    @property
    def k33_2(self) -> float:
        """Squared length-extensional coupling k33^2 = d33^2 / (s33^E eps33^T) (IEEE 176)."""
        return self.d33 ** 2 / (self.s33E * self.epsT33)

    @property
    def s33D(self) -> float:
        """Open-circuit compliance of a 33 bar, s33^D = s33^E (1 - k33^2) (m^2/N)."""
        return self.s33E * (1.0 - self.k33_2)

    @property
    def g33(self) -> float:
        """Voltage constant g33 = d33 / eps33^T (V m/N)."""
        return self.d33 / self.epsT33

    @property
    def h33(self) -> float:
        """Rod (33-bar) piezoelectric constant h = g33 / s33^D (V/m = N/C); used by tm1d.

        This is the h of a slender bar with end electrodes (T1 = T2 = 0, D uniform), not the
        3D thickness-mode h33 = e33 / eps33^S (see :attr:`h33_thickness`).
        """
        return self.g33 / self.s33D

    @property
    def h33_thickness(self) -> float:
        """Laterally clamped (3D) h33 = e33 / eps33^S (V/m)."""
        return float(self.e[2, 2] / self.epsS[2, 2])

    @property
    def eps33_bar(self) -> float:
        """Clamped permittivity of the 33 bar, eps33^T (1 - k33^2) (F/m); 1/beta of tm1d."""
        return self.epsT33 * (1.0 - self.k33_2)

    @property
    def cD33_bar(self) -> float:
        """Open-circuit bar modulus 1 / s33^D (Pa)."""
        return 1.0 / self.s33D

    @property
    def vD(self) -> float:
        """Open-circuit 33-bar wave speed v^D = 1 / sqrt(rho s33^D) (m/s)."""
        return float(1.0 / np.sqrt(self.rho * self.s33D))

    @property
    def vE(self) -> float:
        """Short-circuit 33-bar wave speed v^E = 1 / sqrt(rho s33^E) (m/s)."""
        return float(1.0 / np.sqrt(self.rho * self.s33E))

    def c_voigt_axisym(self) -> np.ndarray:
        """4x4 c^E for strains (S_rr, S_thth, S_zz, 2 S_rz), Pa (r = 1, theta = 2, z = 3)."""
        return self.cE[np.ix_(_AXISYM, _AXISYM)]

    def e_axisym(self) -> np.ndarray:
        """2x4 e for (E_r, E_z) x (S_rr, S_thth, S_zz, 2 S_rz), C/m^2."""
        return self.e[np.ix_((0, 2), _AXISYM)]

    def epsS_axisym(self) -> np.ndarray:
        """2x2 eps^S for (E_r, E_z), F/m."""
        return self.epsS[np.ix_((0, 2), (0, 2))]


Material = IsotropicMaterial | PiezoMaterial


@dataclass(frozen=True)
class InlineMaterial:
    """A material given in the config (``transducer.materials.<name>``), SI units.

    ``kind = "isotropic"`` needs rho, E, nu (loss_factor optional); ``kind = "piezo"`` needs
    rho, the compliances s11E..s44E, d31, d33, d15 and eps11T_rel, eps33T_rel (relative to
    eps0); Qm and tan_delta optional.
    """

    kind: str = field(default="isotropic", metadata={
        "choices": ("isotropic", "piezo"), "doc": "material model"})
    rho: float = field(default=7850.0, metadata={"unit": "kg/m^3", "doc": "density"})
    E: float | None = field(default=None, metadata={"unit": "Pa", "doc": "Young's modulus (isotropic)"})
    nu: float | None = field(default=None, metadata={"doc": "Poisson's ratio (isotropic)"})
    loss_factor: float = field(default=1e-4, metadata={
        "ge": 0.0, "lt": 1.0, "doc": "structural loss factor eta (isotropic)", "source": "assumption"})
    s11E: float | None = field(default=None, metadata={"unit": "m^2/N", "doc": "compliance s11^E"})
    s12E: float | None = field(default=None, metadata={"unit": "m^2/N", "doc": "compliance s12^E"})
    s13E: float | None = field(default=None, metadata={"unit": "m^2/N", "doc": "compliance s13^E"})
    s33E: float | None = field(default=None, metadata={"unit": "m^2/N", "doc": "compliance s33^E"})
    s44E: float | None = field(default=None, metadata={"unit": "m^2/N", "doc": "compliance s44^E"})
    d31: float | None = field(default=None, metadata={"unit": "C/N", "doc": "charge constant d31"})
    d33: float | None = field(default=None, metadata={"unit": "C/N", "doc": "charge constant d33"})
    d15: float | None = field(default=None, metadata={"unit": "C/N", "doc": "charge constant d15"})
    eps11T_rel: float | None = field(default=None, metadata={"doc": "eps11^T / eps0"})
    eps33T_rel: float | None = field(default=None, metadata={"doc": "eps33^T / eps0"})
    Qm: float = field(default=1000.0, metadata={"gt": 0.0, "doc": "mechanical quality factor (piezo)"})
    tan_delta: float = field(default=0.004, metadata={
        "ge": 0.0, "lt": 1.0, "doc": "dielectric loss tangent (piezo)"})

    _ISO = ("E", "nu")
    _PZ = ("s11E", "s12E", "s13E", "s33E", "s44E", "d31", "d33", "d15", "eps11T_rel", "eps33T_rel")

    def __post_init__(self):
        need = self._ISO if self.kind == "isotropic" else self._PZ
        if self.kind not in ("isotropic", "piezo"):
            raise ValueError(f"kind = {self.kind!r}: unknown material kind; allowed: isotropic, piezo")
        missing = [k for k in need if getattr(self, k) is None]
        if missing:
            raise ValueError(f"{missing[0]} = None: required for a {self.kind} material; "
                             f"allowed: a finite number (missing: {', '.join(missing)})")

    def build(self, name: str) -> Material:
        """The :class:`IsotropicMaterial` / :class:`PiezoMaterial` this entry describes."""
        if self.kind == "isotropic":
            return IsotropicMaterial(name, self.rho, self.E, self.nu, self.loss_factor)
        return PiezoMaterial.from_compliance(
            name, rho=self.rho, s11E=self.s11E, s12E=self.s12E, s13E=self.s13E,
            s33E=self.s33E, s44E=self.s44E, d31=self.d31, d33=self.d33, d15=self.d15,
            eps11T=self.eps11T_rel * EPS0, eps33T=self.eps33T_rel * EPS0,
            Qm=self.Qm, tan_delta=self.tan_delta)


def pzt8() -> PiezoMaterial:
    """PZT-8 from the consistent s^E, d, eps^T set of DESIGN.md s3."""
    return PiezoMaterial.from_compliance(
        "PZT-8", rho=7600.0,
        s11E=11.5e-12, s12E=-3.7e-12, s13E=-4.8e-12, s33E=13.5e-12, s44E=31.9e-12,
        d31=-97e-12, d33=225e-12, d15=330e-12,
        eps11T=1290 * EPS0, eps33T=1000 * EPS0, Qm=1000.0, tan_delta=0.004)


@functools.lru_cache(maxsize=None)
def _builtin(name: str) -> Material:
    if name == "PZT-8":
        return pzt8()
    table = {
        "steel": (7850.0, 210e9, 0.29, 1e-4),
        "Ti-6Al-4V": (4430.0, 114e9, 0.34, 1e-4),
        "Al-7075": (2810.0, 71.7e9, 0.33, 1e-4),
        "copper": (8940.0, 115e9, 0.31, 2e-4),
    }
    rho, E, nu, eta = table[name]
    return IsotropicMaterial(name, rho, E, nu, eta)


BUILTIN_NAMES = ("PZT-8", "steel", "Ti-6Al-4V", "Al-7075", "copper")


def get_material(name: str, inline: Mapping | None = None) -> Material:
    """Material by name: an inline entry (``InlineMaterial`` or a dict of its fields) wins
    over a built-in of the same name; otherwise one of :data:`BUILTIN_NAMES`."""
    if inline and name in inline:
        entry = inline[name]
        if isinstance(entry, Mapping):
            entry = InlineMaterial(**entry)
        if isinstance(entry, (IsotropicMaterial, PiezoMaterial)):
            return entry
        return entry.build(name)
    if name in BUILTIN_NAMES:
        return _builtin(name)
    known = list(BUILTIN_NAMES) + sorted(inline or ())
    raise ValueError(f"material = {name!r}: unknown material; allowed: {', '.join(known)}")
