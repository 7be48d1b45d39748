"""The 3D fem plumbing: dof maps and Dirichlet sets (spaces, dim 3), the face dual graph, the CSR
pattern and the distributed assembly on tetrahedra, checked with the stand-in families of
tests/fem/tet_loops.py: the uniform field inside a permeable and a remanent sphere, a Taylor
test of the assembled residual, 1 vs 2 ranks."""
import numpy as np
import pytest
from petsc4py import PETSc

from kernels.constants import param_row
from kernels.families import family as family_of
from maepetsc.fem import generate3d as gen3, mesh as M
from maepetsc.fem.assembly import Assembler
from maepetsc.fem.partition import dual_graph
from maepetsc.fem.meshio_io import write_vtu
from maepetsc.fem.spaces import build_spaces, point_fields, traction_fold
from maepetsc.fem.validate import validate
from tests.fem import tet_loops as TL
from tests.helpers import assert_partitioned

COARSE = dict(h_beam=2.5e-3, h_far=0.06, d_left=0.06, d_right=0.06, d_z=0.09)


@pytest.fixture(scope="module")
def beam():
    return gen3.cantilever_mesh3d(**COARSE)


@pytest.mark.parametrize("u_degree", [1, 2])
def test_dof_layout_and_dirichlet_sets(beam, u_degree):
    m = beam
    sp = build_spaces(m, u_degree=u_degree)
    nv, ne = m.n_vertices, sp.n_edges
    assert sp.cell_dofs.shape == (m.n_cells, 22 if u_degree == 1 else 40)
    assert sp.n_raw == 3 * (nv + (ne if u_degree == 2 else 0)) + nv + ne
    cd = sp.cell_dofs
    assert np.array_equal(cd[:, :12].reshape(-1, 4, 3), 3 * m.cells[:, :, None] + np.arange(3))
    assert np.array_equal(cd[:, sp.n_u_cell:sp.n_u_cell + 4], sp.psi_offset + m.cells)
    ce = sp.edges[sp.cell_edges]                        # (nc, 6, 2) vertex pairs of the local edges
    assert np.array_equal(ce, np.sort(m.cells[:, M.TET_EDGES], axis=2))
    if u_degree == 2:
        assert np.array_equal(cd[:, 12:30].reshape(-1, 6, 3), sp.u_edge_dofs(sp.cell_edges))
    P = m.points
    fixed = sp.fixed
    # clamp: every node at x <= 0 (the clamped face and the holder behind it) holds u = 0
    held = np.flatnonzero(P[:nv, 0] <= 1e-12)
    assert fixed[sp.u_dofs(held)].all()
    assert np.isin(np.unique(m.facets[M.CLAMP]), held).all()
    # symmetry plane: u_y only (psi natural), except where it meets the clamp or 'outer'
    sym = np.setdiff1d(np.unique(m.facets[M.SYMMETRY]), np.concatenate([held, np.unique(m.facets[M.OUTER])]))
    assert len(sym) > 50
    assert fixed[sp.u_dofs(sym)[:, 1]].all()
    assert not fixed[sp.u_dofs(sym)[:, [0, 2]]].any() and not fixed[sp.psi_offset + sym].any()
    outer = np.unique(m.facets[M.OUTER])
    assert fixed[sp.u_dofs(outer)].all() and fixed[sp.psi_offset + outer].all()
    free_interior = np.setdiff1d(np.arange(nv), np.concatenate([held, outer, np.unique(m.facets[M.SYMMETRY])]))
    assert not fixed[sp.u_dofs(free_interior)].any() and not fixed[sp.psi_offset + free_interior].any()
    if u_degree == 2:        # an edge node is fixed like its edge's facets: outer edges hold psi too
        psi_e = fixed[sp.psi_offset + nv:]
        on_outer = np.isin(sp.edges, outer).all(axis=1)
        assert psi_e[~on_outer].sum() == 0 and psi_e.sum() <= on_outer.sum()
    # mesh motion: the free u of nodes touching no beam cell
    mot = sp.motion_row
    assert not (mot & fixed).any() and not mot[sp.psi_offset:].any()
    assert not mot[sp.u_dofs(np.flatnonzero(sp.beam_vertex))].any()
    assert mot[sp.u_dofs(np.setdiff1d(free_interior, np.flatnonzero(sp.beam_vertex)))].all()
    assert not build_spaces(m, air="paper", u_degree=u_degree).motion_row.any()


def test_face_dual_graph_and_fold(beam):
    sp = build_spaces(beam, u_degree=2)
    indptr, cols = dual_graph(sp.cell_faces)
    n_faces = sp.cell_faces.max() + 1
    n_bdry = len(M.boundary_facets(beam.cells))
    assert len(cols) == 2 * (n_faces - n_bdry)          # every interior face links its two cells
    fold = traction_fold(beam, sp, np.arange(beam.n_cells))
    assert fold.shape == (beam.n_cells, 6)
    c, k = np.nonzero(fold >= 0)
    assert len(c) > 0 and not (beam.region[c] == M.BEAM).any()     # air cells of the first layer only
    v = beam.cells[c, fold[c, k]]
    assert sp.beam_vertex[v].all()


def _sphere_asm(h, comm, half_box=8.0, sym="y0", family=TL.family):
    m = gen3.sphere_mesh3d(R=1.0, half_box=half_box, h_sphere=h, h_far=2.0, symmetry=sym)
    sp = build_spaces(m, clamp_x_m=-np.inf, air="paper")
    sp.fixed[:sp.n_u] = True                            # rigid: psi alone
    return m, Assembler(m, sp, 1.0, comm, PETSc, air="paper", family=family(sp.u_degree))


def _families(name):
    """The stand-in's families, or the model's (kernels.families), by displacement degree: at u = 0
    the model's energy is the stand-in's psi part (paper air: A W(I) = 0)."""
    return TL.family if name == "stand-in" else (lambda u_degree: family_of(3, u_degree))


def _interior_error(m, asm, X, H_exact):
    """Volume-weighted RMS of H - H_exact over the sphere's cells (relative), and the mean H."""
    _, pe = asm.gather(X)
    H = TL.cell_H(asm.xe, pe, asm.H0)
    b = asm.own_cell_mask & (asm.kind == 0)
    vol = m.cell_measures()[asm.cells][b]
    mpi = asm.comm.tompi4py()
    s2 = mpi.allreduce(float((vol * ((H[b] - H_exact) ** 2).sum(1)).sum()))
    V = mpi.allreduce(float(vol.sum()))
    return np.sqrt(s2 / V) / np.linalg.norm(H_exact)


# measured with this stand-in family (h = R/2, R/3, R/4, R/6; box 8R; the package's family:
# `bench sphere3d`): permeable 8.3e-3, 3.9e-3, 2.9e-3, 1.5e-3; remanent 3.3e-2, 1.6e-2, 1.2e-2, 6.3e-3
CASES = {"permeable": (1.0, 0.0, (0, 0, 1.0), (0, 0, 0.75), 2.9e-3),
         "remanent": (0.0, 1.0, (0, 0, 0.0), (0, 0, -1.0 / 3.0), 1.2e-2)}


@pytest.mark.parametrize("loops", ["stand-in", "kernels"])
@pytest.mark.parametrize("case", CASES)
def test_uniform_field_inside_a_sphere(case, loops):
    chi0, Mr, H0, H_in, measured = CASES[case]
    errs = []
    for h in (0.5, 0.25):
        m, asm = _sphere_asm(h, PETSc.COMM_WORLD, family=_families(loops))
        X = TL.solve_linear(asm, PETSc, param_row(150, chi0, 0, 0, 0, Mr), np.array(H0))
        errs.append(_interior_error(m, asm, X, np.array(H_in)))
        if h == 0.25:             # negative control: the 2D disc's 2 H0/(2 + chi0) is far off
            wrong = np.array(H0) * 2 / (2 + chi0) if Mr == 0 else np.array([0, 0, -0.5])
            assert _interior_error(m, asm, X, wrong) > 10 * errs[-1]
    assert errs[1] < 2.5 * measured
    assert errs[1] < 0.6 * errs[0]                      # converging with the mesh


@pytest.mark.parametrize("u_degree", [1, 2])
def test_taylor_of_the_assembled_residual(beam, u_degree):
    sp = build_spaces(beam, air="paper", u_degree=u_degree)
    asm = Assembler(beam, sp, 0.01, PETSc.COMM_WORLD, PETSc, air="paper", family=TL.family(sp.u_degree))
    asm.set_load(param_row(150, 2.0, 0.3, 0.05, 0, 0.2), np.array([0.1, 0.0, 0.5]))
    rng = np.random.default_rng(1)
    X, dX, F = asm.create_vec(), asm.create_vec(), asm.create_vec()
    X.setArray(rng.normal(size=asm.n_own) * 0.1)
    dX.setArray(rng.normal(size=asm.n_own))
    asm.residual(X, F)
    e0, slope = asm.energy(X), F.dot(dX)
    rem = []
    for t in (1e-2, 5e-3):
        Y = X.copy()
        Y.axpy(t, dX)
        rem.append(abs(asm.energy(Y) - e0 - t * slope))
    assert rem[0] / rem[1] == pytest.approx(4.0, rel=0.05)   # second order: the gradient is exact
    A = asm.create_mat()
    asm.jacobian(X, A)
    Ad = A.createVecLeft()
    A.mult(dX, Ad)
    G = asm.create_vec()
    Y = X.copy()
    Y.axpy(1.0, dX)
    asm.residual(Y, G)
    G.axpy(-1.0, F)
    G.axpy(-1.0, Ad)
    assert G.norm() < 1e-10 * Ad.norm()                       # linear residual: J dX exact


@pytest.mark.mpi
def test_one_and_two_ranks_agree(comm):
    """The sphere's potential and a clamped beam's displacement (P2, extension air, symmetry
    plane) solved on all ranks and on each rank alone: the same raw solution to 1e-8."""
    p = param_row(150, 1.0, 0.0, 0.02, 0, 0.5)
    H0 = np.array([0.0, 0.0, 1.0])
    for build in ("sphere", "beam"):
        sols = []
        for c in (PETSc.COMM_WORLD, PETSc.COMM_SELF):
            if build == "sphere":
                m, asm = _sphere_asm(0.5, c)
            else:
                m = gen3.cantilever_mesh3d(**COARSE)
                sp = build_spaces(m, u_degree=2)
                asm = Assembler(m, sp, 0.01, c, PETSc, family=TL.family(sp.u_degree))
            if c is PETSc.COMM_WORLD:      # the small ball need not be split; the beam must
                assert_partitioned(asm.cell_part, comm, m.region == M.BEAM if build == "beam" else None)
            sols.append(TL.raw_solution(asm, TL.solve_linear(asm, PETSc, p, H0)))
        scale = np.abs(sols[1]).max()
        assert scale > 0 and np.abs(sols[0] - sols[1]).max() < 1e-8 * scale
        if build == "beam":
            sp = asm.spaces
            uz = sols[1][sp.u_dofs(np.arange(m.n_vertices))[:, 2]]
            assert uz.min() < 0 and uz.max() <= 1e-12 * -uz.min()    # the load pulls the beam down


SMALL_BOX = dict(h_beam=2.5e-3, h_far=0.02, d_left=0.02, d_right=0.02, d_z=0.03)   # no field: psi = 0


def _gravity_sag(families, symmetry, u_degree):
    """Tip u (m) of the beam under its weight (sample 4 fitted: G 1.7 MPa, 3624 kg/m³) by Newton
    in 3 load steps through the 3D assembly, and the residual norms of the last step."""
    m = gen3.cantilever_mesh3d(symmetry=symmetry, **SMALL_BOX)
    sp = build_spaces(m, u_degree=u_degree)
    ell = 2 * m.geometry["a"]
    asm = Assembler(m, sp, ell, PETSc.COMM_WORLD, PETSc, family=families(u_degree))
    gamma = 3624.0 * 9.81 * ell / 1.7e6
    X, F, dx, A = asm.create_vec(), asm.create_vec(), asm.create_vec(), asm.create_mat()
    ksp = PETSc.KSP().create(comm=asm.comm)
    ksp.setType("preonly")
    ksp.getPC().setType("lu")
    ksp.getPC().setFactorSolverType("mumps")
    for k in range(1, 4):
        asm.set_load(param_row(150, 1.0, 0.0, gamma * k / 3, 1e-5), np.zeros(3))
        norms = []
        for _ in range(10):
            assert asm.residual(X, F, with_jacobian=True) == 0
            A.assemble()
            norms.append(F.norm())
            if norms[-1] < 1e-12:
                break
            ksp.setOperators(A)
            ksp.solve(F, dx)
            X.axpy(-1.0, dx)
    raw = TL.raw_solution(asm, X)
    tip = np.flatnonzero(np.all(m.vertices == [m.geometry["L"], 0.0, 0.0], axis=1))
    return raw[sp.u_dofs(tip)[0]] * ell, norms


def _rounded_section(a, b, r):
    """Area and second moment about y (bending in z) of the rectangle b x a with corners rounded to r."""
    zc = a / 2 - r
    corner = (r ** 4 / 12 + r * r * (a / 2 - r / 2) ** 2) - (np.pi * r * r / 4 * zc * zc + 2 * zc * r ** 3 / 3
                                                            + np.pi * r ** 4 / 16)
    return a * b - (4 - np.pi) * r * r, b * a ** 3 / 12 - 4 * corner


def test_gravity_newton_with_the_model_kernels():
    """The model's tet loops through the 3D plumbing (half model, P2, coarse): Newton converges in
    every load step, the tip sags a little less than beam theory with the rounded section's A and
    I (measured 0.971 of it on this mesh: the clamp stops the lateral contraction)."""
    (ux, uy, uz), norms = _gravity_sag(_families("kernels"), "y0", 2)
    assert norms[-1] < 1e-12 and len(norms) <= 7
    assert norms[-1] < 1e-3 * norms[-2]                     # superlinear at the end
    g = gen3.cantilever_mesh3d(**SMALL_BOX).geometry
    A, I = _rounded_section(g["a"], g["b"], g["corner_radius"])
    G = 1.7e6
    E = 9 * 150 * G / (3 * 150 + 1)
    w = 3624.0 * 9.81 * A * g["L"] ** 4 / (8 * E * I)
    assert uy == 0.0 and 0.93 < -uz / w < 1.0


def test_point_fields_of_a_second_order_mesh(tmp_path):
    """P2 dofs onto the tetra10 points: a quadratic field interpolated exactly at every node."""
    import meshio

    m = gen3.cantilever_mesh3d(order=2, **COARSE)
    sp = build_spaces(m, u_degree=2)
    f = lambda p: np.stack([p[:, 0] ** 2, p[:, 1] * p[:, 2], p[:, 2]], axis=1)   # noqa: E731
    raw = np.zeros(sp.n_raw)
    nv = m.n_vertices
    mid = 0.5 * (m.points[sp.edges[:, 0]] + m.points[sp.edges[:, 1]])
    raw[sp.u_dofs(np.arange(nv))] = f(m.vertices)
    raw[sp.u_edge_dofs(np.arange(sp.n_edges))] = f(mid)
    raw[sp.psi_offset:sp.psi_offset + nv] = m.vertices[:, 0]
    raw[sp.psi_offset + nv:] = mid[:, 0]
    U, Psi = point_fields(m, sp, raw)
    straight = np.linalg.norm(m.points[m.edge_nodes] - 0.5 * (m.points[m.cells[:, M.TET_EDGES[:, 0]]]
                                                             + m.points[m.cells[:, M.TET_EDGES[:, 1]]]), axis=2) < 1e-15
    pts = np.unique(m.edge_nodes[straight])
    assert np.allclose(U[pts], f(m.points[pts])) and np.allclose(Psi[pts], m.points[pts, 0])
    assert np.allclose(U[:nv], f(m.vertices))
    write_vtu(str(tmp_path / "f.vtu"), m, point_data={"u": U, "psi": Psi})
    assert np.allclose(meshio.read(tmp_path / "f.vtu").point_data["u"], U)
