"""Element kernels: affine triangle, P2 displacement, P2 potential (dimensionless).

Element vector order (18): ``(ux0, uz0, ux1, uz1, …, ux5, uz5, ψ0, …, ψ5)`` — 12 u-dofs
then 6 ψ-dofs, both in the P2 node order of ``kernels.basis`` (vertices 0, 1, 2, then the
midpoints of the edges (0, 1), (1, 2), (2, 0)). The geometry is affine (straight sides)
from the 3 vertex coordinates ``xe`` (3, 2). The residual is the gradient of the cell
energy and the Jacobian its Hessian (for the air-extension model the mesh-motion rows
come from ``motion_cell_p2`` instead), exactly as in ``kernels.element``.

Quadrature (``energy_cell_p2``)
-------------------------------
F = I + ∇u is linear in the cell, so the plane-stress λ, the condensed elastic tangent
and the magnetic coefficients α(F), β(F), Γ(F) (``kernels.constitutive``) are evaluated
at every quadrature point. The integrand is not polynomial: J^(-2/3) and λ(F) in W,
1/J2 in Γ = -c CᵀC/J2, R(F) = F/tr U in the remanence term. Its polynomial parts are
at most of degree 4 in the reference coordinates: J2 |H0|² and H0·cof(F)∇ψ are
quadratic (J2 and cof F·∇ψ are products of two linear factors), the gravity term
γ u_z is quadratic, and the numerator |cof(F)∇ψ|² of the Γ term is of degree 4; the
elastic energy of a small strain ε is quadratic in ε, i.e. of degree 2. The default
rule is therefore the degree-4 6-point rule (``QUAD_DEGREE_P2``): it integrates every
such part exactly (and the whole cell exactly when F is constant: that is the P1
consistency test), and for the smooth remaining factors its error on a cell is bounded
by C h^5 |T| times fifth derivatives of the density, i.e. O(h^5) summed over a mesh
(measured: O(h^6), the odd term cancels), below the O(h^4) energy error of a P2
discretisation (a rule exact for degree 2k - 2 = 2 would already keep the optimal
O(h^2) H¹ rate, Ciarlet–Raviart). The degree is a parameter (2, 4 or 6; the 12-point
degree-6 rule is in ``kernels.quadrature``). Measured (``maepetsc.bench.kernels_p2.
quadrature_sensitivity``, test ``test_quadrature_degree_effect``): total beam energy of
a pure-bending P2 state of [0, 2] × [-¼, ¼] (units of 2a), against a composite
degree-6 reference: bending radius 3 (strain up to 8%): degree-4 relative error
1.4e-7 / 2.2e-9 / 3.4e-11 at h = 0.25 / 0.125 / 0.0625, degree 6 4e-11 / 2e-13 / 2e-15;
radius 1 (strain 25%): degree 4 9.5e-6 / 1.7e-7 / 2.7e-9. The P2 discretisation
changes the same energy by 4.6e-5 (radius 3, h 0.25 -> 0.125), ~300× the degree-4
quadrature error.

Gravity γ ∫ u_z uses the exact P2 moments ∫ N_vertex = 0, ∫ N_edge = |T|/3.

Mesh motion (``motion_cell_p2``): the P1 operator of ``kernels.element.motion_cell``
with P2 shape functions, K_e = |T|^(-p) ∫ (λ div ⊗ div + μ 2 sym-grad) (μ = λ = 1),
i.e. |T|^(1-p) times the standard element matrix divided by |T|; the integrand is a
product of two linear gradients, so the degree-2 rule integrates it exactly.
"""
import math

import numpy as np
from numba import njit

from .basis import p2_grads
from .constants import (BAD_GEOMETRY, BEAM, NONPOSITIVE_J2, NOT_FINITE, OK, P_CHI0,
                        P_GAMMA, P_MR, P_MRZ, checked_row)
from .constitutive import (JA, JB0, JB1, JG00, JG01, JG11, N_JETS, elastic_point_row,
                           kind_coefficients, magnetic_coefficients, polar_rotation,
                           solve_lambda_row)
from .element import MOTION_LAMBDA, MOTION_MU, geometry
from .quadrature import triangle_rule

QUAD_DEGREE_P2 = 4          # default rule of the energy cells (6 points)
MOTION_DEGREE_P2 = 2        # exact for the motion element
N_U = 12
N_DOF = 18


def _rule_tables(degree):
    pts, w = triangle_rule(degree)
    return np.ascontiguousarray(w), np.ascontiguousarray(p2_grads(pts))


# weights (nq,) and reference P2 gradients (nq, 2, 6) of the available rules
Q2_W, Q2_DN = _rule_tables(2)
Q4_W, Q4_DN = _rule_tables(4)
Q6_W, Q6_DN = _rule_tables(6)
P2_GRAD_CENTROID = np.ascontiguousarray(p2_grads(np.array([[1.0 / 3.0, 1.0 / 3.0]]))[0])  # (2, 6)
# column c of the point-to-dof map: node and first row (in (F11, F12, F21, F22, g1, g2))
DOF_NODE = np.array([0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 5, 5, 0, 1, 2, 3, 4, 5], dtype=np.int64)
DOF_ROW0 = np.array([0, 2] * 6 + [4] * 6, dtype=np.int64)


def rule_p2(degree=QUAD_DEGREE_P2):
    """(weights (nq,), reference P2 gradients (nq, 2, 6)) of the rule of a degree (Python)."""
    if degree <= 2:
        return Q2_W, Q2_DN
    if degree <= 4:
        return Q4_W, Q4_DN
    if degree <= 6:
        return Q6_W, Q6_DN
    raise ValueError(f"rule_p2: degree={degree!r} not available (2, 4 or 6)")


@njit(cache=True)
def select_rule(degree):
    """Compiled ``rule_p2``: the tables are compile-time constants (degree 6 if > 4)."""
    if degree <= 2:
        return Q2_W, Q2_DN
    if degree <= 4:
        return Q4_W, Q4_DN
    return Q6_W, Q6_DN


@njit(cache=True)
def physical_grads(G00, G01, G10, G11, dref, q, dN):
    """dN (6, 2) = physical P2 gradients at point q of the reference table dref (nq, 2, 6)."""
    for a in range(6):
        d0 = dref[q, 0, a]
        d1 = dref[q, 1, a]
        dN[a, 0] = G00 * d0 + G10 * d1
        dN[a, 1] = G01 * d0 + G11 * d1


@njit(cache=True)
def point_fields(ue, pe, dN, x, g):
    """x = F flattened at a point (F = I + Σ_a u_a ⊗ ∇N_a), g = ∇ψ there."""
    for i in range(2):
        for J in range(2):
            v = 1.0 if i == J else 0.0
            for a in range(6):
                v += ue[2 * a + i] * dN[a, J]
            x[2 * i + J] = v
    g0 = 0.0
    g1 = 0.0
    for a in range(6):
        g0 += pe[a] * dN[a, 0]
        g1 += pe[a] * dN[a, 1]
    g[0] = g0
    g[1] = g1


@njit(cache=True)
def make_scratch_p2():
    """Work arrays of ``energy_cell_p2`` (allocate once per batched call), as a tuple."""
    V = np.empty(N_JETS)
    G = np.empty((N_JETS, 4))
    H = np.empty((N_JETS, 4, 4))
    dW = np.empty(4)
    d2W = np.empty((4, 4))
    x = np.empty(4)
    g = np.empty(2)
    dN = np.empty((6, 2))
    m0 = np.empty(2)
    y = np.empty(6)
    hy = np.empty((6, 6))
    T = np.empty((6, N_DOF))
    return V, G, H, dW, d2W, x, g, dN, m0, y, hy, T


@njit(cache=True)
def _all_finite(v):
    for i in range(v.shape[0]):
        if not math.isfinite(v[i]):
            return False
    return True


@njit(cache=True, inline="always")
def add_point_p2(dN, y, hy, T, want_jac, re, Ke):
    """re += Bᵀ y and (``want_jac``) the upper triangle of Ke += Bᵀ hy B, B (6, 18) the map from
    the cell's dofs to (F11, F12, F21, F22, g1, g2) at a point with physical P2 gradients dN (6, 2);
    y (6,), hy (6, 6) the point's weighted gradient and Hessian, T (6, 18) scratch."""
    for cc in range(N_DOF):
        a = DOF_NODE[cc]
        r0 = DOF_ROW0[cc]
        re[cc] += dN[a, 0] * y[r0] + dN[a, 1] * y[r0 + 1]
    if want_jac:
        # T = hy B (6, 18), then Ke += Bᵀ T (upper triangle; ``mirror_upper`` after the last point)
        for d in range(N_DOF):
            b = DOF_NODE[d]
            s0 = DOF_ROW0[d]
            n0 = dN[b, 0]
            n1 = dN[b, 1]
            for f in range(6):
                T[f, d] = hy[f, s0] * n0 + hy[f, s0 + 1] * n1
        for cc in range(N_DOF):
            a = DOF_NODE[cc]
            r0 = DOF_ROW0[cc]
            n0 = dN[a, 0]
            n1 = dN[a, 1]
            for d in range(cc, N_DOF):
                Ke[cc, d] += n0 * T[r0, d] + n1 * T[r0 + 1, d]


@njit(cache=True, inline="always")
def mirror_upper(Ke):
    """Ke[d, c] = Ke[c, d] for d > c (Ke square)."""
    n = Ke.shape[0]
    for cc in range(n):
        for d in range(cc + 1, n):
            Ke[d, cc] = Ke[cc, d]


@njit(cache=True)
def energy_cell_p2(xe, ue, pe, kind, params, H0, want_jac, qw, qdN, re, Ke, scratch):
    """Energy, residual (18) and optionally Jacobian (18, 18) of one P2/P2 cell.

    Args:
        xe (3, 2) reference vertices (counter-clockwise); ue (12,), pe (6,) element dofs;
        kind BEAM/AIR_EXT/AIR_PAPER; params (N_PARAMS,); H0 (2,); want_jac: bool;
        qw (nq,), qdN (nq, 2, 6): quadrature rule (``select_rule``/``rule_p2``);
        re (18,), Ke (18, 18): outputs (overwritten); scratch: ``make_scratch_p2()``.

    Returns:
        (energy, status): BAD_GEOMETRY, NOT_FINITE (non-finite dofs or result),
        NONPOSITIVE_J2 (det F <= 0 at any quadrature point), LAMBDA_NOT_CONVERGED;
        on a bad status the outputs are undefined.
    """
    V, G, H, dW, d2W, x, g, dN, m0, y, hy, T = scratch
    det, G00, G01, G10, G11 = geometry(xe)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan, BAD_GEOMETRY
    if not (_all_finite(ue) and _all_finite(pe)):
        return np.nan, NOT_FINITE
    nq = qw.shape[0]
    # admissibility first, at every point (so the flag does not depend on the kind)
    for q in range(nq):
        physical_grads(G00, G01, G10, G11, qdN, q, dN)
        point_fields(ue, pe, dN, x, g)
        if x[0] * x[3] - x[1] * x[2] <= 0.0:
            return np.nan, NONPOSITIVE_J2
    area = 0.5 * det
    order = 2 if want_jac else 1
    c, m0x, m0y, sW = kind_coefficients(kind, params)
    m0[0] = m0x
    m0[1] = m0y
    for r in range(N_DOF):
        re[r] = 0.0
    if want_jac:
        for r in range(N_DOF):
            for cc in range(N_DOF):
                Ke[r, cc] = 0.0
    energy = 0.0
    for q in range(nq):
        physical_grads(G00, G01, G10, G11, qdN, q, dN)
        point_fields(ue, pe, dN, x, g)
        W = 0.0
        if sW != 0.0:
            W, lam, st = elastic_point_row(x, params, order, dW, d2W)
            if st != OK:
                return np.nan, st
        magnetic_coefficients(x, c, m0, H0, order, V, G, H)
        g0 = g[0]
        g1 = g[1]
        a00 = 0.5 * g0 * g0
        a01 = g0 * g1
        a11 = 0.5 * g1 * g1
        Gm00 = V[JG00]
        Gm01 = V[JG01]
        Gm11 = V[JG11]
        e = (sW * W + V[JA] + V[JB0] * g0 + V[JB1] * g1
             + a00 * Gm00 + a01 * Gm01 + a11 * Gm11)
        w = qw[q] * det
        energy += w * e
        # point gradient y in (F11, F12, F21, F22, g1, g2), scaled by the weight
        for f in range(4):
            v = (G[JA, f] + G[JB0, f] * g0 + G[JB1, f] * g1
                 + a00 * G[JG00, f] + a01 * G[JG01, f] + a11 * G[JG11, f])
            if sW != 0.0:
                v += sW * dW[f]
            y[f] = w * v
        y[4] = w * (V[JB0] + Gm00 * g0 + Gm01 * g1)
        y[5] = w * (V[JB1] + Gm01 * g0 + Gm11 * g1)
        if want_jac:
            # point Hessian hy (weighted)
            for f in range(4):
                for h in range(f, 4):
                    v = (H[JA, f, h] + H[JB0, f, h] * g0 + H[JB1, f, h] * g1
                         + a00 * H[JG00, f, h] + a01 * H[JG01, f, h] + a11 * H[JG11, f, h])
                    if sW != 0.0:
                        v += sW * d2W[f, h]
                    hy[f, h] = w * v
                    hy[h, f] = w * v
                v0 = w * (G[JB0, f] + G[JG00, f] * g0 + G[JG01, f] * g1)
                v1 = w * (G[JB1, f] + G[JG01, f] * g0 + G[JG11, f] * g1)
                hy[f, 4] = v0
                hy[4, f] = v0
                hy[f, 5] = v1
                hy[5, f] = v1
            hy[4, 4] = w * Gm00
            hy[4, 5] = w * Gm01
            hy[5, 4] = w * Gm01
            hy[5, 5] = w * Gm11
        add_point_p2(dN, y, hy, T, want_jac, re, Ke)
    if want_jac:
        mirror_upper(Ke)
    gamma = params[P_GAMMA] if kind == BEAM else 0.0
    if gamma != 0.0:
        gz = gamma * area / 3.0
        energy += gz * (ue[7] + ue[9] + ue[11])
        re[7] += gz
        re[9] += gz
        re[11] += gz
    if not math.isfinite(energy):
        return energy, NOT_FINITE
    for r in range(N_DOF):
        if not math.isfinite(re[r]):
            return energy, NOT_FINITE
    return energy, OK


def element_energy_p2(xe, ue, pe, kind, params, H0, want_jac=True, degree=QUAD_DEGREE_P2,
                      rule=None):
    """Python wrapper of ``energy_cell_p2``: (energy, residual (18,), Jacobian (18, 18), status).

    ``rule``: optional (weights (nq,), reference points (nq, 2)) overriding ``degree``
    (e.g. a composite rule for reference values).
    """
    if rule is None:
        qw, qdN = rule_p2(degree)
    else:
        qw = np.ascontiguousarray(rule[1], dtype=np.float64)
        qdN = np.ascontiguousarray(p2_grads(rule[0]))
    re = np.zeros(N_DOF)
    Ke = np.zeros((N_DOF, N_DOF))
    e, st = energy_cell_p2(np.asarray(xe, dtype=np.float64), np.asarray(ue, dtype=np.float64),
                           np.asarray(pe, dtype=np.float64), int(kind),
                           checked_row(params), np.asarray(H0, dtype=np.float64),
                           bool(want_jac), qw, qdN, re, Ke, make_scratch_p2())
    return e, re, Ke, st


# ---------------------------------------------------------------- det F ------------
@njit(cache=True)
def fold_midside_rows(re, Ke, fold_e, w, want_jac):
    """Add ``w`` times the rows of midside node 3 + k to the rows of local vertex fold_e[k]
    (for every k with fold_e[k] >= 0): re (18,), Ke (18, 18) in place (u rows only)."""
    for k in range(3):
        c = fold_e[k]
        if c >= 0:
            m = 3 + k
            for i in range(2):
                re[2 * c + i] += w * re[2 * m + i]
                if want_jac:
                    for j in range(N_DOF):
                        Ke[2 * c + i, j] += w * Ke[2 * m + i, j]


@njit(cache=True)
def min_J2_cell_p2(xe, ue, qdN, dN):
    """Smallest det F over the points of the table qdN (nq, 2, 6); NaN if the reference
    triangle is inverted/degenerate or the dofs are not finite."""
    det, G00, G01, G10, G11 = geometry(xe)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan
    m = np.inf
    for q in range(qdN.shape[0]):
        physical_grads(G00, G01, G10, G11, qdN, q, dN)
        f11 = 1.0
        f12 = 0.0
        f21 = 0.0
        f22 = 1.0
        for a in range(6):
            f11 += ue[2 * a] * dN[a, 0]
            f12 += ue[2 * a] * dN[a, 1]
            f21 += ue[2 * a + 1] * dN[a, 0]
            f22 += ue[2 * a + 1] * dN[a, 1]
        J2 = f11 * f22 - f12 * f21
        if not math.isfinite(J2):
            return np.nan
        if J2 < m:
            m = J2
    return m


# ---------------------------------------------------------------- mesh motion ------
@njit(cache=True)
def motion_cell_p2(xe, ue, p_exp, want_jac, re, Ke, dN):
    """P2 mesh-motion element: re = K_e u_e (12), Ke = K_e (12, 12).

    ``Ke`` (12, 12) is always required: it holds K_e on return whatever ``want_jac``
    (the flag exists for the symmetry of the call with the P1 kernel).

    K_e[2a+i, 2b+k] = |T|^(-p) ∫_T (λ ∂_i N_a ∂_k N_b + μ (∂_k N_a ∂_i N_b
    + δ_ik ∇N_a·∇N_b)) dX, μ = λ = 1 (as ``kernels.element.motion_cell``, which is the
    same formula for P1 with the constant integrand); degree-2 rule, exact.

    Returns:
        status (OK, BAD_GEOMETRY or NOT_FINITE).
    """
    det, G00, G01, G10, G11 = geometry(xe)
    if not (det > 0.0 and math.isfinite(det)):
        return BAD_GEOMETRY
    area = 0.5 * det
    fac = area ** (-p_exp) * det
    K = Ke
    for r in range(N_U):
        for cc in range(N_U):
            K[r, cc] = 0.0
    for q in range(Q2_W.shape[0]):
        physical_grads(G00, G01, G10, G11, Q2_DN, q, dN)
        w = fac * Q2_W[q]
        for a in range(6):
            for b in range(6):
                dot = w * MOTION_MU * (dN[a, 0] * dN[b, 0] + dN[a, 1] * dN[b, 1])
                for i in range(2):
                    for k in range(2):
                        v = w * (MOTION_LAMBDA * dN[a, i] * dN[b, k] + MOTION_MU * dN[a, k] * dN[b, i])
                        if i == k:
                            v += dot
                        K[2 * a + i, 2 * b + k] += v
    for r in range(N_U):
        v = 0.0
        for cc in range(N_U):
            v += K[r, cc] * ue[cc]
        re[r] = v
    for r in range(N_U):
        if not math.isfinite(re[r]):
            return NOT_FINITE
    return OK


def motion_element_p2(xe, ue, p_exp=1.0):
    """Python wrapper of ``motion_cell_p2``: (residual (12,), Jacobian (12, 12), status)."""
    re = np.zeros(N_U)
    Ke = np.zeros((N_U, N_U))
    st = motion_cell_p2(np.asarray(xe, dtype=np.float64), np.asarray(ue, dtype=np.float64),
                        float(p_exp), True, re, Ke, np.empty((6, 2)))
    return re, Ke, st


# ---------------------------------------------------------------- post-processing --
@njit(cache=True)
def fields_cell_p2(xe, ue, pe, kind, params, H0, Fo, Eo, Ho, Bo):
    """Centroid fields of one P2 cell; same outputs and conventions as
    ``kernels.element.fields_cell`` (F, in-plane Green–Lagrange E, H, B̄; returns
    (λ, J2, status) at the centroid)."""
    det, G00, G01, G10, G11 = geometry(xe)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan, np.nan, BAD_GEOMETRY
    dN = np.empty((6, 2))
    for a in range(6):
        d0 = P2_GRAD_CENTROID[0, a]
        d1 = P2_GRAD_CENTROID[1, a]
        dN[a, 0] = G00 * d0 + G10 * d1
        dN[a, 1] = G01 * d0 + G11 * d1
    x = np.empty(4)
    g = np.empty(2)
    point_fields(ue, pe, dN, x, g)
    for i in range(2):
        for J in range(2):
            Fo[i, J] = x[2 * i + J]
    for I in range(2):
        for J in range(2):
            Eo[I, J] = 0.5 * (x[I] * x[J] + x[2 + I] * x[2 + J] - (1.0 if I == J else 0.0))
    J2 = x[0] * x[3] - x[1] * x[2]
    s = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]
    lam, st = solve_lambda_row(J2, s, params)
    g0 = g[0]
    g1 = g[1]
    Ho[0] = H0[0] - (x[3] * g0 - x[2] * g1) / J2
    Ho[1] = H0[1] - (-x[1] * g0 + x[0] * g1) / J2
    if kind == BEAM:
        cR, sR = polar_rotation(x)
        m0x = params[P_MR]
        m0z = params[P_MRZ]
        chi0 = params[P_CHI0]
        Bo[0] = (1.0 + chi0) * Ho[0] + (cR * m0x - sR * m0z) / J2
        Bo[1] = (1.0 + chi0) * Ho[1] + (sR * m0x + cR * m0z) / J2
    else:
        Bo[0] = Ho[0]
        Bo[1] = Ho[1]
    ok = math.isfinite(Ho[0] + Ho[1] + Bo[0] + Bo[1] + s)
    if st == OK and not ok:
        st = NOT_FINITE
    return lam, J2, st
