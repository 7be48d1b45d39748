"""The 3D keys (dim, width, corner_radius, symmetry): one line and exit 2 for bad values, 3D keys
in a 2D run, and 2D-only options with dim = 3; 2D runs unchanged by their existence."""
import os

import pytest

from maepetsc.cli import parser
from maepetsc.model import config as cfgmod
from tests.helpers import one_line, serial_only

CASES = [
    (["--dim", "4"], "dim = 4: allowed are 2, 3"),
    (["--dim", "1"], "dim = 1: allowed are 2, 3"),
    (["--width", "10"], "width = 10.0 is for dim = 3 only"),
    (["--corner-radius", "1"], "corner_radius = 1.0 is for dim = 3 only"),
    (["--symmetry", "none"], "symmetry = 'none' is for dim = 3 only"),
    (["--dim", "3", "--corner-radius", "2.6"], "corner_radius = 2.6 mm: must not exceed half the thickness"),
    (["--dim", "3", "--width", "4", "--corner-radius", "2.1"], "nor half the width (2 mm)"),
    (["--dim", "3", "--corner-radius", "-1"], "corner_radius = -1.0 mm: must be >= 0"),
    (["--dim", "3", "--width", "0"], "width = 0.0 mm: must be > 0"),
    (["--dim", "3", "--width", "-5"], "width = -5.0 mm: must be > 0"),
    (["--dim", "3", "--symmetry", "half"], "symmetry = 'half': allowed are 'y0', 'none'"),
    (["--dim", "3", "--far-field", "kelvin"], "far_field = 'kelvin' is not available with dim = 3"),
    (["--dim", "3", "--box", "60", "60", "4"], "half width, must exceed b/2 = 5 mm"),
]


@serial_only
@pytest.mark.parametrize("args, message", CASES)
def test_dim3_config_errors(args, message, tmp_path, capsys):
    rc = parser.main(["solve", *args, "-o", str(tmp_path / "out"), "--json", str(tmp_path / "r.json")])
    assert rc == 2
    assert message in one_line(capsys.readouterr().err)
    assert not os.listdir(tmp_path)


def test_dim3_defaults_and_2d_unchanged():
    c2 = cfgmod.validate({})
    assert c2.dim == 2 and all(c2[k] is None for k in cfgmod.DIM3_KEYS) and c2.h_beam == 0.125
    c3 = cfgmod.validate({"dim": 3})
    assert (c3.width, c3.corner_radius, c3.symmetry) == (cfgmod.WIDTH_MM, cfgmod.CORNER_RADIUS_MM, "y0")
    assert c3.h_beam == cfgmod.H_BEAM_3D_MM
    assert cfgmod.validate({"dim": 3, "h_beam": 0.5, "corner_radius": 0}).h_beam == 0.5
    assert c3.replace(symmetry="none").symmetry == "none"
    with pytest.raises(cfgmod.ConfigError, match="is for dim = 3 only"):
        c2.replace(width=5.0)
