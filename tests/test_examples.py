"""The scripts in examples/ run (coarse meshes) and print what they promise: the tips they print are
those of the same cases solved here through the API (``maepetsc.solve_case``, one fresh model per
case), to the printed 3 decimals."""
import math
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from tests.helpers import ENV, ROOT, serial_only

NUM = r"([+-]?\d+\.\d+)"
EXAMPLES = {
    "paper_case.py": (["2.5"], r"tip: ux = -?\d+\.\d+ mm, uz = -\d+\.\d+ mm"),
    # two P2 elements through the 2 mm thickness: with one, the linear mesh motion can invert an air
    # cell at the 53 degree tip rotation of 120 degrees (docs/far-field.md, the default)
    "field_angle_sweep.py": (["1.0"], r"H0 at 180\.0 deg"),
    "bilayer_actuator.py": (["1.5"], r"remanence turning along the beam: tip"),
}


def _turning(x_m, z_m):
    """bilayer_actuator.py's remanence: sample 4's in the MAE layer (z > 0), half a turn along 40 mm."""
    from maepetsc.model import materials

    Mr = np.where(z_m > 0, materials.sample_params(4)["Mr"], 0.0)
    phi = math.pi * x_m / 40e-3
    return Mr * np.cos(phi), Mr * np.sin(phi)


def _references(name, h):
    """{printed line's regex: keys of maepetsc.solve_case (and its remanence)} of each example."""
    from maepetsc.model import materials

    if name == "paper_case.py":
        return {rf"tip: ux = {NUM} mm, uz = {NUM} mm": (dict(sample=4, params="fitted", H0=-40e3, h_beam=h,
                                                             box=[60.0, 60.0, 90.0]), None)}
    if name == "field_angle_sweep.py":
        base = dict(sample=1, chi0=0.0, gravity=False, length=40.0, thickness=2.0, h_beam=h, u_degree=2, H0=20e3)
        return {rf"H0 at\s+{re.escape(f'{a:.1f}')} deg: tip ux =\s+{NUM} mm, uz =\s+{NUM} mm":
                (dict(base, H0_angle=a), None) for a in (60.0, 120.0)}
    layers = [{"z_mm": [-1.5, 0.0], "G": materials.G0_Pa, "chi0": 0.0, "Mr": 0.0, "rho": materials.RHO_MATRIX}]
    common = dict(sample=4, length=40.0, thickness=3.0, h_beam=h, u_degree=2, region=layers, H0=30e3)
    return {rf"remanence along x: tip ux = {NUM} mm, uz = {NUM} mm": (common, None),
            rf"remanence turning along the beam: tip ux = {NUM} mm, uz = {NUM} mm": (common, _turning)}


@serial_only
@pytest.mark.parametrize("name", list(EXAMPLES))
def test_example_runs(name, tmp_path):
    import maepetsc

    args, expect = EXAMPLES[name]
    if name == "paper_case.py":
        args = args + [str(tmp_path / "out")]
    p = subprocess.run([sys.executable, os.path.join(ROOT, "examples", name), *args], cwd=tmp_path,
                       capture_output=True, text=True, timeout=600,
                       env=dict(ENV, PYTHONPATH=os.pathsep.join([ROOT, ENV.get("PYTHONPATH", "")])))
    assert p.returncode == 0, p.stderr[-3000:]
    assert re.search(expect, p.stdout), p.stdout
    if name == "paper_case.py":
        assert os.path.isfile(tmp_path / "out" / "fields.vtu")
    for pattern, (keys, remanence) in _references(name, float(EXAMPLES[name][0][0])).items():
        m = re.search(pattern, p.stdout)
        assert m, (pattern, p.stdout)
        printed = np.array([float(m.group(1)), float(m.group(2))])
        r = maepetsc.solve_case(remanence=remanence, **keys)
        ref = np.array([r.tip_ux_mm, r.tip_uz_mm])
        assert np.abs(ref).max() > 0.05
        assert np.abs(printed - ref).max() <= 5e-4 + 1e-9, (pattern, printed, ref)
