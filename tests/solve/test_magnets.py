"""Fixed magnetic bodies ([[magnet]]): the remanent disc's dipole field, a soft beam pulled towards a
magnet (and not by a mirror-symmetric pair), the force on a soft disc by virtual work and by the
Maxwell stress, 1 vs 2 ranks, bad input."""
import dataclasses
import json

import numpy as np
import pytest

from maepetsc.fem import meshio_io, mesh as meshmod
from maepetsc.model import config
from maepetsc.post import maxwell
from maepetsc.solve import quantities
from tests.helpers import one_line, run_cli, serial_only
from tests.solve.helpers import PETSc, cfg, solved_case
from tests.solve.magnet_meshes import mirrored_cantilever, two_discs
from tests.helpers import assert_partitioned

R0 = 0.01        # magnet disc radius, m
MR = 30e3


def user_mesh_case(mesh, path, **kw):
    """The rigid case of ``mesh`` written to ``path`` and read back as a user mesh (unit m)."""
    meshio_io.write_mesh(mesh, path)
    c = config.validate({"rigid": True, "mesh": str(path), "mesh_unit": "m", "far_field": "kelvin",
                         "H0": 0.0, "gravity": False, **kw})
    case = solved_case(c)
    return case, quantities.gather_raw(case, case.X)


def disc_errors(h, h_far, tmp_path):
    """A remanent disc magnet (Mr along x, radius R0) in a Kelvin disc of radius 2 R0, with a small
    non-magnetic 'beam' (chi0 = Mr = 0: air) beside it: (interior H error / Mr, max |psi - dipole| in
    the air / (K R0)), K = Mr/2, and the error of a 3D dipole's decay (negative control)."""
    m = two_discs((1.4 * R0, 0.0), 0.2 * R0, (0.0, 0.0), R0, 2 * R0, h, h_far)
    case, raw = user_mesh_case(m, tmp_path / "disc.msh", chi0=0.0, Mr=0.0,
                               magnet=[{"group": "magnet", "Mr_A_per_m": MR, "angle_deg": 0.0}])
    _, cell = quantities.fields(case, raw)
    mag = case.mesh.region == meshmod.MAGNET
    area = case.mesh.cell_measures()
    H = (cell["H_A_per_m"][mag] * area[mag, None]).sum(0) / area[mag].sum()
    sc, sp = case.scales, case.spaces
    psi = raw[sp.psi_offset:sp.psi_offset + sp.n_vertices] * sc.ell_m * sc.H_A_per_m
    x = case.mesh.points
    air = np.setdiff1d(np.unique(m.cells[m.region == meshmod.AIR]), np.unique(m.cells[m.region != meshmod.AIR]))
    K, A = MR / 2, area[mag].sum()           # the dipole moment: M times the polygon's area
    ref = K * A / np.pi * x[:, 0] / (x ** 2).sum(1)
    wrong = K * A / np.pi * R0 * x[:, 0] / (x ** 2).sum(1) ** 1.5
    case.destroy()
    return (np.abs(H - [-MR / 2, 0.0]).max() / MR, np.abs(psi[air] - ref[air]).max() / (K * R0),
            np.abs(psi[air] - wrong[air]).max() / (K * R0))


def test_remanent_disc_magnet_is_a_2d_dipole(tmp_path):
    """Measured: h = R0/8 (R0/5 far): interior 2.6e-5, psi 4.1e-4; h = R0/16: 3.6e-6, 1.1e-4 (orders 3
    and 2: discretisation only; the Kelvin far field leaves no box effect)."""
    e1 = disc_errors(R0 / 8, R0 / 5, tmp_path)
    e2 = disc_errors(R0 / 16, R0 / 10, tmp_path)
    assert e1[0] < 8e-5 and e1[1] < 1.2e-3, e1
    assert e2[0] < 1.2e-5 and e2[1] < 3.5e-4, e2
    assert e1[0] / e2[0] > 4 and e1[1] / e2[1] > 3, (e1, e2)
    assert e1[2] > 0.05, e1                  # a 1/r^2 potential is far off


def test_soft_pole_piece_disc_in_a_uniform_field(tmp_path):
    """A soft pole piece ([[magnet]] chi0 = 3.27, no remanence) as the disc of radius R0 in H0 = 20 kA/m
    (vertical), the Kelvin far field, a small non-magnetic 'beam' beside it: its mean interior H is
    the circular cylinder's 2 H0 / (2 + chi0) (measured 1.9e-5 of H0 at h = R0/8, asserted 1e-4). The
    magnet's chi0 set to 0 (negative control) leaves H0 inside: 62 % of H0 off."""
    m = two_discs((1.4 * R0, 0.0), 0.2 * R0, (0.0, 0.0), R0, 2 * R0, R0 / 8, R0 / 5)
    H0 = 20e3
    err = {}
    for chi in (3.27, 0.0):
        case, raw = user_mesh_case(m, tmp_path / "pole.msh", chi0=0.0, Mr=0.0, H0=H0,
                                   magnet=[{"group": "magnet", "chi0": chi}])
        _, cell = quantities.fields(case, raw)
        mag = case.mesh.region == meshmod.MAGNET
        area = case.mesh.cell_measures()
        H = (cell["H_A_per_m"][mag] * area[mag, None]).sum(0) / area[mag].sum()
        err[chi] = np.abs(H - [0.0, 2 * H0 / (2 + 3.27)]).max() / H0
        case.destroy()
    print("soft pole piece: error / H0", err)
    assert err[3.27] < 1e-4 and err[0.0] > 0.5, err


# ---------------------------------------------------------------- a soft beam next to magnets

SOFT = dict(sample=1, Mr=0.0, chi0=3.27, H0=0.0, gravity=False)
GAP = 3.0                                   # mm between the beam's face and the magnet
MAG_MR = 20e3                               # A/m: the soft beam snaps onto the magnet from about 33 kA/m


def mirrored_tips(tmp_path, top, bottom, h=1.0):
    """Tip (ux, uz) mm of the soft beam in the mirror-symmetric mesh; ``top``/``bottom``: the two
    magnets' (Mr A/m, chi0), the top one magnetised along -z, the bottom one along +z."""
    a = 5.0
    m = mirrored_cantilever(0.06, 0.005, (0.03, 0.03, 0.03),
                            (0.050, (a / 2 + GAP) * 1e-3, 0.060, (a / 2 + GAP + 5.0) * 1e-3), h * 1e-3, 3e-3)
    f = tmp_path / "mirrored.msh"
    meshio_io.write_mesh(m, f)
    mags = [{"group": "top", "Mr_A_per_m": top[0], "chi0": top[1], "angle_deg": -90.0},
            {"group": "bottom", "Mr_A_per_m": bottom[0], "chi0": bottom[1], "angle_deg": 90.0}]
    c = config.validate({**SOFT, "mesh": str(f), "magnet": mags})
    case = solved_case(c)
    s = quantities.state_summary(case, case.X)
    case.destroy()
    return np.array([s.tip_ux_mm, s.tip_uz_mm])


def test_mirror_symmetric_magnets_do_not_deflect(tmp_path):
    """The exactly mirrored mesh: the bottom magnet alone pulls the tip down (measured -0.374 mm), the
    top one alone up by the same amount (to 3e-13), both together: |uz| at round-off (measured
    6e-14 mm)."""
    both = mirrored_tips(tmp_path, (MAG_MR, 0.0), (MAG_MR, 0.0))
    down = mirrored_tips(tmp_path, (0.0, 0.0), (MAG_MR, 0.0))
    up = mirrored_tips(tmp_path, (MAG_MR, 0.0), (0.0, 0.0))
    assert down[1] < -0.1, down
    assert up[1] == pytest.approx(-down[1], rel=1e-9) and up[0] == pytest.approx(down[0], rel=1e-9)
    assert abs(both[1]) < 1e-9 * abs(down[1]), both
    assert abs(both[0]) > 1e-4 * abs(down[1])       # the pair still acts: along the beam (+2e-4 mm)


def test_soft_beam_deflects_towards_a_built_in_magnet():
    """Generated mesh, a 10 x 5 mm magnet (its cells' area and centroid) below (then above) the tip,
    gap 3 mm: measured -0.3562 and
    +0.3562 mm, the mirror images to the generated meshes' asymmetry (measured 6.7e-5 of the tip, asserted
    2e-4). A beam without susceptibility (negative control) moves by 7e-5 of that: the discrete
    field's pull on a body of vacuum (discretisation error, P1 displacement). The pull on a linear soft
    body goes with the square of the magnet's field: halving Mr quarters the tip, up to the
    deflection's change of the gap (measured tip(Mr) / tip(Mr/2) = 4.44, asserted 4.1 - 4.8)."""
    tips = {}
    for side in (-1, 1):
        mag = [{"center_mm": [55.0, side * (2.5 + GAP + 2.5)], "size_mm": [10.0, 5.0], "Mr_A_per_m": MAG_MR,
                "angle_deg": side * 90.0}]
        for chi0 in (3.27, 0.0):
            case = solved_case(cfg(**dict(SOFT, chi0=chi0), magnet=mag))
            inside = case.mesh.region == meshmod.MAGNET
            assert np.count_nonzero(inside) > 20
            # the magnet is the 10 x 5 mm rectangle about its centre
            area = case.mesh.cell_measures()[inside]
            centroid = (case.mesh.points[case.mesh.cells[inside]].mean(axis=1) * area[:, None]).sum(0) / area.sum()
            assert area.sum() == pytest.approx(50e-6, rel=1e-9)
            assert centroid == pytest.approx(np.array(mag[0]["center_mm"]) * 1e-3, abs=1e-9)
            tips[side, chi0] = quantities.state_summary(case, case.X).tip_uz_mm
            case.destroy()
    half = [{"center_mm": [55.0, -(2.5 + GAP + 2.5)], "size_mm": [10.0, 5.0], "Mr_A_per_m": MAG_MR / 2,
             "angle_deg": -90.0}]
    case = solved_case(cfg(**SOFT, magnet=half))
    tip_half = quantities.state_summary(case, case.X).tip_uz_mm
    case.destroy()
    assert tips[-1, 3.27] < -0.1 and tips[1, 3.27] > 0.1, tips
    assert abs(tips[-1, 3.27] + tips[1, 3.27]) < 2e-4 * abs(tips[1, 3.27]), tips
    assert abs(tips[-1, 0.0]) < 2e-4 * abs(tips[-1, 3.27]) and abs(tips[1, 0.0]) < 2e-4 * abs(tips[1, 3.27]), tips
    assert 4.1 < tips[-1, 3.27] / tip_half < 4.8, (tips, tip_half)


# ---------------------------------------------------------------- force on a soft disc

RB, D, MRF = 0.005, 0.015, 300e3       # soft disc radius, distance to the magnet's centre (m), its Mr


def disc_pair(h, tmp_path):
    """The soft disc (chi0 3.27) at the origin and a magnet disc (radius RB, Mr along +x) at (D, 0):
    (force by virtual work, forces by the Maxwell stress on circles of radius 6.5 and 7.5 mm around
    the disc, and on a circle of 7.5 mm around the magnet), N/m."""
    m = two_discs((0.0, 0.0), RB, (D, 0.0), RB, 0.04, h, 0.008, dist_min=0.004)
    kw = dict(chi0=3.27, Mr=0.0, magnet=[{"group": "magnet", "Mr_A_per_m": MRF, "angle_deg": 0.0}])
    case, raw = user_mesh_case(m, tmp_path / "pair.msh", **kw)
    Fm = [maxwell.force_on_circle(case, raw, (0.0, 0.0), r) for r in (0.0065, 0.0075)]
    Fmag = maxwell.force_on_circle(case, raw, (D, 0.0), 0.0075)
    case.destroy()
    # virtual displacement: the disc and the air within 6 mm moved rigidly by +-d, the air out to
    # 9 mm stretched; the magnet does not move. F = -dU/dd (U the total energy of the rigid solve)
    r = np.hypot(*m.points.T)
    phi = np.clip((0.009 - r) / 0.003, 0.0, 1.0)
    d = 1e-3 * RB
    Fv = np.zeros(2)
    for k in (0, 1):
        U = []
        for s in (1.0, -1.0):
            p = m.points.copy()
            p[:, k] += s * d * phi
            c, _ = user_mesh_case(dataclasses.replace(m, points=p), tmp_path / "moved.msh", **kw)
            U.append(c.asm.energy(c.X) * c.scales.energy_J_per_m)
            c.destroy()
        Fv[k] = -(U[0] - U[1]) / (2 * d)
    return Fv, Fm, Fmag


def test_force_on_a_soft_disc_virtual_work_and_maxwell_stress(tmp_path):
    """Measured, h = RB/8 in the gap: virtual work 6.406 N/m towards the magnet; the Maxwell stress
    on the two circles 5.9e-4 and 8.2e-4 from it (h = RB/16: 2.6e-4, 3.8e-4); the transverse
    components 1e-4 of it or less. On a circle around the magnet the reaction, -F to 1.0e-2
    (2.5e-4 at RB/16: there the magnet's own, much larger field has to cancel in the integral)."""
    Fv, Fm, Fmag = disc_pair(RB / 8, tmp_path)
    assert Fv[0] > 1.0, Fv                           # attracted
    for F in Fm:
        assert np.abs(F - Fv).max() < 2.5e-3 * Fv[0], (F, Fv)
    assert abs(Fv[1]) < 1e-4 * Fv[0]
    assert np.abs(Fmag + Fv).max() < 2.5e-2 * Fv[0], (Fmag, Fv)


def test_maxwell_stress_on_an_empty_circle_is_zero(tmp_path):
    """No body inside (a circle of 1.5 mm in the gap, off the axis): measured 7e-5 of the force on
    the disc, the discretisation error (negative control); a circle through the disc is refused."""
    m = two_discs((0.0, 0.0), RB, (D, 0.0), RB, 0.04, RB / 8, 0.008, dist_min=0.004)
    case, raw = user_mesh_case(m, tmp_path / "pair.msh", chi0=3.27, Mr=0.0,
                               magnet=[{"group": "magnet", "Mr_A_per_m": MRF, "angle_deg": 0.0}])
    F0 = maxwell.force_on_circle(case, raw, (0.0, 0.0), 0.0075)
    Fe = maxwell.force_on_circle(case, raw, (0.0075, 0.009), 0.0015)
    with pytest.raises(ValueError, match="crosses a body"):
        maxwell.force_on_circle(case, raw, (0.0, 0.0), 0.9 * RB)
    case.destroy()
    assert np.abs(Fe).max() < 2.5e-4 * F0[0], (Fe, F0)


# ---------------------------------------------------------------- ranks, bad input

@pytest.mark.mpi
def test_magnet_one_and_two_ranks_agree(comm):
    """Sample 4 (remanent and soft) in H0 = 10 kA/m with a magnet 5 mm below its tip (no gravity: the
    sag alone, 5.4 mm, would reach the magnet)."""
    mag = [{"center_mm": [55.0, -10.0], "size_mm": [10.0, 5.0], "Mr_A_per_m": 30e3, "angle_deg": 90.0}]
    c = cfg(sample=4, H0=10e3, gravity=False, magnet=mag)
    world = solved_case(c)
    assert_partitioned(world.asm.cell_part, comm, beam=world.mesh.region == 0)
    self_ = solved_case(c, comm=PETSc.COMM_SELF, mesh=world.mesh)
    a = quantities.state_summary(world, world.X).as_dict()
    b = quantities.state_summary(self_, self_.X).as_dict()
    for k in ("tip_ux_mm", "tip_uz_mm", "energy_J_per_m"):
        assert abs(a[k] / b[k] - 1) < 1e-8, (k, a[k], b[k], comm.size)
    world.destroy()
    self_.destroy()


GOOD = {"center_mm": [55.0, -8.0], "size_mm": [10.0, 5.0], "Mr_A_per_m": 100e3}


@pytest.mark.parametrize("extra, magnets, message", [
    ({}, [GOOD, dict(GOOD, center_mm=[58.0, -9.0])], "magnet[1] ([53, 63] x [-11.5, -6.5] mm) touches or overlaps "
                                                     "magnet[0]"),
    ({}, [GOOD, dict(GOOD, center_mm=[45.0, -8.0])], "touches or overlaps magnet[0]"),     # sharing a side
    ({}, [dict(GOOD, center_mm=[55.0, -4.0])], "touches or overlaps the beam"),
    ({}, [dict(GOOD, center_mm=[55.0, -5.0])], "touches or overlaps the beam"),            # touching it
    ({"far_field": "box", "box": [60.0, 60.0, 40.0]}, [dict(GOOD, center_mm=[55.0, -44.0])], "not inside the air box"),
    ({"far_field": "box"}, [dict(GOOD, center_mm=[55.0, -364.0])], "not inside the air box"),
    ({"far_field": "kelvin", "radius": 40.0}, [dict(GOOD, center_mm=[55.0, -30.0])], "not inside the Kelvin disc"),
    ({"far_field": "kelvin", "radius": 120.0}, [dict(GOOD, center_mm=[55.0, -130.0])], "radius 120 mm"),
    ({}, [dict(GOOD, size_mm=[0.0, 5.0])], "must be > 0"),
    ({}, [dict(GOOD, size_mm=[10.0, -1.0])], "must be > 0"),
    ({}, [dict(GOOD, Mr=1e5)], "unknown key magnet[0].Mr"),
    ({}, [dict(GOOD, Mr_A_per_m=-5e3)], "must be >= 0"),
    ({}, [dict(GOOD, Mr_A_per_m=40.0)], "kA/m"),
    ({}, [dict(GOOD, chi0=-1.0)], "must be >= 0"),
    ({}, [{"size_mm": [1.0, 1.0]}], "center_mm is missing"),
    # the Kelvin disc's default radius comes from the magnets: malformed ones refused first
    ({"far_field": "kelvin"}, [{"center_mm": [55.0, -8.0]}], "size_mm is missing"),
    ({"far_field": "kelvin"}, [dict(GOOD, center_mm="a")], "expected [x, z] in mm"),
    ({}, [dict(GOOD, group="m")], "groups name parts of a user mesh"),
    ({"ms_law": "froehlich"}, [GOOD], "ms_law = 'froehlich' with [[magnet]]"),
])
def test_bad_magnets(extra, magnets, message):
    with pytest.raises(config.ConfigError) as e:
        cfg(sample=4, magnet=magnets, **extra)
    assert message in str(e.value) and "\n" not in str(e.value), str(e.value)


def test_bad_magnet_in_a_user_mesh(tmp_path):
    f = tmp_path / "m.msh"
    meshio_io.write_mesh(two_discs((0.0, 0.0), RB, (D, 0.0), RB, 0.04, RB / 2, 0.01), f)
    for mags, message in (([{"group": "magnet", "center_mm": [0, 0]}], "center_mm/size_mm are not used"),
                          ([{"group": "beam"}], "is the beam, the air"),
                          ([{"group": "magnet"}, {"group": "magnet"}], "named by two magnets")):
        with pytest.raises(config.ConfigError, match=message.replace("/", ".")):
            config.validate({"rigid": True, "mesh": str(f), "magnet": mags})


@serial_only
@pytest.mark.parametrize("n", [1, 2])
def test_bad_magnet_on_the_command_line(tmp_path, n):
    """One line, exit 2, on every rank (a file's missing group is found when the mesh is read)."""
    bad = tmp_path / "overlap.toml"
    bad.write_text("[[magnet]]\ncenter_mm = [55.0, -4.0]\nsize_mm = [10.0, 5.0]\n")
    p, _ = run_cli(["solve", str(bad)], n=n)
    assert p.returncode == 2 and "touches or overlaps the beam" in one_line(p.stderr), p.stderr
    f = tmp_path / "m.msh"
    meshio_io.write_mesh(two_discs((0.0, 0.0), RB, (D, 0.0), RB, 0.04, RB / 2, 0.01), f)
    missing = tmp_path / "missing.toml"
    missing.write_text(f'rigid = true\nmesh = "{f}"\n[[magnet]]\ngroup = "N52"\n')
    p, _ = run_cli(["solve", str(missing)], n=n)
    assert p.returncode == 2 and "no physical group 'N52'" in one_line(p.stderr), p.stderr
    unknown = tmp_path / "unknown.toml"
    unknown.write_text('[[magnet]]\ncentre_mm = [55.0, -8.0]\n')
    p, _ = run_cli(["solve", str(unknown)], n=n)
    assert p.returncode == 2 and "unknown key magnet[0].centre_mm" in one_line(p.stderr), p.stderr


@serial_only
def test_write_mesh_keeps_the_magnets(tmp_path):
    """--write-mesh writes the magnets' groups; read back with [[magnet]] group = 'magnet_0' the same
    rigid field results."""
    f = tmp_path / "c.toml"
    f.write_text('rigid = true\nH0 = 0.0\nMr = 0.0\nchi0 = 0.0\nh_beam = 1.0\nbox = [30.0, 30.0, 45.0]\n'
                 '[[magnet]]\ncenter_mm = [55.0, -8.0]\nsize_mm = [10.0, 5.0]\nMr_A_per_m = 1e5\nangle_deg = 90\n')
    p, _ = run_cli(["solve", str(f), "--write-mesh", str(tmp_path / "w.msh"), "--json", str(tmp_path / "a.json")])
    assert p.returncode == 0, p.stderr
    g = tmp_path / "g.toml"
    g.write_text(f'rigid = true\nH0 = 0.0\nMr = 0.0\nchi0 = 0.0\nmesh = "{tmp_path / "w.msh"}"\n'
                 '[[magnet]]\ngroup = "magnet_0"\nMr_A_per_m = 1e5\nangle_deg = 90\n')
    p, _ = run_cli(["solve", str(g), "--json", str(tmp_path / "b.json")])
    assert p.returncode == 0, p.stderr
    a, b = (json.load(open(tmp_path / n)) for n in ("a.json", "b.json"))
    assert a["B_mean_body_T"][1] > 1e-3                        # the magnet's field in the beam, upwards
    assert b["B_mean_body_T"] == pytest.approx(a["B_mean_body_T"], rel=1e-12)
