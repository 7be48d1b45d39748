"""The quick convergence study on 2 ranks: its report's numbers are consistent."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest
from mpi4py import MPI

from maepetsc.convergence import analyse

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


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
    assert np.isfinite(a["order"]) and 0.5 < a["order"] < 4.0
    assert np.isfinite(a["extrapolated"]) and abs(a["extrapolated"]) > abs(a["values"][-1])  # P1 too stiff
    errs = np.abs(np.array(a["values"]) - a["extrapolated"])
    assert np.all(np.diff(errs) < 0)
    assert any(r["reused"] for r in mesh["rows"])               # states reused across levels
    ext = [r for r in rep["series"]["extension"]["rows"] if r["converged"]]
    assert len(ext) == 2 and abs(ext[0]["tip_uz_mm"] / ext[1]["tip_uz_mm"] - 1) < 2e-3
    paper = rep["series"]["paper"]["rows"]
    assert len(paper) == 2
    conv = [r for r in paper if r["converged"]]
    if len(conv) == 2:                                          # stiffer air, smaller deflection
        assert abs(conv[0]["tip_uz_mm"]) < abs(conv[1]["tip_uz_mm"])
    md = open(out / "report.md").read()
    assert "observed orders" in md and "Series `paper`" in md
    assert (out / "mesh_convergence.png").stat().st_size > 10_000
    assert (out / "results.csv").read_text().count("\n") == 1 + len(mesh["rows"]) + 2 + 2 + 2
