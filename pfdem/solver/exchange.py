"""Ghost-node exchange through PETSc: a PetscSection of node dofs on the DMPlex and its
global-to-local scatter (the point star forest carries the values).

Intrinsic model: 6 dofs on every cell (its three own nodes); model "none": 2 dofs on
every vertex. Each step the owned values are copied into the global vector and
``DM.globalToLocal`` fills the ghosts; a serial run skips all of it.
"""

from __future__ import annotations

import numpy as np


def set_local_section(dm, section) -> None:
    """``DM.setLocalSection`` (PETSc >= 3.19 petsc4py) or ``setDefaultSection`` (3.18)."""
    if hasattr(dm, "setLocalSection"):
        dm.setLocalSection(section)
    else:
        dm.setDefaultSection(section)


def global_section(dm):
    return dm.getGlobalSection() if hasattr(dm, "getGlobalSection") else dm.getDefaultGlobalSection()


class GhostExchange:
    """Refreshes the ghost entries of a (nnodes, 2) array owned by a :class:`~pfdem.solver.model.Model`."""

    def __init__(self, model, comm):
        self.comm = comm
        self.active = comm.size > 1
        if not self.active:
            return
        from petsc4py import PETSc

        dm = model.part.dm
        pstart, pend = dm.getChart()
        section = PETSc.Section().create(comm=dm.comm)  # the global section inherits this communicator
        section.setChart(pstart, pend)
        if model.intrinsic:
            points, ndof = range(*dm.getHeightStratum(0)), 6
        else:
            points, ndof = range(*dm.getDepthStratum(0)), 2
        for p in points:
            section.setDof(p, ndof)
        section.setUp()
        set_local_section(dm, section)
        self.dm = dm
        self.local = dm.createLocalVec()
        self.glob = dm.createGlobalVec()
        gsec = global_section(dm)
        rstart, _ = self.glob.getOwnershipRange()
        lidx, gidx = [], []
        for p in points:
            goff = gsec.getOffset(p)
            if goff >= 0:
                loff = section.getOffset(p)
                lidx.append(np.arange(loff, loff + ndof))
                gidx.append(np.arange(goff - rstart, goff - rstart + ndof))
        self.lidx = np.concatenate(lidx) if lidx else np.zeros(0, int)
        self.gidx = np.concatenate(gidx) if gidx else np.zeros(0, int)
        if len(self.local.getArray()) != 2 * model.nnodes:
            raise RuntimeError("the node section does not match the model's node count")

    def refresh(self, values: np.ndarray) -> None:
        """Overwrite the ghost rows of ``values`` (nnodes, 2) with their owners' values."""
        if not self.active:
            return
        flat = values.reshape(-1)
        self.glob.getArray()[self.gidx] = flat[self.lidx]
        self.glob.stateIncrease()  # the array was written through a view
        self.dm.globalToLocal(self.glob, self.local)
        flat[:] = self.local.getArray()
