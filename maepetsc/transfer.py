"""Initial guesses across meshes: interpolate a state onto another mesh of the same problem.

Used by studies to reuse a converged state of one mesh level as the starting point on the
next (the meshes are not nested). u (P1) and the vertex values of psi are interpolated
linearly on the source mesh; psi at edge midpoints takes the mean of its edge's vertices.
Points outside the source mesh get 0. Only a guess: Newton corrects it.
"""
from __future__ import annotations

import numpy as np


def interpolate_raw(src_mesh, src_raw, src_nv, dst_mesh, dst_spaces) -> np.ndarray:
    """Raw state of ``dst`` interpolated from the raw state of ``src`` (dimensionless values)."""
    import matplotlib.tri as mtri

    tri = mtri.Triangulation(src_mesh.points[:, 0], src_mesh.points[:, 1], src_mesh.cells)
    finder = tri.get_trifinder()
    x, z = dst_mesh.points[:, 0], dst_mesh.points[:, 1]
    nv = dst_spaces.n_vertices
    out = np.zeros(dst_spaces.fixed.size)
    fields = [src_raw[0:2 * src_nv:2], src_raw[1:2 * src_nv:2], src_raw[2 * src_nv:3 * src_nv]]
    vals = []
    for f in fields:
        v = mtri.LinearTriInterpolator(tri, f, trifinder=finder)(x, z)
        vals.append(np.ma.filled(v, 0.0))
    out[0:2 * nv:2], out[1:2 * nv:2], out[2 * nv:3 * nv] = vals
    e = dst_spaces.edges
    out[3 * nv:] = 0.5 * (vals[2][e[:, 0]] + vals[2][e[:, 1]])
    out[dst_spaces.fixed] = 0.0
    return out


def set_state_from_raw(case, raw, vec=None) -> None:
    """Put a raw state into ``vec`` (default the case's state vector), owned part on each rank."""
    asm = case.asm
    (case.X if vec is None else vec).setArray(raw[asm.num.raw_of_global[asm.rstart:asm.rend]])
