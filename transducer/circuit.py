"""BVD branch + drive simulated in ngspice through PySpice (analytic fallback).

Circuit (node names as in the netlist)::

    Vs (EMF, AC 1 / SIN(0 V f)) -- Rs -- [a -- Lser] -- term --+-- Vsense (0 V) -- dut -- X1 (BVD) -- 0
                                                               +-- [Lpar] -- 0

(a source resistance below 1 mOhm is raised to 1 mOhm, ngspice's floor).

``Lser`` exists for ``matching = "series"``, ``Lpar`` for ``matching = "parallel"``. The BVD
subcircuit is C0 in parallel with R1 - L1 - C1 (:mod:`transducer.bvd`). The AC sweep gives the
transducer impedance Z = V(term) / I(Vsense) and the source current; the transient drives
the EMF ``voltage_amplitude`` sin(2 pi f t) at resonance from rest.

ngspice is loaded as a shared library (PySpice ``ngspice-shared``). Debian's ``libngspice0``
ships ``libngspice.so.0`` only, which PySpice's default name ``libngspice.so`` does not find:
:func:`ngspice_library_path` points ``NGSPICE_LIBRARY_PATH`` at it before PySpice is imported.
One ngspice instance per process (``NgSpiceShared.new_instance()`` is reused). If the library
cannot be loaded, :func:`simulate` returns the analytic BVD network with
``backend = "analytic"`` and a warning explaining the fix.
"""
from __future__ import annotations

import ctypes.util
import glob
import logging
import os
from dataclasses import dataclass, field

import numpy as np

from .bvd import BVD, bvd_impedance

_CANDIDATES = (
    "/usr/lib/x86_64-linux-gnu/libngspice.so.0", "/usr/lib/aarch64-linux-gnu/libngspice.so.0",
    "/usr/lib/libngspice.so.0", "/usr/lib64/libngspice.so.0", "/usr/local/lib/libngspice.so",
    "/usr/lib/x86_64-linux-gnu/libngspice.so", "/usr/lib/libngspice.so",
)

_FIX = ("install ngspice's shared library (Debian/Ubuntu: `apt-get install libngspice0`) "
        "and, if it is not found, set NGSPICE_LIBRARY_PATH to the full path of "
        "libngspice.so.0 (Debian ships only the .so.0 name, PySpice looks for libngspice.so)")


def ngspice_library_path() -> str | None:
    """Full path of the ngspice shared library, or None. Honours NGSPICE_LIBRARY_PATH."""
    env = os.environ.get("NGSPICE_LIBRARY_PATH")
    if env:
        return env
    for c in _CANDIDATES:
        if os.path.exists(c):
            return c
    for c in sorted(glob.glob("/usr/lib/*/libngspice.so*")):
        return c
    name = ctypes.util.find_library("ngspice")
    return name


_NG = None          # the process's single NgSpiceShared instance
_NG_ERROR = None    # why loading failed (once failed, we do not retry)


def _ngspice():
    """The NgSpiceShared instance (created once) or raise RuntimeError with the fix."""
    global _NG, _NG_ERROR
    if _NG is not None:
        return _NG
    if _NG_ERROR is not None:
        raise RuntimeError(_NG_ERROR)
    path = ngspice_library_path()
    if path is None:
        _NG_ERROR = f"ngspice shared library not found; fix: {_FIX}"
        raise RuntimeError(_NG_ERROR)
    os.environ.setdefault("NGSPICE_LIBRARY_PATH", path)
    # PySpice warns "Unsupported Ngspice version" for any ngspice newer than it was tested
    # with (Debian 12 ships 39); the AC/transient analyses used here are unchanged since.
    logging.getLogger("PySpice.Spice.NgSpice.Shared").setLevel(logging.ERROR)
    try:
        from PySpice.Spice.NgSpice.Shared import NgSpiceShared
        NgSpiceShared.LIBRARY_PATH = os.environ["NGSPICE_LIBRARY_PATH"]
        _NG = NgSpiceShared.new_instance()
    except Exception as exc:  # OSError from dlopen, cffi errors, ...
        _NG_ERROR = f"loading ngspice from {path!r} failed ({type(exc).__name__}: {exc}); fix: {_FIX}"
        raise RuntimeError(_NG_ERROR) from None
    return _NG


def ngspice_available() -> bool:
    """True when the ngspice shared library loads (the ``spice`` circuit backend can run)."""
    try:
        _ngspice()
        return True
    except RuntimeError:
        return False


def _subcircuit_class():
    from PySpice.Spice.Netlist import SubCircuit

    class BVDSubCircuit(SubCircuit):
        """C0 || (R1 - L1 - C1) between nodes ``p`` and ``n`` (values in SI floats)."""

        NODES = ("p", "n")

        def __init__(self, name: str, bvd: BVD):
            SubCircuit.__init__(self, name, *self.NODES)
            self.C("0", "p", "n", float(bvd.C0))
            self.R("1", "p", "m1", float(bvd.R1))
            self.L("1", "m1", "m2", float(bvd.L1))
            self.C("1", "m2", "n", float(bvd.C1))

    return BVDSubCircuit


@dataclass(frozen=True)
class DriveCircuit:
    """Drive network values (SI floats)."""

    bvd: BVD
    voltage_amplitude: float
    source_resistance: float
    frequency: float
    matching: str = "none"
    matching_inductance: float = 0.0

    def build(self):
        """The PySpice ``Circuit``."""
        from PySpice.Spice.Netlist import Circuit
        c = Circuit("rpud transducer drive")
        c.subcircuit(_subcircuit_class()("bvd", self.bvd))
        c.V("s", "src", c.gnd,
            f"dc 0 ac 1 sin(0 {self.voltage_amplitude:.12g} {self.frequency:.12g})")
        rs = max(float(self.source_resistance), 1e-3)  # ngspice's smallest resistance
        if self.matching == "series":
            c.R("s", "src", "a", rs)
            c.L("ser", "a", "term", float(self.matching_inductance))
        else:
            c.R("s", "src", "term", rs)
        c.V("sense", "term", "dut", 0.0)
        c.X("1", "bvd", "dut", c.gnd)
        if self.matching == "parallel":
            c.L("par", "term", c.gnd, float(self.matching_inductance))
        return c

    def netlist(self) -> str:
        return str(self.build())

    # ---- analytic network (also the fallback) ------------------------------------------
    def analytic(self, f_hz):
        """(Z_transducer, I_source per volt EMF, V_term per volt EMF) of the network."""
        f = np.asarray(f_hz, dtype=float)
        w = 2 * np.pi * f
        b = self.bvd
        Zt = bvd_impedance(f, b.C0, b.R1, b.L1, b.C1)
        Zload = Zt
        if self.matching == "parallel":
            Zl = 1j * w * self.matching_inductance
            Zload = Zt * Zl / (Zt + Zl)
        Zser = max(float(self.source_resistance), 1e-3) + (
            1j * w * self.matching_inductance if self.matching == "series" else 0.0)
        Is = 1.0 / (Zser + Zload)
        Vt = Is * Zload
        return Zt, Is, Vt


@dataclass(frozen=True)
class CircuitOutput:
    backend: str                       # "ngspice" | "analytic"
    netlist: str
    ac_freq_hz: np.ndarray
    ac_impedance_ohm: np.ndarray       # transducer Z = V(dut)/I(Vsense)
    ac_source_current_a: np.ndarray    # source current at EMF amplitude voltage_amplitude
    ac_terminal_voltage_v: np.ndarray  # complex terminal voltage at that EMF
    tran_t_s: np.ndarray
    tran_v_term_v: np.ndarray
    tran_i_a: np.ndarray
    warnings: tuple[str, ...] = field(default_factory=tuple)


def simulate(drive: DriveCircuit, f_hz, *, tran_cycles: int = 200, points_per_cycle: int = 40,
             backend: str = "auto") -> CircuitOutput:
    """AC sweep at ``f_hz`` (linear, equally spaced) and a transient at ``drive.frequency``.

    backend: "auto" (ngspice, else analytic with a warning), "ngspice" (raise if missing),
    "analytic"."""
    f = np.asarray(f_hz, dtype=float)
    V = drive.voltage_amplitude
    warn: list[str] = []
    netlist = drive.netlist() if backend != "analytic" else ""
    if backend in ("auto", "ngspice"):
        try:
            ng = _ngspice()
            c = drive.build()
            sim = c.simulator(simulator="ngspice-shared", ngspice_shared=ng)
            an = sim.ac(start_frequency=float(f[0]), stop_frequency=float(f[-1]),
                        number_of_points=int(f.size), variation="lin")
            fa = np.asarray(an.frequency, dtype=float)
            vt = np.asarray(an["dut"], dtype=complex)
            it = np.asarray(an.branches["vsense"], dtype=complex)
            # branch current of Vs flows into its + terminal: the delivered current is -i(vs)
            i_src = -np.asarray(an.branches["vs"], dtype=complex)
            T = 1.0 / drive.frequency
            sim = c.simulator(simulator="ngspice-shared", ngspice_shared=ng)
            tr = sim.transient(step_time=T / points_per_cycle, end_time=tran_cycles * T,
                               max_time=T / points_per_cycle)
            return CircuitOutput(
                backend="ngspice", netlist=netlist, ac_freq_hz=fa, ac_impedance_ohm=vt / it,
                ac_source_current_a=i_src * V, ac_terminal_voltage_v=vt * V,
                tran_t_s=np.asarray(tr.time, dtype=float),
                tran_v_term_v=np.asarray(tr["dut"], dtype=float),
                tran_i_a=np.asarray(tr.branches["vsense"], dtype=float), warnings=())
        except RuntimeError as exc:
            if backend == "ngspice":
                raise
            warn.append(f"circuit: ngspice unavailable, analytic BVD network used ({exc})")
    Zt, Is, Vt = drive.analytic(f)
    # transient from the analytic steady state is not a transient: leave it empty
    return CircuitOutput(
        backend="analytic", netlist=netlist, ac_freq_hz=f, ac_impedance_ohm=Zt,
        ac_source_current_a=Is * V, ac_terminal_voltage_v=Vt * V, tran_t_s=np.zeros(0),
        tran_v_term_v=np.zeros(0), tran_i_a=np.zeros(0), warnings=tuple(warn))
