"""Shared helpers of the kernel tests: random admissible states and Taylor tests."""
import math

import numpy as np

from kernels.constants import AIR_EXT, BEAM, param_row
from kernels.constitutive import solve_lambda

# [kappa, chi0, Mr_x, gamma, A, Mr_z, G_ratio] (kernels.constants) — sample-4-like, dimensionless,
# with a remanence off the beam axis and a material stiffer than the stress unit
PARAMS = param_row(150.0, 1.6, 0.3, 0.05, 1e-2, Mr_z=-0.25, G_ratio=1.3)
# the paper's case: remanence along x, the reference material
PARAMS_PAPER = param_row(150.0, 1.6, 0.3, 0.05, 1e-2)
KINDS = (0, 1, 2)


def param_table(rng, ne):
    """Per-cell material and remanence: a table of rows (PARAMS, PARAMS_PAPER and a row with a
    remanence at a random angle, another chi0 and G ratio) and a row for each of ne cells (every
    row on cells of every kind of the batches, kinds cycling 0, 1, 2)."""
    th = rng.uniform(-np.pi, np.pi)
    other = param_row(120.0, 0.4, 0.2 * np.cos(th), 0.02, 1e-2, Mr_z=0.2 * np.sin(th), G_ratio=0.6)
    table = np.array([PARAMS, PARAMS_PAPER, other])
    return ((np.arange(ne) // 3) % len(table)).astype(np.int32), table
KIND_IDS = ("beam", "air_ext", "air_paper")


def random_F(rng, scale=0.25):
    """A random F with det F > 0.3 (large rotations included)."""
    while True:
        th = rng.uniform(-np.pi, np.pi)
        Q = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        F = Q @ (np.eye(2) + scale * rng.standard_normal((2, 2)))
        if np.linalg.det(F) > 0.3:
            return F


def random_cell(rng, size=0.3):
    """A random counter-clockwise triangle and mild random u (affine + noise), random ψ."""
    while True:
        xe = size * (np.array([[0.0, 0.0], [1.0, 0.1], [0.2, 0.9]]) + 0.15 * rng.standard_normal((3, 2)))
        xe += rng.uniform(-1, 1, 2)
        e1, e2 = xe[1] - xe[0], xe[2] - xe[0]
        if e1[0] * e2[1] - e1[1] * e2[0] > 0.2 * size ** 2:
            break
    D = random_F(rng) - np.eye(2)
    ue = (xe @ D.T + 0.1 * rng.standard_normal(2)).reshape(6) + 0.01 * size * rng.standard_normal(6)
    pe = size * rng.standard_normal(6)
    return xe, ue, pe


def taylor_orders(f, x, d, eps0=1e-3, n=5):
    """Observed orders of |f(x + ε d) - model(ε)| for ε = eps0 / 2^k.

    ``f(x, eps) -> remainder`` must return the Taylor remainder at x + eps d.
    """
    eps = eps0 / 2.0 ** np.arange(n)
    r = np.array([f(x, e) for e in eps])
    assert np.all(r > 0), r
    return np.log(r[:-1] / r[1:]) / np.log(2.0), r


def assert_second_order(orders, r, floor=1e-13):
    assert r[-1] > floor, f"remainder at round-off level, pick larger eps: {r}"
    assert np.min(orders) >= 1.9, f"observed orders {orders}, remainders {r}"



def W_el_ref(F, lam, kappa):
    """model.md, Peng–Landel, written out independently of the kernels."""
    J = lam * np.linalg.det(F)
    I1 = np.sum(F * F) + lam ** 2
    return 0.5 * (J ** (-2.0 / 3.0) * I1 - 3.0) + 0.5 * kappa * (J - 1.0) ** 2


def e_mag_ref(F, g, H0, c, m0):
    """-½ c J2 |H|² - (R m0)·H with H = H0 - F^-T g and the closed-form polar R."""
    J2 = np.linalg.det(F)
    H = H0 - np.linalg.inv(F).T @ g
    a, b = F[0, 0] + F[1, 1], F[1, 0] - F[0, 1]
    d = math.hypot(a, b)
    R = np.array([[a, -b], [b, a]]) / d
    return -0.5 * c * J2 * H @ H - (R @ m0) @ H


def point_ref(F, g, H0, params, kind):
    """Point energy of a cell kind from the reference formulas (model.md)."""
    kappa, chi0, Mr, _, A, Mr_z, G_ratio = params
    lam, st = solve_lambda(np.linalg.det(F), np.sum(F * F), kappa)
    W = W_el_ref(F, lam, kappa)
    if kind == BEAM:
        return G_ratio * W + e_mag_ref(F, g, H0, 1.0 + chi0, np.array([Mr, Mr_z]))
    if kind == AIR_EXT:
        return e_mag_ref(F, g, H0, 1.0, np.zeros(2))
    return A * W + e_mag_ref(F, g, H0, 1.0, np.zeros(2))
