"""Study resume after a change of [[magnet]], [[region]], [[remanence]] or Mr_angle: the stored
branch is refused as results of other settings, and with force the case is computed again and its
row is the direct solve of the changed case."""
import csv
import os

import pytest

from maepetsc.model import config as cfgmod
from maepetsc.solve import petsc
from maepetsc.study import runner as study_runner, spec as study_spec
from tests.helpers import serial_only
from tests.solve.helpers import driver_tip_mm

H0 = 10e3
BASE = {"title": "resume keys", "H0": [H0], "air": ["extension"], "cases": [{"sample": 4, "params": "fitted"}],
        "solve": {"h_beam": 2.5, "box": [30.0, 30.0, 45.0], "path_h_beam": 0.0, "gravity": False}}
MAGNET = [{"center_mm": [55.0, -10.0], "size_mm": [10.0, 5.0], "Mr_A_per_m": 30e3, "angle_deg": 90.0}]
CHANGES = [  # (solve key, value): each run changes one key of the previous run's settings
    ("magnet", MAGNET),
    ("region", [{"z_mm": [-2.5, 0.0], "G": 4e5, "Mr": 0.0, "chi0": 0.0, "rho": 1100.0}]),
    ("Mr_angle", 30.0),
    ("remanence", [{"x_mm": [0.0, 30.0], "angle_deg": 0.0}, {"x_mm": [30.0, 60.0], "angle_deg": 180.0}]),
]


def _tip(out):
    with open(os.path.join(out, "results.csv")) as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 1
    return float(rows[0]["tip_ux_mm"]), float(rows[0]["tip_uz_mm"])


@pytest.mark.slow   # 5-18 s: the full suite runs it (docs/testing.md, Tiers)
@serial_only
def test_changed_keys_recompute_the_case(tmp_path):
    out = str(tmp_path / "out")
    spec = {**BASE, "solve": dict(BASE["solve"])}
    info = study_runner.run(study_spec.parse(spec), petsc.init(), output=out)
    assert len(info["computed"]) == 1
    tips = [_tip(out)]
    for key, value in CHANGES:
        spec["solve"][key] = value
        st = study_spec.parse(spec)
        with pytest.raises(cfgmod.ConfigError, match="holds results of other settings"):
            study_runner.run(st, petsc.init(), output=out)
        res = study_runner.run(st, petsc.init(), output=out, force=True)
        assert len(res["computed"]) == 1 and res["skipped"] == [], (key, res)
        tip = _tip(out)
        assert abs(tip[1] - tips[-1][1]) > 1e-3 * abs(tips[-1][1]), (key, tip, tips)   # the change acts
        ref = driver_tip_mm(st.cases[0].cfg, H0)
        assert tip == pytest.approx(tuple(ref), rel=2e-6, abs=1e-9), (key, tip, ref)
        tips.append(tip)
        # unchanged settings resume: nothing is computed
        again = study_runner.run(st, petsc.init(), output=out)
        assert again["computed"] == [] and len(again["skipped"]) == 1, (key, again)
