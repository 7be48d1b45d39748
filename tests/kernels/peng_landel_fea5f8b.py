"""Frozen copy of the Peng–Landel point kernels of commit fea5f8b (before the law library).

Verbatim (kernels/constitutive.py: phi_lambda, solve_lambda, phi_derivs, elastic_point;
kernels/constitutive3d.py: elastic3d), compiled here, so that test_laws can demand that law
code 0 stays bit-identical to them without the old tree at hand. Do not edit: a change here
would make that test compare the kernels with themselves.
"""
import math

import numpy as np
from numba import njit

from kernels.constants import LAMBDA_NOT_CONVERGED, NONPOSITIVE_J2, NOT_FINITE, OK

_M = -2.0 / 3.0
LAMBDA_MAX_IT = 100


@njit(cache=True)
def phi_lambda(J2, s, lam, kappa):
    """∂φ/∂λ and ∂²φ/∂λ² of the Peng–Landel energy at (J2, s = |F|², λ)."""
    J = lam * J2
    A = J ** _M
    I1 = s + lam * lam
    A_l = _M * A / lam
    A_ll = _M * (_M - 1.0) * A / (lam * lam)
    f = 0.5 * A_l * I1 + A * lam + kappa * (J - 1.0) * J2
    df = 0.5 * A_ll * I1 + 2.0 * lam * A_l + A + kappa * J2 * J2
    return f, df


@njit(cache=True)
def solve_lambda(J2, s, kappa):
    """Plane-stress out-of-plane stretch λ(F): root of ∂W_el/∂λ = 0.

    Safeguarded Newton (the root is bracketed: ∂φ/∂λ → -∞ as λ → 0+, → +∞ as λ → ∞,
    and is increasing): Newton steps that leave the current bracket are replaced by
    bisection (or doubling while no upper bound is known). Converged when a Newton
    step is below 1e-11 λ (quadratic convergence: the updated iterate is then exact
    to round-off) or the bracket has shrunk to round-off. From the initial guess
    (one exact Newton step from J = 1) this takes 2 evaluations of ∂φ/∂λ typically.

    Args:
        J2: det F (in-plane). s: |F|² (in-plane). kappa: K/G.

    Returns:
        (lam, status): status OK, NONPOSITIVE_J2, NOT_FINITE or LAMBDA_NOT_CONVERGED;
        lam is NaN unless status is OK.
    """
    if not (math.isfinite(J2) and math.isfinite(s) and math.isfinite(kappa)):
        return np.nan, NOT_FINITE
    if J2 <= 0.0:
        return np.nan, NONPOSITIVE_J2
    lam0 = 1.0 / J2
    # one Newton step from J = 1, where (λ J2)^(-2/3) = 1 exactly
    f0 = lam0 - (s + lam0 * lam0) / (3.0 * lam0)
    df0 = 10.0 / 9.0 * (s + lam0 * lam0) / (2.0 * lam0 * lam0) - 4.0 / 3.0 + 1.0 + kappa * J2 * J2
    lam = lam0 - f0 / df0
    if not (lam > 0.0):
        lam = lam0
    lo = 0.0
    hi = np.inf
    for _ in range(LAMBDA_MAX_IT):
        f, df = phi_lambda(J2, s, lam, kappa)
        if not math.isfinite(f):
            return np.nan, NOT_FINITE
        if f == 0.0:
            return lam, OK
        if f < 0.0:
            lo = lam
        else:
            hi = lam
        step = f / df
        if abs(step) <= 1e-11 * lam:
            # quadratic convergence: this Newton step lands on the root to round-off
            return lam - step, OK
        new = lam - step
        if not (new > lo and new < hi):
            new = 0.5 * (lo + hi) if hi < np.inf else 2.0 * max(lam, lo)
        if hi < np.inf and hi - lo <= 4e-16 * hi:
            return 0.5 * (lo + hi), OK
        lam = new
    return np.nan, LAMBDA_NOT_CONVERGED


@njit(cache=True)
def phi_derivs(J2, s, lam, kappa):
    """φ and its partial derivatives in (J2, s, λ) up to second order.

    Returns (phi, phi_J, phi_s, phi_l, phi_JJ, phi_Js, phi_Jl, phi_sl, phi_ll);
    φ_ss = 0 (φ is linear in s).
    """
    J = lam * J2
    A = J ** _M
    I1 = s + lam * lam
    A_J = _M * A / J2
    A_l = _M * A / lam
    A_JJ = _M * (_M - 1.0) * A / (J2 * J2)
    A_ll = _M * (_M - 1.0) * A / (lam * lam)
    A_Jl = _M * _M * A / (J2 * lam)
    phi = 0.5 * A * I1 - 1.5 + 0.5 * kappa * (J - 1.0) ** 2
    phi_J = 0.5 * A_J * I1 + kappa * (J - 1.0) * lam
    phi_s = 0.5 * A
    phi_l = 0.5 * A_l * I1 + A * lam + kappa * (J - 1.0) * J2
    phi_JJ = 0.5 * A_JJ * I1 + kappa * lam * lam
    phi_Js = 0.5 * A_J
    phi_Jl = 0.5 * A_Jl * I1 + A_J * lam + kappa * (2.0 * J - 1.0)
    phi_sl = 0.5 * A_l
    phi_ll = 0.5 * A_ll * I1 + 2.0 * lam * A_l + A + kappa * J2 * J2
    return phi, phi_J, phi_s, phi_l, phi_JJ, phi_Js, phi_Jl, phi_sl, phi_ll


@njit(cache=True)
def elastic_point(x, kappa, order, dW, d2W):
    """Condensed plane-stress energy W(F), stress dW/dF (into ``dW`` (4,)) and, if
    ``order`` >= 2, the condensed tangent d²W/dF² (into ``d2W`` (4, 4)).

    Args:
        x: F flattened (F11, F12, F21, F22). kappa: K/G. order: 1 or 2.

    Returns:
        (W, lam, status); W is NaN unless status is OK.
    """
    J2 = x[0] * x[3] - x[1] * x[2]
    s = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]
    lam, st = solve_lambda(J2, s, kappa)
    if st != OK:
        return np.nan, lam, st
    phi, p_J, p_s, p_l, p_JJ, p_Js, p_Jl, p_sl, p_ll = phi_derivs(J2, s, lam, kappa)
    C0 = x[3]
    C1 = -x[2]
    C2 = -x[1]
    C3 = x[0]
    dW[0] = p_J * C0 + 2.0 * p_s * x[0]
    dW[1] = p_J * C1 + 2.0 * p_s * x[1]
    dW[2] = p_J * C2 + 2.0 * p_s * x[2]
    dW[3] = p_J * C3 + 2.0 * p_s * x[3]
    if order >= 2:
        C = (C0, C1, C2, C3)
        wl = (p_Jl * C0 + 2.0 * p_sl * x[0], p_Jl * C1 + 2.0 * p_sl * x[1],
              p_Jl * C2 + 2.0 * p_sl * x[2], p_Jl * C3 + 2.0 * p_sl * x[3])
        inv_ll = 1.0 / p_ll
        for i in range(4):
            for j in range(4):
                d2W[i, j] = (p_JJ * C[i] * C[j] + 2.0 * p_Js * (C[i] * x[j] + x[i] * C[j])
                             - wl[i] * wl[j] * inv_ll)
            d2W[i, i] += 2.0 * p_s
        d2W[0, 3] += p_J
        d2W[3, 0] += p_J
        d2W[1, 2] -= p_J
        d2W[2, 1] -= p_J
    return phi, lam, OK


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
