"""The distributed assembly layer (with a simple stand-in element family): rank independence, exact CSR, the family of the spaces."""
import numpy as np
import pytest

from kernels.families import family
from maepetsc.fem import generate2d, mesh as meshmod
from maepetsc.solve import petsc
from maepetsc.fem.assembly import Assembler
from maepetsc.fem.spaces import build_spaces
from tests.fem import mock_family
from tests.helpers import assert_partitioned

PETSc = petsc.init()


@pytest.fixture(scope="module")
def small_mesh():
    return generate2d.cantilever_mesh(h_beam=1.25e-3, d_left=0.02, d_right=0.02, d_z=0.02)


def _solve_linear(asm):
    asm.set_load(np.array([150.0, 0.0, 0.0, 0.3, 0.0]), np.zeros(2))
    X = asm.create_vec()
    F = asm.create_vec()
    J = asm.create_mat()
    asm.residual(X, F)
    asm.jacobian(X, J)
    ksp = PETSc.KSP().create(comm=asm.comm)
    ksp.setOperators(J)
    ksp.setType("preonly")
    ksp.getPC().setType("lu")
    ksp.getPC().setFactorSolverType("mumps")
    dX = X.duplicate()
    ksp.solve(F, dX)
    X.axpy(-1.0, dX)
    asm.residual(X, F)
    return X, F.norm()


def _raw(asm, X):
    sc, Xall = PETSc.Scatter.toAll(X)
    sc.scatter(X, Xall, addv=PETSc.InsertMode.INSERT_VALUES, mode=PETSc.ScatterMode.FORWARD)
    raw = np.zeros(asm.spaces.fixed.size)
    raw[asm.num.raw_of_global] = Xall.getArray()
    return raw


@pytest.mark.smoke
@pytest.mark.mpi
@pytest.mark.parametrize("air", ["extension", "paper"])
def test_parallel_solution_equals_serial(small_mesh, air, comm):
    sp = build_spaces(small_mesh, air=air)
    asm = Assembler(small_mesh, sp, 0.01, PETSc.COMM_WORLD, PETSc, air=air, family=mock_family.FAMILY)
    X, rnorm = _solve_linear(asm)
    assert rnorm < 1e-10
    raw = _raw(asm, X)
    # serial reference on every rank
    asm1 = Assembler(small_mesh, sp, 0.01, PETSc.COMM_SELF, PETSc, air=air, family=mock_family.FAMILY,
                     cell_part=np.zeros(small_mesh.n_cells, dtype=np.int32))
    X1, _ = _solve_linear(asm1)
    raw1 = _raw(asm1, X1)
    assert np.abs(raw).max() > 1e-3
    np.testing.assert_allclose(raw, raw1, rtol=1e-10, atol=1e-12 * np.abs(raw1).max())
    assert_partitioned(asm.cell_part, comm, beam=small_mesh.region == 0)


@pytest.mark.smoke
@pytest.mark.mpi
def test_jacobian_pattern_is_exact_and_complete(small_mesh, comm):
    """Every stored entry is hit by some element (no over-allocation); no insertion outside it."""
    sp = build_spaces(small_mesh, air="extension")
    asm = Assembler(small_mesh, sp, 0.01, PETSc.COMM_WORLD, PETSc, air="extension", family=mock_family.FAMILY)
    assert_partitioned(asm.cell_part, comm, beam=small_mesh.region == 0)
    hit = np.zeros(asm.nnz_local, dtype=bool)
    hit[asm.jpos[asm.jpos >= 0]] = True
    hit[asm.jpos_m[asm.jpos_m >= 0]] = True
    assert hit.all()
    rows = np.repeat(np.arange(asm.n_own), np.diff(asm.indptr))
    diag = asm.indices == rows + asm.rstart
    assert np.count_nonzero(diag) == asm.n_own      # every owned row has its diagonal
    # mesh-motion rows couple to displacement columns only
    motion_rows_raw = asm.num.raw_of_global[asm.rstart:asm.rend]
    is_motion = sp.motion_row[motion_rows_raw]
    n_u = 2 * sp.n_vertices
    col_raw = asm.num.raw_of_global[asm.indices]
    assert (col_raw[is_motion[rows]] < n_u).all()


def test_the_family_follows_the_spaces_and_must_match_them(small_mesh):
    """Without ``family=`` the assembler takes the spaces' (tri-P1 or tri-P2); a family of other
    cell sizes is refused before anything is built."""
    for u_degree in (1, 2):
        sp = build_spaces(small_mesh, air="paper", u_degree=u_degree)
        asm = Assembler(small_mesh, sp, 0.01, PETSc.COMM_WORLD, PETSc, air="paper")
        assert asm.family is family(2, u_degree)
        with pytest.raises(ValueError, match=f"tri-P{3 - u_degree}"):
            Assembler(small_mesh, sp, 0.01, PETSc.COMM_WORLD, PETSc, air="paper", family=family(2, 3 - u_degree))
