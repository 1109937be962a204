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
