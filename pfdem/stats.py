"""Mesh and partition statistics, as the lines ``pfdem mesh`` prints."""

from __future__ import annotations

from typing import TYPE_CHECKING

from pfdem.mesh import BOREHOLE, GRAIN_BOUNDARY, INTRAGRANULAR, OUTER, Mesh
from pfdem.mesh.topology import angles

if TYPE_CHECKING:
    from mpi4py import MPI

    from pfdem.partition import Partition


def mesh_statistics(mesh: Mesh) -> list[str]:
    lengths = mesh.edge_lengths()
    grains = ", ".join(f"{k} {v}" for k, v in mesh.grains_per_material().items())
    box = mesh.box_grains or {}
    tessellated = ", ".join(f"{k} {v}" for k, v in box.items())
    return [
        f"grains: {grains} in the specimen; {tessellated} ({sum(box.values())}) in the tessellated box",
        f"cells: {len(mesh.cells)} triangles, {len(mesh.points)} vertices ({3 * len(mesh.cells)} per-cell nodes)",
        f"cohesive edges: intragranular {mesh.count(INTRAGRANULAR)}, grain boundary {mesh.count(GRAIN_BOUNDARY)}",
        f"boundary edges: borehole {mesh.count(BOREHOLE)}, outer {mesh.count(OUTER)}",
        f"element size (edge length): {lengths.min():.4g} .. {lengths.max():.4g} m",
        f"minimum angle: {angles(mesh.points, mesh.cells).min():.2f} deg",
    ]


def partition_statistics(part: Partition, comm: MPI.Comm) -> list[str]:
    """Per-rank owned and ghost cells and the edge cut (collective)."""
    owned = int(part.owned.sum())
    ghost = int((~part.owned).sum())
    rows = comm.gather((owned, ghost), root=0)
    if comm.rank != 0:
        return []
    total = sum(r[0] for r in rows)
    lines = [f"rank {r}: {o} owned cells ({o / total:.1%}), {g} ghost cells" for r, (o, g) in enumerate(rows)]
    if comm.size > 1:
        imbalance = max(r[0] for r in rows) / (total / comm.size) - 1
        lines.append(f"partition: {comm.size} parts, edge cut {part.edge_cut}, imbalance {imbalance:.1%}")
    return lines
