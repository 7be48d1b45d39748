"""The fit of a general cantilever: another length and thickness, a field at an angle, remanence at
an angle, the default far field (no box), from data of the ordinary solver (not of the fit's own
forward model, so that a key the fit drops shows as a biased estimate)."""
import json
import subprocess
import sys

import numpy as np
import pytest

from maepetsc.model import materials
from tests.helpers import ROOT, serial_only

GEOMETRY = dict(length=40.0, thickness=2.0, H0_angle=60.0, Mr_angle=20.0, h_beam=1.0, params="formula")
TRUTH = {"G": 480e3, "Mr": 23.5e3}                 # sample 1; its formula values (438 kPa, 21 kA/m) start the fit
FIELDS = (-15e3, 0.0, 15e3)
SIGMA_MM = 0.02


def _measurements(path):
    """The top surface of the solver's states (sample 1 at the truth) at x = 1 ... 0.9 x_tip mm, with
    Gaussian noise SIGMA_MM; no clamp rotation."""
    import maepetsc

    rng = np.random.default_rng(7)
    lines = ["sample,H0_A_per_m,x_mm,z_top_mm"]
    for h in FIELDS:
        r = maepetsc.solve_case(sample=1, H0=h, **GEOMETRY, **TRUTH)
        top = r.top_surface_mm
        assert np.all(np.diff(top[:, 0]) > 0)
        x = np.arange(1.0, 0.9 * top[-1, 0], 1.0)
        z = np.interp(x, top[:, 0], top[:, 1]) + rng.normal(0.0, SIGMA_MM, len(x))
        lines += [f"1,{h:g},{xi:.4f},{zi:.5f}" for xi, zi in zip(x, z)]
    path.write_text("\n".join(lines) + "\n")


@serial_only
def test_fit_recovers_a_general_cantilever_in_the_default_far_field(tmp_path):
    """G and Mr of a 40 x 2 mm beam in a field at 60 degrees, magnetised at 20 degrees, in the
    default far field, from three fields: within 3 standard deviations of the truth, which lies more
    than 5 of them from the start (measured: 0.8 and 1.2 sigma, sigma 0.4 % and 0.5 %); the misfit is
    the noise (measured 0.016-0.017 mm rms for 0.02 mm, asserted below 1.5x)."""
    csv = tmp_path / "m.csv"
    _measurements(csv)
    args = [sys.executable, "-m", "maepetsc", "fit", str(csv), "--estimate", "G,Mr", "-o", str(tmp_path / "out"),
            "--json", str(tmp_path / "r.json")]
    for k, v in GEOMETRY.items():
        args += ["--" + k.replace("_", "-"), str(v)]
    p = subprocess.run(args, cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    rec = json.loads((tmp_path / "r.json").read_text())["samples"]["1"]
    assert rec["converged"]
    start = materials.sample_params(1, "formula")
    print({k: (rec[k], rec[k + "_std"]) for k in ("G_Pa", "Mr_A_per_m")}, rec["misfit_mm"])
    for p_, key in (("G", "G_Pa"), ("Mr", "Mr_A_per_m")):
        est, std = rec[key], rec[key + "_std"]
        assert 0 < std < 0.05 * TRUTH[p_], (key, std)
        assert abs(start[p_] - TRUTH[p_]) > 5 * std, (key, "the start must be far from the truth")
        assert abs(est - TRUTH[p_]) < 3 * std, (key, est, std, TRUTH[p_])
    for h, rms in rec["misfit_mm"].items():
        assert rms < 1.5 * SIGMA_MM, (h, rms)
    assert rec["chi0"] == pytest.approx(start["chi0"])
