"""The assembled mass matrix (Assembler.mass_values): the Jacobian's layout, beam-only, any ranks."""
import numpy as np
import pytest

from kernels.mass import mass_reference
from maepetsc.fem import generate2d, mesh as meshmod
from maepetsc.fem.assembly import Assembler
from maepetsc.fem.spaces import build_spaces
from maepetsc.solve import petsc
from tests.helpers import assert_partitioned

PETSc = petsc.init()
ELL = 0.01


@pytest.fixture(scope="module")
def small_mesh():
    return generate2d.cantilever_mesh(h_beam=1.25e-3, d_left=0.01, d_right=0.01, d_z=0.01)


def _global_vec(asm, raw):
    """A Vec of the assembler holding the raw-numbered values ``raw`` (free dofs only)."""
    v = asm.create_vec()
    own = asm.num.raw_of_global[asm.rstart:asm.rend]
    v.setArray(raw[own])
    return v


@pytest.mark.mpi
@pytest.mark.parametrize("air,u_degree", [("extension", 1), ("paper", 1), ("extension", 2)])
def test_mass_matrix_translation_and_pattern(small_mesh, air, u_degree, comm):
    """t^T M t for unit translations equals rho * (free beam mass) summed cell by cell in raw
    numbering on one process; M is symmetric, zero outside the beam's u rows, and shares the
    Jacobian's pattern (same nonzero count)."""
    sp = build_spaces(small_mesh, air=air, u_degree=u_degree)
    asm = Assembler(small_mesh, sp, ELL, PETSc.COMM_WORLD, PETSc, air=air)
    assert_partitioned(asm.cell_part, comm, beam=small_mesh.region == 0)
    M = asm.create_mat(asm.mass_values())
    J = asm.create_mat()
    assert M.getInfo()["nz_used"] == J.getInfo()["nz_used"]
    m_ref = mass_reference(u_degree)
    nu = 6 if u_degree == 1 else 12
    beam = small_mesh.region == 0
    cd = sp.cell_dofs[beam, :nu]
    xe = small_mesh.points[small_mesh.cells[beam]] / ELL
    d1, d2 = xe[:, 1] - xe[:, 0], xe[:, 2] - xe[:, 0]
    det = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    for c in range(2):
        t = np.zeros(sp.fixed.size)
        t[:sp.n_u][c::2] = 1.0
        t[sp.fixed] = 0.0
        tv = _global_vec(asm, t)
        y = tv.duplicate()
        M.mult(tv, y)
        tc = t[cd[:, c::2]]                                    # (nb, nodes)
        expected = float(np.sum(det * np.einsum("ea,ab,eb->e", tc, m_ref, tc)))
        assert tv.dot(y) == pytest.approx(expected, rel=1e-12)
        assert expected > 0.9 * np.sum(det) / 2                 # most of the beam is free
        # no mass outside the beam's displacement rows
        rows = np.zeros(sp.fixed.size)
        rows[np.unique(cd)] = 1.0
        outside = _global_vec(asm, 1.0 - rows)
        yy = y.copy()
        yy.pointwiseMult(yy, outside)
        assert yy.norm() == 0.0
    # symmetric in value (the extension model's pattern is not: compare M - M^T)
    D = M.transpose(PETSc.Mat())
    D.axpy(-1.0, M, structure=PETSc.Mat.Structure.DIFFERENT_NONZERO_PATTERN)
    assert D.norm(PETSc.NormType.INFINITY) <= 1e-15 * M.norm(PETSc.NormType.INFINITY)



@pytest.mark.mpi
@pytest.mark.parametrize("air,u_degree", [("extension", 1), ("paper", 1), ("extension", 2)])
def test_beam_u_matrix_is_the_mass_on_its_own_pattern(small_mesh, air, u_degree, comm):
    """create_beam_u_mat holds the beam's u-u entries alone: fewer stored entries than the
    Jacobian's pattern, the same product as the full-pattern mass matrix (bit for bit: the
    dropped entries are zeros) on a random vector, and the same for another value array."""
    sp = build_spaces(small_mesh, air=air, u_degree=u_degree)
    asm = Assembler(small_mesh, sp, ELL, PETSc.COMM_WORLD, PETSc, air=air)
    vals = asm.mass_values()
    full, compact = asm.create_mat(vals), asm.create_beam_u_mat(vals)
    nz_full, nz_compact = full.getInfo()["nz_used"], compact.getInfo()["nz_used"]
    assert nz_compact < 0.5 * nz_full
    beam, pos = asm._beam_u_positions()
    assert comm.allreduce(len(np.unique(pos[pos >= 0]))) == nz_compact
    x = asm.create_vec()
    x.setRandom()
    y, yc = x.duplicate(), x.duplicate()
    full.mult(x, y)
    compact.mult(x, yc)
    assert y.norm() > 0 and np.array_equal(y.getArray(), yc.getArray())
    # another value array on the same pattern (values outside it would be dropped)
    other = vals * 3.0 + (vals != 0)
    asm.create_mat(other).mult(x, y)
    asm.create_beam_u_mat(other).mult(x, yc)
    assert np.array_equal(y.getArray(), yc.getArray())


def test_region_densities_enter_the_mass():
    """A bilayer whose upper half is three times as dense: the free x-translation mass t^T M t is
    twice the one-material beam's ((1 + 3) / 2; the clamp's missing share is the same in both
    halves of the symmetric mesh); the one-material beam is the negative control."""
    from maepetsc.model.config import material
    from maepetsc.solve.problem import Cantilever
    from tests.solve.helpers import cfg

    c0 = cfg(sample=1, H0=0.0, gravity=False, h_beam=1.25, box=[10.0, 10.0, 10.0])
    rho = material(c0)["rho"]
    masses = []
    for c in (c0, c0.replace(region=[{"z_mm": [0.0, 2.5], "rho": 3.0 * rho}])):
        case = Cantilever(c, PETSc, comm=PETSc.COMM_SELF)
        asm, sp = case.asm, case.spaces
        M = asm.create_mat(asm.mass_values())
        ux = np.zeros(sp.fixed.size)
        ux[0:2 * sp.n_vertices:2] = 1.0
        ux[sp.fixed] = 0.0
        v = _global_vec(asm, ux)
        Mv = v.duplicate()
        M.mult(v, Mv)
        masses.append(v.dot(Mv))
        case.destroy()
    assert abs(masses[1] / masses[0] - 2.0) < 1e-6, masses
