"""Bad input and faults: a one-line error, the documented exit code, no partial output, no hang.

Configuration errors run in-process through ``maepetsc.cli.parser.main`` (fast); mesh files,
solver faults and MPI faults run as subprocesses, each with a timeout.
"""
import json
import os
import signal
import subprocess
import sys
import time
import warnings

import pytest
from mpi4py import MPI

from maepetsc.cli import parser
from maepetsc.model import config as cfgmod
from maepetsc.fem import generate2d, meshio_io, mesh as meshmod
from tests.helpers import ENV, ROOT, one_line as _one_line, run_cli as _run, serial_only

SMALL = ["--h-beam", "1.25", "--box", "20", "20", "30"]



CONFIG_CASES = [
    (["--sample", "7"], "sample = 7"),
    (["--params", "fitted", "--sample", "2"], "fitted"),
    (["--G", "-1"], "G = -1.0"),
    (["--G", "0"], "G = 0.0"),
    (["--kappa", "0"], "kappa"),
    (["--chi0", "-0.5"], "chi0 = -0.5"),
    (["--rho", "0"], "rho"),
    (["--Mr", "-5"], "Mr = -5.0"),
    (["--h-beam", "0"], "h_beam"),
    (["--h-beam", "6"], "beam thickness"),
    (["--box", "10", "10", "2"], "contains the beam"),
    (["--box", "-1", "10", "10"], "box"),
    (["--air", "paper", "--A", "0"], "A = 0.0"),
    (["--G", "nan"], "finite"),
    (["--H0", "inf"], "finite"),
    (["--dH0-min", "-1"], "dH0_min"),
    (["--gravity-steps", "0"], "gravity_steps"),
    (["--path-h-beam", "-1"], "path_h_beam"),
    (["--length", "0"], "length = 0.0 mm: must be > 0"),
    (["--length", "-40"], "length = -40.0 mm: must be > 0"),
    (["--thickness", "-1"], "thickness = -1.0 mm: must be > 0"),
    (["--length", "4", "--thickness", "5", "--h-beam", "1"], "must be below the length"),
    (["--thickness", "2", "--h-beam", "3"], "beam thickness 2 mm"),
    (["--H0-angle", "nan"], "H0_angle = nan: must be finite"),
    # the 3D keys: bad values, 3D keys in a 2D run, 2D-only options in 3D
    (["--dim", "4"], "dim = 4: allowed are 2, 3"),
    (["--dim", "1"], "dim = 1: allowed are 2, 3"),
    (["--width", "10"], "width = 10.0 is for dim = 3 only"),
    (["--corner-radius", "1"], "corner_radius = 1.0 is for dim = 3 only"),
    (["--symmetry", "none"], "symmetry = 'none' is for dim = 3 only"),
    (["--dim", "3", "--corner-radius", "2.6"], "corner_radius = 2.6 mm: must not exceed half the thickness"),
    (["--dim", "3", "--width", "4", "--corner-radius", "2.1"], "nor half the width (2 mm)"),
    (["--dim", "3", "--corner-radius", "-1"], "corner_radius = -1.0 mm: must be >= 0"),
    (["--dim", "3", "--width", "0"], "width = 0.0 mm: must be > 0"),
    (["--dim", "3", "--width", "-5"], "width = -5.0 mm: must be > 0"),
    (["--dim", "3", "--symmetry", "half"], "symmetry = 'half': allowed are 'y0', 'none'"),
    (["--dim", "3", "--far-field", "kelvin"], "far_field = 'kelvin' is not available with dim = 3"),
    (["--dim", "3", "--box", "60", "60", "4"], "half width, must exceed b/2 = 5 mm"),
    (["--Mr-angle", "inf"], "Mr_angle = inf: must be finite"),
    # issue 43: values in another unit than the key's (angles in radians, moduli in MPa, ...)
    (["--H0-angle", "0.785"], "H0_angle = 0.785: 0.785 looks like radians (0.785 rad = 44.98 deg)"),
    (["--H0-angle", "-1.5708"], "looks like radians"),
    (["--H0-angle", "0.785kg"], "unknown unit 'kg' for an angle"),
    (["--Mr-angle", "400"], "Mr_angle = 400.0: 400 deg is outside [-360, 360] degrees"),
    (["--H0-angle", "-7rad"], "outside [-360, 360] degrees"),
    (["--Ms", "400"], "Ms = 400.0: 400 A/m is tiny for a saturation magnetisation"),
    (["--Ms", "-1"], "Ms = -1.0: must be > 0"),
    (["--rho", "1.6"], "rho = 1.6: 1.6 kg/m^3 is tiny for a density"),
    (["--rho", "-1000"], "rho = -1000.0: must be > 0"),
    (["--G", "1.7"], "G = 1.7: 1.7 Pa is tiny for a shear modulus"),
    (["--G", "1.7kg"], "unknown unit 'kg' for a stress"),
    (["--far-field", "kelvin", "--box", "60", "60", "90"], "box = [60.0, 60.0, 90.0] is for far_field = 'box' only"),
]


@serial_only
@pytest.mark.parametrize("args, message", CONFIG_CASES)
def test_config_errors(args, message, tmp_path, capsys):
    rc = parser.main(["solve", *args, "-o", str(tmp_path / "out"), "--json", str(tmp_path / "r.json")])
    assert rc == 2
    assert message in _one_line(capsys.readouterr().err)
    assert not os.listdir(tmp_path)          # nothing written


TOML_CASES = [
    ("sample = 4\nh_bem = 1.0\n", "unknown key 'h_bem'"),
    ('h_beam = "fine"\n', "h_beam = 'fine': expected a number"),
    ("sample = 4.5\n", "sample = 4.5: expected an integer"),
    ("box = [1, 2]\n", "expected 3 numbers"),
    ("h_beam = [1.0\n", "not valid TOML"),
    (None, "not found"),
    ("H0_angle = nan\n", "H0_angle = nan: must be finite"),
    ("[[remanence]]\nx_mm = [0, 30]\nangle_deg = 0\n[[remanence]]\nx_mm = [25, 60]\nangle_deg = 180\n",
     "overlap"),
    ("[[remanence]]\nx_mm = [0, 30]\n[[remanence]]\nx_mm = [31, 60]\n", "leave a gap (30, 31) mm"),
    ("[[remanence]]\nx_mm = [0, 50]\n", "leave [50, 60] mm uncovered"),
    ("[[remanence]]\nx_mm = [0, 70]\n", "outside the beam [0, 60] mm"),
    ("length = 40\n[[remanence]]\nx_mm = [0, 60]\n", "outside the beam [0, 40] mm"),
    ("[[remanence]]\nx_mm = [0, 60]\nangle_deg = inf\n", "remanence[0].angle_deg = inf: expected a finite"),
    ("[[remanence]]\nx_mm = [0, 60]\nangle = 90\n", "unknown key remanence[0].angle"),
    ("[[remanence]]\nx_mm = [0, 60]\nMr = -1\n", "remanence[0].Mr = -1: must be >= 0"),
    ("[[remanence]]\nangle_deg = 90\n", "remanence[0]: x_mm = [x0, x1] is missing"),
    ("[[region]]\nz_mm = [0, 2.5]\n", "region[0]: no material"),
    ("[[region]]\nz_mm = [0, 2.5]\nsample = 1\nthickness = 1\n", "unknown key region[0].thickness"),
    ("[[region]]\nz_mm = [0, 3.5]\nsample = 1\n", "outside the beam [-2.5, 2.5] mm"),
    ("[[region]]\nz_mm = [0, 2.5]\nsample = 1\n[[region]]\nz_mm = [-1, 1]\nG = 1e5\n", "overlaps region[0]"),
    ("[[region]]\nz_mm = [0, 2.5]\nsample = 9\n", "region[0].sample = 9"),
    ("[[region]]\ngroup = 'beam_2'\nsample = 1\n", "groups name parts of a user mesh"),
    ("remanence = 3\n", "expected [[remanence]] tables"),
    # issue 43: the tables' keys follow the top level's unit rules
    ("[[region]]\nz_mm = [0, 2.5]\nMr = 30\n", "region[0].Mr = 30: 30 A/m is tiny"),
    ("[[remanence]]\nx_mm = [0, 60]\nMr = 30\n", "remanence[0].Mr = 30: 30 A/m is tiny"),
    ("[[region]]\nz_mm = [0, 2.5]\nG = 1.7\n", "region[0].G = 1.7: 1.7 Pa is tiny for a shear modulus"),
    ("[[region]]\nz_mm = [0, 2.5]\nrho = 1.6\n", "region[0].rho = 1.6: 1.6 kg/m^3 is tiny for a density"),
    ("[[region]]\nz_mm = [0, 2.5]\nMr = \"30kA\"\n", "region[0].Mr = '30kA': unknown unit 'kA'"),
    ("[[remanence]]\nx_mm = [0, 60]\nangle_deg = 3.14159\n", "remanence[0].angle_deg = 3.14159: 3.14159 looks like "
     "radians (3.14159 rad = 180 deg)"),
    ("[[remanence]]\nx_mm = [0, 60]\nangle_deg = 400\n", "remanence[0].angle_deg = 400: 400 deg is outside"),
    ("[[magnet]]\ncenter_mm = [55, -8]\nsize_mm = [10, 5]\nMr_A_per_m = 40e3\nangle_deg = 1.5708\n",
     "magnet[0].angle_deg = 1.5708: 1.5708 looks like radians"),
    ("[[magnet]]\ncenter_mm = [55, \"-8in\"]\nsize_mm = [10, 5]\n", "magnet[0].center_mm = '-8in': unknown unit"),
    ("H0_angle = 0.785\n", "H0_angle = 0.785: 0.785 looks like radians"),
    ("Mr_angle = \"7rad\"\n", "outside [-360, 360] degrees"),
    ("Ms = 400\n", "Ms = 400: 400 A/m is tiny"),
    ("far_field = 'kelvin'\nbox = [60, 60, 90]\n", "is for far_field = 'box' only"),
    ("H0_angel = 30\n", "unknown key 'H0_angel' (did you mean 'H0_angle'?)"),
    ("n_modes = 3\n", "unknown key 'n_modes': it is a key of `modes`"),
    ("periods = 3\n", "unknown key 'periods': it is a key of `ringdown`"),
    ("[[region]]\nz_mm = [0, 2.5]\nsmple = 1\n", "unknown key region[0].smple (did you mean 'sample'?)"),
]


@serial_only
@pytest.mark.parametrize("text, message", TOML_CASES)
def test_toml_errors(text, message, tmp_path, capsys):
    f = tmp_path / "case.toml"
    if text is not None:
        f.write_text(text)
    rc = parser.main(["solve", str(f)])
    assert rc == 2 and message in _one_line(capsys.readouterr().err)


def test_suspicious_values_warn():
    with pytest.warns(UserWarning, match="beyond 200 kA/m"):
        cfgmod.validate({"H0": 3e5})
    with pytest.warns(UserWarning, match="outside"):
        cfgmod.validate({"air": "paper", "A": 1e-2})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cfgmod.validate({"H0": 4e4, "air": "paper", "A": 1e-5})



def _mesh_files(d):
    """Broken gmsh files: truncated, without 'outer', beam not at the clamp, degenerate cell."""
    good = generate2d.cantilever_mesh(h_beam=2.5e-3, d_left=0.02, d_right=0.02, d_z=0.03)
    meshio_io.write_mesh(good, d / "good.msh")
    text = (d / "good.msh").read_text()
    (d / "truncated.msh").write_text(text[: len(text) // 2])
    no_outer = meshmod.Mesh(good.points, good.cells, good.region, {"outer": good.facets["outer"][:0]})
    with open(d / "no_outer.msh", "w") as f:
        f.write(text.replace('"outer"', '"other"'))
    shifted = meshmod.Mesh(good.points + [[0.05, 0.0]], good.cells, good.region, good.facets)
    meshio_io.write_mesh(shifted, d / "unclamped.msh")
    pts = good.points.copy()
    c0 = good.cells[0]
    pts[c0[2]] = 0.5 * (pts[c0[0]] + pts[c0[1]])      # cell 0 collapses onto an edge
    with open(d / "degenerate.msh", "w") as f:
        meshio_io.write_mesh(meshmod.Mesh(pts, good.cells, good.region, good.facets), d / "degenerate.msh")
    del no_outer
    return {"missing": d / "nothere.msh", "truncated": d / "truncated.msh", "no_outer": d / "no_outer.msh",
            "unclamped": d / "unclamped.msh", "degenerate": d / "degenerate.msh"}


@serial_only
@pytest.mark.parametrize("which, message", [
    ("missing", "nothere.msh"), ("truncated", "truncated.msh"), ("no_outer", "outer"),
    ("unclamped", "clamp"), ("degenerate", "degenerate"),
])
def test_bad_mesh_files(which, message, tmp_path_factory):
    d = tmp_path_factory.mktemp("meshes")
    files = _mesh_files(d)
    out = d / "out"
    p, _ = _run(["solve", "--mesh", str(files[which]), "-o", str(out)], timeout=120)
    assert p.returncode == 2, p.stderr
    assert message in _one_line(p.stderr)
    assert not out.exists()


@serial_only
def test_forced_divergence_keeps_the_last_converged_state(tmp_path):
    out = tmp_path / "out"
    p, _ = _run(["solve", "--sample", "4", "--H0", "-40000", *SMALL, "--dH0-min", "4000", "--path-h-beam", "0",
                 "-o", str(out), "-snes_max_it", "3", "-continuation_predictor", "secant"])
    assert p.returncode == 3
    line = _one_line(p.stderr)
    assert "continuation failed" in line and "last converged" in line
    res = json.load(open(out / "last_converged" / "result.json"))
    assert res["load"] == "H0 (A/m)" and res["last_converged_load"] == 0.0 and res["tip_uz_mm"] < 0
    assert (out / "last_converged" / "fields.vtu").stat().st_size > 0
    assert not [f for f in os.listdir(out / "last_converged") if ".tmp" in f]


@serial_only
def test_error_on_rank_1_only_ends_both_ranks(tmp_path):
    env = dict(ENV, MAEPETSC_INJECT_FAULT="setup:1")
    p, wall = _run(["solve", *SMALL, "--json", str(tmp_path / "r.json")], env=env, n=2, timeout=120)
    assert p.returncode != 0
    assert "injected fault at setup on rank 1" in p.stderr and "(rank 1 of 2)" in p.stderr
    assert wall < 60
    assert not (tmp_path / "r.json").exists()


@serial_only
def test_killed_study_resumes(tmp_path):
    """SIGKILL once the first branch is stored (before the study ends), then the same command:
    it computes only the branches not stored, leaves no temporary file, and its results equal
    those of an uninterrupted run."""
    study = os.path.join(ROOT, "tests", "data", "study_small.toml")
    out = tmp_path / "study"
    cmd = [sys.executable, "-m", "maepetsc", "study", study, "-o", str(out)]
    proc = subprocess.Popen(cmd, cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    def stored():
        return sorted(out.glob("cases/*/branch_*.json"))
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < 120 and not stored() and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL            # killed, not finished
    done = stored()
    assert 1 <= len(done) < 6 and not (out / "results.csv").exists(), done
    p, _ = _run(["study", study, "-o", str(out)], timeout=300)
    assert p.returncode == 0, p.stdout + p.stderr
    assert f"{6 - len(done)} branch(es) to compute, {len(done)} up to date" in p.stdout, p.stdout
    leftovers = [os.path.join(r, f) for r, _, fs in os.walk(out) for f in fs if ".tmp" in f]
    assert not leftovers, leftovers
    ref = tmp_path / "ref"
    p2, _ = _run(["study", study, "-o", str(ref)], timeout=300)
    assert p2.returncode == 0
    assert (out / "results.csv").read_text() == (ref / "results.csv").read_text()


@serial_only
def test_output_of_other_settings_is_not_overwritten(tmp_path):
    out = tmp_path / "out"
    p, _ = _run(["solve", *SMALL, "--H0", "-10000", "-o", str(out)])
    assert p.returncode == 0, p.stderr
    before = (out / "result.json").read_bytes()
    p, _ = _run(["solve", *SMALL, "--H0", "-10000", "--sample", "1", "-o", str(out)])
    assert p.returncode == 2 and "other settings (params, sample differ)" in _one_line(p.stderr)
    assert (out / "result.json").read_bytes() == before
    p, _ = _run(["solve", *SMALL, "--H0", "-10000", "--sample", "1", "-o", str(out), "--force"])
    assert p.returncode == 0 and (out / "result.json").read_bytes() != before


@serial_only
def test_ctrl_c_ends_both_ranks(tmp_path):
    """SIGINT to mpirun during a 2-rank solve: every rank ends within seconds, exit non-zero,
    no output written (outputs are only written, atomically, at the end)."""
    out = tmp_path / "out"
    cmd = ["mpirun", "-n", "2", sys.executable, "-m", "maepetsc", "solve", "--h-beam", "0.2", "--box", "60", "60",
           "90", "--path-h-beam", "0", "-o", str(out)]
    proc = subprocess.Popen(cmd, cwd=ROOT, env=ENV, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    t0 = time.perf_counter()
    for line in proc.stdout:                 # wait until the continuation runs
        if "H0 (A/m)" in line or time.perf_counter() - t0 > 120:
            break
    proc.send_signal(signal.SIGINT)
    t1 = time.perf_counter()
    rest = proc.stdout.read()
    proc.wait(timeout=30)
    assert proc.returncode != 0, rest
    assert time.perf_counter() - t1 < 20
    assert "tip:" not in rest, rest            # stopped mid-path (mpirun may kill the ranks itself)
    assert not out.exists()
