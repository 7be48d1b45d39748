"""Shared helpers of the 3D kernel tests: random states, reference formulas, random tets."""
import numpy as np

from kernels.constants import AIR_EXT, BEAM


def rotation(axis, th):
    """Rotation by th about a unit axis (Rodrigues)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    A = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(th) * A + (1 - np.cos(th)) * A @ A


def random_rotation(rng):
    return rotation(rng.standard_normal(3), rng.uniform(-np.pi, np.pi))


def random_F3(rng, scale=0.25, kind="general"):
    """det F > 0.3: "general" (rotation times I + noise), "near_identity" (1e-3 noise),
    "repeated" (two equal singular values), "triple" (rotation times a multiple of I)."""
    Q = random_rotation(rng)
    if kind == "near_identity":
        return np.eye(3) + 1e-3 * rng.standard_normal((3, 3))
    if kind == "repeated":
        V = random_rotation(rng)
        return Q @ V @ np.diag([1.2, 1.2, 0.8]) @ V.T
    if kind == "triple":
        return 1.1 * Q
    while True:
        F = Q @ (np.eye(3) + scale * rng.standard_normal((3, 3)))
        if np.linalg.det(F) > 0.3:
            return F


F_KINDS = ("general", "near_identity", "repeated", "triple")


def polar_ref(F):
    """Polar rotation from the SVD (independent of the kernels' Newton iteration)."""
    u, _, vt = np.linalg.svd(F)
    return u @ vt


def W3_ref(F, kappa):
    J = np.linalg.det(F)
    return 0.5 * (J ** (-2.0 / 3.0) * np.sum(F * F) - 3.0) + 0.5 * kappa * (J - 1.0) ** 2


def e_mag3_ref(F, g, H0, c, m0):
    J = np.linalg.det(F)
    H = H0 - np.linalg.inv(F).T @ g
    return -0.5 * c * J * H @ H - (polar_ref(F) @ m0) @ H


def point3_ref(F, g, H0, params, kind):
    """The 3D point energy of a kind from the formulas of docs/3d.md (numpy, SVD polar)."""
    kappa, chi0, Mr, _, A, Mr_z, G_ratio = params
    if kind == BEAM:
        return G_ratio * W3_ref(F, kappa) + e_mag3_ref(F, g, H0, 1.0 + chi0, np.array([Mr, 0.0, Mr_z]))
    if kind == AIR_EXT:
        return e_mag3_ref(F, g, H0, 1.0, np.zeros(3))
    return A * W3_ref(F, kappa) + e_mag3_ref(F, g, H0, 1.0, np.zeros(3))


def random_tet(rng, size=0.3):
    """A positively oriented random tet (4, 3) of about the given size."""
    base = np.array([[0, 0, 0], [1, 0.1, 0], [0.2, 0.9, 0.1], [0.1, 0.2, 1.0]], dtype=float)
    while True:
        xe = size * (base + 0.15 * rng.standard_normal((4, 3))) + rng.uniform(-1, 1, 3)
        if np.linalg.det((xe[1:] - xe[0]).T) > 0.2 * size ** 3:
            return xe
