"""Parallel HDF5 + XDMF writing of per-cell-node triangle grids (the FDEM layout).

Every triangle has its own three nodes, so each rank writes the rows of its owned
cells at its offset (an exclusive prefix sum of the owned counts) and no rank ever
holds the whole mesh. The XDMF file is written by rank 0 to a temporary name and
renamed, so a reader never sees half a file.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import h5py
    from mpi4py import MPI

    from pfdem.partition import Partition


def open_h5(path: Path, comm: MPI.Comm, mode: str = "w") -> h5py.File:
    """An h5py file for writing (``mode`` "w" new, "r+" an existing one), with the MPI-IO driver
    when there is more than one rank, and without HDF5's file lock: a reader (h5py, meshio,
    ParaView) may open it while the run writes it and read the frames flushed so far (with the
    lock it was refused: "unable to lock file")."""
    import h5py

    if comm.size > 1:
        if not h5py.get_config().mpi:
            from pfdem.errors import PfdemError

            raise PfdemError("h5py was built without MPI: install the MPI build (Debian: python3-h5py-mpi)")
        return _unlocked(h5py, path, comm.rank, mode, driver="mpio", comm=comm)
    return _unlocked(h5py, path, comm.rank, mode)


def _unlocked(h5py, path: Path, rank: int, mode: str = "w", **kw) -> h5py.File:
    """h5py.File(path, mode, locking=False), or with a one-line warning and the lock where this
    h5py (< 3.5) or HDF5 (1.12.0, < 1.10.7) cannot open a file without it."""
    try:
        return h5py.File(path, mode, locking=False, **kw)
    except (TypeError, ValueError) as exc:
        if "lock" not in str(exc):
            raise
        if rank == 0:
            import sys

            print(f"pfdem: warning: this h5py {h5py.version.version} / HDF5 {h5py.version.hdf5_version} locks "
                  f"{path.name} while the run writes it: it can be read once the run has ended", file=sys.stderr)
        return h5py.File(path, mode, **kw)


def number_type(dtype: np.dtype) -> tuple[str, int]:
    """The XDMF NumberType and Precision of a numpy dtype: ("Int", 4) for int32, ("Float", 8) for
    float64, and so on (UInt, Char for 1-byte integers)."""
    dtype = np.dtype(dtype)
    if dtype.kind == "f":
        return "Float", dtype.itemsize
    if dtype.kind in "iu" and dtype.itemsize == 1:
        return ("Char" if dtype.kind == "i" else "UChar"), 1
    if dtype.kind == "i":
        return "Int", dtype.itemsize
    if dtype.kind == "u":
        return "UInt", dtype.itemsize
    raise ValueError(f"no XDMF number type for {dtype}")


def offsets(comm: MPI.Comm, count: int) -> tuple[int, int]:
    """(first row of this rank, total rows) for ``count`` rows per rank."""
    from mpi4py import MPI

    start = comm.exscan(count, op=MPI.SUM) if comm.size > 1 else 0
    total = comm.allreduce(count, op=MPI.SUM) if comm.size > 1 else count
    return (start or 0), total


def write_mesh(out: Path, partition: Partition, comm: MPI.Comm, name: str = "mesh") -> Path:
    """``OUT/mesh.h5`` + ``OUT/mesh.xdmf``: owned triangles with cell fields grain, mineral, rank, cell_id."""
    owned = partition.owned_cells
    order = owned[np.argsort(partition.cell_id[owned])]
    n = len(order)
    start, total = offsets(comm, n)
    h5path = out / f"{name}.h5"
    fields = {
        "grain": partition.cell_grain[order].astype(np.int32),
        "mineral": partition.cell_mineral[order].astype(np.int32),
        "rank": np.full(n, comm.rank, np.int32),
        "cell_id": partition.cell_id[order].astype(np.int32),
    }
    with open_h5(h5path, comm) as f:
        geometry = f.create_dataset("geometry", (3 * total, 2), dtype="f8")
        topology = f.create_dataset("topology", (total, 3), dtype="i4")
        geometry[3 * start : 3 * (start + n)] = partition.cell_xy[order].reshape(-1, 2)
        topology[start : start + n] = (3 * start + np.arange(3 * n, dtype=np.int32)).reshape(-1, 3)
        for key, value in fields.items():
            f.create_dataset(key, (total,), dtype="i4")[start : start + n] = value
        f.attrs["materials"] = ",".join(partition.materials)
    xdmf = out / f"{name}.xdmf"
    if comm.rank == 0:
        write_xdmf(xdmf, h5path.name, total, list(fields))
    comm.Barrier()
    return xdmf


def write_xdmf(path: Path, h5name: str, cells: int, cell_fields: list[str]) -> None:
    attributes = "".join(
        f'''      <Attribute Name="{k}" AttributeType="Scalar" Center="Cell">
        <DataItem Dimensions="{cells}" NumberType="Int" Precision="4" Format="HDF">{h5name}:/{k}</DataItem>
      </Attribute>
'''
        for k in cell_fields
    )
    text = f'''<?xml version="1.0"?>
<Xdmf Version="3.0">
  <Domain>
    <Grid Name="mesh" GridType="Uniform">
      <Topology TopologyType="Triangle" NumberOfElements="{cells}">
        <DataItem Dimensions="{cells} 3" NumberType="Int" Precision="4" Format="HDF">{h5name}:/topology</DataItem>
      </Topology>
      <Geometry GeometryType="XY">
        <DataItem Dimensions="{3 * cells} 2" NumberType="Float" Precision="8" Format="HDF">{h5name}:/geometry</DataItem>
      </Geometry>
{attributes}    </Grid>
  </Domain>
</Xdmf>
'''
    tmp = path.with_suffix(".xdmf.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
