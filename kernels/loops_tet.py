"""Batched loops of the families "tet-P1" and "tet-P2" (``kernels.families``: the loops'
contract): affine tetrahedra, P1 or P2 displacement, P2 potential (cells of
``kernels.element_tet``, mass ``kernels.mass_tet``). Everything dimensionless.

Conventions
-----------
- Components (x, y, z), z vertical (gravity γ u_z acts on component 2). H0 (3,) float64.
- Reference tet (0,0,0), (1,0,0), (0,1,0), (0,0,1). ``xe`` (ne, 4, 3) float64: the 4 vertex
  coordinates, positively oriented (det[x1-x0, x2-x0, x3-x0] > 0; else BAD_GEOMETRY).
  The geometry is affine (straight edges) also for P2 cells.
- Node order within a cell = gmsh's: vertices 0-3, then (P2) the midpoints of the edges
  ``TET10_EDGES = ((0, 1), (1, 2), (2, 0), (3, 0), (3, 2), (3, 1))`` (``kernels.basis_tet``;
  gmsh "Tetrahedron 10", type 11; meshio/VTK swap nodes 8 and 9).
- u dofs interleaved per node: (ux0, uy0, uz0, ux1, uy1, uz1, ...); then the ψ dofs, P2 (10)
  in the same node order. Element vectors:
  P1 displacement: 12 u + 10 ψ = 22 (``N_DOF_TET``); P2 displacement: 30 u + 10 ψ = 40
  (``N_DOF_TET_P2``).
- the reference remanence is m0 = (Mr_x, 0, Mr_z) = (params[P_MR], 0, params[P_MRZ]) (field and
  remanence in the xz-plane).

Loops
-----
- energy cells: P1 u ``ue`` (ne, 12), ``pe`` (ne, 10), ``rpos`` (ne, 22), ``jpos`` (ne, 22, 22),
  ``fold`` ignored; P2 u ``ue`` (ne, 30), ``rpos`` (ne, 40), ``jpos`` (ne, 40, 40), ``fold``
  (ne, 6) int64 or None: the rows of the midside node of local edge k are added, times
  ``fold_weight``, to the rows of local vertex ``fold[e, k]`` (if >= 0), as ``kernels.loops_p2``.
  ``degree``: the quadrature degree (``kernels.quadrature.tet_rule``; P1 2, exact; P2 2 or 5,
  the default). Bad cells: det F <= 0 at a quadrature point, polar iteration not converged,
  non-finite values, inverted/degenerate reference tet.
- mesh motion (extension air): ue (ne, 12) or (ne, 30), K_e the 3D form of the 2D motion
  element: |T|^(-p) ∫_T (λ div ⊗ div + μ (∇ᵀ + δ ∇·∇)) dX, μ = λ = 1, |T| the reference volume.
- mass (``kernels.mass_tet``): jac[jpos[e, 3a+c, 3b+c]] += rho[e] |det_e| m_ref[a, b];
  ``m_ref = mass_reference_tet(u_degree)`` (4, 4) or (10, 10); ``jpos`` (ne, 12, 12) or
  (ne, 30, 30).
- fields at the centroid (``CellFields``): F (ne, 3, 3), J = det F, lam ones, Green-Lagrange E,
  H = H0 - F^-T ∇ψ, B̄ = H̄ + M̄ with M = χ0 H + R m0 / J in the beam.
- ``min_J_tet`` (P1: det F per cell), ``min_J_tet_p2`` (smallest det F over the quadrature
  points), the arithmetic of the energy cells; NaN for a bad reference tet or non-finite dofs.
"""
import numpy as np
from numba import njit

from .element_tet import (N_DOF_TET, N_DOF_TET_P2, N_U_TET, N_U_TET_P2, QUAD_DEGREE_TET,
                          QUAD_DEGREE_TET_P2, energy_cell_tet, fields_cell_tet, fold_midside_rows_tet,
                          make_scratch_tet, min_J_cell_tet, min_J_cell_tet_p2, motion_cell_tet,
                          select_rule_tet)
from .mass_tet import assemble_mass_cells_tet  # noqa: F401  (part of this module's contract)
from .scatter import CellFields, check_cell, loop_result, scatter_add


@njit(cache=True)
def _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac, degree, p2u,
              fold, fold_weight, store):
    ne = xe.shape[0]
    qw, qdN = select_rule_tet(degree)
    scratch = make_scratch_tet()
    n = N_DOF_TET_P2 if p2u else N_DOF_TET
    re = np.empty(n)
    Ke = np.empty((n, n)) if want_jac else np.empty((1, 1))
    energy = 0.0
    n_bad = 0
    first_bad = -1
    for e in range(ne):
        ee, st = energy_cell_tet(xe[e], ue[e], pe[e], kind[e], params[prow[e]], H0, want_jac, qw, qdN,
                                 p2u, re, Ke, scratch)
        good, n_bad, first_bad = check_cell(e, st, re, n_bad, first_bad)
        if not good:
            continue
        energy += ee
        if store:
            if fold is not None:
                fold_midside_rows_tet(re, Ke, fold[e], fold_weight, want_jac)
            scatter_add(e, re, Ke, rpos, jpos, res, jac, want_jac)
    return loop_result(energy, n_bad, first_bad)


@njit(cache=True)
def assemble_energy_cells_tet(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac,
                              degree=QUAD_DEGREE_TET, fold=None, fold_weight=0.5):
    """P1-u tets: (energy, n_bad, first_bad)."""
    return _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac,
                     degree, False, None, 0.0, True)


@njit(cache=True)
def assemble_energy_cells_tet_p2(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac,
                                 degree=QUAD_DEGREE_TET_P2, fold=None, fold_weight=0.5):
    """P2-u tets: (energy, n_bad, first_bad)."""
    return _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac,
                     degree, True, fold, fold_weight, True)


@njit(cache=True)
def energy_cells_tet(xe, ue, pe, kind, prow, params, H0, degree=QUAD_DEGREE_TET):
    """Energy only (P1 u): (energy, n_bad, first_bad)."""
    dummy = np.empty((1, 1), dtype=np.int64)
    return _assemble(xe, ue, pe, kind, prow, params, H0, dummy, np.empty((1, 1, 1), dtype=np.int64),
                     np.empty(1), np.empty(1), False, degree, False, None, 0.0, False)


@njit(cache=True)
def energy_cells_tet_p2(xe, ue, pe, kind, prow, params, H0, degree=QUAD_DEGREE_TET_P2):
    """Energy only (P2 u): (energy, n_bad, first_bad)."""
    dummy = np.empty((1, 1), dtype=np.int64)
    return _assemble(xe, ue, pe, kind, prow, params, H0, dummy, np.empty((1, 1, 1), dtype=np.int64),
                     np.empty(1), np.empty(1), False, degree, True, None, 0.0, False)


@njit(cache=True)
def _motion(xe, ue, p_exp, rpos, jpos, res, jac, want_jac, p2u):
    ne = xe.shape[0]
    n = N_U_TET_P2 if p2u else N_U_TET
    re = np.empty(n)
    Ke = np.empty((n, n))
    G = np.empty((3, 3))
    dN = np.empty((10, 3))
    n_bad = 0
    first_bad = -1
    for e in range(ne):
        st = motion_cell_tet(xe[e], ue[e], p_exp, p2u, re, Ke, G, dN)
        good, n_bad, first_bad = check_cell(e, st, re, n_bad, first_bad)
        if good:
            scatter_add(e, re, Ke, rpos, jpos, res, jac, want_jac)
    return n_bad


@njit(cache=True)
def assemble_motion_cells_tet(xe, ue, p_exp, rpos12, jpos12, res, jac, want_jac):
    """P1 mesh-motion rows: res[rpos12] += K_e u_e, jac[jpos12] += K_e. Returns n_bad."""
    return _motion(xe, ue, p_exp, rpos12, jpos12, res, jac, want_jac, False)


@njit(cache=True)
def assemble_motion_cells_tet_p2(xe, ue, p_exp, rpos30, jpos30, res, jac, want_jac):
    """P2 mesh-motion rows: res[rpos30] += K_e u_e, jac[jpos30] += K_e. Returns n_bad."""
    return _motion(xe, ue, p_exp, rpos30, jpos30, res, jac, want_jac, True)


@njit(cache=True)
def _fields(xe, ue, pe, kind, prow, params, H0, p2u):
    ne = xe.shape[0]
    F = np.empty((ne, 3, 3))
    E = np.empty((ne, 3, 3))
    Hf = np.empty((ne, 3))
    B = np.empty((ne, 3))
    J = np.empty(ne)
    status = np.empty(ne, dtype=np.int32)
    for e in range(ne):
        J[e], status[e] = fields_cell_tet(xe[e], ue[e], pe[e], kind[e], params[prow[e]], H0, p2u,
                                          F[e], E[e], Hf[e], B[e])
    return CellFields(F, J, np.ones(ne), E, Hf, B, status)


@njit(cache=True)
def cell_fields_tet(xe, ue, pe, kind, prow, params, H0):
    """Centroid fields per P1-u tet: ``CellFields``."""
    return _fields(xe, ue, pe, kind, prow, params, H0, False)


@njit(cache=True)
def cell_fields_tet_p2(xe, ue, pe, kind, prow, params, H0):
    """Centroid fields per P2-u tet: ``CellFields``."""
    return _fields(xe, ue, pe, kind, prow, params, H0, True)


@njit(cache=True)
def min_J_tet(xe, ue, degree=QUAD_DEGREE_TET):
    """det F per P1-u tet, (ne,)."""
    ne = xe.shape[0]
    G = np.empty((3, 3))
    dN = np.empty((10, 3))
    x = np.empty(9)
    out = np.empty(ne)
    for e in range(ne):
        out[e] = min_J_cell_tet(xe[e], ue[e], G, dN, x)
    return out


@njit(cache=True)
def min_J_tet_p2(xe, ue, degree=QUAD_DEGREE_TET_P2):
    """Smallest det F over the quadrature points of each P2-u tet, (ne,)."""
    ne = xe.shape[0]
    qw, qdN = select_rule_tet(degree)
    G = np.empty((3, 3))
    dN = np.empty((10, 3))
    x = np.empty(9)
    out = np.empty(ne)
    for e in range(ne):
        out[e] = min_J_cell_tet_p2(xe[e], ue[e], qdN, G, dN, x)
    return out
