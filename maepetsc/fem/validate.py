"""Checks of a mesh (:class:`maepetsc.fem.mesh.Mesh`, 2D or 3D) before it is used: one
``ValueError`` of one line naming the first problem found.
"""
from __future__ import annotations

import numpy as np

from maepetsc.fem.mesh import (AIR, BEAM, CLAMP, MAGNET, OUTER, SYMMETRY, TET_EDGES, TET_FACES, Mesh, facet_keys,
                               signed_areas)


def validate(mesh: Mesh, *, require_air: bool = True) -> None:
    """Check the mesh; raise ``ValueError`` with one line naming the first problem found.

    A conforming mesh of the domain with no holes, its cells oriented, its facet groups on its
    boundary (the checks of :func:`_validate_triangles` and :func:`_validate_tets`); air cells
    present unless ``require_air=False``.
    """
    (_validate_tets if mesh.dim == 3 else _validate_triangles)(mesh, require_air)


def _validate_triangles(mesh: Mesh, require_air: bool) -> None:
    """Checks: array shapes, finite coordinates, indices in range, region flags in {0, 1, 2}
    (2 exactly where ``magnet`` names a magnet),
    beam cells present (air cells too unless ``require_air=False``), no repeated vertex
    in a cell, no degenerate (area <= 1e-12 h²) or inverted (clockwise) cells, no unused
    vertices, no edge shared by more than two cells, outer edges present, every outer
    edge a boundary edge and every boundary edge an outer edge (a conforming mesh of
    the box with no holes).
    """
    P, C, R, E = mesh.points, mesh.cells, mesh.region, mesh.facets[OUTER]
    if P.ndim != 2 or P.shape[1] != 2 or len(P) == 0:
        raise ValueError(f"mesh: points must be a non-empty (nv, 2) array, got shape {P.shape}")
    if C.ndim != 2 or C.shape[1] != 3 or len(C) == 0:
        raise ValueError(f"mesh: cells must be a non-empty (nc, 3) array, got shape {C.shape}")
    if R.shape != (len(C),):
        raise ValueError(f"mesh: region has shape {R.shape}, expected ({len(C)},)")
    bad = ~np.isfinite(P).all(axis=1)
    if bad.any():
        raise ValueError(f"mesh: {bad.sum()} vertices with NaN/inf coordinates (first: {np.flatnonzero(bad)[0]})")
    nv = len(P)
    if C.min() < 0 or C.max() >= nv:
        raise ValueError(f"mesh: cell vertex indices outside [0, {nv})")
    badr = ~np.isin(R, (BEAM, AIR, MAGNET))
    if badr.any():
        raise ValueError(f"mesh: region flags must be 0 (beam), 1 (air) or 2 (magnet); cell {np.flatnonzero(badr)[0]} "
                         f"has {R[badr][0]}")
    if mesh.magnet.shape != R.shape or np.any((R == MAGNET) != (mesh.magnet >= 0)) \
            or np.any(mesh.magnet >= len(mesh.magnet_names)):
        raise ValueError("mesh: the magnet index of the cells does not match their region flags 2 (magnet)")
    if not np.any(R == BEAM):
        raise ValueError("mesh: no beam cells (region 'beam' missing)")
    if require_air and not np.any(R == AIR):
        raise ValueError("mesh: no air cells (region 'air' missing)")
    rep = (C[:, 0] == C[:, 1]) | (C[:, 1] == C[:, 2]) | (C[:, 2] == C[:, 0])
    if rep.any():
        raise ValueError(f"mesh: {rep.sum()} cells with a repeated vertex (first: cell {np.flatnonzero(rep)[0]})")
    area = signed_areas(P, C)
    p = P[C]
    h2 = np.max(np.sum((p[:, [1, 2, 0]] - p) ** 2, axis=2), axis=1)
    degen = np.abs(area) <= 1e-12 * h2
    if degen.any():
        i = np.flatnonzero(degen)[0]
        raise ValueError(f"mesh: {degen.sum()} degenerate (zero-area) cells (first: cell {i}, area {area[i]:.3g} m²)")
    inv = area < 0
    if inv.any():
        i = np.flatnonzero(inv)[0]
        raise ValueError(f"mesh: {inv.sum()} inverted (clockwise) cells (first: cell {i}, area {area[i]:.3g} m²)")
    used = np.zeros(nv, bool)
    used[C.ravel()] = True
    if not used.all():
        raise ValueError(f"mesh: {(~used).sum()} unused vertices (first: {np.flatnonzero(~used)[0]})")
    if E.ndim != 2 or E.shape[1] != 2 or len(E) == 0:
        raise ValueError("mesh: no outer edges (curve group 'outer' missing or empty)")
    if E.min() < 0 or E.max() >= nv:
        raise ValueError(f"mesh: outer edge vertex indices outside [0, {nv})")
    keys, counts = np.unique(facet_keys(C[:, [[0, 1], [1, 2], [2, 0]]].reshape(-1, 2), nv), return_counts=True)
    if counts.max() > 2:
        raise ValueError(f"mesh: {np.sum(counts > 2)} edges shared by more than two cells (non-manifold)")
    bkeys = keys[counts == 1]
    okeys = np.unique(facet_keys(E, nv))
    if len(okeys) != len(E):
        raise ValueError(f"mesh: {len(E) - len(okeys)} duplicated outer edges")
    not_bdry = np.setdiff1d(okeys, bkeys)
    if len(not_bdry):
        k = not_bdry[0]
        raise ValueError(f"mesh: {len(not_bdry)} outer edges are not boundary edges of the cells "
                         f"(first: vertices {k // nv}-{k % nv})")
    not_outer = np.setdiff1d(bkeys, okeys)
    if len(not_outer):
        k = not_outer[0]
        raise ValueError(f"mesh: {len(not_outer)} boundary edges are not in 'outer' (hole or non-conforming "
                         f"mesh; first: vertices {k // nv}-{k % nv} at {P[k // nv]})")


def _validate_tets(mesh: Mesh, require_air: bool) -> None:
    """Checks: finite coordinates, indices in range, region flags in {0, 1, 2} (2 exactly where
    ``magnet`` names a magnet), beam and air (unless
    ``require_air=False``) cells present,
    no degenerate (|V| <= 1e-12 h³) or inverted cells, no unused vertex, no face in more
    than two cells, every boundary face in exactly one of 'outer' and 'symmetry' and every
    facet of those groups a boundary face, the 'clamp' facets faces of beam cells.
    """
    P, C, R = mesh.points, mesh.cells, mesh.region
    if len(C) == 0 or len(P) == 0:
        raise ValueError("mesh: no cells or no points")
    if not np.isfinite(P).all():
        raise ValueError("mesh: NaN/inf coordinates")
    nv = mesh.n_vertices
    if C.min() < 0 or nv > len(P):
        raise ValueError("mesh: cell vertex indices outside the points")
    if R.shape != (len(C),) or not np.isin(R, (BEAM, AIR, MAGNET)).all():
        raise ValueError("mesh: region flags must be 0 (beam), 1 (air) or 2 (magnet), one per cell")
    if mesh.magnet.shape != R.shape or np.any((R == MAGNET) != (mesh.magnet >= 0)) \
            or np.any(mesh.magnet >= len(mesh.magnet_names)):
        raise ValueError("mesh: the magnet index of the cells does not match their region flags 2 (magnet)")
    if not (R == BEAM).any() or (require_air and not (R == AIR).any()):
        raise ValueError("mesh: needs beam and air cells")
    vol = mesh.cell_measures()
    h3 = mesh.edge_lengths().max(axis=1) ** 3
    if np.any(np.abs(vol) <= 1e-12 * h3):
        raise ValueError(f"mesh: {np.sum(np.abs(vol) <= 1e-12 * h3)} degenerate (zero-volume) cells")
    if np.any(vol < 0):
        raise ValueError(f"mesh: {np.sum(vol < 0)} inverted cells (first: {np.flatnonzero(vol < 0)[0]})")
    if len(np.unique(C)) != nv:
        raise ValueError(f"mesh: {nv - len(np.unique(C))} unused vertices")
    fk, counts = np.unique(facet_keys(C[:, TET_FACES].reshape(-1, 3), nv), return_counts=True)
    if counts.max() > 2:
        raise ValueError(f"mesh: {np.sum(counts > 2)} faces shared by more than two cells (non-manifold)")
    bk = fk[counts == 1]
    gk = [facet_keys(mesh.facets[g], nv) for g in (OUTER, SYMMETRY)]
    if len(gk[0]) == 0:
        raise ValueError("mesh: no 'outer' facets")
    allg = np.concatenate(gk)
    if len(np.unique(allg)) != len(allg):
        raise ValueError("mesh: a facet is twice in 'outer'/'symmetry'")
    if len(np.setdiff1d(allg, bk)):
        raise ValueError(f"mesh: {len(np.setdiff1d(allg, bk))} 'outer'/'symmetry' facets are not boundary faces")
    if len(np.setdiff1d(bk, allg)):
        raise ValueError(f"mesh: {len(np.setdiff1d(bk, allg))} boundary faces in no group (hole or "
                         "non-conforming mesh)")
    bf = facet_keys(C[R == BEAM][:, TET_FACES].reshape(-1, 3), nv)
    if len(np.setdiff1d(facet_keys(mesh.facets[CLAMP], nv), bf)):
        raise ValueError("mesh: 'clamp' facets that are no faces of beam cells")
    if mesh.edge_nodes is not None:
        mid = 0.5 * (P[C[:, TET_EDGES[:, 0]]] + P[C[:, TET_EDGES[:, 1]]])
        off = np.linalg.norm(P[mesh.edge_nodes] - mid, axis=2)
        if np.any(off > 0.25 * mesh.edge_lengths()):
            raise ValueError("mesh: edge nodes more than a quarter of the edge off its midpoint")
