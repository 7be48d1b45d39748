"""Physics options in 3D through the 2D code paths (issue #37 item 6): programmed remanence
([[remanence]] segments, a remanence function), material regions ([[region]] boxes: mesh
planes of the generated tetrahedral mesh) and the saturating soft-magnetic laws (ms_law).
Taylor tests of the assembled 3D residual/Jacobian with each option, and physical checks
against the 2D model or the option's own limit."""
import numpy as np
import pytest
from petsc4py import PETSc

from maepetsc.model import config as cfgmod
from maepetsc.solve import loadpath, quantities
from maepetsc.solve.problem import Cantilever
from tests.helpers import assert_partitioned
from tests.solve.helpers import assembled_taylor_orders

# a coarse 3D case (P1 u: fast Taylor tests)
COARSE = {"dim": 3, "length": 20.0, "thickness": 4.0, "width": 6.0, "corner_radius": 0.0, "h_beam": 2.0,
          "box": [8.0, 8.0, 8.0], "h_far": 6.0, "u_degree": 1, "sample": 4, "params": "fitted", "H0_angle": 30.0}
SEGMENTS = [{"x_mm": [0.0, 9.0], "angle_deg": 60.0}, {"x_mm": [9.0, 20.0], "angle_deg": 200.0, "Mr": 20e3}]
LAYER = [{"z_mm": [-2.0, 0.0], "x_mm": [4.0, 20.0], "G": 5e5, "chi0": 0.5, "rho": 1200.0}]


def _case(comm=None, **kw):
    return Cantilever(cfgmod.validate({**COARSE, **kw}), PETSc, comm=comm)


@pytest.mark.parametrize("u_degree, air", [(1, "extension"), (2, "extension"), (1, "paper")])
def test_taylor_3d_with_segments_and_a_region(u_degree, air):
    """Two remanence segments at angles and a softer, permeable bottom layer: per-cell rows of the
    3D kernels; the assembled Jacobian is the derivative of the residual (order 2)."""
    c = _case(u_degree=u_degree, air=air, remanence=SEGMENTS, region=LAYER)
    assert c.rows.n_rows >= 4
    x_mm = c.mesh.points[c.mesh.cells].mean(axis=1)[:, 0] * 1e3
    beam = c.mesh.region == 0
    assert {tuple(np.unique(c.cell_row[beam & (x_mm < 9.0)]))} != {tuple(np.unique(c.cell_row[beam & (x_mm > 9.0)]))}
    c.set_load(1.0, -30e3)
    orders, errs = assembled_taylor_orders(c)
    print("Taylor orders", orders)
    assert min(orders) > 1.9, (orders, errs)
    c.destroy()


def _tip(c, H0=20e3):
    loadpath.run_branches(c, loadpath.branches_of([H0]))
    tip = quantities.state_summary(c, c.X).tip_uz_mm
    c.destroy()
    return tip


def test_region_over_the_whole_beam_is_the_global_material_3d():
    """A [[region]] box covering the whole beam with its own G, chi0, Mr, rho gives the run with
    that material globally (same mesh: the box's boundaries are the beam's faces); the run's own
    material (negative control) gives another tip."""
    mat = {"G": 2.5e6, "chi0": 0.8, "Mr": 60e3, "rho": 1500.0}
    glob = _tip(_case(**mat))
    reg = _tip(_case(region=[{"x_mm": [0.0, 20.0], "z_mm": [-2.0, 2.0], **mat}]))
    plain = _tip(_case())
    print("whole-beam region vs global: tips", reg, glob, "rel. difference", reg / glob - 1, "plain", plain)
    assert reg == pytest.approx(glob, rel=1e-8, abs=0.0)
    assert abs(plain / glob - 1) > 1e-2        # measured 0.020


def test_remanence_function_in_3d_equals_uniform_and_segments():
    """A constant remanence function is the uniform Mr along Mr_angle; a piecewise one is the
    [[remanence]] segments (same mesh, the segments' planes); a 10 % weaker function (negative
    control) is not."""
    c = _case()
    Mr = c.material["Mr"]
    c.destroy()
    uniform = _tip(_case())
    const = _tip(Cantilever(cfgmod.validate(COARSE), PETSc, remanence=lambda x, z: (Mr, 0.0)))
    weak = _tip(Cantilever(cfgmod.validate(COARSE), PETSc, remanence=lambda x, z: (0.9 * Mr, 0.0)))
    print("constant function vs uniform: rel. difference", const / uniform - 1)
    assert const == pytest.approx(uniform, rel=1e-10, abs=0.0)
    assert abs(weak / uniform - 1) > 1e-2

    def piecewise(x, z):
        d1, d2 = np.radians(60.0), np.radians(200.0)
        first = x < 9e-3
        return np.where(first, Mr * np.cos(d1), 20e3 * np.cos(d2)), np.where(first, Mr * np.sin(d1), 20e3 * np.sin(d2))

    seg_cfg = cfgmod.validate({**COARSE, "remanence": SEGMENTS})
    seg = _tip(Cantilever(seg_cfg, PETSc))
    fun = _tip(Cantilever(seg_cfg, PETSc, remanence=piecewise))
    print("piecewise function vs segments: rel. difference", fun / seg - 1, "tips", fun, seg, uniform)
    assert fun == pytest.approx(seg, rel=1e-10, abs=0.0)
    assert abs(seg / uniform - 1) > 1e-2


@pytest.mark.parametrize("u_degree, law", [(1, "froehlich"), (2, "langevin"), (1, "langevin")])
def test_taylor_3d_with_a_saturating_law(u_degree, law):
    """ms_law in 3D (the tet saturation loop on the beam cells, chi0 = 0 in the linear kernels):
    the assembled Jacobian is the derivative of the residual, at a field near the knee."""
    c = _case(u_degree=u_degree, ms_law=law, Ms=3e5)
    assert c.asm.saturation is not None and float(c.asm.params[:, 1].max()) == 0.0
    c.set_load(1.0, -60e3)
    orders, errs = assembled_taylor_orders(c)
    print("Taylor orders", orders)
    assert min(orders) > 1.9, (orders, errs)
    c.destroy()


def test_saturating_law_in_3d_approaches_linear_at_small_field():
    """Froehlich with Ms so large that chi0 |H| / Ms ~ 1e-4 gives the linear law's tip; halving
    |H| / Ms halves the gap (M = chi0 h (1 - chi0 h / Ms + ...)); at the iron Ms of sample 4 the
    soft filler saturates and the tip differs (negative control)."""
    kw = {"Mr": 0.0, "chi0": 2.0, "gravity": False}
    lin = _tip(_case(**kw), H0=-30e3)
    gaps = [abs(_tip(_case(**kw, ms_law="froehlich", Ms=ms), H0=-30e3) / lin - 1) for ms in (3e8, 6e8)]
    sat = _tip(_case(**kw, ms_law="froehlich", Ms=2e4), H0=-30e3)
    print("saturating vs linear tip gaps", gaps, "saturated", sat / lin)
    assert gaps[0] < 1e-3 and gaps[0] / gaps[1] == pytest.approx(2.0, rel=0.1), gaps
    assert abs(sat / lin - 1) > 1e-2


MAGNETS = [{"center_mm": [17.0, -6.0], "size_mm": [5.0, 3.0], "Mr_A_per_m": 2e5, "angle_deg": 70.0},
           {"center_mm": [8.0, 5.5], "size_mm": [6.0, 2.0], "width_mm": 4.0, "chi0": 2.0}]


@pytest.mark.parametrize("u_degree, air", [(1, "extension"), (2, "extension"), (1, "paper")])
def test_taylor_3d_with_magnets(u_degree, air):
    """A remanent and a soft magnet box in the air: their cells' rows (beam kind at F = I), fixed
    u on their nodes and the mesh motion around them."""
    c = _case(u_degree=u_degree, air=air, magnet=MAGNETS)
    m = c.mesh
    assert m.magnet_names == ("magnet_0", "magnet_1") and set(np.unique(c.cell_row)) == {0, 1, 2}
    for k, (x0, z0, x1, z1) in enumerate(((14.5, -7.5, 19.5, -4.5), (5.0, 4.5, 11.0, 6.5))):
        P = m.points[m.cells[m.magnet == k]] * 1e3
        w = 3.0 if k == 0 else 2.0                        # half the width: a half model
        assert np.allclose([P[..., 0].min(), P[..., 0].max(), P[..., 2].min(), P[..., 2].max()], [x0, x1, z0, z1])
        assert P[..., 1].min() == pytest.approx(0.0, abs=1e-9) and P[..., 1].max() == pytest.approx(w)
    u_fixed = c.spaces.fixed[c.spaces.u_dofs(np.unique(m.cells[m.region == 2]))]
    assert u_fixed.all()
    c.set_load(1.0, -30e3)
    assert c.asm.params.shape[0] == 3
    orders, errs = assembled_taylor_orders(c)
    print("Taylor orders", orders)
    assert min(orders) > 1.9, (orders, errs)
    c.destroy()


def _box_magnet_field(points, box, Mr, n=40):
    """H (A/m) at ``points`` (m, (np, 3)) of the box [x0, x1] x [y0, y1] x [z0, z1] (m) uniformly
    magnetised along +z: its face charges +Mr on top, -Mr at the bottom (Gauss rule n x n)."""
    (x0, x1), (y0, y1), (z0, z1) = box
    t, w = np.polynomial.legendre.leggauss(n)
    xs, ys = 0.5 * (x1 - x0) * (t + 1) + x0, 0.5 * (y1 - y0) * (t + 1) + y0
    W = np.outer(w, w).ravel() * 0.25 * (x1 - x0) * (y1 - y0)
    X, Y = (a.ravel() for a in np.meshgrid(xs, ys, indexing="ij"))
    H = np.zeros_like(points)
    for z, sigma in ((z1, Mr), (z0, -Mr)):
        d = points[:, None, :] - np.stack([X, Y, np.full_like(X, z)], axis=1)[None]
        H += sigma / (4 * np.pi) * np.einsum("q,pqk->pk", W, d / np.linalg.norm(d, axis=2, keepdims=True) ** 3)
    return H


def test_box_magnet_field_in_3d_is_the_analytic_one():
    """Rigid magnetostatics: a 6 x 6 x 4 mm box magnet (Mr 100 kA/m along +z) 4 mm below a beam of
    air (chi0 = Mr = 0); the beam's mean H (x and z) against the field of the box's face charges at
    the same cells. Measured: H_z 0.65 % above the analytic mean, H_x (zero by symmetry) 1e-4 of H_z;
    the error is the air box's (psi = 0 on it): 2.9 % with d_z = 25 mm (about (40/25)³ times more),
    the same at h_beam 0.5 mm or h_far 3 mm. A box of twice the width (negative control) has
    another field."""
    kw = {**COARSE, "rigid": True, "chi0": 0.0, "Mr": 0.0, "gravity": False, "H0": 0.0, "h_beam": 1.0,
          "box": [35.0, 35.0, 40.0], "h_far": 6.0,
          "magnet": [{"center_mm": [10.0, -8.0], "size_mm": [6.0, 4.0], "width_mm": 6.0, "Mr_A_per_m": 1e5,
                      "angle_deg": 90.0}]}
    c = Cantilever(cfgmod.validate(kw), PETSc)
    c.set_load(1.0, 0.0)
    ok, _, reason = c.solver.solve(c.X)
    assert ok, reason
    raw = quantities.gather_raw(c, c.X)
    fe = np.array(quantities.body_means(c, raw)["H_mean_body_A_per_m"])
    m = c.mesh
    beam = m.region == 0
    vol = m.cell_measures()[beam]
    cen = m.points[m.cells[beam]].mean(axis=1)

    def mean(width_m):
        H = _box_magnet_field(cen, ((7e-3, 13e-3), (-width_m / 2, width_m / 2), (-10e-3, -6e-3)), 1e5)
        return (H * vol[:, None]).sum(0) / vol.sum()

    exact, wide = mean(6e-3), mean(12e-3)
    c.destroy()
    err = np.abs(fe - exact)[[0, 2]] / np.abs(exact[2])
    print("box magnet: FE", fe, "analytic", exact, "rel. error (x, z)", err)
    assert err.max() < 0.012, (fe, exact)
    assert np.abs(wide - exact)[2] > 10 * 0.012 * abs(exact[2])


@pytest.mark.mpi
@pytest.mark.parametrize("opts", [{"remanence": SEGMENTS, "region": LAYER, "magnet": MAGNETS},
                                  {"remanence": SEGMENTS, "ms_law": "froehlich", "Ms": 3e5, "u_degree": 2}],
                         ids=["segments-region-magnets", "froehlich-P2"])
def test_3d_options_on_one_and_two_ranks(comm, opts):
    """Segments, a region and two magnets (P1), and Froehlich with segments (P2), solved at
    H0 = -30 kA/m on all ranks and on each rank alone: the same raw solution to 1e-8."""
    raws = []
    for pc in (PETSc.COMM_WORLD, PETSc.COMM_SELF):
        c = _case(comm=pc, **opts)
        if pc is PETSc.COMM_WORLD:
            assert_partitioned(c.asm.cell_part, comm, beam=c.mesh.region == 0)
        loadpath.run_branches(c, loadpath.branches_of([-30e3]))
        raws.append(quantities.gather_raw(c, c.X))
        c.destroy()
    scale = np.abs(raws[1]).max()
    diff = np.abs(raws[0] - raws[1]).max() / scale
    print("1 vs", comm.size, "ranks: max raw difference / max raw", diff)
    assert scale > 0 and diff < 1e-8


@pytest.mark.slow
def test_soft_beam_deflects_towards_a_3d_magnet():
    """A soft beam (chi0 3.27, no remanence, no weight, no field; P2, h_beam 1 mm) with a remanent
    box magnet 3 mm below (then above) its tip, magnetised towards the beam: the tip moves towards
    the magnet, by the same amount either side (measured -0.19400 and +0.19406 mm: the mesh is not
    mirror-symmetric); a beam without susceptibility (negative control) moves by 1.6e-3 of that
    (the discrete field's pull on a body of vacuum; 0.2 at h_beam 2 mm)."""
    tips = {}
    for side, chi0 in ((-1, 3.27), (-1, 0.0), (1, 3.27)):
        mag = [{"center_mm": [17.0, side * 6.5], "size_mm": [6.0, 3.0], "width_mm": 8.0, "Mr_A_per_m": 2e5,
                "angle_deg": side * 90.0}]
        c = _case(Mr=0.0, chi0=chi0, gravity=False, H0=0.0, magnet=mag, u_degree=2, box=[8.0, 8.0, 12.0],
                  h_beam=1.0)
        c.solve_gravity()
        tips[side, chi0] = quantities.state_summary(c, c.X).tip_uz_mm
        c.destroy()
    print("soft beam and a 3D magnet: tips (mm)", tips)
    assert tips[-1, 3.27] < 0 < tips[1, 3.27], tips
    assert tips[1, 3.27] == pytest.approx(-tips[-1, 3.27], rel=2e-3), tips
    assert abs(tips[-1, 0.0]) < 5e-3 * abs(tips[-1, 3.27]), tips


# a wide thin hard-magnetic beam (b = 10 a) with Poisson's ratio 0 (kappa = 2/3): no lateral
# contraction, so the 3D beam and the 2D strip are both Euler-Bernoulli beams (E = 2 G, L/a = 20);
# Mr small against H0 (the couple mu0 Mr H0 dominates the beam's own field); P2 in 2D and 3D
THIN = {"length": 20.0, "thickness": 1.0, "box": [10.0, 10.0, 10.0], "gravity": False, "chi0": 0.0, "Mr": 2e3,
        "H0": 20e3, "kappa": 2.0 / 3.0, "u_degree": 2}
THIN_2D = {"h_beam": 0.25, "path_h_beam": 0.0}
THIN_3D = {"dim": 3, "width": 10.0, "corner_radius": 0.0, "h_beam": 1.0, "h_far": 4.0}
THIN_CASES = {"uniform": {},
              "reversed at x = 12 mm": {"remanence": [{"x_mm": [0.0, 12.0]}, {"x_mm": [12.0, 20.0], "angle_deg": 180.0}]},
              "3 G on x < 8 mm": {"region": [{"x_mm": [0.0, 8.0], "G": 3 * 1.7e6}]}}


def _beam_theory_tip_mm(case):
    """Euler-Bernoulli tip of the clamped beam under the distributed couple mu0 Mr_x(x) H0 per volume
    (small rotation): w(L) = ∫ M(x) (L - x) / (E(x) I) dx, M(x) = ∫_x^L c(s) a ds per unit width."""
    L, a, G = 20e-3, 1e-3, 1.7e6
    x = np.linspace(0.0, L, 20001)
    sign = np.where(x < 12e-3, 1.0, -1.0) if "remanence" in case else np.ones_like(x)
    E = 2.0 * G * np.where(x < 8e-3, 3.0, 1.0) if "region" in case else 2.0 * G * np.ones_like(x)
    c = 4e-7 * np.pi * 2e3 * 20e3 * sign * a
    dx = x[1] - x[0]
    M = np.concatenate([np.cumsum((0.5 * (c[1:] + c[:-1]) * dx)[::-1])[::-1], [0.0]])
    f = M * (L - x) / (E * a ** 3 / 12)
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * dx) * 1e3)


@pytest.mark.slow
def test_3d_segments_and_region_against_2d_and_beam_theory():
    """The wide thin beam uniform, with its remanence reversed on [12, 20] mm and three times as
    stiff on [0, 8] mm: 3D (segments and region as mesh planes of the tet mesh) against 2D (P2) and
    the beam formula (measured: docs/3d-options.md). 2D P1 at this h_beam locks (0.84 of the
    formula), and with kappa = 150 the clamp of the wide 3D plate stiffens it (docs/3d-vs-2d.md):
    neither is the option's check."""
    for name, opt in THIN_CASES.items():
        tips = {}
        for dim, kw in ((2, THIN_2D), (3, THIN_3D)):
            c = Cantilever(cfgmod.validate({**THIN, **kw, **opt}), PETSc)
            loadpath.run_branches(c, loadpath.branches_of([THIN["H0"]]))
            tips[dim] = quantities.state_summary(c, c.X).tip_uz_mm
            c.destroy()
        beam = _beam_theory_tip_mm(opt)
        print(f"{name}: 2D {tips[2]:.5f} 3D {tips[3]:.5f} beam {beam:.5f} mm; 3D/2D {tips[3] / tips[2]:.4f}, "
              f"3D/beam {tips[3] / beam:.4f}")
        assert tips[3] / tips[2] == pytest.approx(1.0, abs=5e-3), (name, tips)
        assert tips[3] / beam == pytest.approx(1.0, abs=5e-3), (name, tips, beam)


def test_region_laws_in_3d():
    """[[region]] elastic laws on the tet kernels: a whole-beam Yeoh region = the Yeoh run (same mesh:
    the box's boundaries are the beam's faces), a Gent lower layer lies strictly between the uniform
    beams, and the assembled Jacobian with three laws in the table is the residual's derivative.
    Measured (G = 100 kPa, H0 = 40 kA/m at 30 degrees): tips Peng-Landel 2.37172, Yeoh 2.36054 (the
    region equal to it bitwise), Gent 2.36603, Gent lower half 2.36793 mm; Taylor orders 2.003, 2.001."""
    soft = {"G": 1e5}                                         # Pa: a tip of ~1/5 L, where the laws differ
    yeoh = {"law": "yeoh", "C20": 1e5, "C30": 0.0}
    gent = {"law": "gent", "Jm": 0.5}
    whole = {"x_mm": [0.0, 20.0], "z_mm": [-2.0, 2.0]}
    lower = {"x_mm": [0.0, 20.0], "z_mm": [-2.0, 0.0]}
    reg = _tip(_case(**soft, region=[dict(whole, **yeoh)]), 40e3)
    glob = _tip(_case(**soft, **yeoh), 40e3)
    pl = _tip(_case(**soft), 40e3)
    g = _tip(_case(**soft, **gent), 40e3)
    half = _tip(_case(**soft, region=[dict(lower, **gent)]), 40e3)
    print(f"3D region laws: Yeoh region {reg}, Yeoh run {glob}, Peng-Landel {pl}, Gent {g}, Gent lower half {half}")
    assert reg == pytest.approx(glob, rel=1e-8, abs=0.0)
    assert abs(glob / pl - 1) > 1e-3                          # the law is not ignored
    lo, hi = sorted((abs(pl), abs(g)))
    assert lo + 0.05 * (hi - lo) < abs(half) < hi - 0.05 * (hi - lo), (half, pl, g)
    c = _case(**soft, region=[dict(lower, **gent), {"x_mm": [10.0, 20.0], "z_mm": [0.0, 2.0], **yeoh}])
    c.set_load(1.0, -30e3)
    from kernels.constants import LAW_NAMES, P_LAW
    assert {LAW_NAMES.index(n) for n in ("peng-landel", "yeoh", "gent")} <= set(c.asm.params[:, P_LAW])
    orders, errs = assembled_taylor_orders(c)
    print("Taylor orders, three laws in 3D", orders)
    assert min(orders) > 1.9, (orders, errs)
    c.destroy()


@pytest.mark.mpi
@pytest.mark.parametrize("u_degree", [1, 2])
def test_applied_field_model_in_3d_one_and_two_ranks(comm, u_degree):
    """field_model = applied (psi fixed, H = H0) on the tet kernels: the assembled Jacobian is the
    residual's derivative (order 2), and the solve at 20 kA/m gives the same raw solution on all
    ranks and on each rank alone (1e-8); the beam's own field (full) gives another tip."""
    kw = dict(field_model="applied", kappa=150.0, u_degree=u_degree)
    c = _case(**kw)
    assert c.spaces.fixed[c.spaces.n_u:].all()
    c.set_load(1.0, 20e3)
    orders, errs = assembled_taylor_orders(c)
    print("3D applied Taylor orders", orders)
    assert min(orders) > 1.9, (orders, errs)
    c.destroy()
    raws, tips = [], []
    for pc in (PETSc.COMM_WORLD, PETSc.COMM_SELF):
        c = _case(comm=pc, **kw)
        if pc is PETSc.COMM_WORLD:
            assert_partitioned(c.asm.cell_part, comm, beam=c.mesh.region == 0)
        loadpath.run_branches(c, loadpath.branches_of([20e3]))
        raws.append(quantities.gather_raw(c, c.X))
        tips.append(quantities.state_summary(c, c.X).tip_uz_mm)
        c.destroy()
    diff = np.abs(raws[0] - raws[1]).max() / np.abs(raws[1]).max()
    full = _tip(_case(kappa=150.0, u_degree=u_degree), 20e3)
    print(f"3D applied: 1 vs {comm.size} ranks raw difference {diff:.2e}; tips {tips[0]:.6g} (applied), "
          f"{full:.6g} mm (full)")
    assert diff < 1e-8 and tips[0] == pytest.approx(tips[1], rel=1e-8)
    assert abs(full / tips[0] - 1) > 1e-3
