"""Random admissible reference triangles for benchmarks and tests (dimensionless)."""
import numpy as np


def random_triangles(rng, n):
    """``n`` random counter-clockwise triangles: (xe (n, 3, 2), size factor (n,)).

    A fixed reference triangle under random affine maps (rotation, size 0.01-1, aspect
    0.5-2, shear +-0.5, offset +-3), so every determinant is positive.
    """
    ref = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]])
    th = rng.uniform(0, 2 * np.pi, n)
    sc = 10.0 ** rng.uniform(-2.0, 0.0, n)
    ar = rng.uniform(0.5, 2.0, n)
    sh = rng.uniform(-0.5, 0.5, n)
    A = np.zeros((n, 2, 2))
    c, s = np.cos(th), np.sin(th)
    A[:, 0, 0] = sc * c
    A[:, 0, 1] = sc * (c * sh - s * ar)
    A[:, 1, 0] = sc * s
    A[:, 1, 1] = sc * (s * sh + c * ar)
    x0 = rng.uniform(-3.0, 3.0, (n, 1, 2))
    return x0 + np.einsum("eij,aj->eai", A, ref), sc
