"""``linear_solver = "fieldsplit"`` (maepetsc.solve.linear): the Newton path and tip of MUMPS LU on a
small 3D mesh on 1 and 2 ranks, the splits and near-nullspaces as PETSc sees them, PETSc options
override its defaults, a bad value is refused."""
import numpy as np
import pytest
from petsc4py import PETSc

from maepetsc.model import config as cfgmod
from maepetsc.solve import quantities
from maepetsc.solve import linear, loadpath
from maepetsc.solve.problem import Cantilever
from tests.helpers import one_line, run_cli, serial_only
from tests.solve.helpers import user_options

# a small 3D case (P1 u: 11.5k dofs), the default sample 4 fitted, H0 = -10 kA/m with gravity
SMALL = {"dim": 3, "h_beam": 2.5, "box": [20.0, 20.0, 30.0], "h_far": 10.0, "u_degree": 1, "H0": -10e3}
# measured: the fieldsplit tip equals LU's to 4e-13 (u_z) and 1.2e-12 (u_x) relative (rtol 1e-9 per step)
TIP_RTOL = 1e-9


def _solved(comm, **kw):
    c = Cantilever(cfgmod.validate({**SMALL, **kw}), PETSc, comm=comm)
    res = loadpath.run_branches(c, loadpath.branches_of([c.cfg["H0"]]))
    return c, res


@pytest.mark.slow   # 5-18 s: the full suite runs it (docs/testing.md, Tiers)
@pytest.mark.mpi
def test_fieldsplit_gives_the_lu_newton_path_and_tip(comm):
    out = {}
    for ls in ("lu", "fieldsplit"):
        c, res = _solved(PETSc.COMM_WORLD, linear_solver=ls)
        s = quantities.state_summary(c, c.X)
        out[ls] = (res.steps, res.iterations, s.tip_uz_mm, s.tip_ux_mm, list(c.solver.krylov_per_newton))
        if ls == "fieldsplit":
            pc = c.solver.snes.getKSP().getPC()
            assert pc.getType() == "fieldsplit"
            sub = pc.getFieldSplitSubKSP()
            assert [k.getPC().getType() for k in sub] == ["lu", "gamg", "hypre"]
            # the rigid-body modes reached the air block's matrix (3 translations, 3 rotations)
            nsp = sub[1].getOperators()[1].getNearNullSpace()
            assert len(nsp.getVecs()) == 6
        c.destroy()
    lu, fs = out["lu"], out["fieldsplit"]
    # the same load steps; the Newton iterations differ only through the predictor: the fieldsplit's
    # tangent solves with J of the converged state, LU's with the factor of the last iterate but one
    # (measured here: 14 LU, 13 fieldsplit, from one solve's start 6.5e-6 vs 1.7e-6; P2 31k dofs: 30, 30)
    assert fs[0] == lu[0] and abs(fs[1] - lu[1]) <= lu[0]
    assert fs[2] == pytest.approx(lu[2], rel=TIP_RTOL) and fs[3] == pytest.approx(lu[3], rel=TIP_RTOL)
    assert lu[4] == [] and len(fs[4]) == fs[1] and 0 < max(fs[4]) < linear.KSP_MAX_IT


@pytest.mark.mpi
def test_splits_and_rigid_body_modes(comm):
    """The splits partition the dofs (beam u, air u, psi); the near-nullspace is orthonormal, its
    first vector the x translation (constant on the u_x dofs, 0 elsewhere), and the rotation about
    x (orthogonal to the translations as built) 0 on the u_x dofs."""
    c = Cantilever(cfgmod.validate({**SMALL, "linear_solver": "fieldsplit"}), PETSc)
    try:
        asm = c.asm
        sets = linear.split_index_sets(asm)
        assert list(sets) == ["beam", "air", "psi"]
        assert asm.comm.tompi4py().allreduce(sum(len(IS.getIndices()) for IS in sets.values())) == asm.N
        raw = asm.num.raw_of_global[sets["air"].getIndices()]
        assert asm.spaces.motion_row[raw].all()
        assert (asm.num.raw_of_global[sets["psi"].getIndices()] >= asm.spaces.n_u).all()
        vecs = linear.rigid_body_modes(asm, sets["air"]).getVecs()
        G = np.array([[v.dot(w) for w in vecs] for v in vecs])
        assert np.abs(G - np.eye(6)).max() < 1e-12
        comp = raw % 3
        tx = vecs[0].getArray()
        assert np.ptp(tx[comp == 0]) < 1e-14 and np.abs(tx[comp != 0]).max() == 0.0
        rx = vecs[3].getArray()
        assert np.abs(rx[comp == 0]).max() == 0.0 and np.abs(rx[comp != 0]).max() > 0.0
    finally:
        c.destroy()


@pytest.mark.mpi
def test_petsc_options_override_the_fieldsplit_defaults(comm):
    """A user's -fieldsplit_psi_pc_type wins and stays in the database, the defaults do not stay;
    -ksp_max_it 1 (too few Krylov iterations) fails the Newton step (negative control: the KSP
    options reach the solve)."""
    with user_options(fieldsplit_psi_pc_type="gamg"):
        c = Cantilever(cfgmod.validate({**SMALL, "linear_solver": "fieldsplit"}), PETSc)
        try:
            c.set_load(0.25, 0.0)
            ok, _, reason = c.solver.solve(c.X)
            assert ok, reason
            sub = c.solver.snes.getKSP().getPC().getFieldSplitSubKSP()
            assert [k.getPC().getType() for k in sub] == ["lu", "gamg", "gamg"]
            opts = PETSc.Options()
            assert opts.getString("fieldsplit_psi_pc_type") == "gamg"
            assert not any(opts.hasName(k) for k in linear.DEFAULT_OPTIONS if k != "fieldsplit_psi_pc_type")
        finally:
            c.destroy()
    with user_options(ksp_max_it=1):
        c = Cantilever(cfgmod.validate({**SMALL, "linear_solver": "fieldsplit"}), PETSc)
        try:
            c.set_load(0.25, 0.0)
            ok, _, reason = c.solver.solve(c.X)
            assert not ok and "linear solve failed" in reason, reason
        finally:
            c.destroy()


@serial_only
def test_a_bad_linear_solver_is_refused():
    p, _ = run_cli(["solve", "--dim", "3", "--linear-solver", "cholesky"], timeout=120)
    assert p.returncode == 2, p.stderr
    assert "linear_solver = 'cholesky': allowed are 'lu', 'fieldsplit', 'auto'" in one_line(p.stderr)


def test_linear_solver_defaults_and_auto():
    """2D: lu; 3D: auto, which is lu below AUTO_FIELDSPLIT_DOFS and fieldsplit from there on."""
    assert cfgmod.validate({}).linear_solver == "lu"
    c3 = cfgmod.validate({"dim": 3})
    assert c3.linear_solver == "auto" and c3.replace(dim=2).linear_solver == "lu"
    assert cfgmod.validate({"dim": 3, "linear_solver": "lu"}).linear_solver == "lu"
    n = linear.AUTO_FIELDSPLIT_DOFS
    assert [linear.resolve("auto", k) for k in (n - 1, n)] == ["lu", "fieldsplit"]
    assert linear.resolve("lu", 10 * n) == "lu" and linear.resolve("fieldsplit", 10) == "fieldsplit"
