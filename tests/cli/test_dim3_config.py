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


MAG = {"center_mm": [30.0, -8.0], "size_mm": [6.0, 4.0], "Mr_A_per_m": 1e5}


def test_3d_options_accepted_and_their_limits(tmp_path):
    """[[remanence]], [[region]], [[magnet]] and ms_law are accepted with dim = 3 (the mesh carries
    the segment and region planes and the magnets' boxes); refused in one line: a magnet's
    width_mm in 2D, a magnet wider than the 3D box, regions or magnets with a 3D mesh file."""
    c = cfgmod.validate({"dim": 3, "remanence": [{"x_mm": [0, 20]}, {"x_mm": [20, 60], "angle_deg": 180}],
                         "region": [{"z_mm": [-2.5, 0.0], "G": 5e5}], "magnet": [MAG]})
    assert c.beam.x_lines_mm == (20.0,) and c.mesh_spec.magnet_widths_m == (c.width * 1e-3,)
    assert cfgmod.validate({"dim": 3, "ms_law": "froehlich"}).ms_law == "froehlich"
    assert cfgmod.validate({"dim": 3, "magnet": [{**MAG, "width_mm": 4.0}]}).mesh_spec.magnet_widths_m == (4e-3,)
    with pytest.raises(cfgmod.ConfigError, match=r"magnet\[0\].width_mm = 4.0 is for dim = 3 only"):
        cfgmod.validate({"magnet": [{**MAG, "width_mm": 4.0}]})
    with pytest.raises(cfgmod.ConfigError, match=r"magnet\[0\]: width 80 mm is not inside the air box"):
        cfgmod.validate({"dim": 3, "box": [30.0, 30.0, 40.0], "magnet": [{**MAG, "width_mm": 80.0}]})
    f = tmp_path / "m.msh"
    f.write_text("")
    with pytest.raises(cfgmod.ConfigError, match="a 3D mesh file has no beam groups"):
        cfgmod.validate({"dim": 3, "mesh": str(f), "region": [{"group": "beam_2", "G": 5e5}]})
    with pytest.raises(cfgmod.ConfigError, match="a 3D mesh file has no magnet groups"):
        cfgmod.validate({"dim": 3, "mesh": str(f), "magnet": [{"group": "N52", "Mr_A_per_m": 1e5}]})
