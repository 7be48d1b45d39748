"""The 3D keys' defaults (dim, width, corner_radius, symmetry, the 3D h_beam); 2D configs keep
them unset. Their bad values: tests/cli/test_bad_input.py."""
import pytest

from maepetsc.model import config as cfgmod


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


def test_3d_defaults_are_filled_again_by_replace():
    c3 = cfgmod.validate({"dim": 3})
    assert not set(c3.given) & {"width", "corner_radius", "symmetry", "h_beam"}
    c2 = c3.replace(dim=2)
    assert all(c2[k] is None for k in cfgmod.DIM3_KEYS)
    assert c3.replace(width=20.0).width == 20.0 and c3.replace(width=20.0).corner_radius == cfgmod.CORNER_RADIUS_MM
