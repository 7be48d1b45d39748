"""Point kernels of the plane-stress magnetoelastic energy (dimensionless, G = 1).

Conventions: F is passed flattened as ``x = (F11, F12, F21, F22)``; g = ∇ψ (reference
gradient, 2-vector); all derivatives are exact (hand-derived chain rule, or exact
second-order jets from ``kernels.jets``), never finite differences.

Elastic (Peng–Landel, model.md "Energy")::

    W_el(F, λ) = ½ (J^(-2/3) I1 - 3) + κ/2 (J - 1)²,  J = λ J2,  I1 = |F|² + λ²

written as φ(J2, s, λ) with J2 = det F and s = |F|². Plane stress: λ(F) solves
∂φ/∂λ = 0 (φ is strictly convex in λ > 0, so the root is unique); condensed energy
W(F) = φ(J2, s, λ(F)), stress dW/dF = ∂φ/∂F, tangent W_FF - W_Fλ W_Fλᵀ / W_λλ.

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

from .constants import (AIR_EXT, AIR_PAPER, BEAM, LAMBDA_NOT_CONVERGED, NONPOSITIVE_J2,
                        NOT_FINITE, OK, P_A, P_CHI0, P_GR, P_KAPPA, P_MR, P_MRZ, checked_row)
from .jets import jab, jfun, jlin, jmul, jscale, jvar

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
        W, lam, st = elastic_point(x, params[P_KAPPA], order, dW, d2W)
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
