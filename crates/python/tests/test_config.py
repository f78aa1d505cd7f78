"""stewart.Config: load, from_toml, with_values (Monte Carlo key paths), to_toml, errors."""

import pickle

import pytest

import stewart
from conftest import CONFIGS


def test_load_and_from_toml_agree():
    a = stewart.Config.load(CONFIGS / "paper.toml")
    b = stewart.Config.from_toml((CONFIGS / "paper.toml").read_text(), base_dir=CONFIGS)
    assert a == b and a.to_toml() == b.to_toml()
    assert (a.duration, a.dt, a.steps) == (10.0, 0.001, 10000)


def test_with_values_sets_numbers_by_key_path():
    config = stewart.Config.load(CONFIGS / "paper.toml")
    changed = config.with_values({"plant.mass": 1.2, "plant.inertia[2]": 0.0045, "disturbance[*].amplitude": 0.07})
    again = stewart.Config.from_toml(changed.to_toml(), base_dir=CONFIGS)
    assert again == changed
    text = changed.to_toml()
    assert "mass = 1.2" in text and "0.0045" in text and "amplitude = 0.07" in text
    assert config.to_toml() != text
    assert stewart.simulate(changed, duration=0.01).complete
    # A plate with I_z > I_x + I_y is no body (SPEC §13): refused with the key and the values.
    with pytest.raises(stewart.ConfigError) as info:
        config.with_values({"plant.inertia[2]": 0.006})
    assert "plant.inertia" in str(info.value) and "is not a body" in str(info.value)


def test_a_bad_key_is_a_config_error_listing_the_keys_near_it():
    config = stewart.Config.load(CONFIGS / "paper.toml")
    with pytest.raises(stewart.ConfigError) as info:
        config.with_values({"plant.mas": 1.0})
    assert issubclass(stewart.ConfigError, ValueError)
    assert str(info.value).startswith("plant.mas: plant has no key `mas`")
    assert "plant.mass" in str(info.value)
    with pytest.raises(stewart.ConfigError, match="not a number"):
        config.with_values({"plant.type": 1.0})
    with pytest.raises(stewart.ConfigError, match="not a number"):
        config.with_values({"plant.mass": "heavy"})
    with pytest.raises(stewart.ConfigError, match=r"plant\.mass"):
        config.with_values({"plant.mass": -1.0})


def test_errors_carry_the_command_lines_message(cli, tmp_path):
    bad = tmp_path / "bad.toml"
    text = (CONFIGS / "paper.toml").read_text().replace("[plant]", "[plant]\nmasss = 1.0", 1)
    bad.write_text(text)
    with pytest.raises(stewart.ConfigError) as info:
        stewart.Config.load(bad)
    message = str(info.value)
    assert message.startswith("plant")
    out = cli("simulate", "--config", bad, "--out", tmp_path / "o", check=False)
    assert out.returncode != 0 and message in out.stderr
    with pytest.raises(stewart.ConfigError, match="file"):
        stewart.Config.from_toml("this is = = not toml")
    with pytest.raises(OSError if False else stewart.ConfigError):
        stewart.Config.load(tmp_path / "missing.toml")


def test_config_pickles_as_its_text():
    config = stewart.Config.load(CONFIGS / "hardware.toml").with_values({"plant.mass": 1.3})
    again = pickle.loads(pickle.dumps(config))
    assert again == config and again.base_dir == config.base_dir
    assert config.__reduce__()[1] == (config.to_toml(), config.base_dir)


def test_model_and_errors_pickle():
    import numpy as np

    config = stewart.Config.load(CONFIGS / "paper.toml")
    model = stewart.Model(config)
    again = pickle.loads(pickle.dumps(model))
    q, qd = np.array([0.0, 0.0, 0.25, 0.1, 0.0, 0.0]), np.zeros(6)
    assert np.array_equal(again.leg_forces(q, qd, qd), model.leg_forces(q, qd, qd))
    assert again.force_limit == model.force_limit == 100.0
    try:
        config.with_values({"plant.mas": 1.0})
    except stewart.ConfigError as e:
        back = pickle.loads(pickle.dumps(e))
        assert type(back) is stewart.ConfigError and str(back) == str(e)
