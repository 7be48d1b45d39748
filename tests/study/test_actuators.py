"""runs/actuators.toml, reduced (coarse mesh, three field angles): named cases, angle sweeps,
the bilayer and the two-segment beam, the angle figure."""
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
def test_actuator_study_reduced(tmp_path):
    spec = cfgmod.load_toml(os.path.join(ROOT, "runs", "actuators.toml"))
    spec["H0_angle"] = [0.0, 90.0, 180.0]
    spec["solve"] = dict(spec["solve"], h_beam=1.25, u_degree=1, box=[20.0, 20.0, 30.0], path_h_beam=0.0)
    st = study_spec.parse(spec, source="runs/actuators.toml (reduced)")
    assert len(st.cases) == 4 * 3
    assert {c.family for c in st.cases} == {"s1-formula", "s4-fitted", "bilayer", "two-segment"}
    info = study_runner.run(st, petsc.init(), output=str(tmp_path))
    assert not [f for f in info.get("failures", [])]
    with open(tmp_path / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0])[-3:] == ["case", "H0_angle_deg", "tip_angle_deg"]
    tip = {(r["case"], float(r["H0_A_per_m"])): float(r["tip_uz_mm"]) for r in rows}
    ang = {(r["case"], float(r["H0_A_per_m"])): float(r["tip_angle_deg"]) for r in rows}
    for fam in ("s1-formula", "s4-fitted", "bilayer"):
        g = tip[f"{fam}-a0-extension", 0.0]
        # 90 degrees lifts the beam; along the remanence (0) and against it (180) hardly bend it
        # at 20 kA/m, but against it the field adds to the gravity sag
        assert tip[f"{fam}-a90-extension", 20e3] > g + 1.0
        assert abs(tip[f"{fam}-a0-extension", 20e3] - g) < abs(tip[f"{fam}-a90-extension", 20e3] - g)
        assert tip[f"{fam}-a180-extension", 20e3] < tip[f"{fam}-a0-extension", 20e3]
        assert ang[f"{fam}-a90-extension", 20e3] > ang[f"{fam}-a0-extension", 20e3]
    # reversed at mid-length: the vertical field bends the tip half back down
    two = tip["two-segment-a90-extension", 20e3] - tip["two-segment-a90-extension", 0.0]
    one = tip["s4-fitted-a90-extension", 20e3] - tip["s4-fitted-a90-extension", 0.0]
    assert two < 0.5 * one
    assert os.path.isfile(tmp_path / "figures" / "angle_sweep.png")
    # the rows are the direct solves of their cases (one per family, each field angle once): 2e-6
    by = {(r["case"], float(r["H0_A_per_m"])): r for r in rows}
    cases = {c.name: c for c in st.cases}
    for name in ("s1-formula-a0-extension", "s4-fitted-a90-extension", "bilayer-a180-extension",
                 "two-segment-a90-extension"):
        r = by[name, 20e3]
        assert float(r["H0_angle_deg"]) == cases[name].cfg["H0_angle"]
        ref = driver_tip_mm(cases[name].cfg, 20e3)
        got = [float(r["tip_ux_mm"]), float(r["tip_uz_mm"])]
        assert got == pytest.approx(ref, rel=2e-6, abs=1e-9), (name, got, ref)
