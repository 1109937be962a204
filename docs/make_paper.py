"""Figures and figures-of-merit for docs/paper.md, made by running pfdem itself:

    ./run python docs/make_paper.py [WORK]

WORK (default ./paper-runs) keeps the sweeps' output; the sweeps restart, so a second call
only redraws. It runs

1. ``pfdem sweep paper-sweep`` (the study's four scenes, 2 ranks each, 32 us);
2. ``pfdem sweep granite-load-sweep`` (granite toughness under 0.1, 0.15 and 0.3 GPa, grain
   boundaries 30/60 and 20/40 MPa);
3. ``pfdem sweep granite-gb-seeds`` (granite toughness at 0.15 GPa, three grain-boundary
   strengths on three microstructures);

and draws into docs/figures/paper/: crack maps of the four paper scenes early and at the
end, the intergranular share of the cracks formed by time t, the granite zone maps,
fracture against grain-boundary strength over seeds, von Mises snapshots and PPV. It prints
the numbers docs/paper.md quotes.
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

here = Path(__file__).resolve().parent
figures = here / "figures" / "paper"
PAPER = ("homogeneous", "gb-30", "gb-25", "gb-20")
LABEL = {"homogeneous": "homogeneous", "gb-30": "GB 30/60 MPa", "gb-25": "GB 25/55 MPa", "gb-20": "GB 20/40 MPa"}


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
    print("\n## paper-sweep: intergranular share of the cracks formed by t")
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
    print("\n## paper-sweep: non-uniformity (sector CV of crack length formed by t)")
    for case in PAPER:
        print(case, *(f"t={t * 1e6:.1f}us cv={sector_spread(sweep / case, t):.3f}" for t in (0.5e-6, 1e-6, 2e-6)))
    print("gb-30 von Mises at grain-boundary cells / others (2.5-8 mm):",
          *(f"t={t * 1e6:.1f}us {grain_boundary_stress(sweep / 'gb-30', t)};" for t in (1e-6, 3.4e-6, 7.3e-6)))
    print("\n## paper-sweep: final figures")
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
            print(row["case"], *(f"{k.split('.')[-1]}={float(row[k]):.4g}" for k in (
                "fracture.intergranular_fraction", "fracture.broken.intragranular", "fracture.broken.grain_boundary",
                "zones.crushed_radius_m", "zones.radial_cracks", "zones.max_radial_crack_m",
                "zones.circumferential_cracks", "zones.circumferential_crack_length_m", "gauges.r8.ppv_m_s")
                if k in row))
    print("\n## granite-gb-seeds: mean and std over seeds")
    with open(sweep / "statistics.csv") as f:
        for row in csv.DictReader(f):
            keys = ("fracture.intergranular_fraction", "zones.crushed_radius_m", "zones.radial_cracks",
                    "zones.circumferential_cracks")
            print(row["interfaces.grain_boundary.tensile_strength"], row["cases"],
                  *(f"{k.split('.')[-1]}={float(row[k + '.mean']):.4g}+-{float(row[k + '.std']):.2g}" for k in keys))


def shrink(folder: Path):
    """Store the figures as 256-colour PNGs (maps are a few flat colours): a fraction of the bytes."""
    from PIL import Image

    for png in folder.glob("*.png"):
        Image.open(png).convert("RGB").quantize(colors=256).save(png, optimize=True)


def main():
    work = Path(sys.argv[1] if len(sys.argv) > 1 else "paper-runs").resolve()
    figures.mkdir(parents=True, exist_ok=True)
    for name in ("paper-sweep", "granite-load-sweep", "granite-gb-seeds"):
        pfdem("sweep", name, "-o", str(work / name), "-q")
        pfdem("plot", str(work / name))
    for case in ("gb-30",):
        pfdem("plot", str(work / "paper-sweep" / case))
    for case in ("gb-30-seed-1",):
        pfdem("plot", str(work / "granite-gb-seeds" / case))
    paper_figures(work / "paper-sweep")
    load_figures(work / "granite-load-sweep")
    granite_figures(work / "granite-gb-seeds")
    shrink(figures)


if __name__ == "__main__":
    main()
