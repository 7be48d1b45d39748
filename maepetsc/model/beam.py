"""1D references for the cantilever's vibrations: Euler-Bernoulli, Timoshenko, axial.

Per unit width (the 2D model's plane stress): area ``a``, second moment ``a^3 / 12``. The
small-strain law of the condensed Peng-Landel energy (model.md) is isotropic with shear
modulus G and bulk modulus K = kappa G; under plane stress a bar in tension has Young's
modulus ``E = 9 K G / (3 K + G)`` (:func:`plane_stress_E`), the modulus of the beam theories.

>>> round(plane_stress_E(1.0, 150.0), 4)
2.9933
"""
from __future__ import annotations

import math

import numpy as np

# roots of 1 + cos(b) cosh(b) = 0: clamped-free Euler-Bernoulli modes
EB_ROOTS = (1.8751040687119611, 4.6940911329741746, 7.8547574382376126, 10.995540734875467,
            14.137168391046470, 17.278759532088236)
SHEAR_COEFFICIENT = 5.0 / 6.0      # rectangular section (Timoshenko beam)


def plane_stress_E(G_Pa: float, kappa: float) -> float:
    """Young's modulus of the small-strain law, E = 9 K G / (3 K + G), K = kappa G."""
    return 9.0 * kappa * G_Pa / (3.0 * kappa + 1.0)


def euler_bernoulli_Hz(E_Pa: float, rho: float, L_m: float, a_m: float, n: int = 3) -> list[float]:
    """First ``n`` (<= 6) bending frequencies of the clamped-free Euler-Bernoulli beam, Hz."""
    c = math.sqrt(E_Pa * a_m ** 2 / (12.0 * rho))
    return [b * b * c / L_m ** 2 / (2.0 * math.pi) for b in EB_ROOTS[:n]]


def axial_Hz(E_Pa: float, rho: float, L_m: float, n: int = 1) -> list[float]:
    """Clamped-free bar: f_k = (2k - 1) sqrt(E / rho) / (4 L), Hz."""
    return [(2 * k - 1) * math.sqrt(E_Pa / rho) / (4.0 * L_m) for k in range(1, n + 1)]


def timoshenko_Hz(E_Pa: float, G_Pa: float, rho: float, L_m: float, a_m: float, n: int = 3,
                  k: float = SHEAR_COEFFICIENT, elements: int = 200) -> list[float]:
    """First ``n`` bending frequencies of the clamped-free Timoshenko beam (shear coefficient
    ``k``, rotary inertia), Hz.

    Energies per unit width: ½∫ E I θ'² + k G a (w' - θ)², kinetic ½∫ ρ a ẇ² + ρ I θ̇², I = a³/12,
    w = θ = 0 at x = 0. Solved by quadratic finite elements in w and θ (3-point Gauss, exact for
    these integrands); the eigenvalue error falls as h^4: with the default 200 elements the first
    three frequencies agree with 400 elements to 3e-8 relative (sample 1) and tend to the
    Euler-Bernoulli values for a thin beam (a = 0.1 mm: 1e-5).
    """
    I = a_m ** 3 / 12.0
    ne = int(elements)
    nn = 2 * ne + 1
    h = L_m / ne
    gp = np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)])
    gw = np.array([5.0, 8.0, 5.0]) / 9.0
    N = np.stack([0.5 * gp * (gp - 1.0), 1.0 - gp * gp, 0.5 * gp * (gp + 1.0)], axis=1)   # (3 pts, 3)
    dN = np.stack([gp - 0.5, -2.0 * gp, gp + 0.5], axis=1) * (2.0 / h)
    w = gw * h / 2.0
    # element matrices in the order (w0, w1, w2, t0, t1, t2)
    Kww = k * G_Pa * a_m * np.einsum("q,qa,qb->ab", w, dN, dN)
    Kwt = -k * G_Pa * a_m * np.einsum("q,qa,qb->ab", w, dN, N)
    Ktt = E_Pa * I * np.einsum("q,qa,qb->ab", w, dN, dN) + k * G_Pa * a_m * np.einsum("q,qa,qb->ab", w, N, N)
    Mq = np.einsum("q,qa,qb->ab", w, N, N)
    Ke = np.block([[Kww, Kwt], [Kwt.T, Ktt]])
    Me = np.block([[rho * a_m * Mq, np.zeros((3, 3))], [np.zeros((3, 3)), rho * I * Mq]])
    K = np.zeros((2 * nn, 2 * nn))
    M = np.zeros_like(K)
    for e in range(ne):
        nodes = np.arange(2 * e, 2 * e + 3)
        d = np.concatenate([nodes, nn + nodes])
        K[np.ix_(d, d)] += Ke
        M[np.ix_(d, d)] += Me
    free = np.setdiff1d(np.arange(2 * nn), [0, nn])          # clamp: w(0) = theta(0) = 0
    K, M = K[np.ix_(free, free)], M[np.ix_(free, free)]
    C = np.linalg.cholesky(M)
    Ci = np.linalg.inv(C)
    lam = np.linalg.eigvalsh(Ci @ K @ Ci.T)
    return [math.sqrt(v) / (2.0 * math.pi) for v in lam[:n]]
