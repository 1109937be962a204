"""PNG figures made by pfdem's own code (matplotlib, no screen needed)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Sequence

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from pfdem.mesh import Mesh
    from pfdem.microstructure.tessellation import Tessellation

#: Grain tints per mineral (feldspar pinkish, quartz grey, further minerals from a cycle).
MINERAL_COLOURS = ["#e8b4a0", "#b8c4cc", "#c9d9a6", "#e0d08c", "#a6b8d9"]


def save(fig: Figure, path: Path) -> Path:
    """Lay the figure out, write it as PNG to path, free it; return path."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_mesh(mesh: Mesh, path: Path, title: str = "") -> Path:
    """Grains tinted by mineral, grain boundaries in black, the triangles in thin lines."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PolyCollection

    from pfdem.mesh import GRAIN_BOUNDARY

    rng = np.random.default_rng(0)
    shade = 0.85 + 0.15 * rng.random(int(mesh.cell_grain.max()) + 1)
    base = np.array([matplotlib.colors.to_rgb(MINERAL_COLOURS[m % len(MINERAL_COLOURS)]) for m in mesh.cell_mineral])
    colours = np.clip(base * shade[mesh.cell_grain, None], 0, 1)
    fig, ax = plt.subplots(figsize=(7, 7), dpi=150)
    ax.add_collection(PolyCollection(mesh.points[mesh.cells], facecolors=colours, edgecolors="#555555",
                                     linewidths=0.15))
    gb = mesh.edges[mesh.edge_kind == GRAIN_BOUNDARY]
    ax.add_collection(LineCollection(mesh.points[gb], colors="k", linewidths=0.9))
    ax.autoscale()
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    handles = [plt.Rectangle((0, 0), 1, 1,
                             color=MINERAL_COLOURS[i % len(MINERAL_COLOURS)]) for i in range(len(mesh.materials))]
    ax.legend(handles, mesh.materials, loc="upper right")
    ax.set_title(title)
    return save(fig, path)


def plot_tessellation(tess: Tessellation, names: list[str], path: Path, title: str = "") -> Path:
    """The tessellated box before the cut, grains tinted by mineral."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    fig, ax = plt.subplots(figsize=(7, 7), dpi=150)
    polys = [tess.vertices[g] for g in tess.grains]
    colours = [MINERAL_COLOURS[m % len(MINERAL_COLOURS)] for m in tess.mineral]
    ax.add_collection(PolyCollection(polys, facecolors=colours, edgecolors="k", linewidths=0.6))
    ax.autoscale()
    ax.set_aspect("equal")
    ax.set_title(title)
    handles = [plt.Rectangle((0, 0), 1, 1, color=MINERAL_COLOURS[i % len(MINERAL_COLOURS)]) for i in range(len(names))]
    ax.legend(handles, names, loc="upper right")
    return save(fig, path)


# ------------------------------------------------------------------ one run (pfdem plot OUT)
#: Cracks by kind: transgranular (intragranular) and intergranular (grain boundary).
CRACK_COLOURS = {0: "#c0392b", 1: "#1f4fbf"}


def frame_times(out: Path) -> np.ndarray:
    """Times of the field frames: those of the ``bulk`` grid's time series in fields.xdmf (the
    ``cohesive`` grid, when there is one, lists the same frames again)."""
    import xml.etree.ElementTree as ET

    series = ET.parse(out / "fields.xdmf").getroot().find("Domain/Grid[@Name='bulk']")
    return np.array([float(t.get("Value")) for t in series.findall("Grid/Time")])


def cohesive_frame(out: Path, frame: int = -1, field: str = "broken") -> tuple | None:
    """Every cohesive edge as (segments (n, 2, 2) in the reference configuration, kind (n,),
    the frame's ``field`` (n,)), read from fields.h5 (serial h5py: the file is complete);
    None without cohesive edges."""
    import h5py

    with h5py.File(out / "fields.h5", "r") as f:
        if "cohesive" not in f:
            return None
        name = sorted(f["frames"])[frame]
        return (f["cohesive/geometry"][:][f["cohesive/topology"][:]], f["cohesive/kind"][:],
                f[f"frames/{name}/{field}"][:])


def crack_segments(out: Path, frame: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """The broken cohesive edges of a frame as (segments (n, 2, 2) in the reference
    configuration, kind (n,))."""
    edges = cohesive_frame(out, frame)
    if edges is None:
        return np.zeros((0, 2, 2)), np.zeros(0, int)
    xy, kind, broken = edges
    return xy[broken > 0], kind[broken > 0]


#: Zone classes of pfdem.fracture.edge_zones: crushed, radial, circumferential, other, microcrack.
ZONE_COLOURS = {1: "#7f7f7f", 2: "#d62728", 3: "#1f77b4", 4: "#2ca02c", 5: "#ff9f1c"}


def edge_zone_classes(out: Path, frame: int = -1) -> tuple:
    """Every cohesive edge of a frame (segments (n, 2, 2), reference configuration) with its zone
    class (pfdem.fracture.edge_zones) and the zone figures, from fields.h5 and scene.toml. The
    file keeps each edge's end points; equal coordinates are one mesh vertex."""
    from pfdem import fracture
    from pfdem.microstructure.specimen import specimen_radius

    edges = cohesive_frame(out, frame)
    if edges is None:
        return np.zeros((0, 2, 2)), np.zeros(0, np.int8), fracture.no_zones()
    xy, _, broken = edges
    broken = broken > 0
    _, vertices = np.unique(xy.reshape(-1, 2), axis=0, return_inverse=True)
    g = scene_value(out / "scene.toml", "geometry")
    center = np.asarray(g["center"], float)
    outer = specimen_radius(g["shape"], g.get("outer_radius"), g.get("size"))
    mid = xy.mean(1)
    z, classes = fracture.edge_zones(np.hypot(*(mid - center).T), broken, xy, vertices.reshape(-1, 2),
                                     np.linalg.norm(xy[:, 1] - xy[:, 0], axis=1), center, g["inner_radius"], outer)
    return xy, classes, z


def grain_tint(out: Path) -> np.ndarray:
    """The reference cells (n, 3, 2) and their colours: grains tinted by mineral, shaded per grain."""
    import h5py
    import matplotlib

    with h5py.File(out / "fields.h5", "r") as f:
        xy = f["bulk/geometry"][:].reshape(-1, 3, 2)
        mineral, grain = f["bulk/mineral"][:], f["bulk/grain"][:]
    shade = 0.85 + 0.15 * np.random.default_rng(0).random(int(grain.max()) + 1)
    tint = np.array([matplotlib.colors.to_rgb(MINERAL_COLOURS[m % len(MINERAL_COLOURS)]) for m in mineral])
    return xy, np.clip(tint * shade[grain, None], 0, 1)


def draw_crack_map(ax: Axes, out: Path, frame: int = -1, legend: bool = True) -> None:
    """Cracks of a frame over the grains, by kind, like the study's Figs. 6-8."""
    from matplotlib.collections import LineCollection, PolyCollection

    xy, tint = grain_tint(out)
    segs, kind = crack_segments(out, frame)
    ax.add_collection(PolyCollection(xy, facecolors=tint, edgecolors="none"))
    for k, label in ((0, "transgranular"), (1, "intergranular")):
        sel = kind == k
        ax.add_collection(LineCollection(segs[sel], colors=CRACK_COLOURS[k], linewidths=0.9,
                                         label=f"{label} ({int(sel.sum())})"))
    ax.autoscale()
    ax.set_aspect("equal")
    if legend:
        ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"cracks at t = {frame_times(out)[frame] * 1e6:.2f} us")


def draw_zone_map(ax: Axes, out: Path, frame: int = -1) -> dict:
    """Broken edges of a frame by zone class (crushed, radial, circumferential, ...) as
    summary.json counts them, the crushed radius dashed; returns the zone figures."""
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection, PolyCollection

    from pfdem.fracture import CLASS_NAMES

    xy, tint = grain_tint(out)
    segs, classes, z = edge_zone_classes(out, frame)
    ax.add_collection(PolyCollection(xy, facecolors=np.clip(0.35 + 0.65 * tint, 0, 1), edgecolors="none"))
    for k, colour in ZONE_COLOURS.items():
        sel = classes == k
        ax.add_collection(LineCollection(segs[sel], colors=colour, linewidths=1.0,
                                         label=f"{CLASS_NAMES[k]} ({int(sel.sum())})"))
    if z["crushed_radius_m"] > 0:
        g = scene_value(out / "scene.toml", "geometry")
        ax.add_patch(plt.Circle(g["center"], z["crushed_radius_m"], fill=False, ls="--", color="k", lw=0.8))
    ax.autoscale()
    ax.set_aspect("equal")
    ax.legend(loc="upper right", fontsize=8)
    ax.set_title(f"zones at t = {frame_times(out)[frame] * 1e6:.2f} us: "
                 f"crushed r = {z['crushed_radius_m'] * 1e3:.2f} mm, "
                 f"{z['radial_cracks']} radial, {z['circumferential_cracks']} circumferential", fontsize=9)
    return z


def plot_run(out: Path, times: Sequence[float] = (3.4e-6, 7.3e-6), vmax: float = 200e6) -> list[Path]:
    """PNG figures of a finished run into OUT: crack-map.png (cracks over the grains, by
    kind, at the last frame), zone-map.png (the broken edges by zone class, docs/theory.md),
    von-mises.png (the frames nearest ``times``, 0..vmax),
    gauges.png (velocity histories and their amplitude spectra) and energy.png."""
    import h5py
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection

    out = Path(out)
    written = []
    with h5py.File(out / "fields.h5", "r") as f:
        xy = f["bulk/geometry"][:].reshape(-1, 3, 2)
        frames = sorted(f["frames"])
        ftimes = frame_times(out)
        picks = sorted({int(np.argmin(np.abs(ftimes - t))) for t in times})
        snaps = [(ftimes[k], f[f"frames/{frames[k]}/von_mises"][:],
                  f[f"frames/{frames[k]}/displacement"][:].reshape(-1, 3, 2)) for k in picks
                 if "von_mises" in f[f"frames/{frames[k]}"]]
    for name, draw in (("crack-map.png", draw_crack_map), ("zone-map.png", draw_zone_map)):
        fig, ax = plt.subplots(figsize=(7, 7), dpi=150)
        draw(ax, out)
        written.append(save(fig, out / name))

    # Von Mises snapshots on the deformed cells, like the study's Fig. 9.
    if snaps:
        fig, axes = plt.subplots(1, len(snaps), figsize=(6 * len(snaps), 5.4), dpi=130, squeeze=False)
        for ax, (t, vm, disp) in zip(axes[0], snaps):
            coll = PolyCollection(xy + disp, array=vm / 1e6, cmap="jet", edgecolors="none")
            coll.set_clim(0, vmax / 1e6)
            ax.add_collection(coll)
            ax.autoscale()
            ax.set_aspect("equal")
            ax.set_title(f"von Mises stress, t = {t * 1e6:.2f} us")
            fig.colorbar(coll, ax=ax, label="MPa")
        written.append(save(fig, out / "von-mises.png"))

    # Gauge velocities and their spectra.
    g = np.genfromtxt(out / "gauges.csv", delimiter=",", names=True, dtype=None, encoding=None)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4), dpi=130)
    for name in dict.fromkeys(g["gauge"]):
        rows = g[g["gauge"] == name]
        t, speed = rows["t"], np.hypot(rows["vx"], rows["vy"])
        ax1.plot(t * 1e6, speed, label=name)
        if len(t) > 2:
            dt = np.median(np.diff(t))
            ax2.loglog(np.fft.rfftfreq(len(t), dt)[1:] / 1e6, np.abs(np.fft.rfft(rows["vx"]))[1:] * dt, label=name)
    ax1.set(xlabel="t (us)", ylabel="|v| (m/s)", title="gauge velocity")
    ax2.set(xlabel="frequency (MHz)", ylabel="|FFT(v_x)| (m)", title="amplitude spectrum")
    ax1.legend(fontsize=8)
    written.append(save(fig, out / "gauges.png"))

    # Energy partition over time.
    e = np.genfromtxt(out / "energy.csv", delimiter=",", names=True)
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=130)
    for col in ("external_work", "kinetic", "strain", "cohesive_elastic", "dissipated"):
        ax.plot(e["t"] * 1e6, np.maximum(e[col], 1e-12), label=col)
    ax.set(xlabel="t (us)", ylabel="J per m of thickness", yscale="log", title="energy partition")
    ax.legend(fontsize=8)
    written.append(save(fig, out / "energy.png"))
    return written


# ------------------------------------------------------------------ a sweep (pfdem plot OUT)
def scene_value(path: Path, key: str) -> object:
    """The value of a dotted scene key (list entries by index) in a resolved scene.toml."""
    import tomllib

    node = tomllib.loads(path.read_text())
    for part in key.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def sweep_groups(out: Path, meta: dict, rows: list[dict]) -> tuple[str, dict]:
    """The cases of a sweep grouped for its figures: by the value of a varied numeric key that
    determines every other varied key (seeds aside), mean and spread over each group's seeds;
    else case by case. Returns (the key or "case", {value or case name: rows})."""
    def value(r, key):  # a case that leaves the key at its base value: its resolved scene's (None: not given)
        if r.get(key, "") != "":
            return r[key]
        try:
            return scene_value(out / r["case"] / "scene.toml", key)
        except KeyError:
            return None

    def number(x):
        try:
            return float(x)
        except (TypeError, ValueError):
            return None

    varied = [k for k in meta["overridden"] if k != "seed" and len({r.get(k) for r in rows}) > 1]
    # Each varied key's value per case, read once: a number where it is one (1 and 1.0 alike).
    resolved = {}
    for key in varied:
        raw = [value(r, key) for r in rows]
        resolved[key] = [number(x) if number(x) is not None else str(x) for x in raw]
    for key in varied:
        if not all(isinstance(x, float) for x in resolved[key]):
            continue
        groups = {}
        for i, x in enumerate(resolved[key]):
            groups.setdefault(x, []).append(i)
        if all(len({resolved[other][i] for i in members}) == 1 for other in varied for members in groups.values()):
            return key, {x: [rows[i] for i in groups[x]] for x in sorted(groups)}
    return "case", {r["case"]: [r] for r in rows}


#: The figures the study's claims are judged by (summary.csv columns), one panel each.
CLAIMS = (("zones.crushed_radius_m", "crushed radius (mm)", 1e3, False),
          ("zones.radial_cracks", "radial cracks", 1.0, False),
          ("zones.circumferential_cracks", "circumferential cracks", 1.0, False),
          ("fracture.intergranular_fraction_outside_crushed", "intergranular fraction\noutside the crushed zone", 1.0,
           False),
          ("fracture.gb_preference", "grain-boundary preference\n(odds ratio, 1 = none)", 1.0, True))


def plot_sweep(out: Path) -> list[Path]:
    """PNG figures of a sweep into OUT: fracture.png (intergranular fraction and crack
    length by kind), claims.png (the zones, the intergranular fraction outside the crushed
    zone and the grain-boundary preference), each against the varied key (mean and standard
    deviation over seeds) or case by case (:func:`sweep_groups`), and ppv.png (each gauge's
    peak particle velocity against its distance from the centre). Cases where a figure is
    undefined (the preference of a homogeneous material) leave it out."""
    import csv
    import json
    import tomllib

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out)
    meta = json.loads((out / "sweep.json").read_text())
    rows = [r for r in csv.DictReader(open(out / "summary.csv")) if r["status"] == "done"]
    if not rows:
        from pfdem.errors import PfdemError

        raise PfdemError(f"{out}: no case of the sweep is done yet (summary.csv): nothing to draw")
    key, groups = sweep_groups(out, meta, rows)
    xs = list(groups)
    labels, positions = (None, xs) if key != "case" else (xs, list(range(len(xs))))
    seeds = max(len(v) for v in groups.values())

    def draw(ax, col, scale=1.0, label=None):
        pos, mean, std = [], [], []
        for x, where in zip(xs, positions):
            vals = [float(r[col]) * scale for r in groups[x] if r.get(col, "") not in ("", "None")]
            if vals:
                pos.append(where)
                mean.append(np.mean(vals))
                std.append(np.std(vals, ddof=1) if len(vals) > 1 else 0.0)
        ax.errorbar(pos, mean, yerr=std, marker="o", capsize=3, label=label)
        ax.set_xlabel(key)
        if labels:
            ax.set_xticks(positions, labels, rotation=30)

    written = []
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), dpi=130)
    draw(axes[0], "fracture.intergranular_fraction")
    axes[0].set_ylabel("intergranular fraction")
    for col in ("fracture.crack_length_m.intragranular", "fracture.crack_length_m.grain_boundary"):
        draw(axes[1], col, label=col.split(".")[-1])
    axes[1].set_ylabel("crack length (m)")
    axes[1].legend(fontsize=8)
    title = f"{len(rows)} cases" + (f", mean and spread over {seeds} seeds" if seeds > 1 else "")
    fig.suptitle(title)
    written.append(save(fig, out / "fracture.png"))

    fig, axes = plt.subplots(1, len(CLAIMS), figsize=(4.2 * len(CLAIMS), 4), dpi=110)
    for ax, (col, ylabel, scale, log) in zip(axes, CLAIMS):
        draw(ax, col, scale)
        ax.set_ylabel(ylabel)
        if log:
            ax.set_yscale("log")
            ax.axhline(1.0, color="k", ls=":", lw=0.8)
        ax.grid(alpha=0.3)
    fig.suptitle(title)
    written.append(save(fig, out / "claims.png"))

    fig, ax = plt.subplots(figsize=(6, 4), dpi=130)
    for r in rows:
        scene = tomllib.loads((out / r["case"] / "scene.toml").read_text())
        centre = np.array(scene["geometry"]["center"])
        dist, ppv = [], []
        for g in scene.get("gauges", []):
            value = r.get(f"gauges.{g['name']}.ppv_m_s")
            if value not in (None, ""):
                dist.append(np.linalg.norm(np.array(g["position"]) - centre))
                ppv.append(float(value))
        ax.plot(np.array(dist) * 1e3, ppv, "o-", label=r["case"])
    ax.set(xlabel="distance from the centre (mm)", ylabel="PPV (m/s)", title="peak particle velocity")
    ax.legend(fontsize=7)
    written.append(save(fig, out / "ppv.png"))
    return written
