"""Regenerate the figures in docs/figures with pfdem's own plotting code:

    ./run python docs/make_figures.py
"""

from pathlib import Path

from pfdem.mesh import build_mesh
from pfdem.microstructure import make_microstructure
from pfdem.plot import plot_mesh, plot_tessellation
from pfdem.scene import load_scene

here = Path(__file__).parent / "figures"
here.mkdir(exist_ok=True)
scene = load_scene("paper-baseline")
tess = make_microstructure(scene)
plot_tessellation(tess, [m.name for m in scene.minerals], here / "paper-baseline-grains.png",
                  f"paper-baseline: {len(tess.grains)} grains in the 50 x 50 mm box (seed {scene.seed})")
mesh = build_mesh(scene)
plot_mesh(mesh, here / "paper-baseline-mesh.png", f"paper-baseline ring: {len(mesh.cells)} triangles")
