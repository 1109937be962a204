"""A run killed after a checkpoint (output.checkpoint_every) and continued with
``pfdem run --restart OUT`` writes exactly what the uninterrupted run writes: every history
row, every field of every frame and every figure of the summary, to the last bit
(pfdem.output.compare), on 1 and 2 ranks, for intrinsic edges with a fixed step and for
extrinsic edges with an adaptive step and friction. The uninterrupted runs write no
checkpoint, so the same comparison shows that checkpoints do not change a run. A restart
the checkpoint was not written for is refused: one line, exit 2, nothing written."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import h5py
import pytest
from conftest import run_pfdem

from pfdem.output.compare import differences

#: The coarse paper ring through fracture and contact; a frame at each checkpoint only, so
#: that the kill lands in the stepping between them.
RING = ["--set", "geometry.h_outer=1.2e-3", "--set", "t_end=5e-6", "--set", "output.every=1e-6", "-q"]
CHECKPOINTS = ["--set", "output.checkpoint_every=1e-6"]
MODELS = {
    "intrinsic-fixed": [],
    "extrinsic-adaptive": ["--set", "interfaces.model='extrinsic'", "--set", "solver.time_step='adaptive'",
                           "--set", "contact.friction=0.3"],
}


def run_killed_after_a_checkpoint(out, args, ranks):
    """``pfdem run`` killed (SIGKILL, every rank) as soon as its first checkpoint is complete."""
    cmd = [sys.executable, "-m", "pfdem", "run", "paper-baseline", "-o", str(out), *args]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), *cmd]
    # os.environ, not the C environment: an MPI initialised in this process has changed that one.
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True,
                         env=os.environ.copy())
    deadline = time.monotonic() + 300
    while not (out / "checkpoint.h5").exists():
        assert p.poll() is None, p.stderr.read().decode()
        assert time.monotonic() < deadline
        time.sleep(0.02)
    os.killpg(p.pid, signal.SIGKILL)
    p.wait()
    assert not (out / "summary.json").exists(), "the run ended before it was killed"


@pytest.mark.parametrize("ranks,model", [(1, "intrinsic-fixed"), (2, "intrinsic-fixed"), (2, "extrinsic-adaptive")])
def test_a_killed_run_restarted_from_its_checkpoint_writes_what_the_uninterrupted_run_writes(tmp_path, ranks, model):
    args = [*RING, *MODELS[model]]
    full, killed = tmp_path / "full", tmp_path / "killed"
    r = run_pfdem("run", "paper-baseline", "-o", str(full), *args, ranks=ranks)
    assert r.returncode == 0, r.stderr
    assert not (full / "checkpoint.h5").exists(), "no checkpoint unless asked for"
    run_killed_after_a_checkpoint(killed, [*args, *CHECKPOINTS], ranks)
    with h5py.File(killed / "checkpoint.h5", "r") as f:
        saved_at = f.attrs["t"]
    assert 0 < saved_at < 5e-6
    if ranks == 1:  # the first command line again, with --restart
        r = run_pfdem("run", "paper-baseline", "-o", str(killed), *args, *CHECKPOINTS, "--restart", str(killed))
    else:  # the scene left out: the restart reads OUT/scene.toml
        r = run_pfdem("run", "--restart", str(killed), ranks=ranks)
    assert r.returncode == 0, r.stderr
    assert differences(full, killed) == []
    s = json.loads((killed / "summary.json").read_text())
    assert s["ranks"] == ranks and sum(s["fracture"]["broken"].values()) > 100
    assert s["contact"]["pair_evaluations"] > 0, "the restart continued through contact"


@pytest.fixture(scope="module")
def checkpointed(tmp_path_factory):
    """A finished 1-rank run with checkpoints: what the refusals below try to restart."""
    out = tmp_path_factory.mktemp("checkpointed") / "out"
    r = run_pfdem("run", "paper-baseline", "-o", str(out), *RING, "--set", "t_end=2e-6", *CHECKPOINTS)
    assert r.returncode == 0, r.stderr
    return out


def listing(folder):
    return {p.name: (p.stat().st_size, p.stat().st_mtime_ns) for p in folder.iterdir()}


def refused(r, *words):
    lines = [x for x in r.stderr.splitlines() if x.startswith("pfdem: error")]
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert len(lines) == 1 and all(w in lines[0] for w in words), r.stderr


def test_a_restart_on_another_rank_count_is_refused(checkpointed):
    before = listing(checkpointed)
    refused(run_pfdem("run", "--restart", str(checkpointed), ranks=2), "1 rank(s)", "this run has 2")
    assert listing(checkpointed) == before


def test_a_restart_of_another_scene_is_refused_naming_the_difference(checkpointed):
    before = listing(checkpointed)
    r = run_pfdem("run", "paper-baseline", "--restart", str(checkpointed), *RING, "--set", "t_end=3e-6",
                  *CHECKPOINTS)
    refused(r, "another scene", "t_end")
    assert listing(checkpointed) == before


def test_a_checkpoint_of_another_pfdem_version_is_refused(checkpointed, tmp_path):
    other = tmp_path / "other"
    subprocess.run(["cp", "-r", str(checkpointed), str(other)], check=True)
    with h5py.File(other / "checkpoint.h5", "r+") as f:
        f.attrs["pfdem_version"] = "0.0.1"
    before = listing(other)
    refused(run_pfdem("run", "--restart", str(other)), "pfdem 0.0.1")
    assert listing(other) == before


#: ``pfdem ARGS`` from a build whose contact state has one attribute more than the build that
#: wrote the checkpoint (as a new feature adds one, under the same version).
NEWER_BUILD = """
import sys
from pfdem.solver.contact import Contact
built = Contact.__init__
def with_more_state(self, *args):
    built(self, *args)
    self.newer_state = 0
Contact.__init__ = with_more_state
from pfdem.cli import main
raise SystemExit(main(sys.argv[1:]))
"""


def test_a_checkpoint_of_another_build_lacking_state_of_this_one_is_refused(checkpointed, tmp_path):
    """Restored, the new attribute would keep what the new run built, not what the killed run had."""
    other = tmp_path / "other"
    subprocess.run(["cp", "-r", str(checkpointed), str(other)], check=True)
    before = listing(other)
    r = subprocess.run([sys.executable, "-c", NEWER_BUILD, "run", "--restart", str(other)], capture_output=True,
                       text=True, env=os.environ.copy(), timeout=600)
    refused(r, "another build", "Contact.newer_state")
    assert listing(other) == before


def test_a_restart_needs_a_checkpoint_and_its_own_folder(checkpointed, tmp_path):
    plain = tmp_path / "plain"
    assert run_pfdem("run", "paper-baseline", "-o", str(plain), *RING, "--set", "t_end=1e-6").returncode == 0
    before = listing(plain)
    refused(run_pfdem("run", "--restart", str(plain)), "no checkpoint", "output.checkpoint_every")
    assert listing(plain) == before
    refused(run_pfdem("run", "--restart", str(tmp_path / "missing")), "no checkpoint")
    assert not (tmp_path / "missing").exists()
    refused(run_pfdem("run", "--restart", str(checkpointed), "-o", str(tmp_path / "elsewhere")), "two folders")
    assert not (tmp_path / "elsewhere").exists()
    refused(run_pfdem("run", "-o", str(tmp_path / "none")), "a scene is needed")
