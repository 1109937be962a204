"""The cell pass fused with the kick and the drift is the leapfrog step, to the last bit.

Model.step_cells computes each cell's bulk force, adds its cohesive point forces and the
contact and wall forces, kicks its nodes and drifts them to the next step, in one read of the
cell. Run with the separate passes instead (cell forces, then kernels.kick, then, at the next
step, kernels.drift), every history row, frame and damage value must come out the same.
"""

import h5py
import numpy as np
import pytest

from pfdem.mesh import build_mesh
from pfdem.scene import load_scene
from pfdem.solver.stepper import Simulation
from tests.fragments import twin_runs

COARSE = ["t_end=2e-6", "geometry.h_outer=1.2e-3", "output.every=0.5e-6"]


@pytest.mark.parametrize("extra", [[], ["solver.time_step=adaptive", "contact.friction=0.5"]],
                         ids=["fixed-step", "adaptive-step-with-friction"])
def test_the_fused_cell_pass_changes_no_bit_of_a_fracturing_run(tmp_path, monkeypatch, extra):
    """Paper baseline to 2 us: damage, fragments, contact and the JWL wall load all act; with a
    new step size every 100 steps and friction, whose slip needs the last step's u."""
    scene = load_scene("paper-baseline", COARSE + extra)
    runs = twin_runs(tmp_path, build_mesh(scene), scene,
                     lambda fused: monkeypatch.setattr(Simulation, "fuse_cell_pass", fused))
    (a, fused), (b, separate) = runs[True], runs[False]
    assert fused.f_int is None and separate.f_int is not None  # the two ways did run
    assert fused.contact.on and fused.contact.rebuilds > 0
    assert (fused.model.edges.damage >= 1).sum() > 50  # edges broke
    if extra:
        assert fused.step.changes > 0 and fused.w_friction > 0
    for name in ("energy.csv", "gauges.csv", "load.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert np.array_equal(fused.model.edges.damage, separate.model.edges.damage)
    assert np.array_equal(fused.u, separate.u) and np.array_equal(fused.v, separate.v)
    with h5py.File(a / "fields.h5") as fa, h5py.File(b / "fields.h5") as fb:
        names = []
        fa.visit(lambda k: names.append(k) if isinstance(fa[k], h5py.Dataset) else None)
        assert len(names) > 4
        for k in names:
            assert np.array_equal(fa[k][()], fb[k][()]), k


def test_the_fused_cell_pass_with_contact_from_the_first_step(tmp_path, monkeypatch):
    """Two blocks meeting head-on: several bodies, so contact acts from step one, and an
    initial velocity instead of a wall load."""
    from tests.fragments import block_mesh, block_scene

    h = 0.25e-3
    mesh = block_mesh([(0, 0, 2e-3, 1e-3, 0), (2.05e-3, 0, 2e-3, 1e-3, 0)], h)
    scene = block_scene((1e-3, 0.5e-3), 8e-6)
    runs = twin_runs(tmp_path, mesh, scene, lambda fused: monkeypatch.setattr(Simulation, "fuse_cell_pass", fused),
                     initial_velocity=lambda X, C: np.where(X[:, :1] < 2.025e-3, 5.0, -5.0) * [1.0, 0.0])
    (a, fused), (b, separate) = runs[True], runs[False]
    assert fused.f_int is None and separate.f_int is not None
    left = fused.model.X[:, 0] < 2.025e-3
    assert fused.v[left, 0].mean() < -2.5  # the blocks met and bounced back
    for name in ("energy.csv", "gauges.csv"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
    assert np.array_equal(fused.u, separate.u) and np.array_equal(fused.v, separate.v)
