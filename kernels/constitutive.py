"""Point kernels of the plane-stress magnetoelastic energy (dimensionless, G = 1).

Conventions: F is passed flattened as ``x = (F11, F12, F21, F22)``; g = ∇ψ (reference
gradient, 2-vector); all derivatives are exact (hand-derived chain rule, or exact
second-order jets from ``kernels.jets``), never finite differences.

Elastic (Peng–Landel, model.md "Energy")::

    W_el(F, λ) = ½ (J^(-2/3) I1 - 3) + κ/2 (J - 1)²,  J = λ J2,  I1 = |F|² + λ²

written as φ(J2, s, λ) with J2 = det F and s = |F|². Plane stress: λ(F) solves
∂φ/∂λ = 0 (φ is strictly convex in λ > 0, so the root is unique); condensed energy
W(F) = φ(J2, s, λ(F)), stress dW/dF = ∂φ/∂F, tangent W_FF - W_Fλ W_Fλᵀ / W_λλ.

The other laws of ``kernels.laws`` (W = Ψ(Ī1, Ī2) + κ/2 (J - 1)²) are still φ(J2, s, λ), with
I1 = s + λ², I2 = J2² + λ² s: ``phi_derivs_law``, ``solve_lambda_law``, ``elastic_point_law``
(law code first; code 0 runs the Peng–Landel functions above unchanged), and ``*_row`` forms
that read the law from a parameter row (``kernels.laws.law_of``). Now φ_ss ≠ 0 (Yeoh, Gent).

Magnetic (``c`` = 1 + χ0 in the beam, 1 in air; m0 the reference remanence)::

    e_mag(F, g) = -½ c J2 |H|² - (R m0)·H,   H = H0 - F^(-T) g,

R the polar rotation of F. For fixed F it is exactly quadratic in g,
``e_mag = α(F) + β(F)·g + ½ gᵀ Γ(F) g`` with (C = cof F, F = R U)::

    α = -½ c J2 |H0|² - (R m0)·H0
    β = c Cᵀ H0 + F^(-1) R m0 = c Cᵀ H0 + U^(-1) m0,  U^(-1) = (I + CᵀC/J2) / d
    Γ = -c CᵀC / J2

(d = sqrt((F11+F22)² + (F21-F12)²) = tr U). ``magnetic_point`` evaluates the direct
formula with 6-variable jets; ``magnetic_coefficients`` the α, β, Γ form with
4-variable jets (used by the element kernels). The two are independent code paths
and are checked against each other in the tests.

>>> import numpy as np
>>> from kernels.constants import BEAM
>>> from kernels.constants import param_row
>>> e, grad, hess, st = point_energy(np.eye(2), np.zeros(2), np.zeros(2),
...                                  param_row(150.0, 0.5, 0.0, 0.0, 1e-5), BEAM)
>>> abs(e) < 1e-14, float(abs(grad).max()) < 1e-13, st
(True, True, 0)
"""
import math

import numpy as np
from numba import njit

from .constants import (AIR_EXT, AIR_PAPER, BEAM, LAMBDA_NOT_CONVERGED, LAW_GENT, LAW_INADMISSIBLE,
                        LAW_PENG_LANDEL, NONPOSITIVE_J2, NOT_FINITE, OK, P_A, P_CHI0, P_GR, P_MR, P_MRZ,
                        check_law, checked_row)
from .jets import jab, jfun, jlin, jmul, jscale, jvar
from .laws import iso_energy, law_of, needs_lambda_floor, uses_I2

_M = -2.0 / 3.0
LAMBDA_MAX_IT = 100

# jet slots of magnetic_coefficients (jets over the 4 components of F)
JA, JB0, JB1, JG00, JG01, JG11 = 0, 1, 2, 3, 4, 5
N_JETS = 15


# ---------------------------------------------------------------- elastic -------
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


def elastic_energy(F, kappa):
    """Python wrapper: (W, dW/dF (2, 2), d²W/dF² (4, 4) in flattened order, λ, status)."""
    x = np.ascontiguousarray(F, dtype=np.float64).reshape(4)
    dW = np.zeros(4)
    d2W = np.zeros((4, 4))
    W, lam, st = elastic_point(x, float(kappa), 2, dW, d2W)
    return W, dW.reshape(2, 2), d2W, lam, st


# ---------------------------------------------------------------- the law library --
@njit(cache=True, inline="always")
def _pow_derivs(p, J2, lam):
    """(λ J2)^p and its derivatives in (J2, λ): (A, A_J, A_l, A_JJ, A_Jl, A_ll)."""
    A = (lam * J2) ** p
    return (A, p * A / J2, p * A / lam, p * (p - 1.0) * A / (J2 * J2), p * p * A / (J2 * lam),
            p * (p - 1.0) * A / (lam * lam))


@njit(cache=True, inline="always")
def _chain2(p1, p2, p11, p12, p22, a1, a2, b1, b2, h1, h2):
    """∂²Ψ(Ī1, Ī2)/∂u∂v from ∂Ī/∂u = (a1, a2), ∂Ī/∂v = (b1, b2), ∂²Ī/∂u∂v = (h1, h2)."""
    return p1 * h1 + p2 * h2 + p11 * a1 * b1 + p12 * (a1 * b2 + a2 * b1) + p22 * a2 * b2


@njit(cache=True)
def phi_lambda_law(J2, s, lam, kappa, law, l1, l2, l3):
    """∂φ/∂λ and ∂²φ/∂λ² of a law at (J2, s, λ), for the λ solve.

    Returns:
        (status, f, df, side): status OK, or LAW_INADMISSIBLE outside the law's domain (Gent),
        when ``side`` says where the domain is: Ī1 is convex in λ, so λ is left of the
        admissible interval if ∂Ī1/∂λ < 0 (side -1) and right of it otherwise (side +1).
    """
    A, A_J, A_l, A_JJ, A_Jl, A_ll = _pow_derivs(_M, J2, lam)
    B1 = s + lam * lam
    i1 = A * B1
    i1_l = A_l * B1 + 2.0 * lam * A
    i1_ll = A_ll * B1 + 4.0 * lam * A_l + 2.0 * A
    i2 = 0.0
    i2_l = 0.0
    i2_ll = 0.0
    if uses_I2(law):
        D, D_J, D_l, D_JJ, D_Jl, D_ll = _pow_derivs(2.0 * _M, J2, lam)
        B2 = J2 * J2 + lam * lam * s
        i2 = D * B2
        i2_l = D_l * B2 + 2.0 * lam * s * D
        i2_ll = D_ll * B2 + 4.0 * lam * s * D_l + 2.0 * s * D
    st, psi, p1, p2, p11, p12, p22 = iso_energy(law, l1, l2, l3, i1, i2)
    if st != OK:
        return st, np.nan, np.nan, -1 if i1_l < 0.0 else 1
    J = lam * J2
    f = p1 * i1_l + p2 * i2_l + kappa * (J - 1.0) * J2
    df = _chain2(p1, p2, p11, p12, p22, i1_l, i2_l, i1_l, i2_l, i1_ll, i2_ll) + kappa * J2 * J2
    return OK, f, df, 0


@njit(cache=True)
def solve_lambda_law(J2, s, kappa, law, l1, l2, l3):
    """Plane-stress out-of-plane stretch λ(F) of a law: the minimiser of φ(J2, s, ·).

    Code 0 is ``solve_lambda`` (unchanged). Otherwise the same safeguarded, bracketed Newton,
    started at J = 1, with three additions (docs/material-laws.md, "The λ solve"):

    - Gent: no admissible λ at all if min_λ Ī1 = 3 (s / (2 J2))^(2/3) >= 3 + Jm
      (LAW_INADMISSIBLE); an iterate outside the admissible interval moves the bracket end
      on its side (``phi_lambda_law``'s ``side``) and the next iterate is a bisection.
    - Mooney–Rivlin with C01 > 0, Yeoh with C20 < 0 (``needs_lambda_floor``): φ is not convex
      in λ everywhere, but every critical point with J > 1/4 is a strict minimum, so there
      is at most one there: the bracket starts at λ = 1/(4 J2), and if ∂φ/∂λ >= 0 already
      there the status is LAMBDA_NOT_CONVERGED (no admissible root).
    - a Newton step with ∂²φ/∂λ² <= 0 is replaced by bisection.

    Returns:
        (lam, status), lam NaN unless status is OK.
    """
    if law == LAW_PENG_LANDEL:
        return solve_lambda(J2, s, kappa)
    if not (math.isfinite(J2) and math.isfinite(s) and math.isfinite(kappa) and math.isfinite(l1)
            and math.isfinite(l2) and math.isfinite(l3)):
        return np.nan, NOT_FINITE
    if J2 <= 0.0:
        return np.nan, NONPOSITIVE_J2
    if law < 0:
        return np.nan, LAW_INADMISSIBLE
    if law == LAW_GENT and not (3.0 * ((s / (2.0 * J2)) ** (2.0 / 3.0) - 1.0) < l1):
        return np.nan, LAW_INADMISSIBLE
    lo = 0.0
    hi = np.inf
    if needs_lambda_floor(law, l1, l2):
        lo = 0.25 / J2
        st, f, df, side = phi_lambda_law(J2, s, lo, kappa, law, l1, l2, l3)
        if st != OK or not (f < 0.0):
            return np.nan, LAMBDA_NOT_CONVERGED
    lam = 1.0 / J2
    for _ in range(LAMBDA_MAX_IT):
        st, f, df, side = phi_lambda_law(J2, s, lam, kappa, law, l1, l2, l3)
        if st != OK:
            if side < 0:
                lo = lam
            else:
                hi = lam
            lam = 0.5 * (lo + hi) if hi < np.inf else 2.0 * max(lam, lo)
            continue
        if not math.isfinite(f):
            return np.nan, NOT_FINITE
        if f == 0.0:
            return lam, OK
        if f < 0.0:
            lo = lam
        else:
            hi = lam
        new = np.nan
        if df > 0.0:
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
def phi_derivs_law(J2, s, lam, kappa, law, l1, l2, l3):
    """φ of a law and its partial derivatives in (J2, s, λ) up to second order.

    Returns (status, phi, phi_J, phi_s, phi_l, phi_JJ, phi_Js, phi_Jl, phi_ss, phi_sl, phi_ll);
    status LAW_INADMISSIBLE (values NaN) outside the law's domain. Code 0 is ``phi_derivs``
    (φ_ss = 0).
    """
    if law == LAW_PENG_LANDEL:
        phi, p_J, p_s, p_l, p_JJ, p_Js, p_Jl, p_sl, p_ll = phi_derivs(J2, s, lam, kappa)
        return OK, phi, p_J, p_s, p_l, p_JJ, p_Js, p_Jl, 0.0, p_sl, p_ll
    # Ī1 = A (s + λ²), A = (λ J2)^(-2/3); derivatives by the product rule
    A, A_J, A_l, A_JJ, A_Jl, A_ll = _pow_derivs(_M, J2, lam)
    B1 = s + lam * lam
    i1 = A * B1
    i1_J = A_J * B1
    i1_s = A
    i1_l = A_l * B1 + 2.0 * lam * A
    i1_JJ = A_JJ * B1
    i1_Js = A_J
    i1_Jl = A_Jl * B1 + 2.0 * lam * A_J
    i1_sl = A_l
    i1_ll = A_ll * B1 + 4.0 * lam * A_l + 2.0 * A
    # Ī2 = D (J2² + λ² s), D = (λ J2)^(-4/3) (Ī2_ss = 0 as Ī1_ss)
    i2 = i2_J = i2_s = i2_l = i2_JJ = i2_Js = i2_Jl = i2_sl = i2_ll = 0.0
    if uses_I2(law):
        D, D_J, D_l, D_JJ, D_Jl, D_ll = _pow_derivs(2.0 * _M, J2, lam)
        B2 = J2 * J2 + lam * lam * s
        l2s = lam * lam
        i2 = D * B2
        i2_J = D_J * B2 + 2.0 * J2 * D
        i2_s = l2s * D
        i2_l = D_l * B2 + 2.0 * lam * s * D
        i2_JJ = D_JJ * B2 + 4.0 * J2 * D_J + 2.0 * D
        i2_Js = l2s * D_J
        i2_Jl = D_Jl * B2 + 2.0 * lam * s * D_J + 2.0 * J2 * D_l
        i2_sl = l2s * D_l + 2.0 * lam * D
        i2_ll = D_ll * B2 + 4.0 * lam * s * D_l + 2.0 * s * D
    st, psi, p1, p2, p11, p12, p22 = iso_energy(law, l1, l2, l3, i1, i2)
    if st != OK:
        nan = np.nan
        return st, nan, nan, nan, nan, nan, nan, nan, nan, nan, nan
    J = lam * J2
    U1 = kappa * (J - 1.0)
    phi = psi + 0.5 * kappa * (J - 1.0) ** 2
    phi_J = p1 * i1_J + p2 * i2_J + U1 * lam
    phi_s = p1 * i1_s + p2 * i2_s
    phi_l = p1 * i1_l + p2 * i2_l + U1 * J2
    phi_JJ = _chain2(p1, p2, p11, p12, p22, i1_J, i2_J, i1_J, i2_J, i1_JJ, i2_JJ) + kappa * lam * lam
    phi_Js = _chain2(p1, p2, p11, p12, p22, i1_J, i2_J, i1_s, i2_s, i1_Js, i2_Js)
    phi_Jl = _chain2(p1, p2, p11, p12, p22, i1_J, i2_J, i1_l, i2_l, i1_Jl, i2_Jl) + kappa * (2.0 * J - 1.0)
    phi_ss = _chain2(p1, p2, p11, p12, p22, i1_s, i2_s, i1_s, i2_s, 0.0, 0.0)
    phi_sl = _chain2(p1, p2, p11, p12, p22, i1_s, i2_s, i1_l, i2_l, i1_sl, i2_sl)
    phi_ll = _chain2(p1, p2, p11, p12, p22, i1_l, i2_l, i1_l, i2_l, i1_ll, i2_ll) + kappa * J2 * J2
    return OK, phi, phi_J, phi_s, phi_l, phi_JJ, phi_Js, phi_Jl, phi_ss, phi_sl, phi_ll


@njit(cache=True)
def elastic_point_general(x, law, kappa, l1, l2, l3, order, dW, d2W):
    """``elastic_point_law`` for the laws other than code 0 (a separate function, so that the
    code-0 path of the callers stays as small as ``elastic_point`` and is inlined as before)."""
    J2 = x[0] * x[3] - x[1] * x[2]
    s = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3]
    lam, st = solve_lambda_law(J2, s, kappa, law, l1, l2, l3)
    if st != OK:
        return np.nan, lam, st
    st, phi, p_J, p_s, p_l, p_JJ, p_Js, p_Jl, p_ss, p_sl, p_ll = phi_derivs_law(J2, s, lam, kappa, law,
                                                                                l1, l2, l3)
    if st != OK:
        return np.nan, lam, st
    if not (p_ll > 0.0):
        return np.nan, lam, LAMBDA_NOT_CONVERGED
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
                             + 4.0 * p_ss * x[i] * x[j] - wl[i] * wl[j] * inv_ll)
            d2W[i, i] += 2.0 * p_s
        d2W[0, 3] += p_J
        d2W[3, 0] += p_J
        d2W[1, 2] -= p_J
        d2W[2, 1] -= p_J
    return phi, lam, OK


@njit(cache=True)
def elastic_point_law(x, law, kappa, l1, l2, l3, order, dW, d2W):
    """``elastic_point`` for a law code and its shape parameters (``kernels.laws``).

    Code 0 calls ``elastic_point`` itself (bit-identical to it). The others: as there, plus the
    φ_ss term of s = |F|² in the tangent (4 φ_ss F ⊗ F). The condensation needs a strict
    minimum in λ: ∂²φ/∂λ² <= 0 at the solved λ gives LAMBDA_NOT_CONVERGED.

    Returns:
        (W, lam, status); W is NaN unless status is OK.
    """
    if law == LAW_PENG_LANDEL:
        return elastic_point(x, kappa, order, dW, d2W)
    return elastic_point_general(x, law, kappa, l1, l2, l3, order, dW, d2W)


# the row forms are what the element kernels call: inlined (Numba IR) so that the code-0 path
# costs one length check and one comparison more than a direct call of elastic_point
@njit(cache=True, inline="always")
def elastic_point_row(x, params, order, dW, d2W):
    """``elastic_point_law`` with the law and κ of a parameter row (``kernels.laws.law_of``)."""
    law, kappa, l1, l2, l3 = law_of(params)
    if law == LAW_PENG_LANDEL:
        return elastic_point(x, kappa, order, dW, d2W)
    return elastic_point_general(x, law, kappa, l1, l2, l3, order, dW, d2W)


@njit(cache=True, inline="always")
def solve_lambda_row(J2, s, params):
    """``solve_lambda_law`` with the law and κ of a parameter row."""
    law, kappa, l1, l2, l3 = law_of(params)
    if law == LAW_PENG_LANDEL:
        return solve_lambda(J2, s, kappa)
    return solve_lambda_law(J2, s, kappa, law, l1, l2, l3)


def elastic_energy_law(F, kappa, law, law_params=()):
    """Python wrapper of ``elastic_point_law`` (law by name or code, checked by
    ``kernels.constants.check_law``): (W, dW/dF (2, 2), d²W/dF² (4, 4), λ, status)."""
    code, (l1, l2, l3) = check_law(law, law_params, kappa)
    x = np.ascontiguousarray(F, dtype=np.float64).reshape(4)
    dW = np.zeros(4)
    d2W = np.zeros((4, 4))
    W, lam, st = elastic_point_law(x, code, float(kappa), l1, l2, l3, 2, dW, d2W)
    return W, dW.reshape(2, 2), d2W, lam, st


# ---------------------------------------------------------------- polar rotation --
@njit(cache=True)
def _rot_derivs(a, b):
    """d, and derivatives in (a, b) of r1 = a/d, r2 = b/d and 1/d (up to 2nd order)."""
    d2 = a * a + b * b
    d = math.sqrt(d2)
    d3 = d2 * d
    d5 = d3 * d2
    r1 = (a / d, b * b / d3, -a * b / d3, -3.0 * a * b * b / d5,
          b * (2.0 * a * a - b * b) / d5, a * (2.0 * b * b - a * a) / d5)
    r2 = (b / d, -a * b / d3, a * a / d3, b * (2.0 * a * a - b * b) / d5,
          a * (2.0 * b * b - a * a) / d5, -3.0 * a * a * b / d5)
    rd = (1.0 / d, -a / d3, -b / d3, (2.0 * a * a - b * b) / d5, 3.0 * a * b / d5,
          (2.0 * b * b - a * a) / d5)
    return d, r1, r2, rd


@njit(cache=True)
def polar_rotation(x):
    """(cos, sin) of the polar rotation R of F (x = F flattened), closed form of model.md."""
    a = x[0] + x[3]
    b = x[2] - x[1]
    d = math.sqrt(a * a + b * b)
    return a / d, b / d


# ---------------------------------------------------------------- magnetic --------
@njit(cache=True)
def field_jets(x, g, H0, order, V, G, H):
    """6-variable jets (F11, F12, F21, F22, g1, g2) of J2 (slot 6), H = H0 - F^(-T) g (slots 11,
    12) and |H|² (slot 13) in scratch jets of 24 slots (slots 0-10 used on the way)."""
    n = 6
    for i in range(4):
        jvar(V, G, H, i, n, i, x[i], order)
    jvar(V, G, H, 4, n, 4, g[0], order)
    jvar(V, G, H, 5, n, 5, g[1], order)
    jmul(V, G, H, 0, 3, 6, n, order)
    jmul(V, G, H, 1, 2, 7, n, order)
    jlin(V, G, H, 6, 7, 1.0, -1.0, 0.0, 6, n, order)           # J2
    J2 = V[6]
    jfun(V, G, H, 6, 8, n, order, 1.0 / J2, -1.0 / J2 ** 2, 2.0 / J2 ** 3)  # 1/J2
    jmul(V, G, H, 3, 4, 9, n, order)
    jmul(V, G, H, 2, 5, 10, n, order)
    jlin(V, G, H, 9, 10, 1.0, -1.0, 0.0, 9, n, order)          # v1 = (cof F g)_1
    jmul(V, G, H, 0, 5, 10, n, order)
    jmul(V, G, H, 1, 4, 11, n, order)
    jlin(V, G, H, 10, 11, 1.0, -1.0, 0.0, 10, n, order)        # v2 = (cof F g)_2
    jmul(V, G, H, 9, 8, 11, n, order)
    jscale(V, G, H, 11, -1.0, H0[0], 11, n, order)             # H1
    jmul(V, G, H, 10, 8, 12, n, order)
    jscale(V, G, H, 12, -1.0, H0[1], 12, n, order)             # H2
    jmul(V, G, H, 11, 11, 13, n, order)
    jmul(V, G, H, 12, 12, 14, n, order)
    jlin(V, G, H, 13, 14, 1.0, 1.0, 0.0, 13, n, order)         # |H|^2


@njit(cache=True)
def magnetic_point(x, g, H0, c, m0, order, grad, hess):
    """Magnetic density -½ c J2 |H|² - (R m0)·H from the direct formula (6-var jets).

    Args:
        x: F flattened (4,). g: ∇ψ (2,). H0: applied field (2,). c: 1 + χ0 or 1.
        m0: reference remanence (2,). order: 1 (gradient) or 2 (and Hessian).
        grad (6,), hess (6, 6): outputs, variables ordered (F11, F12, F21, F22, g1, g2).

    Returns:
        e (float). The caller guarantees det F > 0.
    """
    n = 6
    V = np.empty(24)
    G = np.empty((24, n))
    H = np.empty((24, n, n))
    field_jets(x, g, H0, order, V, G, H)
    jmul(V, G, H, 6, 13, 14, n, order)                         # J2 |H|^2
    jlin(V, G, H, 14, 14, -0.5 * c, 0.0, 0.0, 20, n, order)
    if m0[0] != 0.0 or m0[1] != 0.0:
        a = x[0] + x[3]
        b = x[2] - x[1]
        d, r1, r2, rd = _rot_derivs(a, b)
        jab(V, G, H, 15, n, order, r1[0], r1[1], r1[2], r1[3], r1[4], r1[5])  # cos
        jab(V, G, H, 16, n, order, r2[0], r2[1], r2[2], r2[3], r2[4], r2[5])  # sin
        jlin(V, G, H, 15, 16, m0[0], -m0[1], 0.0, 17, n, order)  # (R m0)_1
        jlin(V, G, H, 16, 15, m0[0], m0[1], 0.0, 18, n, order)   # (R m0)_2
        jmul(V, G, H, 17, 11, 19, n, order)
        jmul(V, G, H, 18, 12, 21, n, order)
        jlin(V, G, H, 19, 21, 1.0, 1.0, 0.0, 19, n, order)       # (R m0).H
        jlin(V, G, H, 20, 19, 1.0, -1.0, 0.0, 20, n, order)
    for i in range(n):
        grad[i] = G[20, i]
        if order >= 2:
            for j in range(n):
                hess[i, j] = H[20, i, j]
    return V[20]


@njit(cache=True)
def _fill_quadratic(V, G, H, k, val, g0, g1, g2, g3, order):
    V[k] = val
    G[k, 0] = g0
    G[k, 1] = g1
    G[k, 2] = g2
    G[k, 3] = g3
    if order >= 2:
        for i in range(4):
            for j in range(4):
                H[k, i, j] = 0.0


@njit(cache=True)
def magnetic_coefficients(x, c, m0, H0, order, V, G, H):
    """Jets over F (4 variables) of α, β, Γ with e_mag = α + β·g + ½ gᵀΓg (exact).

    Results in slots JA (α), JB0, JB1 (β), JG00, JG01, JG11 (Γ, symmetric) of the
    scratch jets ``V (N_JETS,)``, ``G (N_JETS, 4)``, ``H (N_JETS, 4, 4)``. The caller
    guarantees det F > 0. m0 = (0, 0) skips the remanence terms.
    """
    n = 4
    h0 = H0[0]
    h1 = H0[1]
    J2 = x[0] * x[3] - x[1] * x[2]
    # J2 (slot 6)
    _fill_quadratic(V, G, H, 6, J2, x[3], -x[2], -x[1], x[0], order)
    if order >= 2:
        H[6, 0, 3] = 1.0
        H[6, 3, 0] = 1.0
        H[6, 1, 2] = -1.0
        H[6, 2, 1] = -1.0
    jfun(V, G, H, 6, 7, n, order, 1.0 / J2, -1.0 / J2 ** 2, 2.0 / J2 ** 3)
    # q1 = F12² + F22², q2 = F11 F12 + F21 F22, q3 = F11² + F21²: CᵀC = [[q1, -q2], [-q2, q3]]
    _fill_quadratic(V, G, H, 8, x[1] * x[1] + x[3] * x[3], 0.0, 2.0 * x[1], 0.0, 2.0 * x[3], order)
    _fill_quadratic(V, G, H, 9, x[0] * x[1] + x[2] * x[3], x[1], x[0], x[3], x[2], order)
    _fill_quadratic(V, G, H, 10, x[0] * x[0] + x[2] * x[2], 2.0 * x[0], 0.0, 2.0 * x[2], 0.0, order)
    if order >= 2:
        H[8, 1, 1] = 2.0
        H[8, 3, 3] = 2.0
        H[9, 0, 1] = 1.0
        H[9, 1, 0] = 1.0
        H[9, 2, 3] = 1.0
        H[9, 3, 2] = 1.0
        H[10, 0, 0] = 2.0
        H[10, 2, 2] = 2.0
    jmul(V, G, H, 8, 7, 8, n, order)      # t1 = q1 / J2
    jmul(V, G, H, 9, 7, 9, n, order)      # t2 = q2 / J2
    jmul(V, G, H, 10, 7, 10, n, order)    # t3 = q3 / J2
    jscale(V, G, H, 8, -c, 0.0, JG00, n, order)
    jscale(V, G, H, 9, c, 0.0, JG01, n, order)
    jscale(V, G, H, 10, -c, 0.0, JG11, n, order)
    # alpha_e = -½ c |H0|² J2 ; beta_e = c Cᵀ H0 (linear in F)
    jscale(V, G, H, 6, -0.5 * c * (h0 * h0 + h1 * h1), 0.0, JA, n, order)
    _fill_quadratic(V, G, H, JB0, c * (x[3] * h0 - x[1] * h1), 0.0, -c * h1, 0.0, c * h0, order)
    _fill_quadratic(V, G, H, JB1, c * (-x[2] * h0 + x[0] * h1), c * h1, 0.0, -c * h0, 0.0, order)
    if m0[0] != 0.0 or m0[1] != 0.0:
        a = x[0] + x[3]
        b = x[2] - x[1]
        d, r1, r2, rd = _rot_derivs(a, b)
        jab(V, G, H, 11, n, order, rd[0], rd[1], rd[2], rd[3], rd[4], rd[5])   # 1/d
        # U^-1 m0 = (m0 + T m0)/d, T = [[t1, -t2], [-t2, t3]]
        jlin(V, G, H, 8, 9, m0[0], -m0[1], m0[0], 12, n, order)
        jmul(V, G, H, 12, 11, 12, n, order)
        jlin(V, G, H, 9, 10, -m0[0], m0[1], m0[1], 13, n, order)
        jmul(V, G, H, 13, 11, 13, n, order)
        jlin(V, G, H, JB0, 12, 1.0, 1.0, 0.0, JB0, n, order)
        jlin(V, G, H, JB1, 13, 1.0, 1.0, 0.0, JB1, n, order)
        # alpha_rem = -(R m0).H0 = -(A a + B b)/d
        Am = m0[0] * h0 + m0[1] * h1
        Bm = m0[0] * h1 - m0[1] * h0
        jab(V, G, H, 14, n, order,
            -(Am * r1[0] + Bm * r2[0]), -(Am * r1[1] + Bm * r2[1]), -(Am * r1[2] + Bm * r2[2]),
            -(Am * r1[3] + Bm * r2[3]), -(Am * r1[4] + Bm * r2[4]), -(Am * r1[5] + Bm * r2[5]))
        jlin(V, G, H, JA, 14, 1.0, 1.0, 0.0, JA, n, order)


# ---------------------------------------------------------------- combined --------
@njit(cache=True)
def kind_coefficients(kind, params):
    """(c, m0x, m0y, elastic factor) of a cell kind: beam (1+χ0, Mr_x, Mr_z, G_r), air ext
    (1, 0, 0, 0), air paper (1, 0, 0, A)."""
    if kind == BEAM:
        return 1.0 + params[P_CHI0], params[P_MR], params[P_MRZ], params[P_GR]
    if kind == AIR_PAPER:
        return 1.0, 0.0, 0.0, params[P_A]
    return 1.0, 0.0, 0.0, 0.0


@njit(cache=True)
def point_energy_into(x, g, H0, params, kind, order, grad, hess):
    """Energy density of a cell kind at one point (no gravity: that is on u, see element).

    beam: G_r W(F) - ½(1+χ0) J2|H|² - (R m0)·H, m0 = (Mr_x, Mr_z); air ext: -½ J2 |H|²;
    air paper: A W(F) - ½ J2 |H|². Outputs grad (6,), hess (6, 6) in the variables
    (F11, F12, F21, F22, g1, g2). Returns (e, status); on a bad status e, grad and hess
    are NaN (never silently: the status says so).
    """
    ok = True
    for i in range(4):
        ok = ok and math.isfinite(x[i])
    ok = ok and math.isfinite(g[0]) and math.isfinite(g[1])
    ok = ok and math.isfinite(H0[0]) and math.isfinite(H0[1])
    st = OK
    if not ok:
        st = NOT_FINITE
    elif x[0] * x[3] - x[1] * x[2] <= 0.0:
        st = NONPOSITIVE_J2
    c, m0x, m0y, sW = kind_coefficients(kind, params)
    dW = np.zeros(4)
    d2W = np.zeros((4, 4))
    W = 0.0
    if st == OK and sW != 0.0:
        W, lam, st = elastic_point_row(x, params, order, dW, d2W)
    if st != OK:
        grad[:] = np.nan
        hess[:, :] = np.nan
        return np.nan, st
    m0 = np.array([m0x, m0y])
    e = magnetic_point(x, g, H0, c, m0, order, grad, hess)
    if sW != 0.0:
        e += sW * W
        for i in range(4):
            grad[i] += sW * dW[i]
            if order >= 2:
                for j in range(4):
                    hess[i, j] += sW * d2W[i, j]
    if not math.isfinite(e):
        return e, NOT_FINITE
    return e, OK


def point_energy(F, g, H0, params, kind):
    """Python wrapper of ``point_energy_into``.

    Args:
        F: (2, 2) or flattened (4,) deformation gradient. g: ∇ψ (2,). H0: (2,).
        params: see ``kernels.constants``. kind: BEAM, AIR_EXT or AIR_PAPER.

    Returns:
        (e, grad (6,), hess (6, 6), status), variables (F11, F12, F21, F22, g1, g2).
    """
    x = np.ascontiguousarray(F, dtype=np.float64).reshape(4)
    grad = np.zeros(6)
    hess = np.zeros((6, 6))
    e, st = point_energy_into(x, np.asarray(g, dtype=np.float64), np.asarray(H0, dtype=np.float64),
                              checked_row(params), int(kind), 2, grad, hess)
    return e, grad, hess, st


def magnetic_energy(F, g, H0, c, m0):
    """Python wrapper of ``magnetic_point``: (e, grad (6,), hess (6, 6))."""
    x = np.ascontiguousarray(F, dtype=np.float64).reshape(4)
    grad = np.zeros(6)
    hess = np.zeros((6, 6))
    e = magnetic_point(x, np.asarray(g, dtype=np.float64), np.asarray(H0, dtype=np.float64),
                       float(c), np.asarray(m0, dtype=np.float64), 2, grad, hess)
    return e, grad, hess
