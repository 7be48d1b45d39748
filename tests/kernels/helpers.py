"""Shared helpers of the kernel tests: random admissible states and Taylor tests."""
import math

import numpy as np

from kernels.basis import P2_EDGES, p2_grads
from kernels.constants import AIR_EXT, BEAM, param_row
from kernels.constitutive import solve_lambda
from kernels.quadrature import composite_triangle_rule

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


# P1 -> P2 prolongation of the 6 u-dofs (midpoints = averages of the vertex values)
P_U = np.zeros((12, 6))
for _a in range(3):
    for _i in range(2):
        P_U[2 * _a + _i, 2 * _a + _i] = 1.0
for _e, (_a, _b) in enumerate(P2_EDGES):
    for _i in range(2):
        P_U[6 + 2 * _e + _i, 2 * _a + _i] = 0.5
        P_U[6 + 2 * _e + _i, 2 * _b + _i] = 0.5
P_FULL = np.zeros((18, 12))
P_FULL[:12, :6] = P_U
P_FULL[12:, 6:] = np.eye(6)


def p2_nodes(xe):
    return np.concatenate([xe, 0.5 * (xe[[a for a, _ in P2_EDGES]] + xe[[b for _, b in P2_EDGES]])])


def jac_map(xe):
    Jm = np.column_stack([xe[1] - xe[0], xe[2] - xe[0]])
    return Jm, np.linalg.det(Jm), np.linalg.inv(Jm)


def F_g_at(xe, ue, pe, pts):
    """numpy F (nq, 2, 2) and ∇ψ (nq, 2) at reference points."""
    _, _, Ginv = jac_map(xe)
    dN = np.einsum("ki,qka->qai", Ginv, p2_grads(pts))       # (nq, 6, 2) physical
    F = np.eye(2)[None] + np.einsum("ai,qaj->qij", ue.reshape(6, 2), dN)
    g = np.einsum("a,qai->qi", pe, dN)
    return F, g


def random_cell_p2(rng, size=0.3, curvature=0.5):
    """Random cell with a curved P2 displacement (affine + quadratic + noise), det F > 0.2
    on a fine point set, and random ψ."""
    pts = composite_triangle_rule(2, 4)[0]
    while True:
        xe, u1, pe = random_cell(rng, size)
        xn = p2_nodes(xe)
        r = (xn - xe.mean(axis=0)) / size
        quad = np.stack([r[:, 0] ** 2, r[:, 0] * r[:, 1], r[:, 1] ** 2], axis=1)
        ue = (P_U @ u1) + (size * curvature * quad @ rng.standard_normal((3, 2))).ravel()
        F, _ = F_g_at(xe, ue, pe, pts)
        if np.linalg.det(F).min() > 0.2:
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
