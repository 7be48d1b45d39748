"""Consistent mass matrix of the displacement, P1 or P2 Lagrange on affine triangles.

M_e[(a, c), (b, d)] = rho_e δ_cd ∫_T N_a N_b dX in the interleaved u order of the cells
(``ux0, uz0, ux1, uz1, …``; ``kernels.loops`` for P1, ``kernels.loops_p2`` for P2). On an
affine triangle ∫_T N_a N_b = |det| ∫_ref N_a N_b, and the reference integrals
(``mass_reference``) are exact: N_a N_b has degree 2 (P1) or 4 (P2), integrated by the
rule of that degree. Dimensionless like the rest of the kernels: with the beam's density
as the density unit, ``rho_e`` is 1 in the beam and 0 in the (massless) air
(``maepetsc.model.units``, time unit ell sqrt(rho/G)).

``assemble_mass_cells(xe, rho, m_ref, jpos, jac) -> n_bad``: adds every cell's M_e into
``jac`` at ``jpos`` (ne, 2 nb, 2 nb) (-1 drops an entry), the contract of ``kernels.families``;
cells with a non-positive or non-finite det add nothing and are counted.

>>> import numpy as np
>>> float(mass_reference(1).sum())      # ∫_ref 1 = 1/2
0.5
"""
import numpy as np
from numba import njit

from .basis import p1_values, p2_values
from .element import geometry
from .quadrature import triangle_rule


def mass_reference(u_degree):
    """∫_ref N_a N_b over the reference triangle, (3, 3) for P1 or (6, 6) for P2 (exact)."""
    if u_degree not in (1, 2):
        raise ValueError(f"u_degree = {u_degree!r}: allowed are 1, 2")
    pts, w = triangle_rule(2 * u_degree)
    N = p1_values(pts) if u_degree == 1 else p2_values(pts)
    return np.ascontiguousarray(np.einsum("q,qa,qb->ab", w, N, N))


@njit(cache=True)
def assemble_mass_cells(xe, rho, m_ref, jpos, jac):
    """jac[jpos[e, 2a+c, 2b+c]] += rho[e] |det_e| m_ref[a, b]. Returns the number of bad cells."""
    ne = xe.shape[0]
    n_bad = 0
    for e in range(ne):
        if rho[e] == 0.0:
            continue
        det = geometry(xe[e])[0]
        if not (det > 0.0 and np.isfinite(det)):
            n_bad += 1
            continue
        scatter_mass(e, rho[e] * det, m_ref, 2, jpos, jac)
    return n_bad


@njit(cache=True, inline="always")
def scatter_mass(e, s, m_ref, nc, jpos, jac):
    """jac[jpos[e, nc a + c, nc b + c]] += s m_ref[a, b] for every component c < nc (-1 dropped)."""
    nb = m_ref.shape[0]
    for a in range(nb):
        for b in range(nb):
            v = s * m_ref[a, b]
            for c in range(nc):
                p = jpos[e, nc * a + c, nc * b + c]
                if p >= 0:
                    jac[p] += v


def element_mass(xe, u_degree, rho=1.0):
    """Dense M_e (2 nb, 2 nb) of one cell ``xe`` (3, 2): for tests and small checks."""
    m = mass_reference(u_degree)
    n = 2 * m.shape[0]
    jpos = np.arange(n * n, dtype=np.int64).reshape(1, n, n)
    out = np.zeros(n * n)
    bad = assemble_mass_cells(np.ascontiguousarray(xe, dtype=np.float64).reshape(1, 3, 2),
                              np.array([float(rho)]), m, jpos, out)
    if bad:
        raise ValueError("element_mass: the cell is degenerate or not counter-clockwise")
    return out.reshape(n, n)
