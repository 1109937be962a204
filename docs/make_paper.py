"""Figures and figures-of-merit for docs/paper.md, made by running pfdem itself:

    ./run python docs/make_paper.py [WORK]

WORK (default ./paper-runs) keeps the runs' output; the sweeps restart, so a second call
only redraws. It runs

1. the readings of the study (``READINGS``): the study's four scenes (homogeneous, grain
   boundaries 30/60, 25/55, 20/40 MPa) under each way of reading its Table 1 and its
   Abaqus model, on three microstructures (seeds 1, 2, 3; the homogeneous ring once), one
   rank per case; the reading ``as-run`` is ``pfdem sweep paper-as-run-sweep``;
2. the study's mesh check (Section 2.2): ``paper-as-run`` on its coarse, baseline and fine
   meshes, the peak maximum principal stress at gauges and over the specimen before the
   wave reflected from the outer boundary returns, and the crack figures at 32 us;
3. ``pfdem sweep granite-load-sweep`` (granite toughness under 0.1, 0.15 and 0.3 GPa, grain
   boundaries 30/60 and 20/40 MPa);
4. ``pfdem sweep granite-gb-seeds`` (granite toughness at 0.15 GPa, three grain-boundary
   strengths on three microstructures);

and draws into docs/figures/paper/: the readings side by side (crack maps, the
intergranular fraction outside the crushed zone and the grain-boundary preference against
the grain-boundary strength), the study's Figs. 6-9 under ``paper-as-run`` (zone and crack
maps of the four scenes, von Mises at 7.3 us), the printed values' crack maps early and at
the end, the granite zone maps and fracture against strength over seeds. It prints the
tables docs/paper.md quotes, as Markdown.
"""

import csv
import json
import shutil
import subprocess
import sys
from pathlib import Path

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from pfdem.plot import cohesive_frame, draw_crack_map, draw_zone_map, frame_times, save  # noqa: E402
from pfdem.scene.toml import value as toml_value  # noqa: E402

here = Path(__file__).resolve().parent
figures = here / "figures" / "paper"
PAPER = ("homogeneous", "gb-30", "gb-25", "gb-20")
LABEL = {"homogeneous": "homogeneous", "gb-30": "GB 30/60 MPa", "gb-25": "GB 25/55 MPa", "gb-20": "GB 20/40 MPa"}


#: Table 1's fracture energies read in the units of an Abaqus model in mm, N and MPa: 0.5 N/mm.
MM_ENERGIES = {f"interfaces.{kind}.mode_{mode}_energy": 500.0
               for kind in ("intragranular", "grain_boundary") for mode in ("I", "II")}
#: Table 1's penalty read as Abaqus' E_nn = E_ss = 3e4 (MPa) over a constitutive thickness of 1 mm.
MM_PENALTY = {"interfaces.stiffness": 3e10, "interfaces.constitutive_thickness": 1e-3}
DELETE = {"interfaces.on_failure": "delete"}
#: The readings of the study compared in docs/paper.md: name -> (what it reads, overrides of the
#: study's scenes). "as-run" is the paper-as-run preset (its sweep is run by name).
READINGS = {
    "si-printed": ("Table 1 and Section 3.2 in SI as printed: G = 0.5 J/m^2, pfdem's penalty (raised to "
                   "t0^2/G where too soft), broken faces to contact", {}),
    "mm-energies": ("the energies in mm-N-MPa: 0.5 N/mm = 500 J/m^2; pfdem's penalty; contact", MM_ENERGIES),
    "mm-all": ("energies and penalty in mm-N-MPa: 500 J/m^2, K = 3e4 MPa / 1 mm = 3e13 Pa/m; contact",
               MM_ENERGIES | MM_PENALTY),
    "si-abaqus": ("the printed values in SI under Abaqus' conventions: K = E_nn / T0 = 3e10 Pa/m (T0 = 1), "
                  "G = 0.5 J/m^2, brittle failure where G < t0^2 / 2K, deletion at full damage",
                  {"interfaces.stiffness": 3e10, "interfaces.consistency": "brittle"} | DELETE),
    "mm-energies-mc": ("mm-energies with Mohr-Coulomb initiation (friction angle 30 deg)",
                       MM_ENERGIES | {"interfaces.criterion": "mohr-coulomb"}),
    "mm-all-delete": ("mm-all with deletion at full damage", MM_ENERGIES | MM_PENALTY | DELETE),
    "as-run": ("mm-energies with deletion at full damage (Abaqus' default): the preset paper-as-run",
               MM_ENERGIES | DELETE),
}
SEEDS = (1, 2, 3)
STRENGTHS = ("gb-30", "gb-25", "gb-20")
OUTER_RADIUS = 10e-3


def pfdem(*args):
    subprocess.run([sys.executable, "-m", "pfdem", *args], check=True)


def summary(out: Path) -> dict:
    return json.loads((out / "summary.json").read_text())


def cracks_by_time(out: Path):
    """Broken edges of the last frame sorted by failure time: (t, cumulative GB length, cumulative length)."""
    xy, kind, t = cohesive_frame(out, -1, "failure_time")
    length = np.linalg.norm(xy[:, 1] - xy[:, 0], axis=1)
    broken = t >= 0
    order = np.argsort(t[broken], kind="stable")
    tb, lb, kb = t[broken][order], length[broken][order], kind[broken][order]
    return tb, np.cumsum(lb * (kb == 1)), np.cumsum(lb), length.sum()


def sector_spread(out: Path, t: float, sectors: int = 12) -> float:
    """Non-uniformity of the cracking around the bore at time t: the coefficient of variation
    (std / mean) of the crack length formed by t in ``sectors`` equal angular sectors."""
    xy, _, tf = cohesive_frame(out, -1, "failure_time")
    length = np.linalg.norm(xy[:, 1] - xy[:, 0], axis=1)
    mid = xy.mean(1)
    sector = ((np.arctan2(mid[:, 1], mid[:, 0]) + np.pi) / (2 * np.pi) * sectors).astype(int) % sectors
    formed = (tf >= 0) & (tf <= t)
    per = np.bincount(sector[formed], length[formed], minlength=sectors)
    return float(per.std() / max(per.mean(), 1e-300))


def grain_boundary_stress(out: Path, t: float, annulus=(2.5e-3, 8e-3)) -> str:
    """Stress at grain boundaries, in an annulus about the bore at the frame nearest t: the mean
    von Mises stress of the cells with a side on a grain boundary over that of the other cells,
    and how many times more often than their share such cells are among the 5 % most stressed."""
    with h5py.File(out / "fields.h5", "r") as f:
        cells = f["bulk/geometry"][:].reshape(-1, 3, 2)
        k = int(np.argmin(np.abs(frame_times(out) - t)))
        vm = f[f"frames/{sorted(f['frames'])[k]}/von_mises"][:]
        edges = f["cohesive/geometry"][:][f["cohesive/topology"][:]]
        kind = f["cohesive/kind"][:]
    def key(a, b):  # an edge by its end points, either way round
        return tuple(sorted((tuple(np.round(a, 12)), tuple(np.round(b, 12)))))

    boundary = {key(*e) for e in edges[kind == 1]}
    on_gb = np.array([any(key(c[i], c[(i + 1) % 3]) in boundary for i in range(3)) for c in cells])
    r = np.hypot(*cells.mean(1).T)
    ring = (r > annulus[0]) & (r < annulus[1])
    top = ring & (vm >= np.quantile(vm[ring], 0.95))
    mean_ratio = vm[ring & on_gb].mean() / vm[ring & ~on_gb].mean()
    top_ratio = (on_gb & top).sum() / top.sum() / ((on_gb & ring).sum() / ring.sum())
    return f"mean {mean_ratio:.2f}, top-5% {top_ratio:.2f}"


def paper_figures(sweep: Path):
    early = 1.0e-6
    fig, axes = plt.subplots(2, 4, figsize=(20, 10.5), dpi=80)
    for col, case in enumerate(PAPER):
        out = sweep / case
        k = int(np.argmin(np.abs(frame_times(out) - early)))
        for row, frame in enumerate((k, -1)):
            draw_crack_map(axes[row, col], out, frame)
            axes[row, col].set_title(f"{LABEL[case]}: {axes[row, col].get_title()}")
    save(fig, figures / "paper-crack-maps.png")

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.6), dpi=120)
    print("\n## si-printed: intergranular share of the cracks formed by t")
    for case in PAPER:
        t, gb, total, all_length = cracks_by_time(sweep / case)
        a.plot(t * 1e6, gb / np.maximum(total, 1e-300), label=LABEL[case])
        b.plot(t * 1e6, total / all_length, label=LABEL[case])
        at = {tt: float(np.interp(tt, t, gb / np.maximum(total, 1e-300))) for tt in (0.5e-6, 1e-6, 2e-6)}
        half = float(t[np.searchsorted(total, 0.5 * total[-1])])
        print(f"{case}: at 0.5/1/2 us {at[0.5e-6]:.3f}/{at[1e-6]:.3f}/{at[2e-6]:.3f}, final {gb[-1] / total[-1]:.3f}, "
              f"half the crack length by {half * 1e6:.2f} us, all by {t[-1] * 1e6:.2f} us")
    a.set_xlabel("t (us)")
    a.set_ylabel("intergranular share of the crack length formed by t")
    b.set_xlabel("t (us)")
    b.set_ylabel("broken length / all edge length")
    for ax in (a, b):
        ax.set_xlim(0, 5)
        ax.grid(alpha=0.3)
        ax.legend()
    save(fig, figures / "paper-intergranular-by-time.png")
    shutil.copy(sweep / "gb-30" / "von-mises.png", figures / "paper-von-mises.png")
    print("\n## si-printed: non-uniformity (sector CV of crack length formed by t)")
    for case in PAPER:
        print(case, *(f"t={t * 1e6:.1f}us cv={sector_spread(sweep / case, t):.3f}" for t in (0.5e-6, 1e-6, 2e-6)))
    print("gb-30 von Mises at grain-boundary cells / others (2.5-8 mm):",
          *(f"t={t * 1e6:.1f}us {grain_boundary_stress(sweep / 'gb-30', t)};" for t in (1e-6, 3.4e-6, 7.3e-6)))
    print("\n## si-printed: final figures")
    for case in PAPER:
        s = summary(sweep / case)
        fr, z = s["fracture"], s["zones"]
        print(f"{case}: broken {fr['broken']}, igf {fr['intergranular_fraction']:.3f}, "
              f"crushed {z['crushed_radius_m'] * 1e3:.2f} mm, radial {z['radial_cracks']}, "
              f"circumferential {z['circumferential_cracks']}, balance {s['energy']['max_abs_balance_error']:.1e}, "
              f"wall {s['wall_time_s']:.1f} s")


def load_figures(sweep: Path):
    """Zone maps of the load sweep (rows: pressure, columns: grain-boundary strength) and the
    intergranular fraction against pressure."""
    pressures = ("0.1", "0.15", "0.3")
    fig, axes = plt.subplots(2, 3, figsize=(21, 14), dpi=70)
    for col, p in enumerate(pressures):
        for row, gb in enumerate(("30", "20")):
            case = f"p{p}-gb-{gb}"
            draw_zone_map(axes[row, col], sweep / case)
            axes[row, col].set_title(f"{p} GPa, GB {gb} MPa: {axes[row, col].get_title()}", fontsize=9)
    save(fig, figures / "granite-load-zone-maps.png")
    print("\n## granite-load-sweep")
    fig, ax = plt.subplots(figsize=(6, 4.4), dpi=120)
    for gb, marker in (("30", "o"), ("20", "s")):
        igf = []
        for p in pressures:
            s = summary(sweep / f"p{p}-gb-{gb}")
            fr, z = s["fracture"], s["zones"]
            share = s["cohesive_edges"]["grain_boundary"] / sum(s["cohesive_edges"].values())
            igf.append(fr["intergranular_fraction"])
            print(f"p{p}-gb-{gb}: broken {fr['broken']}, igf {fr['intergranular_fraction']:.3f} "
                  f"(GB share of edges {share:.3f}), crushed {z['crushed_radius_m'] * 1e3:.2f} mm, "
                  f"radial {z['radial_cracks']} (longest {z['max_radial_crack_m'] * 1e3:.2f} mm), "
                  f"circumferential {z['circumferential_cracks']} "
                  f"({z['circumferential_crack_length_m'] * 1e3:.1f} mm), "
                  f"wall {s['wall_time_s']:.1f} s")
        ax.plot([float(p) for p in pressures], igf, marker=marker,
                label=f"grain boundaries {gb}/{2 * int(gb) if gb == '30' else 40} MPa")
    ax.axhline(share, color="k", ls=":", lw=0.8, label="grain-boundary share of all edges")
    ax.set_xlabel("borehole pressure (GPa)")
    ax.set_ylabel("intergranular fraction")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    save(fig, figures / "granite-load-intergranular.png")


def granite_figures(sweep: Path):
    fig, axes = plt.subplots(1, 3, figsize=(21, 7), dpi=80)
    for ax, case in zip(axes, ("gb-30-seed-1", "gb-25-seed-1", "gb-20-seed-1")):
        draw_zone_map(ax, sweep / case)
        ax.set_title(f"{case}: {ax.get_title()}", fontsize=9)
    save(fig, figures / "granite-zone-maps.png")
    fig, axes = plt.subplots(1, 2, figsize=(14, 7), dpi=80)
    for ax, case in zip(axes, ("gb-30-seed-1", "gb-20-seed-1")):
        draw_crack_map(ax, sweep / case)
        ax.set_title(f"{case}: {ax.get_title()}")
    save(fig, figures / "granite-crack-maps.png")
    shutil.copy(sweep / "fracture.png", figures / "granite-fracture.png")
    shutil.copy(sweep / "ppv.png", figures / "granite-ppv.png")
    shutil.copy(sweep / "gb-30-seed-1" / "von-mises.png", figures / "granite-von-mises.png")
    for case in ("gb-30-seed-1", "gb-20-seed-1"):
        print(case, "von Mises at grain-boundary cells / others (2.5-8 mm):",
              *(f"t={t * 1e6:.1f}us {grain_boundary_stress(sweep / case, t)};" for t in (1e-6, 3.4e-6, 7.3e-6)))
    print("\n## granite-gb-seeds: per case")
    with open(sweep / "summary.csv") as f:
        for row in csv.DictReader(f):
            print(row["case"], *(f"{k.split('.')[-1]}={figure(row, k):.4g}" for k in (
                "fracture.intergranular_fraction", "fracture.intergranular_fraction_outside_crushed",
                "fracture.gb_preference", "fracture.broken.intragranular", "fracture.broken.grain_boundary",
                "zones.crushed_radius_m", "zones.radial_cracks", "zones.max_radial_crack_m",
                "zones.circumferential_cracks", "zones.circumferential_crack_length_m", "gauges.r8.ppv_m_s")
                if k in row))
    print("\n## granite-gb-seeds: mean and std over seeds")
    with open(sweep / "statistics.csv") as f:
        for row in csv.DictReader(f):
            keys = ("fracture.intergranular_fraction", "fracture.intergranular_fraction_outside_crushed",
                    "fracture.gb_preference", "zones.crushed_radius_m", "zones.radial_cracks",
                    "zones.circumferential_cracks")
            print(row["interfaces.grain_boundary.tensile_strength"], row["cases"],
                  *(f"{k.split('.')[-1]}={figure(row, k + '.mean'):.4g}+-{figure(row, k + '.std'):.2g}" for k in keys))


def run_readings(work: Path) -> dict:
    """Each reading's sweeps over the seeds; returns {reading: {seed: sweep folder}}."""
    out = {}
    for name, (_, overrides) in READINGS.items():
        out[name] = {}
        for seed in SEEDS:
            folder = work / "readings" / name / f"seed-{seed}"
            if name == "as-run":
                pfdem("sweep", "paper-as-run-sweep", "-o", str(folder), "-q", "--set", f"seed={seed}")
            else:
                lines = ['base = "paper-baseline"', "ranks = 1", "parallel = 2", "", "[set]", f"seed = {seed}"]
                lines += [f'"{k}" = {toml_value(v)}' for k, v in overrides.items()]
                if seed == SEEDS[0]:  # no microstructure: the same ring on every seed
                    lines += ["", "[[cases]]", 'name = "homogeneous"', '"microstructure.kind" = "homogeneous"']
                lines += ["", "[[cases]]", 'name = "gb-30"']
                for case, (tn, ts) in (("gb-25", (25e6, 55e6)), ("gb-20", (20e6, 40e6))):
                    lines += ["", "[[cases]]", f'name = "{case}"',
                              f'"interfaces.grain_boundary.tensile_strength" = {tn!r}',
                              f'"interfaces.grain_boundary.shear_strength" = {ts!r}']
                spec = work / "readings" / f"{name}-seed-{seed}.toml"
                spec.parent.mkdir(parents=True, exist_ok=True)
                spec.write_text("\n".join(lines) + "\n")
                pfdem("sweep", str(spec), "-o", str(folder), "-q")
            out[name][seed] = folder
    return out


#: Figures measured outside the crushed zone: undefined (nan) where the specimen shattered.
OUTSIDE = ("fracture.intergranular_fraction_outside_crushed", "fracture.gb_preference",
           "fracture.grain_boundary_debonded_fraction", "fracture.intragranular_broken_fraction")


def figure(row: dict, key: str) -> float:
    """A summary.csv figure, nan where it is empty or undefined (the measures outside the crushed
    zone of a shattered specimen, whose crushed radius is the outer radius)."""
    value = row.get(key, "")
    if key in OUTSIDE and figure(row, "zones.crushed_radius_m") >= 0.999 * OUTER_RADIUS:
        return float("nan")
    return float(value) if value not in ("", "None") else float("nan")


def reading_rows(folders: dict) -> dict:
    """{(seed, case): summary.csv row} of one reading."""
    rows = {}
    for seed, folder in folders.items():
        with open(folder / "summary.csv") as f:
            for row in csv.DictReader(f):
                rows[seed, row["case"]] = row
    return rows


def verdicts(rows: dict) -> tuple[str, str]:
    """(a) the zones of Fig. 6: on every polycrystal case a crushed zone inside 0.7 of the outer
    radius, a radial and a circumferential crack; (b) the trend of Fig. 8: on every seed the
    intergranular fraction outside the crushed zone rises from 30/60 to 25/55 to 20/40 MPa,
    transgranular (< 1/3) at 30/60 and intergranular-dominated (> 1/2) at 20/40."""
    cases = [r for (seed, case), r in rows.items() if case in STRENGTHS]
    done = [r for r in cases if r["status"] == "done"]
    zoned = [r for r in done if figure(r, "zones.crushed_radius_m") < 0.7 * OUTER_RADIUS
             and figure(r, "zones.radial_cracks") >= 1 and figure(r, "zones.circumferential_cracks") >= 1]
    trend = 0
    for seed in SEEDS:
        igf = [figure(rows.get((seed, c), {}), "fracture.intergranular_fraction_outside_crushed") for c in STRENGTHS]
        trend += bool(igf[0] < igf[1] < igf[2] and igf[0] < 1 / 3 and igf[2] > 0.5)
    failed = len(cases) - len(done)
    a = f"{len(zoned)}/{len(cases)}" + (f" ({failed} failed)" if failed else "")
    return a, f"{trend}/{len(SEEDS)}"


def mean_std(values) -> str:
    v = np.array([x for x in values if np.isfinite(x)])
    if not len(v):
        return "-"
    return f"{v.mean():.3g} ± {v.std(ddof=1):.2g}" if len(v) > 1 else f"{v[0]:.3g}"


def readings_tables(readings: dict) -> None:
    print("\n## readings: verdicts\n")
    print("| reading | what it reads | (a) zones, cases | (b) trend, seeds | crushed radius (mm) | radial cracks "
          "| circumferential cracks | max balance error | wall time per case (s) |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name, folders in readings.items():
        rows = reading_rows(folders)
        poly = [r for (_, c), r in rows.items() if c in STRENGTHS and r["status"] == "done"]
        a, b = verdicts(rows)
        col = {k: mean_std(figure(r, k) * (1e3 if k.endswith("_m") else 1) for r in poly)
               for k in ("zones.crushed_radius_m", "zones.radial_cracks", "zones.circumferential_cracks",
                         "wall_time_s")}
        balance = max((figure(r, "energy.max_abs_balance_error") for r in rows.values() if r["status"] == "done"),
                      default=float("nan"))
        print(f"| `{name}` | {READINGS[name][0]} | {a} | {b} | {col['zones.crushed_radius_m']} | "
              f"{col['zones.radial_cracks']} | {col['zones.circumferential_cracks']} | {balance:.1e} | "
              f"{col['wall_time_s']} |")
    for key, label in (("fracture.intergranular_fraction_outside_crushed", "intergranular fraction outside the "
                        "crushed zone"), ("fracture.gb_preference", "grain-boundary preference (odds ratio)"),
                       ("fracture.grain_boundary_debonded_fraction", "debonded share of the grain-boundary length"),
                       ("fracture.intergranular_fraction", "intergranular fraction, whole specimen")):
        print(f"\n## readings: {label}, per seed 1 / 2 / 3 and mean ± std\n")
        print("| reading | 30/60 MPa | 25/55 MPa | 20/40 MPa |")
        print("| --- | --- | --- | --- |")
        for name, folders in readings.items():
            rows = reading_rows(folders)
            cells = []
            for case in STRENGTHS:
                v = [figure(rows.get((seed, case), {}), key) for seed in SEEDS]
                shown = " / ".join(f"{x:.3g}" if np.isfinite(x) else "-" for x in v)
                cells.append(shown + (f" ({mean_std(v)})" if np.isfinite(v).any() else ""))
            print(f"| `{name}` | " + " | ".join(cells) + " |")
    print("\n## readings: homogeneous ring (seed 1)\n")
    for name, folders in readings.items():
        r = reading_rows(folders).get((1, "homogeneous"))
        if r:
            crushed, radial = figure(r, "zones.crushed_radius_m"), figure(r, "zones.radial_cracks")
            circ, broken = figure(r, "zones.circumferential_cracks"), figure(r, "fracture.broken.intragranular")
            print(f"{name}: crushed {crushed * 1e3:.2f} mm, radial {radial:.0f}, circumferential {circ:.0f}, "
                  f"broken {broken:.0f} of {figure(r, 'cohesive_edges.intragranular'):.0f}")


def readings_figures(readings: dict) -> None:
    """The readings side by side: crack maps at 32 us (30/60 and 20/40 MPa, seed 1), and the
    two trend figures against the grain-boundary strength (mean and spread over the seeds)."""
    names = list(readings)
    fig, axes = plt.subplots(2, len(names), figsize=(4.2 * len(names), 8.6), dpi=70)
    for col, name in enumerate(names):
        for row, case in enumerate(("gb-30", "gb-20")):
            ax = axes[row, col]
            draw_crack_map(ax, readings[name][1] / case, legend=False)
            ax.set_title(f"{name}, {LABEL[case]}", fontsize=9)
            ax.set_xticks([])
            ax.set_yticks([])
    save(fig, figures / "readings-crack-maps.png")
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6), dpi=120)
    x = np.array([30.0, 25.0, 20.0])
    for name in names:
        rows = reading_rows(readings[name])
        for ax, key in zip(axes, ("fracture.intergranular_fraction_outside_crushed", "fracture.gb_preference")):
            v = np.array([[figure(rows.get((seed, c), {}), key) for seed in SEEDS] for c in STRENGTHS])
            ax.errorbar(x, np.nanmean(v, 1), yerr=np.nanstd(v, 1, ddof=1), marker="o", capsize=3, label=name)
    axes[0].set_ylabel("intergranular fraction outside the crushed zone")
    axes[1].set_ylabel("grain-boundary preference (odds ratio)")
    axes[1].set_yscale("log")
    axes[1].axhline(1.0, color="k", ls=":", lw=0.8)
    axes[0].axhspan(0.5, 1.0, color="0.9", zorder=0)
    for ax in axes:
        ax.set_xlabel("grain-boundary tensile strength (MPa; shear 60 / 55 / 40)")
        ax.invert_xaxis()
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    save(fig, figures / "readings-trend.png")


def as_run_figures(folders: dict) -> None:
    """The study's Figs. 6-9 under paper-as-run (seed 1): zone maps and crack maps of its four
    scenes at 32 us, and von Mises at 7.3 us."""
    sweep = folders[1]
    fig, axes = plt.subplots(2, 4, figsize=(20, 10.5), dpi=70)
    for col, case in enumerate(PAPER):
        draw_zone_map(axes[0, col], sweep / case)
        draw_crack_map(axes[1, col], sweep / case)
        for row in range(2):
            axes[row, col].set_title(f"{LABEL[case]}\n{axes[row, col].get_title()}", fontsize=10)
    save(fig, figures / "as-run-maps.png")
    for case in ("gb-30", "gb-20"):
        pfdem("plot", str(sweep / case))
        shutil.copy(sweep / case / "von-mises.png", figures / f"as-run-von-mises-{case}.png")
        print(f"as-run {case} von Mises at grain-boundary cells / others (2.5-8 mm):",
              *(f"t={t * 1e6:.1f}us {grain_boundary_stress(sweep / case, t)};" for t in (3.4e-6, 7.3e-6)))
    print("\n## as-run: non-uniformity (sector CV of crack length formed by t)")
    for case in PAPER:
        print(case, *(f"t={t * 1e6:.1f}us cv={sector_spread(sweep / case, t):.3f}" for t in (1e-6, 2e-6, 32e-6)))


#: The study's mesh check (Section 2.2): element size at the bore and at the outer boundary.
MESHES = {"coarse": (0.7e-3, 1.4e-3), "baseline": (0.5e-3, 1.0e-3), "fine": (0.3e-3, 0.6e-3)}
GAUGE_RADII = (3e-3, 5e-3, 7e-3, 9e-3)
#: The fastest P wave of the two minerals (quartz, plane strain): the window closes early.
P_WAVE = float(np.sqrt(94.5e9 * (1 - 0.08) / ((1 + 0.08) * (1 - 2 * 0.08) * 2650)))


def principal(stress: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """In-plane principal stresses (s1 >= s3) of rows (sxx, syy, sxy)."""
    c = 0.5 * (stress[..., 0] + stress[..., 1])
    r = np.hypot(0.5 * (stress[..., 0] - stress[..., 1]), stress[..., 2])
    return c + r, c - r


def peak_stresses(short: Path, crushed: float, h_inner: float) -> tuple:
    """From a short run: the peak s1 at each gauge radius (the mean over its rays) before the wave
    reflected from the outer boundary returns there, t < (2 R_out - R_in - r) / c_P, and the
    peak s1 and compression |s3| over the cells outside the crushed zone (and the first layer of
    cells) up to t < 2 (R_out - R_in) / c_P. Returns ({r: s1}, s1, |s3|, cells)."""
    rin = 1.6125e-3
    with open(short / "gauges.csv") as f:
        rows = list(csv.DictReader(f))
    at = {}
    for radius in GAUGE_RADII:
        window = (2 * OUTER_RADIUS - rin - radius) / P_WAVE
        peak = {}
        for r in rows:
            if r["gauge"].startswith(f"r{int(radius * 1e3)}-") and float(r["t"]) <= window:
                s1, _ = principal(np.array([float(r["sxx"]), float(r["syy"]), float(r["sxy"])]))
                peak[r["gauge"]] = max(peak.get(r["gauge"], -np.inf), float(s1))
        at[radius] = float(np.mean(list(peak.values())))
    with h5py.File(short / "fields.h5", "r") as f:
        cells = f["bulk/geometry"][:][f["bulk/topology"][:]].mean(1)
        outside = np.hypot(*cells.T) > max(crushed, rin + h_inner)
        times = frame_times(short)
        s1max = s3max = 0.0
        for k, frame in enumerate(sorted(f["frames"])):
            if times[k] > 2 * (OUTER_RADIUS - rin) / P_WAVE:
                break
            s1, s3 = principal(f[f"frames/{frame}/stress"][:][outside])
            s1max, s3max = max(s1max, float(s1.max())), max(s3max, float(-s3.min()))
    return at, s1max, s3max, summary(short)["cells"]


def mesh_check(work: Path) -> None:
    """paper-as-run on the study's three meshes, and the same ring without cohesive edges (the
    continuum under the same load: the bulk's own discretisation error). A short run (6 us,
    fields every 0.1 us, gauges at 3, 5, 7, 9 mm on four rays) gives the peak stresses of
    :func:`peak_stresses`; the full run (as-run only) the crack figures at 32 us."""
    gauges = ", ".join(f'{{name = "r{int(r * 1e3)}-{a}", position = [{r * np.cos(np.radians(a)):.6e}, '
                       f'{r * np.sin(np.radians(a)):.6e}]}}' for r in GAUGE_RADII for a in (0, 90, 180, 270))
    variants = {"paper-as-run": [], "continuum (interfaces.model = none)": ["--set", "interfaces.model='none'"]}
    print(f"\n## mesh check (c_P = {P_WAVE:.0f} m/s)")
    for label, extra in variants.items():
        tag = "" if not extra else "-continuum"
        peaks, cracks = {}, {}
        for name, (hi, ho) in MESHES.items():
            sets = ["--set", f"geometry.h_inner={hi}", "--set", f"geometry.h_outer={ho}", *extra]
            short, full = work / "mesh" / f"{name}{tag}-short", work / "mesh" / name
            if not (short / "summary.json").exists():
                pfdem("run", "paper-as-run", "-o", str(short), "-q", *sets, "--set", "t_end=6e-6",
                      "--set", "output.every=1e-7", "--set", "output.history_every=1e-8", "--set", f"gauges=[{gauges}]")
            crushed = 0.0
            if not extra:
                if not (full / "summary.json").exists():
                    pfdem("run", "paper-as-run", "-o", str(full), "-q", *sets)
                s_full = summary(full)
                crushed = s_full["zones"]["crushed_radius_m"]
                cracks[name] = (s_full["fracture"], s_full["zones"], s_full["cells"], s_full["wall_time_s"])
            peaks[name] = peak_stresses(short, crushed, hi)
        print(f"\n### {label}\n")
        print("| mesh (h at bore / outer) | cells | " + " | ".join(f"s1 at {r * 1e3:.0f} mm" for r in GAUGE_RADII)
              + " | s1 outside the crushed zone | compression there |")
        print("| --- | ---: | " + " | ".join("---:" for _ in GAUGE_RADII) + " | ---: | ---: |")
        base = peaks["baseline"]
        for name, (at, s1max, s3max, ncells) in peaks.items():
            hi, ho = MESHES[name]

            def rel(x, ref, name=name):
                return "" if name == "baseline" else f" ({(x - ref) / ref:+.1%})"

            cols = [f"{at[r] / 1e6:.1f} MPa{rel(at[r], base[0][r])}" for r in GAUGE_RADII]
            print(f"| {name} ({hi * 1e3:.1f} / {ho * 1e3:.1f} mm) | {ncells} | " + " | ".join(cols)
                  + f" | {s1max / 1e6:.0f} MPa{rel(s1max, base[1])} | {s3max / 1e6:.0f} MPa{rel(s3max, base[2])} |")
        if cracks:
            print("\n| mesh | cells | crushed radius | radial cracks | circumferential cracks | intergranular fraction "
                  "outside the crushed zone | debonded grain-boundary share | preference | wall time |")
            print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
            def shown(x, form):
                return "-" if x is None else format(x, form)

            for name, (fr, z, ncells, wall) in cracks.items():
                print(f"| {name} | {ncells} | {z['crushed_radius_m'] * 1e3:.2f} mm | {z['radial_cracks']} | "
                      f"{z['circumferential_cracks']} | {shown(fr['intergranular_fraction_outside_crushed'], '.3f')} | "
                      f"{shown(fr['grain_boundary_debonded_fraction'], '.3f')} | {shown(fr['gb_preference'], '.2f')} | "
                      f"{wall:.1f} s |")


def mesh_trend(work: Path, baseline: Path) -> None:
    """paper-as-run-sweep (seed 1) on the coarse and fine meshes beside the baseline's: do the
    zones and the trend survive the mesh?"""
    print("\n### the study's four scenes under paper-as-run on each mesh (seed 1)\n")
    print("| mesh | scene | crushed radius | radial cracks | circumferential cracks | intergranular fraction outside "
          "the crushed zone | preference |")
    print("| --- | --- | ---: | ---: | ---: | ---: | ---: |")
    for name, (hi, ho) in MESHES.items():
        folder = baseline if name == "baseline" else work / "mesh" / f"trend-{name}"
        if name != "baseline":
            pfdem("sweep", "paper-as-run-sweep", "-o", str(folder), "-q", "--set", f"geometry.h_inner={hi}",
                  "--set", f"geometry.h_outer={ho}")
        with open(folder / "summary.csv") as f:
            for r in csv.DictReader(f):
                pref = figure(r, "fracture.gb_preference")
                print(f"| {name} | {r['case']} | {figure(r, 'zones.crushed_radius_m') * 1e3:.2f} mm | "
                      f"{figure(r, 'zones.radial_cracks'):.0f} | {figure(r, 'zones.circumferential_cracks'):.0f} | "
                      f"{figure(r, 'fracture.intergranular_fraction_outside_crushed'):.3f} | "
                      + (f"{pref:.2f} |" if np.isfinite(pref) else "- |"))


def shrink(folder: Path):
    """Store the figures as 256-colour PNGs (maps are a few flat colours): a fraction of the bytes."""
    from PIL import Image

    for png in folder.glob("*.png"):
        Image.open(png).convert("RGB").quantize(colors=256).save(png, optimize=True)


def main():
    work = Path(sys.argv[1] if len(sys.argv) > 1 else "paper-runs").resolve()
    figures.mkdir(parents=True, exist_ok=True)
    readings = run_readings(work)
    for name in ("granite-load-sweep", "granite-gb-seeds"):
        pfdem("sweep", name, "-o", str(work / name), "-q")
        pfdem("plot", str(work / name))
    pfdem("plot", str(readings["as-run"][1]))
    shutil.copy(readings["as-run"][1] / "claims.png", figures / "as-run-claims.png")
    for case in ("gb-30-seed-1",):
        pfdem("plot", str(work / "granite-gb-seeds" / case))
    readings_tables(readings)
    readings_figures(readings)
    as_run_figures(readings["as-run"])
    mesh_check(work)
    mesh_trend(work, readings["as-run"][1])
    pfdem("plot", str(readings["si-printed"][1] / "gb-30"))
    paper_figures(readings["si-printed"][1])
    load_figures(work / "granite-load-sweep")
    granite_figures(work / "granite-gb-seeds")
    shrink(figures)


if __name__ == "__main__":
    main()
