"""Any rank count gives the serial run: a fracture scene with contact and friction (intrinsic
edges, and extrinsic ones cut as they fail) on 1, 3 and 4 ranks (oversubscribed on this 2-core
machine), with gauges, energies, every field of every
frame and the summary's figures equal to the serial run's (pfdem.output.compare with
``other_ranks``: serial order, totals to round-off). The 2-rank case runs in tests/mpi."""

import pytest
from conftest import run_pfdem

from pfdem.output.compare import differences

#: The coarse paper ring for 6 us: fully damaged edges, contact with friction from 1 us on.
SCENE = ["paper-baseline", "--set", "t_end=6e-6", "--set", "geometry.h_outer=1.2e-3", "--set", "contact.friction=0.3",
         "-q"]


#: Each cohesive model's scene: the extrinsic ring breaks everywhere within 3 us.
SCENES = {"intrinsic": SCENE, "extrinsic": [*SCENE[:2], "t_end=3e-6", *SCENE[3:], "--set",
                                            "interfaces.model='extrinsic'"]}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    runs = {}

    def of(model):
        if model not in runs:
            out = tmp_path_factory.mktemp(f"serial-{model}") / "out"
            scene = SCENES[model]
            r = run_pfdem("run", *scene[:1], "-o", str(out), *scene[1:])
            assert r.returncode == 0, r.stderr
            runs[model] = out
        return runs[model]
    return of


@pytest.mark.parametrize("model", list(SCENES))
@pytest.mark.parametrize("ranks", [3, 4])
def test_a_fracture_run_with_contact_on_any_rank_count_equals_the_serial_run(serial, tmp_path, ranks, model):
    import json

    out = tmp_path / "out"
    scene = SCENES[model]
    r = run_pfdem("run", *scene[:1], "-o", str(out), *scene[1:], ranks=ranks)
    assert r.returncode == 0, r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ranks"] == ranks and sum(summary["fracture"]["broken"].values()) > 100
    assert summary["contact"]["pair_evaluations"] > 0
    assert differences(serial(model), out, other_ranks=True) == []
