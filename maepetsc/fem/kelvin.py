"""The exact 2D far field: the Kelvin image disc glued on the outer circle (docs/far-field.md).

The physical mesh ends on a circle of radius R (group 'outer', u = 0 there); the exterior is
represented by its image under the inversion x -> c + R² (x - c) / |x - c|², a second disc
of radius R meshed with the same circle vertices. The image cells carry P2 psi only: on the
circle their vertices and edges are the physical mesh's (one dof each, psi continuous), the
image disc's centre is the point at infinity (psi = 0 there, which fixes the gauge).

Example:
    >>> m = kelvin_mesh(generate2d.disc_mesh(R=0.01, outer_radius=0.02))
    >>> m.image_cells.max() < m.n_vertices + len(m.image_points)
    True
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from maepetsc.fem import mesh as meshmod
from maepetsc.fem.gmshmodel import gmsh_model
from maepetsc.fem.mesh import OUTER
from maepetsc.fem.spaces import unique_edges


@dataclass(eq=False)
class KelvinMesh(meshmod.Mesh):
    """A :class:`~maepetsc.fem.mesh.Mesh` ending on a circle plus its image disc.

    Attributes (beside the Mesh's; vertex indices ``>= n_vertices`` are image vertices):
        image_points: ``(ni, 2)`` interior vertices of the image disc (m).
        image_cells: ``(nic, 3)`` counter-clockwise image cells, indices into
            ``concat(points, image_points)``; their circle vertices are physical vertices.
        image_centre: index of the image disc's centre vertex (the point at infinity).
        centre: ``(2,)`` centre of the circle (m); radius: its radius (m).
    """

    image_points: np.ndarray = None
    image_cells: np.ndarray = None
    image_centre: int = -1
    centre: np.ndarray = None
    radius: float = 0.0

    @property
    def all_points(self) -> np.ndarray:
        return np.concatenate([self.points, self.image_points])


def circle_loop(m: meshmod.Mesh) -> np.ndarray:
    """Vertices of the outer boundary in counter-clockwise order (one closed loop)."""
    nxt = {}
    for a, b in m.facets[OUTER]:
        nxt.setdefault(int(a), []).append(int(b))
        nxt.setdefault(int(b), []).append(int(a))
    if any(len(v) != 2 for v in nxt.values()):
        raise ValueError("mesh: the outer boundary is not one closed curve")
    start = min(nxt)
    loop = [start, nxt[start][0]]
    while loop[-1] != start:
        a, b = nxt[loop[-1]]
        loop.append(a if a != loop[-2] else b)
    loop = np.array(loop[:-1], dtype=np.int64)
    if len(loop) != len(nxt):
        raise ValueError("mesh: the outer boundary is more than one closed curve")
    p = m.points[loop]
    if np.sum(p[:, 0] * np.roll(p[:, 1], -1) - np.roll(p[:, 0], -1) * p[:, 1]) < 0:
        loop = loop[::-1]
    return loop


def kelvin_mesh(m: meshmod.Mesh, h_image: float | None = None, rtol: float = 1e-9) -> KelvinMesh:
    """Add the image disc to a mesh whose outer boundary is a circle (vertices on it to ``rtol``).

    The image disc is meshed by gmsh (Frontal-Delaunay, size ``h_image``, default the circle's
    mean spacing) with exactly the circle's vertices on its boundary and a vertex at its centre.

    Raises:
        ValueError: the outer boundary is not a circle.
    """
    loop = circle_loop(m)
    p = m.points[loop]
    lo, hi = m.points.min(0), m.points.max(0)
    c = 0.5 * (lo + hi)
    r = np.hypot(*(p - c).T)
    R = float(r.mean())
    if np.abs(r - R).max() > 1e-6 * R or len(loop) < 8:
        raise ValueError("mesh: the outer boundary is not a circle (the Kelvin far field needs one)")
    seg = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    h = float(seg.mean()) if h_image is None else h_image
    with gmsh_model("image") as gmsh:
        geo = gmsh.model.geo
        pts = [geo.addPoint(x, z, 0) for x, z in p]
        lines = [geo.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
        surf = geo.addPlaneSurface([geo.addCurveLoop(lines)])
        ctr = geo.addPoint(c[0], c[1], 0)
        geo.synchronize()
        for ln in lines:
            gmsh.model.mesh.setTransfiniteCurve(ln, 2)      # no nodes between the circle's vertices
        gmsh.model.mesh.embed(0, [ctr], 2, surf)
        fld = gmsh.model.mesh.field
        f = fld.add("MathEval")
        fld.setString(f, "F", repr(h))
        fld.setAsBackgroundMesh(f)
        gmsh.model.mesh.generate(2)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        coords = np.asarray(coords, np.float64).reshape(-1, 3)[:, :2]
        types, _, nodes = gmsh.model.mesh.getElements(2, surf)
        cells = np.asarray(nodes[list(types).index(2)], np.int64).reshape(-1, 3)
        ctr_tag = gmsh.model.mesh.getNodes(0, ctr)[0][0]
    tags = np.asarray(tags, np.int64)
    # gmsh's nodes on the geometry points are the circle vertices (coordinates as given)
    on_circle = {}
    for k, v in enumerate(loop):
        d = np.hypot(*(coords - p[k]).T)
        i = int(np.argmin(d))
        if d[i] > rtol * R:
            raise RuntimeError("gmsh moved a circle vertex of the image disc")
        on_circle[i] = int(v)
    interior = [i for i in range(len(tags)) if i not in on_circle]
    combined = np.empty(len(tags), dtype=np.int64)
    for i, v in on_circle.items():
        combined[i] = v
    combined[interior] = m.n_vertices + np.arange(len(interior))
    used = np.unique(cells)
    if len(used) != len(tags):
        raise RuntimeError("the image disc has unused nodes")
    sorter = np.argsort(tags)
    icells = combined[sorter[np.searchsorted(tags, cells, sorter=sorter)]]
    ipts = coords[interior]
    allp = np.concatenate([m.points, ipts])
    icells = meshmod.orient(allp, icells)
    base = {f.name: getattr(m, f.name) for f in fields(meshmod.Mesh)}
    return KelvinMesh(**base, image_points=ipts, image_cells=icells,
                      image_centre=int(combined[np.flatnonzero(tags == ctr_tag)[0]]), centre=c, radius=R)


@dataclass
class ImageDofs:
    """Dofs of the image cells: ``cell_dofs`` ``(nic, 6)`` raw psi dofs (P2 order of
    ``kernels.basis``), ``on_circle`` ``(nic, 3)`` int8 flags of the local edges (0,1), (1,2),
    (2,0) on the circle, ``xe`` ``(nic, 3, 2)`` vertex coordinates (m)."""
    cell_dofs: np.ndarray
    on_circle: np.ndarray
    xe: np.ndarray


def add_image_dofs(m: KelvinMesh, spaces):
    """Glue the image disc to ``spaces`` (of the physical mesh, :func:`~maepetsc.fem.spaces.build_spaces`):
    psi on the circle becomes free, the image disc's other vertices and edges get new raw dofs
    after the existing ones (whose numbering is unchanged), psi = 0 at the image centre, u stays
    0 on the circle. Sets ``spaces.image`` (:class:`ImageDofs`) and returns ``spaces``."""
    nv = spaces.n_vertices
    po = spaces.psi_offset
    E = spaces.edges
    outer_v = np.unique(m.facets[OUTER])
    oe = np.sort(m.facets[OUTER], axis=1)
    ekey = E[:, 0] * nv + E[:, 1]
    order = np.argsort(ekey)
    pos = np.searchsorted(ekey[order], oe[:, 0] * nv + oe[:, 1])
    outer_e = order[pos]
    if not np.array_equal(ekey[outer_e], oe[:, 0] * nv + oe[:, 1]):
        raise ValueError("mesh: an outer edge is not a cell edge")
    fixed = spaces.fixed.copy()
    fixed[po + outer_v] = False
    fixed[po + nv + outer_e] = False

    n0 = fixed.size
    ni = len(m.image_points)
    ic = m.image_cells
    iedges, icell_edges = unique_edges(ic)
    nva = nv + ni
    # image edges on the circle are physical edges (both vertices < nv and an outer edge)
    ikey = iedges[:, 0] * nva + iedges[:, 1]
    okey = oe[:, 0] * nva + oe[:, 1]
    is_circ = np.isin(ikey, okey)
    if is_circ.sum() != len(oe):
        raise ValueError("mesh: the image disc's boundary is not the physical circle")
    edge_dof = np.empty(len(iedges), dtype=np.int64)
    cpos = np.searchsorted(okey[np.argsort(okey)], ikey[is_circ])
    edge_dof[is_circ] = po + nv + outer_e[np.argsort(okey)][cpos]
    n_new_e = int((~is_circ).sum())
    edge_dof[~is_circ] = n0 + ni + np.arange(n_new_e)
    vdof = np.where(ic < nv, po + ic, n0 + ic - nv)
    cd = np.concatenate([vdof, edge_dof[icell_edges]], axis=1)
    fixed = np.concatenate([fixed, np.zeros(ni + n_new_e, dtype=bool)])
    fixed[n0 + m.image_centre - nv] = True
    spaces.fixed = fixed
    spaces.motion_row = np.concatenate([spaces.motion_row, np.zeros(ni + n_new_e, dtype=bool)])
    spaces.image = ImageDofs(cell_dofs=cd, on_circle=is_circ[icell_edges].astype(np.int8), xe=m.all_points[ic])
    return spaces


__all__ = ["ImageDofs", "KelvinMesh", "add_image_dofs", "circle_loop", "kelvin_mesh"]
