"""The scripts in examples/ run (coarse meshes) and print what they promise."""
import os
import re
import subprocess
import sys

import pytest

from tests.helpers import ENV, ROOT, serial_only

EXAMPLES = {
    "paper_case.py": (["2.5"], r"tip: ux = -?\d+\.\d+ mm, uz = -\d+\.\d+ mm"),
    # two P2 elements through the 2 mm thickness: with one, the linear mesh motion can invert an air
    # cell at the 53 degree tip rotation of 120 degrees (docs/far-field.md, the default)
    "field_angle_sweep.py": (["1.0"], r"H0 at 180\.0 deg"),
    "bilayer_actuator.py": (["1.5"], r"remanence turning along the beam: tip"),
}


@serial_only
@pytest.mark.parametrize("name", list(EXAMPLES))
def test_example_runs(name, tmp_path):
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
