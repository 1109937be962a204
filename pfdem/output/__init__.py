"""Every file a run writes: the resolved scene, parallel HDF5 + XDMF for ParaView, the CSV
histories and the summary; and ``pfdem mesh``'s mesh file.

The writers of a run are monitors of its integrator (:mod:`pfdem.solver.monitors`):
:class:`~pfdem.output.histories.Histories`, :class:`~pfdem.output.fields.Frames` and
:class:`~pfdem.output.summary.Summary`; :func:`run_monitors` makes the set ``pfdem run``
uses, with progress lines.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Callable

    from mpi4py import MPI

    from pfdem.scene.schema import Scene
    from pfdem.solver.stepper import Simulation


def write_scene(out: Path, scene: Scene, comm: MPI.Comm) -> None:
    """OUT/scene.toml, the resolved scene that runs (rank 0; the folder made first; collective)."""
    from pfdem.scene import scene_to_toml

    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        (out / "scene.toml").write_text(scene_to_toml(scene))
    comm.Barrier()


def file_monitors(out: Path, sim: Simulation) -> list:
    """The histories and the frames of ``sim`` in ``out`` (collective)."""
    from pfdem.output.fields import Frames
    from pfdem.output.histories import Histories

    return [Histories(out, sim), Frames(out, sim)]


def run_monitors(out: Path, sim: Simulation, say: Callable[..., None], mesh: dict | None, started: float) -> list:
    """The monitors of ``pfdem run`` (collective): histories, frames, progress lines through ``say``
    and the summary (``mesh``: :func:`~pfdem.output.summary.mesh_figures` on rank 0; ``started``:
    the run's start, ``time.perf_counter``)."""
    from pfdem.output.summary import Summary
    from pfdem.solver.monitors import Progress

    histories, frames = file_monitors(out, sim)
    return [histories, frames, Progress(say, sim.scene.t_end), Summary(out, sim, mesh, started, [histories])]
