"""--far-field kelvin: rigid discs in the exact far field (analytic interior and dipole exterior),
against a box of the same size; the cantilever on 1 and 2 ranks; bad input."""
import json

import numpy as np
import pytest

from maepetsc.fem import kelvin
from maepetsc.fem import generate2d, meshio_io, mesh as meshmod
from maepetsc.post.exact import rectangle_mean_Hx
from maepetsc.solve import quantities
from tests.helpers import one_line, run_cli, serial_only
from tests.solve.helpers import cfg, solved_case

R0 = 0.01        # disc radius, m
R_OUT = 2 * R0   # Kelvin circle / half width of the comparison box, m
H0 = 20e3
MR = 30e3


@pytest.fixture(scope="module")
def meshes():
    kw = dict(R=R0, h_disc=R0 / 8, h_far=R0 / 5)
    return {"kelvin": kelvin.kelvin_mesh(generate2d.disc_mesh(outer_radius=R_OUT, **kw)),
            "box": generate2d.disc_mesh(half_box=R_OUT, **kw)}


def solve_disc(m, far_field, chi0, Mr, H0_A_per_m):
    c = cfg(rigid=True, Mr=Mr, chi0=chi0, H0=H0_A_per_m, gravity=False, far_field=far_field)
    case = solved_case(c, mesh=m)
    raw = quantities.gather_raw(case, case.X)
    return case, raw, np.array(quantities.body_means(case, raw)["H_mean_body_A_per_m"])


# (chi0, Mr, H0) -> exact interior H [x, z] (circular cylinder, demagnetising factor 1/2) and the
# factor K of the exterior reduced potential psi = K R0^2 (d . x) / r^2 with d the direction
CASES = {"permeable": (3.27, 0.0, H0), "remanent": (0.0, MR, 0.0)}


def exact(name):
    chi0, Mr, h0 = CASES[name]
    if name == "permeable":
        return np.array([0.0, 2 * h0 / (2 + chi0)]), h0 * chi0 / (2 + chi0), np.array([0.0, 1.0])
    return np.array([-Mr / 2, 0.0]), Mr / 2, np.array([1.0, 0.0])


@pytest.mark.mpi
@pytest.mark.parametrize("name", list(CASES))
def test_disc_interior_field_kelvin_vs_box(meshes, name, comm):
    """Measured (h_disc = R0/8): kelvin 1.8e-5 / 2.6e-5 of the scale (H0, Mr), the box of the same
    size 15 % / 21 %: the Kelvin error is the discretisation's, no truncation left."""
    H_ex, _, _ = exact(name)
    scale = max(CASES[name][1], CASES[name][2])
    _, _, Hk = solve_disc(meshes["kelvin"], "kelvin", *CASES[name])
    _, _, Hb = solve_disc(meshes["box"], "box", *CASES[name])
    ek, eb = np.abs(Hk - H_ex).max() / scale, np.abs(Hb - H_ex).max() / scale
    assert ek < 1e-4, (Hk, H_ex)
    assert eb > 0.05 and eb > 100 * ek, (ek, eb)


def exterior_errors(m, name):
    """Max |psi - dipole| / (K R0) on the physical air (r > R0) and on the image disc's vertices,
    and the interior field's error / scale."""
    case, raw, Hm = solve_disc(m, "kelvin", *CASES[name])
    H_ex, K, d = exact(name)
    sc = case.scales
    to_A = sc.ell_m * sc.H_A_per_m
    po, nv = case.spaces.psi_offset, case.spaces.n_vertices
    x = m.points
    air = np.setdiff1d(np.unique(m.cells[m.region == 1]), np.unique(m.cells[m.region == 0]))
    psi = raw[po:po + nv] * to_A
    # the dipole moment is M times the area: the polygon's (pi R0^2 (1 - 2.4e-3) at h_disc = R0/8)
    area = meshmod.signed_areas(m.points, m.cells[m.region == 0]).sum()
    ref = K * area / np.pi * (x @ d) / (x ** 2).sum(1)
    # image vertices: their raw dofs follow the physical ones; psi there is linear, x -> xi = R^2 x/|x|^2
    ci = case.spaces.image.cell_dofs[:, :3].ravel()
    vi = m.image_cells.ravel()
    sel = vi >= nv
    psi_i = np.zeros(len(m.image_points))
    psi_i[vi[sel] - nv] = raw[ci[sel]] * to_A
    ref_i = K * area / np.pi / R_OUT ** 2 * (m.image_points @ d)
    assert psi_i[m.image_centre - nv] == 0.0          # the point at infinity
    # negative control: the same dipole with the decay of a 3D one (1/r^2 for psi) is far off
    wrong = K * area / np.pi * R0 * (x @ d) / (x ** 2).sum(1) ** 1.5
    assert np.abs(psi[air] - wrong[air]).max() > 0.05 * K * R0
    scale = max(CASES[name][1], CASES[name][2])
    return (np.abs(psi[air] - ref[air]).max() / (K * R0), np.abs(psi_i - ref_i).max() / (K * R0),
            np.abs(Hm - H_ex).max() / scale)


@pytest.mark.smoke
@pytest.mark.mpi
@pytest.mark.parametrize("name", list(CASES))
def test_exterior_potential_is_the_2d_dipole(meshes, name, comm):
    """psi outside the disc = K A/pi (d.x)/r^2 (A the disc's area), on the image disc the linear
    K A/(pi R^2) (d.xi). Measured (h_disc = R0/8, h = R0/5 on the circle): 4.4e-4 of K R0 in the
    physical air, 8e-4 on the image disc; halving h: 1.1e-4 and 2.0e-4 (order 2), the interior
    field 2.6e-5 -> 3.2e-6 of the scale (order 3): discretisation error, nothing else."""
    e1 = exterior_errors(meshes["kelvin"], name)
    assert e1[0] < 1.2e-3 and e1[1] < 2e-3, e1
    fine = kelvin.kelvin_mesh(generate2d.disc_mesh(R=R0, outer_radius=R_OUT, h_disc=R0 / 16, h_far=R0 / 10))
    e2 = exterior_errors(fine, name)
    assert all(a / b > 3.0 for a, b in zip(e1, e2)), (e1, e2)


def test_image_disc_shares_the_circle(meshes):
    m = meshes["kelvin"]
    loop = kelvin.circle_loop(m)
    assert np.allclose(np.hypot(*m.points[loop].T), R_OUT, rtol=1e-12)
    on = np.unique(m.image_cells[m.image_cells < m.n_vertices])
    np.testing.assert_array_equal(np.sort(on), np.sort(loop))          # only circle vertices are shared
    assert np.all(meshmod.signed_areas(m.all_points, m.image_cells) > 0)
    assert meshmod.signed_areas(m.all_points, m.image_cells).sum() == pytest.approx(
        meshmod.signed_areas(m.points, m.cells).sum(), rel=1e-12)      # both fill the polygon
    assert np.hypot(*m.all_points[m.image_centre]) < 1e-12


@serial_only
def test_cantilever_kelvin_one_and_two_ranks(tmp_path):
    """Sample 4 at +40 kA/m in a Kelvin disc of radius 40 mm, coarse beam: 1 and 2 ranks agree."""
    res = []
    for n in (1, 2):
        out = tmp_path / f"r{n}.json"
        p, _ = run_cli(["solve", "--far-field", "kelvin", "--radius", "40", "--h-beam", "1.25", "--H0", "40000",
                        "--json", str(out)], n=n, timeout=600)
        assert p.returncode == 0, p.stderr
        res.append(json.load(open(out)))
    assert res[0]["tip_uz_mm"] > 0
    assert res[1]["tip_uz_mm"] == pytest.approx(res[0]["tip_uz_mm"], rel=1e-8)
    assert res[1]["energy_J_per_m"] == pytest.approx(res[0]["energy_J_per_m"], rel=1e-8)


@pytest.mark.parametrize("args, message", [
    (["--far-field", "kelvin", "--radius", "25"], "contain the beam"),
    (["--far-field", "box", "--radius", "100"], "kelvin"),
    (["--air", "paper", "--radius", "100"], "for far_field = 'kelvin' only"),   # the paper air's default: box
])
def test_bad_far_field_input(args, message):
    p, _ = run_cli(["solve", *args])
    assert p.returncode == 2 and message in one_line(p.stderr), p.stderr


def test_unknown_far_field_in_a_file(tmp_path):
    f = tmp_path / "c.toml"
    f.write_text('far_field = "sphere"\n')
    p, _ = run_cli(["solve", str(f)])
    assert p.returncode == 2 and "far_field = 'sphere'" in one_line(p.stderr), p.stderr


def test_kelvin_on_a_mesh_without_a_circle(tmp_path):
    f = tmp_path / "box.msh"
    meshio_io.write_mesh(generate2d.disc_mesh(R=R0, half_box=R_OUT), f)
    p, _ = run_cli(["solve", "--rigid", "--far-field", "kelvin", "--mesh", str(f)])
    assert p.returncode == 2 and "circle" in one_line(p.stderr), p.stderr


@pytest.mark.mpi
def test_rigid_remanent_beam_against_the_charged_faces(comm):
    """The beam itself (rigid, Mr = 35 kA/m, chi0 = 0): mean H_x = -3700.1 A/m (N_x = 0.1057).
    Measured at h_beam = 1 mm: kelvin R = 60 mm 7.9e-4 (2.2e-5 at 0.25 mm: discretisation), the box
    of model.md (60 60 90 mm, about the same dofs) 5.0 %."""
    ex = rectangle_mean_Hx(35e3)
    assert ex == pytest.approx(-3700.14, abs=0.01)
    errs = {}
    for ff, kw in (("kelvin", {"radius": 60.0}), ("box", {"box": [60.0, 60.0, 90.0]})):
        c = cfg(rigid=True, Mr=35e3, chi0=0.0, H0=0.0, gravity=False, h_beam=1.0, far_field=ff, **kw)
        case = solved_case(c)
        H = quantities.body_means(case, quantities.gather_raw(case, case.X))["H_mean_body_A_per_m"]
        errs[ff] = abs(H[0] - ex) / abs(ex)
        assert abs(H[1]) < 1e-4 * abs(ex)          # mesh asymmetry: 2e-5 measured
    assert errs["kelvin"] < 2e-3 and errs["box"] > 0.03, errs
