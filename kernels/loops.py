"""Batched loops of the family "tri-P1" (``kernels.families``: the loops' contract): affine
triangles, P1 displacement, P2 potential (cells of ``kernels.element``).

- ``xe`` (ne, 3, 2) reference vertices (dimensionless, counter-clockwise); ``ue`` (ne, 6)
  displacement dofs (ux0, uz0, ux1, uz1, ux2, uz2); ``pe`` (ne, 6) potential dofs (P2 order of
  ``kernels.basis``); ``H0`` (2,);
- energy cells: 12 dofs, ``rpos`` (ne, 12), ``jpos`` (ne, 12, 12); the cell integrates exactly
  with the moments of the P2 gradients, without a rule: ``degree`` is ignored (``QUAD_DEGREE``
  is the degree of the equivalent exact rule), and so is ``fold`` (no midside nodes);
- motion cells (``kernels.element.motion_cell``): 6 u-dofs, ``rpos6`` (ne, 6), ``jpos6`` (ne, 6, 6);
- bad cells: J2 <= 0, λ solve failure, non-finite values, bad reference geometry;
- ``min_J2_cells``: det F per cell, the same arithmetic as the energy cell's J2 (so
  ``min_J2_cells > 0`` is exactly its J2 admissibility).
"""
import math

import numpy as np
from numba import njit

from .element import (deformation_gradient, energy_cell, fields_cell, geometry, make_scratch,
                      motion_cell, p1_gradients)
from .quadrature import DEFAULT_DEGREE
from .scatter import CellFields, check_cell, loop_result, scatter_add

QUAD_DEGREE = DEFAULT_DEGREE     # the equivalent exact rule (the cells use exact moments)
N_U = 6
N_DOF = 12


@njit(cache=True)
def _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac, store):
    ne = xe.shape[0]
    scratch = make_scratch()
    re = np.empty(N_DOF)
    Ke = np.empty((N_DOF, N_DOF)) if want_jac else np.empty((1, 1))
    energy = 0.0
    n_bad = 0
    first_bad = -1
    for e in range(ne):
        ee, st = energy_cell(xe[e], ue[e], pe[e], kind[e], params[prow[e]], H0, want_jac, re, Ke, scratch)
        good, n_bad, first_bad = check_cell(e, st, re, n_bad, first_bad)
        if not good:
            continue
        energy += ee
        if store:
            scatter_add(e, re, Ke, rpos, jpos, res, jac, want_jac)
    return loop_result(energy, n_bad, first_bad)


@njit(cache=True)
def assemble_energy_cells(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac,
                          degree=QUAD_DEGREE, fold=None, fold_weight=0.5):
    """Energy, residual and (``want_jac``) Jacobian: (energy, n_bad, first_bad)."""
    return _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac, True)


@njit(cache=True)
def energy_cells(xe, ue, pe, kind, prow, params, H0, degree=QUAD_DEGREE):
    """Energy only: (energy, n_bad, first_bad)."""
    return _assemble(xe, ue, pe, kind, prow, params, H0, np.empty((1, 1), dtype=np.int64),
                     np.empty((1, 1, 1), dtype=np.int64), np.empty(1), np.empty(1), False, False)


@njit(cache=True)
def assemble_motion_cells(xe, ue, p_exp, rpos6, jpos6, res, jac, want_jac):
    """Mesh-motion rows: res[rpos6] += K_e u_e, jac[jpos6] += K_e. Returns n_bad."""
    ne = xe.shape[0]
    re = np.empty(N_U)
    Ke = np.empty((N_U, N_U))
    dN = np.empty((3, 2))
    n_bad = 0
    first_bad = -1
    for e in range(ne):
        st = motion_cell(xe[e], ue[e], p_exp, want_jac, re, Ke, dN)
        good, n_bad, first_bad = check_cell(e, st, re, n_bad, first_bad)
        if good:
            scatter_add(e, re, Ke, rpos6, jpos6, res, jac, want_jac)
    return n_bad


@njit(cache=True)
def cell_fields(xe, ue, pe, kind, prow, params, H0):
    """Centroid fields per cell (``kernels.element.fields_cell``): ``CellFields``, J the in-plane J2."""
    ne = xe.shape[0]
    F = np.empty((ne, 2, 2))
    E = np.empty((ne, 2, 2))
    Hf = np.empty((ne, 2))
    B = np.empty((ne, 2))
    lam = np.empty(ne)
    J2 = np.empty(ne)
    status = np.empty(ne, dtype=np.int32)
    for e in range(ne):
        lam[e], J2[e], status[e] = fields_cell(xe[e], ue[e], pe[e], kind[e], params[prow[e]], H0,
                                               F[e], E[e], Hf[e], B[e])
    return CellFields(F, J2, lam, E, Hf, B, status)


@njit(cache=True)
def min_J2_cells(xe, ue, degree=QUAD_DEGREE):
    """det F per cell, (ne,); NaN for an inverted or degenerate reference cell."""
    ne = xe.shape[0]
    dN = np.empty((3, 2))
    x = np.empty(4)
    out = np.empty(ne)
    for e in range(ne):
        det, G00, G01, G10, G11 = geometry(xe[e])
        if not (det > 0.0 and math.isfinite(det)):
            out[e] = np.nan
            continue
        p1_gradients(G00, G01, G10, G11, dN)
        deformation_gradient(ue[e], dN, x)
        out[e] = x[0] * x[3] - x[1] * x[2]
    return out
