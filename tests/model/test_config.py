"""The validated solve configuration: defaults and filled keys follow the keys they come from."""
import dataclasses

import pytest

from maepetsc.model import config
from maepetsc.model.geometry import Beam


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
