"""stewart.tune against `stewart tune` with the same options."""

import pytest

import stewart
from conftest import CONFIGS


def test_tune_writes_the_files_of_the_command_line(cli, tmp_path):
    options = ["--config", CONFIGS / "paper-experiment.toml", "--controller", "alphaGamma"]
    options += ["--duration", 0.5, "--max-evaluations", 12, "--polling", "complete"]
    cli("tune", *options, "--out", tmp_path / "cli")
    result = stewart.tune(
        CONFIGS / "paper-experiment.toml",
        tmp_path / "py",
        controller="alphaGamma",
        duration=0.5,
        max_evaluations=12,
        polling="complete",
    )
    for name in ["tuned_alpha.fis", "tuned_gamma.fis", "table.txt", "history.csv"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert result["evaluations"] <= 12 and result["best_cost"] <= result["start_cost"]
    assert result["alpha"].to_fis() == (tmp_path / "cli" / "tuned_alpha.fis").read_text()
    assert isinstance(result["gamma"], stewart.Fis)
    assert [s["scenario"] for s in result["per_scenario"]] == ["rotational", "vertical"]


def test_bad_options_are_clear_exceptions():
    with pytest.raises(ValueError, match="statistic needs montecarlo"):
        stewart.tune(statistic="p95")
    with pytest.raises(ValueError, match="polling"):
        stewart.tune(polling="sometimes")
    with pytest.raises(ValueError, match="scenario"):
        stewart.tune(scenario="sideways", max_evaluations=1, duration=0.1)
    with pytest.raises(ValueError, match="max_evaluations"):
        stewart.tune(max_evaluations=0)
