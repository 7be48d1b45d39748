"""Consistent mass matrix of the displacement, P1 or P2 Lagrange on affine tetrahedra.

M_e[(a, c), (b, d)] = rho_e δ_cd ∫_T N_a N_b dX in the interleaved u order of the tet cells
(``ux0, uy0, uz0, ux1, …``; ``kernels.loops_tet``). ∫_T N_a N_b = |det| ∫_ref N_a N_b, the
reference integrals (``mass_reference_tet``) exact: N_a N_b has degree 2 (P1) or 4 (P2),
integrated by the degree-2 or degree-5 rule. Dimensionless as ``kernels.mass``.

``assemble_mass_cells_tet(xe, rho, m_ref, jpos, jac) -> n_bad``: adds every cell's M_e into
``jac`` at ``jpos`` (ne, 3 nb, 3 nb) (-1 drops an entry); cells with a non-positive or
non-finite det add nothing and are counted (cells with rho 0 are skipped).

>>> round(float(mass_reference_tet(2).sum()), 15)     # ∫_ref 1 = 1/6
0.166666666666667
"""
import numpy as np
from numba import njit

from .basis_tet import tet_p1_values, tet_p2_values
from .element_tet import geometry_tet
from .mass import scatter_mass
from .quadrature import tet_rule


def mass_reference_tet(u_degree):
    """∫_ref N_a N_b over the reference tet, (4, 4) for P1 or (10, 10) for P2 (exact)."""
    if u_degree not in (1, 2):
        raise ValueError(f"u_degree = {u_degree!r}: allowed are 1, 2")
    pts, w = tet_rule(2 if u_degree == 1 else 5)
    N = tet_p1_values(pts) if u_degree == 1 else tet_p2_values(pts)
    return np.ascontiguousarray(np.einsum("q,qa,qb->ab", w, N, N))


@njit(cache=True)
def assemble_mass_cells_tet(xe, rho, m_ref, jpos, jac):
    """jac[jpos[e, 3a+c, 3b+c]] += rho[e] |det_e| m_ref[a, b]. Returns the number of bad cells."""
    ne = xe.shape[0]
    G = np.empty((3, 3))
    n_bad = 0
    for e in range(ne):
        if rho[e] == 0.0:
            continue
        det = geometry_tet(xe[e], G)
        if not (det > 0.0 and np.isfinite(det)):
            n_bad += 1
            continue
        scatter_mass(e, rho[e] * det, m_ref, 3, jpos, jac)
    return n_bad


def element_mass_tet(xe, u_degree, rho=1.0):
    """Dense M_e (3 nb, 3 nb) of one tet ``xe`` (4, 3): for tests and small checks."""
    m = mass_reference_tet(u_degree)
    n = 3 * m.shape[0]
    jpos = np.arange(n * n, dtype=np.int64).reshape(1, n, n)
    out = np.zeros(n * n)
    bad = assemble_mass_cells_tet(np.ascontiguousarray(xe, dtype=np.float64).reshape(1, 4, 3),
                                  np.array([float(rho)]), m, jpos, out)
    if bad:
        raise ValueError("element_mass_tet: the tet is degenerate or not positively oriented")
    return out.reshape(n, n)
