"""Consistent mass kernel (kernels.mass): P1 closed form, total mass, rigid motions, assembly."""
import numpy as np
import pytest

from kernels.mass import assemble_mass_cells, element_mass, mass_reference

RNG = np.random.default_rng(7)


def random_triangle():
    """A counter-clockwise triangle of random shape, not too flat."""
    while True:
        xe = RNG.uniform(-1.0, 2.0, size=(3, 2))
        d1, d2 = xe[1] - xe[0], xe[2] - xe[0]
        det = d1[0] * d2[1] - d1[1] * d2[0]
        if abs(det) > 0.3:
            return xe if det > 0 else xe[[0, 2, 1]]


def nodes(xe, u_degree):
    """P1 / P2 node coordinates of the cell in the kernels' order."""
    if u_degree == 1:
        return xe
    return np.vstack([xe, 0.5 * (xe[[0, 1, 2]] + xe[[1, 2, 0]])])


def area(xe):
    d1, d2 = xe[1] - xe[0], xe[2] - xe[0]
    return 0.5 * (d1[0] * d2[1] - d1[1] * d2[0])


def test_p1_closed_form():
    xe = random_triangle()
    M = element_mass(xe, 1, rho=2.5)
    ref = 2.5 * area(xe) / 12.0 * (np.ones((3, 3)) + np.eye(3))
    assert np.allclose(M[0::2, 0::2], ref, rtol=1e-14, atol=0)
    assert np.allclose(M[1::2, 1::2], ref, rtol=1e-14, atol=0)
    assert np.abs(M[0::2, 1::2]).max() == 0.0          # no coupling of u_x and u_z


@pytest.mark.parametrize("u_degree", [1, 2])
def test_total_mass_translation_rotation(u_degree):
    """t^T M t = rho |T| for a unit translation t, and u^T M u = rho ∫ |x - c|^2 (the polar
    moment about c) for the rigid rotation u = e_y x (x - c), which both spaces contain."""
    rho = 1.7
    for _ in range(5):
        xe = random_triangle()
        M = element_mass(xe, u_degree, rho)
        assert np.allclose(M, M.T, rtol=0, atol=1e-15)
        assert np.linalg.eigvalsh(M).min() > 0
        nb = M.shape[0] // 2
        for c in range(2):
            t = np.zeros(2 * nb)
            t[c::2] = 1.0
            assert t @ M @ t == pytest.approx(rho * area(xe), rel=1e-13)
            Mt = M @ t
            assert np.abs(Mt[1 - c::2]).max() == 0.0
        # rotation about an arbitrary point: exact polar moment of inertia by a high-order rule
        cpt = np.array([0.3, -0.2])
        X = nodes(xe, u_degree) - cpt
        u = np.column_stack([-X[:, 1], X[:, 0]]).ravel()
        from kernels.quadrature import triangle_rule

        pts, w = triangle_rule(4)
        phys = xe[0] + pts @ np.array([xe[1] - xe[0], xe[2] - xe[0]])
        J = 2.0 * area(xe) * np.sum(w * np.sum((phys - cpt) ** 2, axis=1))
        assert u @ M @ u == pytest.approx(rho * J, rel=1e-13)


def test_p2_lumped_rows_and_reference():
    """P2 reference moments: vertex functions integrate to 0, edge functions to |T|/3."""
    m = mass_reference(2)
    rows = m.sum(axis=1)
    assert np.allclose(rows[:3], 0.0, atol=1e-16)
    assert np.allclose(rows[3:], 0.5 / 3.0, rtol=1e-14)
    with pytest.raises(ValueError):
        mass_reference(3)


def test_assembled_rectangle_mass_and_dropped_entries():
    """A structured mesh of [0, 2] x [0, 1]: 1^T M_xx 1 = rho * area; cells of density 0 add
    nothing; a -1 position drops the entry; an inverted cell is counted, not added."""
    nx, nz = 4, 3
    xs, zs = np.linspace(0, 2, nx + 1), np.linspace(0, 1, nz + 1)
    P = np.array([[x, z] for z in zs for x in xs])
    cells = []
    for j in range(nz):
        for i in range(nx):
            a, b = j * (nx + 1) + i, j * (nx + 1) + i + 1
            c, d = a + nx + 1, b + nx + 1
            cells += [[a, b, d], [a, d, c]]
    cells = np.array(cells)
    xe = np.ascontiguousarray(P[cells])
    n = len(P)
    dofs = np.stack([2 * cells, 2 * cells + 1], axis=-1).reshape(len(cells), 6)
    jpos = (dofs[:, :, None] * 2 * n + dofs[:, None, :]).astype(np.int64)   # dense positions
    rho = np.full(len(cells), 3.0)
    rho[:2] = 0.0                                                # two massless cells
    Mv = np.zeros(4 * n * n)
    assert assemble_mass_cells(xe, rho, mass_reference(1), jpos, Mv) == 0
    M = Mv.reshape(2 * n, 2 * n)
    one = np.zeros(2 * n)
    one[0::2] = 1.0
    assert one @ M @ one == pytest.approx(3.0 * (2.0 - 2 * 0.5 * 0.5 * (1 / 3)), rel=1e-13)
    jpos2 = jpos.copy()
    jpos2[:, 0, :] = -1
    Mv2 = np.zeros_like(Mv)
    assemble_mass_cells(xe, rho, mass_reference(1), jpos2, Mv2)
    assert Mv2.sum() < Mv.sum()
    bad = xe.copy()
    bad[5] = bad[5][[0, 2, 1]]
    Mv3 = np.zeros_like(Mv)
    assert assemble_mass_cells(bad, rho, mass_reference(1), jpos, Mv3) == 1
    assert Mv3.sum() == pytest.approx(Mv.sum() - 3.0 * 2 * area(xe[5]), rel=1e-13)
