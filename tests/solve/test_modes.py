"""Modal analysis (maepetsc.solve.modes): beam theory, rigid modes, no spurious eigenvalues,
residuals, damping, 1 vs 2 ranks."""
import math

import numpy as np
import pytest

from maepetsc.fem import generate2d, mesh as meshmod
from maepetsc.fem.assembly import Assembler
from maepetsc.fem.spaces import build_spaces
from maepetsc.model import beam, units
from maepetsc.model.config import material
from maepetsc.solve import quantities
from maepetsc.solve import modes
from tests.helpers import assert_partitioned
from tests.solve.helpers import PETSc, cfg, solved_case


def slepc():
    from maepetsc.solve import petsc

    return petsc.init_slepc()


# field-free, gravity-free beam: no remanence, no susceptibility (psi decouples), tiny air box
FREE = dict(sample=1, Mr=0.0, chi0=0.0, H0=0.0, gravity=False, box=[2.0, 2.0, 4.0])


def test_field_free_beam_against_timoshenko_and_the_bar():
    """P2 on h_beam 1, 0.5, 0.25 mm, Richardson-extrapolated with the observed order (about
    1.3: the clamp's corners are singular): the first three bending frequencies against the
    Timoshenko beam (plane-stress E = 9KG/(3K+G), G, k = 5/6, rotary inertia) and the first
    axial one against sqrt(E/rho)/(4L). Measured: +0.24, +0.34, +0.49 % (bending), +0.25 %
    (axial); the issue's tolerance is 1 %. Euler-Bernoulli (no shear, no rotary inertia) is
    3.7 % / 8.3 % off for modes 2 and 3: the comparison tells the two theories apart."""
    f = []
    for h in (1.0, 0.5, 0.25):
        case = solved_case(cfg(**FREE, h_beam=h, u_degree=2), comm=PETSc.COMM_SELF)
        r = modes.modal_analysis(case, 4)
        assert [m.kind for m in r.modes] == ["bending 1", "bending 2", "bending 3", "axial 1"]
        # round-off floor of the lowest mode's relative residual, growing as h^-2 (independent of
        # -eps_tol): measured 1.1e-9 / 2.9e-9 / 1.1e-8
        assert max(m.residual for m in r.modes) < 3e-8
        f.append([m.f_Hz for m in r.modes])
        m = case.material
        case.destroy()
    f = np.array(f)
    ratio = (f[1] - f[0]) / (f[2] - f[1])
    assert np.all((ratio > 1.8) & (ratio < 3.5)), ratio          # monotone convergence, order 0.85-1.8
    ext = f[2] + (f[2] - f[1]) / (ratio - 1.0)
    E = beam.plane_stress_E(m["G"], m["kappa"])
    timo = np.array(beam.timoshenko_Hz(E, m["G"], m["rho"], 0.06, 0.005, n=3))
    err = ext[:3] / timo - 1.0
    assert np.all(np.abs(err) < 0.01), err
    assert abs(ext[3] / beam.axial_Hz(E, m["rho"], 0.06)[0] - 1.0) < 0.01
    eb = np.array(beam.euler_bernoulli_Hz(E, m["rho"], 0.06, 0.005, n=3))
    assert np.abs(ext[1:3] / eb[1:3] - 1.0).min() > 0.03           # negative control


@pytest.mark.mpi
def test_free_beam_has_three_rigid_modes(comm):
    """Nothing clamped (the holder released): two translations and the rotation have omega^2 =
    0 (to round-off, relative to the first flexible mode), their shapes are rigid motions, and
    the next mode is a flexible one; target below 0 because J itself is singular."""
    mesh = generate2d.cantilever_mesh(h_beam=1.25e-3, d_left=0.002, d_right=0.002, d_z=0.004)
    sp = build_spaces(mesh, clamp_x_m=-1.0, air="extension")
    sc = units.scales_for(1e5, 0.005)
    asm = Assembler(mesh, sp, sc.ell_m, PETSc.COMM_WORLD, PETSc, air="extension")
    p = units.material_vector(sc, 150.0, 0.0, 0.0, 1000.0, 0.0)
    p[units.GAMMA] = 0.0                                       # no gravity
    asm.set_load(p, np.zeros(2))
    X, J = asm.create_vec(), asm.create_mat()
    prob = modes.ModalProblem(asm, X, J, False, slepc())
    pairs, info = prob.undamped(5, target=-1e-2)
    lam = np.array([p.value.real for p in pairs[:5]])
    assert np.all(np.abs(lam[:3]) < 1e-9 * lam[3]), lam
    assert lam[3] > 1e-3 and lam[4] > lam[3]
    # the three null vectors span {translation x, translation z, rotation} on the beam vertices
    bv = np.flatnonzero(sp.beam_vertex)
    P = mesh.points[bv] / sc.ell_m
    P = P - P.mean(axis=0)
    rigid = np.stack([np.column_stack([np.ones(len(bv)), np.zeros(len(bv))]).ravel(),
                      np.column_stack([np.zeros(len(bv)), np.ones(len(bv))]).ravel(),
                      np.column_stack([-P[:, 1], P[:, 0]]).ravel()], axis=1)
    Q, _ = np.linalg.qr(rigid)

    class Case:      # what gather_raw needs
        pass

    c = Case()
    c.PETSc, c.spaces, c.asm = PETSc, sp, asm
    nv = sp.n_vertices
    for p in pairs[:3]:
        u = quantities.gather_raw(c, p.vr)[:2 * nv].reshape(nv, 2)[bv].ravel()
        assert np.linalg.norm(u - Q @ (Q.T @ u)) < 1e-7 * np.linalg.norm(u)
    for p in pairs:
        p.vr.destroy()
        p.vi.destroy()
    prob.destroy()


def _dense(A):
    B = A.convert("dense")
    return B.getDenseArray().copy()


@pytest.mark.parametrize("air", ["extension", "paper"])
def test_no_spurious_or_missing_eigenvalues(air):
    """On a coarse mesh with gravity and a field (sample 4, -10 kA/m), SLEPc's lowest 8
    eigenvalues equal those of the dense reduced problem: the massless rows (air, potential,
    mesh motion) eliminated exactly, S = J_mm - J_ma J_aa^-1 J_am, eig(M_mm^-1 S). The
    infinite eigenvalues of the singular pencil neither appear nor displace a finite one."""
    c = cfg(sample=4, params="fitted", H0=-10e3, h_beam=2.5, box=[10.0, 10.0, 15.0], air=air, A=1e-3)
    case = solved_case(c, comm=PETSc.COMM_SELF)
    r = modes.modal_analysis(case, 8)
    J, M = _dense(case.solver.J), _dense(case.asm.create_mat(case.asm.mass_values()))
    m = np.flatnonzero(np.abs(M).sum(axis=1) > 0)
    a = np.setdiff1d(np.arange(len(M)), m)
    assert len(m) == r.mass_rank
    S = J[np.ix_(m, m)] - J[np.ix_(m, a)] @ np.linalg.solve(J[np.ix_(a, a)], J[np.ix_(a, m)])
    lam = np.linalg.eigvals(np.linalg.solve(M[np.ix_(m, m)], S))
    lam = lam[np.argsort(lam.real)][:8]
    got = np.array([md.omega2 for md in r.modes])
    np.testing.assert_allclose(got.real, lam.real, rtol=1e-8)
    assert np.abs(lam.imag).max() <= 1e-8 * np.abs(lam).max()
    assert max(md.residual for md in r.modes) < 1e-9       # measured 2.3e-11 (extension), 1.2e-12 (paper)
    assert r.problem_type == ("GHEP" if air == "paper" else "PGNHEP")
    case.destroy()


def test_residual_detects_a_wrong_eigenvalue():
    """Negative control of the residual: the pair with its eigenvalue perturbed by 1e-6 has a
    residual far above the solver's (about 1e-10)."""
    case = solved_case(cfg(**FREE, h_beam=1.0), comm=PETSc.COMM_SELF)
    prob = modes.ModalProblem(case.asm, case.X, case.solver.J, False, slepc())
    pairs, _ = prob.undamped(2)
    p = pairs[0]
    assert p.residual < 1e-9
    bad = prob.residual([1.0 + 0j, -p.value * (1 + 1e-6)], [prob.J, prob.M], p.vr, p.vi)
    assert bad > 1e-7
    prob.destroy()
    case.destroy()


def test_kelvin_voigt_quality_factor():
    """C = tau K_el with tau = eta/G: on the field-free beam every mode has Q = 1/(omega tau) and
    the damped frequency omega sqrt(1 - 1/(4 Q^2)) (to the eigen-solver's accuracy); Q scales as
    1/eta."""
    case = solved_case(cfg(**FREE, h_beam=1.0), comm=PETSc.COMM_SELF)
    G = case.material["G"]
    q1 = {}
    for eta in (5.0, 10.0):
        r = modes.modal_analysis(case, 4, eta_Pa_s=eta)
        for m in r.modes:
            omega = 2 * math.pi * m.f_Hz
            assert m.Q * omega * eta / G == pytest.approx(1.0, rel=1e-6), (eta, m)
            assert m.f_damped_Hz == pytest.approx(m.f_Hz * math.sqrt(1 - 0.25 / m.Q ** 2), rel=1e-8)
            assert m.residual_damped < 1e-6
        q1[eta] = r.modes[0].Q
    assert q1[5.0] / q1[10.0] == pytest.approx(2.0, rel=1e-6)
    case.destroy()


@pytest.mark.parametrize("air,H0,tol", [("extension", -40e3, 1e-4), ("paper", -20e3, 1e-7)])
def test_quality_factor_with_field_is_the_stiffness_ratio(air, H0, tol):
    """With gravity and a field the magnetic and gravity stiffness is not damped: light-damping
    perturbation theory gives Q omega tau = phi^T J phi / phi^T K_el phi for the undamped mode phi
    (exact to first order for the symmetric paper model; the extension model's J is not normal).
    Measured, sample 4 fitted: 0.5864 (extension, -40 kA/m; 3e-5 from the ratio) and 0.9585
    (paper, -20 kA/m; 1e-10): the field changes Q by up to 40 % at fixed eta."""
    case = solved_case(cfg(sample=4, params="fitted", H0=H0, h_beam=1.0, air=air), comm=PETSc.COMM_SELF)
    prob = modes.ModalProblem(case.asm, case.X, case.solver.J, case.solver.symmetric, slepc())
    pairs, _ = prob.undamped(1)
    K = case.asm.create_mat(case.asm.elastic_values(case.X))
    K.assemble()
    v = pairs[0].vr
    y = v.duplicate()
    prob.J.mult(v, y)
    vJv = v.dot(y)
    K.mult(v, y)
    ratio = vJv / v.dot(y)
    prob.destroy()
    eta = 10.0
    m = modes.modal_analysis(case, 1, eta_Pa_s=eta).modes[0]
    q_wt = m.Q * 2 * math.pi * m.f_Hz * eta / case.material["G"]
    assert abs(q_wt - 1.0) > 0.03
    assert q_wt == pytest.approx(ratio, rel=tol)
    case.destroy()


@pytest.mark.mpi
@pytest.mark.parametrize("air", ["extension", "paper"])
def test_one_and_two_ranks_agree(comm, air):
    """Sample 4 fitted at -20 kA/m with gravity: frequencies on all ranks and on one agree to 1e-8."""
    c = cfg(sample=4, params="fitted", H0=-20e3, h_beam=1.0, air=air)
    world = solved_case(c)
    assert_partitioned(world.asm.cell_part, comm, beam=world.mesh.region == 0)
    self_ = solved_case(c, comm=PETSc.COMM_SELF, mesh=world.mesh)
    fw = [m.f_Hz for m in modes.modal_analysis(world, 6).modes]
    fs = [m.f_Hz for m in modes.modal_analysis(self_, 6).modes]
    np.testing.assert_allclose(fw, fs, rtol=1e-8)
    world.destroy()
    self_.destroy()


def test_n_modes_bounds():
    case = solved_case(cfg(**FREE, h_beam=2.5), comm=PETSc.COMM_SELF)
    rank = modes.mass_rank(case.spaces, case.mesh)
    nx, nz = 24, 2                                       # the structured beam grid at 2.5 mm
    assert rank == 2 * nx * (nz + 1)                     # vertices with x > 0
    for bad in (0, rank + 1):
        with pytest.raises(ValueError, match="n_modes"):
            modes.modal_analysis(case, bad)
    with pytest.raises(ValueError, match="eta"):
        modes.modal_analysis(case, 2, eta_Pa_s=-1.0)
    case.destroy()


def test_frequency_units_in_one_place():
    """f = omega_bar / (2 pi ell sqrt(rho/G)): the first Euler-Bernoulli value from its
    dimensionless omega_bar^2 = b1^4 E a^2 ell^2 / (12 G L^4)."""
    m = material(cfg(sample=1))
    sc = units.scales_for(m["G"], 0.005)
    E = beam.plane_stress_E(m["G"], m["kappa"])
    w2 = beam.EB_ROOTS[0] ** 4 * E * 0.005 ** 2 * sc.ell_m ** 2 / (12 * m["G"] * 0.06 ** 4)
    f = units.frequency_Hz(sc, m["rho"], math.sqrt(w2))
    assert f == pytest.approx(beam.euler_bernoulli_Hz(E, m["rho"], 0.06, 0.005, n=1)[0], rel=1e-12)


def test_newton_jacobian_reused_only_when_current():
    """Right after a converged Newton solve the matrix already holds J(X*) (the fused last
    evaluation): the modes from it equal those of a fresh assembly; after another state's
    Newton solve (another load) it is current at the new state only."""
    case = solved_case(cfg(sample=4, params="fitted", H0=-10e3, h_beam=2.5), comm=PETSc.COMM_SELF)
    assert case.solver.jacobian_current_at(case.X)
    f_reused = [m.f_Hz for m in modes.modal_analysis(case, 3).modes]
    assert not case.solver.jacobian_current_at(case.X)          # the modal analysis marked it
    f_fresh = [m.f_Hz for m in modes.modal_analysis(case, 3).modes]
    np.testing.assert_allclose(f_reused, f_fresh, rtol=1e-12)
    X_old = case.X.copy()
    case.follow_H0([-12e3])
    assert case.solver.jacobian_current_at(case.X) and not case.solver.jacobian_current_at(X_old)
    X_old.destroy()
    case.destroy()


@pytest.mark.mpi
@pytest.mark.parametrize("air,reuse", [("extension", 0), ("paper", 0), ("extension", 10)])
def test_a_failed_factorization_after_the_modes_rejects_the_step(air, reuse, monkeypatch, comm):
    """SLEPc's shift-and-invert sets the KSP it shares with Newton to raise on a failed solve; after
    the modal analysis a failed factorization (injected: a singular Jacobian) must still be a
    rejected step with its MUMPS reason, not an exception, and the retried step converges. With
    ``reuse`` the Newton steps are GMRES on a reused factor (the extension model's default along a
    path is N = 3), which the modal analysis switches to preonly and back."""
    from maepetsc.solve import faults

    monkeypatch.setenv(faults.ENV, "singular:H0=4000,times=1")
    case = solved_case(cfg(sample=4, params="fitted", H0=0.0, h_beam=1.0, air=air, path_h_beam=0.0))
    try:
        if reuse:
            case.solver.reuse_factorizations(reuse)
        ksp = case.solver.snes.getKSP()
        before = (ksp.getType(), ksp.getErrorIfNotConverged())
        assert modes.bending_frequencies(case)[0][0] > 0
        assert (ksp.getType(), ksp.getErrorIfNotConverged()) == before
        case.set_load(1.0, -5e3)
        X0 = case.X.copy()
        ok, _, reason = case.solver.solve(case.X)
        assert not ok and reason.startswith("DIVERGED_LINEAR_SOLVE") and "MUMPS" in reason, reason
        X0.copy(case.X)
        ok, _, reason = case.solver.solve(case.X)        # the fault was injected once
        assert ok, reason
        X0.destroy()
    finally:
        case.destroy()


def test_a_magnet_softens_the_soft_beam_quadratically_in_its_remanence():
    """A soft beam (sample 1, Mr = 0, chi0 = 3.27, no gravity, no field) with a 10 x 5 mm magnet 3 mm
    below its tip: the magnet's pull is a negative stiffness, so f1 falls; for a linear soft body the
    pull and its gradient scale with the square of the magnet's field, so the drop of f1^2 at
    Mr = 10 kA/m is 4 times that at 5 kA/m, up to the static deflection's change of the gap
    (measured ratio 4.11, asserted 3.8 - 4.4; f1 falls by 0.34 % and 1.41 %). The magnet's field
    enters the modal matrix through the equilibrium's potential (a fixed magnet's remanence term is
    linear in psi): modes about a state without it would show no drop."""
    soft = dict(sample=1, Mr=0.0, chi0=3.27, H0=0.0, gravity=False, h_beam=1.25)
    f2 = {}
    for Mr in (0.0, 5e3, 10e3):
        mag = [{"center_mm": [55.0, -8.0], "size_mm": [10.0, 5.0], "Mr_A_per_m": Mr, "angle_deg": 90.0}]
        case = solved_case(cfg(**soft, magnet=mag), comm=PETSc.COMM_SELF)
        f2[Mr] = modes.modal_analysis(case, 1).modes[0].f_Hz ** 2
        case.destroy()
    d1, d2 = f2[0.0] - f2[5e3], f2[0.0] - f2[10e3]
    assert d1 > 1e-4 * f2[0.0], f2
    print("f1^2", f2, "drop ratio", d2 / d1, "f1 drops", [1 - np.sqrt(f2[m] / f2[0.0]) for m in (5e3, 10e3)])
    assert 3.8 < d2 / d1 < 4.4, (d1, d2)
