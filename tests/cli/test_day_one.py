"""A new user's mistakes (issue 21), table-driven: units, output targets, user meshes, typos, MPI
noise, paper-ready figures. Each refusal: exit 2, one line with its key words, nothing written.

Refusals that happen before any solve run in-process through ``maepetsc.cli.parser.main``;
runs that solve, write special files or use mpirun run as subprocesses.
"""
import hashlib
import json
import math
import os
import re
import stat
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from mpi4py import MPI

import maepetsc
from maepetsc.cli import commands, parser
from maepetsc.fem import generate2d, meshio_io, mesh as meshmod
from maepetsc.model import config as cfgmod
from maepetsc.model import quantity
from maepetsc.model.materials import MU0
from maepetsc.post import output, plotting
from tests.helpers import DATA, ENV, ROOT, one_line, run_cli, serial_only

SMALL = ["--h-beam", "1.25", "--box", "20", "20", "30"]
RUNS = os.path.join(ROOT, "runs")


def _cfg(argv):
    """The validated solve config of ``solve ARGV`` (as the command builds it)."""
    ours, _ = parser.split_petsc_args(["solve", *argv])
    return commands.solve_config(parser.parse_args(ours))


def _listing(d):
    return sorted(os.path.relpath(os.path.join(r, f), d) for r, ds, fs in os.walk(d) for f in fs + ds)


# ------------------------------------------------------------------------------------------- units

@pytest.mark.parametrize("argv, key, expected", [
    (["--H0", "-40kA/m"], "H0", -40e3),
    (["--H0", "-40000A/m"], "H0", -40e3),
    (["--H0", "-40000"], "H0", -40e3),
    (["--H0=-40e3"], "H0", -40e3),
    (["--H0", "-50mT"], "H0", -50e-3 / MU0),        # a flux density means mu0 H0
    (["--H0", "0.02T"], "H0", 0.02 / MU0),
    (["--H0", "0"], "H0", 0.0),                       # gravity only
    (["--H0", "-100"], "H0", -100.0),                 # the smallest bare field accepted
    (["--H0", "-0.04kA/m"], "H0", -40.0),             # small, but with its unit
    (["--Mr", "35kA/m"], "Mr", 35e3),
    (["--dH0-min", "0.05kA/m"], "dH0_min", 50.0),
    (["--h-beam", "0.5mm"], "h_beam", 0.5),
    (["--h-beam", "5e-4m"], "h_beam", 0.5),
    (["--box", "60mm", "0.06m", "9cm"], "box", [60.0, 60.0, 90.0]),
    (["--path-h-beam", "500um"], "path_h_beam", 0.5),
    # issue 43: moduli, densities, magnetisations and angles with their units
    (["--G", "1.7MPa"], "G", 1.7e6),
    (["--G", "310kPa"], "G", 310e3),
    (["--G", "500Pa"], "G", 500.0),                   # a tiny modulus insisted on with its unit
    (["--rho", "1.6g/cm3"], "rho", 1600.0),
    (["--rho", "1kg/m^3"], "rho", 1.0),
    (["--Ms", "400kA/m"], "Ms", 400e3),
    (["--H0-angle", "0.785rad"], "H0_angle", math.degrees(0.785)),
    (["--H0-angle", "0.785deg"], "H0_angle", 0.785),  # a small angle insisted on with its unit
    (["--H0-angle", "5"], "H0_angle", 5.0),           # whole degrees are degrees
    (["--Mr-angle", "-90"], "Mr_angle", -90.0),
    (["--Mr-angle", "360"], "Mr_angle", 360.0),
])
def test_values_with_units_on_the_command_line(argv, key, expected):
    assert _cfg(argv)[key] == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("text, key, expected", [
    ('H0 = "-40kA/m"\n', "H0", -40e3),
    ("H0 = -40000\n", "H0", -40e3),
    ('H0 = "-50 mT"\n', "H0", -50e-3 / MU0),
    ('h_beam = "0.5mm"\n', "h_beam", 0.5),
    ('box = ["60mm", 60, "0.09m"]\n', "box", [60.0, 60.0, 90.0]),
])
def test_values_with_units_in_toml(text, key, expected, tmp_path):
    f = tmp_path / "case.toml"
    f.write_text(text)
    assert _cfg([str(f)])[key] == pytest.approx(expected, rel=1e-14)


UNIT_ERRORS = [
    (["--H0", "-40"], ["H0", "-40 A/m is tiny", "40 kA/m = 40000", "-40kA/m"]),
    (["--H0", "40"], ["H0", "40 A/m is tiny"]),
    (["--H0", "-0.5"], ["H0", "tiny"]),
    (["--Mr", "35"], ["Mr", "35 A/m is tiny"]),
    (["--H0", "-40kA"], ["H0", "unknown unit 'kA'", "kA/m"]),
    (["--h-beam", "0.5inch"], ["h_beam", "unknown unit 'inch'"]),
    (["--h-beam", "fine"], ["h_beam = 'fine'", "expected a number"]),
    (["--box", "60mm", "60", "2mm"], ["box", "contains the beam"]),
    (["--Ms", "400"], ["Ms", "400 A/m is tiny", "400 kA/m = 400000", "400kA/m", "400A/m to insist"]),
    (["--rho", "1.6"], ["rho", "1.6 kg/m^3 is tiny", "1.6 g/cm^3 = 1600", "1.6g/cm3", "1.6kg/m3 to insist"]),
    (["--G", "1.7"], ["G", "1.7 Pa is tiny", "1.7 MPa = 1.7e+06", "1.7MPa", "1.7Pa to insist"]),
    (["--G", "310"], ["G", "310 kPa = 310000", "310kPa"]),
    (["--H0-angle", "0.785"], ["H0_angle", "looks like radians", "44.98 deg", "0.785rad", "0.785deg to insist"]),
    (["--Mr-angle", "400"], ["Mr_angle", "outside [-360, 360] degrees", "400 deg is 40 deg"]),
]


@pytest.mark.parametrize("argv, words", UNIT_ERRORS)
def test_values_without_or_with_wrong_units_are_refused(argv, words, tmp_path, capsys):
    rc = parser.main(["solve", *argv, "-o", str(tmp_path / "out"), "--json", str(tmp_path / "r.json")])
    line = one_line(capsys.readouterr().err)
    assert rc == 2 and all(w in line for w in words), line
    assert not os.listdir(tmp_path)


def test_a_tiny_field_gets_the_hint_of_the_csv_reader(tmp_path, capsys):
    from maepetsc.fit import measurements

    f = tmp_path / "m.csv"
    f.write_text("sample,H0_A_per_m,x_mm,z_top_mm\n2,-40,1.0,2.4\n")
    with pytest.raises(cfgmod.ConfigError) as e:
        measurements.read_csv(str(f))
    assert parser.main(["solve", "--H0", "-40"]) == 2
    assert quantity.TINY_HINT in str(e.value) and quantity.TINY_HINT in capsys.readouterr().err


@pytest.mark.parametrize("where, load, words", [
    ("study", lambda: __import__("maepetsc.study.spec", fromlist=["parse"]).parse(
        {"H0": [-40, 0.0], "cases": [{"sample": 1}]}), ["H0", "-40 A/m is tiny"]),
    ("synthetic", lambda: __import__("maepetsc.fit.synthetic", fromlist=["parse"]).parse(
        {"H0": ["-20kA/m", 20]}, {}), ["synthetic.H0", "20 A/m is tiny"]),
    ("study solve table", lambda: __import__("maepetsc.study.spec", fromlist=["parse"]).parse(
        {"H0": [0.0], "cases": [{"sample": 1, "Mr": 30}]}), ["Mr", "tiny"]),
    ("study angles", lambda: __import__("maepetsc.study.spec", fromlist=["parse"]).parse(
        {"H0": [0.0], "H0_angle": [0.0, 0.785], "cases": [{"sample": 1}]}), ["H0_angle", "looks like radians"]),
    ("study region", lambda: __import__("maepetsc.study.spec", fromlist=["parse"]).parse(
        {"H0": [0.0], "cases": [{"sample": 1, "region": [{"z_mm": [0.0, 2.5], "G": 1.7}]}]}), ["G", "tiny"]),
])
def test_every_command_applies_the_field_rule(where, load, words):
    with pytest.raises(cfgmod.ConfigError) as e:
        load()
    assert all(w in str(e.value) for w in words), (where, str(e.value))


def test_field_lists_and_bench_sizes_accept_units(tmp_path):
    from maepetsc.bench import schema as bench_schema
    from maepetsc.fit import synthetic
    from maepetsc.study import convergence, spec as study_spec

    st = study_spec.parse({"H0": ["-20kA/m", 0.0, 20000], "cases": [{"sample": 1}], "solve": {"h_beam": "1.25mm"}})
    assert st.H0 == [-20e3, 0.0, 20e3] and st.cases[0].cfg["h_beam"] == 1.25
    st = study_spec.parse({"H0": [0.0], "H0_angle": ["0deg", "1.5708rad", 120], "cases": [{"sample": 1}]})
    assert [c.cfg["H0_angle"] for c in st.cases] == pytest.approx([0.0, math.degrees(1.5708), 120.0])
    assert synthetic.parse({"H0": ["-20kA/m", "0mT", 20e3]}, {})["H0"] == [-20e3, 0.0, 20e3]
    f = tmp_path / "conv.toml"
    f.write_text('[case]\nH0 = ["-20kA/m"]\n[mesh]\nh_beam = [2.5, 1.25]\n')
    assert convergence.load(str(f))["H0"] == [-20e3]
    f.write_text('[case]\nH0 = [-20]\n[mesh]\nh_beam = [2.5, 1.25]\n')
    with pytest.raises(cfgmod.ConfigError, match="tiny"):
        convergence.load(str(f))
    b = tmp_path / "bench.toml"
    b.write_text('h_beam = ["0.45mm", 0.25]\n[case]\nH0 = "-40kA/m"\n')
    assert bench_schema.load_scaling_config(str(b))["h_beam"] == [0.45, 0.25]
    b.write_text('[case]\nH0 = -40\n')
    with pytest.raises(cfgmod.ConfigError, match="tiny"):
        bench_schema.load_scaling_config(str(b))


# -------------------------------------------------------------------------------- output targets

def _unwritable_dir(tmp_path):
    """A directory in which no file can be created: read-only for a user; root writes anywhere
    on a normal file system, so for root a directory below /sys (where nothing can be created)."""
    if os.geteuid() == 0:
        return "/sys/maepetsc-test-out"
    d = tmp_path / "ro"
    d.mkdir()
    d.chmod(0o555)
    return str(d)


TARGET_CASES = [
    # (name, argv builder (tmp, file, dir), key words of the line)
    ("solve -o FILE", lambda t, f, d: ["solve", "-o", f], ["output directory", "exists and is not a directory"]),
    ("solve --json DIR", lambda t, f, d: ["solve", "--json", d], ["output file", "is a directory"]),
    ("solve --write-mesh DIR", lambda t, f, d: ["solve", "--write-mesh", d], ["is a directory"]),
    ("solve --json FILE/x", lambda t, f, d: ["solve", "--json", os.path.join(f, "r.json")], ["is not a directory"]),
    ("solve -o unwritable", lambda t, f, d: ["solve", "-o", os.path.join(_unwritable_dir(t), "out")],
     ["cannot create files in"]),
    ("study -o FILE", lambda t, f, d: ["study", os.path.join(DATA, "study_small.toml"), "-o", f],
     ["exists and is not a directory"]),
    ("fit -o FILE", lambda t, f, d: ["fit", "m.csv", "-o", f], ["exists and is not a directory"]),
    ("fit --json DIR", lambda t, f, d: ["fit", "m.csv", "-o", os.path.join(t, "fit"), "--json", d],
     ["is a directory"]),
    ("synthetic -o FILE", lambda t, f, d: ["synthetic", os.path.join(RUNS, "fit-synthetic.toml"), "-o", f],
     ["exists and is not a directory"]),
    ("convergence -o FILE", lambda t, f, d: ["convergence", os.path.join(RUNS, "convergence-quick.toml"), "-o", f],
     ["exists and is not a directory"]),
    ("bench scaling -o FILE", lambda t, f, d: ["bench", "scaling", os.path.join(RUNS, "bench-quick.toml"), "-o", f],
     ["exists and is not a directory"]),
]


@serial_only
@pytest.mark.parametrize("name, build, words", TARGET_CASES, ids=[c[0] for c in TARGET_CASES])
def test_output_targets_are_checked_before_any_work(name, build, words, tmp_path, capsys):
    f, d = tmp_path / "existing.txt", tmp_path / "adir"
    f.write_text("keep me\n")
    d.mkdir()
    argv = build(str(tmp_path), str(f), str(d))
    before = _listing(tmp_path)
    t0 = time.perf_counter()
    rc = parser.main(argv)
    wall = time.perf_counter() - t0
    line = one_line(capsys.readouterr().err)
    assert rc == 2 and "cannot write" in line and all(w in line for w in words), line
    assert _listing(tmp_path) == before and f.read_text() == "keep me\n"
    assert wall < 5.0          # refused before any mesh or solve (the check itself: below)


def test_the_checks_cost_well_under_a_second(tmp_path):
    os.mkfifo(tmp_path / "fifo")
    os.symlink(tmp_path / "real.json", tmp_path / "link.json")
    files = [str(tmp_path / n) for n in ("fifo", "link.json", "new.json", "a/b/c.json")] + ["-"]
    dirs = [str(tmp_path / "out"), str(tmp_path / "x" / "y")]
    t0 = time.perf_counter()
    for _ in range(10):
        assert output.check_targets(files=files, dirs=dirs) is None
    assert (time.perf_counter() - t0) / 10 < 0.1
    assert sorted(os.listdir(tmp_path)) == ["fifo", "link.json"]      # checks create nothing
    assert output.check_targets(files=[str(tmp_path)]).endswith("is a directory")   # negative control


@pytest.mark.smoke
@pytest.mark.mpi
def test_a_target_problem_found_on_rank_0_is_raised_on_every_rank(shared_tmp, comm):
    bad = os.path.join(shared_tmp, "f.txt")
    if comm.rank == 0:
        with open(bad, "w") as fh:
            fh.write("x")
    comm.Barrier()
    with pytest.raises(cfgmod.ConfigError, match="exists and is not a directory"):
        output.check_on_root(comm, lambda: output.check_targets(dirs=[bad]))
    output.check_on_root(comm, lambda: output.check_targets(dirs=[os.path.join(shared_tmp, "new")]))


@pytest.mark.mpi
def test_a_study_error_on_rank_0_is_a_collective_error(comm):
    """Root's error reaches every rank as CaseError, which ``run`` ends with exit 3 on every
    rank instead of MPI_Abort."""
    from maepetsc.study.schedule import CaseError, Root

    def fail():
        raise OSError("disk full")
    with pytest.raises(CaseError, match="disk full"):
        Root(comm)(fail)


@pytest.mark.parametrize("files, cmd, share, words", [
    ({"result.json": {"settings": {}}}, "fit", ("synthetic",), ["holds results of `solve`", "--force"]),
    ({"summary.md": "# a study"}, "synthetic", ("fit",), ["holds results of `study`"]),
    ({"fit.json": {"settings": {}}}, "fit", ("synthetic",), ["other settings"]),
    ({"fit.json": {"inputs": {"a": 1}}}, "solve", (), ["holds results of `fit`"]),
])
def test_directories_of_other_results_are_refused(files, cmd, share, words, tmp_path):
    for name, content in files.items():
        (tmp_path / name).write_text(content if isinstance(content, str) else json.dumps(content))
    why = output.other_results(str(tmp_path), cmd, {"a": 2}, share=share, key="inputs" if cmd == "fit" else "settings")
    assert why and all(w in why for w in words), why
    assert output.other_results(str(tmp_path / "empty"), cmd, {"a": 2}) is None


def test_fit_refuses_a_solve_directory_before_any_work(tmp_path, capsys):
    d = tmp_path / "out"
    d.mkdir()
    (d / "result.json").write_text('{"settings": {}}')
    rc = parser.main(["fit", str(tmp_path / "m.csv"), "-o", str(d)])
    assert rc == 2 and "holds results of `solve`" in one_line(capsys.readouterr().err)
    assert os.listdir(d) == ["result.json"]


@pytest.fixture(scope="module")
def small_solve(tmp_path_factory):
    """One solve through a symbolic link (--json) and a symlinked -o directory, with a used and a
    misspelt PETSc option: (dir, result, process)."""
    d = tmp_path_factory.mktemp("solve")
    os.symlink(d / "real.json", d / "link.json")
    (d / "real_out").mkdir()
    os.symlink(d / "real_out", d / "out")
    p, _ = run_cli(["solve", "--H0", "-20kA/m", *SMALL, "--json", str(d / "link.json"), "-o", str(d / "out"),
                    "--write-mesh", str(d / "m.msh"), "-snes_monitr", "-snes_monitor"])
    assert p.returncode == 0, p.stderr
    return d, json.loads((d / "real.json").read_text()), p


@serial_only
def test_a_symbolic_link_is_written_through(small_solve):
    d, res, _ = small_solve
    assert os.path.islink(d / "link.json") and os.readlink(d / "link.json") == str(d / "real.json")
    assert os.path.islink(d / "out") and (d / "real_out" / "result.json").is_file()
    assert json.loads((d / "real_out" / "result.json").read_text())["tip_uz_mm"] == res["tip_uz_mm"]
    assert res["H0_A_per_m"] == -20000.0 and res["settings"]["H0"] == -20000.0


@serial_only
def test_unused_petsc_options_are_reported_in_one_line(small_solve):
    _, _, p = small_solve
    warn = [ln for ln in p.stderr.splitlines() if "was not used" in ln]
    assert warn == ["maepetsc: warning: PETSc option -snes_monitr was not used (misspelt? not for this command?)"]
    assert "SNES Function norm" in p.stdout          # the other option was used


@serial_only
def test_a_fifo_is_written_directly_never_replaced(small_solve, tmp_path):
    fifo = tmp_path / "r.json"
    os.mkfifo(fifo)
    got = []
    reader = threading.Thread(target=lambda: got.append(open(fifo).read()), daemon=True)
    reader.start()
    p, _ = run_cli(["solve", "--H0", "-20000", *SMALL, "--json", str(fifo)])
    reader.join(timeout=60)
    assert p.returncode == 0, p.stderr
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and os.listdir(tmp_path) == ["r.json"]
    # the same case as small_solve (-20kA/m there): the same numbers
    assert json.loads(got[0])["tip_uz_mm"] == small_solve[1]["tip_uz_mm"]


@serial_only
@pytest.mark.parametrize("n", [None, 2])
def test_json_to_the_standard_output(n, small_solve):
    p, _ = run_cli(["solve", "--H0", "-20000", *SMALL, "--json", "-", "-snes_monitr"], n=n)
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)                       # stdout is the JSON alone; progress on stderr
    assert res["ranks"] == (n or 1) and "tip:" in p.stderr
    assert res["tip_uz_mm"] == pytest.approx(small_solve[1]["tip_uz_mm"], rel=2e-6)   # 1 vs 2 ranks
    assert sum("was not used" in ln for ln in p.stderr.splitlines()) == 1       # once, not per rank
    assert not os.path.exists(os.path.join(ROOT, "-"))


# ------------------------------------------------------------------------------------ user meshes

@serial_only
def test_result_json_records_the_mesh_and_the_versions(small_solve):
    from maepetsc.solve import petsc

    res = small_solve[1]
    assert res["mesh"]["file"] is None and res["mesh"]["h_beam_mm"] == 1.25 and res["params"]["h_beam_mm"] == 1.25
    assert res["versions"]["maepetsc"] == maepetsc.__version__
    assert res["versions"]["PETSc"] == petsc.version_string() and res["versions"]["numba"]
    assert res["versions"]["BLAS"] == petsc.blas_library()


@pytest.fixture(scope="module")
def meshes(small_solve, tmp_path_factory):
    """The generated mesh (metres), the same in mm, a 40 mm beam, a beam without tip vertex."""
    d = tmp_path_factory.mktemp("meshes")
    m = meshio_io.read_mesh(small_solve[0] / "m.msh")
    meshio_io.write_mesh(meshmod.Mesh(m.points * 1e3, m.cells, m.region, m.facets), d / "mm.msh")
    meshio_io.write_mesh(generate2d.cantilever_mesh(L=0.04, a=0.005, d_left=0.02, d_right=0.02, d_z=0.03,
                                               h_beam=1.25e-3), d / "short.msh")
    pts = m.points.copy()
    tip = int(np.argmin(np.hypot(pts[:, 0] - 0.06, pts[:, 1])))
    pts[tip, 1] += 0.3e-3                        # inside the end face: the beam's extent is unchanged
    meshio_io.write_mesh(meshmod.Mesh(pts, m.cells, m.region, m.facets), d / "notip.msh")
    return {"m": str(small_solve[0] / "m.msh"), "mm": str(d / "mm.msh"), "short": str(d / "short.msh"),
            "notip": str(d / "notip.msh")}


@serial_only
def test_a_mesh_in_mm_gives_the_answer_of_the_mesh_in_metres(meshes, small_solve, tmp_path):
    p, _ = run_cli(["solve", "--H0", "-20000", "--mesh", meshes["mm"], "--json", str(tmp_path / "r.json")])
    assert p.returncode == 0, p.stderr
    res = json.loads((tmp_path / "r.json").read_text())
    # the same mesh up to the round-off of the mm -> m conversion
    assert res["tip_uz_mm"] == pytest.approx(small_solve[1]["tip_uz_mm"], rel=1e-9)
    with open(meshes["mm"], "rb") as f:
        sha = hashlib.sha256(f.read()).hexdigest()
    box = res["mesh"].pop("box_mm")             # the generator's box and cell size, read from the file
    assert box == pytest.approx([float(b) for b in SMALL[-3:]]) and res["mesh"].pop("h_beam_mm") == pytest.approx(1.25)
    assert res["mesh"] | {"vertices": 0, "cells": 0} == {"file": meshes["mm"], "sha256": sha, "unit": "mm",
                                                         "unit_from": "read from the beam's extent",
                                                         "vertices": 0, "cells": 0}
    assert res["params"]["h_beam_mm"] is None and res["params"]["box_mm"] is None
    assert res["settings"]["h_beam"] is None and res["settings"]["box"] is None


MESH_ERRORS = [
    ("mm", ["--mesh-unit", "m"], ["mm.msh", "spans x = 0..60000 mm", "unit m, --mesh-unit", "L = 60 mm"]),
    ("m", ["--mesh-unit", "mm"], ["spans x = 0..0.06 mm"]),
    ("short", [], ["short.msh", "x = 0..40 mm", "read from the beam's extent", "L = 60 mm long"]),
    ("notip", [], ["notip.msh", "no vertex at the beam's tip mid point", "(60, 0) mm"]),
    ("m", ["--h-beam", "0.5", "--box", "30", "30", "45"], ["h_beam, box", "mesh-generation options"]),
    ("m", ["--h-far", "5"], ["h_far", "mesh-generation"]),
]


@serial_only
@pytest.mark.parametrize("which, extra, words", MESH_ERRORS)
def test_a_mesh_that_does_not_fit_is_refused_before_solving(which, extra, words, meshes, tmp_path, capsys):
    rc = parser.main(["solve", "--mesh", meshes[which], *extra, "-o", str(tmp_path / "out"),
                      "--json", str(tmp_path / "r.json")])
    line = one_line(capsys.readouterr().err)
    assert rc == 2 and all(w in line for w in words), line
    assert not os.listdir(tmp_path)


def test_mesh_unit_needs_a_mesh(capsys):
    assert parser.main(["solve", "--mesh-unit", "mm"]) == 2
    assert "only with a mesh file" in one_line(capsys.readouterr().err)


# ----------------------------------------------------------------------------- typos, MPI noise

@pytest.mark.parametrize("argv, words", [
    (["solve", "--hbeam", "1"], ["usage: python -m maepetsc solve", "unrecognized arguments: --hbeam",
                                 "did you mean --h-beam?"]),
    (["solve", "--sampel", "4"], ["did you mean --sample?"]),
    (["study", "--forse"], ["usage: python -m maepetsc study", "did you mean --force?"]),
    (["fit", "m.csv", "--estimte", "G"], ["usage: python -m maepetsc fit", "did you mean --estimate?"]),
    (["synthetic", "f.toml", "--outptu", "x"], ["did you mean --output?"]),
    (["slove"], ["invalid choice: 'slove'", "did you mean solve?"]),
    (["solve", "--zzzzzz"], ["unrecognized arguments: --zzzzzz"]),
    # issue 43: an option of another subcommand is named as such, not misread as a typo
    (["solve", "--n-modes", "4"], ["usage: python -m maepetsc solve", "--n-modes is an option of `modes`"]),
    (["ringdown", "--n-modes", "4"], ["--n-modes is an option of `modes`"]),
    (["modes", "--periods", "4"], ["--periods is an option of `ringdown`"]),
    (["solve", "--estimate", "G"], ["--estimate is an option of `fit`"]),
])
def test_unknown_options_get_the_subcommands_usage_and_a_suggestion(argv, words, capsys):
    with pytest.raises(SystemExit) as e:
        parser.main(argv)
    err = capsys.readouterr().err
    assert e.value.code == 2 and all(w in err for w in words), err
    if argv == ["solve", "--zzzzzz"] or "is an option of" in words[-1]:
        assert "did you mean" not in err                       # nothing close: no suggestion


def _choices(name):
    """The choices of ``solve --NAME`` in the parser, or None."""
    sub = next(a for a in parser.build_parser()._actions if a.dest == "command").choices["solve"]
    return next((a.choices for a in sub._actions if a.dest == name), None)


def _value_for(k):
    if _choices(k.name):
        return [str(list(_choices(k.name))[-1])]
    if k.type is bool:
        return ["true"]
    if k.nargs:
        return ["61", "62", "93"]
    return {"params": ["formula"], "air": ["paper"], "mesh_unit": ["mm"], "u_degree": ["2"], "sample": ["2"],
            "gravity_steps": ["3"]}.get(k.name, ["x.txt"] if k.type is str else ["1.5"])


@pytest.mark.parametrize("key", [k for k in cfgmod.SOLVE_KEYS if "_" in k.name], ids=lambda k: k.name)
def test_every_key_has_its_toml_spelling_as_option(key):
    value = _value_for(key)
    a = parser.parse_args(["solve", f"--{key.name}", *value])
    b = parser.parse_args(["solve", f"--{key.name.replace('_', '-')}", *value])
    assert getattr(a, key.name) == getattr(b, key.name) is not None


@serial_only
def test_errors_under_mpirun_come_once_without_mpi_abort(tmp_path):
    cases = [(["solve", "--H0", "-40"], "tiny"), (["solve", "--json", str(tmp_path)], "is a directory"),
             (["solve", "--hbeam", "1"], "did you mean --h-beam?"),
             (["solve", "--G", "1.7"], "1.7 Pa is tiny"), (["solve", "--n-modes", "3"], "is an option of `modes`")]
    for argv, word in cases:
        p, wall = run_cli(argv, n=2, timeout=120)
        out = p.stdout + p.stderr
        assert p.returncode == 2, out
        assert out.count(word) == 1 and "MPI_ABORT" not in out, out
    # with mpirun -q (no report of mpirun's own): the one line only
    p = subprocess.run(["mpirun", "-q", "-n", "2", sys.executable, "-m", "maepetsc", "solve", "--H0", "-40"],
                       cwd=ROOT, env=ENV, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert one_line(p.stderr).startswith("maepetsc: error: H0 = -40.0: -40 A/m is tiny")


# ------------------------------------------------------------------ fit and synthetic directories

SYN = '[synthetic]\nsamples = [1, 3]\nH0 = [-20e3, 0.0]\nsigma_mm = 0.1\nseed = {seed}\n'
COARSE_ARGS = ["--h-beam", "1.0", "--box", "30", "30", "45"]


@serial_only
def test_fit_and_synthetic_keep_other_results_and_leave_no_stale_files(tmp_path):
    out = tmp_path / "syn"
    for seed in (4, 5):
        (tmp_path / f"s{seed}.toml").write_text(f'output = "{out}"\nh_beam = 1.0\nbox = [30.0, 30.0, 45.0]\n'
                                                + SYN.format(seed=seed))
    p, _ = run_cli(["synthetic", str(tmp_path / "s4.toml")])
    assert p.returncode == 0, p.stderr
    truth = (out / "truth.json").read_bytes()
    assert json.loads(truth)["versions"]["maepetsc"] == maepetsc.__version__
    p, _ = run_cli(["synthetic", str(tmp_path / "s4.toml")])            # the same settings: rewritten
    assert p.returncode == 0, p.stderr
    p, _ = run_cli(["synthetic", str(tmp_path / "s5.toml")])
    assert p.returncode == 2 and "other settings (synthetic differ)" in one_line(p.stderr)
    assert (out / "truth.json").read_bytes() == truth
    p, _ = run_cli(["synthetic", str(tmp_path / "s5.toml"), "--force"])
    assert p.returncode == 0 and (out / "truth.json").read_bytes() != truth
    # the fit shares the directory with the measurements it reads
    fit = ["fit", str(out / "measurements.csv"), *COARSE_ARGS, "--params", "formula", "--estimate", "G",
           "-o", str(out)]
    p, _ = run_cli(fit)
    assert p.returncode == 0, p.stderr
    figs = {f"{n}.{e}" for n in ("shapes_s1", "shapes_s3", "laws") for e in ("png", "pdf")}
    assert set(os.listdir(out / "figures")) == figs
    assert json.loads((out / "fit.json").read_text())["versions"]["maepetsc"] == maepetsc.__version__
    p, _ = run_cli(fit + ["--samples", "3"])
    assert p.returncode == 2 and "other settings (fit differ)" in one_line(p.stderr)
    p, _ = run_cli(fit + ["--samples", "3", "--force"])
    assert p.returncode == 0, p.stderr
    assert set(os.listdir(out / "figures")) == {"shapes_s3.png", "shapes_s3.pdf"}      # no stale figures
    assert set(json.loads((out / "fit.json").read_text())["samples"]) == {"3"}


# ------------------------------------------------------------------------------------------ figures

def test_figures_are_png_at_200_dpi_and_pdf(tmp_path):
    from PIL import Image

    plt = plotting.pyplot()
    fig, ax = plt.subplots(figsize=(3, 2))
    ax.plot([0, 1], [0, 1])
    assert plotting.save(fig, str(tmp_path / "f.png")) == str(tmp_path / "f.png")
    assert sorted(os.listdir(tmp_path)) == ["f.pdf", "f.png"]
    dpi = Image.open(tmp_path / "f.png").info["dpi"]
    assert dpi == pytest.approx((200, 200), abs=0.1)
    assert (tmp_path / "f.pdf").read_bytes()[:5] == b"%PDF-"


_FOREIGN_TOOLKITS = '''
import site, sys, warnings
site.addsitedir(sys.argv[1])          # like Debian's dist-packages on a venv's system site path
warnings.simplefilter("error")
if sys.argv[2] == "fixed":
    from maepetsc.post import plotting
    plt = plotting.pyplot()
else:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
import mpl_toolkits.mplot3d, matplotlib
plt.figure().add_subplot(projection="3d")
print(mpl_toolkits.mplot3d.__file__.startswith(matplotlib.__file__.rsplit("/matplotlib/", 1)[0]))
'''


def test_a_foreign_mpl_toolkits_does_not_break_the_plotting_import(tmp_path):
    """A regular package ``mpl_toolkits`` later on the path (Debian's python3-matplotlib) shadows
    the pip matplotlib's namespace package; pyplot() must use matplotlib's own."""
    pkg = tmp_path / "site" / "mpl_toolkits"
    (pkg / "mplot3d").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "mplot3d" / "__init__.py").write_text("raise ImportError('mplot3d of another matplotlib')\n")
    runs = {}
    for mode in ("plain", "fixed"):
        runs[mode] = subprocess.run([sys.executable, "-c", _FOREIGN_TOOLKITS, str(tmp_path / "site"), mode],
                                    cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert runs["plain"].returncode != 0 and "Unable to import Axes3D" in runs["plain"].stderr  # the failure
    assert runs["fixed"].returncode == 0 and runs["fixed"].stdout.strip() == "True", runs["fixed"].stderr


@serial_only
def test_the_induction_map_is_in_millitesla(small_solve, monkeypatch, tmp_path):
    import meshio

    from maepetsc.study import figures

    vtu = str(small_solve[0] / "real_out" / "fields.vtu")
    drawn = {}
    monkeypatch.setattr(plotting, "save", lambda fig, path: drawn.setdefault("fig", fig) and path)
    figures.induction_map(vtu, str(tmp_path / "B.png"), "test")
    fig = drawn["fig"]
    cbar = [a for a in fig.axes if a.get_ylabel()][-1]
    assert cbar.get_ylabel() == "|B| (mT)"
    B = meshio.read(vtu).cell_data["B_T"][0][:, :2]
    mT = np.hypot(B[:, 0], B[:, 1]) * 1e3
    lo, hi = fig.axes[0].collections[0].get_clim()
    assert mT.min() <= lo < hi <= mT.max() and hi > 10.0        # tens of mT, not |B|/sqrt(mu0 G) ~ 0.04
    plotting.pyplot().close(fig)


@serial_only
def test_docs_list_every_vtu_array(small_solve):
    import meshio

    m = meshio.read(small_solve[0] / "real_out" / "fields.vtu")
    text = open(os.path.join(ROOT, "docs", "outputs.md")).read()
    tables = text[text.index("Point arrays"):text.index("In air cells")]       # the two array tables
    names = {n for row in re.findall(r"^\| ((?:`\w+`(?:, )?)+) \|", tables, re.M) for n in re.findall(r"`(\w+)`", row)}
    assert names == set(m.point_data) | set(m.cell_data)


# --------------------------------------------------------------- issue 43: a new user's findings

API_SMALL = dict(sample=1, h_beam=2.5, box=[20.0, 20.0, 30.0], path_h_beam=0.0)


@serial_only
def test_solve_force_removes_the_files_of_a_modes_run(tmp_path):
    """Item 7: `solve --force -o DIR` where DIR holds a `modes` run leaves no modes.vtu/modes.png."""
    d = tmp_path / "out"
    case = ["--sample", "4", "--H0", "-20000", "--h-beam", "1.25", "--box", "20", "20", "30", "-o", str(d)]
    p, _ = run_cli(["modes", *case, "--n-modes", "2"])
    assert p.returncode == 0, p.stderr
    assert {"modes.vtu", "modes.png", "fields.vtu", "result.json"} <= set(os.listdir(d))
    p, _ = run_cli(["solve", *case])
    assert p.returncode == 2 and "other settings" in one_line(p.stderr)          # not without --force
    p, _ = run_cli(["solve", *case, "--force"])
    assert p.returncode == 0, p.stderr
    assert sorted(os.listdir(d)) == ["fields.vtu", "result.json", "shape.pdf", "shape.png", "top_surface.csv"]
    assert "modes" not in json.loads((d / "result.json").read_text())


@serial_only
def test_the_api_writes_output_and_json_and_sweeps_one_field(tmp_path):
    """Item 8: Model(..., output=, json=) writes the command line's files (here for a small field
    insisted on with its unit, which the files' config validates again); item 10: sweep(20e3)
    is the sweep of [20e3]."""
    import maepetsc

    d, f = tmp_path / "out", tmp_path / "r.json"
    with maepetsc.Model(**API_SMALL, H0="0.5kA/m", output=str(d), json=str(f)) as m:
        r = m.solve()
    assert sorted(os.listdir(d)) == ["fields.vtu", "result.json", "shape.pdf", "shape.png", "top_surface.csv"]
    res = json.loads(f.read_text())
    assert res == json.loads((d / "result.json").read_text())
    assert res["tip_uz_mm"] == r.tip_uz_mm and res["settings"]["H0"] == 500.0
    with maepetsc.Model(**API_SMALL) as m:
        one, listed = m.sweep(20e3), m.sweep([20e3])
        assert len(one) == 1 and one[0].tip_uz_mm == listed[0].tip_uz_mm
        assert m.sweep("20kA/m")[0].tip_uz_mm == listed[0].tip_uz_mm
        with pytest.raises(cfgmod.ConfigError, match="expected a field or a list of fields"):
            m.sweep(None)
        with pytest.raises(cfgmod.ConfigError, match="looks like radians"):
            m.solve(20e3, H0_angle=0.785)


def _help(*argv):
    with pytest.raises(SystemExit):
        parser.main([*argv, "--help"])


def test_help_shows_the_2d_and_3d_defaults(capsys):
    _help("solve")
    out = capsys.readouterr().out
    text = " ".join(out[out.index("options:"):].split())          # the options' help, not the usage
    h = text[text.index("--h-beam H_BEAM"):text.index("--u-degree {1,2}")]
    assert "0.125 (dim 2)" in h and f"{cfgmod.H_BEAM_3D_MM:g} (dim 3)" in h, h
    u = text[text.index("--u-degree {1,2} "):text.index("--h-far")]
    assert "1 (dim 2)" in u and f"{cfgmod.U_DEGREE_3D} (dim 3)" in u, u
