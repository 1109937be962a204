"""Shared fixtures: the CLI as a user runs it, and a paper-baseline mesh built once."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest


def run_pfdem(*args: str, ranks: int = 1, cwd=None) -> subprocess.CompletedProcess:
    """``pfdem ARGS`` (under ``mpirun -n ranks`` when ranks > 1), captured."""
    cmd = [sys.executable, "-m", "pfdem", *args]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), *cmd]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, env=os.environ.copy(), timeout=600)


@pytest.fixture(scope="session")
def baseline_mesh():
    from pfdem.mesh import build_mesh
    from pfdem.scene import load_scene

    scene = load_scene("paper-baseline")
    return scene, build_mesh(scene)
