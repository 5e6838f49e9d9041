"""The load of the chips on the tool (the scene docstring, "Load on the tool"): the auger's
contact forces go to separate buffers; by Newton's third law the chips act on the tool with -F_i
at the contacts, so the torque about +z on the tool is M_z = -sum_i [(x_i x F_i)_z + T_i,z] and
the axial force F_z = -sum_i F_i,z, both averaged over each sample interval."""
from __future__ import annotations

import numpy as np

from ...kernels import auger_walls as ka
from ...mesh_wall import MeshAugerWall
from ...tool import AugerWall, new_skip


class MeasuredAugerWall(AugerWall):
    """AugerWall that also measures the load of the chips on the tool (module docstring)."""

    def __init__(self, geom, motion, material, **surface):
        super().__init__(geom, motion, material, **surface)
        self.acc = np.zeros(3)
        self.fa = np.zeros((0, 3))
        self.ta = np.zeros((0, 3))

    def checkpoint_arrays(self) -> dict:
        """The wall's state for a checkpoint (contact candidates and history, measured loads)."""
        return {"aug_cand": self.cand, "aug_ahist": self.ahist, "aug_acc": self.acc,
                "aug_fa": self.fa, "aug_ta": self.ta}

    @classmethod
    def from_checkpoint(cls, geom, motion, material, arr, **surface):
        """The wall as `checkpoint_arrays` saved it (`surface`: the subclass's own keywords,
        the mesh of `MeasuredMeshAugerWall`)."""
        aug = cls(geom, motion, material, **surface)
        aug.cand = arr["aug_cand"].astype(np.int64)
        aug.ahist = np.ascontiguousarray(arr["aug_ahist"], dtype=np.float64)
        aug.scratch = aug.new_scratch(aug.cand.size)
        aug.skip = new_skip(aug.cand.size)      # exact either way: retested on the first step
        aug.acc = arr["aug_acc"].astype(np.float64)
        aug.fa = np.ascontiguousarray(arr["aug_fa"], dtype=np.float64)
        aug.ta = np.ascontiguousarray(arr["aug_ta"], dtype=np.float64)
        return aug

    def add_forces(self, sim):
        if self.fa.shape[0] != sim.n:
            self.fa = np.zeros((sim.n, 3))
            self.ta = np.zeros((sim.n, 3))
        if self.cand.size == 0:
            self.acc[2] += 1.0
            return
        self.contact_forces(sim, self.fa, self.ta)
        ka.gather_tool_load(self.cand, self.skip, sim.x, self.fa, self.ta, sim.f, sim.t, self.acc)

    def take_mean(self):
        """(M_z, F_z) on the TOOL averaged since the last call (module docstring)."""
        k = max(self.acc[2], 1.0)
        mz, fz = -self.acc[0] / k, -self.acc[1] / k
        self.acc[:] = 0.0
        return mz, fz


class MeasuredMeshAugerWall(MeasuredAugerWall, MeshAugerWall):
    """The mesh auger (`chips.mesh_wall.MeshAugerWall`) with the load measurement above."""


def auger_wall(world, motion, material, measured=True):
    """The run's auger wall: on `world.mesh` (transport.auger_surface = "mesh") or the analytic
    surface, with the load measurement (the run) or without (the packing, always analytic: a
    mesh run starts from the same chips as the analytic one)."""
    if not measured:
        return AugerWall(world.geom, motion, material)
    if world.mesh is None:
        aug = MeasuredAugerWall(world.geom, motion, material)
    else:
        aug = MeasuredMeshAugerWall(world.geom, motion, material, mesh=world.mesh)
        aug.reset_deg = world.mesh_reset_deg
    aug.roll_wall_spin = world.roll_wall_spin
    return aug


def restore_auger_wall(world, motion, material, arr):
    """`auger_wall` of a run as its checkpoint arrays `arr` saved it."""
    if world.mesh is None:
        aug = MeasuredAugerWall.from_checkpoint(world.geom, motion, material, arr)
    else:
        aug = MeasuredMeshAugerWall.from_checkpoint(world.geom, motion, material, arr,
                                                    mesh=world.mesh)
        aug.reset_deg = world.mesh_reset_deg
    aug.roll_wall_spin = world.roll_wall_spin
    return aug
