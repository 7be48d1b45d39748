"""P1 and P2 Lagrange basis functions on the reference triangle (0,0), (1,0), (0,1).

Node order: P1 = vertices 0, 1, 2; P2 = vertices 0, 1, 2, then the midpoints of the
edges (0,1), (1,2), (2,0). With barycentric L0 = 1 - x - y, L1 = x, L2 = y:
N_i = L_i (2 L_i - 1) at vertices, N = 4 L_a L_b on edge (a, b).

``*_values(pts)`` returns (nq, nb), ``*_grads(pts)`` returns reference gradients
(nq, 2, nb) with ``[q, k, a] = ∂N_a/∂ξ_k`` at point q.

>>> import numpy as np
>>> (p2_values(np.array([[0.5, 0.0]])).round(12) + 0.0).tolist()
[[0.0, 0.0, 0.0, 1.0, 0.0, 0.0]]
"""
import numpy as np

P2_EDGES = ((0, 1), (1, 2), (2, 0))
P2_NODES = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.5, 0.0], [0.5, 0.5], [0.0, 0.5]])
_DL = np.array([[-1.0, 1.0, 0.0], [-1.0, 0.0, 1.0]])   # [k, i] = ∂L_i/∂ξ_k


def _bary(pts):
    pts = np.atleast_2d(np.asarray(pts, dtype=np.float64))
    return np.stack([1.0 - pts[:, 0] - pts[:, 1], pts[:, 0], pts[:, 1]], axis=1)


def p1_values(pts):
    """P1 values (nq, 3)."""
    return _bary(pts)


def p1_grads(pts):
    """P1 reference gradients (nq, 2, 3) (constant)."""
    nq = _bary(pts).shape[0]
    return np.broadcast_to(_DL, (nq, 2, 3)).copy()


def p2_values(pts):
    """P2 values (nq, 6)."""
    L = _bary(pts)
    out = np.empty((L.shape[0], 6))
    for i in range(3):
        out[:, i] = L[:, i] * (2.0 * L[:, i] - 1.0)
    for e, (a, b) in enumerate(P2_EDGES):
        out[:, 3 + e] = 4.0 * L[:, a] * L[:, b]
    return out


def p2_grads(pts):
    """P2 reference gradients (nq, 2, 6)."""
    L = _bary(pts)
    out = np.empty((L.shape[0], 2, 6))
    for k in range(2):
        for i in range(3):
            out[:, k, i] = (4.0 * L[:, i] - 1.0) * _DL[k, i]
        for e, (a, b) in enumerate(P2_EDGES):
            out[:, k, 3 + e] = 4.0 * (L[:, a] * _DL[k, b] + L[:, b] * _DL[k, a])
    return out
