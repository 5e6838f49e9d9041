"""Transducer API example: the open-circuit resonance f_a of a free PZT-8 rod (tm1d).

One number: f_a (Hz) of a single PZT-8 ring 100 mm long (electrodes on its end faces,
poled along its length), free at both ends, computed by the 1D transfer-matrix fidelity.

Closed form it must match (IEEE Std 176-1987, length-extensional 33 bar): with the
electrodes open, D is uniform and the bar is stiffened to c^D = 1/s33^D, so

    f_a = v^D / (2 L),   v^D = 1 / sqrt(rho s33^D),   s33^D = s33^E (1 - k33^2),
    k33^2 = d33^2 / (s33^E eps33^T).

With the DESIGN.md s3 PZT-8 data (rho 7600, s33^E 13.5e-12, d33 225e-12, eps33^T/eps0 1000):
k33^2 = 0.4235, v^D = 4112 m/s, f_a = 20.56 kHz for L = 0.1 m. tm1d is exact for a 1D bar,
so the two agree to round-off (the test allows 1e-6).

    python docs/examples/transducer_resonance.py      # prints f_a and plots |Y(f)|
"""
import transducer

ROD_LENGTH_M = 0.1
ROD_DIAMETER_M = 0.01


def rod_params() -> transducer.Params:
    """A single PZT-8 ring, 100 mm long, 10 mm diameter: the only layer of the 'stack'."""
    rod = transducer.Layer(kind="piezo", material="PZT-8", length=ROD_LENGTH_M,
                           outer_diameter=ROD_DIAMETER_M, inner_diameter=0.0, rings=1)
    # the mode search runs over [0.5, 1.5] x target_frequency; put the target near f_a
    return transducer.Params(fidelity="tm1d", layers=(rod,), target_frequency=20000.0)


def antiresonance_hz() -> float:
    """f_a (Hz) of the rod from ``transducer.solve`` (the example's one number)."""
    result = transducer.solve(rod_params(), circuit_backend="analytic")
    return result.f_a_hz


def plot() -> None:
    import matplotlib.pyplot as plt
    import numpy as np
    r = transducer.solve(rod_params(), circuit_backend="analytic")
    fig, ax = plt.subplots()
    ax.semilogy(r.freq_hz / 1e3, np.abs(r.admittance_s))
    for f, name in ((r.f_r_hz, "f_r"), (r.f_a_hz, "f_a")):
        ax.axvline(f / 1e3, ls="--", color="0.5")
        ax.annotate(name, (f / 1e3, ax.get_ylim()[1]), va="top")
    ax.set_xlabel("frequency [kHz]")
    ax.set_ylabel("|Y| [S]")
    plt.show()


if __name__ == "__main__":
    print(f"f_a of the free PZT-8 rod: {antiresonance_hz():.2f} Hz")
    plot()
