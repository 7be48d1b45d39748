"""Kelvin image cells of the exact 2D far field (kind ``IMAGE``), dimensionless.

The exterior of the circle |x| = R, where u = 0 and F = I, maps onto the image disc by the
inversion x -> R² x / |x|²; the Dirichlet integral is invariant under it (conformal), so the
exterior's field energy beyond the uniform H0 is -1/2 ∫_image |∇ψ|² plus a linear term on the
circle (docs/far-field.md has the derivation):

    U_ext[ψ] = - ∮_circle ψ H0·n ds - 1/2 ∫_image |∇ψ|²,   n the outward normal of the circle.

An image cell has the 6 P2 ψ dofs of ``kernels.basis`` (no displacement, no H0 in the cell);
``on_circle`` (3,) flags its local edges (0,1), (1,2), (2,0) that lie on the circle, whose
outward normal is that of the image cell (both discs lie inside the circle). The P2 ψ
restricted to an edge is quadratic: Simpson's rule integrates it exactly.
"""
import math

import numpy as np
from numba import njit

from .constants import BAD_GEOMETRY, OK
from .element import P2_M00, P2_M01S, P2_M11, geometry
from .scatter import check_cell, loop_result, scatter_add

_EDGE_NODES = ((0, 1, 3), (1, 2, 4), (2, 0, 5))   # (vertex a, vertex b, midpoint) per local edge


@njit(cache=True)
def laplace_cell(xe, Ke):
    """Ke (6, 6) = ∫_T ∇N_a·∇N_b of the P2 basis on the affine triangle xe; returns status."""
    det, G00, G01, G10, G11 = geometry(xe)
    if not (det > 0.0 and math.isfinite(det)):
        return BAD_GEOMETRY
    # ∇N = Gᵀ ∇̂N: |∇N|-products from the reference moments, A = G Gᵀ
    a00 = G00 * G00 + G01 * G01
    a01 = G00 * G10 + G01 * G11
    a11 = G10 * G10 + G11 * G11
    for i in range(6):
        for j in range(6):
            Ke[i, j] = det * (a00 * P2_M00[i, j] + a01 * P2_M01S[i, j] + a11 * P2_M11[i, j])
    return OK


@njit(cache=True)
def circle_edge_load(xe, on_circle, H0, be):
    """be (6,) = ∂/∂ψ of -∮ ψ H0·n ds over the cell's edges k with ``on_circle[k] != 0``
    (local edges (0,1), (1,2), (2,0); n the cell's outward normal)."""
    for i in range(6):
        be[i] = 0.0
    for k in range(3):
        if on_circle[k] == 0:
            continue
        a, b, m = _EDGE_NODES[k]
        # outward normal times length of a counter-clockwise cell's edge a->b: (t_z, -t_x)
        tx = xe[b, 0] - xe[a, 0]
        tz = xe[b, 1] - xe[a, 1]
        flux = H0[0] * tz - H0[1] * tx
        be[a] -= flux / 6.0
        be[b] -= flux / 6.0
        be[m] -= flux * 2.0 / 3.0


@njit(cache=True)
def image_cell(xe, pe, on_circle, H0, want_jac, re, Ke, be):
    """Energy -1/2 ψᵀKψ + b·ψ of one image cell, residual re (6,), Jacobian Ke (6, 6) = -K.

    Returns (energy, status)."""
    st = laplace_cell(xe, Ke)
    if st != OK:
        return np.nan, st
    circle_edge_load(xe, on_circle, H0, be)
    energy = 0.0
    for i in range(6):
        ki = 0.0
        for j in range(6):
            ki += Ke[i, j] * pe[j]
        re[i] = be[i] - ki
        energy += pe[i] * (be[i] - 0.5 * ki)
    if want_jac:
        for i in range(6):
            for j in range(6):
                Ke[i, j] = -Ke[i, j]
    return energy, OK


@njit(cache=True)
def assemble_image_cells(xe, pe, on_circle, H0, rpos, jpos, res, jac, want_jac):
    """Image cells (see ``image_cell``) added into res / jac at rpos (ne, 6) / jpos (ne, 6, 6)
    (-1 drops); returns (energy, n_bad, first_bad) like the families' ``assemble`` loops (``kernels.families``)."""
    re = np.empty(6)
    Ke = np.empty((6, 6))
    be = np.empty(6)
    energy = 0.0
    n_bad = 0
    first_bad = -1
    for e in range(xe.shape[0]):
        ee, st = image_cell(xe[e], pe[e], on_circle[e], H0, want_jac, re, Ke, be)
        good, n_bad, first_bad = check_cell(e, st, re, n_bad, first_bad)
        if not good:
            continue
        energy += ee
        scatter_add(e, re, Ke, rpos, jpos, res, jac, want_jac)
    return loop_result(energy, n_bad, first_bad)


@njit(cache=True)
def image_energy(xe, pe, on_circle, H0):
    """Energy of the image cells only: (energy, n_bad, first_bad)."""
    rpos = np.full((xe.shape[0], 6), -1, dtype=np.int64)
    return assemble_image_cells(xe, pe, on_circle, H0, rpos, np.empty((0, 6, 6), dtype=np.int64),
                                np.empty(0), np.empty(0), False)
