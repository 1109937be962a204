"""Every file a run writes: the resolved scene, parallel HDF5 + XDMF for ParaView, the CSV
histories, the summary and the checkpoint a run restarts from; and ``pfdem mesh``'s mesh file.

The writers of a run are monitors of its integrator (:mod:`pfdem.solver.monitors`):
:class:`~pfdem.output.histories.Histories`, :class:`~pfdem.output.fields.Frames`,
:class:`~pfdem.output.checkpoint.Checkpoints` and :class:`~pfdem.output.summary.Summary`;
:func:`run_monitors` makes the set ``pfdem run`` uses, with progress lines.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Callable

    from mpi4py import MPI

    from pfdem.output.checkpoint import Stamp
    from pfdem.scene.schema import Scene
    from pfdem.solver.stepper import Simulation


def write_scene(out: Path, scene: Scene, comm: MPI.Comm) -> None:
    """OUT/scene.toml, the resolved scene that runs (rank 0; the folder made first; collective)."""
    from pfdem.scene import scene_to_toml

    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
        (out / "scene.toml").write_text(scene_to_toml(scene))
    comm.Barrier()


def file_monitors(out: Path, sim: Simulation, resume: bool = False) -> list:
    """The histories and the frames of ``sim`` in ``out`` (collective; ``resume``: continuing the
    files of a run restarted from its checkpoint)."""
    from pfdem.output.fields import Frames
    from pfdem.output.histories import Histories

    return [Histories(out, sim), Frames(out, sim, resume)]


def run_monitors(out: Path, sim: Simulation, say: Callable[..., None], mesh: dict | None, started: float,
                 stamp: Stamp | None = None, resume: bool = False) -> list:
    """The monitors of ``pfdem run`` (collective): histories, frames, progress lines through ``say``,
    checkpoints (with ``output.checkpoint_every`` > 0; ``stamp``: what they are stamped with)
    and the summary (``mesh``: :func:`~pfdem.output.summary.mesh_figures` on rank 0; ``started``:
    the run's start, ``time.perf_counter``; ``resume``: a restart, continuing OUT's files)."""
    from pfdem.output.summary import Summary
    from pfdem.solver.monitors import Progress

    histories, frames = file_monitors(out, sim, resume)
    monitors = [histories, frames, Progress(say, sim.scene.t_end)]
    if sim.scene.output.checkpoint_every > 0:
        from pfdem.output.checkpoint import Checkpoints

        monitors.append(Checkpoints(out, sim, stamp, monitors))
    return monitors + [Summary(out, sim, mesh, started, [histories])]
