"""The convergence studies: the quick study on 2 ranks, and the P1 vs P2 comparison (issue 10)."""
import csv
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from mpi4py import MPI

from maepetsc.study.convergence.run import analyse



def test_analyse_recovers_a_known_order():
    h = np.array([1.0, 0.5, 0.25, 0.125])
    q = 3.0 + 0.7 * h ** 1.5
    a = analyse(list(q))
    assert a["order"] == pytest.approx(1.5, abs=1e-10)
    assert a["extrapolated"] == pytest.approx(3.0, abs=1e-12)
    assert a["error_estimate"] == pytest.approx(0.7 * 0.125 ** 1.5, rel=1e-10)


def test_analyse_refuses_an_oscillating_sequence():
    a = analyse([1.0, 1.1, 1.05])
    assert not np.isfinite(a["orders"][-1]) and not np.isfinite(a["extrapolated"])


@pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="launches its own 2-rank run")
def test_quick_study_on_two_ranks(tmp_path):
    env = dict(os.environ, OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
               OMPI_MCA_rmaps_base_oversubscribe="1")
    out = tmp_path / "cq"
    p = subprocess.run(["mpirun", "-n", "2", sys.executable, "-m", "maepetsc", "convergence",
                        "runs/convergence-quick.toml", "-o", str(out)], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    rep = json.load(open(out / "convergence.json"))
    assert rep["ranks"] == 2
    mesh = rep["series"]["mesh"]
    a = mesh["analysis"]["-20000.0"]["tip_uz_mm"]
    d = np.abs(a["differences"])
    assert len(a["values"]) == 3 and d[1] < d[0]                # refinement converges
    assert np.isfinite(a["order"]) and 1.0 < a["order"] < 1.7      # measured 1.34 (P1 in bending, model.md)
    assert np.isfinite(a["extrapolated"]) and abs(a["extrapolated"]) > abs(a["values"][-1])  # P1 too stiff
    errs = np.abs(np.array(a["values"]) - a["extrapolated"])
    assert np.all(np.diff(errs) < 0)
    assert any(r["reused"] for r in mesh["rows"])               # states reused across levels
    ext = [r for r in rep["series"]["extension"]["rows"] if r["converged"]]
    # motion exponents 1 and 2: measured 5.9e-4 apart on this coarse mesh and small box
    assert len(ext) == 2 and abs(ext[0]["tip_uz_mm"] / ext[1]["tip_uz_mm"] - 1) < 2e-3
    paper = rep["series"]["paper"]["rows"]
    assert [r["converged"] for r in paper] == [True, True], paper
    # stiffer air, smaller deflection: A = 1e-4, 1e-5 and no elastic air (the extension model on
    # the same mesh and box); measured -4.20, -8.80, -10.06 mm
    tips = [abs(r["tip_uz_mm"]) for r in paper] + [abs(ext[0]["tip_uz_mm"])]
    assert tips[0] < tips[1] < tips[2], tips
    # the solver work of every target (from the level's previous target; the first one's includes
    # gravity): Newton from the previous level's state reuses its first factorization (GMRES on it),
    # the paper model's exact Newton factors at every iteration
    for r in mesh["rows"] + ext + paper:
        n = r["counts"]
        assert n["jacobian_evaluations"] >= r["newton_iterations"] > 0 and n["numeric_factorization"] >= 1, r
        assert n["triangular_solve"] >= n["jacobian_evaluations"]
    reused = [r["counts"] for r in mesh["rows"] if r["reused"]]
    assert all(n["numeric_factorization"] <= n["jacobian_evaluations"] for n in reused)
    assert any(n["numeric_factorization"] < n["jacobian_evaluations"] for n in reused), reused
    assert all(r["counts"]["numeric_factorization"] == r["counts"]["jacobian_evaluations"] for r in paper), paper
    with open(out / "results.csv") as f:
        csv_rows = [r for r in csv.DictReader(f) if r["series"] == "mesh"]
    assert [[int(r[k]) for k in conv.WORK_COLUMNS] for r in csv_rows] == \
        [[r["counts"][k] for k in conv.WORK_COLUMNS] for r in mesh["rows"]]
    md = open(out / "report.md").read()
    assert "observed orders" in md and "Series `paper`" in md
    assert (out / "mesh_convergence.png").stat().st_size > 10_000
    assert (out / "results.csv").read_text().count("\n") == 1 + len(mesh["rows"]) + 2 + 2 + 2


# --- P1 vs P2 (issue 10): [mesh] u_degree = [1, 2] and the degree comparison ----------------

from maepetsc.cli import parser  # noqa: E402
from maepetsc.model import config as cfgmod  # noqa: E402
from maepetsc.study import convergence as conv  # noqa: E402
from tests.helpers import ROOT

serial_only = pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="1-rank test")


def test_analyse_uses_the_ratio_of_the_levels():
    h = np.array([0.9, 0.3, 0.1])
    a = analyse(list(2.0 + 0.5 * h ** 2), levels=list(h))
    assert a["order"] == pytest.approx(2.0, abs=1e-10) and a["extrapolated"] == pytest.approx(2.0, abs=1e-12)
    b = analyse([1.0, 1.5, 1.7], levels=[1.0, 0.5, 0.2])          # unequal ratios: no order
    assert not np.isfinite(b["order"]) and not np.isfinite(b["extrapolated"])


def _levels(errs, dofs, walls):
    cum = np.cumsum(walls)
    return [{"h_beam": 2.0 ** -k, "dofs": n, "wall_s": w, "cumulative_wall_s": c, "error_vs_reference": e}
            for k, (e, n, w, c) in enumerate(zip(errs, dofs, walls, cum))]


def test_cost_first_level_below_and_log_log_estimate():
    lv = _levels([-0.02, 0.004, 0.0008], [1000, 4000, 16000], [1.0, 2.0, 8.0])
    c = conv.cost(lv, 5e-3)
    assert c["status"] == "reached" and c["level"]["dofs"] == 4000 and c["level"]["cumulative_wall_s"] == 3.0
    t = np.log(5e-3 / 0.02) / np.log(0.004 / 0.02)               # log-log between levels 0 and 1
    assert c["estimate"]["dofs"] == pytest.approx(1000 * 4 ** t)
    assert c["estimate"]["wall_s"] == pytest.approx(1.0 * 2 ** t)
    assert 1000 < c["estimate"]["dofs"] < 4000 and not c["rises_again"]
    assert conv.cost(lv, 1e-3)["level"]["dofs"] == 16000
    assert conv.cost(lv, 0.05)["estimate"] is None                # already at the coarsest level
    n = conv.cost(lv, 1e-4)                                      # never extrapolated beyond the finest
    assert n["status"] == "not reached" and n["level"] is None and n["estimate"] is None
    assert n["finest"]["dofs"] == 16000
    assert conv.cost(_levels([0.02, 0.003, 0.006], [1, 2, 4], [1, 1, 1]), 5e-3)["rises_again"]
    assert conv.cost(_levels([float("nan")] * 2, [1, 2], [1, 1]), 5e-3)["status"] == "no reference"


@serial_only
def test_p1_p2_comparison_quick(tmp_path):
    """u_degree = [1, 2] on coarse levels: both series, one common reference (the P1 extrapolation),
    errors, wall times and costs, the CSVs and the figure."""
    from maepetsc.solve import petsc

    spec = conv.load(os.path.join(ROOT, "runs", "convergence-p1p2-quick.toml"))
    assert list(spec["series"]) == ["mesh_p1", "mesh_p2"] and spec["comparison"]["degrees"] == [1, 2]
    out = tmp_path / "cpq"
    lines = []
    rep = conv.run(spec, petsc.init(), output_dir=str(out), log=lines.append)
    comp = rep["comparison"]
    assert comp["degrees"] == [1, 2] and comp["base_degree"] == 1 and comp["thresholds"] == [5e-3, 1e-3]
    (H0, f), = comp["fields"].items()
    assert H0 == -20000.0 and not f["user_reference"]
    p1 = [r["tip_uz_mm"] for r in rep["series"]["mesh_p1"]["rows"]]
    assert f["reference_mm"] == pytest.approx(analyse(p1[-3:], levels=[2.5, 1.25, 0.625])["extrapolated"])
    assert f["reference_mm"] == pytest.approx(rep["series"]["mesh_p1"]["analysis"][H0]["tip_uz_mm"]["extrapolated"])
    assert "P1" in f["reference_source"] and f["reference_h_beam"] == [2.5, 1.25, 0.625]
    for d in (1, 2):
        s = f["series"][d]
        assert [x["h_beam"] for x in s["levels"]] == [2.5, 1.25, 0.625]
        e = np.array([x["error_vs_reference"] for x in s["levels"]])
        assert np.all(np.isfinite(e))
        tips = np.array([x["tip_uz_mm"] for x in s["levels"]])
        np.testing.assert_allclose(e, (tips - f["reference_mm"]) / abs(f["reference_mm"]))
        w = np.array([x["wall_s"] for x in s["levels"]])
        cum = np.array([x["cumulative_wall_s"] for x in s["levels"]])
        assert np.all(w > 0) and np.allclose(cum, np.cumsum(w))
        assert not s["levels"][0]["reused"] and all(x["reused"] for x in s["levels"][1:])
        assert len(s["costs"]) == 2
        for c in s["costs"]:
            assert c["status"] in ("reached", "not reached")
            if c["status"] == "reached":
                assert c["level"]["dofs"] > 0 and c["level"]["wall_s"] > 0 and abs(c["level"]["error"]) < c["threshold"]
            else:
                assert c["level"] is None and c["estimate"] is None
                assert abs(e[-1]) >= c["threshold"]
    d1 = [x["dofs"] for x in f["series"][1]["levels"]]
    d2 = [x["dofs"] for x in f["series"][2]["levels"]]
    assert all(1.5 < b / a < 2.5 for a, b in zip(d1, d2))           # P2: about 2x the dofs at one h
    # P2 is far more accurate than P1 on these coarse meshes
    assert abs(f["series"][2]["levels"][0]["error_vs_reference"]) < abs(f["series"][1]["levels"][0]["error_vs_reference"])
    md = (out / "report.md").read_text()
    assert "## Displacement degree: P1 vs P2" in md and "Richardson extrapolation of the finest three P1 levels" in md
    assert "### Cost of reaching the thresholds" in md and "Wall time of a level" in md
    csv = (out / "degree_comparison.csv").read_text().splitlines()
    assert len(csv) == 1 + 6 and csv[0].startswith("H0_A_per_m,u_degree,h_beam,dofs")
    assert {ln.split(",")[1] for ln in csv[1:]} == {"1", "2"}
    costs = (out / "degree_costs.csv").read_text().splitlines()
    assert len(costs) == 1 + 4 and all(ln.split(",")[3] in ("reached", "not_reached") for ln in costs[1:])
    assert (out / "degree_comparison.png").stat().st_size > 10_000
    res = (out / "results.csv").read_text().splitlines()
    assert res[0].split(",")[:3] == ["series", "param_value", "u_degree"] and len(res) == 1 + 6
    j = json.load(open(out / "convergence.json"))
    assert j["comparison"]["fields"]["-20000.0"]["series"]["2"]["levels"][0]["dofs"] == d2[0]
    # a reference set in the TOML replaces the extrapolation (same solves, compared again)
    user = conv.compare(rep, dict(spec, comparison={"degrees": [1, 2], "reference": [-11.6]}))
    fu = user["fields"][-20000.0]
    assert fu["user_reference"] and fu["reference_mm"] == -11.6
    tip = f["series"][2]["levels"][-1]["tip_uz_mm"]
    assert fu["series"][2]["levels"][-1]["error_vs_reference"] == pytest.approx((tip + 11.6) / 11.6)


BAD_MESH = [
    ("u_degree = [3]", "mesh.u_degree = [3]"),
    ('u_degree = "x"', "mesh.u_degree = 'x'"),
    ("u_degree = 3", "mesh.u_degree = 3"),
    ("u_degree = []", "mesh.u_degree = []"),
    ("u_degree = [1, 1]", "each degree once"),
    ("u_degree = [1, true]", "mesh.u_degree"),
    ("u_degree = [1, 2]\nh_beam_p3 = [1.0, 0.5]", "mesh.h_beam_p3"),
    ("u_degree = [1, 2]\nh_beam_p2 = [1.0]", "mesh.h_beam_p2"),
    ("u_degree = [1, 2]\nreference = [-1.0, 2.0]", "mesh.reference"),
    ("u_degree = [1, 2]\nreference = 0.0", "mesh.reference"),
    ("reference = -1.0", "needs a list mesh.u_degree"),
    ("h_beam_p2 = [1.0, 0.5]", "needs a list mesh.u_degree"),
]


@serial_only
@pytest.mark.parametrize("text, message", BAD_MESH)
def test_degree_config_errors_are_one_line(text, message, tmp_path, capsys):
    p = tmp_path / "bad.toml"
    p.write_text(f'[case]\nH0 = [-20000.0]\nbox = [20.0, 20.0, 30.0]\n\n[mesh]\nh_beam = [2.5, 1.25]\n{text}\n')
    with pytest.raises(cfgmod.ConfigError) as e:
        conv.load(str(p))
    assert message in str(e.value) and "\n" not in str(e.value)
    assert parser.main(["convergence", str(p), "-o", str(tmp_path / "out")]) == 2
    err = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert len(err) == 1 and err[0].startswith("maepetsc:") and message in err[0]
    assert not (tmp_path / "out").exists()


@serial_only
def test_degree_list_only_in_mesh(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("[case]\nH0 = [-20000.0]\n\n[box]\nscale = [1.0, 2.0]\nu_degree = [1, 2]\n")
    with pytest.raises(cfgmod.ConfigError, match=r"box.u_degree = \[1, 2\].*only in \[mesh\]"):
        conv.load(str(p))


def test_shipped_files_load():
    old = conv.load(os.path.join(ROOT, "runs", "convergence.toml"))
    assert "mesh" in old["series"] and old["comparison"] is None
    assert old["series"]["mesh"]["values"] == [1.0, 0.5, 0.25, 0.125, 0.0625]
    assert conv.load(os.path.join(ROOT, "runs", "convergence-quick.toml"))["comparison"] is None
    new = conv.load(os.path.join(ROOT, "runs", "convergence-p1p2.toml"))
    assert new["H0"] == [-40000.0, 40000.0] and new["case"]["box"] == [60.0, 60.0, 90.0]
    assert new["series"]["mesh_p1"]["values"] == [1.0, 0.5, 0.25, 0.125, 0.0625]
    assert new["series"]["mesh_p2"]["values"] == [1.0, 0.5, 0.25, 0.125]
    assert new["comparison"] == {"degrees": [1, 2], "reference": None}
    cfg = conv.level_config(new, "mesh_p2", 0.25)
    assert cfg["u_degree"] == 2 and cfg["h_beam"] == 0.25


def test_scalar_degree_keeps_one_mesh_series(tmp_path):
    p = tmp_path / "p2.toml"
    p.write_text("[case]\nH0 = [-20000.0]\n\n[mesh]\nh_beam = [2.5, 1.25]\nu_degree = 2\n")
    spec = conv.load(str(p))
    assert list(spec["series"]) == ["mesh"] and spec["comparison"] is None
    assert conv.level_config(spec, "mesh", 1.25)["u_degree"] == 2
