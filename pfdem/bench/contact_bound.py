"""How cautious contact's share of the stable-step bound is, measured.

    ./run python -m pfdem.bench.contact_bound [--scales 1,0.5,0.25,0.125,0.03,0] [--t-end 12e-6]

The stable step is cfl * 2 / omega_max with omega_max^2 a Gershgorin bound over the nodes
(theory.md). Once the ring has shattered, the bound's largest rows are contact's: each node
is given three contact springs of factor * E, row sum 6 sqrt(2) factor E
(Contact.stiffness_rows), whatever the contacts it actually has (with the adaptive step, each
node of a cell in the candidate list). This script runs the paper baseline with the adaptive
step (re-estimated when contact starts, when the candidate list changes and every 100 steps) and
those rows multiplied by s, serially and in one process per s, and reports the steps taken,
the largest step, the largest |balance error| and whether the run stayed stable (exit 0: the
run's own instability check, at every history row and every 200 steps, never stopped it with
exit 3). A run that stays stable at s means the true limit of the shattered phase is
at least 1 / sqrt(s) times the step the unscaled bound allows there. It measures the scene,
not a proof: the experiment behind the remaining lever of docs/stability.md.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from pfdem import launch

#: Runs one scaled case in a fresh interpreter: the scale is applied before the solver is built.
CHILD = """
import sys
from pfdem.solver.contact import Contact
scale = float(sys.argv[1])
rows = Contact.stiffness_rows
Contact.stiffness_rows = lambda self, *args: rows(self, *args) * scale
from pfdem.cli import main
sys.exit(main(sys.argv[2:]))
"""


def run_scaled(scale: float, t_end: float) -> dict:
    with tempfile.TemporaryDirectory() as out:
        sets = ["solver.time_step='adaptive'", f"t_end={t_end!r}", "output.every=0"]
        r = launch.run("paper-baseline", Path(out), sets,
                       launcher=(sys.executable, "-c", CHILD, repr(scale)))
        row = {"scale": scale, "exit": r.returncode}
        if r.summary is not None:
            s = r.summary
            row.update(steps=s["steps"], dt_max=s["time_step"]["dt_max"], balance=s["energy"]["max_abs_balance_error"],
                       stepping_s=s["stepping_time_s"])
        else:
            row["message"] = r.message
    return row


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scales", default="1,0.5,0.25,0.125,0.03,0")
    p.add_argument("--t-end", type=float, default=12e-6)
    a = p.parse_args()
    print(f"{'scale':>6} {'exit':>4} {'steps':>6} {'dt_max ns':>9} {'max|balance|':>12} {'stepping s':>10}")
    for scale in (float(x) for x in a.scales.split(",")):
        r = run_scaled(scale, a.t_end)
        if r["exit"] == 0:
            print(f"{scale:6.3g} {r['exit']:4d} {r['steps']:6d} {1e9 * r['dt_max']:9.3f} {r['balance']:12.2e} "
                  f"{r['stepping_s']:10.2f}")
        else:
            print(f"{scale:6.3g} {r['exit']:4d}  {r['message']}")


if __name__ == "__main__":
    main()
