"""Velocity-Verlet kernels (chips.kernels.integrate) on small arrays, against closed forms:
free flight under gravity is exact (constant acceleration: x = x0 + v0 t + g t^2 / 2), and for a
harmonic pair the scheme conserves its modified energy exactly, so the true energy stays within
its closed-form band and returns after a period (Hairer, Lubich & Wanner 2006, Geometric
Numerical Integration, s I.1 and IX.3)."""
import math

import numpy as np
import pytest

from chips.kernels import integrate as ki

G = np.array([0.3, -1.1, -9.81])


def _arrays(n, m=2.0e-6, inertia=3.0e-14):
    return dict(x=np.zeros((n, 3)), v=np.zeros((n, 3)), w=np.zeros((n, 3)),
                f=np.zeros((n, 3)), t=np.zeros((n, 3)), inv_m=np.full(n, 1.0 / m),
                inv_i=np.full(n, 1.0 / inertia), x0=np.zeros((n, 3)), disp=np.zeros(1))


def _first(a, dt, fused=False, g=G):
    k = ki.second_then_first if fused else ki.first_half
    k(a["x"], a["v"], a["w"], a["f"], a["t"], a["inv_m"], a["inv_i"], g[0], g[1], g[2], dt,
      a["x0"], np.zeros(ki.N_CHUNKS), a["disp"])


def _second(a, dt, g=G):
    ki.second_half(a["v"], a["w"], a["f"], a["t"], a["inv_m"], a["inv_i"], g[0], g[1], g[2], dt)


@pytest.mark.parametrize("fused", [False, True])
def test_free_flight_under_gravity_is_exact(fused):
    """No forces: after n steps x = x0 + v0 t + g t^2/2, v = v0 + g t (round-off only), with
    the two half kicks split or fused; w changes only by the torque (here a constant one)."""
    n, dt, steps = 5, 1e-5, 1000
    a = _arrays(n)
    rng = np.random.default_rng(0)
    x0 = rng.uniform(-1e-3, 1e-3, (n, 3))
    v0 = rng.normal(0.0, 0.1, (n, 3))
    a["x"][:] = x0
    a["v"][:] = v0
    a["t"][:, 2] = 1e-12
    for s in range(steps):
        _first(a, dt, fused and s > 0)
        if not fused or s == steps - 1:
            _second(a, dt)
    T = steps * dt
    # round-off: ~steps additions of terms of size |v| dt: 1e3 steps x 1e-16 relative
    np.testing.assert_allclose(a["x"], x0 + v0 * T + 0.5 * G * T * T, rtol=0, atol=1e-13)
    np.testing.assert_allclose(a["v"], v0 + G * T, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a["w"][:, 2], 1e-12 * a["inv_i"] * T, rtol=1e-12)
    # the displacement since x0 (the neighbour build) is the largest one of the particles
    d2 = np.max(np.sum((a["x"] - a["x0"]) ** 2, axis=1))
    assert a["disp"][0] == pytest.approx(d2, rel=1e-12)


def test_fused_equals_split_to_the_bit():
    rng = np.random.default_rng(1)
    a = _arrays(7)
    b = _arrays(7)
    for d in (a, b):
        d["x"][:] = rng.uniform(size=(7, 3)) if d is a else a["x"]
        d["f"][:] = 1e-6
        d["t"][:] = 1e-13
    for s in range(50):
        _first(a, 1e-5, fused=s > 0)
        _first(b, 1e-5)
        _second(b, 1e-5)
    _second(a, 1e-5)
    for k in ("x", "v", "w"):
        np.testing.assert_array_equal(a[k], b[k])


def _random_rows(n, seed):
    """Rows of every scale the kernels meet (forces from 1e-9 to 1e-3 N, speeds to 1 m/s)."""
    rng = np.random.default_rng(seed)
    a = _arrays(n)
    a["x"][:] = rng.uniform(-1e-2, 1e-2, (n, 3))
    a["x0"][:] = a["x"] + rng.normal(0.0, 1e-5, (n, 3))
    a["v"][:] = rng.normal(0.0, 0.3, (n, 3))
    a["w"][:] = rng.normal(0.0, 100.0, (n, 3))
    a["f"][:] = rng.normal(0.0, 1.0, (n, 3)) * 10.0 ** rng.uniform(-9, -3, (n, 1))
    a["t"][:] = rng.normal(0.0, 1.0, (n, 3)) * 10.0 ** rng.uniform(-14, -8, (n, 1))
    a["inv_m"][:] = 1.0 / rng.uniform(1e-9, 1e-6, n)
    a["inv_i"][:] = 1.0 / rng.uniform(1e-17, 1e-13, n)
    return a


def _copy(a):
    return {k: v.copy() for k, v in a.items()}


@pytest.mark.parametrize("name", ["first_half", "second_then_first", "second_half"])
def test_serial_twins_equal_the_parallel_builds_to_the_bit(name):
    """The one-thread engine runs the serial builds (`.serial`); both builds allow neither
    reassociation nor fused multiply-adds, so they round alike (with contraction allowed the
    serial build of second_then_first was one ulp off in w on such rows)."""
    a = _random_rows(999, 3)
    par, ser = _copy(a), _copy(a)
    kern = getattr(ki, name)
    for k, d in ((kern, par), (kern.serial, ser)):
        if name == "second_half":
            k(d["v"], d["w"], d["f"], d["t"], d["inv_m"], d["inv_i"], *G, 1e-6)
        else:
            k(d["x"], d["v"], d["w"], d["f"], d["t"], d["inv_m"], d["inv_i"], *G, 1e-6, d["x0"],
              np.zeros(ki.N_CHUNKS), d["disp"])
    for k in ("x", "v", "w", "disp"):
        np.testing.assert_array_equal(par[k], ser[k])
    assert not np.array_equal(par["v"], a["v"]) and not np.array_equal(par["w"], a["w"])


def test_block_rows_equal_the_fused_kernel_to_the_bit():
    """`kick_kick_drift_rows` (the one-region step's blocks) = `second_then_first`, row blocks
    in any split, and its return value is the blocks' largest squared displacement."""
    a = _random_rows(999, 4)
    ref, got = _copy(a), _copy(a)
    _first(ref, 1e-6, fused=True)
    d2 = [ki.kick_kick_drift_rows(lo, hi, got["x"], got["v"], got["w"], got["f"], got["t"],
                                  got["inv_m"], got["inv_i"], *G, 1e-6, got["x0"])
          for lo, hi in ((0, 400), (400, 401), (401, 999))]
    for k in ("x", "v", "w"):
        np.testing.assert_array_equal(ref[k], got[k])
    assert max(d2) == ref["disp"][0] > 0.0


def _spring(a, k, rest):
    """Linear spring between particles 0 and 1 along x."""
    s = a["x"][1, 0] - a["x"][0, 0] - rest
    a["f"][:] = 0.0
    a["f"][0, 0] = k * s
    a["f"][1, 0] = -k * s


@pytest.mark.parametrize("wdt", [0.05, 0.2])
def test_harmonic_pair_energy_over_a_period(wdt):
    """A pair of masses m on a spring k, no gravity: omega^2 = 2 k / m. Velocity Verlet
    conserves E~ = E - lam k s^2 / 2 exactly, lam = (omega dt)^2 / 4 (s: spring extension), so
    E(t) stays in [E~, E~ / (1 - lam)]; released at rest (E = E~ / (1 - lam)) its relative
    deviation is at most lam and reaches it where s = 0. The discrete period is 2 pi / Omega
    with cos(Omega dt) = 1 - 2 lam."""
    m, k, rest = 2.0e-6, 50.0, 1e-3
    omega = math.sqrt(2 * k / m)
    dt = wdt / omega
    a = _arrays(2, m=m)
    a["x"][1, 0] = rest + 1e-5
    _spring(a, k, rest)
    lam = (omega * dt) ** 2 / 4

    def energies():
        s = a["x"][1, 0] - a["x"][0, 0] - rest
        e = 0.5 * m * np.sum(a["v"] ** 2) + 0.5 * k * s * s
        return e, e - lam * 0.5 * k * s * s

    e0, mod0 = energies()
    period = 2 * math.pi / (math.acos(1 - 2 * lam) / dt)
    n = int(round(period / dt))
    dev = 0.0
    zero = np.zeros(3)
    for _ in range(n):
        _first(a, dt, g=zero)
        _spring(a, k, rest)
        _second(a, dt, g=zero)
        e, mod = energies()
        dev = max(dev, abs(e - e0) / e0)
        assert mod == pytest.approx(mod0, rel=1e-10)     # exact invariant, round-off only
    assert dev <= lam * (1 + 1e-9)
    # the band is reached within a period: at the step nearest s = 0, |s| <~ |ds/dt| dt / 2,
    # so dev = lam - (1 - lam) lam k s^2 / (2 E~) >~ lam (1 - lam) (>= 0.99 lam here; 0.9 leaves
    # room for the approximations)
    assert dev >= 0.9 * lam
    # after the whole number of steps nearest one discrete period, s is back near its start:
    # off by at most half a step in phase, |dE/E| <= lam sin^2(Omega dt / 2) <= lam (omega dt)^2
    assert abs(energies()[0] - e0) / e0 <= lam * (omega * dt) ** 2


def test_sink_holds_its_spheres_at_rest_while_the_others_fall():
    """chips.sink.Sink (kernel `hold_at_rest`) inside the engine: a parked sphere pressed on by
    a free one stays where it was (f = -m g cancels gravity in both kicks up to the round-off of
    (1/m)(-m g) + g, the contact force is replaced), the free spheres fall as in free flight
    (x = x0 + g t^2 / 2)."""
    from chips.engine import Simulation
    from chips.materials import Interaction, Material, pair_table
    from chips.sink import Sink
    mat = Material(density=2500.0, youngs_modulus=5e7, poisson_ratio=0.3)
    tab = pair_table([mat], {(0, 0): Interaction(restitution=0.5, friction=0.5)})
    r = np.full(3, 0.5e-3)
    # sphere 1 rests on (overlaps) the parked sphere 0; sphere 2 is far away
    x0 = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.996e-3], [5e-3, 0.0, 0.0]])
    sink = Sink(3)
    sink.parked[0] = True
    g = np.array([0.0, 0.0, -1.63])
    sim = Simulation(x0, r, np.zeros(3, int), [mat], tab, gravity=g, dt=1e-7, skin=0.1e-3,
                     sinks=[sink], domain=(np.full(3, -1e-2), np.full(3, 1e-2)))
    steps = 2000
    sim.run(steps)
    order = np.argsort(sim.ids)
    x, v = sim.x[order], sim.v[order]
    t = steps * sim.dt
    fall = 0.5 * 1.63 * t * t                                  # 3.3e-8 m
    assert np.all(np.abs(x[0] - x0[0]) < 1e-12 * fall)         # round-off only (~4e-24 m)
    assert np.all(np.abs(v[0]) < 1e-12 * 1.63 * t)
    np.testing.assert_allclose(x[2], x0[2] + 0.5 * g * t * t, rtol=0, atol=1e-15)
    assert x[1, 2] > x0[1, 2]            # the overlap pushed the free sphere up, not the parked one


def test_serial_twins_compile_first_in_a_fresh_process(tmp_path):
    """A twin is compiled without reference counting and must not allocate; numba refuses an
    allocating helper there only if nothing compiled that helper before (an `ndarray.max` in
    first_half passed the tests in one process, where the parallel build had typed it first,
    and failed every one-thread run in a fresh one). So the twins are compiled first, alone, in
    a subprocess with an empty kernel cache (a cached twin would not be compiled at all)."""
    import os
    import subprocess
    import sys
    code = ("import numpy as np\n"
            "from chips.kernels import integrate as ki\n"
            "a = [np.zeros((4, 3)) for _ in range(6)]\n"
            "args = (*a[:5], np.ones(4), np.ones(4), 0.0, 0.0, -9.8, 1e-6, a[5],\n"
            "        np.zeros(ki.N_CHUNKS), np.zeros(1))\n"
            "ki.first_half.serial(*args)\n"
            "ki.second_then_first.serial(*args)\n"
            "ki.second_half.serial(*args[1:11])\n")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600, env=env)
    assert run.returncode == 0, run.stderr[-2000:]
