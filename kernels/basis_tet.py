"""P1 and P2 Lagrange basis functions on the reference tetrahedron (0,0,0), (1,0,0), (0,1,0),
(0,0,1).

Node order (gmsh "Tetrahedron 10"): vertices 0-3, then the midpoints of the edges
``TET10_EDGES`` = (0,1), (1,2), (2,0), (3,0), (3,2), (3,1). With barycentric
L0 = 1 - x - y - z, L1 = x, L2 = y, L3 = z: N_i = L_i (2 L_i - 1) at vertices and
N = 4 L_a L_b on edge (a, b).

``*_values(pts)`` returns (nq, nb), ``*_grads(pts)`` reference gradients (nq, 3, nb) with
``[q, k, a] = ∂N_a/∂ξ_k``.

>>> import numpy as np
>>> (tet_p2_values(np.array([[0.0, 0.5, 0.5]])).round(12) + 0.0).tolist()
[[0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]]
"""
import numpy as np

TET10_EDGES = ((0, 1), (1, 2), (2, 0), (3, 0), (3, 2), (3, 1))
TET_VERTICES = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
TET10_NODES = np.concatenate([TET_VERTICES, np.array([0.5 * (TET_VERTICES[a] + TET_VERTICES[b])
                                                      for a, b in TET10_EDGES])])
_DL = np.array([[-1.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 1.0, 0.0], [-1.0, 0.0, 0.0, 1.0]])  # [k, i]


def _bary(pts):
    pts = np.atleast_2d(np.asarray(pts, dtype=np.float64))
    return np.stack([1.0 - pts[:, 0] - pts[:, 1] - pts[:, 2], pts[:, 0], pts[:, 1], pts[:, 2]], axis=1)


def tet_p1_values(pts):
    """P1 values (nq, 4)."""
    return _bary(pts)


def tet_p1_grads(pts):
    """P1 reference gradients (nq, 3, 4) (constant)."""
    return np.broadcast_to(_DL, (_bary(pts).shape[0], 3, 4)).copy()


def tet_p2_values(pts):
    """P2 values (nq, 10)."""
    L = _bary(pts)
    out = np.empty((L.shape[0], 10))
    for i in range(4):
        out[:, i] = L[:, i] * (2.0 * L[:, i] - 1.0)
    for e, (a, b) in enumerate(TET10_EDGES):
        out[:, 4 + e] = 4.0 * L[:, a] * L[:, b]
    return out


def tet_p2_grads(pts):
    """P2 reference gradients (nq, 3, 10)."""
    L = _bary(pts)
    out = np.empty((L.shape[0], 3, 10))
    for k in range(3):
        for i in range(4):
            out[:, k, i] = (4.0 * L[:, i] - 1.0) * _DL[k, i]
        for e, (a, b) in enumerate(TET10_EDGES):
            out[:, k, 4 + e] = 4.0 * (L[:, a] * _DL[k, b] + L[:, b] * _DL[k, a])
    return out
