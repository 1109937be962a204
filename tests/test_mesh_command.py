"""`pfdem mesh` end to end, serial and on 2 ranks: statistics, partition, mesh.xdmf read back."""

import re

import meshio
import numpy as np
import pytest
from conftest import run_pfdem


@pytest.mark.parametrize("ranks", [1, 2])
def test_mesh_command_writes_a_readable_mesh(tmp_path, ranks):
    out = tmp_path / f"out{ranks}"
    r = run_pfdem("mesh", "paper-baseline", "-o", str(out), ranks=ranks)
    assert r.returncode == 0, r.stderr
    cells = int(re.search(r"cells: (\d+) triangles", r.stdout).group(1))
    for needle in ("grains: feldspar", "cohesive edges: intragranular", "minimum angle", "element size"):
        assert needle in r.stdout
    owned = [int(x) for x in re.findall(r"rank \d+: (\d+) owned", r.stdout)]
    assert len(owned) == ranks and sum(owned) == cells
    assert max(owned) <= 1.1 * cells / ranks
    if ranks == 2:
        assert int(re.search(r"edge cut (\d+)", r.stdout).group(1)) > 0
        assert all(int(g) > 0 for g in re.findall(r"(\d+) ghost cells", r.stdout))
    m = meshio.read(out / "mesh.xdmf")
    assert len(m.cells_dict["triangle"]) == cells
    data = {k: np.concatenate(v) for k, v in m.cell_data.items()}
    assert set(data) >= {"grain", "mineral", "rank"}
    assert sorted(np.unique(data["rank"])) == list(range(ranks))
    assert np.array_equal(np.sort(data["cell_id"]), np.arange(cells))
    assert (out / "scene.toml").exists()


def test_ptscotch_and_simple_partitioners(tmp_path):
    for name in ("ptscotch", "simple"):
        r = run_pfdem("mesh", "paper-homogeneous", "-o", str(tmp_path / name), "--partitioner", name, ranks=2)
        assert r.returncode == 0, r.stderr
    r = run_pfdem("mesh", "paper-homogeneous", "-o", str(tmp_path / "x"), "--partitioner", "chaco")
    assert r.returncode == 2 and "--partitioner" in r.stderr
