"""The field writer keeps every frame it has written readable, and its index stays exact."""

import meshio
import numpy as np
from mpi4py import MPI

from pfdem.output.fields import FieldWriter


def test_the_xdmf_index_made_frame_by_frame_is_the_index_made_from_scratch(tmp_path):
    """The writer makes each frame's XDMF text once and reuses it when it rewrites the index
    after every frame. The file must be what making every frame's text anew gives, byte for
    byte, and read back with every frame's time and fields."""
    rng = np.random.default_rng(1)
    n, m = 7, 5
    writer = FieldWriter(tmp_path, MPI.COMM_WORLD, rng.random((n, 3, 2)), {"grain": np.arange(n, dtype=np.int32)},
                         rng.random((m, 2, 2)), {"kind": np.zeros(m, np.int32)})
    times = [0.0, 1e-7, 2.5e-7, 4e-7]
    for t in times:
        writer.write(t, {"displacement": rng.random((3 * n, 2))}, {"von_mises": rng.random(n)},
                     {"damage": rng.random(m)})
    incremental = (tmp_path / "fields.xdmf").read_bytes()
    writer._grid_texts = {"bulk": [], "cohesive": []}  # forget the texts: all made anew
    writer._write_xdmf()
    writer.close()
    assert (tmp_path / "fields.xdmf").read_bytes() == incremental
    with meshio.xdmf.TimeSeriesReader(tmp_path / "fields.xdmf") as reader:
        reader.read_points_cells()
        assert reader.num_steps == len(times)
        for k, t in enumerate(times):
            when, point_data, cell_data = reader.read_data(k)
            assert when == t and point_data["displacement"].shape == (3 * n, 2)
            assert cell_data["von_mises"][0].shape == (n,)
