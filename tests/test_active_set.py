"""The active set skips only cells at rest: every output is the same to the last bit with it
on or off, on one rank and on two, and it does skip work while the wave crosses the ring."""

import json

import h5py
import numpy as np
import pytest
from conftest import run_pfdem

INTRINSIC = ["--set", "t_end=1.5e-6", "--set", "output.every=0.5e-6", "--set", "geometry.h_outer=1.2e-3"]
CONTINUOUS = INTRINSIC + ["--set", "interfaces.model='none'", "--set", "microstructure.kind='homogeneous'"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = {}
    for mesh, args in (("intrinsic", INTRINSIC), ("continuous", CONTINUOUS)):
        for ranks in ((1, 2) if mesh == "intrinsic" else (1,)):
            for on in ("true", "false"):
                d = tmp_path_factory.mktemp(f"{mesh}{ranks}{on}")
                r = run_pfdem("run", "paper-baseline", "-o", str(d), "-q", *args, "--set", f"solver.active_set={on}",
                              ranks=ranks)
                assert r.returncode == 0, r.stderr
                out[mesh, ranks, on == "true"] = d
    return out


def last_frame(d):
    with h5py.File(d / "fields.h5", "r") as f:
        frame = f["frames"][sorted(f["frames"])[-1]]
        return {name: frame[name][:] for name in frame}


@pytest.mark.parametrize("case", [("intrinsic", 1), ("intrinsic", 2), ("continuous", 1)])
def test_skipping_cells_at_rest_changes_no_bit_of_the_results(runs, case):
    on, off = runs[(*case, True)], runs[(*case, False)]
    for name in ("gauges.csv", "energy.csv", "load.csv"):
        assert (on / name).read_bytes() == (off / name).read_bytes(), name
    a, b = last_frame(on), last_frame(off)
    assert set(a) == set(b)
    for name in a:
        assert np.array_equal(a[name], b[name]), name
    s_on, s_off = (json.loads((d / "summary.json").read_text()) for d in (on, off))
    assert s_on["fracture"] == s_off["fracture"] and s_on["zones"] == s_off["zones"]
    # ... and yet it skipped work: the wave had not reached every cell from the start.
    assert s_on["active_set"]["skipped_cell_steps_fraction"] > 0.005
    assert s_off["active_set"]["skipped_cell_steps_fraction"] == 0.0


@pytest.mark.parametrize("mesh", ["intrinsic", "continuous"])
def test_the_lists_grown_step_by_step_are_the_lists_the_masks_give(tmp_path, mesh):
    """The computed cells and edges are merged in as cells wake, not re-selected from the masks
    every step: at every history row they are exactly what the masks select, in the same
    order, and the cells still to test are exactly the tested or ghost cells not yet live."""
    from mpi4py import MPI

    from pfdem.mesh import build_mesh
    from pfdem.partition import distribute
    from pfdem.scene import load_scene
    from pfdem.solver.active import waiting_cells
    from pfdem.solver.kernels.arrays import select
    from pfdem.solver.stepper import Simulation
    from tests.fragments import run

    args = [a for a in (INTRINSIC if mesh == "intrinsic" else CONTINUOUS) if a != "--set"]
    scene = load_scene("paper-baseline", args + ["output.history_every=0.02e-6"])
    checked = []

    def compare(state):
        a, m = state.sim.active, state.sim.model
        if not a.on:
            return
        keep = a.active if m.corners else a.live
        assert np.array_equal(m.computed.cells, select(m.bulk_cells, keep))
        if m.corners:
            assert np.array_equal(m.computed.edges, select(m.edges.in_kernel, a.edge_on))
        test, nlive = waiting_cells(a.tested, a.live, a.is_ghost)
        assert np.array_equal(np.sort(a.test), test) and nlive == a.nlive
        checked.append(len(m.computed.cells))

    part = distribute(build_mesh(scene), MPI.COMM_WORLD, overlap=scene.contact.ghost_layers)
    run(Simulation(scene, part, MPI.COMM_WORLD), tmp_path, probe=compare)
    assert len(checked) >= 3 and checked[-1] > checked[0]  # the lists did grow while checked
