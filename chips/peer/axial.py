"""The sampled tool history as a LIGGGHTS tabulated velocity (`fix move/mesh linear/variable`).

rpud moves the auger to z_tool(t) at every step (chips.motion: the impact-stage history, linearly
interpolated between its samples, repeated with its period after its drift is removed when it is
shorter than the run). LIGGGHTS-PUBLIC 3.8 has no tabulated mesh motion; `move/mesh
linear/variable` moves the mesh by v dt per step with v an equal-style variable. So the run is
cut into velocity segments [n_a, n_b) (in steps), each with the constant velocity

    v = (z_tool(n_b dt) - z_tool(n_a dt)) / ((n_b - n_a) dt),

and the deck reads v and n_b - n_a from two one-column files (`variable ... file`, one `next`
per segment) and runs each segment on its own. Summed over the segments, the mesh is at z_tool
exactly (to round-off) at every segment boundary: the velocity integrates back to the history
there; between boundaries it is the chord of z_tool. `deviation` measures the largest distance
from rpud's z_tool over every step of the run.

Segments are `seg_steps` long (default: the history's median sample spacing in steps), cut so
that every K_re sample step (a multiple of round(sample_dt / dt)) and the last step are
boundaries: the deck removes the chips that left the flute there, as rpud does. A deck of this
kind must be run with the sample interval it was written for (its `-var sample_dt` is fixed);
`-var t_end` may shorten the run.

CAUTION (measured, tests/chips/test_peer_tangential.py): LIGGGHTS evaluates the forces once more
at the start of every `run` without updating the shear history; at a sliding contact whose
spring sits at (or, at a new contact, below) the cap, that force is spring + the uncapped
tangential damping gamma_t v_t and acts for half a step. A deck with one `run` per velocity
segment repeats this kick every `seg_steps` steps at every sliding contact (the sinusoid deck
only once per sample interval), so the history deck reproduces rpud's tool kinematics exactly
but adds an artificial tangential drag; use long segments (--history-steps) and check the
result against a longer segment length before trusting it.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .scene import PeerScene

VZ_FILE = "axial_vz.txt"
NS_FILE = "axial_ns.txt"


def default_seg_steps(scene: PeerScene) -> int:
    """The history's median sample spacing in steps (>= 1)."""
    h = float(np.median(np.diff(scene.axial_t)))
    return max(1, int(round(h / scene.dt)))


def boundaries(scene: PeerScene, seg_steps: int) -> np.ndarray:
    """Segment boundaries in steps, 0 .. n_steps: every sample step and the last step are
    boundaries; each chunk between two of them is cut into ceil(chunk / seg_steps) near-equal
    parts."""
    if seg_steps < 1:
        raise ValueError(f"seg_steps = {seg_steps}: allowed: >= 1")
    n, ns = scene.n_steps, scene.sample_interval
    edges = np.unique(np.r_[np.arange(0, n, ns), n])
    out = [np.zeros(1, np.int64)]
    for a, b in zip(edges[:-1], edges[1:]):
        q = int(math.ceil((b - a) / seg_steps))
        out.append(np.round(np.linspace(a, b, q + 1)[1:]).astype(np.int64))
    return np.concatenate(out)


def segments(scene: PeerScene, seg_steps: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(steps per segment (k,), velocity per segment (k,) m/s) over the run (module
    docstring)."""
    if not scene.has_history:
        raise ValueError("segments: the scene's axial motion is the sinusoid (no history)")
    nb = boundaries(scene, seg_steps or default_seg_steps(scene))
    z = scene.axial_offset(nb * scene.dt)
    steps = np.diff(nb)
    return steps, np.diff(z) / (steps * scene.dt)


def integrate(scene: PeerScene, steps, v) -> np.ndarray:
    """The mesh's axial offset after every step as LIGGGHTS moves it (z_tool(0) plus v dt per
    step), steps 0 .. sum(steps)."""
    per_step = np.repeat(np.asarray(v, float) * scene.dt, np.asarray(steps, np.int64))
    return float(scene.axial_offset(0.0)) + np.r_[0.0, np.cumsum(per_step)]


def deviation(scene: PeerScene, steps, v) -> float:
    """Largest |exported offset - rpud's z_tool| over every step of the run (m)."""
    z = integrate(scene, steps, v)
    ref = scene.axial_offset(np.arange(z.size) * scene.dt)
    return float(np.abs(z - ref).max())


def write_tables(folder, steps, v) -> tuple[Path, Path]:
    """The two files the deck reads, one segment a line, plus one unused closing line (the
    deck calls `next` after the last segment; an exhausted file variable would make LIGGGHTS
    skip the deck's next `jump`)."""
    folder = Path(folder)
    vz, ns = folder / VZ_FILE, folder / NS_FILE
    vz.write_text("".join(f"{float(x)!r}\n" for x in v) + "0.0\n")
    ns.write_text("".join(f"{int(k)}\n" for k in steps) + "1\n")
    return vz, ns


#: the tool motion of a history deck: rotation as in the sinusoid deck, the axial motion as the
#: tabulated velocity v_vz (redefined from the file before every segment)
MOTION = """
# ---- tool motion: rotation about the z axis (sense of omega), then the sampled history as a
# ---- tabulated velocity (chips/peer/axial.py): one segment a line of ${vz_file}/${ns_file}
variable axis_z    equal (${omega}>=0)-(${omega}<0)
if "${omega} != 0" then "fix spin all move/mesh mesh auger rotate origin 0. 0. 0. axis 0. 0. ${axis_z} period $(2.0*PI/abs(v_omega))"
variable vzf file ${vz_file}
variable nsf file ${ns_file}
variable v0 equal 0.0
variable vz equal ${vzf}
fix vib all move/mesh mesh auger linear/variable v_v0 v_v0 v_vz
"""

#: the run of a history deck: one `run` per segment (a full setup after chips were removed,
#: `pre no` otherwise), the chips above the exit height removed at every sample step; the deck
#: ends with `chips.peer.liggghts.LAST_DUMP`
RUN = """
# ---- run: segment by segment; at a sample step remove the chips that left the flute --------
run 0
variable pre string yes
label seg
variable vz equal ${vzf}
variable left equal ${nsteps}-step
variable nrun equal v_nsf-(v_nsf-v_left)*(v_nsf>v_left)
run ${nrun} pre ${pre} post no
next vzf nsf
variable pre string no
if "$(step-floor(step/v_nsample)*v_nsample) == 0" then "delete_atoms region exit compress no" "variable pre string yes"
if "$(step) < ${nsteps}" then "jump SELF seg"
if "${nrest} > 0" then "jump SELF last"
print "PEER done"
jump SELF end
label last
"""
