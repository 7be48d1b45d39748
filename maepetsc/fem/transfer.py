"""Initial guesses across meshes: interpolate a state onto another mesh of the same problem.

Used by studies to reuse a converged state of one mesh level as the starting point on the
next (the meshes are not nested). The vertex values of u and psi are interpolated
linearly on the source mesh; psi at edge midpoints (and u at edge midpoints for a P2
displacement target) takes the mean of its edge's vertices. A P2 source contributes its
vertex values only (its edge values are dropped). Points outside the source mesh get 0, and
so do a Kelvin image disc's own dofs (:mod:`maepetsc.fem.kelvin`; psi there is linear in the
state of the circle). Only a guess: Newton corrects it. The same on tetrahedra
(:func:`interpolate_raw3d`, the raw layout of :mod:`maepetsc.fem.spaces` in 3D).
"""
from __future__ import annotations

import numba
import numpy as np

from maepetsc.fem.mesh import TET_EDGES
from maepetsc.fem.spaces import unique_edges

LOCATE_TOL = 1e-10     # barycentric coordinates >= -LOCATE_TOL: the point is in the tetrahedron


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

    Either side may have a P1 or P2 displacement (the source's is recognised from its size);
    tetrahedral meshes go to :func:`interpolate_raw3d`.
    """
    if dst_mesh.dim == 3:
        return interpolate_raw3d(src_mesh, src_raw, src_nv, dst_mesh, dst_spaces)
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
    if dst_spaces.u_degree == 2:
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


def interpolate_raw3d(src_mesh, src_raw, src_nv, dst_mesh, dst_spaces) -> np.ndarray:
    """:func:`interpolate_raw` on tetrahedra: u (3 components) and psi at the source's vertices,
    linear in its cells, at the destination's vertices; edge nodes the mean of their edge's."""
    P, C = np.asarray(src_mesh.points[:src_nv], np.float64), np.asarray(src_mesh.cells, np.int64)
    n_edges = len(unique_edges(C, TET_EDGES)[0])
    so = 3 * src_nv + (3 * n_edges if len(src_raw) == 4 * (src_nv + n_edges) else 0)
    vals = np.column_stack([src_raw[0:3 * src_nv:3], src_raw[1:3 * src_nv:3], src_raw[2:3 * src_nv:3],
                            src_raw[so:so + src_nv]])
    nv = dst_spaces.n_vertices
    cell, lam = locate_tet(P, C, np.asarray(dst_mesh.points[:nv], np.float64))
    at = np.where((cell >= 0)[:, None], np.einsum("pk,pkf->pf", lam, vals[C[np.maximum(cell, 0)]]), 0.0)
    out = np.zeros(dst_spaces.fixed.size)
    po = dst_spaces.psi_offset
    for c in range(3):
        out[c:3 * nv:3] = at[:, c]
    out[po:po + nv] = at[:, 3]
    e = dst_spaces.edges
    mid = 0.5 * (at[e[:, 0]] + at[e[:, 1]])
    if dst_spaces.u_degree == 2:
        for c in range(3):
            out[3 * nv + c:3 * nv + 3 * len(e):3] = mid[:, c]
    out[po + nv:po + nv + len(e)] = mid[:, 3]
    out[dst_spaces.fixed] = 0.0
    return out


def locate_tet(P, C, Q) -> tuple[np.ndarray, np.ndarray]:
    """For each point of ``Q`` (n, 3): a tetrahedron of (P, C) holding it and its barycentric
    coordinates (n, 4), or -1 and zeros outside the mesh. A bucket grid of the cells' boxes."""
    X = P[C]                                              # (nc, 4, 3)
    T = np.transpose(X[:, 1:] - X[:, :1], (0, 2, 1))      # columns p_k - p_0
    Tinv = np.ascontiguousarray(np.linalg.inv(T))
    lo, hi = X.min(axis=1), X.max(axis=1)
    glo, ghi = lo.min(axis=0), hi.max(axis=0)
    n = max(1, int(round(len(C) ** (1.0 / 3.0))))
    inv_h = n / np.maximum(ghi - glo, 1e-300)
    return _locate(np.ascontiguousarray(X[:, 0]), Tinv, lo, hi, glo, inv_h, n, np.ascontiguousarray(Q))


@numba.njit(cache=True)
def _locate(p0, Tinv, lo, hi, glo, inv_h, n, Q):
    nc = len(p0)
    counts = np.zeros(n * n * n + 1, np.int64)
    rng = np.empty((nc, 6), np.int64)
    for c in range(nc):
        for d in range(3):
            rng[c, d] = min(n - 1, max(0, int((lo[c, d] - glo[d]) * inv_h[d])))
            rng[c, 3 + d] = min(n - 1, max(0, int((hi[c, d] - glo[d]) * inv_h[d])))
        for i in range(rng[c, 0], rng[c, 3] + 1):
            for j in range(rng[c, 1], rng[c, 4] + 1):
                for k in range(rng[c, 2], rng[c, 5] + 1):
                    counts[(i * n + j) * n + k + 1] += 1
    start = np.cumsum(counts)
    fill = start[:-1].copy()
    items = np.empty(start[-1], np.int64)
    for c in range(nc):
        for i in range(rng[c, 0], rng[c, 3] + 1):
            for j in range(rng[c, 1], rng[c, 4] + 1):
                for k in range(rng[c, 2], rng[c, 5] + 1):
                    b = (i * n + j) * n + k
                    items[fill[b]] = c
                    fill[b] += 1
    cell = np.full(len(Q), -1, np.int64)
    lam = np.zeros((len(Q), 4))
    for q in range(len(Q)):
        b = 0
        inside = True
        for d in range(3):
            t = (Q[q, d] - glo[d]) * inv_h[d]
            if t < -1e-9 * n or t > n * (1 + 1e-9):
                inside = False
            b = b * n + min(n - 1, max(0, int(t)))
        if not inside:
            continue
        best = -1e300
        for s in range(start[b], start[b + 1]):
            c = items[s]
            r0, r1, r2 = Q[q, 0] - p0[c, 0], Q[q, 1] - p0[c, 1], Q[q, 2] - p0[c, 2]
            l1 = Tinv[c, 0, 0] * r0 + Tinv[c, 0, 1] * r1 + Tinv[c, 0, 2] * r2
            l2 = Tinv[c, 1, 0] * r0 + Tinv[c, 1, 1] * r1 + Tinv[c, 1, 2] * r2
            l3 = Tinv[c, 2, 0] * r0 + Tinv[c, 2, 1] * r1 + Tinv[c, 2, 2] * r2
            l0 = 1.0 - l1 - l2 - l3
            m = min(min(l0, l1), min(l2, l3))
            if m > best:
                best = m
                cell[q] = c
                lam[q, 0], lam[q, 1], lam[q, 2], lam[q, 3] = l0, l1, l2, l3
            if m >= 0.0:
                break
        if best < -LOCATE_TOL:
            cell[q] = -1
            lam[q, :] = 0.0
    return cell, lam


def set_state_from_raw(case, raw, vec=None) -> None:
    """Put a raw state into ``vec`` (default the case's state vector), owned part on each rank."""
    asm = case.asm
    (case.X if vec is None else vec).setArray(raw[asm.num.raw_of_global[asm.rstart:asm.rend]])
