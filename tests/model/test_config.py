"""The validated solve configuration: defaults and filled keys follow the keys they come from."""
import dataclasses
import json
import math
import os
import re

import pytest

from maepetsc.model import config
from maepetsc.model.geometry import Beam
from tests.helpers import ROOT


def test_default_far_field_is_kelvin_where_it_applies():
    """docs/far-field.md: kelvin (R = 2L) for a generated 2D mesh with extension air and no box;
    the box for the paper air model, a given box, dim = 3; filled keys follow on replace."""
    cfg = config.validate({})
    assert (cfg.far_field, cfg.radius, cfg.box) == ("kelvin", 120.0, None)
    assert cfg.replace(length=40.0).radius == 80.0
    for changes in ({"air": "paper"}, {"box": [60.0, 60.0, 90.0]}, {"dim": 3}, {"far_field": "box"}):
        other = cfg.replace(**changes)
        assert other.far_field == "box" and other.radius is None and other.box is not None, changes
    assert config.validate({"air": "paper", "far_field": "kelvin"}).radius == 120.0
    # a magnet far out widens the default disc to 1.5 x its farthest corner
    far = config.validate({"magnet": [{"center_mm": [55.0, -130.0], "size_mm": [10.0, 5.0], "Mr_A_per_m": 1e5}]})
    assert far.radius == pytest.approx(1.5 * ((60.0 - 30.0) ** 2 + 132.5 ** 2) ** 0.5)


def test_default_box_follows_the_beam_on_replace():
    cfg = config.validate({"length": 60.0, "far_field": "box"})
    assert cfg.box == Beam(L_m=0.06, a_m=0.005).default_box_mm()
    longer = cfg.replace(length=80.0)
    assert longer.box == Beam(L_m=0.08, a_m=0.005).default_box_mm()
    assert longer.box != cfg.box
    assert (cfg | {"thickness": 4.0}).box == Beam(L_m=0.06, a_m=0.004).default_box_mm()


def test_a_given_box_is_kept_on_replace():
    cfg = config.validate({"box": [60.0, 60.0, 90.0]})
    assert cfg.replace(length=80.0).box == [60.0, 60.0, 90.0]
    assert cfg.replace(box=[70.0, 70.0, 100.0]).box == [70.0, 70.0, 100.0]


def test_derived_params_follow_the_sample():
    cfg = config.validate({"sample": 4})
    assert cfg.params == "fitted"
    assert cfg.replace(sample=3).params == "formula"        # 'fitted' exists for sample 4 only
    assert config.validate({"sample": 4, "params": "formula"}).replace(sample=4).params == "formula"
    with pytest.raises(config.ConfigError, match="sample 4 only"):
        config.validate({"sample": 4, "params": "fitted"}).replace(sample=3)


def test_derived_keys_are_not_settings():
    a = config.validate({})
    b = config.validate({"far_field": a.far_field, "radius": a.radius, "params": a.params})
    assert a == b and a.to_dict() == b.to_dict()
    c = config.validate({"far_field": "box"})
    assert c == config.validate({"far_field": "box", "box": list(c.box)})
    assert "given" not in a.to_dict() and "given" not in list(a)
    assert dataclasses.replace(c, h_beam=0.5).box == c.box
    # keys filled from others follow a changed key, also through dataclasses.replace
    assert c.replace(length=30.0).box == [120.0, 120.0, 180.0]
    assert dataclasses.replace(c, length=30.0).box == [120.0, 120.0, 180.0]
    assert dataclasses.replace(c, box=[50.0, 50.0, 50.0]).box == [50.0, 50.0, 50.0]     # a changed box stays
    assert dataclasses.replace(config.validate({"sample": 4}), sample=3).params == "formula"


def test_defaults_follow_the_dimension():
    two = config.validate({"sample": 4})
    three = two.replace(dim=3)
    assert (three.h_beam, three.width, three.symmetry) == (config.H_BEAM_3D_MM, config.WIDTH_MM, "y0")
    back = three.replace(dim=2)
    assert back == two and back.width is None
    assert config.validate({"h_beam": 0.5}).replace(dim=3).h_beam == 0.5      # a given h_beam is kept


def test_load_step_defaults_follow_the_model():
    """docs/numerics.md, load steps: in 2D without magnets gravity in one step and H0 steps of
    20 kA/m (extension air model) or 10 kA/m (paper air model); four gravity steps and 5 -> 10 kA/m
    in 3D and with magnets. Given keys win, a given dH0_max bounds the default first step, and the
    filled keys follow on replace."""
    def steps(c):
        return c.dH0, c.dH0_max, c.gravity_steps

    cfg = config.validate({})
    assert steps(cfg) == (20e3, 20e3, 1) and not {"dH0", "dH0_max", "gravity_steps"} & set(cfg.given)
    assert steps(cfg.replace(air="paper")) == (10e3, 10e3, 1)
    magnet = [{"center_mm": [30.0, -20.0], "size_mm": [10.0, 5.0], "Mr_A_per_m": 1e5}]
    for changes in ({"dim": 3}, {"magnet": magnet}, {"air": "paper", "dim": 3}, {"air": "paper", "magnet": magnet}):
        assert steps(cfg.replace(**changes)) == (5e3, 10e3, 4), changes
    assert steps(config.validate({"air": "paper"}).replace(air="extension")) == (20e3, 20e3, 1)
    assert steps(config.validate({"dH0_max": 8e3})) == (8e3, 8e3, 1)
    assert steps(config.validate({"dH0": 30e3, "gravity_steps": 3})) == (30e3, 20e3, 3)
    assert steps(config.validate({"air": "paper", "dH0_max": 5e3, "gravity_steps": 8})) == (5e3, 5e3, 8)


# ------------------------------------------------ issue 43: units, re-validation, the air in words

@pytest.mark.parametrize("text, get, expected", [
    ('[[region]]\nz_mm = [0, 2.5]\nMr = "30kA/m"\n', lambda c: c.region[0]["Mr"], 30e3),
    ('[[region]]\nz_mm = ["0mm", "0.25cm"]\nG = "1.7MPa"\nrho = "1.6g/cm3"\n',
     lambda c: (*c.region[0]["z_mm"], c.region[0]["G"], c.region[0]["rho"]), (0.0, 2.5, 1.7e6, 1600.0)),
    ('[[region]]\nz_mm = [0, 2.5]\nMr = "30A/m"\n', lambda c: c.region[0]["Mr"], 30.0),     # insisted
    ('[[remanence]]\nx_mm = [0, 60]\nMr = "30kA/m"\n', lambda c: c.remanence[0]["Mr"], 30e3),
    ('[[remanence]]\nx_mm = ["0m", "6cm"]\nangle_deg = "3.14159rad"\n',
     lambda c: (*c.remanence[0]["x_mm"], c.remanence[0]["angle_deg"]), (0.0, 60.0, math.degrees(3.14159))),
    ('[[magnet]]\ncenter_mm = ["5.5cm", -8]\nsize_mm = [10, "5mm"]\nMr_A_per_m = "40kA/m"\nangle_deg = "90deg"\n',
     lambda c: (*c.magnet[0]["center_mm"], *c.magnet[0]["size_mm"], c.magnet[0]["angle_deg"]),
     (55.0, -8.0, 10.0, 5.0, 90.0)),
    ('G = "1.7MPa"\nrho = "1.6g/cm3"\nMs = "400kA/m"\nH0_angle = "1.5708rad"\nradius = "0.1m"\n',
     lambda c: (c.G, c.rho, c.Ms, c.H0_angle, c.radius), (1.7e6, 1600.0, 400e3, math.degrees(1.5708), 100.0)),
])
def test_table_keys_take_the_documented_units(text, get, expected, tmp_path):
    """Issue 43: every field, magnetisation, stress, density, length and angle key of every table."""
    f = tmp_path / "case.toml"
    f.write_text(text)
    assert get(config.validate(config.load_toml(str(f)))) == pytest.approx(expected, rel=1e-12)


def test_insisted_values_are_kept_when_the_config_is_validated_again():
    """A small value given with its unit stays accepted where the validated config is validated
    again (cfg.replace, the coarse load path's config, a study's cases)."""
    given = {"H0": "-0.05kA/m", "G": "900Pa", "rho": "1kg/m3", "H0_angle": "2.5deg",
             "remanence": [{"x_mm": [0.0, 60.0], "angle_deg": "1.5deg", "Mr": "50A/m"}]}
    cfg = config.validate(given)
    assert (cfg.H0, cfg.G, cfg.rho, cfg.H0_angle, cfg.remanence[0]["Mr"]) == (-50.0, 900.0, 1.0, 2.5, 50.0)
    for again in (cfg.replace(h_beam=0.5), config.validate({**cfg, "h_beam": cfg.path_h_beam}), config.validate(cfg)):
        assert (again.H0, again.G, again.rho, again.H0_angle, again.remanence) == \
            (cfg.H0, cfg.G, cfg.rho, cfg.H0_angle, cfg.remanence)
    assert json.loads(json.dumps(cfg.to_dict()))["H0_angle"] == 2.5
    with pytest.raises(config.ConfigError, match="tiny"):           # the same numbers bare: refused
        config.validate({"H0": -50.0})
    with pytest.raises(config.ConfigError, match="radians"):
        config.validate({"H0_angle": 2.5})


def test_the_air_is_described_for_the_box_and_the_kelvin_disc():
    """The summaries' and logs' description of the air: never 'box = None'."""
    kelvin = config.validate({})
    assert kelvin.box is None and kelvin.air_domain == f"Kelvin disc of radius {kelvin.radius:g} mm about (30, 0) mm"
    box = config.validate({"box": [60.0, 60.0, 90.0]})
    assert box.air_domain == "box (d_left, d_right, d_z) = [60.0, 60.0, 90.0] mm"


def test_docs_state_the_default_kelvin_radius():
    text = open(os.path.join(ROOT, "docs", "far-field.md")).read()
    per_L = f"{config.KELVIN_RADIUS_PER_L:g}L"
    stated = re.findall(r"`--radius` defaults to (\w+)", text) + re.findall(r"the default, R = (\w+)", text)
    assert stated and set(stated) == {per_L}, stated
