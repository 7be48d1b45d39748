"""`python -m maepetsc solve`: JSON content, output files, mesh round trip (bad input: tests/cli/test_bad_input.py)."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from tests.helpers import ROOT, run_cli

SMALL = ["--h-beam", "1.25", "--box", "20", "20", "30"]


def run(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", "maepetsc", *args], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture(scope="module")
def solved(tmp_path_factory):
    d = tmp_path_factory.mktemp("solve")
    r = run("solve", "--sample", "4", "--H0", "40000", *SMALL, "--json", str(d / "r.json"), "-o", str(d / "out"),
            "--write-mesh", str(d / "m.msh"))
    assert r.returncode == 0, r.stderr
    return d, json.load(open(d / "r.json")), r


def test_json_has_the_documented_keys(solved):
    _, res, r = solved
    for k in ("tip_ux_mm", "tip_uz_mm", "top_surface_mm", "energy_J_per_m", "dofs", "ranks", "load_steps",
              "newton_iterations", "min_J2", "params", "timings_s"):
        assert k in res, k
    for k in ("mesh_s", "compile_s", "assembly_s", "linear_solve_s", "total_s"):
        assert res["timings_s"][k] >= 0
    p = res["params"]
    assert p["G"] == 1.7e6 and p["chi0"] == 3.27 and p["Mr"] == 35e3 and p["H0_A_per_m"] == 40000
    top = np.array(res["top_surface_mm"])
    assert top.shape[0] >= 61 and top.shape[1] == 2
    assert top[0, 0] == pytest.approx(0.0, abs=1e-9) and top[0, 1] == pytest.approx(2.5, abs=1e-9)  # clamped
    assert res["tip_uz_mm"] > 0          # remanence along +x, H0 up: bends up
    # the slope of the top face's last segment, degrees from +x towards +z: up with the tip
    dx, dz = top[-1] - top[-2]
    assert res["tip_angle_deg"] == pytest.approx(np.degrees(np.arctan2(dz, dx)), rel=1e-12)
    assert 0 < res["tip_angle_deg"] < 90
    assert 0 < res["min_J2"] <= 1.5
    assert "tip:" in r.stdout


def test_output_files(solved):
    import meshio

    d, res, _ = solved
    m = meshio.read(d / "out" / "fields.vtu")
    for k in ("u_mm", "psi_A"):
        assert k in m.point_data
    for k in ("B_T", "E_xx", "E_zz", "E_xz", "lambda", "J2"):
        assert k in m.cell_data
    top = np.loadtxt(d / "out" / "top_surface.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(top, res["top_surface_mm"], rtol=1e-8)
    assert not [f for f in os.listdir(d / "out") if ".tmp" in f]
    assert os.path.getsize(d / "out" / "shape.png") > 10_000 and os.path.isfile(d / "out" / "shape.pdf")
    assert "shape.png" in solved[2].stdout


def test_files_of_an_earlier_modes_run_are_removed(tmp_path):
    """``solve --force`` into a ``modes -o`` directory: the mode files and animations (not written by
    ``solve``) are gone, ``shape.png`` is the solve's."""
    out = tmp_path / "out"
    small = ["--sample", "4", "--h-beam", "2.5", "--box", "20", "20", "30"]
    p = run("modes", *small, "--n-modes", "2", "-o", str(out))
    assert p.returncode == 0, p.stderr
    assert (out / "modes" / "mode_2.pvd").is_file() and (out / "modes.png").is_file()
    p = run("solve", *small, "-o", str(out), "--force")
    assert p.returncode == 0, p.stderr
    assert sorted(os.listdir(out)) == ["fields.vtu", "result.json", "shape.pdf", "shape.png", "top_surface.csv"]


def test_mesh_round_trip_gives_the_same_answer(solved, tmp_path):
    d, res, _ = solved
    r = run("solve", "--sample", "4", "--H0", "40000", "--mesh", str(d / "m.msh"), "--json", str(tmp_path / "r.json"))
    assert r.returncode == 0, r.stderr
    assert json.load(open(tmp_path / "r.json"))["tip_uz_mm"] == pytest.approx(res["tip_uz_mm"], rel=1e-10)


def test_two_level_solve_gives_the_real_mesh_answer(tmp_path):
    """Load path on h_beam 1.25 mm, Newton on 0.625 mm: the same converged state as the path on 0.625.

    Both stop at ||F|| < 1e-10 (dimensionless); the tip compliance of the beam is ~2e3 in these
    units, so the two converged tips may differ by ~2e-7 mm/mm (measured 3.5e-7 relative); the
    coarse mesh's own answer differs by ~5e-2 relative, so 2e-6 still tells them apart."""
    small = ["--sample", "4", "--H0", "-30000", "--h-beam", "0.625", "--box", "20", "20", "30"]
    a = run("solve", *small, "--path-h-beam", "1.25", "--json", str(tmp_path / "a.json"))
    b = run("solve", *small, "--path-h-beam", "0", "--json", str(tmp_path / "b.json"))
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    assert "load path (P1) on h_beam = 1.25 mm" in a.stdout and "load path" not in b.stdout
    ta = json.load(open(tmp_path / "a.json"))["tip_uz_mm"]
    tb = json.load(open(tmp_path / "b.json"))["tip_uz_mm"]
    assert ta == pytest.approx(tb, rel=2e-6)


def test_mesh_file_of_the_generators_box_is_solved_two_level(tmp_path):
    """A --mesh file of a generated 0.625 mm mesh (box 20 20 30): the load path on a generated
    1.25 mm mesh of the same box, then Newton on the file's mesh, gives the path's answer on it
    (tolerance as in the test above), on 1 and 2 ranks; the JSON records the box and cell size found."""
    small = ["--sample", "4", "--H0", "-30000"]
    w = run("solve", *small, "--h-beam", "0.625", "--box", "20", "20", "30", "--path-h-beam", "0", "--H0", "0",
            "--write-mesh", str(tmp_path / "m.msh"))
    assert w.returncode == 0, w.stderr
    mesh = ["--mesh", str(tmp_path / "m.msh")]
    a = run("solve", *small, *mesh, "--path-h-beam", "1.25", "--json", str(tmp_path / "a.json"))
    b = run("solve", *small, *mesh, "--path-h-beam", "0", "--json", str(tmp_path / "b.json"))
    assert a.returncode == 0 and b.returncode == 0, a.stderr + b.stderr
    assert "load path (P1) on h_beam = 1.25 mm" in a.stdout and "load path" not in b.stdout
    ra, rb = json.load(open(tmp_path / "a.json")), json.load(open(tmp_path / "b.json"))
    assert ra["mesh"]["box_mm"] == pytest.approx([20, 20, 30]) and ra["mesh"]["h_beam_mm"] == pytest.approx(0.625)
    assert ra["newton_iterations"] < rb["newton_iterations"]
    assert ra["tip_uz_mm"] == pytest.approx(rb["tip_uz_mm"], rel=2e-6)
    c, _ = run_cli(["solve", *small, *mesh, "--path-h-beam", "1.25", "--json", str(tmp_path / "c.json")], n=2)
    assert c.returncode == 0, c.stderr
    rc = json.load(open(tmp_path / "c.json"))
    assert "load path (P1) on h_beam = 1.25 mm" in c.stdout and rc["ranks"] == 2
    assert rc["tip_uz_mm"] == pytest.approx(ra["tip_uz_mm"], rel=2e-6)


@pytest.mark.parametrize("argv, expected", [
    (["-o", "X", "--force"], ("X", True, False)),           # the default study's options at the top level
    (["study", "-o", "Y", "--verbose"], ("Y", False, True)),
    ([], (None, False, False)),
])
def test_default_study_takes_output_and_force(monkeypatch, argv, expected):
    from maepetsc.cli import parser
    from maepetsc.cli import commands
    from maepetsc.study import runner as studymod

    seen = {}
    monkeypatch.setattr(studymod, "run", lambda spec, PETSc, output, force, log, verbose, case_log:
                        seen.update(output=output, force=force, verbose=verbose, title=spec.title))
    args = parser.build_parser().parse_args(argv)
    assert commands.run(args) == 0
    assert (seen["output"], seen["force"], seen["verbose"]) == expected
    assert "paper" in seen["title"]
