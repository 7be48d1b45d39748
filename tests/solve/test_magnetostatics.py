"""--rigid: 2D magnetostatics of a disc in a uniform field (analytic interior fields)."""
import json

import numpy as np
import pytest

from maepetsc.fem import generate2d, meshio_io, mesh as meshmod
from maepetsc.solve import quantities
from tests.helpers import assert_partitioned, one_line, run_cli, serial_only
from tests.solve.helpers import cfg, solved_case

R = 0.01        # disc radius, m
B_HALF = 0.1    # half width of the square box, m
MU0 = 4e-7 * np.pi


@pytest.fixture(scope="module")
def disc():
    return generate2d.disc_mesh(R=R, half_box=B_HALF, h_disc=R / 10, h_far=B_HALF / 5)


def interior_H(case):
    from maepetsc.solve.quantities import gather_raw

    raw = gather_raw(case, case.X)
    _, cell = quantities.fields(case, raw)
    inside = case.mesh.region == 0
    area = case.mesh.cell_measures()[inside]
    H = cell["H_A_per_m"][inside]
    return (H * area[:, None]).sum(0) / area.sum(), H


# The box truncation: psi = 0 on the square instead of at infinity. For a circular box of
# radius b the exact interior field of a disc with a perturbation field ~ (R/r)^2 changes by
# the relative amount (R/b)^2 ~ 1e-2 of the perturbation; the square box lies between
# b = 0.1 and 0.14 m, so the perturbation is allowed 2 (R/B_HALF)^2 = 2% plus discretisation.
TRUNC = 2 * (R / B_HALF) ** 2


@pytest.mark.mpi
@pytest.mark.parametrize("chi0", [1.0, 3.27])
def test_linear_disc_in_uniform_field(disc, chi0, comm):
    H0 = 20e3
    c = cfg(rigid=True, Mr=0.0, chi0=chi0, H0=H0, gravity=False)
    case = solved_case(c, mesh=disc)
    assert_partitioned(case.asm.cell_part, comm, beam=disc.region == 0)
    Hm, H = interior_H(case)
    exact = 2 * H0 / (2 + chi0)
    pert = abs(H0 - exact)
    assert abs(Hm[0]) < 0.005 * H0
    assert abs(Hm[1] - exact) < TRUNC * pert + 0.002 * H0, (Hm, exact)
    # uniform inside: cell values scatter little around the mean
    assert np.std(H[:, 1]) < 0.01 * H0


@pytest.mark.mpi
def test_remanent_disc_demagnetising_field(disc, comm):
    Mr = 30e3
    c = cfg(rigid=True, Mr=Mr, chi0=0.0, H0=0.0, gravity=False)
    case = solved_case(c, mesh=disc)
    assert_partitioned(case.asm.cell_part, comm, beam=disc.region == 0)
    Hm, _ = interior_H(case)
    exact = -Mr / 2
    assert abs(Hm[1]) < 0.005 * Mr
    assert abs(Hm[0] - exact) < TRUNC * abs(exact) + 0.002 * Mr, (Hm, exact)



@pytest.fixture(scope="module")
def disc_file(disc, tmp_path_factory):
    """The disc moved to x > 0: no body vertex at x <= 0, i.e. nothing a clamp could hold."""
    f = tmp_path_factory.mktemp("disc") / "disc.msh"
    meshio_io.write_mesh(meshmod.Mesh(disc.points + [1.5 * R, 0.0], disc.cells, disc.region, disc.facets), f)
    return f


def cli_rigid(mesh_file, tmp_path, *args):
    """``solve --rigid --mesh FILE`` on 2 ranks through the CLI: the JSON result."""
    out = tmp_path / "r.json"
    p, _ = run_cli(["solve", "--rigid", "--mesh", str(mesh_file), "--gravity", "false", *args,
                    "--json", str(out)], n=2)
    assert p.returncode == 0, p.stderr
    return json.load(open(out))


@serial_only
def test_cli_rigid_disc_body_means(disc, disc_file, tmp_path):
    """No clamp in a disc mesh: --rigid accepts it, the JSON's body means give the analytic fields
    (interior H = 2 H0 / (2 + chi0), B = mu0 (1 + chi0) H; remanent disc H = -Mr/2, B = mu0 Mr/2)."""
    H0, chi0 = 20e3, 3.27
    res = cli_rigid(disc_file, tmp_path, "--Mr", "0", "--chi0", str(chi0), "--H0", str(H0))
    assert res["tip_uz_mm"] is None
    Hx, Hz = res["H_mean_body_A_per_m"]
    exact = 2 * H0 / (2 + chi0)
    assert abs(Hx) < 0.005 * H0 and abs(Hz - exact) < TRUNC * abs(H0 - exact) + 0.002 * H0, (Hx, Hz, exact)
    Bx, Bz = res["B_mean_body_T"]
    assert Bz == pytest.approx(MU0 * (1 + chi0) * Hz, rel=1e-9) and abs(Bx) < 0.005 * MU0 * (1 + chi0) * H0
    # the same numbers as the library on the unshifted mesh (1 rank; the field is translation invariant)
    case = solved_case(cfg(rigid=True, Mr=0.0, chi0=chi0, H0=H0, gravity=False), mesh=disc)
    assert interior_H(case)[0] == pytest.approx(np.array(res["H_mean_body_A_per_m"]), rel=1e-7, abs=1e-3)

    Mr = 30e3
    res = cli_rigid(disc_file, tmp_path, "--Mr", str(Mr), "--chi0", "0", "--H0", "0")
    Hx, Hz = res["H_mean_body_A_per_m"]
    assert abs(Hz) < 0.005 * Mr and abs(Hx + Mr / 2) < TRUNC * Mr / 2 + 0.002 * Mr, (Hx, Hz)
    Bx, Bz = res["B_mean_body_T"]
    assert Bx == pytest.approx(MU0 * (Hx + Mr), rel=1e-9) and abs(Bx - MU0 * Mr / 2) < (TRUNC + 0.01) * MU0 * Mr / 2


def test_clamp_still_required_without_rigid(disc_file):
    p, _ = run_cli(["solve", "--mesh", str(disc_file), "--H0", "1000"])
    assert p.returncode == 2 and "clamp" in one_line(p.stderr), p.stderr
