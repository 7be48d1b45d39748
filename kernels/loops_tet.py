"""Batched loops of the tetrahedral 3D cells (``kernels.element_tet``, ``kernels.mass_tet``).

Same contract as ``kernels.loops`` / ``kernels.loops_p2``: single-threaded,
``@njit(cache=True)``, one compiled call per assembly, contributions ADDED to
``res``/``jac`` (the caller zeroes), -1 in a position array drops that entry, bad cells
add nothing and are counted. Everything dimensionless (``kernels.constants``).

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
- ``kind`` (ne,) int32: 0 beam, 1 air (magnetic only; rows of air nodes from the motion
  element), 2 air paper (A W + magnetic); ``prow`` (ne,) int32 row of ``params`` (n_rows,
  N_PARAMS) per cell, rows as in 2D (``kernels.constants``): the reference remanence is
  m0 = (Mr_x, 0, Mr_z) = (params[P_MR], 0, params[P_MRZ]) (field and remanence in the xz-plane).

Energy cells
------------
``assemble_energy_cells_tet(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac)
-> (energy, n_bad, first_bad)``: P1 u, ``ue`` (ne, 12), ``pe`` (ne, 10), ``rpos`` (ne, 22)
int64, ``jpos`` (ne, 22, 22) int64.

``assemble_energy_cells_tet_p2(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac,
want_jac, degree=5, fold=None, fold_weight=0.5) -> (energy, n_bad, first_bad)``: P2 u,
``ue`` (ne, 30), ``pe`` (ne, 10), ``rpos`` (ne, 40), ``jpos`` (ne, 40, 40); ``degree`` the
quadrature degree (2 or 5, ``kernels.quadrature.tet_rule``); ``fold`` (ne, 6) int64 or
None: the rows of the midside node of local edge k are added, times ``fold_weight``, to
the rows of local vertex ``fold[e, k]`` (if >= 0), as ``kernels.loops_p2``.

Both return the total energy (``+inf`` if any cell is bad), the number of bad cells
(det F <= 0 at a quadrature point, polar iteration not converged, non-finite values,
inverted/degenerate reference tet) and the first bad cell (-1 if none).

``energy_cells_tet(xe, ue, pe, kind, prow, params, H0)`` and
``energy_cells_tet_p2(xe, ue, pe, kind, prow, params, H0, degree=5)``
-> (energy, n_bad, first_bad): energy only (line searches).

Mesh motion (extension air)
---------------------------
``assemble_motion_cells_tet(xe, ue, p_exp, rpos12, jpos12, res, jac, want_jac) -> n_bad``
(ue (ne, 12)) and ``assemble_motion_cells_tet_p2(xe, ue, p_exp, rpos30, jpos30, res, jac,
want_jac) -> n_bad`` (ue (ne, 30)): res += K_e u_e, jac += K_e with K_e the 3D form of the
2D motion element: |T|^(-p) ∫_T (λ div ⊗ div + μ (∇ᵀ + δ ∇·∇)) dX, μ = λ = 1, |T| the
reference volume.

Mass
----
``assemble_mass_cells_tet(xe, rho, m_ref, jpos, jac) -> n_bad`` (``kernels.mass_tet``):
jac[jpos[e, 3a+c, 3b+c]] += rho[e] |det_e| m_ref[a, b]; ``m_ref = mass_reference_tet(u_degree)``
(4, 4) or (10, 10); ``jpos`` (ne, 12, 12) or (ne, 30, 30).

Fields
------
``cell_fields_tet(xe, ue, pe, kind, prow, params, H0)`` and ``cell_fields_tet_p2(...)``
-> (F (ne, 3, 3), J (ne,), E (ne, 3, 3), H (ne, 3), B (ne, 3), status (ne,) int32) at the
centroid: F, J = det F, Green-Lagrange E, H = H0 - F^-T ∇ψ, B̄ = H̄ + M̄ with
M = χ0 H + R m0 / J in the beam.
``min_J_tet_p2(xe, ue, degree=5) -> (ne,)``: smallest det F over the quadrature points.
"""
import numpy as np
from numba import njit

from .constants import OK
from .element_tet import (N_DOF_TET, N_DOF_TET_P2, N_U_TET, N_U_TET_P2, QUAD_DEGREE_TET,
                          QUAD_DEGREE_TET_P2, energy_cell_tet, fields_cell_tet, fold_midside_rows_tet,
                          make_scratch_tet, min_J_cell_tet_p2, motion_cell_tet, select_rule_tet)
from .mass_tet import assemble_mass_cells_tet  # noqa: F401  (part of this module's contract)
from .scatter import loop_result, note_bad, scatter_add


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
        if st != OK:
            n_bad, first_bad = note_bad(e, n_bad, first_bad)
            continue
        energy += ee
        if store:
            if fold is not None:
                fold_midside_rows_tet(re, Ke, fold[e], fold_weight, want_jac)
            scatter_add(e, re, Ke, rpos, jpos, res, jac, want_jac)
    return loop_result(energy, n_bad, first_bad)


@njit(cache=True)
def assemble_energy_cells_tet(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac):
    """P1-u tets; see the module docstring."""
    return _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac,
                     QUAD_DEGREE_TET, False, None, 0.0, True)


@njit(cache=True)
def assemble_energy_cells_tet_p2(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac,
                                 degree=QUAD_DEGREE_TET_P2, fold=None, fold_weight=0.5):
    """P2-u tets; see the module docstring."""
    return _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac,
                     degree, True, fold, fold_weight, True)


@njit(cache=True)
def energy_cells_tet(xe, ue, pe, kind, prow, params, H0):
    """Energy only (P1 u): (energy, n_bad, first_bad)."""
    dummy = np.empty((1, 1), dtype=np.int64)
    return _assemble(xe, ue, pe, kind, prow, params, H0, dummy, np.empty((1, 1, 1), dtype=np.int64),
                     np.empty(1), np.empty(1), False, QUAD_DEGREE_TET, False, None, 0.0, False)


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
    for e in range(ne):
        st = motion_cell_tet(xe[e], ue[e], p_exp, p2u, re, Ke, G, dN)
        if st != OK:
            n_bad += 1
            continue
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
    return F, J, E, Hf, B, status


@njit(cache=True)
def cell_fields_tet(xe, ue, pe, kind, prow, params, H0):
    """Centroid fields per P1-u tet: (F, J, E, H, B, status)."""
    return _fields(xe, ue, pe, kind, prow, params, H0, False)


@njit(cache=True)
def cell_fields_tet_p2(xe, ue, pe, kind, prow, params, H0):
    """Centroid fields per P2-u tet: (F, J, E, H, B, status)."""
    return _fields(xe, ue, pe, kind, prow, params, H0, True)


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
