"""Stability stress test: where does the explicit scheme stop being stable, and is the step estimate right?

    ./run pfdem bench stability -o OUT [--families cfl,stiffness,pressure,mesh,long] [--long-end 1e-3]

Each case is one serial ``pfdem run``; a run is *stable* when it exits 0 with every field finite
and its energy balance within BALANCE_OK (max |balance error| once the external work is 1 % of
its peak), *stopped* when
it exits 3 with its one-line message, *refused* when the scene check stops it up front (exit 2,
one line), and anything else (a traceback, another exit status, NaN in
an output file) is a defect and is reported as such.

``cfl``
    ``solver.cfl`` from 0.5 upwards on the elastic ring (bulk only, h = 0.5 mm), on the same
    ring with never-breaking cohesive edges (bulk + penalty), both for 20 us so that a slowly
    growing instability shows, on the paper baseline for 3 us (fracture and contact; nearly
    every edge breaks) and on the paper baseline at 0.1 GPa for 8 us (a third of the edges
    stay intact), and both with extrinsic edges (``ring-extrinsic``, ``extrinsic-0.1GPa-8us``:
    the step must hold however the nodes have split). The largest stable cfl, refined by
    bisection, is the measured limit over the estimate: it must be >= 1 (the estimate is safe)
    and <= 2 (not more than 2x too cautious). With fracture, a too-large step can stay bounded
    by breaking edges that should
    not break (softening absorbs the growing mode), so the table also gives the largest cfl whose
    broken edges and external work stay within 5 % of the cfl = 0.1 run.
``stiffness``
    ``interfaces.stiffness_factor`` 1 ... 1000 on the paper baseline for 3 us at cfl 0.5.
``pressure``
    ``explosive.initial_pressure`` 0.01 ... 50 GPa on the paper baseline for 8 us.
``mesh``
    The seed (1-20) whose mesh has the smallest triangle angle, run for 8 us.
``long``
    The elastic ring for ``--long-end`` (default 1 ms, 30x the paper's 32 us) after a 2 us pulse:
    the drift of the total energy, (kinetic + strain - external work) / external work.

Writes OUT/stability.csv (family, case, setting, value, status, exit, dt_s, dt_stable_s, steps,
max_abs_balance, message), OUT/cfl_limits.csv, OUT/long_drift.csv and stability.png.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pfdem import launch
from pfdem.bench import read_table, write_table
from pfdem.bench.accuracy import never_breaking, pulse_ring, pulse_table

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

BALANCE_OK = 0.05
CFLS = (0.1, 0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0)
FACTORS = (1, 3, 10, 30, 100, 300, 1000)
PRESSURES = (0.01e9, 0.1e9, 1.6e9, 10e9, 50e9)
COLUMNS = ("family", "case", "setting", "value", "status", "exit", "dt_s", "dt_stable_s", "steps",
           "max_abs_balance", "broken_edges", "external_work", "wall_s", "message")


def ring(pulse: Path, h: float = 0.5e-3, t_end: float = 3e-6) -> list[str]:
    """The accuracy benchmark's pulse-loaded ring, its last frame and a history row every 0.05 us."""
    return pulse_ring(h, pulse, t_end) + ["output.every=0", "output.history_every=0.05e-6"]


SCENES = {  # name -> (preset, settings given the pulse file); the rings ring on for 20 us after the pulse
    "ring": lambda pulse: ("paper-baseline", ring(pulse, t_end=20e-6) + ["interfaces.model='none'"]),
    "ring-cohesive": lambda pulse: ("paper-baseline", ring(pulse, t_end=20e-6) + never_breaking(20)),
    "baseline-3us": lambda pulse: ("paper-baseline", ["t_end=3e-6", "output.every=1e-6"]),
    # A tenth of the pressure: a third of the edges stay intact to 8 us, so a too-large step
    # cannot hide behind edges that break anyway (at full pressure nearly all do by 3 us).
    "baseline-0.1GPa-8us": lambda pulse: ("paper-baseline", ["t_end=8e-6", "output.every=2e-6",
                                                            "explosive.initial_pressure=0.1e9"]),
    # Extrinsic edges: the welded ring (the continuum's step), and the same fracture scene cut as
    # it fails (nodes split as edges are cut: the step must hold for every grouping).
    "ring-extrinsic": lambda pulse: ("paper-baseline", ring(pulse, t_end=20e-6) + never_breaking(None)),
    "extrinsic-0.1GPa-8us": lambda pulse: ("paper-baseline", ["t_end=8e-6", "output.every=2e-6",
                                                             "explosive.initial_pressure=0.1e9",
                                                             "interfaces.model='extrinsic'"]),
}


def fields_finite(out: Path) -> bool:
    """Every dataset of fields.h5 is free of NaN and infinity."""
    import h5py

    bad = []
    with h5py.File(out / "fields.h5", "r") as f:
        f.visititems(lambda name, d: bad.append(name) if isinstance(d, h5py.Dataset) and d.dtype.kind == "f"
                     and not np.isfinite(d[...]).all() else None)
    return not bad


def working_balance(out: Path) -> float:
    """max |balance error| once the external work is 1 % of its peak: before that the ratio
    divides the start-up round-off of the work by almost nothing (a smooth pulse starts at 0)."""
    e = np.genfromtxt(out / "energy.csv", delimiter=",", names=True)
    w = np.abs(e["external_work"])
    late = w >= 0.01 * w.max()
    return float(np.abs(e["balance_error"][late]).max()) if late.any() else 0.0


def attempt(out: Path, preset: str, sets: list[str]) -> dict:
    """One run, classified: stable / unbalanced / stopped (exit 3) / defect."""
    r = launch.run(preset, out, sets)
    row = {"exit": r.returncode, "wall_s": r.wall_s, "message": r.message}
    if r.returncode == 0:
        s = r.summary
        balance = working_balance(out)
        finite = fields_finite(out)
        row.update(dt_s=s["dt"], dt_stable_s=s["dt_stable_estimate"], steps=s["steps"], max_abs_balance=balance,
                   broken_edges=sum(s["fracture"]["broken"].values()), external_work=s["energy"]["external_work"])
        row["status"] = ("stable" if finite and balance < BALANCE_OK
                         else "unbalanced" if finite else "defect: NaN in fields.h5")
    elif r.returncode in (2, 3) and "Traceback" not in r.stderr and r.stderr.startswith("pfdem: error:"):
        row["status"] = "stopped" if r.returncode == 3 else "refused"
    else:
        row["status"] = "defect"
        row["message"] = r.stderr.strip()[-400:]
    return row


def agrees(r: dict, base: dict, tol: float = 0.05) -> bool:
    """The run's broken edges and external work are within tol of the reference run's."""

    def close(a, b):
        return abs(a - b) <= tol * max(abs(b), 1e-300) if b else a == b

    return close(r["broken_edges"], base["broken_edges"]) and close(r["external_work"], base["external_work"])


def cfl_family(work: Path, pulse: Path, say: Callable[..., None], scenes: Sequence[str] | None = tuple(SCENES),
               cfls: Sequence[float] = CFLS, refine: int = 3) -> tuple[list[dict], list[dict]]:
    rows, limits = [], []
    for name in scenes:
        preset, sets = SCENES[name](pulse)
        results = {}
        for cfl in cfls:
            results[cfl] = attempt(work / f"cfl-{name}-{cfl:g}", preset, sets + [f"solver.cfl={cfl}"])
            if results[cfl]["status"] != "stable":
                break
        stable = [c for c, r in results.items() if r["status"] == "stable"]
        failed = [c for c, r in results.items() if r["status"] != "stable"]
        lo, hi = (max(stable) if stable else 0.0), (min(failed) if failed else None)
        for _ in range(refine if hi is not None else 0):  # bisection between the last stable and the first not
            mid = round(0.5 * (lo + hi), 4)
            results[mid] = attempt(work / f"cfl-{name}-{mid:g}", preset, sets + [f"solver.cfl={mid}"])
            lo, hi = (mid, hi) if results[mid]["status"] == "stable" else (lo, mid)
        for cfl, r in sorted(results.items()):
            rows.append(dict(family="cfl", case=name, setting="solver.cfl", value=cfl, **r))
        base = results[min(results)]
        same = [c for c, r in results.items() if r["status"] == "stable" and agrees(r, base)]
        limits.append({"scene": name, "largest_stable_cfl": lo, "first_unstable_cfl": hi if hi is not None else "",
                       "first_unstable_status": results[hi]["status"] if hi is not None else "",
                       "largest_cfl_within_5pct_of_smallest": max(same) if same else ""})
        say(f"  cfl {name}: stable up to {lo:g}" + (f", not at {hi:g} ({results[hi]['status']})" if hi is not None else
                                                    f" (all tried up to {max(cfls):g})"))
    return rows, limits


def sweep_family(work: Path, family: str, key: str, values: np.ndarray, preset: str, sets: list[str],
                 say: Callable[..., None]) -> list[dict]:
    rows = []
    for value in values:
        r = attempt(work / f"{family}-{value:g}", preset, sets + [f"{key}={value}"])
        rows.append(dict(family=family, case=preset, setting=key, value=value, **r))
        say(f"  {family} {key} = {value:g}: {r['status']}" + (f" (balance {r['max_abs_balance']:.1e})"
                                                              if "max_abs_balance" in r else f": {r['message'][:100]}"))
    return rows


def worst_mesh_seed(seeds: Sequence[int] = range(1, 21)) -> tuple[int, float]:
    from pfdem.mesh import build_mesh
    from pfdem.mesh.topology import angles
    from pfdem.scene import load_scene

    worst = min((float(angles(m.points, m.cells).min()), s) for s in seeds
                 for m in [build_mesh(load_scene("paper-baseline", [f"seed={s}"]))])
    return worst[1], worst[0]


def long_family(work: Path, pulse: Path, t_end: float, say: Callable[..., None]) -> tuple[list[dict], list[dict]]:
    out = work / "long-ring"
    sets = ring(pulse, t_end=t_end) + ["interfaces.model='none'", f"output.history_every={t_end / 400!r}"]
    r = attempt(out, "paper-baseline", sets)
    rows = [dict(family="long", case="ring", setting="t_end", value=t_end, **r)]
    drift = []
    if r["exit"] == 0:
        e = np.genfromtxt(out / "energy.csv", delimiter=",", names=True)
        w = e["external_work"][-1]
        total = (e["kinetic"] + e["strain"] - e["external_work"]) / w
        after = e["t"] >= 2.5e-6  # the pulse is over: the total must stay constant
        drift = [{"t_s": float(t), "energy_error": float(x)} for t, x in zip(e["t"], total)]
        say(f"  long ring to {t_end * 1e3:g} ms: {r['steps']} steps, {r['wall_s']:.1f} s; total energy error "
            f"{total[after][0]:.2e} at 2.5 us, {total[-1]:.2e} at the end "
            f"(drift {total[-1] - total[after][0]:.2e} of the work)")
    else:
        say(f"  long ring: {r['status']}: {r['message'][:200]}")
    return rows, drift


def plot(out: Path) -> Path:
    """stability.png from OUT's tables: the cfl scan, the penalty and pressure sweeps, the long run."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pfdem.plot import save

    rows, drift = read_table(out / "stability.csv"), read_table(out / "long_drift.csv")
    fig, axes = plt.subplots(1, 4, figsize=(20, 4.6), dpi=100)
    colour = {"stable": "tab:green", "unbalanced": "tab:orange", "stopped": "tab:red", "refused": "tab:purple"}
    for k, name in enumerate(dict.fromkeys(r["case"] for r in rows if r["family"] == "cfl")):
        for r in rows:
            if r["family"] == "cfl" and r["case"] == name:
                axes[0].scatter(float(r["value"]), k, color=colour.get(r["status"], "k"), s=40)
        axes[0].text(0.05, k + 0.2, name, fontsize=8)
    axes[0].axvline(1.0, color="k", ls=":", lw=0.8)
    axes[0].set_xlabel("solver.cfl (green stable, red stopped with exit 3)")
    axes[0].set_yticks([])
    for ax, family in ((axes[1], "stiffness"), (axes[2], "pressure")):
        sel = [r for r in rows if r["family"] == family]
        ok = [r for r in sel if r["status"] == "stable"]
        ax.loglog([float(r["value"]) for r in ok], [float(r["max_abs_balance"]) for r in ok], "o-", color="tab:green")
        for r in sel:
            if r["status"] != "stable":
                ax.axvline(float(r["value"]), color=colour.get(r["status"], "k"), ls="--", lw=0.8)
        ax.set_xlabel(sel[0]["setting"] + (" (dashed: refused)" if family == "pressure" else "") if sel else family)
        ax.set_ylabel("max |balance error|")
        ax.grid(alpha=0.3, which="both")
    if drift:
        axes[3].plot([float(d["t_s"]) * 1e6 for d in drift], [float(d["energy_error"]) for d in drift], lw=0.8)
        axes[3].set_xlabel("t (us)")
        axes[3].set_ylabel("(kinetic + strain - work) / work")
        axes[3].grid(alpha=0.3)
    return save(fig, out / "stability.png")


def run(out: Path, families: Sequence[str], long_end: float = 1e-3, say: Callable[..., None] = print) -> list[dict]:
    out.mkdir(parents=True, exist_ok=True)
    work = out / "runs"
    work.mkdir(exist_ok=True)
    pulse = pulse_table(out / "sin2-pulse.csv")
    rows, drift = [], []
    if "cfl" in families:
        cfl_rows, limits = cfl_family(work, pulse, say)
        rows += cfl_rows
        write_table(out / "cfl_limits.csv", limits)
    if "stiffness" in families:
        rows += sweep_family(work, "stiffness", "interfaces.stiffness_factor", FACTORS, "paper-baseline",
                             ["t_end=3e-6", "output.every=1e-6"], say)
    if "pressure" in families:
        rows += sweep_family(work, "pressure", "explosive.initial_pressure", PRESSURES, "paper-baseline",
                             ["t_end=8e-6", "output.every=2e-6"], say)
    if "mesh" in families:
        seed, angle = worst_mesh_seed()
        say(f"  mesh: seed {seed} has the smallest triangle angle, {angle:.2f} degrees")
        r = attempt(work / f"mesh-seed{seed}", "paper-baseline", [f"seed={seed}", "t_end=8e-6", "output.every=2e-6"])
        rows.append(dict(family="mesh", case=f"seed {seed}, min angle {angle:.2f} deg", setting="seed", value=seed,
                         **r))
        say(f"  mesh seed {seed}: {r['status']}")
    if "long" in families:
        long_rows, drift = long_family(work, pulse, long_end, say)
        rows += long_rows
        write_table(out / "long_drift.csv", drift)
    write_table(out / "stability.csv", rows, COLUMNS)
    say(f"  wrote {plot(out)}")
    return rows
