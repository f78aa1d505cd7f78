"""stewart.ik / stewart.fk against the command line's JSON."""

import json

import numpy as np
import pytest

import stewart
from conftest import CONFIGS

POSES = [
    [0.0, 0.0, 0.25, 0.0, 0.0, 0.0],
    [0.03, -0.02, 0.27, 0.1, -0.05, 0.2],
    [-0.05, 0.04, 0.22, -0.2, 0.15, -0.3],
]


def six(v):
    return ",".join(repr(float(x)) for x in v)


@pytest.mark.parametrize("pose", POSES)
@pytest.mark.parametrize("config", [None, CONFIGS / "hardware.toml"])
def test_ik_equals_the_cli_json(cli, pose, config):
    args = ["ik", "--pose", six(pose), "--json"] + (["--config", config] if config else [])
    expected = json.loads(cli(*args).stdout)
    got = stewart.ik(np.array(pose), config=config)
    assert got["legs"].tolist() == expected["legs"]
    assert got["condition"] == expected["condition"]
    assert got["stroke"] == expected["stroke"]
    if config:
        assert stewart.ik(pose, config=stewart.Config.load(config))["legs"].tolist() == expected["legs"]


@pytest.mark.parametrize("pose", POSES)
def test_fk_equals_the_cli_json(cli, pose):
    legs = stewart.ik(pose)["legs"]
    guess = [0.01, 0.0, 0.24, 0.0, 0.0, 0.0]
    expected = json.loads(cli("fk", "--legs", six(legs), "--guess", six(guess), "--json").stdout)
    got = stewart.fk(legs, guess=guess, info=True)
    assert got["pose"].tolist() == expected["pose"]
    assert got["iterations"] == expected["iterations"] and got["residual"] == expected["residual"]
    assert stewart.fk(legs, guess=guess).tolist() == expected["pose"]
    np.testing.assert_allclose(stewart.fk(legs), pose, atol=1e-9)


def test_batches_equal_one_at_a_time():
    poses = np.array(POSES)
    batch = stewart.ik(poses)
    assert batch["legs"].shape == (3, 6) and batch["condition"].shape == (3,)
    assert batch["stroke"]["within"].shape == (3, 6)
    for i, p in enumerate(POSES):
        assert np.array_equal(batch["legs"][i], stewart.ik(p)["legs"])
    back = stewart.fk(batch["legs"])
    assert back.shape == (3, 6)
    for i in range(3):
        assert np.array_equal(back[i], stewart.fk(batch["legs"][i]))
    per_row = stewart.fk(batch["legs"], guess=poses)
    np.testing.assert_allclose(per_row, poses, atol=1e-9)


def test_bad_shapes_and_values_are_clear_exceptions():
    with pytest.raises(ValueError, match="6 values per row"):
        stewart.ik(np.zeros(5))
    with pytest.raises(TypeError, match="float64"):
        stewart.ik(np.zeros(6, dtype=np.int32))
    with pytest.raises(ValueError, match="guess"):
        stewart.fk(np.full((3, 6), 0.28), guess=np.zeros((2, 6)))
    with pytest.raises(ValueError):
        stewart.fk([0.01] * 6, max_iterations=3)
    with pytest.raises(TypeError):
        stewart.ik(POSES[0], config=42)
