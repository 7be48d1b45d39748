"""The solver against analytic limits, rank independence and Newton's quadratic convergence."""
import numpy as np
import pytest

from maepetsc.fem import mesh as meshmod
from maepetsc.solve import quantities
from tests.helpers import assert_partitioned
from tests.solve.helpers import (SMALL, PETSc, beam_formula_mm, cfg, observed_orders, solved_case, tip_uz_mm,
                                 user_options)




def beam_only(mesh):
    """The beam cells alone; psi pinned on the clamped face (no field: Mr = chi0 = H0 = 0)."""
    keep = np.flatnonzero(mesh.region == 0)
    used = np.unique(mesh.cells[keep])
    new = -np.ones(mesh.n_vertices, dtype=np.int64)
    new[used] = np.arange(len(used))
    pts = mesh.points[used]
    cells = new[mesh.cells[keep]]
    # edges on x = 0 play the role of 'outer' (u and psi fixed there; u is clamped anyway)
    e = np.sort(np.concatenate([cells[:, [0, 1]], cells[:, [1, 2]], cells[:, [2, 0]]]), axis=1)
    e = np.unique(e, axis=0)
    on0 = (np.abs(pts[e[:, 0], 0]) < 1e-12) & (np.abs(pts[e[:, 1], 0]) < 1e-12)
    return meshmod.Mesh(pts, cells, np.zeros(len(cells), dtype=np.int8), {meshmod.OUTER: e[on0]})




@pytest.mark.mpi
def test_small_gravity_sag_matches_beam_formula(comm):
    """Sag of 6 um (rho = 1 kg/m^3): geometric nonlinearity is negligible, the error is P1 bending.

    Measured against this formula: -7.3% (h = 1 mm), -2.8% (0.5), -1.09% (0.25), -0.64% (0.125),
    orders 1.4-1.9, extrapolated limit 0.5% stiffer than Timoshenko (the whole end face is
    clamped in 2D). So at 0.25 mm about -1.1% is expected: assert within 1.6%, and that
    halving h reduces the error at least 2x.
    """
    ref = beam_formula_mm(cfg(**SMALL))
    e = []
    for h in (0.5, 0.25):
        case = solved_case(cfg(**(SMALL | {"h_beam": h})))
        assert_partitioned(case.asm.cell_part, comm, beam=case.mesh.region == 0)
        e.append(tip_uz_mm(case) / ref - 1)
        case.destroy()
    assert e[0] < 0 and e[1] < 0            # P1 is too stiff
    assert abs(e[1]) < 0.016, e
    assert abs(e[1]) < 0.5 * abs(e[0]), e


def test_extension_air_adds_no_stiffness():
    c = cfg(**SMALL)
    full = solved_case(c)
    alone = solved_case(c, mesh=beam_only(full.mesh))
    a, b = tip_uz_mm(full), tip_uz_mm(alone)
    assert abs(a / b - 1) < 1e-9, (a, b)
    ref = beam_formula_mm(c)
    assert abs(a / ref - 1) == pytest.approx(abs(b / ref - 1), abs=1e-9)


def test_paper_air_stiffens_the_beam():
    """The paper model's A W air is a stiffness in parallel with the beam's: in the linear regime
    (6 um sag) the stiffening s(A) = tip_extension / tip_paper - 1 is proportional to A.

    model.md (independent implementation, reference box 60 60 90): about 7% at A = 1e-5.
    Measured here (h_beam 1 mm): 7.45% (7.75% at 0.5 mm, 7.86% at 0.25 mm), s(1e-4) / s(1e-5)
    = 10.07; the box matters (10.2% in the box 30 30 45). Asserted: 7% +- 1.5% (2x the
    distance of the 0.5 mm value from 7%) and the ratio 10 +- 0.25 (3x its distance from 10).
    """
    c = dict(SMALL, h_beam=1.0, box=[60.0, 60.0, 90.0])
    base = tip_uz_mm(solved_case(cfg(**c)))
    s = {A: base / tip_uz_mm(solved_case(cfg(**c, air="paper", A=A))) - 1 for A in (1e-5, 1e-4)}
    assert abs(s[1e-5] - 0.07) < 0.015, s
    assert abs(s[1e-4] / s[1e-5] - 10.0) < 0.25, s


@pytest.mark.mpi
@pytest.mark.parametrize("H0", [40e3, -40e3])
def test_newton_converges_quadratically_sample4(H0, comm):
    """Near the solution (the converged state at H0, load moved by 0.2%) the residual
    falls quadratically: measured 1.8e-4 -> 3.5e-6 -> 9e-12 (order 3.3). Farther away
    (whole continuation steps) the residual norm is not monotone: the tip-corner mode
    zig-zags once (see the solver module notes), so those histories do not show the order. Exact
    Newton (a factorization per iteration): the default reuses factors along the extension model's
    paths, whose inexact steps converge linearly."""
    c = cfg(sample=4, params="fitted", H0=H0, h_beam=1.0)
    with user_options(newton_refactor_its=0):
        case = solved_case(c)
    assert_partitioned(case.asm.cell_part, comm, beam=case.mesh.region == 0)
    case.set_load(1.0, 1.002 * H0)
    ok, its, reason = case.solver.solve(case.X)
    hist = case.solver.history
    assert ok and its <= 3, (reason, hist)
    assert hist[-1] < 1e-10
    above_floor = [r for r in hist if r > 1e-10]
    orders = observed_orders(above_floor + [hist[len(above_floor)]])
    assert len(orders) >= 1 and min(orders) >= 1.8, (hist, orders)


@pytest.mark.smoke
@pytest.mark.mpi
def test_one_and_two_ranks_agree(comm):
    c = cfg(sample=4, params="fitted", H0=-20e3, h_beam=1.0)
    world = solved_case(c)
    assert_partitioned(world.asm.cell_part, comm, beam=world.mesh.region == 0)
    self_ = solved_case(c, comm=PETSc.COMM_SELF, mesh=world.mesh)
    a, b = tip_uz_mm(world), tip_uz_mm(self_)
    assert abs(a / b - 1) < 1e-8, (a, b, comm.size)


def test_mesh_motion_stiffening_does_not_change_the_tip():
    """Sample 4 fitted, -40 kA/m, h_beam 0.5 mm, box 60 60 90 (model.md's reference box):
    stiffening exponents p = 1 and p = 2 give tips 7.8e-5 apart (measured); assert < 2.5e-4.
    (p = 0, no stiffening, lets the air cells at the tip shear to J2 = 0.08 by -14 kA/m and the
    path stops near -15 kA/m.)"""
    tips = []
    for p in (1.0, 2.0):
        c = cfg(sample=4, params="fitted", H0=-40e3, h_beam=0.5, box=[60.0, 60.0, 90.0], motion_exponent=p)
        case = solved_case(c)
        tips.append(tip_uz_mm(case))
        assert quantities.min_J2(case, case.X) > 0.3
    assert abs(tips[0] / tips[1] - 1) < 2.5e-4, tips


@pytest.mark.mpi
def test_retargeted_case_equals_a_new_one(comm):
    """A Cantilever reused for another material (studies do this) gives the new case's answer."""
    c1 = cfg(sample=1, H0=20e3, h_beam=1.25)
    c4 = cfg(sample=4, params="fitted", H0=20e3, h_beam=1.25, dH0=10e3)
    fresh = solved_case(c4)
    assert_partitioned(fresh.asm.cell_part, comm, beam=fresh.mesh.region == 0)
    reused = solved_case(c1, mesh=fresh.mesh)
    tip1 = tip_uz_mm(reused)
    assert reused.can_retarget(c4) and not reused.can_retarget(cfg(sample=4, h_beam=1.0))
    reused.retarget(c4)
    assert reused.material["G"] == 1.7e6 and reused.H0 == 0.0 and reused.X.norm() == 0.0
    reused.solve_gravity()
    reused.follow_H0([20e3])
    a, b = tip_uz_mm(fresh), tip_uz_mm(reused)
    assert abs(a / b - 1) < 1e-8 and abs(tip1 / a - 1) > 0.1, (a, b, tip1)
    with pytest.raises(ValueError, match="retarget"):
        reused.retarget(cfg(sample=4, h_beam=1.0))
    fresh.destroy()
    reused.destroy()


def test_long_solves_print_progress_lines(monkeypatch):
    """Inside a solve, a progress line once ``progress.EVERY_S`` have passed since the start or the
    last line: at 0 s every callback prints (the iteration, the load, ||F||), at an hour none does."""
    from maepetsc.solve import progress

    lines = []
    c = cfg(sample=4, params="fitted", H0=-20e3, h_beam=2.5, box=[20.0, 20.0, 30.0])
    monkeypatch.setattr(progress, "EVERY_S", 3600.0)
    case = solved_case(c, comm=PETSc.COMM_SELF)
    case.solver.meter.log = lines.append
    case.set_load(1.0, -25e3)
    ok, its, _ = case.solver.solve(case.X)
    assert ok and its >= 2 and not lines
    monkeypatch.setattr(progress, "EVERY_S", 0.0)
    case.set_load(1.0, -30e3)
    ok, its, _ = case.solver.solve(case.X)
    assert ok
    norms = [ln for ln in lines if "||F|| = " in ln and "H0 = -30000 A/m" in ln]
    assert len(norms) >= its + 1                        # the convergence test of every iteration, 0..its
    assert f"{its} iteration(s) done: ||F||" in norms[-1] and "s into this solve" in norms[-1]
    assert any("Jacobian assembled" in ln for ln in lines) and any("linear solve done" in ln for ln in lines)
    case.destroy()
