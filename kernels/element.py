"""Element kernels: affine triangle, P1 displacement, P2 potential (dimensionless).

Element vector order: ``(ux0, uz0, ux1, uz1, ux2, uz2, ψ0, …, ψ5)`` — 6 u-dofs, then
6 ψ-dofs in the P2 order of ``kernels.basis`` (vertices, then edges (0,1), (1,2), (2,0)).
The residual is the gradient of the cell energy and the Jacobian its Hessian (for the
air-extension model the mesh-motion rows come from ``motion_cell`` instead).

``energy_cell`` is the production kernel. F = I + ∇u is constant per cell, so λ and
the elastic tangent are computed once per cell; the magnetic density is exactly
α(F) + β(F)·g + ½ gᵀΓ(F)g with g = ∇ψ linear in the cell, so its integral uses the
exact per-cell moments of the P2 gradients (reference moments ``P2_M1``,
``P2_M00``/``P2_M01S``/``P2_M11`` mapped by the affine map) instead of quadrature.
``energy_cell_quadrature`` is the plain reference: the point kernel at every point of
a quadrature rule (degree 2 is exact here), kept for the tests. ``energy_cell`` is
inlined into the batched loops (``inline="always"``: ~10% faster, longer first compile).

Mesh motion (``motion_cell``): small-strain isotropic elasticity with Lamé constants
μ = 1, λ = 1 (plane strain), stiffened by (1/|T|)^p with |T| the reference cell area
(dimensionless): K_e = |T|^(1-p) ∫ (λ div ⊗ div + μ sym-grad) / |T|; p = 0 is no
stiffening, p = 1 the default.
"""
import math

import numpy as np
from numba import njit

from .basis import p2_grads
from .constants import (BAD_GEOMETRY, BEAM, NONPOSITIVE_J2, NOT_FINITE, OK, P_CHI0,
                        P_GAMMA, P_MR, P_MRZ, checked_row)
from .constitutive import (JA, JB0, JB1, JG00, JG01, JG11, N_JETS, elastic_point_row,
                           kind_coefficients, magnetic_coefficients, point_energy_into,
                           polar_rotation, solve_lambda_row)
from .quadrature import triangle_rule


def _p2_reference_moments():
    pts, w = triangle_rule(2)            # exact: ∂N ∂N is quadratic
    dN = p2_grads(pts)                   # (nq, 2, 6)
    m1 = np.einsum("q,qka->ka", w, dN)
    m2 = np.einsum("q,qia,qjb->ijab", w, dN, dN)
    return m1, m2[0, 0].copy(), (m2[0, 1] + m2[1, 0]).copy(), m2[1, 1].copy()


# ∫_ref ∂_i N_a (2, 6) and ∫_ref ∂_i N_a ∂_j N_b: (00), (01)+(10), (11)  (6, 6) each
P2_M1, P2_M00, P2_M01S, P2_M11 = _p2_reference_moments()
P2_GRAD_CENTROID = p2_grads(np.array([[1.0 / 3.0, 1.0 / 3.0]]))[0]   # (2, 6)


@njit(cache=True)
def geometry(xe):
    """(detJ, G00, G01, G10, G11) with G = inverse of the affine map's Jacobian.

    Physical gradients of a reference function: ∂_k N = Σ_i G[i, k] ∂̂_i N. P1
    gradients: ∇N1 = (G00, G01), ∇N2 = (G10, G11), ∇N0 = -(∇N1 + ∇N2).
    """
    J11 = xe[1, 0] - xe[0, 0]
    J12 = xe[2, 0] - xe[0, 0]
    J21 = xe[1, 1] - xe[0, 1]
    J22 = xe[2, 1] - xe[0, 1]
    det = J11 * J22 - J12 * J21
    inv = 1.0 / det
    return det, J22 * inv, -J12 * inv, -J21 * inv, J11 * inv


@njit(cache=True)
def p1_gradients(G00, G01, G10, G11, dN):
    """Fill dN (3, 2) with the physical P1 gradients."""
    dN[1, 0] = G00
    dN[1, 1] = G01
    dN[2, 0] = G10
    dN[2, 1] = G11
    dN[0, 0] = -G00 - G10
    dN[0, 1] = -G01 - G11


@njit(cache=True)
def deformation_gradient(ue, dN, x):
    """x = F flattened (F11, F12, F21, F22), F = I + Σ_a u_a ⊗ ∇N_a."""
    for i in range(2):
        for J in range(2):
            v = 1.0 if i == J else 0.0
            for a in range(3):
                v += ue[2 * a + i] * dN[a, J]
            x[2 * i + J] = v


@njit(cache=True)
def _transform_sym(G00, G01, G10, G11, A00, A01, A11):
    """Â = G A Gᵀ for symmetric A given by (A00, A01, A11)."""
    h00 = G00 * G00 * A00 + 2.0 * G00 * G01 * A01 + G01 * G01 * A11
    h11 = G10 * G10 * A00 + 2.0 * G10 * G11 * A01 + G11 * G11 * A11
    h01 = G00 * G10 * A00 + (G00 * G11 + G01 * G10) * A01 + G01 * G11 * A11
    return h00, h01, h11


@njit(cache=True)
def make_scratch():
    """Work arrays of ``energy_cell`` (allocate once per batched call), as a tuple."""
    V = np.empty(N_JETS)
    G = np.empty((N_JETS, 4))
    H = np.empty((N_JETS, 4, 4))
    dW = np.empty(4)
    d2W = np.empty((4, 4))
    x = np.empty(4)
    dN = np.empty((3, 2))
    m0 = np.empty(2)
    s = np.empty((3, 6))
    rF = np.empty(4)
    KFF = np.empty((4, 4))
    KFp = np.empty((4, 6))
    T = np.empty((4, 6))
    return V, G, H, dW, d2W, x, dN, m0, s, rF, KFF, KFp, T


@njit(cache=True, inline="always")
def energy_cell(xe, ue, pe, kind, params, H0, want_jac, re, Ke, scratch):
    """Energy, residual (12) and optionally Jacobian (12, 12) of one cell (production).

    Args:
        xe (3, 2) reference vertices (counter-clockwise); ue (6,), pe (6,) element dofs;
        kind BEAM/AIR_EXT/AIR_PAPER; params (N_PARAMS,); H0 (2,); want_jac: bool;
        re (12,), Ke (12, 12): outputs (overwritten); scratch: ``make_scratch()``.

    Returns:
        (energy, status). On a bad status the outputs are undefined.
    """
    V, G, H, dW, d2W, x, dN, m0, s, rF, KFF, KFp, T = scratch
    det, G00, G01, G10, G11 = geometry(xe)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan, BAD_GEOMETRY
    area = 0.5 * det
    p1_gradients(G00, G01, G10, G11, dN)
    deformation_gradient(ue, dN, x)
    J2 = x[0] * x[3] - x[1] * x[2]
    if not (math.isfinite(J2) and math.isfinite(pe.sum())):
        return np.nan, NOT_FINITE
    if J2 <= 0.0:
        return np.nan, NONPOSITIVE_J2
    order = 2 if want_jac else 1
    c, m0x, m0y, sW = kind_coefficients(kind, params)
    m0[0] = m0x
    m0[1] = m0y

    # elastic part (once per cell)
    W = 0.0
    if sW != 0.0:
        W, lam, st = elastic_point_row(x, params, order, dW, d2W)
        if st != OK:
            return np.nan, st
    else:
        # no elastic energy (extension air): dW, d2W enter below times sW = 0 and must not
        # hold the scratch's stale or uninitialised values (0 * NaN = NaN)
        dW[:] = 0.0
        d2W[:, :] = 0.0
    # magnetic coefficient jets α, β, Γ over F
    magnetic_coefficients(x, c, m0, H0, order, V, G, H)

    # p-side reference moments: s_ij = M_ij p, m̂1 = M1 p, Q_ij = p·s_ij
    mh0 = 0.0
    mh1 = 0.0
    for a in range(6):
        v0 = 0.0
        v1 = 0.0
        v2 = 0.0
        for b in range(6):
            pb = pe[b]
            v0 += P2_M00[a, b] * pb
            v1 += P2_M01S[a, b] * pb
            v2 += P2_M11[a, b] * pb
        s[0, a] = v0
        s[1, a] = v1
        s[2, a] = v2
        mh0 += P2_M1[0, a] * pe[a]
        mh1 += P2_M1[1, a] * pe[a]
    Q00 = 0.0
    Q01 = 0.0
    Q11 = 0.0
    for a in range(6):
        Q00 += pe[a] * s[0, a]
        Q01 += pe[a] * s[1, a]
        Q11 += pe[a] * s[2, a]
    # physical moments: m1 = ∫ g dA, q_kl = ∫ g_k g_l dA
    m1_0 = det * (G00 * mh0 + G10 * mh1)
    m1_1 = det * (G01 * mh0 + G11 * mh1)
    q00 = det * (G00 * G00 * Q00 + G00 * G10 * Q01 + G10 * G10 * Q11)
    q11 = det * (G01 * G01 * Q00 + G01 * G11 * Q01 + G11 * G11 * Q11)
    q01 = det * (G00 * G01 * Q00 + 0.5 * (G00 * G11 + G10 * G01) * Q01 + G10 * G11 * Q11)

    # energy
    Gm00 = V[JG00]
    Gm01 = V[JG01]
    Gm11 = V[JG11]
    energy = (area * (sW * W + V[JA]) + V[JB0] * m1_0 + V[JB1] * m1_1
              + 0.5 * (Gm00 * q00 + Gm11 * q11) + Gm01 * q01)
    gamma = params[P_GAMMA] if kind == BEAM else 0.0
    if gamma != 0.0:
        energy += gamma * area * (ue[1] + ue[3] + ue[5]) / 3.0

    # F-gradient and u residual
    for f in range(4):
        rF[f] = (area * (sW * dW[f] + G[JA, f]) + m1_0 * G[JB0, f] + m1_1 * G[JB1, f]
                 + 0.5 * (G[JG00, f] * q00 + G[JG11, f] * q11) + G[JG01, f] * q01)
    for a in range(3):
        for i in range(2):
            re[2 * a + i] = rF[2 * i] * dN[a, 0] + rF[2 * i + 1] * dN[a, 1]
    if gamma != 0.0:
        gz = gamma * area / 3.0
        re[1] += gz
        re[3] += gz
        re[5] += gz
    # ψ residual: det [M1ᵀ β̂ + Σ Γ̂_ij s_ij], β̂ = G β, Γ̂ = G Γ Gᵀ
    bh0 = G00 * V[JB0] + G01 * V[JB1]
    bh1 = G10 * V[JB0] + G11 * V[JB1]
    gh00, gh01, gh11 = _transform_sym(G00, G01, G10, G11, Gm00, Gm01, Gm11)
    for a in range(6):
        re[6 + a] = det * (P2_M1[0, a] * bh0 + P2_M1[1, a] * bh1
                           + gh00 * s[0, a] + gh01 * s[1, a] + gh11 * s[2, a])

    if want_jac:
        # FF block
        for f in range(4):
            for h in range(4):
                KFF[f, h] = (area * (sW * d2W[f, h] + H[JA, f, h]) + m1_0 * H[JB0, f, h]
                             + m1_1 * H[JB1, f, h]
                             + 0.5 * (H[JG00, f, h] * q00 + H[JG11, f, h] * q11)
                             + H[JG01, f, h] * q01)
        # Fψ block
        for f in range(4):
            bF0 = G00 * G[JB0, f] + G01 * G[JB1, f]
            bF1 = G10 * G[JB0, f] + G11 * G[JB1, f]
            g00, g01, g11 = _transform_sym(G00, G01, G10, G11, G[JG00, f], G[JG01, f], G[JG11, f])
            for a in range(6):
                KFp[f, a] = det * (P2_M1[0, a] * bF0 + P2_M1[1, a] * bF1
                                   + g00 * s[0, a] + g01 * s[1, a] + g11 * s[2, a])
        # map F -> u (∂F_iJ/∂u_{2a+i} = dN[a, J]): T = KFF D, then Dᵀ T (upper half,
        # mirrored: exactly symmetric)
        for f in range(4):
            for b in range(3):
                for k in range(2):
                    T[f, 2 * b + k] = KFF[f, 2 * k] * dN[b, 0] + KFF[f, 2 * k + 1] * dN[b, 1]
        for a in range(3):
            for i in range(2):
                r = 2 * a + i
                for cidx in range(r, 6):
                    v = dN[a, 0] * T[2 * i, cidx] + dN[a, 1] * T[2 * i + 1, cidx]
                    Ke[r, cidx] = v
                    Ke[cidx, r] = v
                for q in range(6):
                    v = dN[a, 0] * KFp[2 * i, q] + dN[a, 1] * KFp[2 * i + 1, q]
                    Ke[r, 6 + q] = v
                    Ke[6 + q, r] = v
        # ψψ block: det Σ Γ̂_ij M_ij
        for a in range(6):
            for b in range(a, 6):
                v = det * (gh00 * P2_M00[a, b] + gh01 * P2_M01S[a, b] + gh11 * P2_M11[a, b])
                Ke[6 + a, 6 + b] = v
                Ke[6 + b, 6 + a] = v
    if not math.isfinite(energy):
        return energy, NOT_FINITE
    return energy, OK


@njit(cache=True)
def point_operator(dN, G00, G01, G10, G11, dN2ref, q, Bm):
    """Bm (6, 12): the map from a P1-u / P2-ψ cell's dofs to (F11, F12, F21, F22, g1, g2) at point
    q of the P2 reference gradients dN2ref (nq, 2, 6); dN (3, 2) the physical P1 gradients."""
    for r in range(6):
        for c in range(12):
            Bm[r, c] = 0.0
    for a in range(3):
        for i in range(2):
            for J in range(2):
                Bm[2 * i + J, 2 * a + i] = dN[a, J]
    for a in range(6):
        Bm[4, 6 + a] = dN2ref[q, 0, a] * G00 + dN2ref[q, 1, a] * G10
        Bm[5, 6 + a] = dN2ref[q, 0, a] * G01 + dN2ref[q, 1, a] * G11


@njit(cache=True)
def add_point(Bm, w, grad, hess, want_jac, HB, re, Ke):
    """re += w Bmᵀ grad, and Ke += w Bmᵀ hess Bm if ``want_jac`` (HB (6, 12) scratch; plain loops:
    numba's @ needs scipy)."""
    for r in range(12):
        v = 0.0
        for f in range(6):
            v += Bm[f, r] * grad[f]
        re[r] += w * v
    if want_jac:
        for f in range(6):
            for cc in range(12):
                v = 0.0
                for h in range(6):
                    v += hess[f, h] * Bm[h, cc]
                HB[f, cc] = v
        for r in range(12):
            for cc in range(12):
                v = 0.0
                for f in range(6):
                    v += Bm[f, r] * HB[f, cc]
                Ke[r, cc] += w * v


@njit(cache=True)
def energy_cell_quadrature(xe, ue, pe, kind, params, H0, pts_w, dN2ref, re, Ke):
    """Plain reference version of ``energy_cell``: point kernel at each quadrature point.

    Args:
        pts_w (nq,) reference weights; dN2ref (nq, 2, 6) P2 reference gradients at the
        points; other arguments as ``energy_cell`` (always computes the Jacobian).

    Returns:
        (energy, status). Calls the elastic law at every point (tests only).
    """
    det, G00, G01, G10, G11 = geometry(xe)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan, BAD_GEOMETRY
    dN = np.empty((3, 2))
    p1_gradients(G00, G01, G10, G11, dN)
    x = np.empty(4)
    deformation_gradient(ue, dN, x)
    re[:] = 0.0
    Ke[:, :] = 0.0
    Bm = np.empty((6, 12))
    HB = np.empty((6, 12))
    g = np.empty(2)
    grad = np.empty(6)
    hess = np.empty((6, 6))
    energy = 0.0
    for q in range(pts_w.shape[0]):
        point_operator(dN, G00, G01, G10, G11, dN2ref, q, Bm)
        for k in range(2):
            v = 0.0
            for a in range(6):
                v += Bm[4 + k, 6 + a] * pe[a]
            g[k] = v
        e, st = point_energy_into(x, g, H0, params, kind, 2, grad, hess)
        if st != OK:
            return np.nan, st
        w = pts_w[q] * det
        energy += w * e
        add_point(Bm, w, grad, hess, True, HB, re, Ke)
    if kind == BEAM and params[P_GAMMA] != 0.0:
        area = 0.5 * det
        energy += params[P_GAMMA] * area * (ue[1] + ue[3] + ue[5]) / 3.0
        for a in range(3):
            re[2 * a + 1] += params[P_GAMMA] * area / 3.0
    return energy, OK


def element_energy(xe, ue, pe, kind, params, H0, want_jac=True):
    """Python wrapper of ``energy_cell``: (energy, residual (12,), Jacobian (12, 12), status)."""
    re = np.zeros(12)
    Ke = np.zeros((12, 12))
    e, st = energy_cell(np.asarray(xe, dtype=np.float64), np.asarray(ue, dtype=np.float64),
                        np.asarray(pe, dtype=np.float64), int(kind), checked_row(params),
                        np.asarray(H0, dtype=np.float64), bool(want_jac), re, Ke, make_scratch())
    return e, re, Ke, st


def element_energy_quadrature(xe, ue, pe, kind, params, H0, degree=2):
    """Python wrapper of ``energy_cell_quadrature`` with the rule of the given degree."""
    pts, w = triangle_rule(degree)
    re = np.zeros(12)
    Ke = np.zeros((12, 12))
    e, st = energy_cell_quadrature(np.asarray(xe, dtype=np.float64), np.asarray(ue, dtype=np.float64),
                                   np.asarray(pe, dtype=np.float64), int(kind),
                                   checked_row(params), np.asarray(H0, dtype=np.float64),
                                   w, p2_grads(pts), re, Ke)
    return e, re, Ke, st


# ---------------------------------------------------------------- mesh motion ------
MOTION_MU = 1.0
MOTION_LAMBDA = 1.0


@njit(cache=True)
def motion_cell(xe, ue, p_exp, want_jac, re, Ke, dN):
    """Mesh-motion element: re = K_e u_e (6), Ke = K_e (6, 6) if want_jac.

    K_e[2a+i, 2b+k] = |T|^(1-p) (λ ∂_i N_a ∂_k N_b + μ (∂_k N_a ∂_i N_b + δ_ik ∇N_a·∇N_b)),
    μ = λ = 1 (``MOTION_MU``, ``MOTION_LAMBDA``), |T| the reference area.

    Returns:
        status (OK, BAD_GEOMETRY or NOT_FINITE).
    """
    det, G00, G01, G10, G11 = geometry(xe)
    if not (det > 0.0 and math.isfinite(det)):
        return BAD_GEOMETRY
    area = 0.5 * det
    fac = area ** (1.0 - p_exp)
    p1_gradients(G00, G01, G10, G11, dN)
    for r in range(6):
        re[r] = 0.0
    for a in range(3):
        for i in range(2):
            for b in range(3):
                dot = dN[a, 0] * dN[b, 0] + dN[a, 1] * dN[b, 1]
                for k in range(2):
                    v = MOTION_LAMBDA * dN[a, i] * dN[b, k] + MOTION_MU * dN[a, k] * dN[b, i]
                    if i == k:
                        v += MOTION_MU * dot
                    v *= fac
                    if want_jac:
                        Ke[2 * a + i, 2 * b + k] = v
                    re[2 * a + i] += v * ue[2 * b + k]
    for r in range(6):
        if not math.isfinite(re[r]):
            return NOT_FINITE
    return OK


def motion_element(xe, ue, p_exp=1.0):
    """Python wrapper of ``motion_cell``: (residual (6,), Jacobian (6, 6), status)."""
    re = np.zeros(6)
    Ke = np.zeros((6, 6))
    st = motion_cell(np.asarray(xe, dtype=np.float64), np.asarray(ue, dtype=np.float64),
                     float(p_exp), True, re, Ke, np.empty((3, 2)))
    return re, Ke, st


# ---------------------------------------------------------------- post-processing --
@njit(cache=True)
def fields_cell(xe, ue, pe, kind, params, H0, Fo, Eo, Ho, Bo):
    """Centroid fields of one cell.

    Fills Fo (2, 2) = F, Eo (2, 2) = ½(FᵀF - I) (in-plane Green–Lagrange), Ho (2,) =
    H = H0 - F^(-T) ∇ψ, Bo (2,) = B̄ = H̄ + M̄ (dimensionless B/μ0·sqrt(μ0/G)) with
    M = χ0 H + R m0 / J2 in the beam and M = 0 in air. The spatial remanence uses J2
    (not J = λ J2), consistently with the energy's Piola map J2 F^(-1): then
    ∂e/∂∇ψ = J2 F^(-1) B exactly.

    Returns:
        (lam, J2, status): λ is the plane-stress stretch of the elastic law with the
        given κ for every kind (for AIR_EXT a kinematic indicator only).
    """
    det, G00, G01, G10, G11 = geometry(xe)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan, np.nan, BAD_GEOMETRY
    dN = np.empty((3, 2))
    p1_gradients(G00, G01, G10, G11, dN)
    x = np.empty(4)
    deformation_gradient(ue, dN, x)
    for i in range(2):
        for J in range(2):
            Fo[i, J] = x[2 * i + J]
    for I in range(2):
        for J in range(2):
            Eo[I, J] = 0.5 * (x[I] * x[J] + x[2 + I] * x[2 + J] - (1.0 if I == J else 0.0))
    J2 = x[0] * x[3] - x[1] * x[2]
    s = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]
    lam, st = solve_lambda_row(J2, s, params)
    gh0 = 0.0
    gh1 = 0.0
    for a in range(6):
        gh0 += P2_GRAD_CENTROID[0, a] * pe[a]
        gh1 += P2_GRAD_CENTROID[1, a] * pe[a]
    g0 = G00 * gh0 + G10 * gh1
    g1 = G01 * gh0 + G11 * gh1
    # F^-T g = cof(F) g / J2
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
