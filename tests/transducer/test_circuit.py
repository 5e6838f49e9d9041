"""Drive circuit: golden netlist, ngspice vs analytic, and CI proof that ngspice ran."""
import os

import numpy as np
import pytest

from transducer.bvd import BVD, bvd_impedance
from transducer.circuit import DriveCircuit, ngspice_available, simulate

B = BVD(C0=2.75e-9, R1=11.27, L1=0.4374, C1=1.449e-10)

GOLDEN = """.title rpud transducer drive
.subckt bvd p n
C0 p n 2.75e-09
R1 p m1 11.27
L1 m1 m2 0.4374
C1 m2 n 1.449e-10
.ends bvd
Vs src 0 dc 0 ac 1 sin(0 200 20000)
Rs src a 10.0
Lser a term 0.02
Vsense term dut 0.0
X1 dut 0 bvd
"""


def test_golden_netlist():
    dc = DriveCircuit(B, 200.0, 10.0, 20000.0, matching="series", matching_inductance=0.02)
    assert dc.netlist().strip() == GOLDEN.strip()


@pytest.mark.skipif(not ngspice_available() and not os.environ.get("CI"), reason="no ngspice")
@pytest.mark.parametrize("matching", ["none", "series", "parallel"])
def test_ngspice_ac_equals_analytic_bvd(matching):
    dc = DriveCircuit(B, 200.0, 10.0, 20000.0, matching=matching, matching_inductance=0.023)
    f = np.linspace(19000.0, 21000.0, 201)
    out = simulate(dc, f, tran_cycles=5, backend="ngspice")
    assert out.backend == "ngspice"
    Z = bvd_impedance(out.ac_freq_hz, B.C0, B.R1, B.L1, B.C1)
    assert np.max(np.abs(out.ac_impedance_ohm - Z) / np.abs(Z)) < 1e-6
    _, Is, _ = dc.analytic(out.ac_freq_hz)
    assert np.max(np.abs(out.ac_source_current_a - 200 * Is) / np.abs(200 * Is)) < 1e-6


@pytest.mark.skipif(not ngspice_available() and not os.environ.get("CI"), reason="no ngspice")
def test_ngspice_transient_builds_up_toward_steady_state():
    """At f_s the series branch is resistive: the current envelope grows as
    1 - exp(-t / tau) with tau = 2 L1 / (R1 + Rs') toward the analytic steady state."""
    dc = DriveCircuit(B, 1.0, 10.0, B.f_s)
    out = simulate(dc, [B.f_s * 0.99, B.f_s * 1.01], tran_cycles=400, points_per_cycle=1000,
                   backend="ngspice")
    _, Is, _ = dc.analytic([B.f_s])
    T = 1 / B.f_s
    last = out.tran_t_s > out.tran_t_s[-1] - 2 * T
    amp = 0.5 * (out.tran_i_a[last].max() - out.tran_i_a[last].min())
    # C0 shunts little at f_s; the envelope follows the R-L-C branch with total series R
    tau = 2 * B.L1 / (B.R1 + 10.0)
    expect = abs(Is[0]) * (1 - np.exp(-out.tran_t_s[-1] / tau))
    assert amp == pytest.approx(expect, rel=0.03)


def test_ngspice_ran_in_ci():
    """In CI (env CI set) the ngspice backend must really run - no silent fallback."""
    if not os.environ.get("CI"):
        pytest.skip("CI not set")
    import transducer as t
    r = t.solve(t.Params())
    assert r.circuit_backend == "ngspice", r.warnings
    assert r.circuit_t_s.size > 100


def test_analytic_fallback_reports_itself():
    dc = DriveCircuit(B, 200.0, 10.0, 20000.0)
    out = simulate(dc, np.linspace(19e3, 21e3, 11), backend="analytic")
    assert out.backend == "analytic"
    assert np.allclose(out.ac_impedance_ohm, bvd_impedance(out.ac_freq_hz, B.C0, B.R1, B.L1, B.C1))


def test_missing_ngspice_falls_back_and_explains(tmp_path):
    """A process whose NGSPICE_LIBRARY_PATH points nowhere: analytic backend, and the
    warning names the fix (libngspice0 / NGSPICE_LIBRARY_PATH)."""
    import subprocess
    import sys
    code = ("import transducer as t; r = t.solve(t.Params(sweep=t.Sweep(points=51)));"
            "print(r.circuit_backend); print([w for w in r.warnings if 'ngspice' in w][0])")
    env = dict(os.environ, NGSPICE_LIBRARY_PATH=str(tmp_path / "libngspice.so.0"))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert lines[-2] == "analytic"
    assert "libngspice0" in lines[-1] and "NGSPICE_LIBRARY_PATH" in lines[-1]
