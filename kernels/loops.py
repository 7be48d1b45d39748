"""Batched element loops: one compiled call per assembly, no Python per element.

Single-threaded (MPI ranks are the parallelism), ``@njit(cache=True)``. The contract
the assembly layer relies on:

``assemble_energy_cells(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac)
-> (energy, n_bad, first_bad)``

- ``xe`` (ne, 3, 2) float64 reference vertices (dimensionless, counter-clockwise);
  ``ue`` (ne, 6) displacement dofs (ux0, uz0, ux1, uz1, ux2, uz2); ``pe`` (ne, 6)
  potential dofs (P2 order of ``kernels.basis``);
- ``kind`` (ne,) int32: 0 beam, 1 air (magnetic only), 2 air paper (A W + magnetic);
- ``prow`` (ne,) int32: the row of ``params`` of each cell;
- ``params`` (n_rows, N_PARAMS) float64, rows ``[kappa, chi0, Mr_x, gamma, A, Mr_z, G_ratio]``
  (``kernels.constants``): a table of materials and remanence vectors (one row per distinct
  combination; the paper's case has one row);
- ``H0`` (2,) float64;
- ``rpos`` (ne, 12) int64: position in ``res`` of each element row (-1 drops it);
  ``jpos`` (ne, 12, 12) int64: position in ``jac`` (CSR data) of each (row, col) (-1 drops);
- ``res`` (n,), ``jac`` (nnz,) float64: contributions are ADDED (the caller zeroes);
- ``want_jac``: the Jacobian is neither computed nor touched when False.
- returns the total energy of the cells (``+inf`` if any cell is bad), the number of
  bad cells (J2 <= 0, λ solve failure, non-finite values, bad reference geometry)
  and the index of the first bad cell (-1 if none). Bad cells add nothing to
  ``res``/``jac``.

``assemble_motion_cells(xe, ue, p_exp, rpos6, jpos6, res, jac, want_jac) -> n_bad``:
mesh-motion element (``kernels.element.motion_cell``), 6 u-dofs, ``rpos6`` (ne, 6),
``jpos6`` (ne, 6, 6).

``energy_cells(xe, ue, pe, kind, prow, params, H0) -> (energy, n_bad, first_bad)``: energy
only (cheap line-search evaluations; the residual is computed but not stored).

``cell_fields(xe, ue, pe, kind, prow, params, H0) -> (F, lam, J2, E, H, B, status)``:
centroid fields per cell, shapes (ne, 2, 2), (ne,), (ne,), (ne, 2, 2), (ne, 2),
(ne, 2), (ne,) int32 (see ``kernels.element.fields_cell``).
"""
import numpy as np
from numba import njit

from .constants import OK
from .element import energy_cell, fields_cell, make_scratch, motion_cell
from .scatter import loop_result, note_bad, scatter_add


@njit(cache=True)
def assemble_energy_cells(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac):
    """See the module docstring."""
    ne = xe.shape[0]
    V, G, H, dW, d2W, x, dN, m0, s, rF, KFF, KFp, T = make_scratch()
    re = np.empty(12)
    Ke = np.empty((12, 12))
    energy = 0.0
    n_bad = 0
    first_bad = -1
    for e in range(ne):
        ee, st = energy_cell(xe[e], ue[e], pe[e], kind[e], params[prow[e]], H0, want_jac, re, Ke,
                             V, G, H, dW, d2W, x, dN, m0, s, rF, KFF, KFp, T)
        if st == OK:
            tot = 0.0
            for i in range(12):
                tot += re[i]
            if not np.isfinite(tot):
                st = 3
        if st != OK:
            n_bad, first_bad = note_bad(e, n_bad, first_bad)
            continue
        energy += ee
        scatter_add(e, re, Ke, rpos, jpos, res, jac, want_jac)
    return loop_result(energy, n_bad, first_bad)


@njit(cache=True)
def energy_cells(xe, ue, pe, kind, prow, params, H0):
    """Energy only: (energy, n_bad, first_bad), energy = +inf if a cell is bad."""
    ne = xe.shape[0]
    V, G, H, dW, d2W, x, dN, m0, s, rF, KFF, KFp, T = make_scratch()
    re = np.empty(12)
    Ke = np.empty((1, 1))
    energy = 0.0
    n_bad = 0
    first_bad = -1
    for e in range(ne):
        ee, st = energy_cell(xe[e], ue[e], pe[e], kind[e], params[prow[e]], H0, False, re, Ke,
                             V, G, H, dW, d2W, x, dN, m0, s, rF, KFF, KFp, T)
        if st != OK:
            n_bad, first_bad = note_bad(e, n_bad, first_bad)
            continue
        energy += ee
    return loop_result(energy, n_bad, first_bad)


@njit(cache=True)
def assemble_motion_cells(xe, ue, p_exp, rpos6, jpos6, res, jac, want_jac):
    """Mesh-motion rows: res[rpos6] += K_e u_e, jac[jpos6] += K_e. Returns n_bad."""
    ne = xe.shape[0]
    re = np.empty(6)
    Ke = np.empty((6, 6))
    dN = np.empty((3, 2))
    n_bad = 0
    for e in range(ne):
        st = motion_cell(xe[e], ue[e], p_exp, want_jac, re, Ke, dN)
        if st != OK:
            n_bad += 1
            continue
        scatter_add(e, re, Ke, rpos6, jpos6, res, jac, want_jac)
    return n_bad


@njit(cache=True)
def cell_fields(xe, ue, pe, kind, prow, params, H0):
    """Centroid fields per cell: (F, lam, J2, E, H, B, status)."""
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
    return F, lam, J2, E, Hf, B, status
