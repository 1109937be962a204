"""The field writer keeps every frame it has written readable, and its index stays exact."""

import os
import subprocess
import sys
import time

import h5py
import meshio
import numpy as np
import pytest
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


@pytest.mark.parametrize("ranks", [1, 2])
def test_the_frames_written_so_far_can_be_read_while_the_run_writes(tmp_path, ranks):
    """A run is watched as it goes: while it writes, fields.h5 opens in h5py and fields.xdmf in
    meshio (ParaView's way in: the XDMF index, then the HDF5 file), and the frames flushed so far
    read back whole; then the run finishes untroubled, with every frame. A reader that opens the
    file in the instant a frame is being written may be told that it is truncated (HDF5 without
    SWMR, which parallel HDF5 lacks, promises no more): it opens again a moment later."""
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "pfdem", "run", "paper-baseline", "-o", str(out), "-q", "--set", "t_end=12e-6",
           "--set", "output.every=0.25e-6", "--set", "geometry.h_outer=1.2e-3"]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), *cmd]
    run = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=os.environ.copy())
    seen, refused = [], []
    try:
        deadline = time.monotonic() + 300
        while run.poll() is None and time.monotonic() < deadline:
            if (out / "fields.xdmf").exists():
                try:
                    with h5py.File(out / "fields.h5", "r") as f:
                        frames = sorted(f["frames"]) if "frames" in f else []
                        if len(frames) >= 2:
                            stress = f[f"frames/{frames[1]}/stress"][:]
                            seen.append((len(frames), stress.shape, bool(np.isfinite(stress).all())))
                    with meshio.xdmf.TimeSeriesReader(str(out / "fields.xdmf")) as reader:
                        reader.read_points_cells()
                        _, point_data, _ = reader.read_data(0)
                        assert np.isfinite(point_data["displacement"]).all()
                except OSError as exc:  # opened while a frame was being written
                    assert "truncated" in str(exc) or "unable to open" in str(exc).lower(), exc
                    refused.append(str(exc))
                if len(seen) >= 2:
                    break
            time.sleep(0.2)
        assert run.poll() is None, "the run ended before it could be watched: make it longer"
    finally:
        _, err = run.communicate(timeout=600)
    assert run.returncode == 0, err
    assert len(seen) >= 2 and all(ok for *_, ok in seen), seen
    with h5py.File(out / "fields.h5", "r") as f:
        assert len(f["frames"]) == 49 > seen[-1][0]  # 12 us every 0.25 us, and t = 0


def test_runs_on_other_rank_counts_may_differ_by_round_off_only_in_summed_figures(tmp_path):
    """pfdem.output.compare --other-ranks: a figure reduced from each rank's share (a crack
    length, the preference, a zone's crack length) may differ in its last bits; a count or a
    crushed radius may not, nor may a summed figure by more than round-off."""
    import json

    from pfdem.output.compare import summary_differences

    base = {"fracture": {"gb_preference": 1.7397589106165425, "broken": {"intragranular": 240}},
            "zones": {"radial_crack_length_m": 0.017023560348783946, "crushed_radius_m": 2.031875e-3,
                      "radial_cracks": 7}}

    def write(name, **changes):
        folder = tmp_path / name
        folder.mkdir()
        data = json.loads(json.dumps(base))
        for key, value in changes.items():
            group, figure = key.split("__")
            data[group][figure] = value
        (folder / "summary.json").write_text(json.dumps(data))
        return folder

    a = write("a")
    assert summary_differences(a, write("b", fracture__gb_preference=1.7397589106165432,
                                        zones__radial_crack_length_m=0.01702356034878395), other_ranks=True) == []
    assert summary_differences(a, write("c", fracture__gb_preference=1.7397589106165432)) != []  # same ranks: exact
    assert summary_differences(a, write("d", zones__radial_cracks=8), other_ranks=True) != []
    assert summary_differences(a, write("e", fracture__gb_preference=1.74), other_ranks=True) != []


def test_an_h5py_that_cannot_drop_the_lock_writes_locked_with_one_warning(tmp_path, capsys):
    """h5py < 3.5 has no ``locking`` argument: the file is still written, locked, and the user
    is told once that it can be read only after the run."""
    from pfdem.output.xdmf import _unlocked

    class OldH5py:
        class version:
            version, hdf5_version = "3.4.0", "1.10.6"

        @staticmethod
        def File(path, mode, **kw):
            if "locking" in kw:
                raise TypeError("__init__() got an unexpected keyword argument 'locking'")
            return h5py.File(path, mode, **kw)

    with _unlocked(OldH5py, tmp_path / "fields.h5", 0) as f:
        f["x"] = np.arange(3)
    err = capsys.readouterr().err
    assert err.count("pfdem: warning") == 1 and "locks fields.h5" in err
    with h5py.File(tmp_path / "fields.h5", "r") as f:
        assert list(f["x"][:]) == [0, 1, 2]
