"""Batched loops of the family "tri-P2" (``kernels.families``: the loops' contract): affine
triangles, P2 displacement, P2 potential (cells of ``kernels.element_p2``).

- ``xe`` (ne, 3, 2) reference vertices (counter-clockwise, straight-sided); ``ue`` (ne, 12)
  displacement dofs (ux0, uz0, …, ux5, uz5) at the P2 nodes (vertices, then midpoints of the
  edges (0, 1), (1, 2), (2, 0)); ``pe`` (ne, 6) potential dofs; ``H0`` (2,);
- energy cells: 18 dofs (12 u then 6 ψ), ``rpos`` (ne, 18), ``jpos`` (ne, 18, 18); ``degree``
  the quadrature degree (4 — the 6-point default — or 6, the 12-point rule; see
  ``kernels.element_p2``); ``fold`` (ne, 3) int64 or None: before scattering, the rows of the
  midside node of local edge k are added, times ``fold_weight``, to the rows of local vertex
  ``fold[e, k]`` (if >= 0; ``maepetsc.fem.spaces.traction_fold``);
- motion cells (``motion_cell_p2``): 12 u-dofs, ``rpos12`` (ne, 12), ``jpos12`` (ne, 12, 12);
- bad cells: det F <= 0 at any quadrature point, λ solve failure, non-finite values, bad
  reference geometry;
- ``min_J2_p2``: the smallest det F over the quadrature points of each cell (the points where
  the energy is evaluated, so ``min_J2_p2 > 0`` is exactly the J2 admissibility of the energy
  cells of the same degree); NaN for an inverted reference cell or non-finite dofs. det F is
  quadratic in the cell: it can be smaller between the points.
"""
import numpy as np
from numba import njit

from .element_p2 import (N_DOF, N_U, QUAD_DEGREE_P2, energy_cell_p2, fields_cell_p2,
                         fold_midside_rows, make_scratch_p2, min_J2_cell_p2, motion_cell_p2, select_rule)
from .scatter import CellFields, check_cell, loop_result, scatter_add


@njit(cache=True)
def _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac, degree, fold, fold_weight,
              store):
    ne = xe.shape[0]
    qw, qdN = select_rule(degree)
    scratch = make_scratch_p2()
    re = np.empty(N_DOF)
    Ke = np.empty((N_DOF, N_DOF)) if want_jac else np.empty((1, 1))
    energy = 0.0
    n_bad = 0
    first_bad = -1
    for e in range(ne):
        ee, st = energy_cell_p2(xe[e], ue[e], pe[e], kind[e], params[prow[e]], H0, want_jac, qw, qdN,
                                re, Ke, scratch)
        good, n_bad, first_bad = check_cell(e, st, re, n_bad, first_bad)
        if not good:
            continue
        energy += ee
        if store:
            if fold is not None:
                fold_midside_rows(re, Ke, fold[e], fold_weight, want_jac)
            scatter_add(e, re, Ke, rpos, jpos, res, jac, want_jac)
    return loop_result(energy, n_bad, first_bad)


@njit(cache=True)
def assemble_energy_cells_p2(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac,
                             degree=QUAD_DEGREE_P2, fold=None, fold_weight=0.5):
    """Energy, residual and (``want_jac``) Jacobian: (energy, n_bad, first_bad)."""
    return _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac, degree, fold,
                     fold_weight, True)


@njit(cache=True)
def energy_cells_p2(xe, ue, pe, kind, prow, params, H0, degree=QUAD_DEGREE_P2):
    """Energy only: (energy, n_bad, first_bad)."""
    return _assemble(xe, ue, pe, kind, prow, params, H0, np.empty((1, 1), dtype=np.int64),
                     np.empty((1, 1, 1), dtype=np.int64), np.empty(1), np.empty(1), False, degree, None, 0.0,
                     False)


@njit(cache=True)
def assemble_motion_cells_p2(xe, ue, p_exp, rpos12, jpos12, res, jac, want_jac):
    """P2 mesh-motion rows: res[rpos12] += K_e u_e, jac[jpos12] += K_e. Returns n_bad."""
    ne = xe.shape[0]
    re = np.empty(N_U)
    Ke = np.empty((N_U, N_U))
    dN = np.empty((6, 2))
    n_bad = 0
    first_bad = -1
    for e in range(ne):
        st = motion_cell_p2(xe[e], ue[e], p_exp, want_jac, re, Ke, dN)
        good, n_bad, first_bad = check_cell(e, st, re, n_bad, first_bad)
        if good:
            scatter_add(e, re, Ke, rpos12, jpos12, res, jac, want_jac)
    return n_bad


@njit(cache=True)
def cell_fields_p2(xe, ue, pe, kind, prow, params, H0):
    """Centroid fields per P2 cell (``kernels.element_p2.fields_cell_p2``): ``CellFields``."""
    ne = xe.shape[0]
    F = np.empty((ne, 2, 2))
    E = np.empty((ne, 2, 2))
    Hf = np.empty((ne, 2))
    B = np.empty((ne, 2))
    lam = np.empty(ne)
    J2 = np.empty(ne)
    status = np.empty(ne, dtype=np.int32)
    for e in range(ne):
        lam[e], J2[e], status[e] = fields_cell_p2(xe[e], ue[e], pe[e], kind[e], params[prow[e]], H0,
                                                  F[e], E[e], Hf[e], B[e])
    return CellFields(F, J2, lam, E, Hf, B, status)


@njit(cache=True)
def min_J2_p2(xe, ue, degree=QUAD_DEGREE_P2):
    """Smallest det F over the quadrature points of each cell, (ne,)."""
    ne = xe.shape[0]
    qw, qdN = select_rule(degree)
    dN = np.empty((6, 2))
    out = np.empty(ne)
    for e in range(ne):
        out[e] = min_J2_cell_p2(xe[e], ue[e], qdN, dN)
    return out
