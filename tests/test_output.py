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


def write_frames(tmp_path, edges: int, times):
    """A field writer of 7 cells and ``edges`` cohesive edges, with a frame at each of ``times``:
    a float node field, a float cell field, and on the edges a float and an int32 field."""
    rng = np.random.default_rng(2)
    n = 7
    writer = FieldWriter(tmp_path, MPI.COMM_WORLD, rng.random((n, 3, 2)), {"grain": np.arange(n, dtype=np.int32)},
                         rng.random((edges, 2, 2)), {"kind": np.zeros(edges, np.int32)})
    for t in times:
        edge_fields = {"damage": rng.random(edges), "mode": np.ones(edges, np.int32)} if edges else {}
        writer.write(t, {"displacement": rng.random((3 * n, 2))}, {"von_mises": rng.random(n)}, edge_fields)
    writer.close()


def test_the_frame_times_are_the_bulk_grids_with_or_without_a_cohesive_grid(tmp_path):
    """pfdem plot picks its frames by time: a continuous mesh writes no cohesive grid, so every
    time listed is a frame of its own."""
    from pfdem.plot import frame_times

    times = [0.0, 1e-7, 2.5e-7, 4e-7, 6e-7]
    for edges in (0, 5):
        out = tmp_path / str(edges)
        out.mkdir()
        write_frames(out, edges, times)
        assert frame_times(out).tolist() == times


def test_each_xdmf_attribute_declares_its_arrays_number_type(tmp_path):
    """The number type of every attribute follows its dataset's dtype (an int32 field read as
    8-byte floats would be garbage in ParaView)."""
    import xml.etree.ElementTree as ET

    import h5py

    write_frames(tmp_path, 5, [0.0, 1e-7])
    root = ET.parse(tmp_path / "fields.xdmf").getroot()
    with h5py.File(tmp_path / "fields.h5", "r") as f:
        attributes = root.iter("Attribute")
        checked = set()
        for a in attributes:
            item = a.find("DataItem")
            data = f[item.text.split(":")[1]]
            expected = {"f8": ("Float", "8"), "i4": ("Int", "4")}[data.dtype.str[1:]]
            assert (item.get("NumberType"), item.get("Precision")) == expected, a.get("Name")
            checked.add(a.get("Name"))
    assert {"mode", "damage", "kind", "grain", "displacement", "von_mises"} <= checked
