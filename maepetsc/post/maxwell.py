"""Magnetic force on a body from the Maxwell stress on a circle around it, in the air (SI).

In the air B = mu0 H and the force per unit width on what a closed curve C encloses is
``F = \\oint_C T n ds`` with ``T = B (x) H - 1/2 mu0 |H|^2 I`` (n the outward normal). The field
is the solution's H = H0 - grad psi (P2 psi, evaluated exactly at every point of the circle in
the cell that holds it), so the contour must run through undeformed air: a rigid solve, or
cells whose displacement is zero (checked).
"""
from __future__ import annotations

import numpy as np

from kernels.basis import p2_grads
from maepetsc.fem import mesh as meshmod

MU0 = 4e-7 * np.pi


def field_at(case, raw, points_m) -> tuple[np.ndarray, np.ndarray]:
    """(H (n, 2) in A/m, cell (n,)) at ``points_m`` (n, 2) of the undeformed mesh; raises ValueError
    for a point outside the mesh."""
    import matplotlib.tri as mtri

    m, sp, sc = case.mesh, case.spaces, case.scales
    tri = mtri.Triangulation(m.points[:, 0], m.points[:, 1], m.cells)
    cell = np.asarray(tri.get_trifinder()(points_m[:, 0], points_m[:, 1]), dtype=np.int64)
    if np.any(cell < 0):
        raise ValueError(f"maxwell: point {points_m[np.flatnonzero(cell < 0)[0]]} m is outside the mesh")
    x = m.points[m.cells[cell]]                                    # (n, 3, 2)
    J = np.stack([x[:, 1] - x[:, 0], x[:, 2] - x[:, 0]], axis=2)   # [p, i, k] = d x_i / d xi_k
    Jinv = np.linalg.inv(J)
    xi = np.einsum("pki,pi->pk", Jinv, points_m - x[:, 0])
    dN = np.stack([p2_grads(q[None])[0] for q in xi])              # (n, 2, 6) reference gradients
    grad = np.einsum("pkj,pka->pja", Jinv, dN) * sc.ell_m         # d/dx of the dimensionless x
    nu = sp.cell_dofs.shape[1] - 6
    psi = raw[sp.cell_dofs[cell, nu:]]                             # (n, 6), dimensionless
    H = case.asm.H0[None, :] - np.einsum("pja,pa->pj", grad, psi)
    return H * sc.H_A_per_m, cell


def force_on_circle(case, raw, centre_m, radius_m, n_points: int = 4000) -> np.ndarray:
    """Force per unit width (N/m, [x, z]) on what the circle (centre, radius in m) encloses, by the
    Maxwell stress integral (midpoint rule in the angle; the circle must lie in air whose
    displacement is zero)."""
    t = (np.arange(n_points) + 0.5) * (2 * np.pi / n_points)
    n = np.stack([np.cos(t), np.sin(t)], axis=1)
    pts = np.asarray(centre_m, dtype=float)[None, :] + radius_m * n
    H, cell = field_at(case, raw, pts)
    if np.any(case.mesh.region[cell] != meshmod.AIR):
        raise ValueError("maxwell: the circle crosses a body (beam or magnet); it must run through the air")
    nu = case.spaces.cell_dofs.shape[1] - 6
    if np.any(raw[case.spaces.cell_dofs[np.unique(cell), :nu]] != 0.0):
        raise ValueError("maxwell: the air on the circle is displaced; the stress integral needs u = 0 there "
                         "(a rigid solve)")
    Hn = np.einsum("pi,pi->p", H, n)
    Tn = MU0 * (H * Hn[:, None] - 0.5 * (H * H).sum(1)[:, None] * n)
    return Tn.sum(0) * radius_m * (2 * np.pi / n_points)
