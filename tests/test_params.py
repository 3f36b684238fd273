import math

import pytest

from slip_gym import SlipParams
from slip_gym.config import load_slip_config


@pytest.mark.parametrize("field", ["mass", "stiffness", "rest_length", "gravity", "energy"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "abc"])
def test_bad_value_names_field_and_value(field, bad):
    with pytest.raises(ValueError, match=field) as err:
        SlipParams(**{field: bad})
    assert repr(bad) in str(err.value) or str(bad) in str(err.value)


def test_frozen_and_derived():
    p = SlipParams()
    with pytest.raises(AttributeError):
        p.mass = 3.0  # type: ignore[misc]
    assert p.apex_height(5.0) == pytest.approx(1.0, abs=1e-12)
    assert p.max_apex_speed == pytest.approx(math.sqrt(2 * 1784.8 / 80))
    assert p.apex_speed_at_height(1.0) == pytest.approx(5.0)


def test_replace_and_from_dict_are_strict():
    p = SlipParams()
    assert p.replace(stiffness=22000.0).stiffness == 22000.0
    with pytest.raises(ValueError, match="stifness"):
        p.replace(stifness=1.0)
    with pytest.raises(ValueError, match="colour"):
        SlipParams.from_dict({**p.as_dict(), "colour": 1})
    with pytest.raises(ValueError, match="energy"):
        SlipParams.from_dict({k: v for k, v in p.as_dict().items() if k != "energy"})


def test_named_human_set():
    cfg = load_slip_config("human")
    assert cfg.params == SlipParams(80.0, 20000.0, 1.0, 9.81, 1784.8)
    assert math.degrees(cfg.angle_min) == pytest.approx(62.0)
    assert math.degrees(cfg.angle_max) == pytest.approx(74.0)


def test_unknown_config_key_is_named(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(
        "params: {mass: 80, stiffness: 2.0e4, rest_length: 1, gravity: 9.81, energy: 1784.8}\n"
        "bounds: {angle_min_deg: 62, angle_max_deg: 74, speed_min: 3, speed_max: 5, "
        "speed_mxa: 6}\n"
    )
    with pytest.raises(ValueError, match="speed_mxa"):
        load_slip_config(path)
    path.write_text("params: {mass: 80}\nbounds: {}\nextra: 1\n")
    with pytest.raises(ValueError, match="extra"):
        load_slip_config(path)
    with pytest.raises(ValueError, match="no_such_set"):
        load_slip_config("no_such_set")
