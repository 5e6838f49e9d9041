"""Scene `transport`: the reference auger in its borehole, rotating and vibrating (DESIGN.md s6).

World frame: hole bottom z = 0 (plane, rock), borehole wall the cylinder rho = D_h/2 about the z
axis (rock; chips inside), gravity -g e_z. The auger (steel; `chips.tool.AugerWall`, analytic
geometry `chips.auger`, motion `chips.motion`) turns about +z at Omega and moves axially by
z_tool(t) (the sinusoid A sin(2 pi f t) or the impact stage's history). Its flute bottom (tool frame z_b) sits so that
at its lowest point the tool clears the hole bottom by `clearance` (default d_max, so that no
single chip is pinched between the tool end and the bottom; stacks are, and break by the
crushing rule):
z_b = clearance - min_t z_tool(t) (A + clearance for the sinusoid).

Rotation sense. The configured `speed_rpm` is the DRILLING speed: positive means the sense that
lifts chips for the flight's handedness (`AugerGeometry.lifting_sense`, Omega = -h |n| for a
flight of handedness h: a right-handed flight turns clockwise seen from above). A negative
speed turns the tool backwards (the flight then pushes chips down) - tests/chips prove both.

Materials (pair table indices): 0 chip, 1 auger steel, 2 borehole rock (the chip material's
elastic constants, its own chip-rock pair: DESIGN.md s6 - the wall/flight friction contrast is
what makes a screw convey).

Charge: `chips.packing` (insertion + rain-and-settle with the tool at rest, trimmed to h_bed),
seeded by the packing seed only.

K_re(t) (DESIGN.md s6, `chips.metrics`): mass fraction of the initial charge whose centre lies
above z_d (default h_bed). A chip whose centre rises above the exit height (default: the top of
the flight at rest, z_b + L_f) has left the flute: it is recorded in the discharge ledger (time,
height) and parked - moved out of the borehole to a slot of a parking lattice, held there at
rest (its contact force replaced by -m g) and never simulated again. A chip found outside the
borehole (leak through a wall, numerical escape) is recorded as having left BELOW z_d and
parked the same way; the count of leaks is a summary key (expected 0). Nothing is ever deleted:
in-domain + left-above + left-below = the initial charge mass, checked at the end.

Load on the tool: the auger's contact forces are computed into separate buffers; by Newton's
third law the chips act on the tool with -F_i at the contacts, so the torque about +z on the
tool is M_z = -sum_i [(x_i x F_i)_z + T_i,z] (x_i the sphere centre, T_i the contact torque on
the sphere about its centre: the angular momentum the contact gives the sphere about the axis
is (x_i x F_i + T_i)_z) and the axial force F_z = -sum_i F_i,z. Reported: the load torque
tau_load = -M_z sign(Omega) (> 0 resists the rotation; what the rotary stage must supply) and
the axial force on the tool (> 0 pushes the tool up), both averaged over each sample interval.

Fidelities (`transport.fidelity`): spheres, bonded agglomerates (`transport.bonded`) and rigid
clumps (`transport.clumps`) are strategies of the one run (`transport.run.Run`): one packing
and settle loop (`transport.charge`), one sampler and speed monitor (`transport.observe`), one
summary, one checkpoint/resume (`chips.checkpoint.restore_simulation`).

Checkpoint/resume (`Run`, `resume`; docs/chips_checkpoint.md): every chips.checkpoint_interval
steps the whole run (engine, tool history and load accumulator, sink, bonds, ledger, series,
frame index) goes to <output_dir>/chips_checkpoint.npz; `chips.resume` continues it to t_end,
bit-identical at the same thread count. VTU frames every frame_dt for every chip shape (points
= spheres, point data chip_id, axial_velocity, velocity, radius, id).

Watchdog and pinched chips (docs/chips_checkpoint.md, "Watchdog case"): the energy scale of the
watchdog admits one largest chip at the design impact speed (`watchdog_energy_scale`); every
watchdog check also records the fastest chip and the deepest contact (summary v_max_m_s,
max_overlap_ratio, with warnings). The crushing rule `chips.crushing` (on by default;
chips/crushing.py, docs/chips_crushing.md) breaks chips where real rock would - pinched by the
real crushing overlap, hit by the breakage energy, loaded by the crushing force - and turns
them into fines (parked, counted by cause, left in the hole); the older geometric rule
`crush_overlap` (off by default) removes chips pinched deeper than that fraction of their radius.
"""
from __future__ import annotations

from ...params import Auger, Transport
from ...sink import Sink
from .charge import ramp_gravity, settle
from .export import Frames, export, write_chips_vtu
from .fidelity import Spheres
from .bonded import BondHook, Bonded
from .clumps import Clumps
from .load import MeasuredAugerWall
from .observe import Sampler, SpeedMonitor, deepest_overlap, fastest, overlap_ratios
from .run import FIDELITY, OVERLAP_WARN, Run, blow_up_context, prepare, resume, resume_loaded, run
from .world import (MAT_CHIP, MAT_ROCK, MAT_STEEL, World, build_world, scene_speed, time_step,
                    watchdog_energy_scale)

__all__ = ["Auger", "Transport", "Sink", "ramp_gravity", "settle", "Frames", "export",
           "write_chips_vtu", "Spheres", "BondHook", "Bonded", "Clumps", "MeasuredAugerWall",
           "Sampler", "SpeedMonitor", "deepest_overlap", "fastest",
           "overlap_ratios", "FIDELITY", "OVERLAP_WARN", "Run", "blow_up_context", "prepare",
           "resume", "resume_loaded", "run", "MAT_CHIP", "MAT_ROCK", "MAT_STEEL", "World",
           "build_world", "scene_speed", "time_step",
           "watchdog_energy_scale"]
