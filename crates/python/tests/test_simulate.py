"""stewart.simulate and Run: parity with the command line, byte for byte."""

import pickle

import numpy as np
import pytest

import stewart
from conftest import CONFIGS

PAPER_RUNS = [
    (s, c)
    for s in ["rotational", "vertical"]
    for c in [
        "SMC",
        "Gamma",
        "alpha",
        "alphaGamma",
        "Gamma-tuned",
        "alpha-tuned",
        "alphaGamma-tuned",
    ]
]


@pytest.mark.parametrize("scenario,controller", PAPER_RUNS)
def test_paper_runs_save_the_bytes_of_the_command_line(paper_dir, cli, tmp_path, scenario, controller):
    run_dir = paper_dir / scenario / controller
    config = stewart.Config.load(run_dir / "config.toml")
    run = stewart.simulate(config)
    assert run.complete and run.reason is None and run.status == "complete"
    run.save(tmp_path / "py")
    ours = (tmp_path / "py" / "trajectory.csv").read_bytes()
    assert ours == (run_dir / "trajectory.csv").read_bytes()
    cli("simulate", "--config", run_dir / "config.toml", "--out", tmp_path / "cli")
    for name in ["trajectory.csv", "metrics.csv", "metrics.md"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name


def test_log_columns_are_the_csv_columns(tmp_path):
    run = stewart.simulate(CONFIGS / "paper.toml", duration=0.5)
    run.save(tmp_path)
    lines = (tmp_path / "trajectory.csv").read_text().splitlines()
    header = lines[0].split(",")
    assert list(run.log) == header == run.columns
    assert header[:3] == ["t", "q_x", "q_y"] and "sigma_x" in header and "d_mz" in header
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    for j, name in enumerate(header):
        column = run.log[name]
        assert column.dtype == np.float64 and column.ndim == 1
        assert np.array_equal(column, data[:, j]), name
    assert len(run.log["t"]) == 500 and run.steps == 500


def test_metrics_are_the_metrics_csv_row(tmp_path):
    run = stewart.simulate(CONFIGS / "paper.toml", duration=1.0)
    run.save(tmp_path, name="mine")
    header, row = (tmp_path / "metrics.csv").read_text().splitlines()[:2]
    cells = dict(zip(header.split(","), row.split(",")))
    assert cells.pop("scenario") == "run" and cells.pop("controller") == "mine"
    assert list(run.metrics) == list(cells)
    for k, v in cells.items():
        got = run.metrics[k]
        if v == "":
            assert got is None
        elif v in ("true", "false"):
            assert got is (v == "true")
        else:
            assert float(got) == float(v), k


def test_duration_overrides_the_config_as_the_cli_flag_does(cli, tmp_path):
    run = stewart.simulate(stewart.Config.load(CONFIGS / "hardware.toml"), duration=0.3)
    run.save(tmp_path / "py")
    cli("simulate", "--config", CONFIGS / "hardware.toml", "--duration", 0.3, "--out", tmp_path / "cli")
    for name in ["trajectory.csv", "metrics.csv", "config.toml"]:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name


def test_to_pandas():
    pandas = pytest.importorskip("pandas")
    run = stewart.simulate(CONFIGS / "paper.toml", duration=0.2)
    df = run.to_pandas()
    assert isinstance(df, pandas.DataFrame)
    assert list(df.columns) == run.columns and len(df) == 200
    assert np.array_equal(df["e_theta"].to_numpy(), run.log["e_theta"])


def test_run_pickles_as_its_arrays(tmp_path):
    run = stewart.simulate(CONFIGS / "hardware.toml", duration=0.2)
    again = pickle.loads(pickle.dumps(run))
    assert again.columns == run.columns
    assert np.array_equal(again.log_array(), run.log_array())
    assert again.metrics == run.metrics
    assert (again.complete, again.reason, again.steps) == (run.complete, run.reason, run.steps)
    run.save(tmp_path / "a")
    again.save(tmp_path / "b")
    for name in ["trajectory.csv", "metrics.csv", "config.toml"]:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_a_run_without_log_has_the_same_metrics_and_cannot_be_saved(tmp_path):
    config = stewart.Config.load(CONFIGS / "paper.toml")
    full = stewart.simulate(config, duration=0.5)
    bare = stewart.simulate(config, duration=0.5, log=False)
    assert bare.metrics == full.metrics and bare.complete
    assert len(bare.log["t"]) == 0 and bare.columns == full.columns
    with pytest.raises(ValueError, match="log=True"):
        bare.save(tmp_path)
    assert pickle.loads(pickle.dumps(bare)).metrics == full.metrics


def test_ctrl_c_stops_a_long_run_with_what_ran():
    import os
    import signal
    import threading

    config = stewart.Config.load(CONFIGS / "paper.toml")
    # Python turns SIGINT into KeyboardInterrupt unless its parent ignored SIGINT (as a shell
    # does for a command it starts in the background): this test wants Ctrl-C's handler.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as info:
            stewart.simulate(config, duration=3000.0, log=False)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    run = info.value.run
    assert not run.complete and 0 < run.steps_taken < run.steps
    assert run.reason.startswith("interrupted at t = ")
