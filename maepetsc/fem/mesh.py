"""The mesh record: one class for the triangle meshes of the (x, z) plane and the tetrahedral
meshes of (x, y, z) space, and the geometry of their simplices.

One job: hold a conforming, positively oriented simplex mesh in SI units (metres) as the rest of
maepetsc reads it. Built by :mod:`maepetsc.fem.generate2d` / :mod:`maepetsc.fem.generate3d`
(gmsh), read and written by :mod:`maepetsc.fem.meshio_io`, checked by :mod:`maepetsc.fem.validate`.

- ``dim`` is the number of coordinate columns: 2 (``(x, z)``, triangles) or 3 (``(x, y, z)``,
  tetrahedra); ``cells`` have ``dim + 1`` vertices, the facets ``dim`` (edges in 2D, triangles in 3D).
- Each cell is flagged beam (0), air (1) or magnet (2, a fixed magnetic body:
  :mod:`maepetsc.model.magnets`; generated 2D and 3D meshes, 2D mesh files).
- Named facet groups (``facets``): ``'outer'`` the outer boundary of the air (u = 0, psi = 0);
  in 3D also ``'clamp'`` (the beam's face x = 0, an interior face: the holder x <= 0 is air) and
  ``'symmetry'`` (the plane y = 0 of a half model; empty for a whole model and in 2D).
- A file may split the beam into more groups ``'beam_2'``, ``'beam_3'``, ... (parts of other
  materials, 2D): all are beam cells, ``beam_group`` says which group each cell is in. Magnets
  are groups of their own (``magnet``: the magnet of each cell, -1 outside magnets).
- ``order`` 2 (3D): the ``points`` are the vertices, then the edge nodes of ``edge_nodes``.

Example:
    >>> from maepetsc.fem.generate2d import cantilever_mesh
    >>> m = cantilever_mesh(h_beam=1e-3)
    >>> m.dim, m.points[m.cells[m.region == BEAM]].shape[1:]
    (2, (3, 2))
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

BEAM = 0
AIR = 1
MAGNET = 2
REGION_NAMES = {"beam": BEAM, "air": AIR}
OUTER = "outer"
CLAMP = "clamp"
SYMMETRY = "symmetry"
FACET_GROUPS = (CLAMP, SYMMETRY, OUTER)
SYMMETRY_CHOICES = ("y0", "none")
# local edges of a simplex, by its dimension: a segment's, a triangle's (0,1), (1,2), (2,0), and a
# tetrahedron's in the order of the edge nodes of a second-order cell: gmsh's "Tetrahedron 10"
# order, as the kernels' (kernels.basis_tet.TET10_EDGES)
TRI_EDGES = np.array([[0, 1], [1, 2], [2, 0]])
TET_EDGES = np.array([[0, 1], [1, 2], [2, 0], [3, 0], [3, 2], [3, 1]])
LOCAL_EDGES = {1: np.array([[0, 1]]), 2: TRI_EDGES, 3: TET_EDGES}
# local faces of a tetrahedron (the face opposite vertex k is row k)
TET_FACES = np.array([[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]])
# a cell's facets (the facets of a triangle are its edges)
LOCAL_FACETS = {2: TRI_EDGES, 3: TET_FACES}
# the node permutation that swaps a cell's vertices 1 and 2 (for tetrahedra with edge nodes too:
# edges (0,1)<->(2,0) and (3,2)<->(3,1))
_SWAP_1_2 = [0, 2, 1, 3, 6, 5, 4, 7, 9, 8]


@dataclass(eq=False)
class Mesh:
    """A simplex mesh: triangles of the (x, z) plane (dim 2) or tetrahedra of (x, y, z) (dim 3).

    Attributes:
        points: ``(n, dim)`` float64 node coordinates in metres; the ``n_vertices`` vertices come
            first, then (``order == 2``) the edge nodes.
        cells: ``(nc, dim + 1)`` int64 vertex indices, positive area (counter-clockwise) or volume.
        region: ``(nc,)`` int8, ``BEAM`` (0), ``AIR`` (1) or ``MAGNET`` (2).
        facets: group name (``FACET_GROUPS``) -> ``(nf, dim)`` int64 vertex indices of its
            boundary facets (edges in 2D, triangles in 3D); absent groups are empty.
        beam_group: ``(nc,)`` int8, index in ``group_names`` of a beam cell's group (0: ``'beam'``;
            other cells 0 too).
        group_names: names of the beam groups, ``('beam',)`` unless a file has more.
        source: where a mesh read from a file came from (file, sha256, unit), else None.
        magnet: ``(nc,)`` int16, index in ``magnet_names`` of a magnet cell's magnet, -1 elsewhere.
        magnet_names: the magnets' groups, ``()`` without magnets.
        edge_nodes: ``(nc, 6)`` int64 index in ``points`` of the node on each local edge of a
            tetrahedron (``TET_EDGES`` order; on the curved geometry), or None (first order).
        symmetry: ``'y0'`` (3D half model, ``y >= 0``) or ``'none'``.
        geometry: the build's parameters (m), for reports.
    """

    points: np.ndarray
    cells: np.ndarray
    region: np.ndarray
    facets: dict
    beam_group: np.ndarray | None = None
    group_names: tuple = ("beam",)
    source: dict | None = None
    magnet: np.ndarray | None = None
    magnet_names: tuple = ()
    edge_nodes: np.ndarray | None = None
    symmetry: str = "none"
    geometry: dict = field(default_factory=dict)

    def __post_init__(self):
        self.points = np.ascontiguousarray(self.points, dtype=np.float64)
        if self.points.ndim != 2 or self.points.shape[1] not in (2, 3):
            raise ValueError(f"mesh: points must be an (n, 2) or (n, 3) array, got shape {self.points.shape}")
        d = self.dim
        self.cells = np.ascontiguousarray(self.cells, dtype=np.int64).reshape(-1, d + 1)
        self.region = np.ascontiguousarray(self.region, dtype=np.int8).reshape(-1)
        self.facets = {g: np.ascontiguousarray(self.facets.get(g, np.zeros((0, d))), dtype=np.int64).reshape(-1, d)
                       for g in FACET_GROUPS}
        if self.beam_group is None:
            self.beam_group = np.zeros(len(self.cells), dtype=np.int8)
        self.beam_group = np.ascontiguousarray(self.beam_group, dtype=np.int8).reshape(-1)
        self.group_names = tuple(self.group_names)
        if self.magnet is None:
            self.magnet = np.full(len(self.cells), -1, dtype=np.int16)
        self.magnet = np.ascontiguousarray(self.magnet, dtype=np.int16).reshape(-1)
        self.magnet_names = tuple(self.magnet_names)
        if self.edge_nodes is not None:
            self.edge_nodes = np.ascontiguousarray(self.edge_nodes, dtype=np.int64).reshape(-1, len(self.local_edges))

    @property
    def dim(self) -> int:
        """2 (triangles in (x, z)) or 3 (tetrahedra in (x, y, z))."""
        return int(self.points.shape[1])

    @property
    def order(self) -> int:
        return 1 if self.edge_nodes is None else 2

    @property
    def local_edges(self) -> np.ndarray:
        """The local edges of a cell (``TRI_EDGES`` or ``TET_EDGES``)."""
        return LOCAL_EDGES[self.dim]

    @property
    def n_vertices(self) -> int:
        """Number of vertices: the points before the edge nodes."""
        if self.edge_nodes is None or self.edge_nodes.size == 0:
            return int(self.points.shape[0])
        return int(self.edge_nodes.min())

    @property
    def n_cells(self) -> int:
        return int(self.cells.shape[0])

    @property
    def vertices(self) -> np.ndarray:
        """``(nv, dim)`` vertex coordinates (the first ``n_vertices`` points)."""
        return self.points[:self.n_vertices]

    def cell_measures(self) -> np.ndarray:
        """Signed cell areas (2D) or volumes (3D) of the straight cells, positive when oriented."""
        return signed_measures(self.points, self.cells)

    def edge_lengths(self, cells: np.ndarray | None = None) -> np.ndarray:
        """``(nc, n_edges)`` lengths of the local edges (``local_edges`` order) of ``cells`` (default: all)."""
        p = self.points[self.cells if cells is None else self.cells[cells]]
        E = self.local_edges
        return np.linalg.norm(p[:, E[:, 1]] - p[:, E[:, 0]], axis=2)

    @property
    def h_min(self) -> float:
        """Shortest edge length in metres."""
        return float(self.edge_lengths().min())

    @property
    def h_max(self) -> float:
        """Longest edge length in metres."""
        return float(self.edge_lengths().max())

    def quality(self) -> np.ndarray:
        """Per cell the normalised radius ratio ``d r_in / r_circ`` (1 for the regular simplex,
        0 for a flat one)."""
        return radius_ratio(self.points, self.cells)

    def summary(self) -> str:
        nb = int(np.count_nonzero(self.region == BEAM))
        nm = int(np.count_nonzero(self.region == MAGNET))
        if self.dim == 2:
            return (f"{self.n_vertices} vertices, {self.n_cells} cells ({nb} beam, "
                    f"{self.n_cells - nb - nm} air{f', {nm} magnet' if nm else ''}), "
                    f"{len(self.facets[OUTER])} outer edges, h in [{self.h_min:.3g}, {self.h_max:.3g}] m")
        h = self.edge_lengths()
        q = self.quality()
        return (f"{self.n_vertices} vertices, {len(self.points)} nodes, {self.n_cells} tets ({nb} beam, "
                f"{self.n_cells - nb - nm} air{f', {nm} magnet' if nm else ''}), facets " + ", ".join(f"{g} {len(f)}" for g, f in self.facets.items())
                + f", h in [{h.min():.3g}, {h.max():.3g}] m, radius ratio min {q.min():.3f} mean {q.mean():.3f}")


def signed_areas(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Signed areas of the triangles ``cells`` (positive = counter-clockwise)."""
    p = points[cells]
    e1 = p[:, 1] - p[:, 0]
    e2 = p[:, 2] - p[:, 0]
    return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def tet_volumes(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Signed volumes of the tetrahedra ``cells`` (positive: (v1-v0, v2-v0, v3-v0) right-handed)."""
    p = points[cells[:, :4]]
    return np.einsum("ij,ij->i", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), p[:, 3] - p[:, 0]) / 6.0


def signed_measures(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """Signed areas (points ``(n, 2)``) or volumes (``(n, 3)``) of the cells (their first ``dim + 1`` columns)."""
    if points.shape[1] == 2:
        return signed_areas(points, cells[:, :3])
    return tet_volumes(points, cells)


def orient(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """A copy of ``cells`` with the negatively oriented ones' vertices 1 and 2 swapped (a
    tetrahedron's edge-node columns, ``TET_EDGES`` order, with them)."""
    cells = np.array(cells, dtype=np.int64, copy=True)
    flip = signed_measures(points, cells) < 0
    if flip.any():
        cells[flip] = cells[flip][:, _SWAP_1_2[:cells.shape[1]]]
    return cells


def radius_ratio(points: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """``d r_in / r_circ`` of each triangle (d = 2) or tetrahedron (d = 3); 1: regular."""
    if points.shape[1] == 2:
        p = points[cells[:, :3]]
        ln = np.linalg.norm(p[:, [1, 2, 0]] - p, axis=2)
        area = np.abs(signed_areas(points, cells[:, :3]))
        return 2.0 * (2.0 * area / ln.sum(axis=1)) / (np.prod(ln, axis=1) / (4.0 * np.maximum(area, 1e-300)))
    p = points[cells[:, :4]]
    vol = np.abs(tet_volumes(points, cells))
    area = np.zeros(len(cells))
    for f in TET_FACES:
        area += 0.5 * np.linalg.norm(np.cross(p[:, f[1]] - p[:, f[0]], p[:, f[2]] - p[:, f[0]]), axis=1)
    r_in = 3.0 * vol / area
    # circumradius: |a|² (b x c) + |b|² (c x a) + |c|² (a x b) over 12 V (a, b, c edges from v0)
    a, b, c = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]
    num = (np.sum(a * a, 1)[:, None] * np.cross(b, c) + np.sum(b * b, 1)[:, None] * np.cross(c, a)
           + np.sum(c * c, 1)[:, None] * np.cross(a, b))
    r_circ = np.linalg.norm(num, axis=1) / (12.0 * np.maximum(vol, 1e-300))
    return 3.0 * r_in / r_circ


def facet_keys(facets: np.ndarray, nv: int) -> np.ndarray:
    """One int64 key per unordered vertex pair or triple (triples need nv**3 < 2**63: nv < 2e6)."""
    t = np.sort(np.asarray(facets, dtype=np.int64), axis=1)
    k = t[:, 0]
    for j in range(1, t.shape[1]):
        k = k * nv + t[:, j]
    return k


def boundary_facets(cells: np.ndarray) -> np.ndarray:
    """``(nb, d)`` vertices of the facets (edges of triangles, faces of tetrahedra) that belong
    to exactly one of ``cells``."""
    nv = int(cells.max()) + 1
    loc = LOCAL_FACETS[cells.shape[1] - 1]
    f = cells[:, loc].reshape(-1, loc.shape[1])
    keys, idx, counts = np.unique(facet_keys(f, nv), return_index=True, return_counts=True)
    return f[idx[counts == 1]]


def boundary_vertices(mesh: Mesh) -> np.ndarray:
    """Sorted indices of the vertices on the outer boundary (of the 'outer' facets)."""
    return np.unique(mesh.facets[OUTER])


def clamped_vertices(mesh: Mesh, tol: float = 1e-9) -> np.ndarray:
    """Sorted indices of all vertices (beam and air) with ``x <= tol`` (metres).

    These are the nodes held by the rigid support (model.md: ``u = 0`` at ``x <= 0``);
    ``tol`` absorbs round-off of vertices meant to lie on ``x = 0``.
    """
    return np.flatnonzero(mesh.vertices[:, 0] <= tol)


def compact(tags, coords, cells, region, facets: dict, unused: str, **kw) -> Mesh:
    """The Mesh of nodes ``tags`` at ``coords`` and the ``cells``/``facets`` on those tags:
    renumbered 0..n-1 in ascending tag order, the nodes no cell uses dropped, the cells oriented
    (:func:`orient`); ``kw`` are further Mesh fields. ValueError if a cell or a facet is on an
    undefined node, or ``"mesh: " + unused`` if a facet is on a node no cell uses."""
    tags, coords = np.asarray(tags, np.int64), np.asarray(coords, np.float64)
    order = np.argsort(tags, kind="stable")
    tags, coords = tags[order], coords[order]
    used = np.unique(cells)
    pos = np.searchsorted(tags, used)
    if np.any(pos >= len(tags)) or np.any(tags[np.minimum(pos, len(tags) - 1)] != used):
        raise ValueError("mesh: cells refer to node tags that are not defined")
    pts = coords[pos]
    c = np.searchsorted(used, cells)
    out = {}
    for g, f in facets.items():
        f = np.asarray(f, np.int64)
        e = np.searchsorted(used, f)
        if f.size and (np.any(e >= len(used)) or np.any(used[np.minimum(e, len(used) - 1)] != f)):
            raise ValueError(f"mesh: {unused}")
        out[g] = e
    return Mesh(pts, orient(pts, c), region, out, **kw)
