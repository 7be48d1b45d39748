"""The validated solve configuration: defaults and filled keys follow the keys they come from."""
import dataclasses

import pytest

from maepetsc.model import config
from maepetsc.model.geometry import Beam


def test_default_box_follows_the_beam_on_replace():
    cfg = config.validate({"length": 60.0})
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
    b = config.validate({"box": list(a.box), "params": a.params})
    assert a == b and a.to_dict() == b.to_dict()
    assert "given" not in a.to_dict() and "given" not in list(a)
    assert dataclasses.replace(a, h_beam=0.5).box == a.box


def test_defaults_follow_the_dimension():
    two = config.validate({"sample": 4})
    three = two.replace(dim=3)
    assert (three.h_beam, three.width, three.symmetry) == (config.H_BEAM_3D_MM, config.WIDTH_MM, "y0")
    back = three.replace(dim=2)
    assert back == two and back.width is None
    assert config.validate({"h_beam": 0.5}).replace(dim=3).h_beam == 0.5      # a given h_beam is kept
