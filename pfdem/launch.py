"""pfdem run as a user runs it, in its own process: the command, and what it left behind.

The benchmarks and sweeps measure whole runs (import, meshing, stepping, output), under
``mpirun`` for more than one rank, as a user would start them: :func:`command` builds the
command line, :func:`run` runs it and reads its ``summary.json``, and :func:`last_error`
is the one line a failed run printed about why.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Sequence

#: How a fresh interpreter starts the pfdem command line.
PFDEM = (sys.executable, "-m", "pfdem")


def command(verb: str, scene: str, out: Path, sets: Sequence[str] = (), ranks: int = 1, quiet: bool = True,
            launcher: Sequence[str] = PFDEM, restart: bool = False) -> list[str]:
    """``pfdem VERB SCENE -o OUT [--restart OUT] [-q] --set S ...``, under ``mpirun -n ranks`` for
    ranks > 1; ``launcher`` replaces ``python -m pfdem`` (e.g. ``python -c PROGRAM ARG``)."""
    cmd = [*launcher, verb, scene, "-o", str(out)] + (["--restart", str(out)] if restart else []) + \
        (["-q"] if quiet else [])
    for s in sets:
        cmd += ["--set", s]
    return ["mpirun", "-n", str(ranks), *cmd] if ranks > 1 else cmd


@dataclass
class Outcome:
    """A finished pfdem process: its exit status, output, wall time and summary.json (None if it
    wrote none)."""

    returncode: int
    stdout: str
    stderr: str
    wall_s: float
    summary: dict | None

    @property
    def message(self) -> str:
        """The last line the run printed on stderr ('' if none)."""
        lines = self.stderr.strip().splitlines()
        return lines[-1] if lines else ""


def clean_environment() -> dict:
    """The environment this process started with. Once MPI is initialised here (a singleton),
    OpenMPI has set variables in the process's C environment that make a child ``mpirun`` fail
    silently; os.environ still holds the environment as it was at start-up."""
    return os.environ.copy()


def run(scene: str, out: Path, sets: Sequence[str] = (), ranks: int = 1, verb: str = "run", quiet: bool = True,
        launcher: Sequence[str] = PFDEM, prefix: Sequence[str] = (), restart: bool = False) -> Outcome:
    """Run ``pfdem VERB`` to the end (``prefix``: a command to run it under, e.g. /usr/bin/time;
    ``restart``: continue OUT from its checkpoint) and collect its :class:`Outcome`."""
    cmd = [*prefix, *command(verb, scene, out, sets, ranks, quiet, launcher, restart)]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=clean_environment())
    wall = time.perf_counter() - t0
    path = Path(out) / "summary.json"
    summary = json.loads(path.read_text()) if r.returncode == 0 and path.is_file() else None
    return Outcome(r.returncode, r.stdout, r.stderr, wall, summary)


def summary_of(scene: str, out: Path, sets: Sequence[str] = (), ranks: int = 1, who: str = "pfdem", **options) -> dict:
    """The summary.json of a run that must succeed; a failure stops the caller (``who``, e.g. a
    benchmark) with the run's command and message."""
    r = run(scene, out, sets, ranks, **options)
    if r.returncode != 0 or r.summary is None:
        raise SystemExit(f"{who}: {' '.join(command('run', scene, out, sets, ranks))} failed:\n{r.stderr}")
    return r.summary


def last_error(log: Path) -> str:
    """The last ``pfdem: error:`` line of a run's log, else its last line ('no output' if empty)."""
    lines = [line for line in log.read_text(errors="replace").splitlines() if line.strip()] if log.exists() else []
    errors = [line for line in lines if line.startswith("pfdem: error:")]
    return (errors or lines or ["no output"])[-1]
