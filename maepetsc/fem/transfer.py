"""Initial guesses across meshes: interpolate a state onto another mesh of the same problem.

Used by studies to reuse a converged state of one mesh level as the starting point on the
next (the meshes are not nested). The vertex values of u and psi are interpolated
linearly on the source mesh; psi at edge midpoints (and u at edge midpoints for a P2
displacement target) takes the mean of its edge's vertices. A P2 source contributes its
vertex values only (its edge values are dropped). Points outside the source mesh get 0, and
so do a Kelvin image disc's own dofs (:mod:`maepetsc.fem.kelvin`; psi there is linear in the
state of the circle). Only a guess: Newton corrects it.
"""
from __future__ import annotations

import numpy as np

from maepetsc.fem.spaces import unique_edges


def _src_psi_offset(src_mesh, src_raw, src_nv) -> int:
    """Raw dof of psi at vertex 0 of a source state: 2 nv (P1 u, 3 nv + ne dofs) or 2 nv + 2 ne (P2 u)."""
    n = len(src_raw)
    ne = n - 3 * src_nv
    if ne > 0 and ne % 3 == 0:
        n_edges = len(unique_edges(np.asarray(src_mesh.cells, dtype=np.int64))[0])
        if n == 3 * src_nv + 3 * n_edges:
            return 2 * src_nv + 2 * n_edges
    return 2 * src_nv


def interpolate_raw(src_mesh, src_raw, src_nv, dst_mesh, dst_spaces) -> np.ndarray:
    """Raw state of ``dst`` interpolated from the raw state of ``src`` (dimensionless values).

    Either side may have a P1 or P2 displacement (the source's is recognised from its size).
    """
    import matplotlib.tri as mtri

    tri = mtri.Triangulation(src_mesh.points[:, 0], src_mesh.points[:, 1], src_mesh.cells)
    finder = tri.get_trifinder()
    x, z = dst_mesh.points[:, 0], dst_mesh.points[:, 1]
    nv = dst_spaces.n_vertices
    out = np.zeros(dst_spaces.fixed.size)
    so = _src_psi_offset(src_mesh, src_raw, src_nv)
    fields = [src_raw[0:2 * src_nv:2], src_raw[1:2 * src_nv:2], src_raw[so:so + src_nv]]
    vals = []
    for f in fields:
        v = mtri.LinearTriInterpolator(tri, f, trifinder=finder)(x, z)
        vals.append(np.ma.filled(v, 0.0))
    e = dst_spaces.edges
    if getattr(dst_spaces, "u_degree", 1) == 2:
        po = dst_spaces.psi_offset
        out[0:2 * nv:2], out[1:2 * nv:2], out[po:po + nv] = vals
        ne = len(e)
        out[2 * nv:2 * nv + 2 * ne:2] = 0.5 * (vals[0][e[:, 0]] + vals[0][e[:, 1]])
        out[2 * nv + 1:2 * nv + 2 * ne:2] = 0.5 * (vals[1][e[:, 0]] + vals[1][e[:, 1]])
        out[po + nv:po + nv + len(e)] = 0.5 * (vals[2][e[:, 0]] + vals[2][e[:, 1]])
    else:
        out[0:2 * nv:2], out[1:2 * nv:2], out[2 * nv:3 * nv] = vals
        out[3 * nv:3 * nv + len(e)] = 0.5 * (vals[2][e[:, 0]] + vals[2][e[:, 1]])
    out[dst_spaces.fixed] = 0.0
    return out


def set_state_from_raw(case, raw, vec=None) -> None:
    """Put a raw state into ``vec`` (default the case's state vector), owned part on each rank."""
    asm = case.asm
    (case.X if vec is None else vec).setArray(raw[asm.num.raw_of_global[asm.rstart:asm.rend]])
