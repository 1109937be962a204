"""MPI helpers shared by the partition, the ghost exchange and contact: star forests of per-point
values, and errors raised on one rank.

A PETSc star forest (SF) joins *roots* (values a rank owns) with *leaves* (the copies other
ranks hold). The DMPlex point SF has a leaf for every ghost point (cell, edge or vertex a rank
holds but another owns); the migration SF of ``DMPlex.distribute`` has the serial mesh's
points as roots. :func:`broadcast` moves owners' values to the leaves, :func:`reduce`
combines the leaves' values at the owners; both take per-point arrays of one row per point
(any number of columns), the MPI type following the array's dtype.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from mpi4py import MPI
    from petsc4py import PETSc


def _row_type(array: np.ndarray):
    """The MPI datatype of one row of ``array`` (its first axis indexes the points)."""
    from mpi4py import MPI

    base = {np.dtype(np.int64): MPI.INT64_T, np.dtype(np.int32): MPI.INT32_T,
            np.dtype(np.float64): MPI.DOUBLE}[array.dtype]
    per_row = int(np.prod(array.shape[1:])) if array.ndim > 1 else 1
    if per_row == 1:
        return base, False
    return base.Create_contiguous(per_row).Commit(), True


def broadcast(sf: PETSc.SF, root: np.ndarray, leaf: np.ndarray) -> None:
    """leaf[l] = root[r] for every edge (r -> l) of the star forest (C-contiguous arrays of one
    dtype and row shape; ``root`` and ``leaf`` may be the same array)."""
    from mpi4py import MPI

    unit, derived = _row_type(root)
    try:
        sf.bcastBegin(unit, root.reshape(-1), leaf.reshape(-1), MPI.REPLACE)
        sf.bcastEnd(unit, root.reshape(-1), leaf.reshape(-1), MPI.REPLACE)
    finally:
        if derived:
            unit.Free()


def reduce(sf: PETSc.SF, leaf: np.ndarray, root: np.ndarray, op: MPI.Op) -> None:
    """root[r] = op(root[r], leaf[l]) over the leaves l of each root r (an MPI reduction op)."""
    unit, derived = _row_type(leaf)
    try:
        sf.reduceBegin(unit, leaf.reshape(-1), root.reshape(-1), op)
        sf.reduceEnd(unit, leaf.reshape(-1), root.reshape(-1), op)
    finally:
        if derived:
            unit.Free()


class PointForest:
    """The point star forest of a distributed DMPlex: the chart's ``size`` points, the local ghost
    points (``leaves``, sorted as PETSc gives them), and each ghost's owner rank and point there.
    On one rank there are no ghosts and no communication."""

    def __init__(self, dm: PETSc.DMPlex, comm: MPI.Comm):
        self.comm = comm
        pstart, pend = dm.getChart()
        self.size = pend - pstart
        self.sf = dm.getPointSF() if comm.size > 1 else None
        if self.sf is None:
            self.leaves = np.zeros(0, np.int64)
            self.owners = np.zeros((0, 2), np.int64)
            return
        _, leaves, remote = self.sf.getGraph()
        self.leaves = np.asarray(leaves, np.int64)
        self.owners = np.asarray(remote, np.int64).reshape(-1, 2)  # (rank, point) of each leaf

    def owned(self, start: int, end: int) -> np.ndarray:
        """Ownership of the points start..end-1: those that are not ghosts."""
        owned = np.ones(end - start, bool)
        leaves = self.leaves
        owned[leaves[(leaves >= start) & (leaves < end)] - start] = False
        return owned

    def broadcast(self, root: np.ndarray, leaf: np.ndarray | None = None) -> np.ndarray:
        """Per-point values (one row per chart point) with every ghost's row the owner's: into
        ``leaf`` (a copy of ``root`` by default), which is returned (collective)."""
        leaf = root.copy() if leaf is None else leaf
        if self.sf is not None:
            broadcast(self.sf, root, leaf)
        return leaf

    def reduce(self, leaf: np.ndarray, root: np.ndarray, op: MPI.Op) -> np.ndarray:
        """Per-point values with every owner's row combined by ``op`` with its ghosts' rows (collective)."""
        if self.sf is not None:
            reduce(self.sf, leaf, root, op)
        return root


def stop_all_if_alone(exc: BaseException, comm: MPI.Comm | None = None) -> None:
    """The one place an error raised on this rank alone stops every rank.

    A collective error (a :class:`~pfdem.errors.PfdemError` with ``collective`` set: every
    rank raises it at once) returns to the caller, which reports it once. Any other error,
    with more than one rank running, is printed by this rank (the message of a pfdem error,
    else the traceback) and ``MPI_Abort`` ends every rank with its exit status: the others
    would otherwise wait for ever in their next collective. PyFR does the same.
    """
    from pfdem.errors import PfdemError

    if getattr(exc, "collective", False):
        return
    if comm is None:
        if "mpi4py.MPI" not in sys.modules:
            return
        comm = sys.modules["mpi4py.MPI"].COMM_WORLD
    if comm.size == 1:
        return
    if isinstance(exc, PfdemError):
        print(f"pfdem: error: {exc} (on rank {comm.rank} of {comm.size}; all ranks stopped)", file=sys.stderr)
        code = exc.exit_code
    elif isinstance(exc, KeyboardInterrupt):
        code = 130
    else:
        import traceback

        traceback.print_exception(exc)
        code = 1
    sys.stderr.flush()
    comm.Abort(code)
