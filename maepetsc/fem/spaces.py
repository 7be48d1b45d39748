"""Function spaces and raw dof maps: P1 (default) or P2 displacement, P2 potential.

Raw dof numbering (before boundary conditions and the parallel renumbering), u_degree = 1:
``u``: ``2 v + c`` (c = 0 for u_x, 1 for u_z); ``psi``: ``2 nv + v`` on vertices and
``3 nv + e`` on edges.  Cell dofs follow the kernels' element order:
``[ux0, uz0, ux1, uz1, ux2, uz2, psi_v0, psi_v1, psi_v2, psi_e01, psi_e12, psi_e20]``.

u_degree = 2: ``u`` on vertices ``2 v + c`` (as for P1, so ``raw[:2 nv]`` is always the vertex
displacement), on edges ``2 nv + 2 e + c``; ``psi``: ``2 nv + 2 ne + v`` on vertices and
``3 nv + 2 ne + e`` on edges.  Cell dofs in the order of ``kernels.loops_p2``: 12 u dofs
(vertices 0, 1, 2 then the edges (0, 1), (1, 2), (2, 0), (u_x, u_z) each) then the 6 psi dofs.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from maepetsc.model.options import Air

LOCAL_EDGES = np.array([[0, 1], [1, 2], [2, 0]])


@dataclass
class Spaces:
    dim = 2                   # displacement components (class constants: maepetsc.fem.spaces3d has 3)
    n_psi_cell = 6            # psi dofs per cell (P2 triangle)
    local_edges = LOCAL_EDGES
    n_vertices: int
    edges: np.ndarray         # (n_edges, 2) vertex pairs, sorted within the pair
    cell_edges: np.ndarray    # (nc, 3) edge of the local edges (0,1), (1,2), (2,0)
    cell_dofs: np.ndarray     # (nc, 12) raw dofs (P1 u) or (nc, 18) (P2 u)
    fixed: np.ndarray         # (n_raw,) bool: Dirichlet dof (value 0)
    motion_row: np.ndarray    # (n_raw,) bool: row is a mesh-motion equation (extension air)
    beam_vertex: np.ndarray   # (nv,) bool: vertex of at least one beam cell
    u_degree: int = 1
    image: object = None      # Kelvin image disc's dofs (maepetsc.fem.kelvin.ImageDofs) or None

    @property
    def n_u_cell(self) -> int:
        """u dofs per cell (6 for P1, 12 for P2); the cell's psi dofs follow them."""
        return 6 if self.u_degree == 1 else 12

    @property
    def n_u(self) -> int:
        """Number of raw u dofs (they come first in the raw numbering)."""
        return 2 * self.n_vertices + (2 * self.n_edges if self.u_degree == 2 else 0)

    @property
    def psi_offset(self) -> int:
        """Raw dof of psi at vertex 0 (psi at vertex v: psi_offset + v; at edge e: psi_offset + nv + e)."""
        return self.n_u

    @property
    def n_raw(self) -> int:
        return int(self.fixed.size)

    @property
    def n_edges(self) -> int:
        return len(self.edges)

    def u_dofs(self, v):
        """Raw (u_x, u_z) dofs of vertex v (array-like)."""
        v = np.asarray(v)
        return np.stack([2 * v, 2 * v + 1], axis=-1)

    def u_edge_dofs(self, e):
        """Raw (u_x, u_z) dofs of the midpoint node of edge e (u_degree = 2 only)."""
        if self.u_degree != 2:
            raise ValueError("u_edge_dofs: the displacement is P1 (no edge dofs)")
        e = np.asarray(e)
        b = 2 * self.n_vertices
        return np.stack([b + 2 * e, b + 2 * e + 1], axis=-1)


def unique_edges(cells: np.ndarray, local_edges: np.ndarray = LOCAL_EDGES) -> tuple[np.ndarray, np.ndarray]:
    """Unique undirected edges of a simplex mesh and each cell's edge indices (in the order of
    ``local_edges``: the triangle's three by default, ``maepetsc.fem.mesh3d.TET_EDGES`` for tets)."""
    pairs = np.sort(cells[:, local_edges].reshape(-1, 2), axis=1)
    # one int64 key per pair (same order as np.unique(pairs, axis=0), 6x faster at 1e6 dofs)
    nv = int(cells.max()) + 1 if cells.size else 1
    keys, inverse = np.unique(pairs[:, 0] * nv + pairs[:, 1], return_inverse=True)
    edges = np.stack([keys // nv, keys % nv], axis=1)
    return edges, inverse.reshape(-1, len(local_edges))


def build_spaces(mesh, clamp_x_m: float = 0.0, air: str = Air.EXTENSION, u_degree: int = 1) -> Spaces:
    """Dof maps and boundary conditions of model.md for a :class:`maepetsc.fem.mesh.Mesh`.

    u = 0 at every vertex with x <= clamp_x_m (the holder), on 'outer' and on every node of a
    magnet cell (region 2: fixed bodies); psi = 0 on 'outer' (its vertices and edges).  With
    ``air == "extension"`` the free u dofs of vertices that touch no beam cell are mesh-motion rows.
    ``u_degree = 2``: P2 displacement (see the module docstring); an edge node is clamped if its
    midpoint has x <= clamp_x_m (both vertices do) or the edge is on 'outer', and its u dofs are
    mesh-motion rows if the edge belongs to no beam cell.
    """
    if u_degree not in (1, 2):
        raise ValueError(f"u_degree = {u_degree!r}: allowed are 1, 2")
    p2 = u_degree == 2
    nv = len(mesh.points)
    cells = np.asarray(mesh.cells, dtype=np.int64)
    edges, cell_edges = unique_edges(cells)
    ne = len(edges)
    nu_cell = 12 if p2 else 6
    po = 2 * nv + (2 * ne if p2 else 0)          # first psi dof
    cd = np.empty((len(cells), nu_cell + 6), dtype=np.int64)
    cd[:, 0:6:2] = 2 * cells
    cd[:, 1:6:2] = 2 * cells + 1
    if p2:
        cd[:, 6:12:2] = 2 * nv + 2 * cell_edges
        cd[:, 7:12:2] = 2 * nv + 2 * cell_edges + 1
    cd[:, nu_cell:nu_cell + 3] = po + cells
    cd[:, nu_cell + 3:] = po + nv + cell_edges
    fixed = np.zeros(po + nv + ne, dtype=bool)

    outer_v = np.unique(np.asarray(mesh.outer_edges, dtype=np.int64).ravel())
    outer_e = np.zeros(ne, dtype=bool)
    oe = np.sort(np.asarray(mesh.outer_edges, dtype=np.int64), axis=1)
    if len(oe):
        outer_e = np.isin(edges[:, 0] * nv + edges[:, 1], oe[:, 0] * nv + oe[:, 1])
    tol = 1e-9 * max(1.0, float(np.ptp(mesh.points[:, 0])))
    clamped_v = np.flatnonzero(mesh.points[:, 0] <= clamp_x_m + tol)
    magnet_c = np.asarray(mesh.region) == 2
    magnet_v = np.unique(cells[magnet_c])
    for v in (outer_v, clamped_v, magnet_v):
        fixed[2 * v] = True
        fixed[2 * v + 1] = True
    fixed[po + outer_v] = True
    fixed[po + nv + np.flatnonzero(outer_e)] = True
    if p2:
        xmid = 0.5 * (mesh.points[edges[:, 0], 0] + mesh.points[edges[:, 1], 0])
        clamped_e = np.flatnonzero((xmid <= clamp_x_m + tol) | outer_e)
        fixed[2 * nv + 2 * clamped_e] = True
        fixed[2 * nv + 2 * clamped_e + 1] = True
        magnet_e = np.unique(cell_edges[magnet_c])
        fixed[2 * nv + 2 * magnet_e] = True
        fixed[2 * nv + 2 * magnet_e + 1] = True

    beam_cells = np.asarray(mesh.region) == 0
    beam_vertex = np.zeros(nv, dtype=bool)
    beam_vertex[cells[beam_cells].ravel()] = True
    motion_row = np.zeros(fixed.size, dtype=bool)
    if air == Air.EXTENSION:
        air_v = np.flatnonzero(~beam_vertex)
        motion_row[2 * air_v] = True
        motion_row[2 * air_v + 1] = True
        if p2:
            beam_edge = np.zeros(ne, dtype=bool)
            beam_edge[cell_edges[beam_cells].ravel()] = True
            air_e = np.flatnonzero(~beam_edge)
            motion_row[2 * nv + 2 * air_e] = True
            motion_row[2 * nv + 2 * air_e + 1] = True
        motion_row &= ~fixed
    return Spaces(n_vertices=nv, edges=edges, cell_edges=cell_edges, cell_dofs=cd, fixed=fixed,
                  motion_row=motion_row, beam_vertex=beam_vertex, u_degree=u_degree)


# Weight of a first-layer air midside node's equation in its beam vertex's (see traction_fold)
FOLD_WEIGHT = 0.5


def traction_fold(mesh, spaces, cells) -> np.ndarray | None:
    """Per cell of ``cells`` and local edge k (``spaces.local_edges``: (0, 1), (1, 2), (2, 0) of
    a triangle): the local vertex whose displacement equation also takes ``FOLD_WEIGHT`` times
    the energy equation of the edge's midside node, or -1. None unless P2 displacement with
    extension air. The same in 3D (:mod:`maepetsc.fem.spaces3d`, six edges per tetrahedron).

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
    beam = np.asarray(mesh.region) == 0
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
