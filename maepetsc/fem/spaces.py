"""Function spaces and raw dof maps on triangles (2D) and tetrahedra (3D): P1 (default) or P2
displacement with ``d`` components (d = 2: u_x, u_z; d = 3: u_x, u_y, u_z), P2 potential; the
Dirichlet sets of model.md.

Raw dof numbering (before boundary conditions and the parallel renumbering): ``u`` on vertices
``d v + c`` (c the component; ``raw[:d nv]`` is always the vertex displacement), with
``u_degree = 2`` on edges ``d nv + d e + c``; ``psi`` after the u dofs: ``psi_offset + v`` on
vertices, ``psi_offset + nv + e`` on edges.

Cell dofs in the order of the kernels (``kernels.families``): the u dofs interleaved per node
(the cell's vertices, then with P2 its edges in ``Mesh.local_edges`` order: (0, 1), (1, 2),
(2, 0) of a triangle, gmsh's order of a tetrahedron's), then the psi dofs in the same node order:
2D 6 + 6 (P1 u) or 12 + 6 (P2 u), 3D 12 + 10 or 30 + 10 per cell.

Boundary conditions: ``u = 0`` at every node with ``x <= clamp_x_m`` (the holder; an edge node:
its edge's midpoint), on 'outer' and on every node of a magnet cell (region 2: fixed bodies);
3D ``u_y = 0`` on 'symmetry' (the plane y = 0 of a half model; natural for psi: its normal field
vanishes by symmetry); ``psi = 0`` on 'outer' (its vertices and edges). With extension air the
free u dofs of nodes that touch no beam cell are mesh-motion rows.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maepetsc.fem.mesh import BEAM, LOCAL_EDGES, MAGNET, OUTER, SYMMETRY, TET_FACES, TRI_EDGES, facet_keys
from maepetsc.model.options import Air


@dataclass
class Spaces:
    dim: int                  # displacement components: 2 (triangles) or 3 (tetrahedra)
    n_vertices: int
    edges: np.ndarray         # (n_edges, 2) vertex pairs, sorted within the pair
    cell_edges: np.ndarray    # (nc, 3 | 6) edge of each local edge (local_edges order)
    cell_dofs: np.ndarray     # (nc, n_u_cell + n_psi_cell) raw dofs
    fixed: np.ndarray         # (n_raw,) bool: Dirichlet dof (value 0)
    motion_row: np.ndarray    # (n_raw,) bool: row is a mesh-motion equation (extension air)
    beam_vertex: np.ndarray   # (nv,) bool: vertex of at least one beam cell
    u_degree: int = 1
    cell_faces: np.ndarray | None = None   # 3D: (nc, 4) face of each local face (TET_FACES: opposite vertex k)
    image: object = None      # Kelvin image disc's dofs (maepetsc.fem.kelvin.ImageDofs, 2D) or None

    @property
    def local_edges(self) -> np.ndarray:
        return LOCAL_EDGES[self.dim]

    @property
    def cell_facets(self) -> np.ndarray:
        """Each cell's facets (edges of a triangle, faces of a tetrahedron): the dual graph's links."""
        return self.cell_faces if self.dim == 3 else self.cell_edges

    @property
    def n_psi_cell(self) -> int:
        """psi dofs per cell (P2: 6 on a triangle, 10 on a tetrahedron)."""
        return (self.dim + 1) * (self.dim + 2) // 2

    @property
    def n_u_cell(self) -> int:
        """u dofs per cell (2D 6 for P1, 12 for P2; 3D 12, 30); the cell's psi dofs follow them."""
        return self.dim * (self.dim + 1 if self.u_degree == 1 else self.n_psi_cell)

    @property
    def n_edges(self) -> int:
        return len(self.edges)

    @property
    def n_u(self) -> int:
        """Number of raw u dofs (they come first in the raw numbering)."""
        return self.dim * (self.n_vertices + (self.n_edges if self.u_degree == 2 else 0))

    @property
    def psi_offset(self) -> int:
        """Raw dof of psi at vertex 0 (at vertex v: psi_offset + v; at edge e: psi_offset + nv + e)."""
        return self.n_u

    @property
    def n_psi(self) -> int:
        return self.n_vertices + self.n_edges

    @property
    def n_raw(self) -> int:
        return int(self.fixed.size)

    def u_dofs(self, v):
        """Raw u dofs (the ``dim`` components) of vertex v (array-like), shape (..., dim)."""
        v = np.asarray(v)
        return self.dim * v[..., None] + np.arange(self.dim)

    def u_edge_dofs(self, e):
        """Raw u dofs of the midside node of edge e (u_degree = 2 only), shape (..., dim)."""
        if self.u_degree != 2:
            raise ValueError("u_edge_dofs: the displacement is P1 (no edge dofs)")
        e = np.asarray(e)
        return self.dim * self.n_vertices + self.dim * e[..., None] + np.arange(self.dim)


def unique_edges(cells: np.ndarray, local_edges: np.ndarray = TRI_EDGES) -> tuple[np.ndarray, np.ndarray]:
    """Unique undirected edges of a simplex mesh and each cell's edge indices (in the order of
    ``local_edges``: the triangle's three by default, ``maepetsc.fem.mesh.TET_EDGES`` for tets)."""
    pairs = np.sort(cells[:, local_edges].reshape(-1, 2), axis=1)
    # one int64 key per pair (same order as np.unique(pairs, axis=0), 6x faster at 1e6 dofs)
    nv = int(cells.max()) + 1 if cells.size else 1
    keys, inverse = np.unique(pairs[:, 0] * nv + pairs[:, 1], return_inverse=True)
    edges = np.stack([keys // nv, keys % nv], axis=1)
    return edges, inverse.reshape(-1, len(local_edges))


def unique_faces(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique triangular faces of a tetrahedral mesh (sorted vertex triples) and each cell's
    four face indices (``TET_FACES`` order)."""
    nv = int(cells.max()) + 1
    if nv >= 2_000_000:
        raise ValueError(f"unique_faces: {nv} vertices (the face keys hold at most 2e6)")
    tri = np.sort(cells[:, TET_FACES].reshape(-1, 3), axis=1)
    keys, first, inverse = np.unique(facet_keys(tri, nv), return_index=True, return_inverse=True)
    return tri[first], inverse.reshape(-1, 4)


def _facet_nodes(facets: np.ndarray, edges: np.ndarray, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and edge indices (into ``edges``) of a set of boundary facets (edges or triangles)."""
    if len(facets) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    pairs = np.sort(facets[:, LOCAL_EDGES[facets.shape[1] - 1]].reshape(-1, 2), axis=1)
    ek = edges[:, 0] * nv + edges[:, 1]
    e = np.searchsorted(ek, np.unique(pairs[:, 0] * nv + pairs[:, 1]))
    return np.unique(facets), e


def build_spaces(mesh, clamp_x_m: float = 0.0, air: str = Air.EXTENSION, u_degree: int = 1) -> Spaces:
    """Dof maps and boundary conditions (module docstring) of a :class:`maepetsc.fem.mesh.Mesh`.

    A node is clamped if it has x <= clamp_x_m (an edge node: its edge's midpoint); the u dofs of
    the vertices and edges of 'outer' and of magnet cells and psi on 'outer' are fixed; in 3D
    u_y of the nodes of 'symmetry'.
    """
    if u_degree not in (1, 2):
        raise ValueError(f"u_degree = {u_degree!r}: allowed are 1, 2")
    if air not in tuple(Air):
        raise ValueError(f"air = {air!r}: allowed are 'extension', 'paper'")
    d = mesh.dim
    p2 = u_degree == 2
    cells = np.asarray(mesh.cells, dtype=np.int64)
    nv = mesh.n_vertices
    edges, cell_edges = unique_edges(cells, LOCAL_EDGES[d])
    cell_faces = unique_faces(cells)[1] if d == 3 else None
    ne = len(edges)
    nodes_u = np.concatenate([cells, nv + cell_edges], axis=1) if p2 else cells   # u node of each local node
    nu_cell = d * nodes_u.shape[1]
    po = d * (nv + (ne if p2 else 0))            # first psi dof
    cd = np.empty((len(cells), nu_cell + (d + 1) * (d + 2) // 2), dtype=np.int64)
    cd[:, :nu_cell] = (d * nodes_u[:, :, None] + np.arange(d)).reshape(len(cells), -1)
    cd[:, nu_cell:nu_cell + d + 1] = po + cells
    cd[:, nu_cell + d + 1:] = po + nv + cell_edges
    fixed = np.zeros(po + nv + ne, dtype=bool)

    def fix_u(v, e, comps=range(d)):
        for c in comps:
            fixed[d * v + c] = True
            if p2:
                fixed[d * (nv + e) + c] = True

    P = mesh.points
    tol = 1e-9 * max(1.0, float(np.ptp(P[:nv, 0])))
    mid_x = 0.5 * (P[edges[:, 0], 0] + P[edges[:, 1], 0])
    fix_u(np.flatnonzero(P[:nv, 0] <= clamp_x_m + tol), np.flatnonzero(mid_x <= clamp_x_m + tol))
    ov, oe = _facet_nodes(mesh.facets[OUTER], edges, nv)
    fix_u(ov, oe)
    fixed[po + ov] = True
    fixed[po + nv + oe] = True
    magnet_c = np.asarray(mesh.region) == MAGNET
    fix_u(np.unique(cells[magnet_c]), np.unique(cell_edges[magnet_c]))
    if d == 3:
        sv, se = _facet_nodes(mesh.facets[SYMMETRY], edges, nv)
        fix_u(sv, se, comps=(1,))

    beam_cells = np.asarray(mesh.region) == BEAM
    beam_vertex = np.zeros(nv, dtype=bool)
    beam_vertex[cells[beam_cells].ravel()] = True
    motion_row = np.zeros(fixed.size, dtype=bool)
    if air == Air.EXTENSION:
        air_nodes = [np.flatnonzero(~beam_vertex)]
        if p2:
            beam_edge = np.zeros(ne, dtype=bool)
            beam_edge[cell_edges[beam_cells].ravel()] = True
            air_nodes.append(nv + np.flatnonzero(~beam_edge))
        n = np.concatenate(air_nodes)
        motion_row[(d * n[:, None] + np.arange(d)).ravel()] = True
        motion_row &= ~fixed
    return Spaces(dim=d, n_vertices=nv, edges=edges, cell_edges=cell_edges, cell_dofs=cd, fixed=fixed,
                  motion_row=motion_row, beam_vertex=beam_vertex, u_degree=u_degree, cell_faces=cell_faces)


def point_fields(mesh, spaces: Spaces, raw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """u ``(n, dim)`` and psi ``(n,)`` at the mesh's points (``mesh.points``: the vertices, and the
    edge nodes of a second-order mesh) from a raw dof vector, for
    :func:`maepetsc.fem.meshio_io.write_vtu`. On edge nodes P1 u is the mean of the edge's
    vertices; P2 values are the edge dofs."""
    nv, d = spaces.n_vertices, spaces.dim
    u = raw[:d * nv].reshape(nv, d)
    psi = raw[spaces.psi_offset:spaces.psi_offset + nv]
    if mesh.edge_nodes is None:
        return u.copy(), psi.copy()
    point_of_edge = np.empty(spaces.n_edges, dtype=np.int64)
    point_of_edge[spaces.cell_edges.ravel()] = mesh.edge_nodes.ravel()
    n = len(mesh.points)
    U, Psi = np.zeros((n, d)), np.zeros(n)
    U[:nv], Psi[:nv] = u, psi
    E = spaces.edges
    U[point_of_edge] = (raw[spaces.u_edge_dofs(np.arange(len(E)))] if spaces.u_degree == 2
                        else 0.5 * (u[E[:, 0]] + u[E[:, 1]]))
    Psi[point_of_edge] = raw[spaces.psi_offset + nv:spaces.psi_offset + nv + len(E)]
    return U, Psi


# Weight of a first-layer air midside node's equation in its beam vertex's (see traction_fold)
FOLD_WEIGHT = 0.5


def traction_fold(mesh, spaces, cells) -> np.ndarray | None:
    """Per cell of ``cells`` and local edge k (``spaces.local_edges``: (0, 1), (1, 2), (2, 0) of
    a triangle, the six of a tetrahedron): the local vertex whose displacement equation also takes
    ``FOLD_WEIGHT`` times the energy equation of the edge's midside node, or -1. None unless P2
    displacement with extension air.

    The folded edges are the first air layer: air edges with exactly one beam vertex whose
    midside node is a mesh-motion dof. The beam equations are dU/du (model.md); with P2 the
    magnetic energy of the air cells also pulls on those midside nodes, h/2 from the beam,
    and being motion rows their share of the Maxwell traction was lost: near the singular
    field at the free-end corners of the permeable body that is 0.2-0.5 % of the soft-magnetic
    torque, decreasing only as h^0.6-0.9 (P1's nearest air nodes are vertices a cell away:
    0.06 %). Folding gives the beam vertex the share of a midside node that moves with the
    mean of its edge's vertices (the P1 hat function across the first layer): the same
    discrete traction as P1 on a rigid motion, measured to every digit.
    """
    if spaces.u_degree != 2 or not spaces.motion_row.any():
        return None
    nv = spaces.n_vertices
    E = spaces.edges
    beam = np.asarray(mesh.region) == BEAM
    bv = spaces.beam_vertex
    beam_edge = np.zeros(spaces.n_edges, dtype=bool)
    beam_edge[spaces.cell_edges[beam].ravel()] = True
    first = (~beam_edge) & (bv[E[:, 0]] ^ bv[E[:, 1]]) & spaces.motion_row[spaces.dim * nv + spaces.dim * np.arange(len(E))]
    cells = np.asarray(cells)
    cv = np.asarray(mesh.cells, dtype=np.int64)[cells]
    ce = spaces.cell_edges[cells]
    out = np.full((len(cells), len(spaces.local_edges)), -1, dtype=np.int64)
    for k, (i, j) in enumerate(spaces.local_edges):
        sel = first[ce[:, k]]
        out[sel, k] = np.where(bv[cv[sel, i]], i, j)
    return out
