"""PNG figures made by pfdem's own code (matplotlib, no screen needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

#: Grain tints per mineral (feldspar pinkish, quartz grey, further minerals from a cycle).
MINERAL_COLOURS = ["#e8b4a0", "#b8c4cc", "#c9d9a6", "#e0d08c", "#a6b8d9"]


def plot_mesh(mesh, path: Path, title: str = "") -> Path:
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
    ax.add_collection(PolyCollection(mesh.points[mesh.cells], facecolors=colours, edgecolors="#555555", linewidths=0.15))
    gb = mesh.edges[mesh.edge_kind == GRAIN_BOUNDARY]
    ax.add_collection(LineCollection(mesh.points[gb], colors="k", linewidths=0.9))
    ax.autoscale()
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    handles = [plt.Rectangle((0, 0), 1, 1, color=MINERAL_COLOURS[i % len(MINERAL_COLOURS)]) for i in range(len(mesh.materials))]
    ax.legend(handles, mesh.materials, loc="upper right")
    ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_tessellation(tess, names: list[str], path: Path, title: str = "") -> Path:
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
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
