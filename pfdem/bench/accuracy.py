"""Work against precision: run time against error, for the choices a user makes.

    ./run pfdem bench accuracy -o OUT [--families ring,penalty,fracture] [--sizes ...] [--factors ...] [--seeds ...]
                                      [--models intrinsic,extrinsic]

Families (each case is one ``pfdem run``, run one at a time so that the times are honest):

``ring``
    The elastic ring: homogeneous granite, ``interfaces.model = "none"``, the smooth pulse
    p = 100 MPa sin^2(pi t / 2 us), at h = 1, 0.5, 0.25, 0.125 mm against the converged 1D
    axisymmetric reference (pfdem.bench.axisymmetric). Metrics: the relative L2 error over
    0..3 us of the radial velocity and of sigma_rr at gauges on the x axis (3, 5, 7 mm) and
    off it (5 mm at 45 and 90 degrees: these also measure the mesh's loss of axisymmetry);
    sigma_rr, constant per cell, against the reference at the gauge cell's centroid radius; and
    the same two errors over the whole ring at every 0.5 us frame (gauge ``field``).
``penalty``
    The same ring with intrinsic cohesive edges on every interior edge that never break
    (strengths and energies of 1e10), at h = 0.5 mm, for ``interfaces.stiffness_factor`` =
    1 ... 1000: the error the penalty's compliance adds, against the smaller stable step it costs;
    and beside them the same ring with extrinsic edges (``interfaces.model = "extrinsic"``, family
    ``extrinsic``), which are the continuum until they fail.
``fracture``
    Fracture observables (total crack length, intergranular fraction, crushed radius and the
    mesh-objective grain-boundary preference and intergranular share outside the crushed zone)
    of ``granite-realistic`` at 0.15 GPa at h = 1, 0.5 and 0.25 mm at the borehole and several
    seeds, with intrinsic and with extrinsic edges (``--models``): how much of a difference
    between two runs is mesh and how much is microstructure, for each model. (The paper
    baseline breaks every edge whatever the mesh, so its observables say nothing here.)

Writes OUT/work_precision.csv (one row per case, gauge and metric: family, case, h_m,
stiffness_factor, seed, gauge, metric, value, stepping_time_s, steps, cells, dt_s, model), OUT/orders.csv
(the observed order of convergence per gauge and metric), OUT/fracture_spread.csv, and the
plots ring-convergence.png, work-precision.png, penalty.png and fracture-spread.png.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pfdem import launch
from pfdem.bench import write_table
from pfdem.bench.axisymmetric import radial_wave
from pfdem.mesh.topology import point_in_triangles

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

T_END = 3e-6
HISTORY = 0.02e-6
FRAMES = 0.5e-6
#: Gauges (name, radius m, angle degrees): on the x axis, then off it.
GAUGES = (("r3", 3e-3, 0.0), ("r5", 5e-3, 0.0), ("r7", 7e-3, 0.0), ("r5d45", 5e-3, 45.0), ("r5d90", 5e-3, 90.0))
SIZES = (1e-3, 0.5e-3, 0.25e-3, 0.125e-3)
FACTORS = (1, 3, 10, 20, 30, 100, 300, 1000)  # 20: the default
SEEDS = (1, 2, 3, 4, 5)
FRACTURE_MESHES = ((1.0e-3, 2.0e-3), (0.5e-3, 1.0e-3), (0.25e-3, 0.5e-3))  # (h_inner, h_outer), m
FRACTURE_KEYS = ("total_crack_length_m", "intergranular_fraction", "crushed_radius_m", "gb_preference",
                 "intergranular_fraction_outside_crushed")
MODELS = ("intrinsic", "extrinsic")
COLUMNS = ("family", "case", "h_m", "stiffness_factor", "seed", "gauge", "metric", "value",
           "stepping_time_s", "steps", "cells", "dt_s", "model")


def pulse_table(path: Path, peak: float = 100e6, duration: float = 2e-6, rows: int = 401) -> Path:
    """The smooth load p = peak sin^2(pi t / duration) for t < duration, as a pfdem load table."""
    t = np.linspace(0.0, duration, rows)
    np.savetxt(path, np.stack([t, peak * np.sin(np.pi * t / duration) ** 2], axis=1), delimiter=",",
               header="t,p", comments="")
    return path


def pulse_ring(h: float, pulse: Path, t_end: float = T_END) -> list[str]:
    """The homogeneous ring at uniform element size h under the pulse table, to t_end."""
    return ["microstructure.kind='homogeneous'", "explosive.load='table'", f"explosive.file='{pulse}'",
            f"geometry.h_inner={h}", f"geometry.h_outer={h}", f"t_end={t_end}"]


def ring_settings(h: float, pulse: Path) -> list[str]:
    """pulse_ring with the benchmark's gauges, frames and history rows."""
    gauges = ", ".join(f"{{name='{n}', position=[{r * math.cos(math.radians(a))!r}, "
                       f"{r * math.sin(math.radians(a))!r}]}}"
                       for n, r, a in GAUGES)
    return pulse_ring(h, pulse) + [f"output.every={FRAMES}", "output.fields=['displacement', 'velocity', 'stress']",
                                   f"output.history_every={HISTORY}", f"gauges=[{gauges}]"]


def never_breaking(factor: float | None) -> list[str]:
    """Intrinsic edges (extrinsic ones if ``factor`` is None) on every interior edge that cannot
    reach initiation within the pulse. No edge breaks, so contact is off: its penalty would
    otherwise enter the stable step from the start (docs/accuracy.md measures that cost separately)."""
    sets = ["interfaces.model='extrinsic'" if factor is None else f"interfaces.stiffness_factor={factor}",
            "contact.model='none'"]
    for kind in ("intragranular", "grain_boundary"):
        sets += [f"interfaces.{kind}.{k}=1e10" for k in ("tensile_strength", "shear_strength", "mode_I_energy",
                                                         "mode_II_energy")]
    return sets


def pfdem_run(scene: str, out: Path, sets: list[str]) -> dict:
    """One ``pfdem run`` (serial); its summary.json. A failed run stops the benchmark with its message."""
    return launch.summary_of(scene, out, sets, who="pfdem bench accuracy")


def reference(pulse: Path, radii: int = 400) -> tuple:
    """The 1D axisymmetric reference on a grid of radii for the homogeneous ring's material:
    (times, r grid, v_r[t, r], sigma_rr[t, r])."""
    from pfdem.laws.loads import TableLoad
    from pfdem.scene import load_scene

    s = load_scene("paper-baseline", ring_settings(0.5e-3, pulse) + ["interfaces.model='none'"])
    f = np.array([m.area_fraction for m in s.minerals])
    E, nu, rho = (f @ [getattr(m, k) for m in s.minerals] for k in ("youngs_modulus", "poisson_ratio", "density"))
    grid = np.linspace(s.geometry.inner_radius, s.geometry.outer_radius, radii)
    t, v, srr = radial_wave(s.geometry.inner_radius, s.geometry.outer_radius, E, nu, rho, TableLoad(s.explosive),
                            T_END, grid, HISTORY)
    return t, grid, v, srr


def gauge_cell_radius(out: Path, position: Sequence[float]) -> float:
    """Distance from the centre of the centroid of the cell a gauge reads its stress from (the
    containing cell with the smallest serial id, as the solver picks it), from fields.h5."""
    import h5py

    with h5py.File(out / "fields.h5", "r") as f:
        xy = f["bulk/geometry"][:].reshape(-1, 3, 2)
        ids = f["bulk/cell_id"][:]
    inside = np.flatnonzero(point_in_triangles(xy, np.asarray(position))[0])
    k = inside[np.argmin(ids[inside])]
    return float(np.hypot(*xy[k].mean(0)))


def gauge_errors(out: Path, ref: tuple) -> list[tuple[str, str, float]]:
    """Relative L2 errors at every gauge: (gauge, metric, value). v_r is interpolated at the gauge;
    sigma_rr is constant over the gauge's cell (CST), so it is judged against the reference at the
    cell's centroid radius: the error of the solution, not of where in its cell the gauge sits."""
    t_ref, grid, v_grid, s_grid = ref

    def at(field, r):  # the reference's history at radius r
        return np.array([np.interp(r, grid, row) for row in field])

    g = np.genfromtxt(out / "gauges.csv", delimiter=",", names=True, dtype=None, encoding=None)
    rows = []
    for name, r, angle in GAUGES:
        sel = g[g["gauge"] == name]
        c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        v_r = np.interp(t_ref, sel["t"], sel["vx"] * c + sel["vy"] * s)
        s_rr = np.interp(t_ref, sel["t"], sel["srr"])
        v_ref = at(v_grid, r)
        s_ref = at(s_grid, gauge_cell_radius(out, (r * c, r * s)))
        rows.append((name, "v_r", float(np.linalg.norm(v_r - v_ref) / np.linalg.norm(v_ref))))
        rows.append((name, "sigma_rr", float(np.linalg.norm(s_rr - s_ref) / np.linalg.norm(s_ref))))
    return rows


def field_errors(out: Path, ref: tuple) -> list[tuple[str, str, float]]:
    """Relative L2 errors over the whole ring and every frame: sigma_rr per cell (area weighted,
    against the reference at the cell's centroid radius) and v_r per node. Unlike one gauge
    cell, this does not depend on how well one particular cell samples the field."""
    import h5py

    from pfdem.plot import frame_times

    t_ref, grid, v_grid, s_grid = ref

    def at(field, t, r):  # the reference at time t and radii r
        return np.interp(r, grid, np.array([np.interp(t, t_ref, field[:, k]) for k in range(len(grid))]))

    with h5py.File(out / "fields.h5", "r") as f:
        xy = f["bulk/geometry"][:].reshape(-1, 3, 2)
        frames = [f[f"frames/{name}"] for name in sorted(f["frames"])]
        stress = [fr["stress"][:] for fr in frames]
        velocity = [fr["velocity"][:].reshape(-1, 2) for fr in frames]
    times = frame_times(out)
    d = xy[:, 1] - xy[:, 0], xy[:, 2] - xy[:, 0]
    area = 0.5 * np.abs(d[0][:, 0] * d[1][:, 1] - d[0][:, 1] * d[1][:, 0])
    c = xy.mean(1)
    rc, th = np.hypot(*c.T), np.arctan2(c[:, 1], c[:, 0])
    nodes = xy.reshape(-1, 2)
    rn, thn = np.hypot(*nodes.T), np.arctan2(nodes[:, 1], nodes[:, 0])
    num_s = den_s = num_v = den_v = 0.0
    for t, st, vel in zip(times, stress, velocity):
        if t <= 0:
            continue
        srr = st[:, 0] * np.cos(th) ** 2 + st[:, 1] * np.sin(th) ** 2 + 2 * st[:, 2] * np.sin(th) * np.cos(th)
        s_ref = at(s_grid, t, rc)
        num_s += float(area @ (srr - s_ref) ** 2)
        den_s += float(area @ s_ref ** 2)
        v_r = vel[:, 0] * np.cos(thn) + vel[:, 1] * np.sin(thn)
        v_ref = at(v_grid, t, rn)
        w = np.repeat(area / 3, 3)  # lumped nodal weights
        num_v += float(w @ (v_r - v_ref) ** 2)
        den_v += float(w @ v_ref ** 2)
    return [("field", "v_r", math.sqrt(num_v / den_v)), ("field", "sigma_rr", math.sqrt(num_s / den_s))]


def cost(summary: dict) -> dict:
    return {"stepping_time_s": summary["stepping_time_s"], "steps": summary["steps"], "cells": summary["cells"],
            "dt_s": summary["dt"]}


def ring_family(work: Path, pulse: Path, ref: tuple, sizes: Sequence[float], say: Callable[..., None]) -> list[dict]:
    rows = []
    for h in sizes:
        out = work / f"ring-h{h * 1e3:g}mm"
        s = pfdem_run("paper-baseline", out, ring_settings(h, pulse) + ["interfaces.model='none'"])
        for gauge, metric, value in gauge_errors(out, ref) + field_errors(out, ref):
            rows.append(dict(family="ring", case=out.name, h_m=h, stiffness_factor="", seed="", gauge=gauge,
                             metric=metric, value=value, **cost(s)))
        say(f"  ring h = {h * 1e3:g} mm: {s['cells']} cells, {s['steps']} steps, {s['stepping_time_s']:.2f} s, "
            f"v_r error at 5 mm "
            f"{next(r['value'] for r in rows[::-1] if r['gauge'] == 'r5' and r['metric'] == 'v_r'):.4f}")
    return rows


def penalty_family(work: Path, pulse: Path, ref: tuple, factors: Sequence[float], say: Callable[..., None],
                   h: float = 0.5e-3) -> list[dict]:
    rows = []
    for factor in factors:
        out = work / f"penalty-{factor:g}"
        s = pfdem_run("paper-baseline", out, ring_settings(h, pulse) + never_breaking(factor))
        if sum(s["fracture"]["broken"].values()) or s["raised_penalty_edges"]:
            raise SystemExit(f"pfdem bench accuracy: penalty case {factor} broke or raised edges; it must stay intact")
        for gauge, metric, value in gauge_errors(out, ref) + field_errors(out, ref):
            rows.append(dict(family="penalty", case=out.name, h_m=h, stiffness_factor=factor, seed="", gauge=gauge,
                             metric=metric, value=value, **cost(s)))
        say(f"  penalty factor {factor:g}: dt {s['dt'] * 1e9:.2f} ns, {s['steps']} steps, {s['stepping_time_s']:.2f} s")
    out = work / "extrinsic"
    s = pfdem_run("paper-baseline", out, ring_settings(h, pulse) + never_breaking(None))
    if sum(s["fracture"]["broken"].values()):
        raise SystemExit("pfdem bench accuracy: the extrinsic case broke edges; it must stay intact")
    for gauge, metric, value in gauge_errors(out, ref) + field_errors(out, ref):
        rows.append(dict(family="extrinsic", case=out.name, h_m=h, stiffness_factor="", seed="", gauge=gauge,
                         metric=metric, value=value, model="extrinsic", **cost(s)))
    say(f"  extrinsic: dt {s['dt'] * 1e9:.2f} ns, {s['steps']} steps, {s['stepping_time_s']:.2f} s")
    return rows


def fracture_family(work: Path, seeds: Sequence[int], say: Callable[..., None],
                    meshes: Sequence[tuple[float, float]] = FRACTURE_MESHES,
                    models: Sequence[str] = MODELS) -> list[dict]:
    rows = []
    for model in models:
        for h_in, h_out in meshes:
            for seed in seeds:
                out = work / f"fracture-{model}-h{h_in * 1e3:g}mm-seed{seed}"
                s = pfdem_run("granite-realistic", out, ["explosive.initial_pressure=0.15e9", f"seed={seed}",
                                                         f"geometry.h_inner={h_in}", f"geometry.h_outer={h_out}",
                                                         f"interfaces.model='{model}'", "output.every=0",
                                                         "output.history_every=0.5e-6"])
                fr = s["fracture"]
                values = {"total_crack_length_m": sum(fr["crack_length_m"].values()),
                          "intergranular_fraction": fr["intergranular_fraction"],
                          "crushed_radius_m": s["zones"]["crushed_radius_m"],
                          "gb_preference": fr["gb_preference"],
                          "intergranular_fraction_outside_crushed": fr["intergranular_fraction_outside_crushed"]}
                for metric, value in values.items():
                    rows.append(dict(family="fracture", case=out.name, h_m=h_in, stiffness_factor="", seed=seed,
                                     gauge="", metric=metric, value=value if value is not None else float("nan"),
                                     model=model, **cost(s)))
                say(f"  fracture {model} h = {h_in * 1e3:g} mm, seed {seed}: crack length "
                    f"{values['total_crack_length_m']:.3f} m, intergranular {values['intergranular_fraction']:.3f}, "
                    f"{s['steps']} steps, {s['stepping_time_s']:.1f} s")
    return rows


def observed_orders(rows: list[dict]) -> list[dict]:
    """Least-squares slope of log(error) against log(h) over the ring family, per gauge and metric."""
    out = []
    ring = [r for r in rows if r["family"] == "ring"]
    for gauge in dict.fromkeys(r["gauge"] for r in ring):
        for metric in ("v_r", "sigma_rr"):
            sel = [r for r in ring if r["gauge"] == gauge and r["metric"] == metric]
            if len(sel) >= 2:
                h = np.log([r["h_m"] for r in sel])
                e = np.log([r["value"] for r in sel])
                out.append({"gauge": gauge, "metric": metric, "order": float(np.polyfit(h, e, 1)[0]),
                            "order_finest_pair": float((e[-1] - e[-2]) / (h[-1] - h[-2]))})
    return out


def fracture_spread(rows: list[dict]) -> list[dict]:
    """Per observable: the spread over seeds at each mesh (microstructure) against the spread over
    meshes for each seed (mesh), as standard deviations, and the mean at each mesh."""
    out = []
    frac = [r for r in rows if r["family"] == "fracture"]
    for model in dict.fromkeys(r.get("model", "intrinsic") for r in frac):
        for metric in FRACTURE_KEYS:
            table = {}
            for r in frac:
                if r["metric"] == metric and r.get("model", "intrinsic") == model:
                    table.setdefault(r["h_m"], {})[r["seed"]] = r["value"]
            if not table:
                continue
            hs = sorted(table)
            seeds = sorted(set.intersection(*(set(v) for v in table.values())))
            grid = np.array([[table[h][s] for s in seeds] for h in hs])  # (meshes, seeds)
            with np.errstate(invalid="ignore"):
                over_seeds = float(np.nanmean(grid.std(axis=1, ddof=1))) if len(seeds) > 1 else float("nan")
                over_meshes = float(np.nanmean(grid.std(axis=0, ddof=1))) if len(hs) > 1 else float("nan")
            out.append({"model": model, "metric": metric, "seeds": len(seeds), "meshes": len(hs),
                        "std_over_seeds": over_seeds, "std_over_meshes": over_meshes,
                        **{f"mean_h{h * 1e3:g}mm": float(grid[i].mean()) for i, h in enumerate(hs)}})
    return out


def plots(out: Path, rows: list[dict], orders: list[dict]) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pfdem.plot import save

    written = []
    ring = [r for r in rows if r["family"] == "ring"]
    if ring:
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), dpi=110)
        for ax, metric in zip(axes, ("v_r", "sigma_rr")):
            for gauge in [g for g, *_ in GAUGES] + ["field"]:
                sel = [r for r in ring if r["gauge"] == gauge and r["metric"] == metric]
                order = next((o["order"] for o in orders if o["gauge"] == gauge and o["metric"] == metric),
                             float("nan"))
                ax.loglog([r["h_m"] * 1e3 for r in sel], [r["value"] for r in sel], "o-",
                          label=f"{gauge} (order {order:.2f})")
            hs = np.array(sorted({r["h_m"] for r in ring}))
            e0 = min(r["value"] for r in ring if r["metric"] == metric and r["h_m"] == hs[-1])
            ax.loglog(hs * 1e3, e0 * (hs / hs[0]) ** 2, "k:", label="slope 2")
            ax.set_xlabel("h (mm)")
            ax.set_ylabel(f"relative L2 error of {metric}")
            ax.grid(alpha=0.3, which="both")
            ax.legend(fontsize=7)
        written.append(save(fig, out / "ring-convergence.png"))
    fig, ax = plt.subplots(figsize=(6.5, 4.8), dpi=110)
    for family, marker in (("ring", "o-"), ("penalty", "s-"), ("extrinsic", "D")):
        sel = [r for r in rows if r["family"] == family and r["gauge"] == "r5" and r["metric"] == "v_r"]
        if sel:
            ax.loglog([r["stepping_time_s"] for r in sel], [r["value"] for r in sel], marker,
                      label={"ring": "elastic ring, h = 1 ... 0.125 mm",
                             "penalty": "never-breaking intrinsic edges, factor 1 ... 1000",
                             "extrinsic": "never-breaking extrinsic edges, h = 0.5 mm"}[family])
            for r in sel:
                label = (f"{r['h_m'] * 1e3:g} mm" if family == "ring" else "extrinsic" if family == "extrinsic"
                         else f"{r['stiffness_factor']:g}")
                ax.annotate(label,
                            (r["stepping_time_s"], r["value"]), fontsize=7, textcoords="offset points", xytext=(4, 4))
    ax.set_xlabel("stepping time (s, serial)")
    ax.set_ylabel("relative L2 error of v_r at 5 mm")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    written.append(save(fig, out / "work-precision.png"))
    pen = [r for r in rows if r["family"] == "penalty"]
    if pen:
        fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.6), dpi=110)
        cont = {(r["gauge"],
                 r["metric"]): r["value"] for r in rows if r["family"] == "ring" and r["h_m"] == pen[0]["h_m"]}
        for gauge in ("r3", "r5", "r7"):
            sel = [r for r in pen if r["gauge"] == gauge and r["metric"] == "v_r"]
            a.loglog([r["stiffness_factor"] for r in sel], [r["value"] for r in sel], "o-", label=f"{gauge}")
            if (gauge, "v_r") in cont:
                a.axhline(cont[(gauge, "v_r")], ls=":", lw=0.8, color=a.lines[-1].get_color())
            ext = [r["value"] for r in rows
                   if r["family"] == "extrinsic" and r["gauge"] == gauge and r["metric"] == "v_r"]
            if ext:
                a.axhline(ext[0], ls="--", lw=0.8, color=a.lines[-1].get_color())
        sel = [r for r in pen if r["gauge"] == "r5" and r["metric"] == "v_r"]
        b.loglog([r["stiffness_factor"] for r in sel], [r["dt_s"] * 1e9 for r in sel], "o-")
        a.set_xlabel("interfaces.stiffness_factor")
        a.set_ylabel("relative L2 error of v_r (dotted: no cohesive edges; dashed: extrinsic; same h)")
        b.set_xlabel("interfaces.stiffness_factor")
        b.set_ylabel("time step (ns)")
        for ax in (a, b):
            ax.grid(alpha=0.3, which="both")
        a.legend(fontsize=8)
        written.append(save(fig, out / "penalty.png"))
    frac = [r for r in rows if r["family"] == "fracture"]
    if frac:
        fig, axes = plt.subplots(1, len(FRACTURE_KEYS), figsize=(5 * len(FRACTURE_KEYS), 4.4), dpi=110)
        for ax, metric in zip(axes, FRACTURE_KEYS):
            for model, style in (("intrinsic", "o-"), ("extrinsic", "s--")):
                for seed in sorted({r["seed"] for r in frac}):
                    sel = sorted((r["h_m"], r["value"]) for r in frac if r["metric"] == metric and r["seed"] == seed
                                 and r.get("model", "intrinsic") == model)
                    if sel:
                        ax.plot([h * 1e3 for h, _ in sel], [v for _, v in sel], style, label=f"{model}, seed {seed}")
            ax.set_xlabel("h at the borehole (mm)")
            ax.set_ylabel(metric)
            ax.grid(alpha=0.3)
        axes[0].legend(fontsize=7)
        written.append(save(fig, out / "fracture-spread.png"))
    return written


def run(out: Path, families: Sequence[str], sizes: Sequence[float] = SIZES, factors: Sequence[float] = FACTORS,
        seeds: Sequence[int] = SEEDS, say: Callable[..., None] = print,
        models: Sequence[str] = MODELS) -> list[dict]:
    """Run the chosen families into OUT; write the tables and plots; return the rows."""
    out.mkdir(parents=True, exist_ok=True)
    work = out / "runs"
    work.mkdir(exist_ok=True)
    pulse = pulse_table(out / "sin2-pulse.csv")
    t0 = time.perf_counter()
    ref = reference(pulse) if {"ring", "penalty"} & set(families) else None
    say(f"  reference (1D axisymmetric, 3,000 elements): {time.perf_counter() - t0:.1f} s")
    rows = []
    if "ring" in families:
        rows += ring_family(work, pulse, ref, sizes, say)
    if "penalty" in families:
        rows += penalty_family(work, pulse, ref, factors, say)
    if "fracture" in families:
        rows += fracture_family(work, seeds, say, models=models)
    write_table(out / "work_precision.csv", rows, COLUMNS)
    orders = observed_orders(rows)
    if orders:
        write_table(out / "orders.csv", orders)
    spread = fracture_spread(rows)
    if spread:
        write_table(out / "fracture_spread.csv", spread)
    for path in plots(out, rows, orders):
        say(f"  wrote {path}")
    return rows
