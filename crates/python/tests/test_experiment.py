"""stewart.experiment and stewart.draw against `stewart experiment`."""

import csv
import math
import pickle

import numpy as np
import pytest

import stewart
from conftest import CONFIGS

EXPERIMENT = CONFIGS / "realistic-experiment.toml"


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    return rows[0], rows[1:]


def assert_columns_equal(result, path):
    header, rows = read_csv(path)
    assert list(result) == header
    for j, name in enumerate(header):
        cells = [r[j] for r in rows]
        got = result[name]
        if isinstance(got, np.ndarray):
            assert got.dtype == np.float64
            want = np.array([float(c) if c else math.nan for c in cells])
            assert np.array_equal(got, want, equal_nan=True), name
        else:
            text = ["" if v is None else str(v).lower() if isinstance(v, bool) else v for v in got]
            assert text == cells, name


def test_montecarlo_equals_the_command_lines_csv(cli, tmp_path):
    cli("experiment", "--config", EXPERIMENT, "--out", tmp_path / "cli", "--runs", 3, "--seed", 5, "--duration", 0.5)
    result = stewart.experiment(EXPERIMENT, runs=3, seed=5, duration=0.5, threads=2)
    assert_columns_equal(result, tmp_path / "cli" / "montecarlo.csv")
    assert result.summary == (tmp_path / "cli" / "montecarlo.md").read_text()
    assert result["draw"].tolist() == [0.0, 1.0, 2.0] * (len(result["draw"]) // 3)
    # runaway is a flag, like complete: True/False, None for a draw that did not complete.
    for runaway, status in zip(result["runaway"], result["status"]):
        assert runaway in (True, False, None)
        assert (runaway is None) == (status != "ok"), (runaway, status)
    one_thread = stewart.experiment(EXPERIMENT, runs=3, seed=5, duration=0.5, threads=1)
    assert_columns_equal(one_thread, tmp_path / "cli" / "montecarlo.csv")
    again = pickle.loads(pickle.dumps(result))
    assert again.summary == result.summary and list(again) == list(result)


def test_a_plain_experiment_gives_the_metrics_rows(paper_dir):
    result = stewart.experiment(CONFIGS / "paper-experiment.toml")
    assert_columns_equal(result, paper_dir / "metrics.csv")
    assert result.summary == (paper_dir / "metrics.md").read_text()
    assert len(result["scenario"]) == 14


def test_controllers_keep_the_rows_of_the_command_lines_controller_filter(cli, tmp_path):
    names = ["super-twisting", "SMC"]
    cli("experiment", "--config", EXPERIMENT, "--out", tmp_path / "cli", "--runs", 2, "--duration", 0.3,
        "--scenario", "vertical", "--controller", names[0], "--controller", names[1])
    result = stewart.experiment(EXPERIMENT, runs=2, duration=0.3, scenarios=["vertical"], controllers=names)
    assert_columns_equal(result, tmp_path / "cli" / "montecarlo.csv")
    assert result.summary == (tmp_path / "cli" / "montecarlo.md").read_text()
    assert result["controller"] == ["SMC", "SMC", "super-twisting", "super-twisting"]
    with pytest.raises(stewart.ConfigError, match="no controller `nope`; known: SMC"):
        stewart.experiment(EXPERIMENT, runs=1, duration=0.1, controllers=["nope"])


def test_to_pandas():
    pytest.importorskip("pandas")
    result = stewart.experiment(EXPERIMENT, runs=2, duration=0.2, scenarios=["vertical"])
    df = result.to_pandas()
    assert list(df.columns) == list(result) and len(df) == 2 * len(set(result["controller"]))


def test_draw_is_the_config_simulate_repeats_it_with(cli, tmp_path):
    out = tmp_path / "mc"
    result = stewart.experiment(EXPERIMENT, runs=3, duration=0.5, scenarios=["vertical"])
    config = stewart.draw(EXPERIMENT, 2, scenario="vertical", controller="SMC")
    assert config.duration == 10.0
    run = stewart.simulate(config, duration=0.5)
    i = [k for k in range(len(result["draw"])) if result["controller"][k] == "SMC" and result["draw"][k] == 2][0]
    assert run.metrics["cost"] == result["cost"][i]
    with pytest.raises(ValueError, match="scenario"):
        stewart.draw(EXPERIMENT, 0)
    with pytest.raises(ValueError, match="draws"):
        stewart.draw(EXPERIMENT, 10_000, scenario="vertical", controller="SMC")
    with pytest.raises(stewart.ConfigError, match="montecarlo"):
        stewart.draw(CONFIGS / "paper-experiment.toml", 0, scenario="vertical", controller="SMC")


def test_bad_arguments():
    with pytest.raises(stewart.ConfigError, match="--runs"):
        stewart.experiment(CONFIGS / "paper-experiment.toml", runs=3)
    with pytest.raises(TypeError, match="experiment"):
        stewart.experiment(stewart.Config.load(CONFIGS / "paper.toml"))
    with pytest.raises(ValueError, match="threads"):
        stewart.experiment(EXPERIMENT, runs=1, threads=0)
