"""Grains from files: a Neper 2D tessellation (.tess) or a gmsh mesh (.msh) with one
physical surface per grain whose name is the mineral."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pfdem.errors import SceneError
from pfdem.microstructure.tessellation import Tessellation, polygon_area

if TYPE_CHECKING:
    from pfdem.scene.schema import Scene


def read_microstructure(path: Path, scene: Scene) -> Tessellation:
    if path.suffix == ".tess":
        return read_tess(path, scene)
    return read_msh(path, scene)


def _sections(text: str) -> dict[str, list[str]]:
    out: dict[str, list[str]] = {}
    current = None
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("**") and not s.startswith("***"):
            current = s[2:].split()[0]
            out[current] = []
        elif s.startswith("***"):
            current = None
        elif current is not None and s:
            out[current].append(s)
    return out


def read_tess(path: Path, scene: Scene) -> Tessellation:
    """Neper ``.tess`` (2D): vertices from ``**vertex``, grain polygons from ``**face``.

    Minerals come from the cells' ``*group`` (group k = k-th [[minerals]] entry) when
    the file has them, else they are assigned to match the scene's area fractions.
    """
    from pfdem.microstructure import assign_minerals

    sec = _sections(path.read_text())
    key = "microstructure.file"
    if "vertex" not in sec or "face" not in sec:
        raise SceneError(f"{key} = \"{path}\": not a Neper 2D .tess file (needs **vertex and **face sections)")
    try:
        nv = int(sec["vertex"][0].split()[0])
        vid, xy = {}, []
        for row in sec["vertex"][1 : 1 + nv]:
            f = row.split()
            vid[int(f[0])] = len(xy)
            xy.append((float(f[1]), float(f[2])))
        nf = int(sec["face"][0].split()[0])
        rows = sec["face"][1:]
        grains = []
        for k in range(nf):
            f = rows[4 * k].split()
            n = int(f[1])
            grains.append(np.array([vid[int(v)] for v in f[2 : 2 + n]]))
    except (ValueError, IndexError, KeyError) as exc:
        raise SceneError(f"{key} = \"{path}\": malformed .tess file ({exc})") from None
    vertices = np.array(xy)
    grains = [g if polygon_area(vertices[g]) > 0 else g[::-1] for g in grains]
    groups = None
    cell = sec.get("cell", [])
    if "*group" in cell:
        i = cell.index("*group")
        groups = np.array(" ".join(cell[i + 1 :]).split()[: len(grains)], int) - 1
        if groups.min() < 0 or groups.max() >= len(scene.minerals):
            raise SceneError(f"{key} = \"{path}\": *group values must be 1..{len(scene.minerals)} "
                             "(one per [[minerals]] entry)")
    areas = np.array([polygon_area(vertices[g]) for g in grains])
    if groups is None:
        fractions = [m.area_fraction for m in scene.minerals]
        groups = assign_minerals(areas, fractions, scene.seed, scene.microstructure.fractions_by == "count")
    mineral = groups
    return Tessellation(vertices, grains, mineral, vertices.min(0), vertices.max(0))


def read_msh(path: Path, scene: Scene) -> Tessellation:
    """gmsh ``.msh``: the triangles of each physical surface, united, make one grain."""
    import gmsh
    from shapely.geometry import Polygon
    from shapely.ops import unary_union

    names = [m.name for m in scene.minerals]
    key = "microstructure.file"
    gmsh.initialize([], False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        try:
            gmsh.open(str(path))
        except Exception as exc:  # gmsh raises a bare Exception on unreadable files
            raise SceneError(f"{key} = \"{path}\": gmsh cannot read it ({exc})") from None
        tags, coords, _ = gmsh.model.mesh.getNodes()
        xyz = np.zeros((int(tags.max()) + 1, 3))
        xyz[tags.astype(int)] = coords.reshape(-1, 3)
        shapes, mineral = [], []
        for dim, tag in gmsh.model.getPhysicalGroups(2):
            name = gmsh.model.getPhysicalName(dim, tag)
            if name not in names:
                raise SceneError(f"{key} = \"{path}\": physical surface '{name}' is not a mineral "
                                 f"(allowed: {', '.join(names)})")
            tris = []
            for entity in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
                types, _, nodes = gmsh.model.mesh.getElements(2, entity)
                for t, n in zip(types, nodes):
                    if t == 2:
                        tris.append(n.astype(int).reshape(-1, 3))
            if not tris:
                continue
            tri = np.concatenate(tris)
            union = unary_union([Polygon(xyz[t, :2]) for t in tri])
            shapes.append(union)
            mineral.append(names.index(name))
    finally:
        gmsh.finalize()
    if not shapes:
        raise SceneError(f"{key} = \"{path}\": no physical surfaces (one per grain, named by mineral)")
    vertices, grains, keep = [], [], []
    for k, shape in enumerate(shapes):
        if shape.geom_type != "Polygon":
            raise SceneError(f"{key} = \"{path}\": grain {k} is not one connected polygon")
        ring = np.asarray(shape.exterior.coords)[:-1]
        if polygon_area(ring) < 0:
            ring = ring[::-1]
        grains.append(np.arange(len(ring)) + sum(len(v) for v in vertices))
        vertices.append(ring)
        keep.append(mineral[k])
    v = np.concatenate(vertices)
    return Tessellation(v, grains, np.array(keep), v.min(0), v.max(0))
