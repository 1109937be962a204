"""Verification figures for docs/verification.md, made by running pfdem itself:

    ./run python docs/make_verification.py

1. the elastic ring (homogeneous, model "none", smooth sin^2 pulse) at h = 0.5, 0.25,
   0.125 mm against the converged 1D axisymmetric reference (pfdem/bench/axisymmetric.py):
   radial velocity at 3, 5, 7 mm, and the relative L2 error against h;
2. the energy partition of the paper baseline over 32 us.
"""

import json
import sys
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

here = Path(__file__).resolve().parent
sys.path.insert(0, str(here.parent / "tests"))
from test_elastic_ring import GAUGES, T_END, ring_scene  # noqa: E402

from pfdem import launch  # noqa: E402
from pfdem.bench.axisymmetric import radial_velocity  # noqa: E402
from pfdem.laws.loads import TableLoad  # noqa: E402
from pfdem.scene import load_scene  # noqa: E402

figures = here / "figures"
work = Path(tempfile.mkdtemp())


def pfdem(out, sets):
    launch.summary_of("paper-baseline", out, sets, who="make_verification")


s = load_scene("paper-baseline", ring_scene(0.5e-3))
f = np.array([m.area_fraction for m in s.minerals])
E, nu, rho = (f @ [getattr(m, k) for m in s.minerals] for k in ("youngs_modulus", "poisson_ratio", "density"))
t_ref, v_ref = radial_velocity(s.geometry.inner_radius, s.geometry.outer_radius, E, nu, rho, TableLoad(s.explosive),
                               T_END, GAUGES, 0.02e-6)
sizes = [0.5e-3, 0.25e-3, 0.125e-3]
errors = []
fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), sharey=True)
for h in sizes:
    out = work / f"ring{h}"
    pfdem(out, ring_scene(h))
    g = np.genfromtxt(out / "gauges.csv", delimiter=",", names=True, dtype=None, encoding=None)
    row = []
    for k, name in enumerate(("r3", "r5", "r7")):
        r = g[g["gauge"] == name]
        v = np.interp(t_ref, r["t"], r["vx"])
        row.append(np.linalg.norm(v - v_ref[:, k]) / np.linalg.norm(v_ref[:, k]))
        axes[k].plot(r["t"] * 1e6, r["vx"], label=f"pfdem h = {h * 1e3:g} mm")
    errors.append(row)
for k, r in enumerate(GAUGES):
    axes[k].plot(t_ref * 1e6, v_ref[:, k], "k--", label="1D axisymmetric reference")
    axes[k].set_title(f"radial velocity at r = {r * 1e3:g} mm")
    axes[k].set_xlabel("t (us)")
axes[0].set_ylabel("v_r (m/s)")
axes[0].legend(fontsize=7)
fig.tight_layout()
fig.savefig(figures / "ring-velocity.png", dpi=120)
errors = np.array(errors)
fig, ax = plt.subplots(figsize=(5, 4))
for k, r in enumerate(GAUGES):
    ax.loglog(np.array(sizes) * 1e3, errors[:, k], "o-", label=f"r = {r * 1e3:g} mm")
ax.loglog(np.array(sizes) * 1e3, errors[0, 1] * (np.array(sizes) / sizes[0]) ** 2, "k:", label="slope 2")
ax.set_xlabel("h (mm)")
ax.set_ylabel("relative L2 error of v_r")
ax.legend()
fig.tight_layout()
fig.savefig(figures / "ring-convergence.png", dpi=120)
(figures / "ring-errors.json").write_text(json.dumps({"h_m": sizes, "errors": errors.tolist()}, indent=1))

out = work / "baseline"
pfdem(out, [])
e = np.genfromtxt(out / "energy.csv", delimiter=",", names=True)
fig, ax = plt.subplots(figsize=(6, 4))
for k in ("external_work", "kinetic", "strain", "cohesive_elastic", "dissipated"):
    ax.semilogy(e["t"] * 1e6, np.maximum(e[k], 1e-6), label=k)
ax.set_xlabel("t (us)")
ax.set_ylabel("energy (J per m of thickness)")
working = e["external_work"] > 0.01 * e["external_work"].max()
ax.set_title(f"paper baseline: max |balance error| {np.abs(e['balance_error'][working]).max():.1e}")
ax.legend(fontsize=8)
fig.tight_layout()
fig.savefig(figures / "baseline-energy.png", dpi=120)
print(errors)
