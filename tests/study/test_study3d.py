"""Studies and convergence studies with 3D cases (dim = 3): outputs, distribution over ranks, the
settings hash, resume and the bad-input lines. Tiny beams (20 x 2 x 4 mm) in small boxes.

Marked ``mpi``: runs on 1 rank here and on 2 ranks through tests/test_mpi_launcher.py.
"""
import csv
import json
import os

import numpy as np
import pytest

from maepetsc.model import config as cfgmod
from maepetsc.model.config import ConfigError
from maepetsc.solve import quantities
from maepetsc.solve import loadpath, petsc
from maepetsc.solve.problem import Cantilever
from maepetsc.study import collect as study_collect, convergence as conv, layout, runner as study_runner
from maepetsc.study import spec as study_spec
from tests.helpers import one_line, run_cli, serial_only

TINY = {"length": 20.0, "thickness": 2.0, "box": [8.0, 8.0, 10.0], "h_far": 5.0, "dH0": 10e3, "dH0_max": 10e3}
TINY_3D = {"width": 4.0, "corner_radius": 0.5, "h_beam": 1.5, "u_degree": 1}
SPEC = {"title": "tiny 3D", "H0": [0.0, 10e3],
        "cases": [{"sample": 4, "params": "fitted"}, {"sample": 4, "params": "fitted", "dim": 3}],
        "solve": {**TINY, "2d": {"h_beam": 0.5}, "3d": TINY_3D}}


def _rows(out):
    with open(os.path.join(out, "results.csv")) as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def tiny_study(tmp_path_factory):
    from mpi4py import MPI

    comm = MPI.COMM_WORLD
    out = comm.bcast(str(tmp_path_factory.mktemp("study3d")) if comm.rank == 0 else None, root=0)
    st = study_spec.parse(json.loads(json.dumps(SPEC)), source="tiny")
    info = study_runner.run(st, petsc.init(), output=out)
    return st, out, info


@pytest.mark.mpi
def test_study_with_a_3d_case(tiny_study, comm):
    """The 3D case beside the 2D one: its own name, the 3D columns, the outline of its section y = 0,
    no modal frequencies, the edge/centre ratio; its tips equal those of the same Cantilever solved
    directly over all ranks (the study solves each case on one rank when there are two)."""
    st, out, info = tiny_study
    assert [c.name for c in st.cases] == ["s4-fitted-extension", "s4-fitted-3d-extension"]
    assert info["distribute"] == ("cases" if comm.size > 1 else "mesh") and len(info["computed"]) == 4
    c3 = st.cases[1]
    assert c3.cfg["dim"] == 3 and c3.cfg["h_beam"] == 1.5 and st.cases[0].cfg["h_beam"] == 0.5
    rows = _rows(out)
    assert list(rows[0]) == study_collect.RESULT_COLUMNS + study_collect.GENERAL_COLUMNS + study_collect.DIM3_COLUMNS
    by = {(r["case"], float(r["H0_A_per_m"])): r for r in rows}
    direct = Cantilever(c3.cfg, petsc.init())
    tips = {}

    def keep(kind, p):
        tips[p.H0] = quantities.state_summary(direct, p.X).tip_uz_mm
    loadpath.run_branches(direct, loadpath.branches_of(st.H0), on_point=keep)
    direct.destroy()
    for h in st.H0:
        r3, r2 = by["s4-fitted-3d-extension", h], by["s4-fitted-extension", h]
        assert r3["dim"] == "3" and float(r3["width_mm"]) == 4.0 and float(r3["corner_radius_mm"]) == 0.5
        assert r2["dim"] == "2" and r2["width_mm"] == "" and r2["edge_centre_ratio"] == ""
        assert r3["f1_Hz"] == "" and float(r2["f1_Hz"]) > 0
        # a plate of width 2a: nearly uniform across the width (measured 1.0000-1.0001)
        assert abs(float(r3["edge_centre_ratio"]) - 1) < 3e-3
        assert float(r3["tip_uz_mm"]) == pytest.approx(tips[h], rel=1e-6)
        # P1 tetrahedra lock (docs/3d-solve.md): the 3D tip is well below the 2D one (measured 0.38-0.54)
        assert 0.2 < float(r3["tip_uz_mm"]) / float(r2["tip_uz_mm"]) < 0.8
    rec = layout.read_branch(out, c3, "pos") if comm.rank == 0 else None
    if comm.rank == 0:
        o = np.array(rec["points"][0]["outline_mm"])
        # the deformed outline (x, z) of the section y = 0: from the clamp to the tip, the thickness 2 mm
        assert o.shape[1] == 2 and np.allclose(o[0], o[-1])
        assert o[:, 0].min() == pytest.approx(0.0, abs=1e-9) and o[:, 0].max() == pytest.approx(20.0, abs=0.05)
        assert np.ptp(o[:, 1]) == pytest.approx(2.0 + abs(rec["points"][0]["tip_uz_mm"]), abs=0.05)
        assert rec["points"][0]["width_profile"][0][0] == 0.0
        summary = open(os.path.join(out, "summary.md")).read()
        assert "## 3D cases" in summary and "3D case s4-fitted-3d: width 4 mm" in summary
        assert os.path.isfile(os.path.join(layout.field_dir(out, c3, 10e3), "fields.vtu"))


@pytest.mark.mpi
def test_study_3d_resumes(tiny_study, comm):
    st, out, _ = tiny_study
    info = study_runner.run(st, petsc.init(), output=out)
    assert not info["computed"] and len(info["skipped"]) == 4


def test_3d_settings_hash_differs_from_2d():
    """A 3D case and the 2D case of the same keys hash differently; the 3D keys leave a 2D hash as it
    was (they are None there)."""
    c2 = cfgmod.validate({"sample": 4, "params": "fitted", "h_beam": 2.0, "u_degree": 2})
    c3 = cfgmod.validate({"sample": 4, "params": "fitted", "h_beam": 2.0, "u_degree": 2, "dim": 3})
    assert study_spec.settings_hash(c2, [0.0]) != study_spec.settings_hash(c3, [0.0])
    assert study_spec.settings_hash(c3, [0.0]) != study_spec.settings_hash(c3.replace(corner_radius=0.0), [0.0])
    keep = {k: v for k, v in c2.items() if k not in cfgmod.DIM3_KEYS and k != "dim"}
    assert study_spec.settings_hash(c2, [0.0]) == study_spec.settings_hash(keep, [0.0])


@pytest.mark.parametrize("change, message", [
    ({"cases": [{"sample": 4, "dim": 4}]}, "dim = 4: allowed are 2, 3"),
    ({"solve": {"2d": {"width": 5.0}}}, "width = 5.0 is for dim = 3 only"),
    ({"solve": {"3d": {"dim": 2}}}, "solve.3d.dim: the table's dimension is its name"),
    ({"solve": {"3d": {"H0": 1.0}}}, "solve.3d.H0: set by the study itself"),
    ({"solve": {"3d": 1.0}}, "solve.3d = 1.0: expected a table"),
    ({"cases": [{"sample": 4, "dim": 3, "width": -1.0}]}, "width = -1.0 mm: must be > 0"),
    ({"cases": [{"sample": 4, "dim": 3}, {"sample": 4, "dim": 3, "corner_radius": 0.0}]}, "appears twice"),
])
def test_bad_3d_study_input(change, message):
    spec = {**json.loads(json.dumps(SPEC)), **change}
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(".", r"\.")):
        study_spec.parse(spec)


@serial_only
def test_bad_3d_study_file_is_one_line(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text('H0 = [0.0]\ncases = [{ sample = 4, dim = 3, corner_radius = 9.0 }]\n')
    p, _ = run_cli(["study", str(f), "-o", str(tmp_path / "out")], timeout=120)
    assert p.returncode == 2
    assert one_line(p.stderr).startswith("maepetsc: error: cases[0]: corner_radius = 9.0 mm: must not exceed")
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------- convergence in 3D

CONV = """output = "{out}"
[case]
dim = 3
length = 20.0
thickness = 4.0
width = 4.0
corner_radius = 0.0
box = [1.0, 1.0, 3.0]
h_far = 4.0
u_degree = 2
G = 1.7e8
kappa = 0.6666667
Mr = 0.0
gravity_steps = 1
H0 = [0.0]
[mesh]
h_beam = [4.0, 2.8284271, 2.0]
"""


@pytest.mark.mpi
def test_convergence_3d_gravity_sag(tmp_path_factory, comm):
    """The mesh series of a 3D P2 beam under a small weight (Poisson's ratio 0, kappa = 2/3: no
    lateral contraction for the clamp to stop, docs/3d-vs-2d.md): every level converges on its own
    load path, the differences fall (measured 2.76e-6, 3.46e-7 mm: observed order 6.0; asserted > 3),
    the extrapolation is 3.1e-5 from the finest level (asserted < 3e-4) and agrees with the beam
    formula with shear (measured 0.99948; asserted 1.5e-3)."""
    out = comm.bcast(str(tmp_path_factory.mktemp("conv3d")) if comm.rank == 0 else None, root=0)
    path = os.path.join(out, "conv.toml")
    if comm.rank == 0:
        with open(path, "w") as f:
            f.write(CONV.format(out=out))
    comm.Barrier()
    spec = conv.load(path)
    rep = conv.run(spec, petsc.init(), log=lambda s: None)
    rows = rep["series"]["mesh"]["rows"]
    assert len(rows) == 3 and all(r["converged"] for r in rows) and not any(r["reused"] for r in rows)
    assert rows[0]["dofs"] < rows[1]["dofs"] < rows[2]["dofs"]
    a = rep["series"]["mesh"]["analysis"][0.0]["tip_uz_mm"]
    d = np.abs(a["differences"])
    assert d[1] < d[0] / 4
    assert a["order"] > 3.0, a
    assert 0 < a["relative_error_finest"] < 3e-4
    cfg = conv.level_config(spec, "mesh", 2.0)
    G, K, rho = 1.7e8, 0.6666667 * 1.7e8, cfgmod.material(cfg)["rho"]
    E, L, A, I = 9 * K * G / (3 * K + G), 20e-3, 16e-6, 4e-3 * 4e-3 ** 3 / 12
    q = rho * 9.81 * A
    formula_mm = 1e3 * (q * L ** 4 / (8 * E * I) + q * L ** 2 / (2 * (5 / 6) * G * A))
    assert -a["extrapolated"] / formula_mm == pytest.approx(1.0, abs=1.5e-3)
    if comm.rank == 0:
        assert os.path.isfile(os.path.join(out, "report.md")) and os.path.isfile(os.path.join(out, "results.csv"))


@serial_only
def test_convergence_3d_bad_input_is_one_line(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text(CONV.format(out=tmp_path / "out").replace("width = 4.0", "width = 0.0"))
    p, _ = run_cli(["convergence", str(f)], timeout=120)
    assert p.returncode == 2 and one_line(p.stderr).startswith("maepetsc: error: width = 0.0 mm: must be > 0")

