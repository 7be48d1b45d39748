"""Function spaces and raw dof maps: P1 displacement on vertices, P2 potential on vertices + edges.

Raw dof numbering (before boundary conditions and the parallel renumbering):
``u``: ``2 v + c`` (c = 0 for u_x, 1 for u_z); ``psi``: ``2 nv + v`` on vertices and
``3 nv + e`` on edges.  Cell dofs follow the kernels' element order:
``[ux0, uz0, ux1, uz1, ux2, uz2, psi_v0, psi_v1, psi_v2, psi_e01, psi_e12, psi_e20]``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LOCAL_EDGES = np.array([[0, 1], [1, 2], [2, 0]])


@dataclass
class Spaces:
    n_vertices: int
    edges: np.ndarray         # (n_edges, 2) vertex pairs, sorted within the pair
    cell_edges: np.ndarray    # (nc, 3) edge of the local edges (0,1), (1,2), (2,0)
    cell_dofs: np.ndarray     # (nc, 12) raw dofs
    fixed: np.ndarray         # (n_raw,) bool: Dirichlet dof (value 0)
    motion_row: np.ndarray    # (n_raw,) bool: row is a mesh-motion equation (extension air)
    beam_vertex: np.ndarray   # (nv,) bool: vertex of at least one beam cell

    @property
    def n_raw(self) -> int:
        return self.cell_dofs.max() + 1 if self.cell_dofs.size else 0

    @property
    def n_edges(self) -> int:
        return len(self.edges)

    def u_dofs(self, v):
        """Raw (u_x, u_z) dofs of vertex v (array-like)."""
        v = np.asarray(v)
        return np.stack([2 * v, 2 * v + 1], axis=-1)


def unique_edges(cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique undirected edges of a triangle mesh and each cell's three edge indices."""
    pairs = np.sort(cells[:, LOCAL_EDGES].reshape(-1, 2), axis=1)
    edges, inverse = np.unique(pairs, axis=0, return_inverse=True)
    return edges, inverse.reshape(-1, 3)


def build_spaces(mesh, clamp_x_m: float = 0.0, air: str = "extension") -> Spaces:
    """Dof maps and boundary conditions of model.md for a :class:`maepetsc.mesh.Mesh`.

    u = 0 at every vertex with x <= clamp_x_m (the holder) and on 'outer'; psi = 0 on 'outer'
    (its vertices and edges).  With ``air == "extension"`` the free u dofs of vertices that
    touch no beam cell are mesh-motion rows.
    """
    nv = len(mesh.points)
    cells = np.asarray(mesh.cells, dtype=np.int64)
    edges, cell_edges = unique_edges(cells)
    ne = len(edges)
    cd = np.empty((len(cells), 12), dtype=np.int64)
    cd[:, 0:6:2] = 2 * cells
    cd[:, 1:6:2] = 2 * cells + 1
    cd[:, 6:9] = 2 * nv + cells
    cd[:, 9:12] = 3 * nv + cell_edges
    n_raw = 3 * nv + ne
    fixed = np.zeros(n_raw, dtype=bool)
    outer_v = np.unique(np.asarray(mesh.outer_edges, dtype=np.int64).ravel())
    tol = 1e-9 * max(1.0, float(np.ptp(mesh.points[:, 0])))
    clamped_v = np.flatnonzero(mesh.points[:, 0] <= clamp_x_m + tol)
    for v in (outer_v, clamped_v):
        fixed[2 * v] = True
        fixed[2 * v + 1] = True
    fixed[2 * nv + outer_v] = True
    oe = np.sort(np.asarray(mesh.outer_edges, dtype=np.int64), axis=1)
    if len(oe):
        key = edges[:, 0] * nv + edges[:, 1]
        okey = oe[:, 0] * nv + oe[:, 1]
        fixed[3 * nv + np.flatnonzero(np.isin(key, okey))] = True
    beam_vertex = np.zeros(nv, dtype=bool)
    beam_vertex[cells[np.asarray(mesh.region) == 0].ravel()] = True
    motion_row = np.zeros(n_raw, dtype=bool)
    if air == "extension":
        air_v = np.flatnonzero(~beam_vertex)
        motion_row[2 * air_v] = True
        motion_row[2 * air_v + 1] = True
        motion_row &= ~fixed
    return Spaces(n_vertices=nv, edges=edges, cell_edges=cell_edges, cell_dofs=cd, fixed=fixed,
                  motion_row=motion_row, beam_vertex=beam_vertex)
