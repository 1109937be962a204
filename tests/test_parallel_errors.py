"""Parallel failure is loud and collective: an error raised on one rank stops every rank.

A rank that fails alone, between the others' collectives, must not leave them waiting: it
prints its message (or, for a bug, the traceback) and MPI_Abort ends the run with the
error's exit status. An error every rank raises at once (a bad scene) is printed once.
"""

import os
import subprocess
import sys
import textwrap

import pytest
from conftest import run_pfdem

#: ``pfdem mesh`` on 2 ranks, with rank 1 alone raising ``ERROR`` where the ranks gather the
#: partition's statistics: rank 0 is then already waiting in that gather.
ONE_RANK_FAILS = textwrap.dedent("""
    import sys
    import pfdem.stats
    from pfdem.errors import PfdemError, SceneError

    statistics = pfdem.stats.partition_statistics

    def failing(part, comm):
        if comm.rank == 1:
            raise ERROR
        return statistics(part, comm)

    pfdem.stats.partition_statistics = failing
    from pfdem.cli import main
    sys.exit(main(["mesh", "paper-homogeneous", "-o", sys.argv[1], "-q"]))
""")


def run_failing(tmp_path, error: str) -> subprocess.CompletedProcess:
    script = tmp_path / "fails.py"
    script.write_text(ONE_RANK_FAILS.replace("ERROR", error))
    return subprocess.run(["mpirun", "-n", "2", sys.executable, str(script), str(tmp_path / "out")],
                          capture_output=True, text=True, timeout=120, env=os.environ.copy())


@pytest.mark.parametrize("error, status", [('PfdemError("the disk of rank 1 is full")', 1),
                                           ('SceneError("a check only rank 1 made", collective=False)', 2)])
def test_an_error_of_one_rank_is_printed_and_stops_every_rank_with_its_status(tmp_path, error, status):
    r = run_failing(tmp_path, error)  # a hang would time out
    assert r.returncode == status, r.stderr
    lines = [line for line in r.stderr.splitlines() if line.startswith("pfdem: error:")]
    assert len(lines) == 1 and "(on rank 1 of 2; all ranks stopped)" in lines[0], r.stderr
    assert "Traceback" not in r.stderr


def test_a_bug_on_one_rank_prints_its_traceback_and_stops_every_rank(tmp_path):
    r = run_failing(tmp_path, 'ZeroDivisionError("a bug on rank 1")')
    assert r.returncode == 1, r.stderr
    assert "Traceback" in r.stderr and "ZeroDivisionError: a bug on rank 1" in r.stderr


def test_an_error_every_rank_raises_is_printed_once(tmp_path):
    r = run_pfdem("mesh", "paper-baseline", "-o", str(tmp_path / "out"), "--set", "geometry.h_inner=-1", ranks=2)
    assert r.returncode == 2
    lines = [line for line in r.stderr.splitlines() if line.startswith("pfdem: error:")]
    assert len(lines) == 1 and "geometry.h_inner" in lines[0], r.stderr
    assert "MPI_ABORT" not in r.stderr
