"""Point probes: the displacement, velocity and stress at a gauge, from the cell that contains it.

Each gauge lives in the owned cell that contains it (barycentric test); on a shared side, the
containing cell with the smallest serial id, on any number of ranks. Its u and v are the
cell's nodal values interpolated at the gauge (u = sum lam_i u_i), its stress the cell's,
and ``srr``, ``stt`` the polar stresses about ``geometry.center``:

    s_rr = s_xx c^2 + s_yy s^2 + 2 s_xy s c,   s_tt = s_xx s^2 + s_yy c^2 - 2 s_xy s c,

with (c, s) = (cos, sin) of the gauge's polar angle.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from mpi4py import MPI

from pfdem.errors import PfdemError
from pfdem.mesh.topology import point_in_triangles

if TYPE_CHECKING:
    from pfdem.partition import Partition
    from pfdem.scene.schema import Scene
    from pfdem.solver.model import Model

#: The columns of a gauge row after its name, as gauges.csv has them.
COLUMNS = ("x", "y", "ux", "uy", "vx", "vy", "sxx", "syy", "sxy", "srr", "stt")


class Gauges:
    """The gauges of one rank: which owned cell holds each, and their rows (collective)."""

    def __init__(self, scene: Scene, model: Model, part: Partition, comm: MPI.Comm):
        self.scene, self.model, self.comm = scene, model, comm
        self.held = []
        cells = model.owned_cells
        xy = part.cell_xy[cells]
        for gauge in scene.gauges:
            inside, lam = point_in_triangles(xy, np.asarray(gauge.position))
            hit = np.flatnonzero(inside)
            hit = hit[np.argsort(part.cell_id[cells[hit]], kind="stable")]  # smallest serial id first
            serial = int(part.cell_id[cells[hit[0]]]) if len(hit) else 2**31
            best = comm.allreduce(serial, op=MPI.MIN)
            if best == 2**31:
                raise PfdemError(f"gauge '{gauge.name}' at {list(gauge.position)} lies in no cell of the mesh",
                                 collective=True)
            if len(hit) and serial == best:
                self.held.append((gauge, cells[hit[0]], lam[hit[0]]))
        self.cells = np.array([k for _, k, _ in self.held], np.int64)  # their cells, for one stress call

    def rows(self, u: np.ndarray, v: np.ndarray) -> list[tuple]:
        """(name, x, y, ux, uy, vx, vy, sxx, syy, sxy, srr, stt) of every gauge in scene order, on
        rank 0 (gathered; empty elsewhere). A serial run makes no MPI call."""
        rows = []
        cx, cy = self.scene.geometry.center
        m = self.model
        stresses = m.cell_stress(u, self.cells)
        for (gauge, k, lam), s in zip(self.held, stresses):
            nodes = m.cell_nodes[k]
            uu, vv = lam @ u[nodes], lam @ v[nodes]
            th = math.atan2(gauge.position[1] - cy, gauge.position[0] - cx)
            c, sn = math.cos(th), math.sin(th)
            srr = s[0] * c * c + s[1] * sn * sn + 2 * s[2] * sn * c
            stt = s[0] * sn * sn + s[1] * c * c - 2 * s[2] * sn * c
            rows.append((gauge.name, gauge.position[0], gauge.position[1], *uu, *vv, *s, srr, stt))
        if self.comm.size == 1:
            return rows
        rows = self.comm.gather(rows, root=0)
        if self.comm.rank != 0:
            return []
        order = {g.name: i for i, g in enumerate(self.scene.gauges)}
        return sorted((r for part in rows for r in part), key=lambda r: order[r[0]])
