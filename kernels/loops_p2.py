"""Batched element loops of the P2-displacement / P2-potential cells (``kernels.element_p2``).

Same contract as ``kernels.loops`` (single-threaded, ``@njit(cache=True)``, one
compiled call per assembly, contributions ADDED to ``res``/``jac``, -1 in a position
array drops that entry, bad cells add nothing), with 18-dof energy cells and 12-dof
motion cells:

``assemble_energy_cells_p2(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac,
degree=4) -> (energy, n_bad, first_bad)``

- ``xe`` (ne, 3, 2) float64 reference vertices (counter-clockwise, straight-sided);
  ``ue`` (ne, 12) displacement dofs (ux0, uz0, …, ux5, uz5) at the P2 nodes (vertices,
  then midpoints of the edges (0, 1), (1, 2), (2, 0)); ``pe`` (ne, 6) potential dofs;
- ``kind`` (ne,) int32, ``prow`` (ne,) int32, ``params`` (n_rows, N_PARAMS), ``H0`` (2,) as for P1;
- ``rpos`` (ne, 18) int64, ``jpos`` (ne, 18, 18) int64: element order 12 u then 6 ψ;
- ``degree``: quadrature degree (4 — the 6-point default — or 6, the 12-point rule;
  see ``kernels.element_p2``);
- ``fold`` (ne, 3) int64 or None, ``fold_weight``: before scattering, the rows of the
  midside node of local edge k are added, times ``fold_weight``, to the rows of local vertex
  ``fold[e, k]`` (if >= 0; ``maepetsc.fem.spaces.traction_fold``);
- returns the total energy (``+inf`` if any cell is bad), the number of bad cells
  (det F <= 0 at any quadrature point, λ solve failure, non-finite values, bad
  reference geometry) and the index of the first one (-1 if none).

``energy_cells_p2(xe, ue, pe, kind, prow, params, H0, degree=4) -> (energy, n_bad, first_bad)``.

``assemble_motion_cells_p2(xe, ue, p_exp, rpos12, jpos12, res, jac, want_jac) -> n_bad``:
P2 mesh motion (``motion_cell_p2``), ``ue`` (ne, 12), ``rpos12`` (ne, 12),
``jpos12`` (ne, 12, 12).

``cell_fields_p2(xe, ue, pe, kind, prow, params, H0) -> (F, lam, J2, E, H, B, status)``: centroid
fields, shapes as ``kernels.loops.cell_fields``.

``min_J2_p2(xe, ue, degree=4) -> (ne,)``: the smallest det F over the quadrature points
of each cell (the points where the energy is evaluated, so ``min_J2_p2 > 0`` is exactly
the J2 admissibility of ``assemble_energy_cells_p2`` with the same degree); NaN for an
inverted reference cell or non-finite dofs. det F is quadratic in the cell: it can be
smaller between the points.
"""
import numpy as np
from numba import njit

from .constants import OK
from .element_p2 import (N_DOF, N_U, QUAD_DEGREE_P2, energy_cell_p2, fields_cell_p2,
                         fold_midside_rows, make_scratch_p2, min_J2_cell_p2, motion_cell_p2, select_rule)
from .scatter import loop_result, note_bad, scatter_add


@njit(cache=True)
def assemble_energy_cells_p2(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac,
                             degree=QUAD_DEGREE_P2, fold=None, fold_weight=0.5):
    """See the module docstring."""
    ne = xe.shape[0]
    qw, qdN = select_rule(degree)
    V, G, H, dW, d2W, x, g, dN, m0, y, hy, T = make_scratch_p2()
    re = np.empty(N_DOF)
    Ke = np.empty((N_DOF, N_DOF))
    energy = 0.0
    n_bad = 0
    first_bad = -1
    for e in range(ne):
        ee, st = energy_cell_p2(xe[e], ue[e], pe[e], kind[e], params[prow[e]], H0, want_jac, qw, qdN,
                                re, Ke, V, G, H, dW, d2W, x, g, dN, m0, y, hy, T)
        if st != OK:
            n_bad, first_bad = note_bad(e, n_bad, first_bad)
            continue
        energy += ee
        if fold is not None:
            fold_midside_rows(re, Ke, fold[e], fold_weight, want_jac)
        scatter_add(e, re, Ke, rpos, jpos, res, jac, want_jac)
    return loop_result(energy, n_bad, first_bad)


@njit(cache=True)
def energy_cells_p2(xe, ue, pe, kind, prow, params, H0, degree=QUAD_DEGREE_P2):
    """Energy only: (energy, n_bad, first_bad), energy = +inf if a cell is bad."""
    ne = xe.shape[0]
    qw, qdN = select_rule(degree)
    V, G, H, dW, d2W, x, g, dN, m0, y, hy, T = make_scratch_p2()
    re = np.empty(N_DOF)
    Ke = np.empty((1, 1))
    energy = 0.0
    n_bad = 0
    first_bad = -1
    for e in range(ne):
        ee, st = energy_cell_p2(xe[e], ue[e], pe[e], kind[e], params[prow[e]], H0, False, qw, qdN,
                                re, Ke, V, G, H, dW, d2W, x, g, dN, m0, y, hy, T)
        if st != OK:
            n_bad, first_bad = note_bad(e, n_bad, first_bad)
            continue
        energy += ee
    return loop_result(energy, n_bad, first_bad)


@njit(cache=True)
def assemble_motion_cells_p2(xe, ue, p_exp, rpos12, jpos12, res, jac, want_jac):
    """P2 mesh-motion rows: res[rpos12] += K_e u_e, jac[jpos12] += K_e. Returns n_bad."""
    ne = xe.shape[0]
    re = np.empty(N_U)
    Ke = np.empty((N_U, N_U))
    dN = np.empty((6, 2))
    n_bad = 0
    for e in range(ne):
        st = motion_cell_p2(xe[e], ue[e], p_exp, want_jac, re, Ke, dN)
        if st != OK:
            n_bad += 1
            continue
        scatter_add(e, re, Ke, rpos12, jpos12, res, jac, want_jac)
    return n_bad


@njit(cache=True)
def cell_fields_p2(xe, ue, pe, kind, prow, params, H0):
    """Centroid fields per P2 cell: (F, lam, J2, E, H, B, status)."""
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
    return F, lam, J2, E, Hf, B, status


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
