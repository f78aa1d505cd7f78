"""Shared fixtures: the repository, the command-line binary, the paper experiment's logs."""

import os
import pathlib
import subprocess

import pytest

REPO = pathlib.Path(__file__).resolve().parents[3]
CONFIGS = REPO / "configs"


def _default_bin():
    target = os.environ.get("CARGO_TARGET_DIR") or str(REPO / "target")
    return pathlib.Path(target) / "release" / "stewart"


@pytest.fixture(scope="session")
def stewart_bin():
    """The `stewart` binary: $STEWART_BIN, else <target>/release/stewart."""
    path = pathlib.Path(os.environ.get("STEWART_BIN") or _default_bin())
    if not path.is_file():
        pytest.fail(
            f"the stewart binary is not at {path}: build it with "
            "`cargo build --release --bin stewart` or set STEWART_BIN"
        )
    return path


@pytest.fixture(scope="session")
def cli(stewart_bin):
    """Runs the binary with arguments; returns the completed process (checked)."""

    def run(*args, input=None, check=True):
        return subprocess.run(
            [str(stewart_bin), *map(str, args)],
            input=input,
            capture_output=True,
            text=True,
            check=check,
            cwd=REPO,
        )

    return run


@pytest.fixture(scope="session")
def paper_dir(cli, tmp_path_factory):
    """`stewart experiment` of configs/paper-experiment.toml: the paper's 14 runs."""
    out = tmp_path_factory.mktemp("paper")
    cli("experiment", "--config", CONFIGS / "paper-experiment.toml", "--out", out)
    return out
