"""The 3D cantilever solved end to end (``Cantilever`` with dim = 3: generate3d, spaces, the tet
kernels of kernels.loops_tet, MUMPS): rest state, assembled Taylor tests, the gravity sag of a
slender beam against beam theory, a hard-magnetic wide beam against the 2D model, 1 vs 2 ranks."""
import math

import numpy as np
import pytest
from petsc4py import PETSc

from maepetsc.fem import mesh as meshmod
from maepetsc.model import config as cfgmod
from maepetsc.solve import quantities
from maepetsc.solve import loadpath
from maepetsc.solve.problem import Cantilever
from tests.helpers import assert_partitioned

# a small case: about 2e3 vertices, 1e4 to 2.5e4 dofs
SMALL = {"dim": 3, "h_beam": 2.5, "box": [20.0, 20.0, 30.0], "h_far": 10.0, "u_degree": 1}


def _case(comm=None, **kw):
    cfg = cfgmod.validate({**SMALL, **kw})
    return Cantilever(cfg, PETSc, comm=comm)


@pytest.mark.parametrize("u_degree, air", [(1, "extension"), (2, "extension"), (1, "paper")])
def test_zero_residual_at_rest(u_degree, air):
    """No weight, no field, no remanence: X = 0 is an equilibrium, the residual is zero; the
    weight alone (negative control) makes it nonzero."""
    c = _case(u_degree=u_degree, air=air, gravity=False, Mr=0.0)
    F = c.X.duplicate()
    c.asm.residual(c.X, F)
    assert F.norm() < 1e-14
    c.cfg = c.cfg.replace(gravity=True)
    c.set_load(1.0, 0.0)
    c.asm.residual(c.X, F)
    assert F.norm() > 1e-6
    c.destroy()


def _random_state(c, scale, seed):
    v = c.X.duplicate()
    v.setArray(np.random.default_rng(seed + c.comm.rank).normal(size=c.asm.n_own) * scale)
    return v


@pytest.mark.parametrize("u_degree, air", [(1, "extension"), (2, "extension"), (1, "paper"), (2, "paper")])
def test_taylor_of_the_assembled_3d_cantilever(u_degree, air):
    """Jacobian: ||R(X + t dX) - R(X) - t J dX|| is O(t^2) at a random state of the remanent,
    permeable beam in an oblique field with gravity; paper air (every row from the energy): the
    residual is the energy's gradient, E(X + t dX) - E(X) - t R.dX is O(t^2)."""
    c = _case(u_degree=u_degree, air=air, H0_angle=60.0)
    c.set_load(1.0, 30e3)
    X, dX = _random_state(c, 2e-3, 1), _random_state(c, 1.0, 2)
    F, G, Ad = (c.X.duplicate() for _ in range(3))
    A = c.asm.create_mat()
    c.asm.residual(X, F)
    c.asm.jacobian(X, A)
    A.mult(dX, Ad)
    rem, wrong = [], []
    for t in (1e-4, 5e-5):
        Y = X.copy()
        Y.axpy(t, dX)
        assert c.asm.residual(Y, G) == 0
        G.axpy(-1.0, F)
        G.axpy(-t, Ad)
        rem.append(G.norm())
        G.axpy(-1e-2 * t, Ad)                        # negative control: J off by 1 %
        wrong.append(G.norm())
        Y.destroy()
    assert rem[0] / rem[1] == pytest.approx(4.0, rel=0.05), rem
    assert wrong[0] / wrong[1] < 2.2, wrong          # first order
    if air == "paper":
        e0, slope = c.asm.energy(X), F.dot(dX)
        erem = []
        for t in (1e-4, 5e-5):
            Y = X.copy()
            Y.axpy(t, dX)
            erem.append(abs(c.asm.energy(Y) - e0 - t * slope))
        assert erem[0] / erem[1] == pytest.approx(4.0, rel=0.05), erem
    A.destroy()
    c.destroy()


def _beam_formula_m(m, L, A, I):
    """Tip sag of a clamped beam under its weight with shear (Timoshenko, shear coefficient 5/6);
    E of the small-strain law: E = 9 K G / (3 K + G), K = kappa G."""
    G, K = m["G"], m["kappa"] * m["G"]
    E = 9 * K * G / (3 * K + G)
    q = m["rho"] * 9.81 * A
    return q * L ** 4 / (8 * E * I) + q * L ** 2 / (2 * (5 / 6) * G * A)


def rounded_section(a, b, r):
    """Area and second moment about y (z vertical) of the a x b section with corners rounded to r."""
    zc = a / 2 - r
    square = r * ((a / 2) ** 3 - zc ** 3) / 3                     # int z^2 over a corner's r x r square
    quarter = zc ** 2 * math.pi * r ** 2 / 4 + 2 * zc * r ** 3 / 3 + math.pi * r ** 4 / 16
    return a * b - (4 - math.pi) * r ** 2, b * a ** 3 / 12 - 4 * (square - quarter)


def mesh_section(m):
    """Area and second moment about y of the mesh's clamped face (the polygonal section the
    cells have; the half model's half, which gives the same A / I)."""
    P = m.points[m.facets[meshmod.CLAMP]]                          # (nf, 3, 3)
    d1, d2 = P[:, 1, 1:] - P[:, 0, 1:], P[:, 2, 1:] - P[:, 0, 1:]
    area = 0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    z = P[:, :, 2]
    Iz = area / 6 * ((z ** 2).sum(1) + z[:, 0] * z[:, 1] + z[:, 1] * z[:, 2] + z[:, 2] * z[:, 0])
    return area.sum(), Iz.sum()


# the slender beam: L / b = 20, a = b = 2 mm; G raised to 170 MPa so that the sag (0.07 mm) is a
# small load (sag / L ~ 2e-3); P2 displacement (P1 tets lock: 0.54 of the beam formula for L = 60 mm at
# h_beam 0.5 mm, docs/3d-solve.md); a tight air box (the field is zero)
SAG = {"length": 40.0, "thickness": 2.0, "width": 2.0, "h_beam": 0.5, "box": [1.5, 1.5, 1.5], "h_far": 1.5,
       "Mr": 0.0, "G": 1.7e8, "u_degree": 2, "gravity_steps": 1, "H0": 0.0}
# measured (h_beam 0.5 mm): tip / formula = 0.9820 (sharp), 0.9822 (r = 0.5 mm, the mesh's section):
# the clamp that stops the lateral contraction and the mesh make the beam stiffer (h_beam 1 mm:
# 0.9734 sharp; L = 60 mm: 0.9829 at h_beam 1 mm, 0.9876 at 0.5 mm)
SAG_TOL = 0.045
# measured (h_beam 0.5 mm): the rounded / sharp tip ratio, 1.11412, equals the formula's ratio on the
# mesh's sections, 1.11399, to 1.2e-4 (on the exact sections, 1.0855, it is 2.6 % off: the mesh's
# section is the inscribed polygon of the arcs; at h_beam 1 mm the rounded beam's tip is 2.8 % off)
SECTION_TOL = 4e-4


@pytest.mark.slow
def test_gravity_sag_of_a_slender_beam():
    tips, formula_mesh, formula_exact = {}, {}, {}
    for r in (0.0, 0.5):
        c = _case(**SAG, corner_radius=r)
        c.solve_gravity()
        s = quantities.state_summary(c, c.X)
        L, a = 40e-3, 2e-3
        tips[r] = -s.tip_uz_mm * 1e-3
        formula_mesh[r] = _beam_formula_m(c.material, L, *mesh_section(c.mesh))
        formula_exact[r] = _beam_formula_m(c.material, L, *rounded_section(a, a, r * 1e-3))
        assert s.extra["width_profile"][0] == [0.0, s.tip_uz_mm]            # the tip is the profile's y = 0
        c.destroy()
    assert abs(tips[0.0] / formula_exact[0.0] - 1) < SAG_TOL
    assert abs(tips[0.5] / formula_mesh[0.5] - 1) < SAG_TOL
    ratio = tips[0.5] / tips[0.0]
    assert ratio == pytest.approx(formula_mesh[0.5] / formula_mesh[0.0], rel=SECTION_TOL)
    # negative controls: the sharp section's formula, and the exact rounded one, miss the mesh's
    assert abs(ratio - 1) > 100 * SECTION_TOL
    assert abs(ratio / (formula_exact[0.5] / formula_exact[0.0]) - 1) > 20 * SECTION_TOL


@pytest.mark.slow
def test_hard_magnetic_wide_beam_against_2d():
    """A remanent (Mr along x, chi0 = 0) beam of width 10 a in a small transverse field bends
    towards aligning Mr with the field, as the 2D plate: same sign; measured 3D / 2D = 0.951
    (the 2D tip depends on the air box more than the 3D one: 0.8816 with a box of 20 mm)."""
    base = {"length": 20.0, "thickness": 1.0, "box": [10.0, 10.0, 10.0], "gravity": False, "chi0": 0.0,
            "H0": 1000.0}
    tips = {}
    for dim, kw in ((2, {"h_beam": 0.25, "path_h_beam": 0.0}),
                    (3, {"dim": 3, "width": 10.0, "corner_radius": 0.0, "h_beam": 1.0, "u_degree": 2, "h_far": 4.0})):
        c = Cantilever(cfgmod.validate({**base, **kw}), PETSc)
        loadpath.run_branches(c, loadpath.branches_of([base["H0"]]))
        s = quantities.state_summary(c, c.X)
        tips[dim] = s.tip_uz_mm
        if dim == 3:
            w = np.array(s.extra["width_profile"])
            assert w[0, 0] == 0.0 and w[-1, 0] == pytest.approx(5.0)
            assert np.all(np.diff(w[:, 1]) < 0) and w[-1, 1] > 0.95 * w[0, 1]   # a plate: nearly uniform
        c.destroy()
    assert tips[2] > 0 and tips[3] > 0
    assert abs(tips[3] / tips[2] - 1) < 0.15


@pytest.mark.mpi
def test_3d_solve_on_one_and_two_ranks(comm):
    """Gravity and H0 = -20 kA/m (sample 4 fitted, P1 u, extension air) on all ranks and on each
    rank alone: the same raw solution to 1e-8."""
    raws = []
    for pc in (PETSc.COMM_WORLD, PETSc.COMM_SELF):
        c = _case(comm=pc, H0=-20e3)
        if pc is PETSc.COMM_WORLD:
            assert_partitioned(c.asm.cell_part, comm, beam=c.mesh.region == meshmod.BEAM)
        loadpath.run_branches(c, loadpath.branches_of([-20e3]))
        raws.append(quantities.gather_raw(c, c.X))
        c.destroy()
    scale = np.abs(raws[1]).max()
    assert scale > 0 and np.abs(raws[0] - raws[1]).max() < 1e-8 * scale


# the paper's beam (L/b = 6) under a small weight (G raised: sag / L ~ 1e-3), fully clamped, on a
# coarse P2 mesh in a thin air box (the field is zero); `clamp3d runs/clamp3d.toml` runs the mesh series
CLAMP = {"sample": 4, "params": "fitted", "G": 1.7e8, "Mr": 0.0, "H0": 0.0, "gravity_steps": 1, "u_degree": 2,
         "h_beam": 3.0, "h_far": 3.0, "box": [1.5, 1.5, 6.5], "corner_radius": 0.0}


def _sag_m(**kw):
    c = Cantilever(cfgmod.validate(kw), PETSc)
    loadpath.run_branches(c, loadpath.branches_of([0.0]))
    tip = -quantities.state_summary(c, c.X).tip_uz_mm * 1e-3
    A, I = mesh_section(c.mesh) if kw.get("dim") == 3 else (c.beam.a_m, c.beam.a_m ** 3 / 12)
    formula = _beam_formula_m(c.material, c.beam.L_m, A, I)
    c.destroy()
    return tip, formula


def test_clamp_stiffens_the_nearly_incompressible_beam_at_L_over_b_6():
    """At L/b = 6 the fully clamped 3D beam with kappa = 150 (Poisson's ratio 0.497) sags less than beam
    theory on its own section (measured 0.9436 at h_beam 3 mm; 0.9576 at 1 mm, docs/3d-vs-2d.md) and
    less than the 2D plane-stress strip (0.9952 of its formula at h_beam 0.25 mm, 0.9953 at 0.5 mm): the clamp stops the section's
    lateral contraction. Negative control: with Poisson's ratio 0 (kappa = 2/3) there is no lateral
    contraction to stop and the 3D beam follows beam theory (measured 0.99988)."""
    tip3, f3 = _sag_m(**CLAMP, dim=3, kappa=150.0)
    two = {k: v for k, v in CLAMP.items() if k not in ("h_far", "corner_radius", "box", "h_beam")}
    tip2, f2 = _sag_m(**two, kappa=150.0, h_beam=0.5, path_h_beam=0.0, box=[1.5, 1.5, 4.0])
    assert 0.90 < tip3 / f3 < 0.975
    assert abs(tip2 / f2 - 0.9952) < 3e-3
    assert tip3 / tip2 < 0.98 * f3 / f2
    free3, g3 = _sag_m(**CLAMP, dim=3, kappa=2.0 / 3.0)
    assert abs(free3 / g3 - 1) < 1e-3


def test_mr_angle_on_a_deformed_3d_beam():
    """Remanence at Mr_angle = 60 degrees (chi0 = 0, no gravity) in a field along the beam (H0_angle =
    0, 20 kA/m): the couple mu0 (Mr x H0) = -mu0 Mr H0 sin(60) bends the beam down by millimetres
    (none at Mr_angle = 0). (Mr_angle + 180, -H0) is the same state (psi -> -psi): equal tips to
    1e-9. The 2D plane-stress strip of the same case bends the same way (3D / 2D measured 0.24: two P1
    tets through the thickness lock in bending, asserted 0.1 - 1.2); at Mr_angle = -60 (a sign error of
    the angle) it bends up as much."""
    kw = dict(chi0=0.0, gravity=False, H0_angle=0.0)
    tips = {}
    for ang, H0 in ((60.0, 20e3), (240.0, -20e3)):
        c = _case(Mr_angle=ang, H0=H0, **kw)
        loadpath.run_branches(c, loadpath.branches_of([H0]))
        s = quantities.state_summary(c, c.X)
        tips[ang] = np.array([s.tip_ux_mm, s.tip_uz_mm])
        c.destroy()
    a, b = tips[60.0], tips[240.0]
    assert np.abs(a - b).max() < 1e-9 * np.abs(a).max(), (a, b)
    two = {}
    for ang in (60.0, -60.0):
        c = Cantilever(cfgmod.validate(dict(kw, Mr_angle=ang, H0=20e3, h_beam=1.25, box=[20.0, 20.0, 30.0],
                                            path_h_beam=0.0)), PETSc)
        loadpath.run_branches(c, loadpath.branches_of([20e3]))
        two[ang] = quantities.state_summary(c, c.X).tip_uz_mm
        c.destroy()
    print("3D tip", a, "2D tips", two, "3D / 2D", a[1] / two[60.0])
    assert a[1] < -0.5 and two[60.0] < -1.0 and two[-60.0] == pytest.approx(-two[60.0], rel=1e-3), (a, two)
    assert 0.1 < a[1] / two[60.0] < 1.2, (a, two)
