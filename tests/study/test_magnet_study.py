"""runs/magnet.toml, reduced (coarse mesh, P1, two gaps): every case at every magnet gap, the gap
column of results.csv, the figure and the report's table; bad magnet_gap_mm input."""
import csv
import os

import pytest

from maepetsc.model import config as cfgmod
from maepetsc.solve import petsc
from maepetsc.study import runner as study_runner, spec as study_spec
from tests.helpers import ROOT, serial_only
from tests.solve.helpers import driver_tip_mm


def spec_of(**changes):
    spec = cfgmod.load_toml(os.path.join(ROOT, "runs", "magnet.toml"))
    spec["solve"] = dict(spec["solve"], h_beam=1.25, u_degree=1, path_h_beam=0.0)
    return {**spec, **changes}


@pytest.mark.slow   # 5-18 s: the full suite runs it (docs/testing.md, Tiers)
@serial_only
def test_magnet_study_reduced(tmp_path):
    st = study_spec.parse(spec_of(magnet_gap_mm=[2.0, 8.0]), source="runs/magnet.toml (reduced)")
    assert [c.name for c in st.cases] == ["s4-fitted-g2-extension", "s4-fitted-g8-extension",
                                          "s4-soft-g2-extension", "s4-soft-g8-extension"]
    top = [c.cfg["magnet"][0]["center_mm"][1] + 2.5 for c in st.cases]
    assert top == pytest.approx([-4.5, -10.5, -4.5, -10.5])          # gap below z = -a/2 = -2.5 mm
    info = study_runner.run(st, petsc.init(), output=str(tmp_path))
    assert not info.get("failures")
    with open(tmp_path / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0])[-1] == "magnet_gap_mm"
    tip = {(r["case"][:-len("-g2-extension")], float(r["magnet_gap_mm"])): float(r["tip_uz_mm"]) for r in rows}
    # the soft part alone is pulled down, more at the smaller gap; the remanent beam lifts (the
    # magnet's field above it points up: the paper's positive field)
    assert tip["s4-soft", 2.0] < tip["s4-soft", 8.0] < 0.0
    assert tip["s4-fitted", 2.0] > tip["s4-fitted", 8.0] > 0.0
    assert os.path.isfile(tmp_path / "figures" / "magnet_gap.png")
    # the rows are the direct solves of their cases (magnet at its gap): 2e-6
    by = {(r["case"], float(r["H0_A_per_m"])): r for r in rows}
    for c in (st.cases[0], st.cases[3]):
        h = 0.0
        ref = driver_tip_mm(c.cfg, h)
        got = [float(by[c.name, h]["tip_ux_mm"]), float(by[c.name, h]["tip_uz_mm"])]
        assert got == pytest.approx(ref, rel=2e-6, abs=1e-9), (c.name, h, got, ref)
    assert "## Tip against the magnet gap" in (tmp_path / "summary.md").read_text()


@pytest.mark.parametrize("changes, message", [
    ({"magnet_gap_mm": [2.0, 0.0]}, "gaps must be > 0"),
    ({"magnet_gap_mm": [2.0, 2.0]}, "distinct"),
    ({"magnet_gap_mm": [200.0]}, "at magnet gap 200 mm: magnet[0]"),
])
def test_bad_magnet_gaps(changes, message):
    with pytest.raises(cfgmod.ConfigError, match=message.replace("[", r"\[").replace("]", r"\]")):
        study_spec.parse(spec_of(**changes))


def test_magnet_gaps_need_magnets():
    spec = spec_of()
    spec["solve"] = {k: v for k, v in spec["solve"].items() if k != "magnet"}
    with pytest.raises(cfgmod.ConfigError, match="magnet_gap_mm needs"):
        study_spec.parse(spec)
