"""3D function spaces and raw dof maps on tetrahedra: P1 or P2 displacement (3 components),
P2 potential; the Dirichlet sets of the 3D cantilever.

Raw dof numbering (before boundary conditions and the parallel renumbering), as in 2D with three
components: ``u`` on vertices ``3 v + c`` (c = 0, 1, 2 for u_x, u_y, u_z; ``raw[:3 nv]`` is always
the vertex displacement), with ``u_degree = 2`` on edges ``3 nv + 3 e + c``; ``psi`` after the u
dofs: ``psi_offset + v`` on vertices, ``psi_offset + nv + e`` on edges.

Cell dofs in the order of the kernels (``kernels.loops_tet``): the u dofs interleaved per node
(vertices 0-3, then with P2 the edges of ``maepetsc.fem.mesh3d.TET_EDGES``, gmsh's order), then
the 10 psi dofs in the same node order: 12 + 10 = 22 (P1 u) or 30 + 10 = 40 (P2 u) per cell.

Boundary conditions (model.md, in 3D): ``u = 0`` at every node with ``x <= 0`` (the clamp face
and the holder behind it) and on 'outer'; ``u_y = 0`` on 'symmetry' (the plane y = 0 of a half
model; natural for psi: its normal field vanishes by symmetry); ``psi = 0`` on 'outer'. With
extension air the free u dofs of nodes that touch no beam cell are mesh-motion rows.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maepetsc.fem.mesh3d import OUTER, SYMMETRY, TET_EDGES, TET_FACES, face_keys
from maepetsc.fem.spaces import unique_edges
from maepetsc.model.options import Air

N_PSI_CELL = 10
TRI_EDGES = np.array([[0, 1], [1, 2], [2, 0]])


@dataclass
class Spaces3D:
    dim = 3
    n_psi_cell = N_PSI_CELL
    local_edges = TET_EDGES
    n_vertices: int
    edges: np.ndarray         # (n_edges, 2) vertex pairs, sorted within the pair
    cell_edges: np.ndarray    # (nc, 6) edge of each local edge (TET_EDGES order)
    cell_faces: np.ndarray    # (nc, 4) face of each local face (TET_FACES: opposite vertex k)
    cell_dofs: np.ndarray     # (nc, 22) raw dofs (P1 u) or (nc, 40) (P2 u)
    fixed: np.ndarray         # (n_raw,) bool: Dirichlet dof (value 0)
    motion_row: np.ndarray    # (n_raw,) bool: row is a mesh-motion equation (extension air)
    beam_vertex: np.ndarray   # (nv,) bool: vertex of at least one beam cell
    u_degree: int = 1
    image: object = None      # no Kelvin image in 3D

    @property
    def n_u_cell(self) -> int:
        """u dofs per cell (12 for P1, 30 for P2); the cell's 10 psi dofs follow them."""
        return 12 if self.u_degree == 1 else 30

    @property
    def n_edges(self) -> int:
        return len(self.edges)

    @property
    def n_u(self) -> int:
        """Number of raw u dofs (they come first in the raw numbering)."""
        return 3 * (self.n_vertices + (self.n_edges if self.u_degree == 2 else 0))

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
        """Raw (u_x, u_y, u_z) dofs of vertex v (array-like), shape (..., 3)."""
        v = np.asarray(v)
        return 3 * v[..., None] + np.arange(3)

    def u_edge_dofs(self, e):
        """Raw (u_x, u_y, u_z) dofs of the midside node of edge e (u_degree = 2 only)."""
        if self.u_degree != 2:
            raise ValueError("u_edge_dofs: the displacement is P1 (no edge dofs)")
        e = np.asarray(e)
        return 3 * self.n_vertices + 3 * e[..., None] + np.arange(3)


def unique_faces(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique triangular faces of a tetrahedral mesh (sorted vertex triples) and each cell's
    four face indices (``TET_FACES`` order)."""
    nv = int(cells.max()) + 1
    if nv >= 2_000_000:
        raise ValueError(f"unique_faces: {nv} vertices (the face keys hold at most 2e6)")
    tri = np.sort(cells[:, TET_FACES].reshape(-1, 3), axis=1)
    keys, first, inverse = np.unique(face_keys(tri, nv), return_index=True, return_inverse=True)
    return tri[first], inverse.reshape(-1, 4)


def _facet_nodes(facets: np.ndarray, edges: np.ndarray, nv: int) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and edge indices (into ``edges``) of a set of boundary triangles."""
    if len(facets) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    pairs = np.sort(facets[:, TRI_EDGES].reshape(-1, 2), axis=1)
    ek = edges[:, 0] * nv + edges[:, 1]
    e = np.searchsorted(ek, np.unique(pairs[:, 0] * nv + pairs[:, 1]))
    return np.unique(facets), e


def build_spaces3d(mesh, clamp_x_m: float = 0.0, air: str = Air.EXTENSION, u_degree: int = 1) -> Spaces3D:
    """Dof maps and boundary conditions (module docstring) of a :class:`maepetsc.fem.mesh3d.Mesh3D`.

    A node is clamped if it has x <= clamp_x_m (an edge node: its edge's midpoint); the u dofs of
    vertices and edges of 'outer' and psi there are fixed; u_y of the nodes of 'symmetry'; u of
    the nodes of magnet cells (region 2).
    """
    if u_degree not in (1, 2):
        raise ValueError(f"u_degree = {u_degree!r}: allowed are 1, 2")
    if air not in tuple(Air):
        raise ValueError(f"air = {air!r}: allowed are 'extension', 'paper'")
    p2 = u_degree == 2
    cells = np.asarray(mesh.cells, dtype=np.int64)
    nv = int(cells.max()) + 1
    edges, cell_edges = unique_edges(cells, TET_EDGES)
    _, cell_faces = unique_faces(cells)
    ne = len(edges)
    nu_cell = 30 if p2 else 12
    po = 3 * (nv + (ne if p2 else 0))
    cd = np.empty((len(cells), nu_cell + N_PSI_CELL), dtype=np.int64)
    nodes_u = np.concatenate([cells, nv + cell_edges], axis=1) if p2 else cells   # u node of each local node
    cd[:, :nu_cell] = (3 * nodes_u[:, :, None] + np.arange(3)).reshape(len(cells), -1)
    cd[:, nu_cell:nu_cell + 4] = po + cells
    cd[:, nu_cell + 4:] = po + nv + cell_edges
    fixed = np.zeros(po + nv + ne, dtype=bool)

    def fix_u(v, e, comps=(0, 1, 2)):
        for c in comps:
            fixed[3 * v + c] = True
            if p2:
                fixed[3 * (nv + e) + c] = True

    P = mesh.points
    tol = 1e-9 * max(1.0, float(np.ptp(P[:nv, 0])))
    mid_x = 0.5 * (P[edges[:, 0], 0] + P[edges[:, 1], 0])
    fix_u(np.flatnonzero(P[:nv, 0] <= clamp_x_m + tol), np.flatnonzero(mid_x <= clamp_x_m + tol))
    ov, oe = _facet_nodes(mesh.facets[OUTER], edges, nv)
    fix_u(ov, oe)
    fixed[po + ov] = True
    fixed[po + nv + oe] = True
    sv, se = _facet_nodes(mesh.facets[SYMMETRY], edges, nv)
    fix_u(sv, se, comps=(1,))
    magnet_c = np.asarray(mesh.region) == 2          # fixed bodies (maepetsc.model.magnets): u = 0
    fix_u(np.unique(cells[magnet_c]), np.unique(cell_edges[magnet_c]))

    beam_cells = np.asarray(mesh.region) == 0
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
        motion_row[(3 * n[:, None] + np.arange(3)).ravel()] = True
        motion_row &= ~fixed
    return Spaces3D(n_vertices=nv, edges=edges, cell_edges=cell_edges, cell_faces=cell_faces, cell_dofs=cd,
                    fixed=fixed, motion_row=motion_row, beam_vertex=beam_vertex, u_degree=u_degree)


def point_fields(mesh, spaces: Spaces3D, raw: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """u ``(n, 3)`` and psi ``(n,)`` at the mesh's points (``mesh.points``: the vertices, and the
    edge nodes of a second-order mesh) from a raw dof vector, for :func:`maepetsc.fem.mesh3d.write_vtu3d`.
    On edge nodes P1 u is the mean of the edge's vertices; P2 values are the edge dofs."""
    nv = spaces.n_vertices
    u = raw[:3 * nv].reshape(nv, 3)
    psi = raw[spaces.psi_offset:spaces.psi_offset + nv]
    if mesh.edge_nodes is None:
        return u.copy(), psi.copy()
    point_of_edge = np.empty(spaces.n_edges, dtype=np.int64)
    point_of_edge[spaces.cell_edges.ravel()] = mesh.edge_nodes.ravel()
    n = len(mesh.points)
    U, Psi = np.zeros((n, 3)), np.zeros(n)
    U[:nv], Psi[:nv] = u, psi
    E = spaces.edges
    U[point_of_edge] = (raw[spaces.u_edge_dofs(np.arange(len(E)))] if spaces.u_degree == 2
                        else 0.5 * (u[E[:, 0]] + u[E[:, 1]]))
    Psi[point_of_edge] = raw[spaces.psi_offset + nv:spaces.psi_offset + nv + len(E)]
    return U, Psi
