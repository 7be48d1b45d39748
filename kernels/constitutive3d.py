"""Point kernels of the 3D magnetoelastic energy (dimensionless, G = 1; docs/3d.md).

Variables: ``x`` = F flattened row-major (``x[3 i + J] = F_iJ``, 9 entries), then g = ∇ψ
(reference gradient, 3): 12 in all, in that order in every gradient and Hessian. All
derivatives are exact closed forms (no finite differences, no jets)::

    W(F)      = ½ (J^(-2/3) I1 - 3) + κ/2 (J - 1)²,  J = det F, I1 = |F|²   (Peng–Landel)
              = Ψ(Ī1, Ī2) + κ/2 (J - 1)²   (any law of ``kernels.laws``: ``elastic3d_law``)
    e_mag     = -½ c J |H|² - (R m0)·H,  H = H0 - F^(-T) g,  F = R U (polar)
    e(F, g)   = s_W W(F) + e_mag(F, g)

with (c, m0, s_W) by cell kind (``kernels.constitutive.kind_coefficients``): beam
(1 + χ0, (Mr_x, 0, Mr_z), G_r), air ext (1, 0, 0), air paper (1, 0, A).

Polar rotation: R by Higham's scaled Newton iteration X ← ½(ζ X + X^(-T)/ζ) (converged to
round-off), U = Rᵀ F. Derivatives from F = R U: with Ω = Rᵀ dR = skew(ω) and A = tr U I - U
(positive definite: its eigenvalues are sums of two singular values)::

    A ω = 2 axial(skew(Rᵀ dF)),   dU = Rᵀ dF - Ω U,

and, differentiating once more (direction b, with a fixed)::

    A dω_ab = 2 axial(skew(-Ω_b Rᵀ dF_a)) - (tr dU_b I - dU_b) ω_a,
    d²R[a, b] = R (Ω_b Ω_a + skew(dω_ab)).

For a basis direction dF_a = e_k e_Lᵀ (a = 3 k + L), 2 axial(skew(Rᵀ dF_a)) = e_L × ρ_k with
ρ_k the k-th row of R. Only R m0 enters: dR_a m0 = R t_a, t_a = ω_a × m0, and
d²R[a, b] m0 = R q_ab, q_ab = ω_b × (ω_a × m0) + dω_ab × m0 (``polar_state``).

>>> import numpy as np
>>> from kernels.constants import BEAM, param_row
>>> e, grad, hess, st = point_energy3d(np.eye(3), np.zeros(3), np.zeros(3),
...                                    param_row(150.0, 0.5, 0.0, 0.0, 1e-5), BEAM)
>>> abs(e) < 1e-14, float(abs(grad).max()) < 1e-13, st
(True, True, 0)
"""
import math

import numpy as np
from numba import njit

from .constants import (LAMBDA_NOT_CONVERGED, LAW_PENG_LANDEL, NONPOSITIVE_J2, NOT_FINITE, OK, check_law,
                        checked_row)
from .constitutive import kind_coefficients
from .laws import iso_energy, law_of, uses_I2

_M = -2.0 / 3.0
POLAR_MAX_IT = 60
POLAR_NOT_CONVERGED = LAMBDA_NOT_CONVERGED   # code 1: a local iteration did not converge
N_VAR = 12


# ---------------------------------------------------------------- algebra ---------
@njit(cache=True)
def inverse3(x, K):
    """K (3, 3) = F^(-1) of x = F flattened; returns det F (K undefined if det F == 0)."""
    c00 = x[4] * x[8] - x[5] * x[7]
    c01 = x[5] * x[6] - x[3] * x[8]
    c02 = x[3] * x[7] - x[4] * x[6]
    det = x[0] * c00 + x[1] * c01 + x[2] * c02
    if det == 0.0:
        return det
    inv = 1.0 / det
    K[0, 0] = c00 * inv
    K[1, 0] = c01 * inv
    K[2, 0] = c02 * inv
    K[0, 1] = (x[2] * x[7] - x[1] * x[8]) * inv
    K[1, 1] = (x[0] * x[8] - x[2] * x[6]) * inv
    K[2, 1] = (x[1] * x[6] - x[0] * x[7]) * inv
    K[0, 2] = (x[1] * x[5] - x[2] * x[4]) * inv
    K[1, 2] = (x[2] * x[3] - x[0] * x[5]) * inv
    K[2, 2] = (x[0] * x[4] - x[1] * x[3]) * inv
    return det


@njit(cache=True)
def _cross(a, b, out):
    o0 = a[1] * b[2] - a[2] * b[1]
    o1 = a[2] * b[0] - a[0] * b[2]
    o2 = a[0] * b[1] - a[1] * b[0]
    out[0] = o0
    out[1] = o1
    out[2] = o2


# ---------------------------------------------------------------- elastic ---------
@njit(cache=True)
def elastic3d(x, J, K, kappa, order, dW, d2W):
    """Peng–Landel W(F), dW/dF (9) and, if order >= 2, d²W/dF² (9, 9); J = det F > 0 and
    K = F^(-1) given. dJ/dF_kL = J K_Lk, d²J/dF_kL dF_mN = J (K_Lk K_Nm - K_Lm K_Nk)."""
    s = 0.0
    for a in range(9):
        s += x[a] * x[a]
    Jm = J ** _M
    phi = 0.5 * (Jm * s - 3.0) + 0.5 * kappa * (J - 1.0) ** 2
    p_J = 0.5 * _M * Jm / J * s + kappa * (J - 1.0)
    p_s = 0.5 * Jm
    p_JJ = 0.5 * _M * (_M - 1.0) * Jm / (J * J) * s + kappa
    p_Js = 0.5 * _M * Jm / J
    for k in range(3):
        for L in range(3):
            a = 3 * k + L
            dW[a] = p_J * J * K[L, k] + 2.0 * p_s * x[a]
    if order >= 2:
        for k in range(3):
            for L in range(3):
                a = 3 * k + L
                Da = J * K[L, k]
                for m in range(3):
                    for N in range(3):
                        b = 3 * m + N
                        Db = J * K[N, m]
                        v = (p_JJ * Da * Db + 2.0 * p_Js * (Da * x[b] + x[a] * Db)
                             + p_J * J * (K[L, k] * K[N, m] - K[L, m] * K[N, k]))
                        if a == b:
                            v += 2.0 * p_s
                        d2W[a, b] = v
    return phi


@njit(cache=True)
def elastic3d_law(x, J, K, law, kappa, l1, l2, l3, order, dW, d2W):
    """W(F), dW/dF (9) and, if order >= 2, d²W/dF² (9, 9) of a law (``kernels.laws``); J = det F
    > 0 and K = F^(-1) given. Code 0 is ``elastic3d`` (bit-identical). Returns (W, status),
    status LAW_INADMISSIBLE (W NaN) outside the law's domain."""
    if law == LAW_PENG_LANDEL:
        return elastic3d(x, J, K, kappa, order, dW, d2W), OK
    return elastic3d_general(x, J, K, law, kappa, l1, l2, l3, order, dW, d2W)


@njit(cache=True)
def elastic3d_general(x, J, K, law, kappa, l1, l2, l3, order, dW, d2W):
    """``elastic3d_law`` for the codes other than 0 (separate: ``f_state``'s code-0 path stays
    that of ``elastic3d``).

    W = φ(J, s, t) with s = |F|² = I1, t = I2 = ½ (s² - |FᵀF|²) (only if ``uses_I2``):
    ∂t/∂F = 2 s F - 2 F C (C = FᵀF) and ∂²t/∂F_aB ∂F_cD = 4 F_aB F_cD + 2 s δ_ac δ_BD
    - 2 δ_ac C_DB - 2 F_aD F_cB - 2 (F Fᵀ)_ac δ_BD.
    """
    s = 0.0
    for a in range(9):
        s += x[a] * x[a]
    A = J ** _M
    A_J = _M * A / J
    A_JJ = _M * (_M - 1.0) * A / (J * J)
    i1 = A * s
    t = 0.0
    D = D_J = D_JJ = 0.0
    with_t = uses_I2(law)
    C = np.empty((3, 3))
    Bm = np.empty((3, 3))
    T = np.empty(9)
    if with_t:
        for i in range(3):
            for j in range(3):
                c = 0.0
                b = 0.0
                for k in range(3):
                    c += x[3 * k + i] * x[3 * k + j]
                    b += x[3 * i + k] * x[3 * j + k]
                C[i, j] = c
                Bm[i, j] = b
        cc = 0.0
        for i in range(3):
            for j in range(3):
                cc += C[i, j] * C[i, j]
        t = 0.5 * (s * s - cc)
        for a in range(3):
            for B in range(3):
                v = 0.0
                for Dd in range(3):
                    v += x[3 * a + Dd] * C[Dd, B]
                T[3 * a + B] = 2.0 * s * x[3 * a + B] - 2.0 * v
        q = 2.0 * _M
        D = J ** q
        D_J = q * D / J
        D_JJ = q * (q - 1.0) * D / (J * J)
    st, psi, p1, p2, p11, p12, p22 = iso_energy(law, l1, l2, l3, i1, D * t)
    if st != OK:
        return np.nan, st
    i1_J = A_J * s
    i2_J = D_J * t
    phi = psi + 0.5 * kappa * (J - 1.0) ** 2
    p_J = p1 * i1_J + p2 * i2_J + kappa * (J - 1.0)
    p_s = p1 * A
    p_t = p2 * D
    p_JJ = (p1 * A_JJ * s + p2 * D_JJ * t + p11 * i1_J * i1_J + 2.0 * p12 * i1_J * i2_J
            + p22 * i2_J * i2_J + kappa)
    p_Js = p1 * A_J + (p11 * i1_J + p12 * i2_J) * A
    p_ss = p11 * A * A
    p_Jt = p2 * D_J + (p12 * i1_J + p22 * i2_J) * D
    p_st = p12 * A * D
    p_tt = p22 * D * D
    for k in range(3):
        for L in range(3):
            a = 3 * k + L
            dW[a] = p_J * J * K[L, k] + 2.0 * p_s * x[a]
            if with_t:
                dW[a] += p_t * T[a]
    if order >= 2:
        for k in range(3):
            for L in range(3):
                a = 3 * k + L
                Da = J * K[L, k]
                for m in range(3):
                    for N in range(3):
                        b = 3 * m + N
                        Db = J * K[N, m]
                        v = (p_JJ * Da * Db + 2.0 * p_Js * (Da * x[b] + x[a] * Db)
                             + 4.0 * p_ss * x[a] * x[b]
                             + p_J * J * (K[L, k] * K[N, m] - K[L, m] * K[N, k]))
                        if a == b:
                            v += 2.0 * p_s
                        if with_t:
                            h2 = 4.0 * x[a] * x[b] - 2.0 * x[3 * k + N] * x[3 * m + L]
                            if k == m:
                                h2 += 2.0 * (s if L == N else 0.0) - 2.0 * C[N, L]
                            if L == N:
                                h2 -= 2.0 * Bm[k, m]
                            v += (p_Jt * (Da * T[b] + T[a] * Db) + 2.0 * p_st * (x[a] * T[b] + T[a] * x[b])
                                  + p_tt * T[a] * T[b] + p_t * h2)
                        d2W[a, b] = v
    return phi, OK


# ---------------------------------------------------------------- polar ------------
@njit(cache=True)
def polar3(x, R):
    """Polar rotation R (3, 3) of F (x flattened, det F > 0) by the scaled Newton iteration
    (Frobenius-norm scaling until the step is below 1e-2, then plain Newton; stops one step
    after the relative step falls below 1e-8, when quadratic convergence has reached
    round-off). Returns the number of iterations, or -1 if not converged."""
    X = np.empty((3, 3))
    Y = np.empty((3, 3))
    xf = np.empty(9)
    for i in range(3):
        for j in range(3):
            X[i, j] = x[3 * i + j]
    scale = True
    for it in range(POLAR_MAX_IT):
        for i in range(3):
            for j in range(3):
                xf[3 * i + j] = X[i, j]
        det = inverse3(xf, Y)          # Y = X^-1; X^-T = Yᵀ
        if not (det > 0.0 and math.isfinite(det)):
            return -1
        zeta = 1.0
        if scale:
            nx = 0.0
            ny = 0.0
            for i in range(3):
                for j in range(3):
                    nx += X[i, j] * X[i, j]
                    ny += Y[i, j] * Y[i, j]
            zeta = math.sqrt(math.sqrt(ny / nx))
        dn = 0.0
        nn = 0.0
        for i in range(3):
            for j in range(3):
                v = 0.5 * (zeta * X[i, j] + Y[j, i] / zeta)
                dn += (v - X[i, j]) ** 2
                nn += v * v
                R[i, j] = v
        for i in range(3):
            for j in range(3):
                X[i, j] = R[i, j]
        rel = math.sqrt(dn / nn)
        if rel < 1e-2:
            scale = False
        if rel < 1e-8:
            return it + 1
    return -1


@njit(cache=True)
def polar_state(x, m0, order, R, U, Ai, om, t, q, w1, w2):
    """R, U, A^(-1) (A = tr U I - U), ω_a (9, 3), t_a = ω_a × m0 (9, 3) and, if order >= 2,
    q_ab (9, 9, 3) (module docstring); w1, w2 (3,) scratch. Returns a status."""
    it = polar3(x, R)
    if it < 0:
        return POLAR_NOT_CONVERGED
    for i in range(3):
        for j in range(3):
            v = 0.0
            for k in range(3):
                v += R[k, i] * x[3 * k + j]
            U[i, j] = v
    for i in range(3):
        for j in range(i + 1, 3):
            v = 0.5 * (U[i, j] + U[j, i])
            U[i, j] = v
            U[j, i] = v
    trU = U[0, 0] + U[1, 1] + U[2, 2]
    af = np.empty(9)
    for i in range(3):
        for j in range(3):
            af[3 * i + j] = (trU if i == j else 0.0) - U[i, j]
    det = inverse3(af, Ai)
    if not (det > 0.0 and math.isfinite(det)):
        return NOT_FINITE
    # first derivatives: A ω_a = e_L × ρ_k
    for k in range(3):
        for L in range(3):
            a = 3 * k + L
            # e_L × ρ_k
            w1[0] = 0.0
            w1[1] = 0.0
            w1[2] = 0.0
            L1 = (L + 1) % 3
            L2 = (L + 2) % 3
            w1[L2] = R[k, L1]
            w1[L1] = -R[k, L2]
            for i in range(3):
                om[a, i] = Ai[i, 0] * w1[0] + Ai[i, 1] * w1[1] + Ai[i, 2] * w1[2]
            _cross(om[a], m0, t[a])
    if order < 2:
        return OK
    Uom = np.empty((9, 3))
    for a in range(9):
        for i in range(3):
            Uom[a, i] = U[i, 0] * om[a, 0] + U[i, 1] * om[a, 1] + U[i, 2] * om[a, 2]
    rho = np.empty(3)
    oxo = np.empty(3)
    e = np.empty(3)
    for k in range(3):
        for L in range(3):
            a = 3 * k + L
            for i in range(3):
                rho[i] = R[k, i]
            for m in range(3):
                for N in range(3):
                    b = 3 * m + N
                    if b < a:
                        continue
                    # rhs = -e_L × (ω_b × ρ_k) - (tr dU_b I - dU_b) ω_a,
                    # (tr dU_b I - dU_b) ω_a = R_mN ω_a - ρ_m ω_a[N] + ω_b × (U ω_a)
                    _cross(om[b], rho, w1)                       # ω_b × ρ_k
                    L1 = (L + 1) % 3
                    L2 = (L + 2) % 3
                    e[L] = 0.0                                   # e = -(e_L × w1)
                    e[L2] = -w1[L1]
                    e[L1] = w1[L2]
                    _cross(om[b], Uom[a], w2)                    # ω_b × (U ω_a)
                    oaN = om[a, N]
                    Rmn = R[m, N]
                    r0 = e[0] - Rmn * om[a, 0] + R[m, 0] * oaN - w2[0]
                    r1 = e[1] - Rmn * om[a, 1] + R[m, 1] * oaN - w2[1]
                    r2 = e[2] - Rmn * om[a, 2] + R[m, 2] * oaN - w2[2]
                    for i in range(3):
                        w1[i] = Ai[i, 0] * r0 + Ai[i, 1] * r1 + Ai[i, 2] * r2   # dω_ab
                    _cross(w1, m0, w2)                           # dω_ab × m0
                    _cross(om[b], t[a], oxo)                     # ω_b × (ω_a × m0)
                    for i in range(3):
                        v = oxo[i] + w2[i]
                        q[a, b, i] = v
                    if b != a:
                        # the mirror uses the same symmetric second derivative
                        for i in range(3):
                            q[b, a, i] = q[a, b, i]
    return OK


# ---------------------------------------------------------------- point -----------
@njit(cache=True)
def make_state():
    """Scratch arrays of one F-state (``f_state``) and of ``point_assemble``, as a tuple."""
    return (np.empty((3, 3)), np.empty(9), np.empty((9, 9)), np.empty((3, 3)), np.empty((3, 3)),
            np.empty((3, 3)), np.empty((9, 3)), np.empty((9, 3)), np.empty((9, 9, 3)),
            np.empty(3), np.empty(3), np.empty(3), np.empty(3), np.empty((9, 3)), np.empty((9, 3)),
            np.empty(3), np.empty((3, 3)), np.empty(3), np.empty(3))


@njit(cache=True)
def make_ff_scratch():
    """Scratch arrays of ``ff_block`` (and of the one-point moments of ``point_assemble``)."""
    return np.empty(3), np.empty((3, 3)), np.empty((3, 3)), np.empty(3), np.empty((3, 3)), np.empty((3, 3))


@njit(cache=True)
def f_state(x, params, sW, m0, has_rem, order, S):
    """Everything at F that does not depend on g: returns (status, J, W). ``params``: the cell's
    parameter row (κ and the elastic law, ``kernels.laws.law_of``); ``S`` from ``make_state``;
    the elastic part is skipped when sW == 0, the polar part without remanence."""
    K, dW, d2W, R, U, Ai, om, t, q, w1, w2, rm0, Kr, dr, Kdr, v, M, Hv, wv = S
    for a in range(9):
        if not math.isfinite(x[a]):
            return NOT_FINITE, np.nan, np.nan
    J = inverse3(x, K)
    if not math.isfinite(J):
        return NOT_FINITE, J, np.nan
    if J <= 0.0:
        return NONPOSITIVE_J2, J, np.nan
    W = 0.0
    if sW != 0.0:
        law, kappa, l1, l2, l3 = law_of(params)
        if law == LAW_PENG_LANDEL:
            W = elastic3d(x, J, K, kappa, order, dW, d2W)
        else:
            W, st = elastic3d_general(x, J, K, law, kappa, l1, l2, l3, order, dW, d2W)
            if st != OK:
                return st, J, np.nan
    if has_rem:
        st = polar_state(x, m0, order, R, U, Ai, om, t, q, w1, w2)
        if st != OK:
            return st, J, np.nan
        for i in range(3):
            rm0[i] = R[i, 0] * m0[0] + R[i, 1] * m0[1] + R[i, 2] * m0[2]
        for i in range(3):
            Kr[i] = K[i, 0] * rm0[0] + K[i, 1] * rm0[1] + K[i, 2] * rm0[2]
        for a in range(9):
            for i in range(3):
                dr[a, i] = R[i, 0] * t[a, 0] + R[i, 1] * t[a, 1] + R[i, 2] * t[a, 2]
            for i in range(3):
                Kdr[a, i] = K[i, 0] * dr[a, 0] + K[i, 1] * dr[a, 1] + K[i, 2] * dr[a, 2]
    for L in range(3):
        for N in range(3):
            M[L, N] = K[L, 0] * K[N, 0] + K[L, 1] * K[N, 1] + K[L, 2] * K[N, 2]
    return OK, J, W


@njit(cache=True)
def point_assemble(g, H0, c, sW, J, W, has_rem, order, S, grad, hess):
    """Energy density, gradient (12) and, if order >= 2, the F-g and g-g blocks of the Hessian
    (12, 12; both triangles) at g from an F-state (``f_state`` with the same S). The F-F block is
    ``ff_block``'s (from the moments of one point or of a cell's points). Returns e."""
    K, dW, d2W, R, U, Ai, om, t, q, w1, w2, rm0, Kr, dr, Kdr, v, M, Hv, wv = S
    for i in range(3):
        v[i] = K[0, i] * g[0] + K[1, i] * g[1] + K[2, i] * g[2]    # v = F^-T g
    h2 = 0.0
    for i in range(3):
        Hv[i] = H0[i] - v[i]
        h2 += Hv[i] * Hv[i]
    for L in range(3):
        wv[L] = K[L, 0] * Hv[0] + K[L, 1] * Hv[1] + K[L, 2] * Hv[2]  # w = F^-1 H
    cJ = c * J
    e = -0.5 * cJ * h2 + sW * W
    for k in range(3):
        for L in range(3):
            a = 3 * k + L
            gr = -0.5 * cJ * h2 * K[L, k] - cJ * v[k] * wv[L]
            if sW != 0.0:
                gr += sW * dW[a]
            grad[a] = gr
    for Jj in range(3):
        grad[9 + Jj] = cJ * wv[Jj]
    if has_rem:
        rH = rm0[0] * Hv[0] + rm0[1] * Hv[1] + rm0[2] * Hv[2]
        e -= rH
        for k in range(3):
            for L in range(3):
                a = 3 * k + L
                grad[a] += -(Hv[0] * dr[a, 0] + Hv[1] * dr[a, 1] + Hv[2] * dr[a, 2]) - v[k] * Kr[L]
        for Jj in range(3):
            grad[9 + Jj] += Kr[Jj]
    if order < 2:
        return e
    for k in range(3):
        for L in range(3):
            a = 3 * k + L
            for Jj in range(3):
                val = cJ * (wv[Jj] * K[L, k] + v[k] * M[L, Jj] - K[Jj, k] * wv[L])
                if has_rem:
                    val += Kdr[a, Jj] - K[Jj, k] * Kr[L]
                hess[a, 9 + Jj] = val
    for Jj in range(3):
        for Mm in range(3):
            hess[9 + Jj, 9 + Mm] = -cJ * M[Jj, Mm]
    for a in range(9):
        for Jj in range(3):
            hess[9 + Jj, a] = hess[a, 9 + Jj]
    return e


@njit(cache=True)
def point_ff(g, H0, c, sW, J, has_rem, S, SF, hess):
    """The F-F block of one point: ``ff_block`` with wt = 1, m1 = g, Qm = g gᵀ."""
    Qp = SF[5]
    for i in range(3):
        for j in range(3):
            Qp[i, j] = g[i] * g[j]
    ff_block(1.0, g, Qp, H0, c, sW, J, has_rem, S, SF, hess)


@njit(cache=True)
def ff_block(wt, m1, Qm, H0, c, sW, J, has_rem, S, SF, hess):
    """Σ_q w_q ∂²e/∂F² (g_q) into hess[:9, :9] (both triangles) from the moments of the points:
    wt = Σ w_q, m1 = Σ w_q g_q, Qm = Σ w_q g_q g_qᵀ (the F-F block is quadratic in g: v = F^-T g
    and w = F^-1 H are linear in g). A single point is wt = 1, m1 = g, Qm = g gᵀ."""
    K, dW, d2W, R, U, Ai, om, t, q, w1, w2, rm0, Kr, dr, Kdr, v, M, Hv, wv = S
    Ev, Evv, Evw, KH0, Qg, _ = SF
    cJ = c * J
    for i in range(3):
        Ev[i] = K[0, i] * m1[0] + K[1, i] * m1[1] + K[2, i] * m1[2]            # Σ w v
        KH0[i] = K[i, 0] * H0[0] + K[i, 1] * H0[1] + K[i, 2] * H0[2]
    # Evv = Kᵀ Qm K (Σ w v vᵀ); Evw = Σ w v wᵀ = Ev (K H0)ᵀ - Kᵀ Qm M
    for i in range(3):
        for j in range(3):
            Qg[i, j] = Qm[i, 0] * K[0, j] + Qm[i, 1] * K[1, j] + Qm[i, 2] * K[2, j]   # Qm K
    for i in range(3):
        for j in range(3):
            Evv[i, j] = K[0, i] * Qg[0, j] + K[1, i] * Qg[1, j] + K[2, i] * Qg[2, j]
    for i in range(3):
        for j in range(3):
            s = 0.0
            for P in range(3):
                s += K[P, i] * (Qm[P, 0] * M[0, j] + Qm[P, 1] * M[1, j] + Qm[P, 2] * M[2, j])
            Evw[i, j] = Ev[i] * KH0[j] - s
    eh2 = wt * (H0[0] * H0[0] + H0[1] * H0[1] + H0[2] * H0[2]) - 2.0 * (
        H0[0] * Ev[0] + H0[1] * Ev[1] + H0[2] * Ev[2]) + Evv[0, 0] + Evv[1, 1] + Evv[2, 2]
    hh = 0.5 * cJ * eh2
    if has_rem:
        # Rᵀ Σ w H contracts q_ab: H·d²R[a, b] m0 = (Rᵀ H)·q_ab
        for i in range(3):
            w1[i] = (R[0, i] * (wt * H0[0] - Ev[0]) + R[1, i] * (wt * H0[1] - Ev[1])
                     + R[2, i] * (wt * H0[2] - Ev[2]))
    for k in range(3):
        for L in range(3):
            a = 3 * k + L
            for m in range(3):
                for N in range(3):
                    b = 3 * m + N
                    if b < a:
                        continue
                    val = (-cJ * (Evw[m, N] * K[L, k] + Evw[k, L] * K[N, m])
                           - hh * (K[L, k] * K[N, m] - K[L, m] * K[N, k])
                           - cJ * Evv[k, m] * M[L, N]
                           + cJ * (Evw[m, L] * K[N, k] + Evw[k, N] * K[L, m]))
                    if sW != 0.0:
                        val += wt * sW * d2W[a, b]
                    if has_rem:
                        val += (-(w1[0] * q[a, b, 0] + w1[1] * q[a, b, 1] + w1[2] * q[a, b, 2])
                                - Ev[m] * Kdr[a, N] - Ev[k] * Kdr[b, L]
                                + Ev[m] * K[N, k] * Kr[L] + Ev[k] * K[L, m] * Kr[N])
                    hess[a, b] = val
                    hess[b, a] = val


@njit(cache=True)
def point_energy3d_into(x, g, H0, params, kind, order, grad, hess):
    """Energy density of a cell kind at one point (no gravity; see the element): returns
    (e, status); grad (12,), hess (12, 12) outputs (NaN on a bad status)."""
    c, m0x, m0z, sW = kind_coefficients(kind, params)
    m0 = np.array([m0x, 0.0, m0z])
    has_rem = m0x != 0.0 or m0z != 0.0
    S = make_state()
    SF = make_ff_scratch()
    ok = True
    for i in range(3):
        ok = ok and math.isfinite(g[i]) and math.isfinite(H0[i])
    st = OK if ok else NOT_FINITE
    J = np.nan
    W = np.nan
    if st == OK:
        st, J, W = f_state(x, params, sW, m0, has_rem, order, S)
    if st != OK:
        grad[:] = np.nan
        hess[:, :] = np.nan
        return np.nan, st
    e = point_assemble(g, H0, c, sW, J, W, has_rem, order, S, grad, hess)
    if order >= 2:
        point_ff(g, H0, c, sW, J, has_rem, S, SF, hess)
    if not math.isfinite(e):
        return e, NOT_FINITE
    return e, OK


def point_energy3d(F, g, H0, params, kind):
    """Python wrapper: (e, grad (12,), hess (12, 12), status) in the variables
    (F11, F12, F13, F21, …, F33, g1, g2, g3)."""
    x = np.ascontiguousarray(F, dtype=np.float64).reshape(9)
    grad = np.zeros(N_VAR)
    hess = np.zeros((N_VAR, N_VAR))
    e, st = point_energy3d_into(x, np.ascontiguousarray(g, dtype=np.float64),
                                np.ascontiguousarray(H0, dtype=np.float64), checked_row(params),
                                int(kind), 2, grad, hess)
    return e, grad, hess, st


def elastic_energy3d_law(F, kappa, law, law_params=()):
    """Python wrapper of ``elastic3d_law`` (law by name or code, checked by
    ``kernels.constants.check_law``): (W, dW/dF (3, 3), d²W/dF² (9, 9) row-major, status)."""
    code, (l1, l2, l3) = check_law(law, law_params, kappa)
    x = np.ascontiguousarray(F, dtype=np.float64).reshape(9)
    K = np.zeros((3, 3))
    J = inverse3(x, K)
    if not (J > 0.0):
        return np.nan, np.full((3, 3), np.nan), np.full((9, 9), np.nan), NONPOSITIVE_J2
    dW = np.zeros(9)
    d2W = np.zeros((9, 9))
    W, st = elastic3d_law(x, J, K, code, float(kappa), l1, l2, l3, 2, dW, d2W)
    return W, dW.reshape(3, 3), d2W, st


def polar_rotation3d(F):
    """Python wrapper of ``polar3``: (R (3, 3), iterations; -1 if not converged)."""
    R = np.zeros((3, 3))
    it = polar3(np.ascontiguousarray(F, dtype=np.float64).reshape(9), R)
    return R, it


def rotation_derivatives(F, m0, order=2):
    """Python wrapper of ``polar_state``: (R, U, dR m0 (9, 3), d²R m0 (9, 9, 3), status), the
    derivatives of R m0 wrt F flattened row-major."""
    x = np.ascontiguousarray(F, dtype=np.float64).reshape(9)
    m0 = np.ascontiguousarray(m0, dtype=np.float64)
    R, U, Ai = np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3))
    om, t, q = np.zeros((9, 3)), np.zeros((9, 3)), np.zeros((9, 9, 3))
    st = polar_state(x, m0, order, R, U, Ai, om, t, q, np.zeros(3), np.zeros(3))
    return R, U, t @ R.T, q @ R.T, st
