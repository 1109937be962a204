"""A scene without cohesive edges skips everything they need: it runs a continuous mesh."""

import numpy as np
from mpi4py import MPI

from pfdem.mesh import build_mesh
from pfdem.partition import distribute
from pfdem.scene import load_scene
from pfdem.solver.contact import Contact, ghost_layers
from pfdem.solver.model import Model


def model_of(*overrides):
    scene = load_scene("paper-baseline", list(overrides))
    mesh = build_mesh(scene)
    return scene, mesh, Model(scene, distribute(mesh, MPI.COMM_WORLD, overlap=ghost_layers(scene)))


def test_a_scene_without_cohesive_edges_has_a_node_per_vertex_and_no_cohesive_state():
    scene, mesh, m = model_of("interfaces.model='none'", "microstructure.kind='homogeneous'")
    # One node per mesh vertex, shared by its cells: a third of the intrinsic mesh's nodes.
    assert m.nnodes == len(mesh.points) and m.nnodes < len(mesh.cells)
    assert np.array_equal(np.sort(np.unique(m.cell_nodes)), np.arange(m.nnodes))
    # No cohesive edges, damage, point forces or slots; no contact, and one ghost layer only.
    assert m.edges.count == 0 and len(m.edges.in_kernel) == 0
    for name in ("damage", "dn", "ds", "point_force", "couple", "slot", "side"):
        assert getattr(m.edges, name).size == 0, name
    assert ghost_layers(scene) == 1 and not Contact(scene, m, m.part, MPI.COMM_WORLD).enabled
    # And the same ring with intrinsic edges has three nodes per cell and a cohesive state.
    _, mesh_i, mi = model_of()
    assert mi.nnodes == 3 * len(mesh_i.cells) and mi.edges.count > 0 and len(mi.edges.damage) == 2 * mi.edges.count
