"""runs/saturation.toml, reduced (coarse P1 mesh, three fields): cases with their own soft-magnetic
law, the neo-Hookean mesh motion beyond the linear motion's reach, the table and the figure."""
import csv
import os

import pytest

from maepetsc.model import config as cfgmod
from maepetsc.solve import petsc
from maepetsc.study import runner as study_runner, spec as study_spec
from tests.helpers import ROOT, serial_only
from tests.solve.helpers import driver_tip_mm


@pytest.mark.slow   # 5-18 s: the full suite runs it (docs/testing.md, Tiers)
@serial_only
def test_saturation_study_reduced(tmp_path):
    spec = cfgmod.load_toml(os.path.join(ROOT, "runs", "saturation.toml"))
    spec["H0"] = [-150e3, 0.0, 60e3, 150e3]
    spec["solve"] = dict(spec["solve"], h_beam=2.5, u_degree=1, box=[60.0, 60.0, 90.0], path_h_beam=0.0)
    spec["figures"] = {"field_case": {"sample": 4, "params": "fitted", "air": "extension", "H0": 150e3}}
    st = study_spec.parse(spec, source="runs/saturation.toml (reduced)")
    assert [c.cfg["ms_law"] for c in st.cases] == ["linear", "froehlich", "langevin"]
    assert {c.cfg["motion_model"] for c in st.cases} == {"neo-hookean"}
    info = study_runner.run(st, petsc.init(), output=str(tmp_path))
    assert not info.get("failures")
    with open(tmp_path / "results.csv") as f:
        rows = list(csv.DictReader(f))
    tip = {(r["case"], float(r["H0_A_per_m"])): float(r["tip_uz_mm"]) for r in rows}
    assert all(r["converged"] == "True" for r in rows), rows
    for h in (-150e3, 60e3, 150e3):
        lin, fro, lan = (tip[f"{law}-extension", h] for law in ("linear", "froehlich", "langevin"))
        # saturation lowers the soft-magnetic torque, Froehlich (M = Ms/2 at chi0 h = Ms) the most
        assert abs(fro) < abs(lan) < abs(lin), (h, lin, fro, lan)
    # no applied field: only the remanence's own field (a few kA/m, far below Ms/chi0 = 157 kA/m)
    # magnetises the filler, the laws differ by 1e-6 of the gravity sag (P2, 0.5 mm: 9.7e-7)
    g = {law: tip[f"{law}-extension", 0.0] for law in ("linear", "froehlich", "langevin")}
    assert max(g.values()) - min(g.values()) < 1e-4 * abs(g["linear"]), g
    assert os.path.isfile(tmp_path / "figures" / "tip_vs_H0.png")
    # the rows are the direct solves of their cases (each law once, both signs): 2e-6
    by = {(r["case"], float(r["H0_A_per_m"])): r for r in rows}
    cases = {c.name: c for c in st.cases}
    for name, h in (("linear-extension", 150e3), ("froehlich-extension", -150e3), ("langevin-extension", 150e3)):
        ref = driver_tip_mm(cases[name].cfg, h)
        got = [float(by[name, h]["tip_ux_mm"]), float(by[name, h]["tip_uz_mm"])]
        assert got == pytest.approx(ref, rel=2e-6, abs=1e-9), (name, h, got, ref)
