"""Blocks of structured triangles for the contact tests: meshes the scene cannot describe
(several bodies, or two grains meeting along a straight boundary), run through the same
partition, model and stepper as every scene."""

from __future__ import annotations

import numpy as np
from mpi4py import MPI

from pfdem.mesh import Mesh
from pfdem.mesh.topology import classify_edges, edges_of
from pfdem.output import file_monitors
from pfdem.partition import distribute
from pfdem.scene import load_scene
from pfdem.solver.monitors import Probe
from pfdem.solver.stepper import Simulation


def block_mesh(blocks, h):
    """Rectangles (x0, y0, width, height, grain) split into right triangles of leg h, as one
    mesh. Blocks that touch along a side share its vertices (one body; grain boundary if the
    grains differ); blocks apart are separate bodies. Grain g has mineral g (0 feldspar,
    1 quartz)."""
    points, cells, grains = [], [], []
    for x0, y0, w, hgt, grain in blocks:
        nx, ny = round(w / h), round(hgt / h)
        gx, gy = np.meshgrid(x0 + np.arange(nx + 1) * h, y0 + np.arange(ny + 1) * h, indexing="ij")
        base = sum(len(p) for p in points)
        points.append(np.column_stack([gx.ravel(), gy.ravel()]))
        idx = base + np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
        p00, p10, p01, p11 = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel()
        cells += [np.column_stack([p00, p10, p11]), np.column_stack([p00, p11, p01])]
        grains += [np.full(2 * nx * ny, grain)]
    xy = np.concatenate(points)
    xy, inverse = np.unique(np.round(xy, 12), axis=0, return_inverse=True)  # shared sides share vertices
    cells = inverse.ravel()[np.concatenate(cells)]
    cell_grain = np.concatenate(grains)
    edges, cell_edges, edge_cells = edges_of(cells)
    kind = classify_edges(xy, edges, edge_cells, cell_grain, (0.0, 0.0), 0.0, 1e-12)
    return Mesh(points=xy, cells=cells, cell_grain=cell_grain, grain_mineral=np.array([0, 1]),
                materials=["feldspar", "quartz"], edges=edges, cell_edges=cell_edges, edge_cells=edge_cells,
                edge_kind=kind)


#: Cohesive edges that never break (and a penalty that needs no raising).
UNBREAKABLE = ["interfaces.intragranular.tensile_strength=1e10", "interfaces.intragranular.shear_strength=1e10",
               "interfaces.intragranular.mode_I_energy=1e10", "interfaces.intragranular.mode_II_energy=1e10"]


def block_scene(gauge, t_end, extra=()):
    """A scene for block meshes: no borehole load, a history row every step, one last frame."""
    # The geometry keys only describe the domain the gauge must lie in (the mesh is given).
    return load_scene("paper-baseline", [f"t_end={t_end!r}", "geometry.shape='rectangle'", "geometry.inner_radius=0",
                                         "geometry.size=[0.04, 0.04]", "explosive.load='none'", "output.every=0",
                                         "output.history_every=0", f"gauges.0.position={list(gauge)}",
                                         *UNBREAKABLE, *extra])


def simulate(mesh, scene, out, comm=MPI.COMM_WORLD, probe=None, **loads):
    """Distribute the mesh (given on rank 0), run the scene into ``out`` (histories and frames)
    and return the Simulation; ``probe(state)`` is called at every history row, ``loads`` are
    the Simulation's initial velocity and body acceleration."""
    part = distribute(mesh if comm.rank == 0 else None, comm, overlap=scene.contact.ghost_layers)
    sim = Simulation(scene, part, comm, **loads)
    run(sim, out, probe)
    return sim


def run(sim, out, probe=None):
    """Run ``sim`` writing its histories and frames into ``out``; ``probe(state)`` at every history row."""
    extra = [Probe(probe, sim.scene.output.history_every)] if probe is not None else []
    return sim.run(file_monitors(out, sim) + extra)


def twin_runs(tmp_path, mesh, scene, switch, **hooks):
    """Run ``scene`` on ``mesh`` twice, into tmp_path/True and tmp_path/False, calling
    ``switch(True)`` and then ``switch(False)`` before each (a setting compared on and off);
    returns {True: (out, sim), False: (out, sim)}."""
    runs = {}
    for on in (True, False):
        switch(on)
        out = tmp_path / str(on)
        out.mkdir(exist_ok=True)  # by every rank
        runs[on] = (out, simulate(mesh, scene, out, **hooks))
    return runs


def momentum(sim, v):
    """This rank's share of the total linear momentum sum m v (kg m/s per m)."""
    m = sim.model
    return (m.mass[m.advanced, None] * v[m.advanced]).sum(0)
