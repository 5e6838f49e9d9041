"""The tangential `history` law of rpud and LIGGGHTS 3.8 on one closed form (docs/chips_peer.md,
"causes"): a sphere launched without spin on a plane slides with dv/dt = -mu g (the slip branch
caps the tangential force at mu F_n, no damping added) until it rolls at t = 2 v0 / (7 mu g) with
v = 5/7 v0 (then the stick branch, spring + damping). Both engines run the same sphere from the
same state; both follow the closed form (LIGGGHTS-PUBLIC's tangential_model_history.h caps the
spring and adds the damping only while sticking, as chips.kernels.contact.history does).

They differ by one kick, and the run shows where it comes from: LIGGGHTS evaluates the forces
once more at the start of every `run` (setup) without updating the shear history; the new
contact's spring is still 0, below the cap, so that force is the bare tangential damping
gamma_t v_t, uncapped, and the first half step takes dv = -gamma_t v0 dt / (2 m) (~300 times
mu F_n here). Every `run` command of a deck repeats it at every sliding contact."""
import math
import shutil
import subprocess

import numpy as np
import pytest

from chips.materials import effective_youngs_modulus

from chips_helpers import MAT, R, make_sim, plane

HAVE_LIGGGHTS = shutil.which("liggghts") is not None
G = 9.81
MU, V0, DT = 0.3, 0.1, 2e-6

DECK = """atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region box block -0.02 0.02 -0.005 0.005 -0.001 0.003 units box
create_box 1 box
neighbor 1e-4 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype {E}
fix m2 all property/global poissonsRatio peratomtype {nu}
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5
fix m4 all property/global coefficientFriction peratomtypepair 1 {mu}
pair_style gran model hertz tangential history
pair_coeff * *
timestep {dt}
fix wall all wall/gran model hertz tangential history primitive type 1 zplane 0.0
create_atoms 1 single 0.0 0.0 {z} units box
set atom 1 diameter {d} density {rho} vx {v0}
fix integr all nve/sphere
fix grav all gravity {g} vector 0.0 0.0 -1.0
variable t equal step*dt
variable vx equal vx[1]
variable wy equal omegay[1]
fix out all print {every} "${{t}} ${{vx}} ${{wy}}" file v.txt screen no
run {n}
"""


def _rest_height():
    m = MAT.density * 4 / 3 * math.pi * R ** 3
    es = effective_youngs_modulus(MAT, MAT)
    return R - (m * G / (4 / 3 * es * math.sqrt(R))) ** (2 / 3)


@pytest.mark.skipif(not HAVE_LIGGGHTS, reason="LIGGGHTS (Debian package liggghts) not installed")
def test_sliding_sphere_same_law_in_both_engines(tmp_path):
    t_roll = 2 * V0 / (7 * MU * G)
    n = int(1.6 * t_roll / DT)
    every = 200
    z0 = _rest_height()
    (tmp_path / "in.slide").write_text(DECK.format(
        E=MAT.youngs_modulus, nu=MAT.poisson_ratio, mu=MU, dt=DT, z=repr(z0), d=2 * R,
        rho=MAT.density, v0=V0, g=G, every=every, n=n))
    subprocess.run(["liggghts", "-in", "in.slide", "-log", "log.slide"], cwd=tmp_path,
                   check=True, capture_output=True)
    lig = np.loadtxt(tmp_path / "v.txt", comments="#")
    sim = make_sim([[0, 0, z0]], e=0.5, mu=MU, dt=DT, v=[[V0, 0, 0]],
                   planes=[plane((0, 0, 0), (0, 0, 1))], gravity=(0, 0, -G))
    rp = []
    for _ in range(n // every):
        sim.run(every)
        rp.append((sim.time, sim.v[0, 0], sim.w[0, 1]))
    rp = np.array(rp)
    lg = lig[np.searchsorted(lig[:, 0], rp[:, 0] - 0.5 * DT)]
    slide = (rp[:, 0] > 0.1 * t_roll) & (rp[:, 0] < 0.8 * t_roll)
    for a in (rp, lg):
        # slip: the tangential force is mu F_n exactly
        assert abs(np.polyfit(a[slide, 0], a[slide, 1], 1)[0] + MU * G) <= 0.01 * MU * G
        # stick (rolling): v = 5/7 v0, w R = v
        assert abs(a[-1, 1] - 5 / 7 * V0) <= 0.01 * 5 / 7 * V0
    # LIGGGHTS' setup kick: gamma_t = 2 sqrt(5/6) |beta| sqrt(S_t m), S_t = 8 G* sqrt(R delta)
    m = MAT.density * 4 / 3 * math.pi * R ** 3
    nu = MAT.poisson_ratio
    g_star = MAT.youngs_modulus / (4 * (2 - nu) * (1 + nu))
    s_t = 8 * g_star * math.sqrt(R * (R - z0))
    ln_e = math.log(0.5)
    beta = -ln_e / math.sqrt(ln_e ** 2 + math.pi ** 2)
    gamma_t = 2 * math.sqrt(5 / 6) * beta * math.sqrt(s_t * m)
    kick = gamma_t * V0 * DT / (2 * m)
    assert kick > 100 * MU * G * DT / 2          # far above the capped force's half step
    diff = rp[slide, 1] - lg[slide, 1]
    assert abs(diff.mean() - kick) < 0.03 * kick and diff.std() < 0.01 * kick
    # after rolling sets in both are at 5/7 v0 (the kick only shortened LIGGGHTS' slide)
    assert abs(rp[-1, 1] - lg[-1, 1]) < 1e-4 * V0
