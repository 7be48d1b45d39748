"""The element families: registry, one call signature across families, CellFields, min_J, and the
bad-cell bookkeeping shared by the loops."""
import numpy as np
import pytest

from kernels.constants import NOT_FINITE, OK
from kernels.families import FAMILIES, CellFields, family
from kernels.scatter import check_cell
from maepetsc.bench.kernels_p1 import random_cells
from maepetsc.bench.kernels_3d import random_cells_tet
from maepetsc.bench.kernels_p2 import random_cells_p2

NAMES = {(2, 1): "tri-P1", (2, 2): "tri-P2", (3, 1): "tet-P1", (3, 2): "tet-P2"}


def cells(fam, ne, seed=0):
    if fam.dim == 3:
        return random_cells_tet(ne, fam.u_degree, seed=seed)
    return (random_cells if fam.u_degree == 1 else random_cells_p2)(ne, seed=seed)


def test_registry_and_lookup():
    assert {(f.dim, f.u_degree): f.name for f in FAMILIES} == NAMES
    for (d, k), name in NAMES.items():
        f = family(d, k)
        assert f.name == name and f.nd == f.nu + f.n_psi and f.n_vertices == d + 1
        assert f.mass_reference.shape == (f.nu // d, f.nu // d)
        assert f.motion_nh is not None and f.saturation is not None
        assert len(f.sat_quadrature()[0]) == (6 if d == 2 else 14)
    with pytest.raises(ValueError, match="dim=3, u_degree=3"):
        family(3, 3)
    with pytest.raises(ValueError, match="dim=1"):
        family(1, 1)


@pytest.mark.parametrize("key", list(NAMES), ids=list(NAMES.values()))
def test_one_signature_for_every_family(rng, key):
    """The same positional calls for every family: shapes from the record, the energy of ``assemble``
    equal to ``energy``'s, residual-only calls leave the Jacobian alone, the fields are CellFields
    with J = det F, and min_J > 0 on admissible cells (P1: J at the centroid)."""
    fam = family(*key)
    ne = 30
    xe, ue, pe, kind, prow, params, H0 = cells(fam, ne)
    assert xe.shape[1:] == (fam.n_vertices, fam.dim) and ue.shape[1] == fam.nu and pe.shape[1] == fam.n_psi
    n = fam.nd
    rpos = np.arange(n * ne, dtype=np.int64).reshape(ne, n)
    jpos = np.arange(n * n * ne, dtype=np.int64).reshape(ne, n, n)
    res, jac = np.zeros(n * ne), np.zeros(n * n * ne)
    e, n_bad, first = fam.assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, True,
                                   fam.quad_degree, None, 0.5)
    assert (n_bad, first) == (0, -1) and np.isfinite(e) and np.abs(jac).max() > 0
    assert fam.energy(xe, ue, pe, kind, prow, params, H0, fam.quad_degree) == (e, 0, -1)
    res2, jac2 = np.zeros_like(res), np.zeros_like(jac)
    fam.assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res2, jac2, False, fam.quad_degree, None, 0.5)
    assert np.array_equal(res2, res) and not jac2.any()
    f = fam.fields(xe, ue, pe, kind, prow, params, H0)
    assert isinstance(f, CellFields) and f.F.shape == (ne, fam.dim, fam.dim) and (f.status == OK).all()
    assert np.allclose(f.J, np.linalg.det(f.F), rtol=1e-13)
    if fam.dim == 3:
        assert np.array_equal(f.lam, np.ones(ne))
    else:
        assert (f.lam > 0).all() and not np.array_equal(f.lam, np.ones(ne))
    mj = fam.min_J(xe, ue, fam.quad_degree)
    assert mj.shape == (ne,) and (mj > 0).all()
    if fam.u_degree == 1:
        assert np.allclose(mj, f.J, rtol=1e-14)
    # motion and mass: u rows only
    rm = np.ascontiguousarray(rpos[:, :fam.nu])
    jm = np.ascontiguousarray(jpos[:, :fam.nu, :fam.nu])
    assert fam.motion(xe, ue, 1.0, rm, jm, np.zeros(n * ne), np.zeros(n * n * ne), True) == 0
    assert fam.mass(xe, np.ones(ne), fam.mass_reference, jm, np.zeros(n * n * ne)) == 0


@pytest.mark.parametrize("dim", [2, 3])
def test_p1_min_J_of_an_affine_field_is_det_of_I_plus_A(rng, dim):
    """u = A x + b is exact in P1: det F = det(I + A) in every positively oriented cell whatever its
    shape (the admissibility check of the Newton pre-check); NaN for an inverted reference cell."""
    fam = family(dim, 1)
    xe = cells(fam, 200)[0]
    for A in (0.3 * rng.standard_normal((dim, dim)), -0.9 * np.eye(dim) + 0.05 * rng.standard_normal((dim, dim))):
        ue = (xe @ A.T + rng.standard_normal(dim)).reshape(len(xe), -1)
        assert np.allclose(fam.min_J(xe, ue, fam.quad_degree), np.linalg.det(np.eye(dim) + A), rtol=0, atol=1e-9)
    xe[3] = xe[3][[1, 0] + list(range(2, dim + 1))]
    assert np.isnan(fam.min_J(xe, ue, fam.quad_degree)[3])


def test_check_cell_flags_a_non_finite_residual():
    """A cell with status OK is bad if its residual holds a NaN or an inf; finite entries whose sum
    would overflow are fine; a bad status is bad whatever the residual. Counts and first index."""
    re = np.ones(12)
    assert check_cell(5, OK, re, 0, -1) == (True, 0, -1)
    for v in (np.nan, np.inf, -np.inf):
        bad = re.copy()
        bad[7] = v
        assert check_cell(5, OK, bad, 0, -1) == (False, 1, 5)
        assert check_cell(9, OK, bad, 1, 5) == (False, 2, 5)
    assert check_cell(5, OK, np.full(12, 1e308), 0, -1) == (True, 0, -1)
    assert check_cell(2, NOT_FINITE, re, 0, -1) == (False, 1, 2)
