"""``fields.h5`` + ``fields.xdmf``: the time series ParaView opens.

Two grids: ``bulk`` (triangles, each with its own three nodes; ``displacement`` and
``velocity`` on nodes, ``stress`` [sxx, syy, sxy], ``von_mises``, ``grain``,
``mineral`` on cells) and ``cohesive`` (one line per cohesive edge; ``damage``,
``broken``, ``kind``, ``mode``, ``failure_time``). Every rank writes the rows of its owned
cells and edges at its offset, in serial id order; each frame is flushed to disk and the
XDMF index is rewritten (temporary name, then rename) as soon as the frame is complete, so
a killed run keeps every frame written before. Each attribute's XDMF number type follows
its array's dtype.

Creating a dataset is collective in parallel HDF5, so every rank writes every field of a
grid, with no rows where it owns none (the cohesive grid exists when any rank has an edge).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pfdem.laws.elasticity import von_mises
from pfdem.output.xdmf import number_type, offsets, open_h5
from pfdem.solver.monitors import Every, Monitor, StepState

if TYPE_CHECKING:
    from mpi4py import MPI

    from pfdem.solver.stepper import Simulation


class FieldWriter:
    """The two grids' datasets in ``fields.h5`` and their XDMF index (module docstring)."""

    def __init__(self, out: Path, comm: MPI.Comm, cell_xy: np.ndarray, cell_static: dict, edge_xy: np.ndarray,
                 edge_static: dict, resume: bool = False):
        """``cell_xy`` (n, 3, 2): reference nodes of the owned cells in output order; ``edge_xy``
        (m, 2, 2) likewise for the owned cohesive edges (m may be 0 on some ranks or all).
        ``resume``: the file exists (a restart): opened as it is, the frames restored by
        :meth:`resume`."""
        self.comm, self.out = comm, out
        self.h5path, self.xdmf = out / "fields.h5", out / "fields.xdmf"
        self.n = len(cell_xy)
        self.start, self.total = offsets(comm, self.n)
        self.has_edges = comm.allreduce(len(edge_xy)) > 0
        if resume:
            try:
                self.f = open_h5(self.h5path, comm, "r+")
            except OSError as exc:
                from pfdem.errors import SceneError

                raise SceneError(f"--restart {out}: cannot open {self.h5path.name} to continue it ({exc})") from None
        else:
            self.f = open_h5(self.h5path, comm)
        if self.has_edges:
            self.m = len(edge_xy)
            self.estart, self.etotal = offsets(comm, self.m)
        self.cell_static = {k: v.dtype for k, v in cell_static.items()}
        self.edge_static = {k: v.dtype for k, v in edge_static.items()}
        self.frames: list[tuple[float, dict, dict, dict]] = []  # time, node, cell and edge fields' (shape, dtype)
        # Each frame's XDMF text per grid, made once: the index is rewritten whole after every
        # frame, and re-making every frame's text each time made a long run's output quadratic.
        self._grid_texts: dict[str, list[bytes]] = {"bulk": [], "cohesive": []}
        if not resume:
            self._static(cell_xy, cell_static, edge_xy, edge_static)

    def _static(self, cell_xy: np.ndarray, cell_static: dict, edge_xy: np.ndarray, edge_static: dict) -> None:
        """The grids' geometry, topology and fields that do not change."""
        self._rows("bulk/geometry", cell_xy.reshape(-1, 2), 3)
        self._rows("bulk/topology", (3 * self.start + np.arange(3 * self.n, dtype=np.int32)).reshape(-1, 3), 1)
        for k, v in cell_static.items():
            self._rows(f"bulk/{k}", v, 1)
        if self.has_edges:
            self._rows("cohesive/geometry", edge_xy.reshape(-1, 2), 2, edge=True)
            self._rows("cohesive/topology", (2 * self.estart + np.arange(2 * self.m, dtype=np.int32)).reshape(-1, 2),
                       1, edge=True)
            for k, v in edge_static.items():
                self._rows(f"cohesive/{k}", v, 1, edge=True)
        self.f.flush()

    def resume(self) -> None:
        """After a restart restored ``frames``: the frames a killed run wrote after its checkpoint
        removed (collective), the XDMF index written for the frames kept."""
        later = sorted(k for k in self.f.get("frames", {}) if int(k) >= len(self.frames))
        for k in later:
            del self.f[f"frames/{k}"]
        self.f.flush()
        if self.comm.rank == 0:
            self._write_xdmf()

    def _rows(self, name: str, data: np.ndarray, per: int, edge: bool = False):
        start, total = (self.estart, self.etotal) if edge else (self.start, self.total)
        shape = (per * total,) + data.shape[1:]
        d = self.f.create_dataset(name, shape, dtype=data.dtype)
        d[per * start : per * start + len(data)] = data

    def write(self, t: float, node_fields: dict, cell_fields: dict, edge_fields: dict) -> None:
        """One frame: node fields (3n, 2) in per-cell-node order, cell fields (n, ...), edge fields (m, ...)."""
        k = len(self.frames)
        base = f"frames/{k:06d}"
        for name, v in node_fields.items():
            self._rows(f"{base}/{name}", v, 3)
        for name, v in cell_fields.items():
            self._rows(f"{base}/{name}", v, 1)
        if self.has_edges:
            for name, v in edge_fields.items():
                self._rows(f"{base}/{name}", v, 1, edge=True)
        self.f.flush()

        def kinds(fields):
            return {n: (v.shape[1:], v.dtype) for n, v in fields.items()}

        self.frames.append((t, kinds(node_fields), kinds(cell_fields), kinds(edge_fields)))
        if self.comm.rank == 0:
            self._write_xdmf()
        if self.comm.size > 1:  # no MPI call in a serial time loop
            self.comm.Barrier()

    def close(self) -> None:
        self.f.close()

    # ------------------------------------------------------------------ XDMF text
    def _item(self, path: str, dims: tuple, number: str, precision: int) -> str:
        d = " ".join(str(x) for x in dims)
        return (f'<DataItem Dimensions="{d}" NumberType="{number}" Precision="{precision}" Format="HDF">'
                f'{self.h5path.name}:/{path}</DataItem>')

    def _attribute(self, name, path, center, rows, shape, number, precision) -> str:
        kind = "Scalar" if not shape else ("Vector" if shape == (2,) else "Matrix")
        return (f'        <Attribute Name="{name}" AttributeType="{kind}" Center="{center}">'
                f'{self._item(path, (rows,) + tuple(shape), number, precision)}</Attribute>\n')

    def _grid(self, name, t, k, nodes_per, rows, node_f, cell_f, static) -> str:
        topo = "Triangle" if nodes_per == 3 else "Polyline"
        extra = ' NodesPerElement="2"' if nodes_per == 2 else ""
        text = (f'      <Grid Name="{name}" GridType="Uniform">\n        <Time Value="{t!r}"/>\n'
                f'        <Topology TopologyType="{topo}" NumberOfElements="{rows}"{extra}>'
                f'{self._item(f"{name}/topology", (rows, nodes_per), "Int", 4)}</Topology>\n'
                f'        <Geometry GeometryType="XY">'
                f'{self._item(f"{name}/geometry", (nodes_per * rows, 2), "Float", 8)}</Geometry>\n')
        for s, dtype in static.items():
            text += self._attribute(s, f"{name}/{s}", "Cell", rows, (), *number_type(dtype))
        for n, (shape, dtype) in node_f.items():
            text += self._attribute(n, f"frames/{k:06d}/{n}", "Node", nodes_per * rows, shape, *number_type(dtype))
        for n, (shape, dtype) in cell_f.items():
            text += self._attribute(n, f"frames/{k:06d}/{n}", "Cell", rows, shape, *number_type(dtype))
        return text + "      </Grid>\n"

    def _write_xdmf(self) -> None:
        parts = [b'<?xml version="1.0"?>\n<Xdmf Version="3.0">\n  <Domain>\n']
        # meshio's TimeSeriesReader reads the last temporal collection: bulk goes last.
        grids = [("bulk", 3, self.total, self.cell_static)]
        if self.has_edges:
            grids.insert(0, ("cohesive", 2, self.etotal, self.edge_static))
        for name, per, rows, static in grids:
            texts = self._grid_texts[name]
            for k in range(len(texts), len(self.frames)):  # the frames not yet made into text
                t, node_f, bulk_f, edge_f = self.frames[k]
                texts.append(self._grid(name, t, k, per, rows, node_f if name == "bulk" else {},
                                        bulk_f if name == "bulk" else edge_f, static).encode())
            parts.append(f'    <Grid Name="{name}" GridType="Collection" CollectionType="Temporal">\n'.encode())
            parts.extend(texts)
            parts.append(b"    </Grid>\n")
        parts.append(b"  </Domain>\n</Xdmf>\n")
        tmp = self.xdmf.with_suffix(".xdmf.tmp")
        tmp.write_bytes(b"".join(parts))
        os.replace(tmp, self.xdmf)


class Frames(Monitor):
    """The field frames (module docstring), at every ``output.every`` of simulated time (0: the last
    step only) and at t = 0. Collectives: the parallel HDF5 writes of each frame."""

    writes = True

    def __init__(self, out: Path, sim: Simulation, resume: bool = False):
        m, part, scene = sim.model, sim.part, sim.scene
        self.model, self.fields = m, set(scene.output.fields)
        owned = m.owned_cells[np.argsort(part.cell_id[m.owned_cells])]
        self.cells = owned
        self.nodes = m.cell_nodes[owned].ravel()
        static = {"grain": part.cell_grain[owned].astype(np.int32),
                  "mineral": part.cell_mineral[owned].astype(np.int32),
                  "cell_id": part.cell_id[owned].astype(np.int32)}
        coh = m.edges
        oe = np.flatnonzero(coh.owned)
        self.edges = oe[np.argsort(coh.id[oe])]
        edge_static = {"kind": coh.kind[self.edges].astype(np.int32), "edge_id": coh.id[self.edges].astype(np.int32)}
        self.writer = FieldWriter(out, sim.comm, part.cell_xy[owned], static, m.X[coh.node_a[self.edges]], edge_static,
                                  resume)
        self.schedule = Every(scene.output.every, zero_is_each_step=False)

    def resume(self, state: StepState) -> None:
        self.writer.resume()

    def __call__(self, state: StepState) -> None:
        m, fields, cells = self.model, self.fields, self.cells
        u, v = state.u, state.v
        node_f, cell_f, edge_f = {}, {}, {}
        if "displacement" in fields:
            node_f["displacement"] = u[self.nodes]
        if "velocity" in fields:
            node_f["velocity"] = v[self.nodes]
        if fields & {"stress", "von_mises"}:
            stress = m.cell_stress(u, cells)
            if "stress" in fields:
                cell_f["stress"] = stress
            if "von_mises" in fields:
                cell_f["von_mises"] = von_mises(stress, m.nu[cells])
        if self.writer.has_edges and "damage" in fields:
            coh = m.edges
            d = coh.edge_damage()[self.edges]
            edge_f["damage"] = d
            edge_f["broken"] = (d >= 1.0).astype(np.int32)
            edge_f["mode"] = coh.edge_mode()[self.edges].astype(np.int32)
            edge_f["failure_time"] = np.nan_to_num(coh.failure_time[self.edges], nan=-1.0)
        self.writer.write(state.t, node_f, cell_f, edge_f)

    def close(self) -> None:
        self.writer.close()
